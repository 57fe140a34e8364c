//! Benchmarks of the control path: one stepper tick (bounds + QP) and the nominal gait.
//!
//! `cargo bench --bench stepper` runs criterion, then prints the median and p99 of single ticks
//! timed one by one (criterion reports means and medians of batches only). Two workloads per
//! gait: consecutive 1 kHz ticks through pushed steps, as the stepper meets them (the warm
//! active set carries most), and independent random states with the warm start off (clarabel
//! every tick, the worst case).

use criterion::{Criterion, criterion_group};
use gaitlab::centroidal::{CentroidalState, flight_state};
use gaitlab::gait::{Foot, Gait, GaitParams, NominalStep};
use gaitlab::stats::percentile;
use gaitlab::stepper::{PhaseClock, StepQp, StepperConfig, predict_and_bound};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

/// Deterministic perturbed states across stance (and flight, when the gait has one).
fn cases(n: &NominalStep, count: usize) -> Vec<(PhaseClock, CentroidalState)> {
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut unit = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..count)
        .map(|k| {
            let dv = Vector3::new(0.3 * unit(), 0.3 * unit(), 0.05 * unit());
            if n.mode.is_ballistic() && k % 3 == 2 {
                let tau = 0.5 * (1.0 + unit()) * n.ballistic_time;
                let mut s = flight_state(&n.stance_state_at(n.stance_time), n.gravity, tau);
                s.com_vel += dv;
                (
                    PhaseClock::Ballistic {
                        tau,
                        gamma: n.gamma,
                    },
                    s,
                )
            } else {
                let t = 0.5 * (1.0 + unit()) * n.stance_time;
                let mut s = n.stance_state_at(t);
                s.com_vel += dv;
                (PhaseClock::Stance { t }, s)
            }
        })
        .collect()
}

/// Consecutive control ticks through one step (stance, then flight) for each of a few pushes.
fn trajectory(n: &NominalStep, dt: f64) -> Vec<(PhaseClock, CentroidalState)> {
    let stance = (n.stance_time / dt).round() as usize;
    let flight = (n.ballistic_time / dt).round() as usize;
    let mut out = Vec::new();
    for push in [0.0, 0.2, -0.3, 0.1] {
        for k in 0..stance + flight {
            let (clock, mut s) = if k < stance {
                let t = k as f64 * dt;
                (PhaseClock::Stance { t }, n.stance_state_at(t))
            } else {
                let tau = (k - stance) as f64 * dt;
                let clock = PhaseClock::Ballistic {
                    tau,
                    gamma: n.gamma,
                };
                (
                    clock,
                    flight_state(&n.stance_state_at(n.stance_time), n.gravity, tau),
                )
            };
            s.com_vel += Vector3::new(push, -0.5 * push, 0.0);
            out.push((clock, s));
        }
    }
    out
}

struct Workload {
    name: String,
    nominal: NominalStep,
    qp: StepQp,
    cases: Vec<(PhaseClock, CentroidalState)>,
}

fn workloads() -> Vec<Workload> {
    let config = StepperConfig::default();
    [
        (
            "running 1.0 m/s",
            GaitParams::paper_running().with_velocity(1.0, 0.0),
        ),
        (
            "lipm walking 0.3 m/s",
            GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0),
        ),
    ]
    .into_iter()
    .flat_map(|(name, p)| {
        let nominal = Gait::try_from(p)
            .expect("preset is valid")
            .nominal(Foot::Right);
        let (pr, b) = predict_and_bound(
            &nominal,
            &config,
            PhaseClock::Stance { t: 0.0 },
            &nominal.touchdown_state(),
        );
        let warm = StepQp::new(&config.weights, &nominal, &pr, &b).expect("QP builds");
        let mut cold = StepQp::new(&config.weights, &nominal, &pr, &b).expect("QP builds");
        cold.set_warm_start(false);
        [
            Workload {
                name: format!("{name}, consecutive ticks"),
                nominal,
                qp: warm,
                cases: trajectory(&nominal, config.dt),
            },
            Workload {
                name: format!("{name}, independent states, clarabel every tick"),
                nominal,
                qp: cold,
                cases: cases(&nominal, 4096),
            },
        ]
    })
    .collect()
}

fn tick(w: &mut Workload, config: &StepperConfig, k: usize) {
    let (clock, state) = w.cases[k % w.cases.len()];
    let (pr, b) = predict_and_bound(&w.nominal, config, clock, &state);
    let _ = black_box(w.qp.solve(&w.nominal, &pr, &b));
}

fn bench_stepper(c: &mut Criterion) {
    let config = StepperConfig::default();
    for mut w in workloads() {
        let mut k = 0;
        c.bench_function(&format!("stepper tick (bounds + QP), {}", w.name), |b| {
            b.iter(|| {
                tick(&mut w, &config, k);
                k += 1;
            })
        });
    }
    c.bench_function("nominal gait (validate + both feet)", |b| {
        let p = GaitParams::paper_running().with_velocity(0.7, 0.1);
        b.iter(|| {
            let g = Gait::try_from(black_box(p)).expect("valid");
            black_box((g.nominal(Foot::Right), g.nominal(Foot::Left)))
        })
    });
}

fn percentiles() {
    let config = StepperConfig::default();
    for mut w in workloads() {
        for k in 0..2000 {
            tick(&mut w, &config, k);
        }
        let mut times: Vec<f64> = (0..20_000)
            .map(|k| {
                let start = Instant::now();
                tick(&mut w, &config, k);
                start.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        let mut at = |q: f64| percentile(&mut times, q).unwrap_or(f64::NAN);
        let (median, p99, max) = (at(0.5), at(0.99), at(1.0));
        println!(
            "stepper tick, {}: median {:.1} µs, p99 {:.1} µs, max {:.1} µs over {} ticks",
            w.name,
            median,
            p99,
            max,
            times.len()
        );
    }
}

criterion_group!(benches, bench_stepper);

fn main() {
    benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
    percentiles();
}
