//! Headless runs: a scenario through the runner, its events applied on time, a summary at the
//! end, and optionally a recording.

use crate::robot::RobotDescription;
use crate::runner::{Runner, TickRecord};
use crate::scenario::{EventSchedule, EventSpec, Scenario, Summary, SummaryBuilder, stepper_in};
use anyhow::{Context, bail};
use nalgebra::Vector3;
use std::io::{IsTerminal, Write};
use std::time::Instant;

/// Something that consumes every tick's record of a run (a recorder, a test probe).
pub trait TickSink {
    /// Called after every tick.
    fn tick(&mut self, runner: &Runner, tick: &TickRecord) -> anyhow::Result<()>;
    /// Called for each scenario event when it is applied.
    fn event(&mut self, time: f64, what: &str) -> anyhow::Result<()> {
        let _ = (time, what);
        Ok(())
    }
}

/// Applies one scenario event to the runner.
pub fn apply_event(runner: &mut Runner, event: &EventSpec) -> anyhow::Result<String> {
    match event {
        EventSpec::SetGait { gait, .. } => {
            let p = gait.params_in(&runner.config().sim);
            runner
                .set_gait(p)
                .context("the scenario's set-gait event is refused")?;
            Ok(format!(
                "set gait: ω {:.3} rad/s, Ts {:.3} s, v [{:+.2}, {:+.2}] m/s",
                p.omega, p.stance_time, p.vx, p.vy
            ))
        }
        EventSpec::SetStepper { stepper, .. } => {
            runner
                .set_stepper_config(stepper_in(stepper, &runner.config().sim))
                .context("the scenario's set-stepper event is refused")?;
            Ok("stepper settings changed".into())
        }
        EventSpec::SetTorqueLimit { limit, .. } => {
            runner
                .set_torque_limit(*limit)
                .context("the scenario's set-torque-limit event is refused")?;
            Ok(format!("torque limit {limit:.2} N·m"))
        }
        EventSpec::Push {
            link,
            impulse,
            offset,
            ..
        } => {
            let model = &runner.robot().model;
            let Some(index) = model.link_index(link) else {
                bail!("push event: no link \"{link}\"")
            };
            let origin = runner.link_poses()[index].translation.vector;
            let impulse = Vector3::from(*impulse);
            runner.push_link(index, origin + Vector3::from(*offset), impulse);
            Ok(format!(
                "push {link}: [{:+.2}, {:+.2}, {:+.2}] N·s",
                impulse.x, impulse.y, impulse.z
            ))
        }
        EventSpec::Ball {
            direction,
            speed,
            mass,
            ..
        } => {
            let model = &runner.robot().model;
            let base = runner.link_poses()[model.root()].translation.vector;
            let dir = Vector3::from(*direction).normalize();
            runner
                .throw_ball(base - 0.3 * dir, *speed * dir, *mass)
                .context("the scenario's ball event is refused")?;
            Ok(format!(
                "ball: {mass:.2} kg at {speed:.1} m/s along [{:+.2}, {:+.2}, {:+.2}]",
                dir.x, dir.y, dir.z
            ))
        }
    }
}

/// Runs `scenario` for its duration (or `duration`), feeding every tick's record to `sink`.
pub fn run_scenario(
    scenario: &Scenario,
    duration: Option<f64>,
    sink: &mut dyn TickSink,
    progress: bool,
) -> anyhow::Result<Summary> {
    let duration = duration.unwrap_or(scenario.file.duration);
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration} must be a positive number of seconds");
    }
    let mut runner = Runner::new(RobotDescription::bolt(), scenario.runner_config())
        .with_context(|| format!("scenario `{}` cannot start", scenario.name))?;
    let model = &runner.robot().model;
    let joints = (0..model.dof_count())
        .map(|d| model.dof_joint(d).name.clone())
        .collect();
    let mut summary = SummaryBuilder::new(joints, runner.torque_limits().to_vec())
        .with_footholds(runner.footholds().cloned());
    let mut schedule = EventSchedule::new(scenario);
    let dt = runner.config().sim.dt;
    let ticks = (duration / dt).round() as usize;
    let show = progress && std::io::stderr().is_terminal();
    let wall = Instant::now();
    for k in 0..ticks {
        let now = runner.time();
        while let Some(event) = schedule.next_due(now, dt) {
            let what = apply_event(&mut runner, event)?;
            sink.event(now, &what)?;
        }
        let tick = runner.step();
        summary.add(&tick);
        sink.tick(&runner, &tick)?;
        if tick.fall.is_some() {
            break;
        }
        if show && k % 100 == 0 {
            let done = (k + 1) as f64 / ticks as f64;
            let bar = (done * 40.0) as usize;
            eprint!(
                "\r{} [{}{}] {:5.2}/{:.2} s",
                scenario.name,
                "#".repeat(bar),
                " ".repeat(40 - bar),
                now,
                duration
            );
            let _ = std::io::stderr().flush();
        }
    }
    if show {
        eprintln!();
    }
    Ok(summary.finish(
        &scenario.name,
        runner.sim().engine(),
        &scenario.file.expect,
        wall.elapsed().as_secs_f64(),
    ))
}

/// A sink that keeps nothing.
pub struct NoSink;

impl TickSink for NoSink {
    fn tick(&mut self, _: &Runner, _: &TickRecord) -> anyhow::Result<()> {
        Ok(())
    }
}
