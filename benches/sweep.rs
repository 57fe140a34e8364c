//! Sweep throughput: robot push-sweep cells per second on 1 and on 2 worker threads (the
//! issue's target: ≥ 1.8× on 2 cores). The first run and the baselines are prepared once,
//! outside the measurement; each iteration runs the same 8 cells (8 directions, one phase,
//! impulses 0.3 and 0.6 N·s: two closed-loop runs of 5 s per cell).
//!
//! `cargo bench --bench sweep`.

use criterion::{Criterion, Throughput, criterion_group};
use gaitlab::scenario::Scenario;
use gaitlab::sweep::SweepSpec;
use gaitlab::sweep::push::{Model, PushSpec};

fn bench_sweep(c: &mut Criterion) {
    let scenario = Scenario::load("walk-in-place").expect("built-in scenario");
    let spec = SweepSpec::Push(PushSpec {
        scenario: "walk-in-place".into(),
        scenario_toml: toml::to_string(&scenario.file).expect("scenario as TOML"),
        model: Model::Robot,
        directions: 8,
        phases: 1,
        steps: 1,
        max_impulse: 0.6,
        resolution: 0.3,
        after: None,
        window: 3.0,
    });
    let prepared = spec.prepare().expect("the sweep prepares");
    let cells: Vec<usize> = (0..spec.cell_count()).collect();
    let mut group = c.benchmark_group("push sweep, walk-in-place, robot");
    group.sample_size(10);
    group.throughput(Throughput::Elements(cells.len() as u64));
    for threads in [1, 2] {
        group.bench_function(format!("{threads} threads"), |b| {
            b.iter(|| {
                prepared
                    .run_cells(&cells, Some(threads), &|_, _| Ok(()))
                    .expect("cells run")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_sweep);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
