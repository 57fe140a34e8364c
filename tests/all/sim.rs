//! The rapier world: state read-back, pure joint torques, terrain, pushes, contacts.

use gaitlab::robot::{Kinematics, RobotDescription, RobotState};
use gaitlab::sim::{HeightfieldConfig, Sim, SimConfig, SimError, TerrainConfig};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn standing() -> Vec<f64> {
    // FL_HAA, FL_HFE, FL_KFE, FR_HAA, FR_HFE, FR_KFE: the published standing posture.
    vec![-0.3, 0.785, -1.57, 0.3, 0.785, -1.57]
}

/// Bolt at rest in the standing posture, base 1 m up, without gravity.
fn floating() -> (RobotState, RobotDescription, Sim) {
    let config = SimConfig {
        gravity: 0.0,
        ..SimConfig::default()
    };
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 1.0), standing());
    let (robot, sim) = sim_with(config, &state);
    (state, robot, sim)
}

fn sim_with(config: SimConfig, state: &RobotState) -> (RobotDescription, Sim) {
    let robot = RobotDescription::bolt();
    let sim = Sim::new(&robot, config, state, "FL_FOOT", "FR_FOOT").unwrap();
    (robot, sim)
}

#[test]
fn the_measured_state_is_the_state_the_robot_was_placed_in() {
    let rot = UnitQuaternion::from_euler_angles(0.1, -0.05, 0.3);
    let pose = Isometry3::from_parts(Translation3::new(0.2, -0.1, 0.6), rot);
    let state = RobotState::at_rest(pose, standing());
    let (robot, sim) = sim_with(SimConfig::default(), &state);
    let m = sim.measure(&robot.model);
    assert!((m.world_T_base.translation.vector - pose.translation.vector).norm() < 1e-5);
    assert!(m.world_T_base.rotation.angle_to(&rot) < 1e-5);
    for (a, b) in m.q.iter().zip(&state.q) {
        assert!((a - b).abs() < 1e-5, "{:?} vs {:?}", m.q, state.q);
    }
    // Link poses agree with the controller's forward kinematics.
    let mut k = Kinematics::new(&robot.model);
    k.update(&robot.model, &m);
    for (i, p) in sim.link_poses().iter().enumerate() {
        assert!(
            (p.translation.vector - k.pose(i).translation.vector).norm() < 1e-5,
            "link {i}"
        );
    }
}

#[test]
fn joint_torques_are_internal_and_turn_the_joint_their_way() {
    // No gravity: internal torques cannot move the CoM, and the knee turns toward its torque.
    let (state, robot, mut sim) = floating();
    let model = &robot.model;
    let knee = model.dof_index("FR_KFE").unwrap();
    let mut tau = vec![0.0; 6];
    tau[knee] = 0.5;
    let mut k = Kinematics::new(model);
    k.update(model, &sim.measure(model));
    let com0 = k.com(model);
    let foot = model.link_index("FR_FOOT").unwrap();
    let foot0 = k.pose(foot).translation.vector;
    for _ in 0..100 {
        sim.step(model, &tau);
    }
    let m = sim.measure(model);
    k.update(model, &m);
    let foot_moved = (k.pose(foot).translation.vector - foot0).norm();
    assert!(
        m.q[knee] > state.q[knee] + 0.05,
        "knee {} from {}",
        m.q[knee],
        state.q[knee]
    );
    assert!(m.qd[knee] > 0.5);
    // One rapier substep per 1 ms step integrates the multibody with a small drift.
    assert!(
        (k.com(model) - com0).norm() < 0.01 * foot_moved,
        "CoM moved {:?} while the foot moved {foot_moved} m",
        k.com(model) - com0
    );
    assert_eq!(sim.applied_torques()[knee], 0.5);
}

#[test]
fn torques_are_clamped_to_the_limit() {
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 1.0), standing());
    let (robot, mut sim) = sim_with(SimConfig::default(), &state);
    assert!(
        sim.torque_limits().iter().all(|&t| (t - 2.7).abs() < 1e-12),
        "URDF effort limits"
    );
    sim.step(&robot.model, &[10.0, -10.0, 1.0, f64::NAN, 0.0, 0.0]);
    assert_eq!(sim.applied_torques(), &[2.7, -2.7, 1.0, 0.0, 0.0, 0.0]);
    let (robot, mut sim) = sim_with(
        SimConfig {
            torque_limit: Some(5.0),
            ..SimConfig::default()
        },
        &state,
    );
    sim.step(&robot.model, &[10.0; 6]);
    assert_eq!(sim.applied_torques(), &[5.0; 6]);
}

#[test]
fn a_dropped_robot_lands_on_its_feet_and_the_feet_report_contact() {
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 0.36), standing());
    let (robot, mut sim) = sim_with(SimConfig::default(), &state);
    let model = &robot.model;
    let mut both = false;
    for _ in 0..200 {
        let m = sim.measure(model);
        // Hold the posture with a joint PD so that the legs do not fold.
        let tau: Vec<f64> = (0..6)
            .map(|d| 6.0 * (standing()[d] - m.q[d]) - 0.1 * m.qd[d])
            .collect();
        sim.step(model, &tau);
        let c = sim.contacts();
        assert!(
            c.other_links.is_empty(),
            "only the feet touch the ground: {:?}",
            c.other_links
        );
        if let (Some(l), Some(r)) = (c.left, c.right) {
            both = true;
            assert!(
                l.point.z.abs() < 2e-3 && r.point.z.abs() < 2e-3,
                "contacts on the ground"
            );
            assert!(
                l.force.z > 0.0 && r.force.z > 0.0,
                "the ground pushes up: {:?} {:?}",
                l.force,
                r.force
            );
        }
    }
    assert!(both, "both feet touched down");
}

#[test]
fn a_ball_rests_on_the_terrain_at_the_terrain_height() {
    let terrain = TerrainConfig::Heightfield(HeightfieldConfig {
        amplitude: 0.05,
        seed: 3,
        ..HeightfieldConfig::default()
    });
    let config = SimConfig {
        terrain: Some(terrain),
        ..SimConfig::default()
    };
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 0.5), standing());
    let (robot, mut sim) = sim_with(config, &state);
    let spots = [(1.3, 0.7), (-2.1, 1.6), (0.8, -2.4)];
    let balls: Vec<_> = spots
        .iter()
        .map(|&(x, y)| sim.throw_ball(Vector3::new(x, y, 0.2), Vector3::zeros(), 0.1, 0.02, 10.0))
        .collect();
    for _ in 0..1500 {
        sim.step(&robot.model, &[0.0; 6]);
    }
    let mut differs = false;
    for (ball, &(x, y)) in balls.iter().zip(&spots) {
        let p = sim.ball_position(ball).unwrap();
        let h = sim.ground_height(p.x, p.y);
        assert!(
            (p.z - 0.02 - h).abs() < 0.004,
            "ball at ({x}, {y}): z {} vs ground {h}",
            p.z
        );
        differs |= h.abs() > 0.005;
    }
    assert!(differs, "the terrain is not flat there");
}

#[test]
fn an_impulse_on_the_base_changes_the_momentum_by_the_impulse() {
    let (_, robot, mut sim) = floating();
    let model = &robot.model;
    let base = model.root();
    let mut k = Kinematics::new(model);
    k.update(model, &sim.measure(model));
    sim.push_link(base, k.com(model), Vector3::new(0.2, 0.0, 0.0));
    // rapier's link velocities follow the multibody's one step late.
    sim.step(model, &[0.0; 6]);
    sim.step(model, &[0.0; 6]);
    k.update(model, &sim.measure(model));
    let dv = k.com_velocity(model).x;
    assert!((dv - 0.2 / model.total_mass()).abs() < 2e-3, "Δv = {dv}");
}

/// Drops Bolt from `at` (x, y), holds its posture, pushes its base, rolls a ball against its
/// shin, and returns each step's base position, contact points and ball position, all in the
/// world frame, less `at`.
fn dropped_pushed_and_hit(at: Vector3<f64>, floating_origin: bool) -> (Vec<Vector3<f64>>, Sim) {
    let config = SimConfig {
        floating_origin,
        ..SimConfig::default()
    };
    let state = RobotState::at_rest(Isometry3::translation(at.x, at.y, 0.36), standing());
    let (robot, mut sim) = sim_with(config, &state);
    let model = &robot.model;
    let mut track = Vec::new();
    for k in 0..600 {
        let m = sim.measure(model);
        if k == 300 {
            let point = m.world_T_base.translation.vector + Vector3::new(0.0, 0.02, 0.0);
            sim.push_link(model.root(), point, Vector3::new(0.3, -0.1, 0.0));
            let from = at + Vector3::new(-0.5, 0.0, 0.15);
            sim.throw_ball(from, Vector3::new(3.0, 0.0, 0.0), 0.05, 0.02, 1.0);
        }
        let tau: Vec<f64> = (0..6)
            .map(|d| 6.0 * (standing()[d] - m.q[d]) - 0.1 * m.qd[d])
            .collect();
        sim.step(model, &tau);
        track.push(sim.measure(model).world_T_base.translation.vector - at);
        let c = sim.contacts();
        for f in [c.left, c.right].into_iter().flatten() {
            track.push(f.point - at);
        }
        for b in sim.balls() {
            track.extend(sim.ball_position(b).map(|p| p - at));
        }
    }
    (track, sim)
}

#[test]
fn a_world_moved_by_the_floating_origin_runs_as_it_does_at_the_origin() {
    let far = Vector3::new(7.0, -4.0, 0.0);
    let (near, near_sim) = dropped_pushed_and_hit(Vector3::zeros(), false);
    let (moved, sim) = dropped_pushed_and_hit(far, true);
    // rapier's frame followed the robot: it stands within a metre of rapier's origin.
    assert_eq!(sim.origin(), far);
    assert_eq!(near.len(), moved.len(), "the same contacts, step by step");
    let worst = near
        .iter()
        .zip(&moved)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    // f32's rounding of the first step, taken 8 m out, grows to 0.12 mm (measured); a position
    // left in rapier's frame would be metres off.
    assert!(worst < 1e-3, "positions differ by up to {worst} m");
    // A click on the robot (the viewer's ray cast) hits the same link at the same place.
    let down = Vector3::new(0.0, 0.0, -1.0);
    let above = |sim: &Sim, at: Vector3<f64>| {
        let robot = RobotDescription::bolt();
        let base = sim.measure(&robot.model).world_T_base.translation.vector;
        sim.ray_cast(&(base + Vector3::new(0.0, 0.0, 0.5)), &down, 1.0)
            .map(|(link, p)| (link, p - at))
    };
    let (a, b) = (above(&near_sim, Vector3::zeros()), above(&sim, far));
    let ((la, pa), (lb, pb)) = (a.expect("a hit at the origin"), b.expect("a hit 8 m out"));
    assert_eq!(la, lb);
    assert!((pa - pb).norm() < 1e-3, "{pa:?} against {pb:?}");
}

#[test]
fn bad_settings_and_missing_feet_are_errors() {
    let robot = RobotDescription::bolt();
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 0.5), standing());
    let bad = SimConfig {
        dt: 0.0,
        ..SimConfig::default()
    };
    assert!(matches!(
        Sim::new(&robot, bad, &state, "FL_FOOT", "FR_FOOT"),
        Err(SimError::Config(gaitlab::config::RangeError {
            name: "dt",
            ..
        }))
    ));
    let err = Sim::new(&robot, SimConfig::default(), &state, "LEFT", "FR_FOOT")
        .err()
        .unwrap();
    assert!(err.to_string().contains("LEFT"));
}

#[test]
fn internal_torques_keep_the_angular_momentum_up_to_rapiers_integration_error() {
    // Without gravity nothing outside acts, so L about the CoM must stay 0 while a knee torque
    // swings the leg. rapier's integrator leaks it at first order in its substep: the model's L
    // shrinks 4× per 4× more substeps, and is small against the moving shin's own momentum.
    let leak = |substeps: usize| {
        let config = SimConfig {
            gravity: 0.0,
            solver_iterations: substeps,
            ..SimConfig::default()
        };
        let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 1.0), standing());
        let (robot, mut sim) = sim_with(config, &state);
        let model = &robot.model;
        let mut tau = vec![0.0; 6];
        tau[model.dof_index("FR_KFE").unwrap()] = 0.5;
        for _ in 0..100 {
            sim.step(model, &tau);
        }
        let mut k = Kinematics::new(model);
        k.update(model, &sim.measure(model));
        let shin = model.link_index("FR_LOWER_LEG").unwrap();
        let (c, cd) = (k.com(model), k.com_velocity(model));
        let r = k.link_com(model, shin);
        let shin_l = model.links()[shin].mass * (r - c).cross(&(k.point_velocity(shin, &r) - cd));
        k.centroidal_momentum(model).0.norm() / shin_l.norm()
    };
    let (one, four, sixteen) = (leak(1), leak(4), leak(16));
    assert!(
        four < 0.35 * one && sixteen < 0.35 * four,
        "{one} {four} {sixteen}"
    );
    assert!(one < 0.25 && sixteen < 0.02, "{one} {four} {sixteen}");
}

#[test]
fn contact_forces_with_friction_balance_the_robots_momentum() {
    momentum_balance(SimConfig::default());
}

#[test]
fn contact_forces_balance_the_momentum_on_a_heightfield_too() {
    // Small features put the feet near the heightfield's triangle edges, where rapier merges a
    // pair's manifolds into clusters for its solver.
    momentum_balance(SimConfig {
        terrain: Some(TerrainConfig::Heightfield(HeightfieldConfig {
            amplitude: 0.01,
            feature: 0.05,
            flat_radius: 0.0,
            ..HeightfieldConfig::default()
        })),
        ..SimConfig::default()
    });
}

/// Standing Bolt pushed sideways: the ground forces on the feet, friction included, are all
/// that changes its momentum besides gravity, m·Δċ = Σ (f_left + f_right − m·g)·dt.
fn momentum_balance(config: SimConfig) {
    let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 0.38), standing());
    let (robot, mut sim) = sim_with(config, &state);
    let model = &robot.model;
    let mass = model.total_mass();
    let dt = sim.config().dt;
    let mut k = Kinematics::new(model);
    let hold = |sim: &Sim| -> Vec<f64> {
        let m = sim.measure(model);
        (0..6)
            .map(|d| 6.0 * (standing()[d] - m.q[d]) - 0.1 * m.qd[d])
            .collect()
    };
    for _ in 0..300 {
        let tau = hold(&sim);
        sim.step(model, &tau);
    }
    k.update(model, &sim.measure(model));
    let v0 = k.com_velocity(model);
    let push = Vector3::new(0.25, 0.1, 0.0);
    sim.push_link(model.root(), Vector3::new(0.0, 0.0, 0.3), push);
    let mut impulse = push;
    for _ in 0..60 {
        let tau = hold(&sim);
        sim.step(model, &tau);
        let c = sim.contacts();
        assert!(c.other_links.is_empty());
        for f in [c.left, c.right].into_iter().flatten() {
            impulse += f.force * dt;
        }
        impulse.z -= mass * 9.81 * dt;
    }
    k.update(model, &sim.measure(model));
    let change = mass * (k.com_velocity(model) - v0);
    let ground = impulse - push;
    assert!(
        ground.xy().norm() > 0.05 && ground.x < 0.0,
        "friction resisted the push: {ground:?}"
    );
    assert!(
        (impulse - change).norm() < 0.1 * change.xy().norm().max(impulse.xy().norm()),
        "ground impulse {impulse:?} against the momentum change {change:?}"
    );
}

#[test]
fn an_unknown_engine_is_refused_by_name() {
    let text = std::fs::read_to_string("assets/scenarios/walk-forward.toml").unwrap();
    let text = text.replace("[sim]", "[sim]\nengine = \"bullet\"");
    let e = gaitlab::scenario::Scenario::parse(&text, "walk-forward on bullet").unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("bullet") && message.contains("rapier") && message.contains("mujoco"),
        "{message}"
    );
}

#[cfg(not(feature = "mujoco"))]
#[test]
fn mujoco_in_a_build_without_it_says_how_to_enable_it() {
    let mut scenario = gaitlab::scenario::Scenario::load("walk-forward").unwrap();
    scenario.file.sim.engine = gaitlab::sim::Engine::Mujoco;
    let e = gaitlab::runner::Runner::new(RobotDescription::bolt(), scenario.runner_config())
        .err()
        .expect("no MuJoCo in this build");
    let message = e.to_string();
    assert!(
        message.contains("--features mujoco") && message.contains("scripts/mujoco-env.sh"),
        "{message}"
    );
}

#[test]
fn mujocos_contact_parameters_are_checked_in_every_build() {
    let text = std::fs::read_to_string("assets/scenarios/walk-forward.toml").unwrap();
    // rapier ignores them, whatever they are.
    let rapier = format!("{text}\n[sim.mujoco]\nsolref = [0.001, 1.0]\n");
    gaitlab::scenario::Scenario::parse(&rapier, "on rapier").unwrap();
    let text = text.replacen("[sim]\n", "[sim]\nengine = \"mujoco\"\n", 1);
    let bad = format!("{text}\n[sim.mujoco]\nsolref = [0.001, 1.0]\n");
    let e = gaitlab::scenario::Scenario::parse(&bad, "too stiff").unwrap_err();
    assert!(e.to_string().contains("mujoco.solref[0]"), "{e}");
    let bad = format!("{text}\n[sim.mujoco]\niterations = 0\n");
    let e = gaitlab::scenario::Scenario::parse(&bad, "bad").unwrap_err();
    assert!(e.to_string().contains("mujoco.iterations"), "{e}");
    let bad = format!("{text}\n[sim.mujoco]\ncone = \"round\"\n");
    assert!(gaitlab::scenario::Scenario::parse(&bad, "bad").is_err());
    let good = format!("{text}\n[sim.mujoco]\nsolref = [0.01, 0.9]\ncone = \"pyramidal\"\n");
    let scenario = gaitlab::scenario::Scenario::parse(&good, "softer").unwrap();
    assert_eq!(scenario.file.sim.mujoco.solref, [0.01, 0.9]);
    assert_eq!(
        scenario.file.sim.mujoco.cone,
        gaitlab::sim::MujocoCone::Pyramidal
    );
    if cfg!(feature = "mujoco") {
        gaitlab::runner::Runner::new(RobotDescription::bolt(), scenario.runner_config()).unwrap();
    }
}

/// Per stance of a walk: the robot's momentum change, the feet's ground impulse, and its
/// speculative part, from touchdown to touchdown after 3 s [N·s].
struct StanceImpulses {
    mass: f64,
    start: Option<Vector3<f64>>,
    impulse: Vector3<f64>,
    speculative: Vector3<f64>,
    stances: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)>,
}

impl gaitlab::headless::TickSink for StanceImpulses {
    fn tick(
        &mut self,
        _: &gaitlab::runner::Runner,
        t: &gaitlab::runner::TickRecord,
    ) -> anyhow::Result<()> {
        // The record's CoM is measured before its step, its contacts after it.
        if t.stepper.event == Some(gaitlab::stepper::StepEvent::Touchdown) && t.time > 3.0 {
            let momentum = self.mass * t.com.com_vel;
            if let Some(start) = self.start {
                self.stances
                    .push((momentum - start, self.impulse, self.speculative));
            }
            self.start = Some(momentum);
            self.impulse = Vector3::zeros();
            self.speculative = Vector3::zeros();
        }
        let dt = 0.001;
        let weight = Vector3::new(0.0, 0.0, self.mass * 9.81);
        self.impulse += (t.contacts.feet_force() - weight) * dt;
        self.speculative += (t.contacts.speculative[0] + t.contacts.speculative[1]) * dt;
        Ok(())
    }
}

#[test]
fn while_walking_the_feet_forces_are_what_changes_the_momentum() {
    // rapier pushes a landing foot before it touches (a speculative contact): 0.025–0.06 N·s
    // in f32 and from 0.015 in f64, 1–5 % of a stance's vertical impulse, at the impacts
    // (docs/measurements.md, "rapier's contact report").
    let mut scenario = gaitlab::scenario::Scenario::load("walk-forward").unwrap();
    scenario.file.events.clear();
    let mut sink = StanceImpulses {
        mass: RobotDescription::bolt().model.total_mass(),
        start: None,
        impulse: Vector3::zeros(),
        speculative: Vector3::zeros(),
        stances: Vec::new(),
    };
    let summary = gaitlab::headless::run_scenario(&scenario, None, &mut sink, false).unwrap();
    assert!(!summary.fell);
    assert!(sink.stances.len() >= 20, "{} stances", sink.stances.len());
    for (change, impulse, speculative) in &sink.stances {
        let miss = impulse - change;
        assert!(
            miss.z.abs() < 0.005 && miss.xy().norm() < 0.01,
            "ground impulse {impulse:?} against the momentum change {change:?}"
        );
        assert!(
            speculative.z > 0.01,
            "the landing's speculative push {speculative:?}"
        );
    }
}
