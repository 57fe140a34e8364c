//! Many runs: push-recovery envelopes ([`push`]) and gait maps ([`gait`]), on every core and as
//! the shards of a batch engine's job array.
//!
//! A sweep is a numbered list of independent cells. Each cell is a pure function of the sweep's
//! [`SweepSpec`] and its index: the numbers do not depend on the threads, the shards or the
//! order in which cells run, only the timings (`wall_s` and the summaries' `*_us` and
//! `real_time_factor`, which [`without_timings`] removes) do.
//!
//! The output folder holds one sweep:
//! - `sweep-spec.json`: what the sweep is; a folder that holds another sweep is refused;
//! - `cells/cell-NNNNN.json`: one per finished cell, written to a temporary name and renamed, so
//!   that an interrupted run (Ctrl-C, a cancelled job) leaves only whole cells; `--resume` skips
//!   them;
//! - once every cell is there (a whole run, or [`merge`] of the shards' folders): `sweep.json`
//!   (the spec and every cell, in index order), `sweep.csv` (one row per cell), the pictures
//!   of [`plot`] and `summary.txt`, the figures of [`summary`].
//!
//! Cells run in parallel on a rayon pool, each run single-threaded. `--shard K/N` runs the cells
//! whose index is K modulo N; without it, a Slurm job array's `SLURM_ARRAY_TASK_ID` (less
//! `SLURM_ARRAY_TASK_MIN`) and `SLURM_ARRAY_TASK_COUNT` choose the shard.

pub mod gait;
pub mod plot;
pub mod push;
pub mod summary;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The most cells a sweep may have.
pub(crate) const MAX_CELLS: usize = 100_000;

/// What a sweep computes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SweepSpec {
    /// The largest recovered push per direction and phase.
    Push(push::PushSpec),
    /// The gait map: every (ω, Ts, vx, vy) cell, refused or run.
    Gait(Box<gait::GaitSweepSpec>),
}

impl SweepSpec {
    /// Refuses a spec that cannot run, with the reason.
    pub fn validate(&self) -> anyhow::Result<()> {
        match self {
            SweepSpec::Push(s) => s.validate(),
            SweepSpec::Gait(s) => s.validate(),
        }
    }

    /// The number of cells.
    pub fn cell_count(&self) -> usize {
        match self {
            SweepSpec::Push(s) => s.cell_count(),
            SweepSpec::Gait(s) => s.cell_count(),
        }
    }

    /// What every cell shares, computed once per process (the push sweep's first run).
    pub fn prepare(&self) -> anyhow::Result<Prepared> {
        self.validate()?;
        Ok(match self {
            SweepSpec::Push(s) => Prepared::Push(Box::new(s.prepare()?)),
            SweepSpec::Gait(s) => Prepared::Gait(Box::new(s.prepare()?)),
        })
    }
}

/// A sweep ready to run its cells.
pub enum Prepared {
    /// A push sweep after its first run.
    Push(Box<push::Prepared>),
    /// A gait map.
    Gait(Box<gait::Prepared>),
}

impl Prepared {
    /// Cell `index`, with its index and wall time [s] added.
    pub(crate) fn run_cell(&self, index: usize) -> anyhow::Result<Value> {
        let t = Instant::now();
        let mut cell = match self {
            Prepared::Push(p) => serde_json::to_value(p.run_cell(index)?),
            Prepared::Gait(p) => serde_json::to_value(p.run_cell(index)?),
        }
        .context("a cell cannot be written as JSON")?;
        if let Value::Object(map) = &mut cell {
            map.insert("index".into(), index.into());
            map.insert("wall_s".into(), t.elapsed().as_secs_f64().into());
        }
        Ok(cell)
    }

    /// Runs `cells` on `threads` workers (default: every core), handing each result to `done`
    /// as it finishes.
    pub fn run_cells(
        &self,
        cells: &[usize],
        threads: Option<usize>,
        done: &(dyn Fn(usize, Value) -> anyhow::Result<()> + Sync),
    ) -> anyhow::Result<()> {
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            if n == 0 {
                bail!("--threads must be at least 1");
            }
            pool = pool.num_threads(n);
        }
        let pool = pool.build().context("cannot start the worker threads")?;
        pool.install(|| {
            use rayon::prelude::*;
            cells.par_iter().try_for_each(|&i| {
                let cell = self.run_cell(i).with_context(|| format!("cell {i}"))?;
                done(i, cell)
            })
        })
    }
}

/// Which cells one process runs: those whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 0.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 0 ≤ K < N.
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}` is not K/N"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: K is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: N is not a number"))?;
        if n == 0 || k >= n {
            return Err(format!("shard `{s}` needs 0 ≤ K < N"));
        }
        Ok(Self { index: k, count: n })
    }
}

impl Shard {
    /// The shard of a Slurm job-array task, from `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_MIN`
    /// (0 when unset), `SLURM_ARRAY_TASK_STEP` (1 when unset) and `SLURM_ARRAY_TASK_COUNT`;
    /// `None` outside a job array.
    pub fn from_slurm_env() -> anyhow::Result<Option<Self>> {
        let var = |name: &str| std::env::var(name).ok();
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let num = |name: &str, v: &str| -> anyhow::Result<usize> {
            v.trim()
                .parse()
                .with_context(|| format!("{name}={v} is not a task number"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        let count = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let step = match var("SLURM_ARRAY_TASK_STEP") {
            Some(s) => num("SLURM_ARRAY_TASK_STEP", &s)?.max(1),
            None => 1,
        };
        let index = id
            .checked_sub(min)
            .filter(|k| k % step == 0)
            .map(|k| k / step)
            .filter(|k| *k < count)
            .with_context(|| {
                format!("array task {id} is outside {min}..{min}+{count}: use a contiguous --array")
            })?;
        Ok(Some(Self { index, count }))
    }

    /// Whether cell `i` belongs to this shard.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// How a sweep runs.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads (default: every core).
    pub threads: Option<usize>,
    /// The cells this process runs.
    pub shard: Shard,
    /// Skip the cells already in the folder.
    pub resume: bool,
    /// A progress bar on stderr (when it is a terminal).
    pub progress: bool,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Cells run by this process.
    pub ran: usize,
    /// Cells of this shard found finished and skipped.
    pub skipped: usize,
    /// Whether every cell of the sweep is now in the folder and the merged outputs were written.
    pub complete: bool,
    /// Wall time of the cells [s].
    pub wall: f64,
}

const SPEC_FILE: &str = "sweep-spec.json";
const CELLS_DIR: &str = "cells";

fn cell_path(dir: &Path, i: usize) -> PathBuf {
    dir.join(CELLS_DIR).join(format!("cell-{i:05}.json"))
}

/// Writes `bytes` to `path` through a temporary file, synced, and a rename, so that a reader
/// (or an interrupted run) never sees half a file. The temporary name carries the host, the
/// process and the thread, which shards sharing a folder on a cluster's file system never share.
fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    use std::io::Write as _;
    let host = std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .unwrap_or_default();
    let thread = format!("{:?}", std::thread::current().id());
    let tag: String = format!("{}-{}-{thread}", host.trim(), std::process::id())
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
        .collect();
    let tmp = path.with_extension(format!("tmp-{tag}"));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes.as_ref())?;
        f.sync_all()
    };
    write().with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// Whether `path` holds a whole cell (a JSON object): a file cut short by a crash does not
/// count, so that `--resume` runs the cell again.
fn is_cell(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .is_some_and(|v| v.is_object())
}

fn read_spec(dir: &Path) -> anyhow::Result<Option<SweepSpec>> {
    let path = dir.join(SPEC_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text)
        .map(Some)
        .with_context(|| format!("{} is not a sweep spec", path.display()))
}

/// Makes `dir` the folder of `spec`: new, or already this sweep's. Several shards may start
/// in one folder together: the first writes the spec, the others find it. Returns the indices
/// of the finished cells.
fn prepare_dir(dir: &Path, spec: &SweepSpec, resume: bool) -> anyhow::Result<Vec<usize>> {
    let spec_path = dir.join(SPEC_FILE);
    let check = |existing: SweepSpec| -> anyhow::Result<()> {
        if existing != *spec {
            bail!(
                "{} holds another sweep ({}): give a new --out folder",
                dir.display(),
                spec_path.display()
            );
        }
        Ok(())
    };
    match read_spec(dir)? {
        Some(existing) => check(existing)?,
        None => {
            // Only what a shard starting beside us may have made so far.
            let foreign = std::fs::read_dir(dir).ok().is_some_and(|entries| {
                entries.flatten().any(|e| {
                    let name = e.file_name().to_string_lossy().to_string();
                    name != CELLS_DIR && !name.starts_with(SPEC_FILE)
                })
            });
            if foreign {
                bail!(
                    "{} is not empty and holds no sweep: give a new --out folder",
                    dir.display()
                );
            }
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            let text = serde_json::to_string_pretty(spec)?;
            let created = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&spec_path);
            match created {
                Ok(mut f) => {
                    use std::io::Write as _;
                    f.write_all(text.as_bytes())
                        .and_then(|()| f.sync_all())
                        .with_context(|| format!("cannot write {}", spec_path.display()))?;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    // Another shard is writing it: wait for the whole file.
                    let mut existing = None;
                    for _ in 0..100 {
                        existing = read_spec(dir).ok().flatten();
                        if existing.is_some() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(20));
                    }
                    check(
                        existing
                            .with_context(|| format!("{} stays unreadable", spec_path.display()))?,
                    )?;
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot write {}", spec_path.display()));
                }
            }
        }
    }
    std::fs::create_dir_all(dir.join(CELLS_DIR))
        .with_context(|| format!("cannot create {}", dir.join(CELLS_DIR).display()))?;
    let done: Vec<usize> = (0..spec.cell_count())
        .filter(|&i| is_cell(&cell_path(dir, i)))
        .collect();
    if !done.is_empty() && !resume {
        bail!(
            "{} already holds {} finished cells of this sweep: pass --resume to skip them",
            dir.display(),
            done.len()
        );
    }
    Ok(done)
}

/// A progress bar on stderr: cells done, cells total, ETA.
struct Progress {
    total: usize,
    done: AtomicUsize,
    start: Instant,
    show: bool,
    lock: Mutex<()>,
}

impl Progress {
    fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if !self.show {
            return;
        }
        let _guard = self.lock.lock();
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = elapsed / done as f64 * (self.total - done) as f64;
        let bar = 30 * done / self.total.max(1);
        eprint!(
            "\r[{}{}] {done}/{} cells, {:.0} s, ETA {:.0} s   ",
            "#".repeat(bar),
            " ".repeat(30 - bar),
            self.total,
            elapsed,
            eta
        );
        let _ = std::io::stderr().flush();
    }
}

/// Runs this shard's unfinished cells of `spec` into `dir`, then writes the merged outputs if
/// every cell of the sweep is there.
pub fn run(spec: &SweepSpec, dir: &Path, options: &RunOptions) -> anyhow::Result<RunReport> {
    spec.validate()?;
    if options.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    let done = prepare_dir(dir, spec, options.resume)?;
    let todo: Vec<usize> = (0..spec.cell_count())
        .filter(|&i| options.shard.has(i) && !done.contains(&i))
        .collect();
    let skipped = done.iter().filter(|&&i| options.shard.has(i)).count();
    let start = Instant::now();
    if !todo.is_empty() {
        let prepared = spec.prepare()?;
        let progress = Progress {
            total: todo.len(),
            done: AtomicUsize::new(0),
            start,
            show: options.progress && std::io::stderr().is_terminal(),
            lock: Mutex::new(()),
        };
        prepared.run_cells(&todo, options.threads, &|i, cell| {
            write_atomic(&cell_path(dir, i), &serde_json::to_string_pretty(&cell)?)?;
            progress.tick();
            Ok(())
        })?;
        if progress.show {
            eprintln!();
        }
    }
    let complete = (0..spec.cell_count()).all(|i| is_cell(&cell_path(dir, i)));
    if complete {
        merge(&[dir.to_path_buf()], dir)?;
    }
    Ok(RunReport {
        ran: todo.len(),
        skipped,
        complete,
        wall: start.elapsed().as_secs_f64(),
    })
}

/// A cell as a sweep's files hold it: the cell of its kind ([`push::PushCell`],
/// [`gait::GaitCell`]), its index and the wall time it took. The files and the shards carry
/// cells as JSON; whatever reads one reads it as this.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record<C> {
    /// Its index in the sweep.
    pub index: usize,
    /// The wall time it took [s].
    pub wall_s: f64,
    /// The cell.
    #[serde(flatten)]
    pub cell: C,
}

/// Reads a number that JSON may hold as `null`: serde_json writes NaN (a run with no complete
/// step has no mean flight) as `null`, which comes back as NaN.
pub(crate) fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A cell's JSON as the typed record of its kind.
pub fn record<C: serde::de::DeserializeOwned>(value: &Value) -> anyhow::Result<Record<C>> {
    serde_json::from_value(value.clone()).context("a sweep cell of another kind or version")
}

/// The merged result: the spec and every cell in index order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Merged {
    /// What the sweep is.
    pub spec: SweepSpec,
    /// Every cell, in index order.
    pub cells: Vec<Value>,
}

impl Merged {
    /// The cells of a push sweep.
    pub fn push_cells(&self) -> anyhow::Result<Vec<Record<push::PushCell>>> {
        self.typed_cells()
    }

    /// The cells of a gait map.
    pub fn gait_cells(&self) -> anyhow::Result<Vec<Record<gait::GaitCell>>> {
        self.typed_cells()
    }

    fn typed_cells<C: serde::de::DeserializeOwned>(&self) -> anyhow::Result<Vec<Record<C>>> {
        self.cells
            .iter()
            .enumerate()
            .map(|(k, c)| record(c).with_context(|| format!("cell {k} of the merged sweep")))
            .collect()
    }
}

/// Merges the cells of one sweep from the shards' folders `dirs` into `out`: `sweep.json`,
/// `sweep.csv` and the pictures, as a single run writes them. Every folder must hold the same
/// sweep, and together every cell.
pub fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<Merged> {
    let Some(first) = dirs.first() else {
        bail!("merge needs at least one sweep folder");
    };
    let spec = read_spec(first)?
        .with_context(|| format!("{} holds no sweep ({SPEC_FILE})", first.display()))?;
    for d in &dirs[1..] {
        let other = read_spec(d)?
            .with_context(|| format!("{} holds no sweep ({SPEC_FILE})", d.display()))?;
        if other != spec {
            bail!(
                "{} and {} hold different sweeps",
                first.display(),
                d.display()
            );
        }
    }
    let mut cells = Vec::with_capacity(spec.cell_count());
    let mut missing = Vec::new();
    for i in 0..spec.cell_count() {
        match dirs.iter().map(|d| cell_path(d, i)).find(|p| is_cell(p)) {
            Some(path) => {
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                cells.push(
                    serde_json::from_str(&text)
                        .with_context(|| format!("{} is not a cell", path.display()))?,
                );
            }
            None => missing.push(i),
        }
    }
    if !missing.is_empty() {
        bail!(
            "{} of {} cells are missing (first: {}); run the remaining shards, or the sweep with --resume",
            missing.len(),
            spec.cell_count(),
            missing[0]
        );
    }
    let merged = Merged { spec, cells };
    if let Some(existing) = read_spec(out)?
        && existing != merged.spec
    {
        bail!(
            "{} holds another sweep: merge into a new folder",
            out.display()
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    if out != first.as_path() && read_spec(out)?.is_none() {
        write_atomic(
            &out.join(SPEC_FILE),
            &serde_json::to_string_pretty(&merged.spec)?,
        )?;
    }
    write_atomic(
        &out.join("sweep.json"),
        &serde_json::to_string_pretty(&merged)?,
    )?;
    write_atomic(&out.join("sweep.csv"), csv(&merged))?;
    plot::pictures(&merged, out)?;
    write_atomic(
        &out.join("summary.txt"),
        &(summary::summary(&merged)? + "\n"),
    )?;
    Ok(merged)
}

/// One CSV row per cell, the columns of the sweep's kind.
pub fn csv(merged: &Merged) -> String {
    let columns: &[&str] = match merged.spec {
        SweepSpec::Push(_) => push::CSV_COLUMNS,
        SweepSpec::Gait(_) => gait::CSV_COLUMNS,
    };
    let mut out = columns.join(",");
    out.push('\n');
    for cell in &merged.cells {
        let row: Vec<String> = columns
            .iter()
            .map(
                |c| match cell.pointer(&format!("/{}", c.replace('.', "/"))) {
                    None | Some(Value::Null) => String::new(),
                    Some(Value::String(s)) => format!("\"{}\"", s.replace('"', "\"\"")),
                    Some(Value::Array(a)) => format!(
                        "\"{}\"",
                        a.iter().map(Value::to_string).collect::<Vec<_>>().join(" ")
                    ),
                    Some(v) => v.to_string(),
                },
            )
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// `value` without its timings (`wall_s`, `real_time_factor`, `*_us`), which are the only
/// numbers that differ between two runs of the same cells.
pub fn without_timings(value: &Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(k, _)| {
                    !(k.as_str() == "wall_s"
                        || k.as_str() == "real_time_factor"
                        || k.ends_with("_us"))
                })
                .map(|(k, v)| (k.clone(), without_timings(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_timings).collect()),
        v => v.clone(),
    }
}

/// A range of values `a:b:n` (n values from a to b, ends included) or one value `a`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// How many, ≥ 1.
    pub count: usize,
}

impl std::str::FromStr for Range {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let num = |p: &str| -> Result<f64, String> {
            let v: f64 = p
                .trim()
                .parse()
                .map_err(|_| format!("range `{s}`: `{p}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("range `{s}`: `{p}` is not finite"))
            }
        };
        let range = match parts.as_slice() {
            [a] => Range {
                from: num(a)?,
                to: num(a)?,
                count: 1,
            },
            [a, b, n] => Range {
                from: num(a)?,
                to: num(b)?,
                count: n
                    .trim()
                    .parse()
                    .map_err(|_| format!("range `{s}`: `{n}` is not a count"))?,
            },
            _ => return Err(format!("range `{s}` is neither a:b:n nor one value")),
        };
        if range.count == 0 {
            return Err(format!("range `{s}` is empty (n = 0)"));
        }
        if range.count == 1 && range.from != range.to {
            return Err(format!(
                "range `{s}`: one value cannot span {}..{}",
                range.from, range.to
            ));
        }
        Ok(range)
    }
}

impl Range {
    /// The values, from `from` to `to`, evenly spaced.
    pub fn values(&self) -> Vec<f64> {
        if self.count == 1 {
            return vec![self.from];
        }
        // Rounded to 1e-12, so that -0.3:0.9:4 gives 0.1 and not 0.09999999999999998.
        (0..self.count)
            .map(|k| self.from + (self.to - self.from) * k as f64 / (self.count - 1) as f64)
            .map(|v| (v * 1e12).round() / 1e12)
            .collect()
    }
}
