//! The robustness panel: the current gait's push-recovery envelope as a polar plot (egui_plot,
//! seen from above, forward up), from a sweep file or computed in the background, with the
//! user's last click push marked on it: inside the envelope or beyond it.

use super::background::SweepJob;
use crate::sweep::plot::closed_curve;
use crate::sweep::push::PushCell;
use crate::sweep::{Merged, SweepSpec};
use crate::sweep::{Record, record};
use egui::{Color32, Ui};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};

/// One cell of an envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeCell {
    /// From the heading, counter-clockwise [°].
    pub direction_deg: f64,
    /// Phase index.
    pub phase: usize,
    /// The largest Δv recovered [m/s].
    pub max_dv: f64,
}

/// A push envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Where it came from, for the panel.
    pub source: String,
    /// Phases of the step.
    pub phases: usize,
    /// Every cell.
    pub cells: Vec<EnvelopeCell>,
}

impl Envelope {
    /// The envelope of push-sweep cells.
    pub(crate) fn from_cells(source: String, phases: usize, cells: &[Record<PushCell>]) -> Self {
        let cells = cells
            .iter()
            .map(|c| EnvelopeCell {
                direction_deg: c.cell.direction_deg,
                phase: c.index % phases.max(1),
                max_dv: c.cell.max_dv,
            })
            .collect();
        Self {
            source,
            phases,
            cells,
        }
    }

    /// The envelope of a merged sweep file; refused when it is not a push sweep.
    pub fn from_file(path: &std::path::Path) -> anyhow::Result<Self> {
        use anyhow::Context;
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let merged: Merged = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a merged sweep (sweep.json)", path.display()))?;
        let SweepSpec::Push(spec) = &merged.spec else {
            anyhow::bail!("{} is a gait map, not a push sweep", path.display());
        };
        Ok(Self::from_cells(
            format!("{} ({:?}, {})", spec.scenario, spec.model, path.display()),
            spec.phase_count(),
            &merged.push_cells()?,
        ))
    }

    /// The minimum over the phases per direction, in direction order.
    pub fn minimum(&self) -> Vec<(f64, f64)> {
        crate::sweep::plot::minimum_by_direction(
            self.cells.iter().map(|c| (c.direction_deg, c.max_dv)),
        )
    }

    /// The minimum envelope at `direction_deg`, interpolated between the directions swept.
    pub fn at(&self, direction_deg: f64) -> Option<f64> {
        let min = self.minimum();
        if min.is_empty() {
            return None;
        }
        if min.len() == 1 {
            return Some(min[0].1);
        }
        let d = direction_deg.rem_euclid(360.0);
        let n = min.len();
        for k in 0..n {
            let (a, va) = min[k];
            let (b, vb) = if k + 1 < n {
                min[k + 1]
            } else {
                (min[0].0 + 360.0, min[0].1)
            };
            for d in [d, d + 360.0] {
                if d >= a && d <= b {
                    let t = if b > a { (d - a) / (b - a) } else { 0.0 };
                    return Some(va + t * (vb - va));
                }
            }
        }
        Some(min[0].1)
    }
}

/// A click push as the envelope sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushMark {
    /// The CoM's change of velocity, horizontal [m/s].
    pub dv: f64,
    /// From the heading, counter-clockwise [°].
    pub direction_deg: f64,
}

/// What the panel asks the window for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RobustnessAction {
    /// Compute the current gait's envelope in the background.
    Compute,
    /// Open a sweep file.
    Load,
}

/// The panel's state.
#[derive(Default)]
pub struct Robustness {
    /// The envelope shown.
    pub envelope: Option<Envelope>,
    /// The background computation, while it runs.
    pub job: Option<(SweepJob, String, usize)>,
    /// Why the last load or computation failed.
    pub error: Option<String>,
}

impl Robustness {
    /// Starts computing `spec` (a push sweep) in the background, for `source`.
    pub fn compute(&mut self, spec: SweepSpec, source: String) {
        let SweepSpec::Push(push) = &spec else {
            self.error = Some("the robustness panel computes push sweeps only".into());
            return;
        };
        let phases = push.phase_count();
        let cells = (0..spec.cell_count()).collect();
        self.error = None;
        self.job = Some((SweepJob::spawn(spec, cells), source, phases));
    }

    /// Takes the background job's new cells into the envelope.
    pub fn poll(&mut self) {
        let Some((job, source, phases)) = &mut self.job else {
            return;
        };
        if job.poll() || job.finished() {
            let (done, total) = job.progress();
            let cells: anyhow::Result<Vec<Record<PushCell>>> =
                job.cells.values().map(record).collect();
            let cells = cells.unwrap_or_else(|e| {
                job.error.get_or_insert(format!("{e:#}"));
                Vec::new()
            });
            // A failed preparation leaves the envelope shown before.
            if !cells.is_empty() {
                let label = if done < total {
                    format!("{source}: {done} of {total} cells, incomplete")
                } else {
                    source.clone()
                };
                self.envelope = Some(Envelope::from_cells(label, *phases, &cells));
            }
        }
        if job.finished() {
            self.error = job.error.take();
            self.job = None;
        }
    }
}

/// Plot coordinates of a Δv at `deg` from forward, as the sweep's pictures draw them.
fn polar(r: f64, deg: f64) -> [f64; 2] {
    let (x, y) = crate::sweep::plot::polar(r, deg);
    [x, y]
}

/// The panel; returns what the window must do.
pub(crate) fn robustness_panel(
    ui: &mut Ui,
    r: &mut Robustness,
    last_push: Option<PushMark>,
) -> Option<RobustnessAction> {
    let action = robustness_controls(ui, r);
    let Some(env) = &r.envelope else {
        ui.small("No envelope yet: compute one, or load a sweep.json from `gaitlab sweep push`.");
        return action;
    };
    ui.small(&env.source);
    let verdict = last_push.map(|p| (p, env.at(p.direction_deg)));
    envelope_plot(ui, env, verdict);
    if let Some((p, limit)) = verdict {
        ui.label(match limit {
            Some(l) if p.dv <= l => format!(
                "last push: Δv {:.2} m/s at {:.0}°, inside the envelope ({l:.2})",
                p.dv, p.direction_deg
            ),
            Some(l) => format!(
                "last push: Δv {:.2} m/s at {:.0}°, beyond the envelope ({l:.2})",
                p.dv, p.direction_deg
            ),
            None => format!("last push: Δv {:.2} m/s at {:.0}°", p.dv, p.direction_deg),
        });
    }
    action
}

/// The compute (or cancel) and load buttons, the progress and the last error.
fn robustness_controls(ui: &mut Ui, r: &Robustness) -> Option<RobustnessAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        match &r.job {
            Some(_) => {
                if ui.button("Cancel").clicked()
                    && let Some((job, _, _)) = &r.job
                {
                    job.cancel();
                }
            }
            None => {
                if ui
                    .button("Compute envelope")
                    .on_hover_text(
                        "the current gait, torque limit and stepper, pushed in 8 directions at 2 phases on a spare core",
                    )
                    .clicked()
                {
                    action = Some(RobustnessAction::Compute);
                }
            }
        }
        if ui.button("Load sweep…").clicked() {
            action = Some(RobustnessAction::Load);
        }
    });
    if let Some((job, _, _)) = &r.job {
        let (done, total) = job.progress();
        ui.add(
            egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                .text(format!("{done}/{total} cells")),
        );
    }
    if let Some(e) = &r.error {
        ui.colored_label(Color32::from_rgb(220, 60, 60), e);
    }
    action
}

/// The envelope per phase, its minimum, and the last push green inside it or red beyond.
fn envelope_plot(ui: &mut Ui, env: &Envelope, verdict: Option<(PushMark, Option<f64>)>) {
    let closed = |v: &[(f64, f64)]| -> Vec<[f64; 2]> {
        closed_curve(v).into_iter().map(|(x, y)| [x, y]).collect()
    };
    Plot::new("envelope")
        .data_aspect(1.0)
        .height(220.0)
        .legend(Legend::default())
        .allow_scroll(false)
        .show(ui, |plot| {
            for k in 0..env.phases {
                let mut v: Vec<(f64, f64)> = env
                    .cells
                    .iter()
                    .filter(|c| c.phase == k)
                    .map(|c| (c.direction_deg, c.max_dv))
                    .collect();
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                plot.line(Line::new(format!("phase {k}"), PlotPoints::from(closed(&v))).width(1.0));
            }
            plot.line(
                Line::new("minimum Δv [m/s]", PlotPoints::from(closed(&env.minimum())))
                    .width(3.0)
                    .color(Color32::WHITE),
            );
            if let Some((p, limit)) = verdict {
                let inside = limit.is_some_and(|l| p.dv <= l);
                plot.points(
                    Points::new("last push", vec![polar(p.dv, p.direction_deg)])
                        .radius(5.0)
                        .color(if inside {
                            Color32::from_rgb(80, 200, 80)
                        } else {
                            Color32::from_rgb(230, 60, 60)
                        }),
                );
            }
        });
}
