//! The template-model closed loop: the stepper keeps a point mass walking and running, recovers
//! from pushes by adapting step location and timing, and switches modes at touchdown.

use gaitlab::gait::{GaitParams, Mode};
use gaitlab::stepper::{Phase, StepperConfig};
use gaitlab::template::{StepRecord, TemplateConfig, TemplateSim};
use nalgebra::Vector3;

/// A run: the gait, an optional switch to another gait when the given step begins, and a push of
/// `push` at mid-stance of step `push_step`.
struct Run<'a> {
    name: &'a str,
    gait: GaitParams,
    switch: Option<(usize, GaitParams)>,
    push_step: usize,
    push: Vector3<f64>,
    steps: usize,
}

struct Outcome {
    steps: Vec<StepRecord>,
    min_height: f64,
    max_height: f64,
}

fn simulate(run: &Run<'_>) -> Outcome {
    let config = StepperConfig::default();
    let mut sim = TemplateSim::new(TemplateConfig::default(), config, run.gait).unwrap();
    let (mut min_height, mut max_height) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut pushed = false;
    let mut switched = false;
    while sim.steps().len() <= run.steps {
        let k = sim.steps().len() - 1;
        if let Some((at, gait)) = run.switch
            && !switched
            && k + 1 == at
        {
            sim.set_gait(gait).unwrap();
            switched = true;
        }
        let tick = sim.tick();
        let out = &tick.output;
        assert!(
            out.fallback.is_none(),
            "{}: fallback at t = {:.3}: {:?}",
            run.name,
            tick.time,
            out.fallback
        );
        if out.phase == Phase::Stance {
            let h = tick.state.com.z - out.stance_position.z;
            min_height = min_height.min(h);
            max_height = max_height.max(h);
            let n = &out.nominal;
            if !pushed && k == run.push_step && out.phase_time >= 0.5 * n.stance_time {
                sim.push(run.push);
                pushed = true;
            }
        }
        assert!(tick.time < 30.0, "{}: runaway", run.name);
    }
    assert!(pushed, "{}: the push never happened", run.name);
    Outcome {
        steps: sim.steps().to_vec(),
        min_height,
        max_height,
    }
}

fn offset_error(s: &StepRecord) -> f64 {
    let b = s.dcm_offset.expect("a finished step");
    (b.xy() - s.nominal.dcm_offset.xy()).norm()
}

fn report(o: &Outcome) -> String {
    o.steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            format!(
                "{i:2} {:5} {} T={:.3}/{:.3} Ts={:.3} Tf={:.3} |Δb|={:.4} foot=({:+.3},{:+.3})\n",
                s.stance_foot.name(),
                if s.pushed { "P" } else { " " },
                s.step_time().unwrap_or(f64::NAN),
                s.nominal.step_time,
                s.stance_time.unwrap_or(f64::NAN),
                s.flight_time.unwrap_or(f64::NAN),
                s.dcm_offset.map(|_| offset_error(s)).unwrap_or(f64::NAN),
                s.foot.x,
                s.foot.y
            )
        })
        .collect()
}

fn directions() -> [(&'static str, Vector3<f64>); 4] {
    [
        ("forward", Vector3::new(0.3, 0.0, 0.0)),
        ("backward", Vector3::new(-0.3, 0.0, 0.0)),
        ("left", Vector3::new(0.0, 0.3, 0.0)),
        ("right", Vector3::new(0.0, -0.3, 0.0)),
    ]
}

fn check(run: &Run<'_>) {
    let o = simulate(run);
    let log = report(&o);
    let config = StepperConfig::default();
    let what = format!("{}:\n{log}", run.name);
    assert!(
        o.min_height >= config.min_com_height && o.max_height <= config.max_com_height,
        "{what} heights {} {}",
        o.min_height,
        o.max_height
    );
    let pushed = &o.steps[run.push_step];
    assert!(pushed.pushed, "{what}");
    // The step time adapts right after the push (Fig. 3): by at least one control period, the
    // resolution of time-based touchdown.
    let dt = pushed.step_time().unwrap() - pushed.nominal.step_time;
    let tick = config.dt;
    assert!(
        dt.abs() >= tick - 1e-9,
        "{what}: the pushed step kept its nominal time ({dt:+.4} s)"
    );
    // Within 5 steps the DCM offset is back near nominal.
    let back = &o.steps[run.push_step + 5];
    assert!(
        offset_error(back) < 0.005,
        "{what}: DCM offset not recovered"
    );
}

fn runs(
    name: &'static str,
    gait: GaitParams,
    switch: Option<(usize, GaitParams)>,
    push_step: usize,
) {
    for (dir, push) in directions() {
        let label = format!("{name}, pushed {dir}");
        let run = Run {
            name: &label,
            gait,
            switch,
            push_step,
            push,
            steps: push_step + 6,
        };
        check(&run);
    }
}

#[test]
fn lipm_walking_in_place_recovers_from_pushes_in_four_directions() {
    runs(
        "lipm walking in place",
        GaitParams::bolt_lipm_walking(),
        None,
        4,
    );
}

#[test]
fn lipm_walking_forward_recovers_from_pushes_in_four_directions() {
    runs(
        "lipm walking 0.3 m/s",
        GaitParams::bolt_lipm_walking().with_velocity(0.3, 0.0),
        None,
        4,
    );
}

#[test]
fn lipm_walking_sideways_recovers_from_pushes_in_four_directions() {
    runs(
        "lipm walking 0.1 m/s sideways",
        GaitParams::bolt_lipm_walking().with_velocity(0.0, 0.1),
        None,
        4,
    );
}

#[test]
fn running_forward_recovers_from_pushes_in_four_directions() {
    runs(
        "running 1.0 m/s",
        GaitParams::paper_running().with_velocity(1.0, 0.0),
        None,
        4,
    );
}

#[test]
fn running_switches_to_walking_at_a_touchdown_and_walking_recovers_from_pushes() {
    let switch = Some((6, GaitParams::bolt_lipm_walking()));
    runs(
        "running, then lipm walking",
        GaitParams::paper_running(),
        switch,
        10,
    );
    // The switch itself: running until step 6, LIPM walking from there on, settled before the push.
    let run = Run {
        name: "switch",
        gait: GaitParams::paper_running(),
        switch,
        push_step: 10,
        // A negligible push: this run only watches the switch.
        push: Vector3::new(1e-9, 0.0, 0.0),
        steps: 11,
    };
    let o = simulate(&run);
    let log = report(&o);
    for (i, s) in o.steps.iter().enumerate().take(10) {
        let expected = if i < 6 {
            Mode::Running
        } else {
            Mode::LipmWalking
        };
        assert_eq!(s.nominal.mode, expected, "step {i}\n{log}");
        let flew = s.flight_time.unwrap() > 0.0;
        assert_eq!(flew, i < 6, "step {i} flight\n{log}");
    }
    assert!(
        offset_error(&o.steps[9]) < 0.005,
        "walking settled after the switch\n{log}"
    );
}
