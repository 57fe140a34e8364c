//! Benchmarks of the closed loop: one runner tick (measure, stepper, whole-body control, rapier
//! step) while Bolt walks, on the inverse-dynamics controller and on the Jacobian-transpose
//! mapping it replaced, and the real-time factor and controller time of whole scenarios.
//!
//! `cargo bench --bench runner`.

use criterion::{Criterion, criterion_group};
use gaitlab::headless::{NoSink, run_scenario};
use gaitlab::robot::RobotDescription;
use gaitlab::runner::Runner;
use gaitlab::scenario::Scenario;
use gaitlab::wbc::WbcMethod;
use std::hint::black_box;

fn bench_runner(c: &mut Criterion) {
    for (label, method) in [
        ("inverse-dynamics", WbcMethod::InverseDynamics),
        ("jacobian-transpose", WbcMethod::JacobianTranspose),
    ] {
        let scenario = Scenario::load("walk-in-place").expect("built-in scenario");
        let mut config = scenario.runner_config();
        config.controller.wbc.method = method;
        let mut runner = Runner::new(RobotDescription::bolt(), config).expect("runner starts");
        for _ in 0..1000 {
            runner.step();
        }
        c.bench_function(
            &format!("runner tick, LIPM walking in place, {label}"),
            |b| b.iter(|| black_box(runner.step().time)),
        );
    }
}

criterion_group!(benches, bench_runner);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
    for name in [
        "paper-fig2",
        "paper-fig2-hardware",
        "walk-forward",
        "run-forward",
    ] {
        let scenario = Scenario::load(name).expect("built-in scenario");
        let s = run_scenario(&scenario, None, &mut NoSink, false).expect("scenario runs");
        println!(
            "{name}: {:.2} s simulated at {:.1}× real time; controller median {:.1} µs, p99 {:.1} µs per tick (stepper median {:.1} µs); rapier median {:.1} µs per tick",
            s.duration,
            s.real_time_factor,
            s.controller_tick_median_us,
            s.controller_tick_p99_us,
            s.stepper_tick_median_us,
            s.sim_tick_median_us
        );
    }
}
