//! Terrain kinds: one description for the colliders, the map and the start; bad input refused.

use gaitlab::footholds::{Foothold, Footholds};
use gaitlab::robot::{RobotDescription, RobotState};
use gaitlab::runner::{Runner, RunnerError};
use gaitlab::scenario::Scenario;
use gaitlab::sim::{
    Sim, SimConfig, StairDirection, StairsConfig, Stone, StonesConfig, Terrain, TerrainConfig,
    TerrainError,
};
use nalgebra::{Isometry3, Vector2};

fn stairs(direction: StairDirection) -> TerrainConfig {
    TerrainConfig::Stairs(StairsConfig {
        direction,
        ..StairsConfig::default()
    })
}

fn stones() -> TerrainConfig {
    TerrainConfig::Stones(StonesConfig::default())
}

fn build(config: &TerrainConfig) -> Result<Terrain, TerrainError> {
    Terrain::build(config, 0.02)
}

#[test]
fn stairs_rise_by_their_rise_at_every_tread() {
    for (direction, sign) in [(StairDirection::Up, 1.0), (StairDirection::Down, -1.0)] {
        let c = StairsConfig::default();
        let t = build(&stairs(direction)).unwrap();
        assert_eq!(t.height_at(c.start - 0.01, 0.3), 0.0);
        for i in 0..c.count {
            let x = c.start + (i as f64 + 0.5) * c.tread;
            let want = sign * (i + 1) as f64 * c.rise;
            assert!((t.height_at(x, -0.7) - want).abs() < 1e-12, "tread {i}");
        }
        // A landing at the last step's height follows.
        let far = c.start + c.count as f64 * c.tread + 2.0;
        assert!((t.height_at(far, 0.0) - sign * c.count as f64 * c.rise).abs() < 1e-12);
        let map = t.footholds().expect("stairs have footholds");
        assert_eq!(map.regions().len(), c.count + 2, "approach, steps, landing");
    }
}

#[test]
fn generated_stones_lie_apart_by_their_gaps_over_a_pit() {
    let c = StonesConfig::default();
    let t = build(&stones()).unwrap();
    let list = c.stones();
    assert_eq!(
        list.len(),
        c.count + 2,
        "start platform, stones, end platform"
    );
    for w in list.windows(2) {
        let gap = (w[1].centre[0] - 0.5 * w[1].size[0]) - (w[0].centre[0] + 0.5 * w[0].size[0]);
        assert!(
            gap >= c.gap[0] - 1e-12 && gap <= c.gap[1] + 1e-12,
            "gap {gap}"
        );
        let mid = w[0].centre[0] + 0.5 * w[0].size[0] + 0.5 * gap;
        assert!(
            (t.height_at(mid, 0.0) + c.pit).abs() < 1e-12,
            "a gap is the pit"
        );
    }
    for s in &list[1..list.len() - 1] {
        assert!(s.height.abs() <= c.jitter);
        assert!((t.height_at(s.centre[0], s.centre[1]) - s.height).abs() < 1e-12);
    }
    let map = t.footholds().unwrap();
    assert_eq!(map.regions().len(), list.len(), "every stone, not the pit");
    assert!(
        map.containing(&Vector2::new(0.0, 0.05), 0.02, 0.0)
            .is_some()
    );
}

#[test]
fn rapiers_colliders_are_the_terrains_surfaces() {
    // From x = 0 rapier's frame stays; from x = 2.6 the floating origin moves it by 3 m in the
    // first step, and the terrain must move with it.
    for x0 in [0.0, 2.6] {
        colliders_are_the_terrains_surfaces(x0);
    }
}

fn colliders_are_the_terrains_surfaces(x0: f64) {
    let state = RobotState::at_rest(Isometry3::translation(x0, 0.0, 2.0), vec![0.0; 6]);
    for terrain in [
        stairs(StairDirection::Up),
        stairs(StairDirection::Down),
        stones(),
    ] {
        let config = SimConfig {
            terrain: Some(terrain.clone()),
            gravity: 0.0,
            ..SimConfig::default()
        };
        let robot = RobotDescription::bolt();
        let mut sim = Sim::new(&robot, config, &state, "FL_FOOT", "FR_FOOT").unwrap();
        sim.step(&robot.model, &[0.0; 6]);
        sim.step(&robot.model, &[0.0; 6]);
        assert_eq!(sim.origin().x, x0.round());
        let t = sim.terrain().unwrap().clone();
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            // Points along the course, off the edges by a millimetre or more.
            let x = -0.3 + 3.3 * (k as f64 + 0.37) / 400.0;
            let y = -0.15 + 0.3 * ((k * 7) % 400) as f64 / 400.0;
            let want = t.height_at(x, y);
            let near_edge = t.blocks.iter().any(|b| {
                (x - b.centre[0]).abs() - b.half[0] > -1e-3
                    && (x - b.centre[0]).abs() - b.half[0] < 1e-3
            });
            if near_edge {
                continue;
            }
            let got = sim.ground_height_by_ray(x, y).expect("ground everywhere");
            worst = worst.max((got - want).abs());
        }
        assert!(
            worst < 1e-4,
            "{terrain:?}, robot at x = {x0}: rapier's ground is {worst} m off"
        );
    }
}

#[test]
fn a_scenario_file_reads_every_kind_and_a_table_without_one_is_a_heightfield() {
    let read = |terrain: &str| {
        Scenario::parse(
            &format!(
                "description = \"t\"\nduration = 1.0\n[gait]\npreset = \"lipm-walking\"\n[sim]\nterrain = {terrain}\n"
            ),
            "t",
        )
        .map(|s| s.runner_config().sim.terrain)
    };
    assert!(matches!(
        read("{ amplitude = 0.01 }").unwrap(),
        Some(TerrainConfig::Heightfield(h)) if h.amplitude == 0.01
    ));
    assert!(matches!(
        read("{ kind = \"stairs\", rise = 0.02, direction = \"down\" }").unwrap(),
        Some(TerrainConfig::Stairs(s)) if s.rise == 0.02 && s.direction == StairDirection::Down
    ));
    let listed = read(
        "{ kind = \"stones\", stones = [{ centre = [0.0, 0.0], size = [0.4, 0.4], height = 0.0 }] }",
    );
    assert!(
        matches!(listed.unwrap(), Some(TerrainConfig::Stones(s)) if s.stones.as_ref().is_some_and(|l| l.len() == 1))
    );
    for bad in [
        "{ kind = \"lava\" }",
        "{ kind = \"stairs\", treads = 0.2 }",
        "{ kind = \"stones\", stones = [{ centre = [0.0, 0.0] }] }",
    ] {
        let err = read(bad).expect_err(bad);
        assert!(format!("{err:#}").contains("terrain"), "{bad}: {err:#}");
    }
}

#[test]
fn bad_terrains_are_refused_with_the_reason_and_nothing_is_built() {
    let refused = |t: TerrainConfig| {
        let config = SimConfig {
            terrain: Some(t),
            ..SimConfig::default()
        };
        let robot = RobotDescription::bolt();
        let state = RobotState::at_rest(Isometry3::translation(0.0, 0.0, 0.5), vec![0.0; 6]);
        let err = Sim::new(&robot, config, &state, "FL_FOOT", "FR_FOOT")
            .err()
            .expect("refused");
        err.to_string()
    };
    for tread in [0.0, -0.1] {
        let e = refused(TerrainConfig::Stairs(StairsConfig {
            tread,
            ..StairsConfig::default()
        }));
        assert!(e.contains("terrain.tread") && e.contains("(0, 5] m"), "{e}");
    }
    let stone = |x: f64| Stone {
        centre: [x, 0.0],
        size: [0.3, 0.3],
        height: 0.0,
    };
    let e = refused(TerrainConfig::Stones(StonesConfig {
        stones: Some(vec![stone(0.0), stone(0.5), stone(0.7)]),
        ..StonesConfig::default()
    }));
    assert!(e.contains("stones 1 and 2 overlap"), "{e}");
    let e = refused(TerrainConfig::Stones(StonesConfig {
        stones: Some(Vec::new()),
        ..StonesConfig::default()
    }));
    assert!(e.contains("stone list is empty"), "{e}");
    // The same errors, typed.
    assert!(matches!(
        build(&TerrainConfig::Stones(StonesConfig {
            stones: Some(Vec::new()),
            ..StonesConfig::default()
        })),
        Err(TerrainError::NoStones)
    ));
}

/// A single square stone of side `size` [m], its top `height` above the pit's floor [m].
fn one_stone(centre: [f64; 2], size: f64, height: f64) -> TerrainConfig {
    TerrainConfig::Stones(StonesConfig {
        stones: Some(vec![Stone {
            centre,
            size: [size, size],
            height,
        }]),
        ..StonesConfig::default()
    })
}

#[test]
fn a_run_whose_start_is_on_no_foothold_is_refused() {
    let mut config = Scenario::load("walk-in-place").unwrap().runner_config();
    config.sim.terrain = Some(one_stone([1.0, 0.0], 0.3, 0.0));
    let err = Runner::new(RobotDescription::bolt(), config.clone())
        .err()
        .expect("refused");
    assert!(matches!(err, RunnerError::StartOffFoothold { .. }), "{err}");
    assert!(err.to_string().contains("on no foothold"), "{err}");
    // A stone under both feet, raised: the robot starts on it, at its height.
    config.sim.terrain = Some(one_stone([0.0, 0.0], 0.4, 0.05));
    let runner = Runner::new(RobotDescription::bolt(), config).unwrap();
    let base = runner.sim().measure(&runner.robot().model).world_T_base;
    assert!(base.translation.z > 0.05 + 0.25, "{}", base.translation.z);
}

#[test]
fn a_map_refuses_no_regions_and_non_convex_ones() {
    assert!(Footholds::new(Vec::new()).is_err());
    let bowtie = Foothold {
        corners: vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, 1.0),
        ],
        height: 0.0,
    };
    assert!(Footholds::new(vec![bowtie]).is_err());
    let square = Foothold::rectangle(Vector2::zeros(), Vector2::new(0.5, 0.5), 0.1);
    let map = Footholds::new(vec![square]).unwrap();
    assert!(map.regions()[0].contains(&Vector2::new(0.4, 0.4), 0.1, 0.0));
    assert!(!map.regions()[0].contains(&Vector2::new(0.45, 0.0), 0.1, 0.0));
}

#[test]
fn a_recording_on_stairs_holds_the_steps_and_the_footholds_tried_and_chosen() {
    use gaitlab::headless::run_scenario;
    use gaitlab::record::{Recorder, paths};
    let dir = std::env::temp_dir().join(format!("gaitlab-stairs-rrd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("stairs.rrd");
    let scenario = Scenario::load("stairs-up").unwrap();
    let model = RobotDescription::bolt().model;
    let mut recorder = Recorder::create(&rrd, &model, 10).unwrap();
    run_scenario(&scenario, Some(1.0), &mut recorder, false).unwrap();
    recorder.finish().unwrap();
    let entities = gaitlab::record::recorded_entities(&rrd).unwrap();
    // Everything of a plain recording but the events (this run has none), and the terrain.
    let plain = paths::all(&model).into_iter().filter(|e| e != "events");
    for e in paths::terrain().into_iter().chain(plain) {
        assert!(entities.contains_key(&format!("/{e}")), "{e} missing");
    }
    // Flat ground records none of them.
    let flat = dir.join("flat.rrd");
    let mut recorder = Recorder::create(&flat, &model, 10).unwrap();
    run_scenario(
        &Scenario::load("walk-in-place").unwrap(),
        Some(0.3),
        &mut recorder,
        false,
    )
    .unwrap();
    recorder.finish().unwrap();
    let entities = gaitlab::record::recorded_entities(&flat).unwrap();
    assert!(
        paths::terrain()
            .iter()
            .all(|e| !entities.contains_key(&format!("/{e}")))
    );
}
