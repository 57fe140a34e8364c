//! MuJoCo, the second engine (`--features mujoco`), against the controller's rigid-body model
//! and the closed forms: the same robot, so what differs is the engine.

// Matrix rows and columns read best by index.
#![allow(clippy::needless_range_loop)]

use super::robot::random_state;
use gaitlab::robot::{Dynamics, Kinematics, RobotDescription, RobotState};
use gaitlab::sim::mujoco::{MujocoSettings, MujocoSim, mjcf};
use nalgebra::Isometry3;

fn settings(model: &gaitlab::robot::RobotModel) -> MujocoSettings {
    MujocoSettings {
        dt: 0.001,
        gravity: 9.81,
        friction: 1.0,
        armature: 3.6e-4,
        joint_damping: 0.0,
        torque_limits: vec![2.7; model.dof_count()],
        feet: ["FL_FOOT", "FR_FOOT"]
            .iter()
            .map(|f| model.link_index(f).unwrap())
            .collect(),
        contact: Default::default(),
    }
}

#[test]
fn mujocos_mass_matrix_is_the_controllers_at_random_states() {
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let mut sim = MujocoSim::new(model, &settings(model)).unwrap();
    let mut kin = Kinematics::new(model);
    let mut dynamics = Dynamics::new(model, 3.6e-4, 9.81);
    let mut worst: f64 = 0.0;
    for seed in 0..20 {
        let state = random_state(700 + seed);
        sim.set_state(&state);
        let theirs = sim.mass_matrix();
        kin.update(model, &state);
        dynamics.update(model, &kin, &state);
        let ours = dynamics.mass_matrix();
        let scale = ours.abs().max();
        for i in 0..ours.nrows() {
            for j in 0..ours.ncols() {
                worst = worst.max((ours[(i, j)] - theirs[(i, j)]).abs() / scale);
            }
        }
    }
    assert!(
        worst < 1e-9,
        "largest difference {worst:.2e} of the largest entry"
    );
}

#[test]
fn the_mjcf_carries_the_urdfs_masses_limits_and_feet() {
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let xml = mjcf(model, &settings(model));
    assert_eq!(xml.matches("<joint ").count(), model.dof_count());
    assert_eq!(xml.matches("<motor ").count(), model.dof_count());
    assert_eq!(
        xml.matches("ctrlrange=\"-2.7 2.7\"").count(),
        model.dof_count()
    );
    assert_eq!(xml.matches("type=\"sphere\"").count(), 2);
    let mass: f64 = model.links().iter().map(|l| l.mass).sum();
    let written: f64 = xml
        .split("mass=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().parse::<f64>().unwrap())
        .sum();
    assert!((mass - written).abs() < 1e-12, "{mass} against {written}");
}

fn standing() -> Vec<f64> {
    // FL_HAA, FL_HFE, FL_KFE, FR_HAA, FR_HFE, FR_KFE: the published standing posture.
    vec![-0.3, 0.785, -1.57, 0.3, 0.785, -1.57]
}

#[test]
fn bolt_falls_freely_in_mujoco_as_the_integrator_says() {
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let mut sim = MujocoSim::new(model, &settings(model)).unwrap();
    let start = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 1.0), standing());
    sim.set_state(&start);
    let (g, dt) = (9.81, 0.001);
    for n in 1..=200 {
        sim.step(&[0.0; 6]);
        let s = sim.state();
        // Semi-implicit Euler, MuJoCo's default: v += g·dt, then z += v·dt.
        let z = 1.0 - g * dt * dt * (n * (n + 1)) as f64 / 2.0;
        assert!(
            (s.world_T_base.translation.vector.z - z).abs() < 1e-9,
            "step {n}"
        );
        for d in 0..6 {
            assert!((s.q[d] - standing()[d]).abs() < 1e-9, "joint {d} moved");
        }
    }
}

#[test]
fn standing_in_mujoco_the_ground_impulse_is_the_momentum_change() {
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let mut sim = MujocoSim::new(model, &settings(model)).unwrap();
    sim.set_state(&RobotState::at_rest(
        Isometry3::translation(0.0, 0.0, 0.38),
        standing(),
    ));
    let hold = |s: &RobotState| -> Vec<f64> {
        (0..6)
            .map(|d| 6.0 * (standing()[d] - s.q[d]) - 0.1 * s.qd[d])
            .collect()
    };
    let mut kin = Kinematics::new(model);
    for _ in 0..300 {
        let tau = hold(&sim.state());
        sim.step(&tau);
    }
    kin.update(model, &sim.state());
    let v0 = kin.com_velocity(model).z;
    let (mass, dt, steps) = (model.total_mass(), 0.001, 100);
    let mut impulse = 0.0;
    for _ in 0..steps {
        let tau = hold(&sim.state());
        sim.step(&tau);
        impulse += sim.normal_force() * dt;
    }
    kin.update(model, &sim.state());
    let weight = mass * 9.81 * steps as f64 * dt;
    let change = mass * (kin.com_velocity(model).z - v0);
    // Measured: the hold lets Bolt sag and tip, so the ground carries half its weight here;
    // what the contacts report is exactly what changes its momentum.
    assert!(impulse > 0.2 * weight, "{impulse} N·s against {weight}");
    assert!(
        (impulse - weight - change).abs() < 0.005 * weight,
        "ground {impulse} − weight {weight} against the momentum change {change}"
    );
}

/// The summed vertical ground force MuJoCo reports on the feet over the run's last 2 s [N·s],
/// and the time it covers [s].
struct Feet {
    from: f64,
    impulse: f64,
    time: f64,
    poses_agree: bool,
}

impl gaitlab::headless::TickSink for Feet {
    fn tick(
        &mut self,
        runner: &gaitlab::runner::Runner,
        tick: &gaitlab::runner::TickRecord,
    ) -> anyhow::Result<()> {
        let root = runner.robot().model.root();
        let base =
            tick.link_poses[root].translation.vector - tick.state.world_T_base.translation.vector;
        self.poses_agree &= base.norm() < 1e-9;
        if tick.time >= self.from {
            let c = &tick.contacts;
            for f in [c.left, c.right].into_iter().flatten() {
                self.impulse += f.force.z * 0.001;
            }
            self.time += 0.001;
        }
        Ok(())
    }
}

#[test]
fn bolt_walks_forward_on_mujoco_and_its_feet_carry_its_weight() {
    let mut scenario = gaitlab::scenario::Scenario::load("walk-forward").unwrap();
    scenario.file.sim.engine = gaitlab::sim::Engine::Mujoco;
    let mut feet = Feet {
        from: 4.0,
        impulse: 0.0,
        time: 0.0,
        poses_agree: true,
    };
    let summary = gaitlab::headless::run_scenario(&scenario, Some(6.0), &mut feet, false).unwrap();
    assert!(!summary.fell, "{}", summary.report());
    assert_eq!(summary.engine, gaitlab::sim::Engine::Mujoco);
    assert!(
        feet.poses_agree,
        "the root link's pose is the measured base pose"
    );
    let weight = RobotDescription::bolt().model.total_mass() * 9.81;
    let mean = feet.impulse / feet.time;
    // Walking, the CoM's height returns each step: the mean ground force is the weight.
    assert!(
        (mean - weight).abs() < 0.03 * weight,
        "{mean} N against {weight} N"
    );
}
