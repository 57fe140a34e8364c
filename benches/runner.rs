//! Benchmarks of the closed loop: one runner tick (measure, stepper, whole-body control, the
//! simulator's step) while Bolt walks, on the inverse-dynamics controller and on the
//! Jacobian-transpose mapping it replaced, and on each engine; then the real-time factor,
//! controller time and simulator step of whole scenarios, per engine.
//!
//! `cargo bench --bench runner` (rapier), `source scripts/mujoco-env.sh && cargo bench --bench
//! runner --features mujoco` (both engines in the same run).

use criterion::{Criterion, criterion_group};
use gaitlab::headless::{NoSink, run_scenario};
use gaitlab::robot::RobotDescription;
use gaitlab::runner::Runner;
use gaitlab::scenario::Scenario;
use gaitlab::sim::Engine;
use gaitlab::wbc::WbcMethod;
use std::hint::black_box;

/// The engines this build has.
fn engines() -> impl Iterator<Item = Engine> {
    [Engine::Rapier, Engine::Mujoco]
        .into_iter()
        .filter(Engine::available)
}

fn bench_runner(c: &mut Criterion) {
    let cases = engines().flat_map(|engine| {
        let methods = match engine {
            Engine::Rapier => vec![
                ("inverse-dynamics", WbcMethod::InverseDynamics),
                ("jacobian-transpose", WbcMethod::JacobianTranspose),
            ],
            Engine::Mujoco => vec![("inverse-dynamics", WbcMethod::InverseDynamics)],
        };
        methods
            .into_iter()
            .map(move |(label, method)| (engine, label, method))
    });
    for (engine, label, method) in cases {
        let scenario = Scenario::load("walk-in-place").expect("built-in scenario");
        let mut config = scenario.runner_config();
        config.controller.wbc.method = method;
        config.sim.engine = engine;
        let mut runner = Runner::new(RobotDescription::bolt(), config).expect("runner starts");
        for _ in 0..1000 {
            runner.step();
        }
        c.bench_function(
            &format!(
                "runner tick, LIPM walking in place, {label}, {}",
                engine.name()
            ),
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
    for engine in engines() {
        for name in [
            "paper-fig2-8nm",
            "paper-fig2-hardware",
            "walk-forward",
            "run-forward",
        ] {
            let mut scenario = Scenario::load(name).expect("built-in scenario");
            scenario.file.sim.engine = engine;
            let s = run_scenario(&scenario, None, &mut NoSink, false).expect("scenario runs");
            println!(
                "{name} on {}: {:.2} s simulated at {:.1}× real time; controller median {:.1} µs, p99 {:.1} µs per tick (stepper median {:.1} µs); simulator step median {:.1} µs",
                engine.name(),
                s.duration,
                s.real_time_factor,
                s.controller_tick_median_us,
                s.controller_tick_p99_us,
                s.stepper_tick_median_us,
                s.sim_tick_median_us
            );
        }
    }
}
