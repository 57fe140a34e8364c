//! The `gaitlab` command line: parse, then hand over to the library.

mod report;

use anyhow::Context;
use clap::{Parser, Subcommand};
use gaitlab::gait::{Foot, Gait, GaitParams, Mode};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gaitlab",
    version,
    about = "Make the biped Bolt walk and run with one controller"
)]
struct Cli {
    /// What to do; without one, gaitlab opens the viewer on the default scenario.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Print the nominal periodic gait of the paper's §III for one stance foot.
    Gait(GaitArgs),
    /// Run a scenario headless: simulate, print a summary, fail when its expectations fail.
    Run(RunArgs),
    /// Open the interactive viewer (the default).
    View(ViewArgs),
    /// Render one instant of a scenario to a PNG, with the viewer's renderer and no window.
    Render(RenderArgs),
}

/// The viewer's default scenario.
const DEFAULT_SCENARIO: &str = "walk-forward";

#[derive(clap::Args)]
struct ViewArgs {
    /// A built-in scenario or a TOML file.
    #[arg(long, default_value = DEFAULT_SCENARIO)]
    scenario: String,
    /// Close the window after this many seconds (demos, smoke tests).
    #[arg(long)]
    quit_after: Option<f64>,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// A built-in scenario or a TOML file.
    #[arg(long, default_value = DEFAULT_SCENARIO)]
    scenario: String,
    /// The instant to render [s].
    #[arg(long, default_value_t = 1.0)]
    at: f64,
    /// The PNG to write.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Image size, WIDTHxHEIGHT [px].
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=8192).contains(&n))
            .ok_or_else(|| format!("`{v}` in `{s}` is not a size between 1 and 8192"))
    };
    Ok((parse(w)?, parse(h)?))
}

#[derive(clap::Args)]
struct RunArgs {
    /// A built-in scenario (walk-in-place, walk-forward, walk-sideways, speed-changes,
    /// rough-terrain, walking, sneaking, run-in-place, run-forward, paper-fig2) or a TOML file.
    #[arg(long, default_value = "walk-in-place")]
    scenario: String,
    /// Simulated duration [s]; defaults to the scenario's.
    #[arg(long)]
    duration: Option<f64>,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    summary: Option<std::path::PathBuf>,
    /// Record the run to this rerun file (.rrd).
    #[arg(long)]
    rrd: Option<std::path::PathBuf>,
}

/// Omitted flags take the paper's running gait (ω 10.18, Ts 0.1, z0 0.3, l_p 0.1235).
#[derive(clap::Args)]
struct GaitArgs {
    /// Desired mean forward velocity v_x [m/s].
    #[arg(long, allow_negative_numbers = true)]
    vx: Option<f64>,
    /// Desired mean lateral velocity v_y [m/s], positive to the left.
    #[arg(long, allow_negative_numbers = true)]
    vy: Option<f64>,
    /// Frequency ω of the virtual constraint [rad/s]; with `--mode lipm-walking` it defaults to ω0.
    #[arg(long, allow_negative_numbers = true)]
    omega: Option<f64>,
    /// Nominal stance time Ts [s].
    #[arg(long, allow_negative_numbers = true)]
    stance_time: Option<f64>,
    /// CoM height at touchdown z0 [m].
    #[arg(long, allow_negative_numbers = true)]
    com_height: Option<f64>,
    /// Pelvis width l_p [m].
    #[arg(long, allow_negative_numbers = true)]
    pelvis_width: Option<f64>,
    /// Gravity g [m/s²].
    #[arg(long, allow_negative_numbers = true)]
    gravity: Option<f64>,
    /// Mode of motion; inferred from ω against ω0 when omitted (sneaking must be asked for).
    #[arg(long)]
    mode: Option<Mode>,
    /// The stance foot of the step to print.
    #[arg(long, default_value = "right")]
    stance_foot: Foot,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

impl GaitArgs {
    fn params(&self) -> GaitParams {
        let d = GaitParams::default();
        let com_height = self.com_height.unwrap_or(d.com_height);
        let gravity = self.gravity.unwrap_or(d.gravity);
        let omega = match (self.omega, self.mode) {
            (Some(w), _) => w,
            (None, Some(Mode::LipmWalking)) => (gravity / com_height).sqrt(),
            (None, _) => d.omega,
        };
        GaitParams {
            vx: self.vx.unwrap_or(d.vx),
            vy: self.vy.unwrap_or(d.vy),
            omega,
            stance_time: self.stance_time.unwrap_or(d.stance_time),
            com_height,
            pelvis_width: self.pelvis_width.unwrap_or(d.pelvis_width),
            gravity,
            mode: self.mode,
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let command = cli.command.unwrap_or(Command::View(ViewArgs {
        scenario: DEFAULT_SCENARIO.into(),
        quit_after: None,
    }));
    match command {
        Command::View(args) => {
            let scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
            if let Some(s) = args.quit_after
                && !(s.is_finite() && s >= 0.0)
            {
                anyhow::bail!("--quit-after {s} must be a non-negative number of seconds");
            }
            gaitlab::viewer::app::run(scenario, args.quit_after)?;
        }
        Command::Render(args) => {
            let scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
            let start = std::time::Instant::now();
            let (image, _, _, adapter) =
                gaitlab::viewer::render_scenario(scenario, args.at, args.size.0, args.size.1)?;
            image.save_png(&args.out)?;
            eprintln!(
                "wrote {} ({}x{}, {adapter}, {:.1} s with the simulation)",
                args.out.display(),
                image.width,
                image.height,
                start.elapsed().as_secs_f64()
            );
        }
        Command::Gait(args) => {
            let gait = Gait::try_from(args.params()).context("invalid gait")?;
            let step = gait.nominal(args.stance_foot);
            let text = if args.json {
                serde_json::to_string_pretty(&report::GaitJson::from(&step))?
            } else {
                report::gait_table(&step)
            };
            println!("{text}");
        }
        Command::Run(args) => {
            let scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
            let summary = match &args.rrd {
                Some(path) => {
                    let model = gaitlab::robot::RobotDescription::bolt().model;
                    let mut recorder = gaitlab::record::Recorder::create(
                        path,
                        &model,
                        gaitlab::record::FRAME_EVERY,
                    )?;
                    let summary = gaitlab::headless::run_scenario(
                        &scenario,
                        args.duration,
                        &mut recorder,
                        true,
                    )?;
                    recorder.finish()?;
                    summary
                }
                None => gaitlab::headless::run_scenario(
                    &scenario,
                    args.duration,
                    &mut gaitlab::headless::NoSink,
                    true,
                )?,
            };
            println!("{}", summary.report());
            if let Some(path) = &args.summary {
                let json = serde_json::to_string_pretty(&summary)?;
                std::fs::write(path, json + "\n")
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            if !summary.passed() {
                anyhow::bail!("scenario `{}` did not meet its expectations", scenario.name);
            }
        }
    }
    Ok(())
}
