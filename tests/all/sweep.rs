//! Sweeps: the push envelope and the gait map, their determinism over threads and shards,
//! resume, merge, bad input, the pictures; and a real one-node Slurm cluster running a job
//! array of shards.

use gaitlab::scenario::Scenario;
use gaitlab::sweep::gait::GaitSweepSpec;
use gaitlab::sweep::push::{Model, PushSpec};
use gaitlab::sweep::{Range, RunOptions, Shard, SweepSpec, merge, run, without_timings};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn push_spec(scenario: &str, model: Model, directions: usize, phases: usize) -> PushSpec {
    let s = Scenario::load(scenario).unwrap();
    PushSpec {
        scenario: scenario.into(),
        scenario_toml: toml::to_string(&s.file).unwrap(),
        model,
        directions,
        phases,
        steps: 1,
        max_impulse: 1.5,
        resolution: 0.25,
        after: None,
        window: 3.0,
    }
}

fn options(threads: usize, shard: Shard, resume: bool) -> RunOptions {
    RunOptions {
        threads: Some(threads),
        shard,
        resume,
        progress: false,
    }
}

fn merged(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("sweep.json")).unwrap();
    without_timings(&serde_json::from_str(&text).unwrap())
}

#[test]
fn the_robot_recovers_small_pushes_and_falls_past_its_envelope() {
    // Walking in place at 2.7 N·m, pushed to the left at the touchdown: the search must find a
    // boundary strictly inside the range, and every smaller impulse must have been recovered.
    let mut spec = push_spec("walk-in-place", Model::Robot, 4, 1);
    spec.max_impulse = 1.2;
    spec.resolution = 0.3;
    let dir = temp_dir("robot");
    let report = run(
        &SweepSpec::Push(spec),
        &dir,
        &options(2, Shard::default(), false),
    )
    .unwrap();
    assert!(report.complete);
    let m = merged(&dir);
    let left = &m["cells"][1];
    assert_eq!(left["direction_deg"], 90.0);
    let text = std::fs::read_to_string(dir.join("sweep.json")).unwrap();
    let typed: gaitlab::sweep::Merged = serde_json::from_str(&text).unwrap();
    let cells = typed.push_cells().unwrap();
    assert_eq!((cells[1].index, cells[1].cell.direction_deg), (1, 90.0));
    assert_eq!(cells[1].cell.part, gaitlab::sweep::push::Part::Stance);
    let max = left["max_impulse"].as_f64().unwrap();
    assert!((0.3..1.2).contains(&max), "{left}");
    assert_eq!(left["beyond_range"], false);
    let trials = left["trials"].as_array().unwrap();
    let failed = trials
        .iter()
        .find(|t| t["recovered"] == false)
        .expect("a push it does not recover");
    assert!(
        failed["why"].as_str().unwrap().starts_with("fell"),
        "{failed}"
    );
    assert!(failed["impulse"].as_f64().unwrap() > max);
    // Δv is the impulse over Bolt's mass.
    let dv = left["max_dv"].as_f64().unwrap();
    assert!((dv - max / 1.25387789).abs() < 1e-6, "{dv}");
    let png = std::fs::read(dir.join("push-envelope.png")).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (900, 900));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4);
    // The summary beside it names the smallest Δv of the cells.
    let smallest = cells
        .iter()
        .map(|c| c.cell.max_dv)
        .fold(f64::INFINITY, f64::min);
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    assert!(
        summary.starts_with(&format!("push envelope   minimum Δv {smallest:.2} m/s")),
        "{summary}"
    );
    // Side by side with the template model's sweep of the same cells.
    let read = |d: &Path| -> gaitlab::sweep::Merged {
        serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap()
    };
    let mut template = push_spec("walk-in-place", Model::Template, 4, 1);
    template.max_impulse = 1.2;
    template.resolution = 0.3;
    let tdir = temp_dir("robot-template");
    run(
        &SweepSpec::Push(template),
        &tdir,
        &options(2, Shard::default(), false),
    )
    .unwrap();
    let svg = gaitlab::sweep::plot::compare(&read(&dir), &read(&tdir)).unwrap();
    assert!(svg.contains("template: minimum over the phases"), "{svg}");
    assert!(svg.contains("(robot on rapier) against template"), "{svg}");
    assert!(!gaitlab::sweep::plot::rasterise(&svg).unwrap().is_empty());
    assert!(csv.starts_with("index,direction_deg,phase,part,push_time,max_impulse,max_dv"));
}

#[test]
fn robot_cells_are_the_same_on_one_and_two_threads() {
    let mut spec = push_spec("walk-in-place", Model::Robot, 2, 1);
    spec.max_impulse = 0.6;
    spec.resolution = 0.3;
    let spec = SweepSpec::Push(spec);
    let (one, two) = (temp_dir("robot-1"), temp_dir("robot-2"));
    run(&spec, &one, &options(1, Shard::default(), false)).unwrap();
    run(&spec, &two, &options(2, Shard::default(), false)).unwrap();
    assert_eq!(merged(&one), merged(&two));
}

#[test]
fn a_sweep_gives_the_same_cells_on_any_threads_and_shards_and_resumes() {
    let spec = SweepSpec::Push(push_spec("walk-in-place", Model::Template, 3, 2));
    let one = temp_dir("one-thread");
    run(&spec, &one, &options(1, Shard::default(), false)).unwrap();
    let two = temp_dir("two-threads");
    run(&spec, &two, &options(2, Shard::default(), false)).unwrap();
    assert_eq!(merged(&one), merged(&two));

    // Two shards in their own folders, merged elsewhere.
    let (a, b, out) = (temp_dir("shard-a"), temp_dir("shard-b"), temp_dir("merged"));
    let ra = run(&spec, &a, &options(1, "0/2".parse().unwrap(), false)).unwrap();
    assert!(!ra.complete && ra.ran == 3);
    let err = merge(std::slice::from_ref(&a), &out).unwrap_err();
    assert!(format!("{err:#}").contains("cells are missing"), "{err:#}");
    run(&spec, &b, &options(1, "1/2".parse().unwrap(), false)).unwrap();
    merge(&[a.clone(), b.clone()], &out).unwrap();
    assert_eq!(merged(&out), merged(&one));
    assert!(out.join("push-envelope.png").exists() && out.join("sweep.csv").exists());

    // The same folder again: refused without --resume, then only the missing cells run; a cell
    // file cut short by a crash counts as missing.
    let err = run(&spec, &a, &options(1, Shard::default(), false)).unwrap_err();
    assert!(format!("{err:#}").contains("--resume"), "{err:#}");
    let cut = a.join("cells/cell-00000.json");
    let text = std::fs::read_to_string(&cut).unwrap();
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let resumed = run(&spec, &a, &options(2, Shard::default(), true)).unwrap();
    assert_eq!((resumed.ran, resumed.skipped), (4, 2));
    assert!(resumed.complete);
    assert_eq!(merged(&a), merged(&one));
    // A folder that holds another sweep is refused, and keeps what it holds.
    let other = SweepSpec::Push(push_spec("walk-in-place", Model::Template, 2, 1));
    let err = run(&other, &a, &options(1, Shard::default(), true)).unwrap_err();
    assert!(format!("{err:#}").contains("another sweep"), "{err:#}");
    assert_eq!(merged(&a), merged(&one));
    // So is merging into one.
    let other_dir = temp_dir("other");
    run(&other, &other_dir, &options(2, Shard::default(), false)).unwrap();
    let err = merge(&[a.clone(), b.clone()], &other_dir).unwrap_err();
    assert!(format!("{err:#}").contains("another sweep"), "{err:#}");
}

#[test]
fn bad_sweeps_are_refused_with_the_reason() {
    let dir = temp_dir("bad");
    let mut bad = push_spec("walk-in-place", Model::Template, 0, 1);
    let check = |spec: &PushSpec, needle: &str| {
        let err = run(
            &SweepSpec::Push(spec.clone()),
            &dir,
            &options(1, Shard::default(), false),
        )
        .unwrap_err();
        assert!(format!("{err:#}").contains(needle), "{err:#}");
    };
    check(&bad, "--directions");
    bad.directions = 2;
    bad.max_impulse = f64::NAN;
    check(&bad, "--max-impulse");
    bad.max_impulse = 1.0;
    bad.steps = 0;
    check(&bad, "--steps must be 1 to 4");
    bad.steps = 5;
    check(&bad, "--steps must be 1 to 4, not 5");
    bad.steps = 1;
    bad.scenario_toml = "duration = [".into();
    check(&bad, "malformed");
    assert!(!dir.exists(), "nothing written for a refused sweep");
    for (text, needle) in [
        ("0:1:0", "empty"),
        ("0:nan:3", "not finite"),
        ("1:2", "neither"),
        ("1:x:2", "not a number"),
    ] {
        let err = text.parse::<Range>().unwrap_err();
        assert!(err.contains(needle), "{text}: {err}");
    }
    for text in ["2/2", "1", "a/b", "0/0"] {
        assert!(text.parse::<Shard>().is_err(), "{text}");
    }
    let mut not_empty = temp_dir("not-empty");
    std::fs::create_dir_all(&not_empty).unwrap();
    std::fs::write(not_empty.join("notes.txt"), "mine").unwrap();
    let spec = SweepSpec::Push(push_spec("walk-in-place", Model::Template, 1, 1));
    let err = run(&spec, &not_empty, &options(1, Shard::default(), false)).unwrap_err();
    assert!(format!("{err:#}").contains("not empty"), "{err:#}");
    not_empty.push("notes.txt");
    assert_eq!(std::fs::read_to_string(&not_empty).unwrap(), "mine");
}

/// A nominal-only gait map over `omega` and `vx` (ranges as the CLI writes them), Ts 0.2, at
/// 2.7 N·m.
fn nominal_gait_spec(omega: &str, vx: &str) -> GaitSweepSpec {
    let range = |s: &str| s.parse::<Range>().unwrap();
    GaitSweepSpec {
        omega: range(omega),
        stance_time: range("0.2"),
        vx: range(vx),
        vy: range("0"),
        com_height: 0.3,
        pelvis_width: gaitlab::gait::Preset::LipmWalking.gait().pelvis_width,
        mode: None,
        stepper: Default::default(),
        torque_limit: 2.7,
        capability: Default::default(),
        switch_at: 1.0,
        run_for: 4.0,
        nominal_only: true,
        engine: Default::default(),
    }
}

#[test]
fn the_gait_map_names_the_refusing_bound_and_runs_the_accepted_gaits() {
    let range = |s: &str| s.parse::<Range>().unwrap();
    // Nominal only: a fast grid over ω and vx, with refusals by the gait and by the stepper.
    let spec = nominal_gait_spec("4:10:4", "0:1.5:4");
    let dir = temp_dir("gait-nominal");
    run(
        &SweepSpec::Gait(Box::new(spec.clone())),
        &dir,
        &options(2, Shard::default(), false),
    )
    .unwrap();
    let m = merged(&dir);
    let cells = m["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 16);
    let refused: Vec<&str> = cells.iter().filter_map(|c| c["refused"].as_str()).collect();
    assert!(!refused.is_empty(), "1.5 m/s steps are out of bounds");
    assert!(
        refused.iter().all(|r| r.starts_with("stepper:")
            || r.starts_with("gait:")
            || r.starts_with("robot:"))
    );
    // A refusal for the robot's limits says so in its own field too.
    for c in cells {
        let robot = c["refused"]
            .as_str()
            .is_some_and(|r| r.starts_with("robot:"));
        assert_eq!(robot, c["robot"].is_string(), "{c}");
    }
    assert!(
        cells.iter().any(|c| c["outcome"] == "nominal"),
        "walking in place is accepted"
    );
    assert!(dir.join("gait-map-0.png").exists());

    // Two closed-loop cells: LIPM walking in place and at 0.3 m/s both walk.
    let run_spec = GaitSweepSpec {
        omega: range("5.718"),
        vx: range("0:0.3:2"),
        nominal_only: false,
        ..spec
    };
    let dir = temp_dir("gait-run");
    run(
        &SweepSpec::Gait(Box::new(run_spec)),
        &dir,
        &options(2, Shard::default(), false),
    )
    .unwrap();
    let m = merged(&dir);
    for c in m["cells"].as_array().unwrap() {
        assert_eq!(c["outcome"], "walks", "{c}");
        assert!(c["run"]["speed_error"].as_f64().unwrap() < 0.05, "{c}");
        assert!(c["run"]["peak_torque"].as_f64().unwrap() <= 2.7 + 1e-9);
    }
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().contains("\"walks\""), "{csv}");
    // Read back as typed cells, as the explorer and the pictures read them.
    let text = std::fs::read_to_string(dir.join("sweep.json")).unwrap();
    let typed: gaitlab::sweep::Merged = serde_json::from_str(&text).unwrap();
    let cells = typed.gait_cells().unwrap();
    assert_eq!(cells.len(), 2);
    for c in &cells {
        assert_eq!(c.cell.outcome, gaitlab::sweep::gait::Outcome::Walks);
        assert!(c.cell.run.as_ref().unwrap().speed_error < 0.05);
    }
    assert!(
        typed.push_cells().is_err(),
        "a gait map's cells are not push cells"
    );
}

/// A one-node Slurm cluster in a temporary folder: munged on its own key and socket, slurmctld
/// and slurmd on their own ports. Dropping it stops the daemons by the pids in their pid files.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: PathBuf) -> Self {
        use std::os::unix::fs::PermissionsExt;
        use std::process::Command;
        for tool in ["munged", "slurmctld", "slurmd", "sbatch", "sinfo"] {
            let found = Command::new("sh")
                .args([
                    "-c",
                    &format!("command -v {tool} || test -x /usr/sbin/{tool}"),
                ])
                .output()
                .is_ok_and(|o| o.status.success());
            assert!(
                found,
                "{tool} is missing: apt install slurmctld slurmd slurm-client munge (.ci/run does)"
            );
        }
        std::fs::create_dir_all(dir.join("state")).unwrap();
        std::fs::create_dir_all(dir.join("spool")).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        let cluster = Cluster { dir: dir.clone() };
        let key: Vec<u8> = (0..1024u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 ^ std::process::id() as u8)
            .collect();
        let key_file = dir.join("munge.key");
        std::fs::write(&key_file, key).unwrap();
        std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o400)).unwrap();
        let d = dir.display();
        let status = Command::new("/usr/sbin/munged")
            .arg("--force")
            .arg(format!("--key-file={d}/munge.key"))
            .arg(format!("--socket={d}/munge.sock"))
            .arg(format!("--pid-file={d}/munged.pid"))
            .arg(format!("--log-file={d}/munged.log"))
            .arg(format!("--seed-file={d}/munged.seed"))
            .status()
            .unwrap();
        assert!(status.success(), "munged did not start");
        let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout)
            .unwrap()
            .trim()
            .to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        // Ports of their own, so that a cluster already on this machine is left alone.
        let port = 20000 + std::process::id() % 20000;
        let conf = format!(
            "ClusterName=gaitlab\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nAuthInfo=socket={d}/munge.sock\nCredType=cred/munge\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             SlurmctldPort={port}\nSlurmdPort={}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nReturnToService=2\n\
             MpiDefault=none\nJobCompType=jobcomp/none\n\
             NodeName={host} CPUs={cpus} State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            port + 1
        );
        std::fs::write(dir.join("slurm.conf"), conf).unwrap();
        for daemon in ["/usr/sbin/slurmctld", "/usr/sbin/slurmd"] {
            let status = Command::new(daemon)
                .arg("-f")
                .arg(dir.join("slurm.conf"))
                .status()
                .unwrap();
            assert!(status.success(), "{daemon} did not start; see {d}");
        }
        // The node reports idle within seconds.
        let idle = (0..100).any(|_| {
            std::thread::sleep(std::time::Duration::from_millis(200));
            cluster
                .client("sinfo")
                .args(["-h", "-o", "%t"])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("idle"))
        });
        assert!(idle, "the node never came up; see {d}/slurmd.log");
        cluster
    }

    fn client(&self, tool: &str) -> std::process::Command {
        let mut c = std::process::Command::new(tool);
        c.env("SLURM_CONF", self.dir.join("slurm.conf"));
        c
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for daemon in ["slurmd", "slurmctld", "munged"] {
            if let Ok(pid) = std::fs::read_to_string(self.dir.join(format!("{daemon}.pid"))) {
                let _ = std::process::Command::new("kill").arg(pid.trim()).status();
            }
        }
    }
}

#[test]
fn a_slurm_job_array_of_shards_merges_to_the_single_process_sweep() {
    let root = temp_dir("slurm");
    let cluster = Cluster::start(root.join("cluster"));
    let out = root.join("out");
    let args = [
        "--scenario",
        "walk-in-place",
        "--model",
        "template",
        "--directions",
        "4",
        "--phases",
        "2",
        "--max-impulse",
        "1.5",
        "--resolution",
        "0.25",
    ];
    // The repository's job script, one shard per task of a 4-task array.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/sweep.sbatch");
    let status = cluster
        .client("sbatch")
        .arg("--wait")
        .arg("--array=0-3")
        .arg("--time=10")
        .arg(format!("--output={}/task-%a.log", root.display()))
        .arg(&script)
        .arg(&out)
        .arg("push")
        .args(args)
        .env("GAITLAB", env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(&root)
        .status()
        .unwrap();
    let logs: String = (0..4)
        .map(|k| std::fs::read_to_string(root.join(format!("task-{k}.log"))).unwrap_or_default())
        .collect();
    assert!(status.success(), "the job array failed:\n{logs}");
    let shards: Vec<PathBuf> = (0..4).map(|k| out.join(format!("shard-{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let cells = std::fs::read_dir(s.join("cells")).unwrap().count();
        assert_eq!(cells, 2, "shard {k} ran cells {k} and {}", k + 4);
    }
    merge(&shards, &out).unwrap();

    let single = root.join("single");
    let spec = SweepSpec::Push(push_spec("walk-in-place", Model::Template, 4, 2));
    run(&spec, &single, &options(2, Shard::default(), false)).unwrap();
    assert_eq!(merged(&out), merged(&single));
    drop(cluster);
}

/// A gait cell as an earlier version wrote it (`flight_time` for the ballistic time), from a
/// run with no complete step in its window (a NaN flight, written as null), reads back typed.
#[test]
fn typed_gait_cells_read_nan_and_earlier_files() {
    let json = serde_json::json!({
        "index": 3, "wall_s": 1.5, "omega": 10.0, "stance_time": 0.2, "vx": 0.0, "vy": 0.0,
        "outcome": "falls", "refused": null,
        "nominal": {"mode": "running", "flight_time": 0.15, "step_length": 0.0, "step_width": 0.1},
        "run": {"fell": true, "speed_error": 0.4, "flight_time": null, "peak_torque": 2.7,
                "torque_limit": 2.7, "constraint_angle_p95_deg": null,
                "constraint_magnitude_p95": null, "summary": {}}
    });
    let r: gaitlab::sweep::Record<gaitlab::sweep::gait::GaitCell> =
        gaitlab::sweep::record(&json).unwrap();
    assert_eq!(r.index, 3);
    assert_eq!(r.cell.outcome, gaitlab::sweep::gait::Outcome::Falls);
    assert_eq!(r.cell.nominal.unwrap().ballistic_time, 0.15);
    let run = r.cell.run.unwrap();
    assert!(run.flight_time.is_nan() && run.summary.is_none());
    // An outcome the files never hold is refused, not read as something else.
    let mut bad = json.clone();
    bad["outcome"] = "flies".into();
    assert!(gaitlab::sweep::record::<gaitlab::sweep::gait::GaitCell>(&bad).is_err());
}

/// The names the pictures and the explorer print are the ones the files hold.
#[test]
fn outcome_and_part_names_are_their_file_names() {
    use gaitlab::sweep::gait::Outcome;
    use gaitlab::sweep::push::Part;
    for o in Outcome::ALL {
        assert_eq!(serde_json::to_value(o).unwrap(), o.name());
        assert_eq!(o.to_string(), o.name());
    }
    for p in [Part::Stance, Part::Ballistic] {
        assert_eq!(serde_json::to_value(p).unwrap(), p.to_string());
    }
}

#[test]
fn the_template_keeps_the_papers_bounds_and_its_envelope() {
    // The point mass swings no leg: its shortest stance is the paper's 0.05 s, not the robot's
    // 0.08 s. Pushed in any of eight directions at mid-stance, LIPM walking recovers the paper's
    // model's 2.5 m/s (measured 2.51 toward the stance foot's side, 1.56 m/s with the robot's
    // floor), and the paper's running 2.2 m/s (2.27 measured, toward the stance foot's side).
    let lipm = Scenario::load("walk-in-place").unwrap();
    let walking = mid_stance_envelope(&lipm, 2, 0.5);
    assert!(walking >= 2.5, "LIPM walking: {walking} m/s");
    // run-in-place with the paper's running gait (ω 10.18, Ts 0.1, Tf ≈ 0.2 s): mid-stance is
    // a sixth of the step.
    let text = std::fs::read_to_string("assets/scenarios/run-in-place.toml").unwrap();
    let paper = text.replace("preset = \"running\"", "preset = \"paper-running\"");
    assert_ne!(paper, text);
    let running = Scenario::parse(&paper, "paper-run-in-place").unwrap();
    let running = mid_stance_envelope(&running, 6, 1.0 / 6.0);
    assert!(running >= 2.2, "the paper's running: {running} m/s");
}

/// The template's smallest recovered push [m/s] over eight directions at `phase` of the step,
/// from a sweep over `phases` phases.
fn mid_stance_envelope(scenario: &Scenario, phases: usize, phase: f64) -> f64 {
    let mut spec = push_spec("walk-in-place", Model::Template, 8, phases);
    spec.scenario = scenario.name.clone();
    spec.scenario_toml = toml::to_string(&scenario.file).unwrap();
    spec.max_impulse = 3.6;
    spec.resolution = 0.15;
    let dir = temp_dir(&format!("template-envelope-{}", scenario.name));
    run(
        &SweepSpec::Push(spec),
        &dir,
        &options(2, Shard::default(), false),
    )
    .unwrap();
    let m = merged(&dir);
    let at: Vec<(f64, &str)> = m["cells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| (c["phase"].as_f64().unwrap() - phase).abs() < 1e-6)
        .map(|c| (c["max_dv"].as_f64().unwrap(), c["part"].as_str().unwrap()))
        .collect();
    assert_eq!(at.len(), 8, "{}", scenario.name);
    assert!(at.iter().all(|(_, part)| *part == "stance"), "{at:?}");
    at.iter().map(|(dv, _)| *dv).fold(f64::INFINITY, f64::min)
}

#[test]
fn a_gait_map_refuses_cells_beyond_the_robot_only_when_the_capability_enforces() {
    // ω 9.6 at Ts 0.2: within the paper's bounds, beyond Bolt's knees.
    let spec = |enforce: bool| GaitSweepSpec {
        capability: gaitlab::robot::CapabilityConfig {
            enforce,
            ..Default::default()
        },
        ..nominal_gait_spec("9.6", "0")
    };
    for enforce in [true, false] {
        let dir = temp_dir(if enforce {
            "gait-robot-on"
        } else {
            "gait-robot-off"
        });
        run(
            &SweepSpec::Gait(Box::new(spec(enforce))),
            &dir,
            &options(1, Shard::default(), false),
        )
        .unwrap();
        let m = merged(&dir);
        let cell = &m["cells"][0];
        assert!(
            cell["robot"].as_str().unwrap().contains("_KFE needs"),
            "{cell}"
        );
        assert_eq!(cell["robot_limit"], "torque", "{cell}");
        let expected = if enforce { "refused" } else { "nominal" };
        assert_eq!(cell["outcome"], expected, "{cell}");
    }
}

#[test]
fn the_summary_gives_the_envelopes_and_the_maps_figures() {
    use gaitlab::sweep::summary::{GaitSummary, PushSummary};
    use serde_json::json;
    let push = |index: usize, dv: f64, holes: &[f64], beyond: bool| {
        serde_json::from_value(json!({
            "index": index, "wall_s": 1.0, "direction_deg": 45.0 * index as f64,
            "phase": 0.25, "part": "stance", "push_time": 2.0, "max_impulse": dv * 1.25,
            "max_dv": dv, "beyond_range": beyond, "holes": holes, "trials_run": 3, "trials": []
        }))
        .unwrap()
    };
    let cells = vec![
        push(0, 1.0, &[0.9], false),
        push(1, 0.5, &[], false),
        push(2, 1.5, &[1.2, 0.6], false),
        push(3, 2.0, &[], true),
    ];
    let s = PushSummary::of(&cells).unwrap();
    assert_eq!(s.minimum, (0.5, 45.0, 0.25, "stance".to_string()));
    assert_eq!((s.median, s.mean), (1.25, 1.25));
    assert_eq!(
        (s.with_holes, s.lowest_hole, s.beyond_range),
        (2, Some(0.6), 1)
    );
    let text = s.to_string();
    assert!(
        text.contains("minimum Δv 0.50 m/s (45°, phase 0.250, stance)"),
        "{text}"
    );
    assert!(text.contains("2 cells with holes (the smallest unrecovered impulse 0.60 N·s)"));
    assert!(PushSummary::of(&[]).is_none());

    // A gait map: refusals by either judge, cells run at and off their speed and flight.
    let gait = |index: usize, outcome: &str, robot: Option<&str>, run: Option<(bool, f64, f64)>| {
        let flight = if outcome == "runs" { 0.12 } else { 0.0 };
        serde_json::from_value(json!({
            "index": index, "wall_s": 1.0, "omega": 5.0, "stance_time": 0.2, "vx": 0.3,
            "vy": 0.4, "outcome": outcome, "refused": robot.map(|_| "robot: …"),
            "nominal": { "mode": "walking", "ballistic_time": flight, "step_length": 0.1,
                         "step_width": 0.1 },
            "robot": robot.map(|_| "a limit"), "robot_limit": robot.filter(|r| !r.is_empty()),
            "run": run.map(|(fell, error, flight)| json!({
                "fell": fell, "speed_error": error, "flight_time": flight, "peak_torque": 2.0,
                "torque_limit": 2.7, "constraint_angle_p95_deg": 1.0,
                "constraint_magnitude_p95": 0.1 }))
        }))
        .unwrap()
    };
    let cells = vec![
        gait(0, "refused", None, None),
        gait(1, "refused", Some("torque"), None),
        gait(2, "refused", Some("unload"), None),
        gait(3, "refused", Some("unload"), None),
        // From a file written before the kinds were: a robot refusal of no kind.
        gait(4, "refused", Some(""), None),
        gait(5, "walks", None, Some((false, 0.049, 0.0))),
        gait(6, "walks", None, Some((false, 0.051, 0.0))),
        gait(7, "runs", None, Some((false, 0.01, 0.1))),
        gait(8, "runs", None, Some((false, 0.01, 0.09))),
        gait(9, "falls", None, Some((true, 0.4, 0.0))),
    ];
    let s = GaitSummary::of(&cells);
    assert_eq!(
        (s.cells, s.refused_by_paper, s.refused_by_robot),
        (10, 1, 4)
    );
    assert_eq!(s.by_limit, [2, 1, 0, 0, 0]);
    // 10 % of |(0.3, 0.4)| = 0.05 m/s.
    assert_eq!((s.run, s.stood, s.at_speed), (5, 4, 3));
    // 0.1 s is within 20 % of 0.12 s, 0.09 s is not.
    assert_eq!((s.flying, s.flights_as_planned), (2, 1));
    let text = s.to_string();
    assert!(
        text.contains("10 cells: 2 walks, 2 runs, 1 falls, 5 refused"),
        "{text}"
    );
    assert!(text.contains("1 by the paper's bounds, 4 by the robot's limits (2 unload, 1 torque)"));
    assert!(
        text.contains("4 of 5 stood, 3 within 10 % of the command"),
        "{text}"
    );
    assert!(
        text.contains("1 of 2 flying gaits flew within 20 %"),
        "{text}"
    );
}

#[test]
fn two_pushed_steps_cover_both_stance_feet_and_the_template_mirrors_them() {
    // The point mass walking in place is a mirror image of itself from one step to the next:
    // the second step's envelope is the first's with left and right exchanged. The first
    // step's cells are those of a one-step sweep.
    let spec = |steps: usize| {
        let mut s = push_spec("walk-in-place", Model::Template, 4, 2);
        s.steps = steps;
        s
    };
    let (one, two) = (temp_dir("steps-1"), temp_dir("steps-2"));
    for (dir, steps) in [(&one, 1), (&two, 2)] {
        run(
            &SweepSpec::Push(spec(steps)),
            dir,
            &options(2, Shard::default(), false),
        )
        .unwrap();
    }
    let read = |d: &Path| -> Vec<gaitlab::sweep::Record<gaitlab::sweep::push::PushCell>> {
        let text = std::fs::read_to_string(d.join("sweep.json")).unwrap();
        let m: gaitlab::sweep::Merged = serde_json::from_str(&text).unwrap();
        m.push_cells().unwrap()
    };
    let (a, b) = (read(&one), read(&two));
    assert_eq!((a.len(), b.len()), (8, 16));
    let cell =
        |cells: &[gaitlab::sweep::Record<gaitlab::sweep::push::PushCell>], d: f64, p: f64| {
            cells
                .iter()
                .find(|c| c.cell.direction_deg == d && (c.cell.phase - p).abs() < 1e-9)
                .unwrap_or_else(|| panic!("no cell at {d}°, phase {p}"))
                .cell
                .clone()
        };
    for c in &a {
        let (d, p) = (c.cell.direction_deg, c.cell.phase);
        assert_eq!(c.cell, cell(&b, d, p), "{d}°, phase {p}");
        let next = cell(&b, d, 1.0 + p);
        let mirror = cell(&b, (360.0 - d) % 360.0, p);
        assert!(next.push_time > c.cell.push_time + 0.15, "{next:?}");
        assert!(
            (next.max_dv - mirror.max_dv).abs() < 1e-9,
            "{d}° at {} against {}° at {p}: {} and {}",
            1.0 + p,
            (360.0 - d) % 360.0,
            next.max_dv,
            mirror.max_dv
        );
    }
    let summary = std::fs::read_to_string(two.join("summary.txt")).unwrap();
    assert!(summary.contains("over 16 cells"), "{summary}");
}
