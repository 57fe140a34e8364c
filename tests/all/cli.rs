//! The `gaitlab gait` command, run as a user would.

use std::process::Command;

fn gaitlab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(args)
        .output()
        .expect("gaitlab runs")
}

#[test]
fn gait_json_has_exactly_the_documented_keys() {
    let out = gaitlab(&[
        "gait",
        "--vx",
        "0.5",
        "--vy",
        "0",
        "--omega",
        "8",
        "--stance-time",
        "0.2",
        "--com-height",
        "0.35",
        "--pelvis-width",
        "0.1",
        "--stance-foot",
        "right",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let obj = v.as_object().expect("an object");
    let mut keys: Vec<_> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "ballistic_time",
            "dcm_offset",
            "mode",
            "omega0",
            "step_length",
            "step_time",
            "step_width",
            "takeoff_velocity"
        ]
    );
    assert_eq!(obj["mode"], "running");
    assert!((obj["ballistic_time"].as_f64().unwrap() - 0.213053592).abs() < 1e-9);
    assert!((obj["dcm_offset"][1].as_f64().unwrap() + 0.010727469).abs() < 1e-9);
    assert_eq!(obj["takeoff_velocity"].as_array().unwrap().len(), 3);
}

#[test]
fn gait_defaults_to_bolts_running_preset_and_prints_a_table() {
    let out = gaitlab(&["gait"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("running") && text.contains("flight time"),
        "{text}"
    );
    let json = gaitlab(&["gait", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert!((v["omega0"].as_f64().unwrap() - (9.81f64 / 0.3).sqrt()).abs() < 1e-12);
}

#[test]
fn invalid_gait_input_exits_non_zero_with_a_message_on_stderr() {
    for args in [
        &["gait", "--omega", "-1"][..],
        &["gait", "--stance-time", "0"],
        &["gait", "--omega", "5", "--mode", "running"],
        &["gait", "--com-height", "nan"],
    ] {
        let out = gaitlab(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(out.stdout.is_empty());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{args:?}: {err}");
    }
}

#[test]
fn run_records_a_readable_rrd_and_writes_a_json_summary() {
    let dir = std::env::temp_dir().join(format!("gaitlab-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("walk.rrd");
    let json = dir.join("walk.json");
    let out = gaitlab(&[
        "run",
        "--scenario",
        "walk-in-place",
        "--duration",
        "1.0",
        "--rrd",
        rrd.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("peak torque") && stdout.contains("real time"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(summary["fell"], false);
    assert!(summary["stepper_tick_median_us"].as_f64().unwrap() > 0.0);
    assert!(summary["sim_tick_median_us"].as_f64().unwrap() > 0.0);
    let entities = gaitlab::record::recorded_entities(&rrd).unwrap();
    let mut expected: Vec<String> = [
        "world/com",
        "world/dcm",
        "world/vrp",
        "world/footsteps/past",
        "world/footsteps/planned",
        "world/contacts/left",
        "world/contacts/right",
        "plots/step_time",
        "plots/contact/left",
        "plots/contact/right",
        "plots/stepper/gamma",
        "plots/stepper/ballistic_time",
        "plots/stepper/dcm_offset/x",
        "plots/stepper/qp_time_us",
        "plots/constraint/angle",
        "plots/constraint/magnitude",
        "plots/momentum/angular",
        "plots/torque/FL_KFE/commanded",
        "plots/torque/FL_KFE/applied",
        "plots/torque/FR_HAA/limit",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for q in ["com", "dcm", "vrp"] {
        for a in ["x", "y", "z"] {
            expected.push(format!("plots/{q}/{a}"));
        }
    }
    for link in [
        "base_link",
        "FL_SHOULDER",
        "FR_UPPER_LEG",
        "FL_LOWER_LEG",
        "FR_FOOT",
    ] {
        expected.push(format!("world/bolt/{link}"));
        expected.push(format!("world/bolt/{link}/geometry/0"));
    }
    for e in &expected {
        let key = format!("/{e}");
        let timelines = entities
            .get(&key)
            .or_else(|| entities.get(e))
            .unwrap_or_else(|| panic!("{e} missing from {:?}", entities.keys()));
        if !e.contains("geometry") {
            assert!(
                timelines.contains("sim_time"),
                "{e} is not on sim_time: {timelines:?}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_viewer_without_a_display_says_what_to_do_instead() {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["view", "--scenario", "walk-in-place"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("gaitlab runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gaitlab run") && err.contains("gaitlab render"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn render_writes_a_png_of_the_asked_size_and_refuses_bad_sizes() {
    let path = std::env::temp_dir().join(format!("gaitlab-cli-{}.png", std::process::id()));
    let p = path.to_str().unwrap();
    let out = gaitlab(&[
        "render",
        "--scenario",
        "walk-in-place",
        "--at",
        "0.1",
        "--out",
        p,
        "--size",
        "96x64",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (96, 64));
    std::fs::remove_file(&path).unwrap();
    let bad = gaitlab(&["render", "--out", p, "--size", "0x10"]);
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("WIDTHxHEIGHT")
            || String::from_utf8_lossy(&bad.stderr).contains("between 1 and 8192")
    );
}

#[test]
fn render_without_an_adapter_says_what_to_do_instead() {
    // No Metal on Linux: wgpu finds no adapter at all.
    if cfg!(target_os = "macos") {
        return;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["render", "--out", "/dev/null", "--at", "0"])
        .env("WGPU_BACKEND", "metal")
        .output()
        .expect("gaitlab runs");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no GPU adapter")
            && err.contains("mesa-vulkan-drivers")
            && err.contains("gaitlab run"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn the_viewer_opens_runs_and_closes_on_a_virtual_display() {
    // The README's first command, as far as CI can run it: a window under Xvfb on the software
    // adapter, running into flights (the VRP plots' gaps), then closing cleanly.
    // Xvfb picks a free display and writes its number once it accepts connections
    // (-displayfd): a fixed number could meet a stale lock of an earlier run.
    let mut xvfb = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x720x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("Xvfb runs (apt install xvfb; .ci/run installs it)");
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(xvfb.stdout.take().expect("piped")),
        &mut line,
    )
    .expect("Xvfb writes its display number");
    let display = format!(":{}", line.trim());
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["view", "--scenario", "run-forward", "--quit-after", "6"])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("gaitlab runs");
    // SIGTERM, so that Xvfb removes its socket and lock.
    let _ = Command::new("kill").arg(xvfb.id().to_string()).status();
    let _ = xvfb.wait();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // It says what it drew and simulated, for scripts that want the real-time factor.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("viewer: "))
        .unwrap_or_else(|| panic!("no summary line: {stdout}"));
    let numbers: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    let (frames, simulated, wall) = (numbers[0], numbers[1], numbers[2]);
    assert!(frames >= 1.0 && simulated > 0.0 && wall >= 6.0, "{line}");
}

#[test]
fn an_interrupted_sweep_keeps_its_finished_cells_and_resumes() {
    let dir = std::env::temp_dir().join(format!("gaitlab-sweep-int-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let args = [
        "sweep",
        "push",
        "--scenario",
        "walk-in-place",
        "--model",
        "template",
        "--directions",
        "8",
        "--phases",
        "2",
        "--max-impulse",
        "1.5",
        "--resolution",
        "0.25",
        "--threads",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let cells = dir.join("cells");
    let count = || {
        std::fs::read_dir(&cells).map_or(0, |d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))
            })
            .count()
        })
    };
    let start = std::time::Instant::now();
    while count() < 3 {
        assert!(start.elapsed().as_secs() < 120, "no cell finished");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // A cancelled job (Slurm's scancel sends SIGTERM). Not Ctrl-C's SIGINT: a shell that
    // starts CI in the background leaves SIGINT ignored in its children, and the sweep ran on.
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert!(!exit.success(), "the sweep was interrupted");
    let kept = count();
    assert!((3..16).contains(&kept), "{kept} cells kept");
    for e in std::fs::read_dir(&cells).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "json") {
            // A temporary file the interrupted write left; it is never read as a cell.
            continue;
        }
        let text = std::fs::read_to_string(path).unwrap();
        let cell: serde_json::Value = serde_json::from_str(&text).expect("only whole cells");
        assert!(cell["max_impulse"].is_number());
    }
    assert!(!dir.join("sweep.json").exists());
    // Again without --resume: refused, and nothing lost.
    let out = gaitlab(&args);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
    assert_eq!(count(), kept);
    let mut resume = args.to_vec();
    resume.push("--resume");
    let out = gaitlab(&resume);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("{} cells run ({kept} skipped)", 16 - kept)),
        "{err}"
    );
    let merged: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(merged["cells"].as_array().unwrap().len(), 16);
}

#[test]
fn bad_sweep_arguments_are_refused_with_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("gaitlab-sweep-bad-{}", std::process::id()));
    let out_dir = dir.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["sweep", "push", "--scenario", "no-such", "--out", out_dir],
            "no scenario",
        ),
        (
            vec!["sweep", "push", "--directions", "0", "--out", out_dir],
            "--directions",
        ),
        (
            vec!["sweep", "push", "--max-impulse", "nan", "--out", out_dir],
            "--max-impulse",
        ),
        (
            vec![
                "sweep",
                "gait",
                "--omega",
                "5:6:0",
                "--stance-time",
                "0.2",
                "--out",
                out_dir,
            ],
            "empty",
        ),
        (
            vec!["sweep", "push", "--shard", "3/2", "--out", out_dir],
            "shard",
        ),
        (vec!["sweep", "merge", out_dir], "holds no sweep"),
    ] {
        let out = gaitlab(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.exists(), "nothing written");
}

#[test]
fn a_nominal_gait_map_takes_negative_ranges_and_writes_its_outputs() {
    let dir = std::env::temp_dir().join(format!("gaitlab-gait-map-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = gaitlab(&[
        "sweep",
        "gait",
        "--omega",
        "5.718",
        "--stance-time",
        "0.2",
        "--vx",
        "-0.3:1.5:4",
        "--vy",
        "-0.1",
        "--nominal-only",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(csv.contains("-0.3") && csv.contains("\"refused\""), "{csv}");
    assert!(dir.join("gait-map-0.png").exists());
}
