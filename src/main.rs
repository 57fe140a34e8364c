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
    /// Many runs on every core, or as the shards of a Slurm job array: push envelopes, gait maps.
    #[command(subcommand)]
    Sweep(SweepCommand),
}

#[derive(Subcommand)]
enum SweepCommand {
    /// The largest recovered push on the base per direction and phase of the step.
    Push(PushSweepArgs),
    /// The gait map: every (ω, Ts, vx, vy) of a grid, refused or run on the robot.
    Gait(GaitSweepArgs),
    /// Merge the cells of one sweep from the shards' folders into sweep.json, sweep.csv and
    /// pictures, as a single run writes them.
    Merge(MergeArgs),
    /// Two push sweeps of the same cells side by side (say `--model robot` and `--model
    /// template`): one polar plot, the second's minimum over the phases on the first.
    Compare(CompareArgs),
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The first sweep's folder (drawn in full).
    first: std::path::PathBuf,
    /// The second sweep's folder (its minimum over the phases).
    second: std::path::PathBuf,
    /// The picture to write: FILE.png and FILE.svg, whatever extension is given.
    #[arg(long)]
    out: std::path::PathBuf,
}

/// How a sweep runs.
#[derive(clap::Args)]
struct SweepRunArgs {
    /// The output folder: one sweep per folder.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only the cells whose index is K modulo N (default: a Slurm job array's task, else
    /// every cell).
    #[arg(long)]
    shard: Option<gaitlab::sweep::Shard>,
    /// Skip the cells already finished in the folder.
    #[arg(long)]
    resume: bool,
}

impl SweepRunArgs {
    fn run(&self, spec: &gaitlab::sweep::SweepSpec) -> anyhow::Result<()> {
        let shard = match self.shard {
            Some(s) => s,
            None => gaitlab::sweep::Shard::from_slurm_env()?.unwrap_or_default(),
        };
        let options = gaitlab::sweep::RunOptions {
            threads: self.threads,
            shard,
            resume: self.resume,
            progress: true,
        };
        let report = gaitlab::sweep::run(spec, &self.out, &options)?;
        eprintln!(
            "{} cells run ({} skipped) in {:.1} s on shard {}/{}; {}",
            report.ran,
            report.skipped,
            report.wall,
            shard.index,
            shard.count,
            if report.complete {
                format!(
                    "every cell is there: wrote {}/sweep.json",
                    self.out.display()
                )
            } else {
                "other shards' cells are missing: `gaitlab sweep merge` once they are done".into()
            }
        );
        if report.complete {
            print_summary(&self.out)?;
        }
        Ok(())
    }
}

#[derive(clap::Args)]
struct PushSweepArgs {
    /// A built-in scenario or a TOML file.
    #[arg(long, default_value = "walk-in-place")]
    scenario: String,
    /// Push the robot, or the template model (the CoM's velocity changes by J/m).
    #[arg(long, value_enum, default_value = "robot")]
    model: gaitlab::sweep::push::Model,
    /// Directions in the horizontal plane, from the heading.
    #[arg(long, default_value_t = 4)]
    directions: usize,
    /// Phases of the step, from its touchdown.
    #[arg(long, default_value_t = 4)]
    phases: usize,
    /// Consecutive steps pushed, each at every phase: 2 pushes both stance feet.
    #[arg(long, default_value_t = 1)]
    steps: usize,
    /// The largest impulse tried [N·s].
    #[arg(long, default_value_t = 3.0)]
    max_impulse: f64,
    /// The step between impulses [N·s].
    #[arg(long, default_value_t = 0.15)]
    resolution: f64,
    /// The pushed step is the first from this time on [s] (default: 2 s after the last gait change).
    #[arg(long)]
    after: Option<f64>,
    /// The physics engine, instead of the scenario's `[sim] engine`.
    #[arg(long, value_enum)]
    engine: Option<gaitlab::sim::Engine>,
    #[command(flatten)]
    run: SweepRunArgs,
}

#[derive(clap::Args)]
struct GaitSweepArgs {
    /// ω [rad/s]: a:b:n (n values from a to b) or one value.
    #[arg(long, allow_hyphen_values = true)]
    omega: gaitlab::sweep::Range,
    /// Ts [s]: a:b:n or one value.
    #[arg(long, allow_hyphen_values = true)]
    stance_time: gaitlab::sweep::Range,
    /// vx [m/s]: a:b:n or one value.
    #[arg(long, allow_hyphen_values = true, default_value = "0")]
    vx: gaitlab::sweep::Range,
    /// vy [m/s]: a:b:n or one value.
    #[arg(long, allow_hyphen_values = true, default_value = "0")]
    vy: gaitlab::sweep::Range,
    /// z0 [m].
    #[arg(long, default_value_t = 0.3)]
    com_height: f64,
    /// The torque limit of every joint [N·m] (default: the URDF's effort limit, Bolt's
    /// hardware).
    #[arg(long)]
    torque_limit: Option<f64>,
    /// Only the nominal gait and the stepper's verdict, no closed-loop run.
    #[arg(long)]
    nominal_only: bool,
    /// The physics engine of the closed-loop runs (mujoco needs a build with `--features
    /// mujoco`).
    #[arg(long, value_enum, default_value = "rapier")]
    engine: gaitlab::sim::Engine,
    #[command(flatten)]
    run: SweepRunArgs,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The shards' folders (one sweep).
    #[arg(required = true)]
    dirs: Vec<std::path::PathBuf>,
    /// Where to write the merged outputs (default: the first folder).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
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
    /// The physics engine, instead of the scenario's `[sim] engine`, kept for every scenario
    /// loaded in the viewer (mujoco needs a build with `--features mujoco`).
    #[arg(long, value_enum)]
    engine: Option<gaitlab::sim::Engine>,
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
    /// rough-terrain, walking, sneaking, run-in-place, run-forward, paper-fig2-8nm, …) or a TOML file.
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
    /// The physics engine, instead of the scenario's `[sim] engine` (mujoco needs a build with
    /// `--features mujoco`).
    #[arg(long, value_enum)]
    engine: Option<gaitlab::sim::Engine>,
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
        engine: None,
    }));
    match command {
        Command::View(args) => view(args),
        Command::Render(args) => render(args),
        Command::Sweep(SweepCommand::Push(args)) => sweep_push(args),
        Command::Sweep(SweepCommand::Gait(args)) => sweep_gait(args),
        Command::Sweep(SweepCommand::Compare(args)) => sweep_compare(args),
        Command::Sweep(SweepCommand::Merge(args)) => sweep_merge(args),
        Command::Gait(args) => gait(args),
        Command::Run(args) => run_headless(args),
    }
}

/// `gaitlab view`: the viewer on a scenario.
fn view(args: ViewArgs) -> anyhow::Result<()> {
    let scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
    if let Some(s) = args.quit_after
        && !(s.is_finite() && s >= 0.0)
    {
        anyhow::bail!("--quit-after {s} must be a non-negative number of seconds");
    }
    gaitlab::viewer::app::run(scenario, args.engine, args.quit_after)?;
    Ok(())
}

/// `gaitlab render`: one instant of a scenario to a PNG.
fn render(args: RenderArgs) -> anyhow::Result<()> {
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
    Ok(())
}

/// `gaitlab sweep push`: a push-recovery envelope.
fn sweep_push(args: PushSweepArgs) -> anyhow::Result<()> {
    let mut scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
    if let Some(engine) = args.engine {
        scenario.file.sim.engine = engine;
    }
    let spec = gaitlab::sweep::SweepSpec::Push(gaitlab::sweep::push::PushSpec {
        scenario: args.scenario.clone(),
        scenario_toml: toml::to_string(&scenario.file)?,
        model: args.model,
        directions: args.directions,
        phases: args.phases,
        steps: args.steps,
        max_impulse: args.max_impulse,
        resolution: args.resolution,
        after: args.after,
        window: gaitlab::sweep::push::WINDOW,
    });
    args.run.run(&spec)?;
    Ok(())
}

/// `gaitlab sweep gait`: a gait map.
fn sweep_gait(args: GaitSweepArgs) -> anyhow::Result<()> {
    let spec = gaitlab::sweep::SweepSpec::Gait(Box::new(gaitlab::sweep::gait::GaitSweepSpec {
        omega: args.omega,
        stance_time: args.stance_time,
        vx: args.vx,
        vy: args.vy,
        com_height: args.com_height,
        pelvis_width: gaitlab::gait::Preset::LipmWalking.gait().pelvis_width,
        mode: None,
        stepper: Default::default(),
        capability: Default::default(),
        torque_limit: match args.torque_limit {
            Some(limit) => limit,
            None => gaitlab::robot::RobotDescription::bolt()
                .model
                .effort_limit()
                .context("the URDF gives its joints no effort limit")?,
        },
        switch_at: gaitlab::sweep::gait::SWITCH_AT,
        run_for: gaitlab::sweep::gait::RUN_FOR,
        nominal_only: args.nominal_only,
        engine: args.engine,
    }));
    args.run.run(&spec)?;
    Ok(())
}

/// `gaitlab sweep compare`: two push sweeps in one picture.
fn sweep_compare(args: CompareArgs) -> anyhow::Result<()> {
    let read = |dir: &std::path::Path| -> anyhow::Result<gaitlab::sweep::Merged> {
        let path = dir.join("sweep.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{} is not a merged sweep", path.display()))
    };
    let svg = gaitlab::sweep::plot::compare(&read(&args.first)?, &read(&args.second)?)?;
    gaitlab::sweep::plot::write(&svg, &args.out.with_extension(""))?;
    eprintln!(
        "wrote {} and {}",
        args.out.with_extension("png").display(),
        args.out.with_extension("svg").display()
    );
    Ok(())
}

/// `gaitlab sweep merge`: the shards of one sweep into one result.
fn sweep_merge(args: MergeArgs) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(|| args.dirs[0].clone());
    let merged = gaitlab::sweep::merge(&args.dirs, &out)?;
    eprintln!(
        "merged {} cells into {}/sweep.json",
        merged.cells.len(),
        out.display()
    );
    print_summary(&out)
}

/// Prints the summary that a complete sweep (or its merge) wrote into `dir`.
fn print_summary(dir: &std::path::Path) -> anyhow::Result<()> {
    let path = dir.join("summary.txt");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    print!("{text}");
    Ok(())
}

/// `gaitlab gait`: the nominal gait of a parameter set.
fn gait(args: GaitArgs) -> anyhow::Result<()> {
    let gait = Gait::try_from(args.params()).context("invalid gait")?;
    let step = gait.nominal(args.stance_foot);
    let text = if args.json {
        serde_json::to_string_pretty(&report::GaitJson::from(&step))?
    } else {
        // What Bolt can do of it, at its URDF's torque limit.
        let capability = gaitlab::runner::bolt_capability(None, Default::default())?;
        report::gait_table(&step)
            + "\n"
            + &report::robot_line(&capability, &gait)
            + "\n"
            + &report::step_limits_line(&capability)
    };
    println!("{text}");
    Ok(())
}

/// `gaitlab run`: a scenario headless, its summary, and a recording with `--rrd`.
fn run_headless(args: RunArgs) -> anyhow::Result<()> {
    let mut scenario = gaitlab::scenario::Scenario::load(&args.scenario)?;
    if let Some(engine) = args.engine {
        scenario.file.sim.engine = engine;
    }
    let summary = match &args.rrd {
        Some(path) => {
            let model = gaitlab::robot::RobotDescription::bolt().model;
            let mut recorder =
                gaitlab::record::Recorder::create(path, &model, gaitlab::record::RECORD_EVERY)?;
            let summary =
                gaitlab::headless::run_scenario(&scenario, args.duration, &mut recorder, true)?;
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
    Ok(())
}
