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
        contact: Default::default(),
        terrain: None,
        balls: Vec::new(),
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

#[test]
fn mujocos_heightfield_is_the_terrains_heights() {
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    let terrain = gaitlab::sim::Terrain::build(
        &gaitlab::sim::TerrainConfig::Heightfield(gaitlab::sim::HeightfieldConfig {
            amplitude: 0.02,
            seed: 5,
            ..Default::default()
        }),
        0.02,
    )
    .unwrap();
    let mut s = settings(model);
    s.terrain = Some(terrain.clone());
    let sim = MujocoSim::new(model, &s).unwrap();
    let mut rng = super::rng::Rng::new(11);
    let (mut worst, mut highest): (f64, f64) = (0.0, 0.0);
    for _ in 0..300 {
        let (x, y) = (rng.uniform(-5.5, 5.5), rng.uniform(-5.5, 5.5));
        let ours = terrain.height_at(x, y);
        let theirs = sim.ground_height(x, y).expect("the ray meets the ground");
        worst = worst.max((ours - theirs).abs());
        highest = highest.max(ours.abs());
    }
    // MuJoCo's field is two triangles per 2 cm cell, the terrain's bilinear: they differ by the
    // cell's twist, a fraction of a millimetre on features of 0.25 m.
    assert!(highest > 0.01, "the terrain is not flat: {highest} m");
    assert!(
        worst < 3e-4,
        "the hfield differs from the terrain by {worst} m"
    );
}

#[test]
fn mujocos_stairs_and_stones_are_the_terrains_boxes() {
    use gaitlab::sim::{StairDirection, StairsConfig, StonesConfig, TerrainConfig};
    let robot = RobotDescription::bolt();
    let model = &robot.model;
    for config in [
        TerrainConfig::Stairs(StairsConfig::default()),
        TerrainConfig::Stairs(StairsConfig {
            direction: StairDirection::Down,
            ..StairsConfig::default()
        }),
        TerrainConfig::Stones(StonesConfig::default()),
    ] {
        let terrain = gaitlab::sim::Terrain::build(&config, 0.02).unwrap();
        let mut s = settings(model);
        s.terrain = Some(terrain.clone());
        let sim = MujocoSim::new(model, &s).unwrap();
        let mut rng = super::rng::Rng::new(5);
        let (mut worst, mut checked) = (0.0f64, 0);
        for _ in 0..300 {
            let (x, y) = (rng.uniform(-0.4, 3.2), rng.uniform(-0.3, 0.3));
            // Off the boxes' edges by a millimetre, where a ray may hit either side.
            let near_edge = terrain
                .blocks
                .iter()
                .any(|b| ((x - b.centre[0]).abs() - b.half[0]).abs() < 1e-3);
            if near_edge {
                continue;
            }
            let theirs = sim.ground_height(x, y).expect("the ray meets the ground");
            worst = worst.max((terrain.height_at(x, y) - theirs).abs());
            checked += 1;
        }
        assert!(checked > 250);
        assert!(worst < 1e-9, "{config:?}: MuJoCo's ground is {worst} m off");
    }
}

/// Bolt in `config` (the engine it names), at rest in `state`.
fn world_at(
    config: gaitlab::sim::SimConfig,
    state: &RobotState,
) -> (RobotDescription, gaitlab::sim::World) {
    let robot = RobotDescription::bolt();
    let world = gaitlab::sim::World::new(&robot, config, state, "FL_FOOT", "FR_FOOT").unwrap();
    (robot, world)
}

/// Bolt in `config`, standing, its base at `height`.
fn world(config: gaitlab::sim::SimConfig, height: f64) -> (RobotDescription, gaitlab::sim::World) {
    world_at(
        config,
        &RobotState::at_rest(Isometry3::translation(0.0, 0.0, height), standing()),
    )
}

/// Bolt on `engine` without gravity, its base 1 m up.
fn floating(engine: gaitlab::sim::Engine) -> (RobotDescription, gaitlab::sim::World) {
    let config = gaitlab::sim::SimConfig {
        gravity: 0.0,
        ..on(engine)
    };
    world(config, 1.0)
}

fn on(engine: gaitlab::sim::Engine) -> gaitlab::sim::SimConfig {
    gaitlab::sim::SimConfig {
        engine,
        ..Default::default()
    }
}

#[test]
fn a_ray_picks_the_same_link_at_the_same_point_on_both_engines() {
    use gaitlab::sim::Engine;
    let (robot, mut rapier) = world(on(Engine::Rapier), 0.5);
    let (_, mut mujoco) = world(on(Engine::Mujoco), 0.5);
    // rapier's ray queries see the colliders from the first step on.
    rapier.step(&robot.model, &[0.0; 6]);
    mujoco.step(&robot.model, &[0.0; 6]);
    let mut rng = super::rng::Rng::new(3);
    let mut hits = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let origin = nalgebra::Vector3::new(1.0, rng.uniform(-0.5, 0.5), rng.uniform(0.0, 1.0));
        let target = nalgebra::Vector3::new(0.0, rng.uniform(-0.1, 0.1), rng.uniform(0.1, 0.55));
        let dir = target - origin;
        let (a, b) = (
            rapier.ray_cast(&origin, &dir, 5.0),
            mujoco.ray_cast(&origin, &dir, 5.0),
        );
        assert_eq!(
            a.map(|h| h.0),
            b.map(|h| h.0),
            "from {origin:?} to {target:?}"
        );
        if let (Some((link, p)), Some((_, q))) = (a, b) {
            // parry casts on a cylinder by GJK on its support map, in f32: a fraction of a mm.
            assert!((p - q).norm() < 1e-3, "{p:?} against {q:?}");
            hits.insert(robot.model.links()[link].name.clone());
        }
    }
    assert!(hits.len() >= 4, "the rays hit only {hits:?}");
}

#[test]
fn a_robot_lying_on_the_ground_touches_it_with_the_same_links_on_both_engines() {
    use gaitlab::sim::Engine;
    let lying = |engine| {
        // On its back, the legs folded up: the base and the shoulders touch the ground.
        let pose = Isometry3::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, 0.035),
            nalgebra::UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0),
        );
        let (robot, mut w) = world_at(on(engine), &RobotState::at_rest(pose, standing()));
        let mut links = std::collections::BTreeSet::new();
        for _ in 0..200 {
            w.step(&robot.model, &[0.0; 6]);
            let c = w.contacts();
            links.extend(
                c.other_links
                    .iter()
                    .map(|&l| robot.model.links()[l].name.clone()),
            );
            if c.left.is_some() || c.right.is_some() {
                links.insert("a foot".into());
            }
        }
        links
    };
    let (a, b) = (lying(Engine::Rapier), lying(Engine::Mujoco));
    assert!(a.contains("base_link"), "{a:?}");
    assert_eq!(a, b);
}

#[test]
fn a_ball_rests_on_mujocos_terrain_at_the_terrain_height() {
    let config = gaitlab::sim::SimConfig {
        terrain: Some(gaitlab::sim::TerrainConfig::Heightfield(
            gaitlab::sim::HeightfieldConfig {
                amplitude: 0.05,
                seed: 3,
                ..Default::default()
            },
        )),
        ..on(gaitlab::sim::Engine::Mujoco)
    };
    let (robot, mut w) = world(config, 0.5);
    let spots = [(1.3, 0.7), (-2.1, 1.6), (0.8, -2.4)];
    for &(x, y) in &spots {
        w.throw_ball(
            nalgebra::Vector3::new(x, y, 0.2),
            nalgebra::Vector3::zeros(),
            0.1,
            0.02,
            10.0,
        )
        .unwrap();
    }
    for _ in 0..1500 {
        w.step(&robot.model, &[0.0; 6]);
    }
    let balls = w.balls();
    assert_eq!(balls.len(), 3);
    let mut differs = false;
    for (p, r) in balls {
        let h = w.ground_height(p.x, p.y);
        assert!((p.z - r - h).abs() < 0.004, "ball at {p:?}: ground {h}");
        differs |= h.abs() > 0.005;
    }
    assert!(differs, "the terrain is not flat there");
}

#[test]
fn a_ball_thrown_at_floating_bolt_on_mujoco_passes_on_its_momentum_and_expires() {
    let (robot, mut w) = floating(gaitlab::sim::Engine::Mujoco);
    let model = &robot.model;
    let mut k = Kinematics::new(model);
    let (m, v) = (0.1, nalgebra::Vector3::new(0.0, -3.0, 0.0));
    let base = w.link_poses()[model.root()].translation.vector;
    w.throw_ball(
        base + nalgebra::Vector3::new(0.0, 0.3, 0.0),
        v,
        m,
        0.03,
        0.5,
    )
    .unwrap();
    let mut hit = false;
    let mut last = w.balls()[0].0;
    let mut ball_v = v;
    for _ in 0..300 {
        w.step(model, &[0.0; 6]);
        // From the left at the base's height, it meets the left shoulder first.
        hit |= !w.contacts().ball_hits.is_empty();
        let now = w.balls()[0].0;
        ball_v = (now - last) / 0.001;
        last = now;
    }
    assert!(hit, "the ball hit the robot");
    k.update(model, &w.measure(model));
    let robot_p = model.total_mass() * k.com_velocity(model);
    let total = robot_p + m * ball_v;
    assert!(
        robot_p.y < -0.1 * m * v.norm(),
        "the robot was pushed: {robot_p:?}"
    );
    // Measured: 0.17 % off, gained while the contact turns the robot. MuJoCo's Euler step in
    // joint coordinates conserves the momentum of a rotating multibody to first order in dt.
    assert!(
        (total - m * v).norm() < 5e-3 * m * v.norm(),
        "momentum {total:?} against the ball's {:?}",
        m * v
    );
    for _ in 0..250 {
        w.step(model, &[0.0; 6]);
    }
    assert!(
        w.balls().is_empty(),
        "the ball is removed after its lifetime"
    );
    k.update(model, &w.measure(model));
    let after = model.total_mass() * k.com_velocity(model);
    // The same first-order drift, 250 steps of it.
    assert!(
        (after - robot_p).norm() < 1e-3 * m * v.norm(),
        "the removal left the robot as it was: {after:?} against {robot_p:?}"
    );
}

#[test]
fn walk_in_place_on_mujoco_meets_its_expectations_ball_included() {
    let mut scenario = gaitlab::scenario::Scenario::load("walk-in-place").unwrap();
    scenario.file.sim.engine = gaitlab::sim::Engine::Mujoco;
    let summary =
        gaitlab::headless::run_scenario(&scenario, None, &mut gaitlab::headless::NoSink, false)
            .unwrap();
    assert!(summary.passed(), "{}", summary.report());
}

#[test]
fn a_ball_hit_passes_on_the_same_momentum_on_both_engines() {
    use gaitlab::sim::Engine;
    // rapier's ball has a restitution of 0.5 against the robot's 0 (their mean, 0.25, in soft
    // contacts); MuJoCo's contacts are critically damped. Both nearly stop the ball.
    let hit = |engine| {
        let (robot, mut w) = floating(engine);
        let model = &robot.model;
        w.step(model, &[0.0; 6]);
        let base = w.link_poses()[model.root()].translation.vector;
        let from = base + nalgebra::Vector3::new(0.0, 0.3, 0.0);
        w.throw_ball(from, nalgebra::Vector3::new(0.0, -3.0, 0.0), 0.1, 0.03, 1.5)
            .unwrap();
        for _ in 0..300 {
            w.step(model, &[0.0; 6]);
        }
        let mut k = Kinematics::new(model);
        k.update(model, &w.measure(model));
        model.total_mass() * k.com_velocity(model)
    };
    let (a, b) = (hit(Engine::Rapier), hit(Engine::Mujoco));
    // Measured: −0.323 and −0.314 N·s of the ball's 0.3.
    assert!(a.y < -0.3 && b.y < -0.3, "{a:?} {b:?}");
    assert!(
        (a.y - b.y).abs() < 0.05 * a.y.abs(),
        "rapier {a:?}, MuJoCo {b:?}"
    );
}

/// How far below the ground each loaded foot's sphere reaches, while Bolt walks [m].
struct Depth {
    feet: [usize; 2],
    radius: f64,
    depths: Vec<f64>,
}

impl gaitlab::headless::TickSink for Depth {
    fn tick(
        &mut self,
        _: &gaitlab::runner::Runner,
        tick: &gaitlab::runner::TickRecord,
    ) -> anyhow::Result<()> {
        let c = &tick.contacts;
        for (contact, link) in [(c.left, self.feet[0]), (c.right, self.feet[1])] {
            // Loaded: more than half of Bolt's weight.
            if tick.time > 1.0 && contact.is_some_and(|f| f.force.z > 10.0) {
                self.depths
                    .push(self.radius - tick.link_poses[link].translation.vector.z);
            }
        }
        Ok(())
    }
}

#[test]
fn a_loaded_foot_sinks_about_as_far_on_mujoco_as_on_rapier() {
    use gaitlab::sim::Engine;
    let model = RobotDescription::bolt().model;
    let sink = |engine| {
        let mut scenario = gaitlab::scenario::Scenario::load("walk-forward").unwrap();
        scenario.file.sim.engine = engine;
        let mut depth = Depth {
            feet: ["FL_FOOT", "FR_FOOT"].map(|f| model.link_index(f).unwrap()),
            radius: 0.016,
            depths: Vec::new(),
        };
        gaitlab::headless::run_scenario(&scenario, Some(3.0), &mut depth, false).unwrap();
        let mut d = depth.depths;
        assert!(d.len() > 1000, "{} loaded ticks", d.len());
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let (rapier, mujoco) = (sink(Engine::Rapier), sink(Engine::Mujoco));
    // Measured: 1.5 mm and 1.2 mm (MuJoCo's own solref of 0.02 s: 17.5 mm).
    for (name, d) in [("rapier", rapier), ("MuJoCo", mujoco)] {
        assert!((0.0005..0.003).contains(&d), "{name}'s foot sinks {d} m");
    }
    assert!((rapier - mujoco).abs() < 0.001, "{rapier} against {mujoco}");
}

#[test]
fn when_one_ball_expires_on_mujoco_the_others_fly_on_as_they_were() {
    let (robot, mut w) = floating(gaitlab::sim::Engine::Mujoco);
    let model = &robot.model;
    let v = nalgebra::Vector3::new(0.5, 0.0, 0.0);
    let b0 = nalgebra::Vector3::new(-3.0, 2.0, 1.0);
    w.throw_ball(nalgebra::Vector3::new(3.0, -2.0, 1.0), -v, 0.2, 0.05, 0.1)
        .unwrap();
    w.throw_ball(b0, v, 0.1, 0.02, 1.0).unwrap();
    for n in 1..=300 {
        w.step(model, &[0.0; 6]);
        let balls = w.balls();
        let (p, r) = *balls.last().unwrap();
        // Far from everything, the second ball flies straight on, before and after the first
        // one's removal (semi-implicit Euler: exact for a constant velocity).
        assert!(
            (p - (b0 + v * (n as f64 * 0.001))).norm() < 1e-9,
            "step {n}: {p:?}"
        );
        assert_eq!(r, 0.02);
        assert_eq!(balls.len(), if n <= 100 { 2 } else { 1 }, "step {n}");
    }
}

#[test]
fn a_ball_with_non_finite_or_non_positive_values_is_refused_on_both_engines() {
    for engine in [gaitlab::sim::Engine::Rapier, gaitlab::sim::Engine::Mujoco] {
        let (_, mut w) = world(on(engine), 0.5);
        let (p, v) = (
            nalgebra::Vector3::new(0.0, 1.0, 0.5),
            nalgebra::Vector3::y(),
        );
        let nan = nalgebra::Vector3::new(f64::NAN, 0.0, 0.0);
        for (from, velocity, mass, radius) in [
            (nan, v, 0.1, 0.03),
            (p, nan, 0.1, 0.03),
            (p, v, f64::INFINITY, 0.03),
            (p, v, 0.0, 0.03),
            (p, v, 0.1, -0.03),
        ] {
            let e = w.throw_ball(from, velocity, mass, radius, 1.0).unwrap_err();
            assert!(e.to_string().contains("ball."), "{engine:?}: {e}");
        }
        assert!(w.balls().is_empty());
    }
}

#[test]
fn beyond_the_terrains_patch_the_ground_is_flat_on_both_engines() {
    use gaitlab::sim::Engine;
    for engine in [Engine::Rapier, Engine::Mujoco] {
        let config = gaitlab::sim::SimConfig {
            terrain: Some(gaitlab::sim::TerrainConfig::Heightfield(
                gaitlab::sim::HeightfieldConfig {
                    amplitude: 0.03,
                    size: 4.0,
                    ..Default::default()
                },
            )),
            ..on(engine)
        };
        let (robot, mut w) = world(config, 0.5);
        // Outside the 4 m patch on every side, and one inside.
        let spots = [
            (3.0, 0.5),
            (-2.5, -1.0),
            (0.5, 2.6),
            (-1.0, -3.5),
            (1.3, 0.9),
        ];
        for &(x, y) in &spots {
            let from = nalgebra::Vector3::new(x, y, 0.2);
            w.throw_ball(from, nalgebra::Vector3::zeros(), 0.1, 0.02, 10.0)
                .unwrap();
        }
        for _ in 0..1000 {
            w.step(&robot.model, &[0.0; 6]);
        }
        let balls = w.balls();
        assert_eq!(balls.len(), spots.len(), "{engine:?}: a ball fell through");
        for (k, (p, r)) in balls.into_iter().enumerate() {
            let h = w.ground_height(p.x, p.y);
            assert!(
                (p.z - r - h).abs() < 0.004,
                "{engine:?}, ball {k} at {p:?}: ground {h}"
            );
            if k < 4 {
                assert_eq!(h, 0.0, "outside the patch");
            }
        }
    }
}
