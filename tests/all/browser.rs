//! A fresh recording, opened in rerun's own web viewer (the one the rerun-sdk wheel bundles) in
//! headless Chromium, as a reviewer opens a CI recording: it loads with no error in the console,
//! and the 3D view and every plot view of the blueprint draw something, not a blank or uniform
//! image. `scripts/rrd_browser_check.py` drives the browser; .ci/run installs what it needs
//! (Debian's chromium, pip's playwright and pillow, the rerun CLI).

use std::process::Command;

/// Where each view of `gaitlab::record::blueprint` sits in a 1600×1000 viewer with rerun's
/// panels collapsed (rerun 0.36.3's web viewer, the pinned SDK's; a new rerun moves them), as fractions of the screenshot: (name, x0, y0, x1, y1). The rows of the
/// plot grid, top to bottom, and their columns.
fn view_boxes() -> Vec<(String, [f64; 4])> {
    let mut boxes = vec![("3d".to_string(), [0.0, 0.052, 0.384, 0.735])];
    let plot_rows: [(&str, [f64; 2], usize); 5] = [
        ("fig2", [0.052, 0.263], 3),
        ("stepper", [0.302, 0.452], 5),
        ("constraint", [0.495, 0.648], 4),
        ("torque-left", [0.689, 0.803], 3),
        ("torque-right", [0.845, 0.956], 3),
    ];
    let (x0, x1) = (0.385, 1.0);
    for (row, [y0, y1], columns) in plot_rows {
        let w = (x1 - x0) / columns as f64;
        for c in 0..columns {
            let left = x0 + c as f64 * w;
            boxes.push((format!("{row}-{c}"), [left, y0, left + w, y1]));
        }
    }
    boxes
}

/// The part of a view's box right of its legend (which egui_plot draws bottom left, and which
/// would pass for content), where the data is drawn.
fn data_area([x0, y0, x1, y1]: [f64; 4]) -> String {
    let (w, h) = (x1 - x0, y1 - y0);
    format!(
        "{:.3},{:.3},{:.3},{:.3}",
        x0 + 0.35 * w,
        y0 + 0.03 * h,
        x1 - 0.02 * w,
        y1 - 0.03 * h
    )
}

#[test]
fn a_recording_opens_in_rerun_s_web_viewer_and_every_view_draws() {
    let dir = std::env::temp_dir().join(format!("gaitlab-browser-{}", std::process::id()));
    // A fresh folder: a recording left by an earlier run under the same pid must not pass.
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("paper-fig2.rrd");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args([
            "run",
            "--scenario",
            "paper-fig2-8nm",
            "--duration",
            "4",
            "--rrd",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    // Four seconds of paper-fig2-8nm miss its 8 s expectations; the run itself must not fail.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        rrd.exists() && stdout.contains("fell                no"),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let screenshot = dir.join("viewer.png");
    let mut check = Command::new("python3");
    check
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/rrd_browser_check.py"
        ))
        .arg(&rrd)
        .arg("--screenshot")
        .arg(&screenshot)
        .args(["--width", "1600", "--height", "1000", "--timeout", "240"]);
    let boxes = view_boxes();
    for (name, b) in &boxes {
        check
            .arg("--region")
            .arg(format!("{name}={}", data_area(*b)));
    }
    let out = check
        .output()
        .expect("python3 with playwright and pillow (.ci/run installs them)");
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{report}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Every view was checked, and passed.
    let json: serde_json::Value = serde_json::from_str(&report).expect("a JSON report");
    for (name, _) in &boxes {
        assert_eq!(json["regions"][name]["pass"], true, "{name}: {report}");
    }
}
