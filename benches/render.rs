//! Frame time of the viewer's renderer offscreen at 1280×720: scene building, and drawing with
//! the read-back (the window presents instead of reading back, so this is an upper bound).
//!
//! `cargo bench --bench render`; on a machine without a GPU it measures the software adapter.

use criterion::{Criterion, criterion_group};
use gaitlab::robot::Kinematics;
use gaitlab::scenario::Scenario;
use gaitlab::viewer::{Offscreen, OrbitCamera, Scene, Session};
use std::hint::black_box;

fn bench_render(c: &mut Criterion) {
    let mut session =
        Session::new(Scenario::load("walk-forward").expect("built-in")).expect("session starts");
    session.run_until(2.0).expect("runs");
    let frame = session.last_tick.clone().expect("a frame");
    let mut kin = Kinematics::new(&session.runner().robot().model);
    let build = |kin: &mut Kinematics| {
        Scene::build(
            session.runner(),
            kin,
            &frame,
            session.footsteps.positions(),
            &session.recent_pushes(),
        )
    };
    c.bench_function("scene from a frame", |b| {
        b.iter(|| black_box(build(&mut kin)))
    });
    let scene = build(&mut kin);
    let camera = OrbitCamera {
        target: scene.focus,
        ..OrbitCamera::default()
    };
    let mut offscreen = match Offscreen::new(1280, 720) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("skipping the GPU benchmark: {e}");
            return;
        }
    };
    println!("adapter: {}", offscreen.describe());
    let mut group = c.benchmark_group("render 1280x720");
    group.sample_size(20);
    group.bench_function("draw + read back", |b| {
        b.iter(|| black_box(offscreen.render(&scene, &camera).expect("renders")))
    });
    group.finish();
}

criterion_group!(benches, bench_render);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
