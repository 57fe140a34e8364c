//! Rigid-body dynamics of Bolt: CRBA against RNEA, M against the kinetic energy, h against the
//! potential energy, the centroidal momentum and point drifts against finite differences, and
//! the whole model against rapier's multibody.

// Matrix rows and columns read best by index.
#![allow(clippy::needless_range_loop)]

use super::robot::random_state;
use gaitlab::robot::{
    BASE_DOFS, Dynamics, JointVector, Kinematics, RobotDescription, RobotModel, RobotState,
};
use gaitlab::sim::{Sim, SimConfig};
use nalgebra::{DMatrix, DVector, Isometry3, UnitQuaternion, Vector3};

const ARMATURE: f64 = 3.6e-4;
const G: f64 = 9.81;

fn nu(s: &RobotState) -> DVector<f64> {
    let mut v = DVector::zeros(BASE_DOFS + s.q.len());
    v.fixed_rows_mut::<3>(0).copy_from(&s.base_linear_velocity);
    v.fixed_rows_mut::<3>(3).copy_from(&s.base_angular_velocity);
    for (k, qd) in s.qd.iter().enumerate() {
        v[BASE_DOFS + k] = *qd;
    }
    v
}

/// The state moved along its own velocity for `dt`: base position by v, base rotation by
/// exp(ω·dt), joints by q̇.
fn advance(s: &RobotState, dt: f64) -> RobotState {
    let mut n = s.clone();
    n.world_T_base.translation.vector += s.base_linear_velocity * dt;
    n.world_T_base.rotation =
        UnitQuaternion::from_scaled_axis(s.base_angular_velocity * dt) * s.world_T_base.rotation;
    for d in 0..s.q.len() {
        n.q[d] += s.qd[d] * dt;
    }
    n
}

fn setup(model: &RobotModel, s: &RobotState) -> (Kinematics, Dynamics) {
    let mut kin = Kinematics::new(model);
    kin.update(model, s);
    let mut dynamics = Dynamics::new(model, ARMATURE, G);
    dynamics.update(model, &kin, s);
    (kin, dynamics)
}

#[test]
fn rnea_equals_crba_times_the_acceleration_plus_the_bias() {
    let model = RobotDescription::bolt().model;
    for seed in 0..50 {
        let s = random_state(seed);
        let (kin, mut dynamics) = setup(&model, &s);
        let mut rng = super::rng::Rng::new(1000 + seed);
        let nu_dot = DVector::from_fn(12, |_, _| rng.uniform(-20.0, 20.0));
        let mut rnea = vec![0.0; 12];
        dynamics.inverse_dynamics(&model, &kin, &s, nu_dot.as_slice(), &mut rnea);
        let crba = dynamics.mass_matrix() * &nu_dot + dynamics.bias();
        let scale = crba.amax().max(1.0);
        for k in 0..12 {
            assert!(
                (rnea[k] - crba[k]).abs() < 1e-10 * scale,
                "seed {seed}, row {k}: RNEA {} vs CRBA {}",
                rnea[k],
                crba[k]
            );
        }
        // Each column of M is RNEA with a unit acceleration, less h.
        let mut column = vec![0.0; 12];
        for j in 0..12 {
            let mut e = vec![0.0; 12];
            e[j] = 1.0;
            dynamics.inverse_dynamics(&model, &kin, &s, &e, &mut column);
            for k in 0..12 {
                let m = column[k] - dynamics.bias()[k];
                assert!(
                    (m - dynamics.mass_matrix()[(k, j)]).abs() < 1e-10,
                    "M[{k},{j}]"
                );
            }
        }
    }
}

#[test]
fn the_mass_matrix_is_symmetric_positive_definite_and_gives_the_kinetic_energy() {
    // ½νᵀMν against Σ ½mᵢ|ċᵢ|² + ½ωᵢᵀIᵢωᵢ from the link velocities of the kinematics, plus
    // ½I_a q̇² per joint: an independent computation of M.
    let model = RobotDescription::bolt().model;
    for seed in 0..50 {
        let s = random_state(200 + seed);
        let (kin, dynamics) = setup(&model, &s);
        let m = dynamics.mass_matrix();
        assert!((m - m.transpose()).amax() < 1e-14, "symmetric");
        let eig = m.clone().symmetric_eigen();
        assert!(
            eig.eigenvalues.min() > 0.5 * ARMATURE,
            "{}",
            eig.eigenvalues
        );
        let v = nu(&s);
        let from_m = 0.5 * v.dot(&(m * &v));
        let mut from_links = 0.5 * ARMATURE * s.qd.iter().map(|x| x * x).sum::<f64>();
        for (i, link) in model.links().iter().enumerate() {
            let c = kin.link_com(&model, i);
            let vc = kin.point_velocity(i, &c);
            let rot = kin.pose(i).rotation.to_rotation_matrix();
            let w = kin.angular_velocity(i);
            let inertia = rot * link.inertia * rot.transpose();
            from_links += 0.5 * link.mass * vc.norm_squared() + 0.5 * w.dot(&(inertia * w));
        }
        assert!(
            (from_m - from_links).abs() < 1e-12 * from_links.max(1.0),
            "seed {seed}: {from_m} vs {from_links}"
        );
    }
}

#[test]
fn gravity_in_the_bias_is_the_gradient_of_the_potential_energy() {
    // At rest h(q, 0) = ∂V/∂q for the joints and (0, 0, m·g) for the base force.
    let model = RobotDescription::bolt().model;
    let potential = |s: &RobotState| {
        let mut k = Kinematics::new(&model);
        k.update(&model, s);
        model.total_mass() * G * k.com(&model).z
    };
    for seed in 0..20 {
        let mut s = random_state(300 + seed);
        s.base_linear_velocity = Vector3::zeros();
        s.base_angular_velocity = Vector3::zeros();
        s.qd = JointVector::zeros(6);
        let (_, dynamics) = setup(&model, &s);
        let h = dynamics.bias();
        assert!((h[2] - model.total_mass() * G).abs() < 1e-12);
        assert!(h[0].abs() < 1e-12 && h[1].abs() < 1e-12);
        let eps = 1e-6;
        for d in 0..6 {
            let (mut plus, mut minus) = (s.clone(), s.clone());
            plus.q[d] += eps;
            minus.q[d] -= eps;
            let grad = (potential(&plus) - potential(&minus)) / (2.0 * eps);
            assert!((grad - h[BASE_DOFS + d]).abs() < 1e-7, "dof {d}");
        }
    }
}

/// Linear momentum and angular momentum about the CoM from finite differences of the link
/// CoMs and rotations along the state's own motion.
fn momentum_by_differences(model: &RobotModel, s: &RobotState) -> (Vector3<f64>, Vector3<f64>) {
    let h = 1e-6;
    let (mut kp, mut km, mut k) = (
        Kinematics::new(model),
        Kinematics::new(model),
        Kinematics::new(model),
    );
    kp.update(model, &advance(s, h));
    km.update(model, &advance(s, -h));
    k.update(model, s);
    let c = k.com(model);
    let cd = (kp.com(model) - km.com(model)) / (2.0 * h);
    let mut l = Vector3::zeros();
    for (i, link) in model.links().iter().enumerate() {
        let ci = k.link_com(model, i);
        let vi = (kp.link_com(model, i) - km.link_com(model, i)) / (2.0 * h);
        let dr = kp.pose(i).rotation * km.pose(i).rotation.inverse();
        let w = dr.scaled_axis() / (2.0 * h);
        let rot = k.pose(i).rotation.to_rotation_matrix();
        let inertia = rot * link.inertia * rot.transpose();
        l += inertia * w + link.mass * (ci - c).cross(&(vi - cd));
    }
    (model.total_mass() * cd, l)
}

#[test]
fn the_centroidal_momentum_matrix_matches_the_differenced_momentum_of_the_links() {
    let model = RobotDescription::bolt().model;
    let mut a = DMatrix::zeros(6, 12);
    for seed in 0..30 {
        let s = random_state(400 + seed);
        let (kin, dynamics) = setup(&model, &s);
        dynamics.centroidal_momentum_matrix(&kin.com(&model), &mut a);
        let h = &a * nu(&s);
        let (p, l) = momentum_by_differences(&model, &s);
        let scale = p.norm().max(l.norm()).max(1e-3);
        assert!(
            (h.fixed_rows::<3>(0) - p).norm() < 1e-6 * scale,
            "seed {seed}: linear {:?} vs {p:?}",
            h.fixed_rows::<3>(0)
        );
        assert!(
            (h.fixed_rows::<3>(3) - l).norm() < 1e-6 * scale,
            "seed {seed}: angular {:?} vs {l:?}",
            h.fixed_rows::<3>(3)
        );
        // The kinematics' own momentum (a third computation) agrees too.
        let (l_kin, _) = kin.centroidal_momentum(&model);
        assert!((h.fixed_rows::<3>(3) - l_kin).norm() < 1e-10 * scale);
    }
}

#[test]
fn point_jacobians_and_drifts_match_finite_differences() {
    // ṗ = J·ν, and J̇·ν is the point's acceleration along the motion at constant ν.
    let model = RobotDescription::bolt().model;
    let foot = model.link_index("FL_FOOT").unwrap();
    let point_on_foot = |k: &Kinematics| k.pose(foot) * nalgebra::Point3::new(0.0, 0.0, -0.016);
    let mut j = DMatrix::zeros(3, 12);
    let mut jp = DMatrix::zeros(3, 12);
    let mut jm = DMatrix::zeros(3, 12);
    for seed in 0..30 {
        let s = random_state(500 + seed);
        let (kin, dynamics) = setup(&model, &s);
        let p = point_on_foot(&kin).coords;
        dynamics.point_jacobian(&model, &kin, foot, &p, &mut j);
        let v = nu(&s);
        let velocity = kin.point_velocity(foot, &p);
        assert!((&j * &v - velocity).norm() < 1e-12 * velocity.norm().max(1.0));
        let h = 1e-6;
        let (sp, sm) = (advance(&s, h), advance(&s, -h));
        let (kp, dp) = setup(&model, &sp);
        let (km, dm) = setup(&model, &sm);
        dp.point_jacobian(&model, &kp, foot, &point_on_foot(&kp).coords, &mut jp);
        dm.point_jacobian(&model, &km, foot, &point_on_foot(&km).coords, &mut jm);
        let fd = (&jp * &v - &jm * &v) / (2.0 * h);
        let drift = dynamics.point_drift(&kin, foot, &p);
        assert!(
            (fd.fixed_rows::<3>(0) - drift).norm() < 1e-5 * drift.norm().max(1.0),
            "seed {seed}: {drift:?} vs {fd:?}"
        );
    }
}

/// M⁻¹(Sᵀτ − h) at `s`; with `velocity_terms` false, h is gravity alone.
fn forward_dynamics(
    model: &RobotModel,
    s: &RobotState,
    tau: &[f64],
    velocity_terms: bool,
) -> DVector<f64> {
    let mut s = s.clone();
    if !velocity_terms {
        s.base_linear_velocity = Vector3::zeros();
        s.base_angular_velocity = Vector3::zeros();
        s.qd = JointVector::zeros(tau.len());
    }
    let (_, dynamics) = setup(model, &s);
    let mut rhs = -dynamics.bias();
    for (d, t) in tau.iter().enumerate() {
        rhs[BASE_DOFS + d] += t;
    }
    dynamics
        .mass_matrix()
        .clone()
        .cholesky()
        .unwrap()
        .solve(&rhs)
}

#[test]
fn rapier_accelerates_free_floating_bolt_as_the_model_predicts() {
    // Bolt in the air under gravity, driven by known torques: the acceleration measured by
    // differencing rapier's velocities over one 1 ms step against M⁻¹(Sᵀτ − h).
    //
    // Tolerance: rapier integrates in f32 (1e-7 of the velocities, 1e-4 rad/s² once divided by
    // dt, negligible) and treats the velocity-product terms to first order in dt: that is the
    // angular momentum its integrator leaks, which the sim tests measure. Here those terms are
    // up to 30 % of the acceleration (the prediction without them is off by that much), and
    // the model and rapier agree to 5 % on the worst tick and 2.5 % on average: what is left
    // is rapier's first-order treatment of the 10 % of them it handles differently.
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let q0 = vec![-0.3, 0.785, -1.57, 0.3, 0.785, -1.57];
    let start = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 2.0), q0.clone());
    let config = SimConfig {
        armature: ARMATURE,
        gravity: G,
        ..SimConfig::default()
    };
    let mut sim = Sim::new(&robot, config, &start, "FL_FOOT", "FR_FOOT").unwrap();
    // A joint-space PD around the standing posture plus a sweep: the joints move at 3-5 rad/s
    // but stay clear of the URDF's limits, where rapier's limit constraints would act.
    let torques = |t: f64, s: &RobotState| -> Vec<f64> {
        (0..6)
            .map(|d| 2.0 * (q0[d] - s.q[d]) - 0.02 * s.qd[d] + 0.4 * (9.0 * t + d as f64).sin())
            .collect()
    };
    let (mut worst, mut sum, mut worst_without): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut checked = 0;
    for tick in 0..300 {
        let s0 = sim.measure(model);
        let tau = torques(tick as f64 * 1e-3, &s0);
        let predicted = forward_dynamics(model, &s0, &tau, true);
        let without = forward_dynamics(model, &s0, &tau, false);
        sim.step(model, &tau);
        let measured = (nu(&sim.measure(model)) - nu(&s0)) / 1e-3;
        if tick >= 100 {
            let error = (&measured - &predicted).norm() / predicted.norm();
            worst = worst.max(error);
            sum += error;
            worst_without = worst_without.max((&measured - &without).norm() / predicted.norm());
            checked += 1;
        }
    }
    let mean = sum / checked as f64;
    assert!(worst < 0.06 && mean < 0.03, "worst {worst}, mean {mean}");
    // The velocity-product terms matter: without them the prediction is far worse.
    assert!(worst_without > 3.0 * worst, "{worst_without} vs {worst}");
}
