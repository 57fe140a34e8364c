//! The viewer's session saved as a scenario and replayed headless, and its live recording.

use gaitlab::gait::{GaitParams, Preset};
use gaitlab::headless::{TickSink, run_scenario};
use gaitlab::runner::{Runner, TickRecord};
use gaitlab::scenario::{EventSpec, Scenario};
use gaitlab::viewer::{Command, Session};
use nalgebra::Vector3;
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The CoM at every tick.
#[derive(Default)]
struct ComTrack(Vec<Vector3<f64>>);

impl TickSink for ComTrack {
    fn tick(&mut self, _: &Runner, f: &TickRecord) -> anyhow::Result<()> {
        self.0.push(f.com.com);
        Ok(())
    }
}

fn run(s: &mut Session, until: f64, track: &mut ComTrack) {
    while s.time() < until - 1e-9 {
        let f = s.step().unwrap();
        assert!(f.fall.is_none(), "fell at {:.3} s", f.time);
        track.0.push(f.com.com);
    }
}

/// A session with every kind of change a user makes: a gait, stepper settings, a torque limit,
/// a click push off the link's origin, a spring drag with a changing force, and a ball.
fn tuned_session(track: &mut ComTrack) -> Session {
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    run(&mut s, 0.8, track);
    let gait = GaitParams {
        vx: 0.15,
        ..*s.runner().command()
    };
    s.apply(Command::SetGait(gait)).unwrap();
    run(&mut s, 1.6, track);
    let base = s.runner().link_poses()[0].translation.vector;
    s.apply(Command::Push {
        link: 0,
        point: base + Vector3::new(0.01, 0.02, 0.015),
        impulse: Vector3::new(0.1, -0.12, 0.0),
    })
    .unwrap();
    run(&mut s, 2.4, track);
    for k in 0..150 {
        let base = s.runner().link_poses()[0].translation.vector;
        s.apply(Command::Pull {
            link: 0,
            point: base + Vector3::new(0.0, 0.0, 0.02),
            force: Vector3::new(0.5, 2.0 * (0.04 * k as f64).sin(), 0.0),
        })
        .unwrap();
        track.0.push(s.step().unwrap().com.com);
    }
    run(&mut s, 3.0, track);
    let mut stepper = s.runner().config().controller.stepper;
    stepper.weights.dcm_offset = 800.0;
    s.apply(Command::SetStepper(stepper)).unwrap();
    s.apply(Command::SetTorqueLimit(2.5)).unwrap();
    run(&mut s, 3.5, track);
    // At 2.7 N·m less 0.2, after the drag and the scenario's own ball, a 3 m/s ball sits on the
    // edge of a fall (measured: 3.0 passed and 3.03 fell, before Bolt's feet were folded into
    // their shanks for rapier; after, 3.0 fell and 3.03 passed); 2.45-2.6 m/s all recover.
    s.apply(Command::Ball {
        direction: Vector3::new(0.0, -1.0, 0.0),
        speed: 2.5,
    })
    .unwrap();
    run(&mut s, 6.0, track);
    s
}

#[test]
fn a_saved_session_replays_headless_to_the_same_trajectory() {
    let mut viewer = ComTrack::default();
    let mut s = tuned_session(&mut viewer);
    let path = temp_dir("save").join("tuned.toml");
    s.apply(Command::SaveScenario(path.clone())).unwrap();

    let scenario = Scenario::load(path.to_str().unwrap()).unwrap();
    let file = &scenario.file;
    // The start as it was, and what changed since, in the order applied.
    assert_eq!(file.gait.preset, Preset::LipmWalking);
    let original = Scenario::load("walk-in-place").unwrap();
    assert_eq!(file.gait.params(), original.file.gait.params());
    assert_eq!(file.sim, original.file.sim);
    let kinds: Vec<&str> = file
        .events
        .iter()
        .map(|e| match e {
            EventSpec::SetGait { .. } => "set-gait",
            EventSpec::SetStepper { .. } => "set-stepper",
            EventSpec::SetTorqueLimit { .. } => "set-torque-limit",
            EventSpec::Push { .. } => "push",
            EventSpec::Ball { .. } => "ball",
        })
        .collect();
    assert_eq!(kinds[0], "set-gait");
    assert_eq!(kinds.iter().filter(|k| **k == "push").count(), 1 + 150);
    for k in ["set-stepper", "set-torque-limit"] {
        assert_eq!(kinds.iter().filter(|x| **x == k).count(), 1, "{k}");
    }
    // The scenario's own ball at 3 s fired too, and is kept with the user's.
    assert_eq!(kinds.iter().filter(|x| **x == "ball").count(), 2);
    assert_eq!(file.duration, s.time());
    let expected_speed = file.expect.speed.expect("a speed over the last 2 s");
    assert!(file.expect.no_fall);
    assert!(
        (expected_speed[0] - 0.15).abs() < 0.05,
        "{expected_speed:?}"
    );

    let mut replay = ComTrack::default();
    let summary = run_scenario(&scenario, None, &mut replay, false).unwrap();
    assert_eq!(replay.0.len(), viewer.0.len());
    let worst = viewer
        .0
        .iter()
        .zip(&replay.0)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    eprintln!(
        "replay: worst CoM difference {worst:e} m over {} ticks",
        viewer.0.len()
    );
    assert!(worst <= 1e-9, "the replay is {worst:e} m off the session");
    assert!(summary.passed(), "{:?}", summary.failures);
    assert_eq!(summary.mean_speed, expected_speed);
}

#[test]
fn saving_refuses_what_cannot_be_replayed_and_the_session_runs_on() {
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    let dir = temp_dir("save-errors");
    // Nothing has run yet.
    assert!(
        s.apply(Command::SaveScenario(dir.join("empty.toml")))
            .is_err()
    );
    s.run_until(0.3).unwrap();
    // A folder that does not exist.
    let err = s
        .apply(Command::SaveScenario(dir.join("no/such/dir/x.toml")))
        .unwrap_err();
    assert!(format!("{err:#}").contains("cannot write"), "{err:#}");
    s.run_until(0.5).unwrap();
    assert!(s.last_tick.as_ref().unwrap().fall.is_none());
    // A reset forgets what happened before it.
    s.apply(Command::Push {
        link: 0,
        point: s.runner().link_poses()[0].translation.vector,
        impulse: Vector3::new(0.05, 0.0, 0.0),
    })
    .unwrap();
    assert_eq!(s.history().len(), 1);
    s.apply(Command::Reset).unwrap();
    assert!(s.history().is_empty());
    // Loading a malformed file or a refused gait shows an error and keeps the session.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "duration = [").unwrap();
    let err = s
        .apply(Command::Load(bad.to_str().unwrap().into()))
        .unwrap_err();
    assert!(format!("{err:#}").contains("malformed"), "{err:#}");
    std::fs::write(
        &bad,
        "description = \"x\"\nduration = 1.0\n[gait]\npreset = \"lipm-walking\"\nstance_time = -0.2\n",
    )
    .unwrap();
    let err = s
        .apply(Command::Load(bad.to_str().unwrap().into()))
        .unwrap_err();
    assert!(format!("{err:#}").contains("[gait]"), "{err:#}");
    assert_eq!(s.scenario.name, "walk-in-place");
    s.run_until(0.2).unwrap();
}

#[test]
fn a_live_recording_holds_every_documented_entity_and_the_users_pushes() {
    let dir = temp_dir("live-rrd");
    let rrd = dir.join("live.rrd");
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.run_until(0.5).unwrap();
    s.apply(Command::StartRecording(rrd.clone())).unwrap();
    s.run_until(1.0).unwrap();
    let base = s.runner().link_poses()[0].translation.vector;
    s.apply(Command::Push {
        link: 0,
        point: base,
        impulse: Vector3::new(0.08, 0.0, 0.0),
    })
    .unwrap();
    s.run_until(1.5).unwrap();
    for _ in 0..50 {
        let base = s.runner().link_poses()[0].translation.vector;
        s.apply(Command::Pull {
            link: 0,
            point: base,
            force: Vector3::new(0.0, 2.0, 0.0),
        })
        .unwrap();
        s.step().unwrap();
    }
    s.run_until(2.5).unwrap();
    let (file, length) = s.recording().expect("recording");
    assert_eq!(file, rrd.as_path());
    assert!((length - 2.0).abs() < 1e-6, "{length}");
    s.apply(Command::StopRecording).unwrap();
    assert!(s.recording().is_none());

    let entities = gaitlab::record::recorded_entities(&rrd).unwrap();
    for e in gaitlab::record::paths::all(&s.runner().robot().model) {
        assert!(entities.contains_key(&format!("/{e}")), "{e} missing");
    }
    let events = gaitlab::record::recorded_events(&rrd).unwrap();
    assert!(
        events.iter().any(|e| e.starts_with("recording to")),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.starts_with("push base_link") && e.contains("click")),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| e == "spring drag on base_link"),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| e.starts_with("spring drag ended")),
        "{events:?}"
    );

    // rerun's own reader accepts the file (the CLI comes with `pip install rerun-sdk`, which
    // .ci/run installs).
    let out = std::process::Command::new("rerun")
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .expect("the rerun CLI (pip install rerun-sdk==0.36.3) must be on PATH");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success() && text.contains("1 file verified"),
        "{text}"
    );
}

#[test]
fn a_reset_closes_the_recording_and_says_so() {
    let rrd = temp_dir("reset-rrd").join("reset.rrd");
    let mut s = Session::new(Scenario::load("walk-in-place").unwrap()).unwrap();
    s.apply(Command::StartRecording(rrd.clone())).unwrap();
    s.run_until(0.3).unwrap();
    s.apply(Command::Reset).unwrap();
    assert!(s.recording().is_none());
    assert!(
        s.log
            .iter()
            .any(|(_, e)| e.contains("closed the recording"))
    );
    assert!(gaitlab::record::recorded_entities(&rrd).unwrap().len() > 10);
    // A file that cannot be created is refused and nothing records.
    assert!(
        s.apply(Command::StartRecording(rrd.join("not-a-dir/x.rrd")))
            .is_err()
    );
    assert!(s.recording().is_none());
}
