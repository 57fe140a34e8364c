//! The gait explorer: a map over two of the gait sliders (say vx × ω) at the other sliders'
//! current values. The stepper's verdict on every cell comes at once (refused, and by which
//! bound); the accepted cells then run on the robot in the background, from LIPM walking, and
//! turn into falls, walks or runs. Clicking a cell sets the sliders to it.

use super::background::SweepJob;
use crate::gait::GaitParams;
use crate::sweep::gait::GaitSweepSpec;
use crate::sweep::gait::{GaitCell, Outcome};
use crate::sweep::record;
use crate::sweep::{Range, SweepSpec};
use egui::{Color32, Sense, Ui};

/// A slider of the gait panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// ω [rad/s].
    Omega,
    /// Ts [s].
    StanceTime,
    /// vx [m/s].
    Vx,
    /// vy [m/s].
    Vy,
}

impl Axis {
    /// Every axis.
    pub const ALL: [Axis; 4] = [Axis::Omega, Axis::StanceTime, Axis::Vx, Axis::Vy];

    /// Its label.
    pub fn label(self) -> &'static str {
        match self {
            Axis::Omega => "ω [rad/s]",
            Axis::StanceTime => "Ts [s]",
            Axis::Vx => "vx [m/s]",
            Axis::Vy => "vy [m/s]",
        }
    }

    /// The gait panel's slider range.
    pub fn range(self) -> (f64, f64) {
        match self {
            Axis::Omega => (3.0, 14.0),
            Axis::StanceTime => (0.05, 0.5),
            Axis::Vx => (-0.6, 1.5),
            Axis::Vy => (-0.3, 0.3),
        }
    }

    fn get(self, g: &GaitParams) -> f64 {
        match self {
            Axis::Omega => g.omega,
            Axis::StanceTime => g.stance_time,
            Axis::Vx => g.vx,
            Axis::Vy => g.vy,
        }
    }

    fn set(self, g: &mut GaitParams, v: f64) {
        match self {
            Axis::Omega => g.omega = v,
            Axis::StanceTime => g.stance_time = v,
            Axis::Vx => g.vx = v,
            Axis::Vy => g.vy = v,
        }
    }
}

/// A map as computed: the axes it was computed on stay with it when the boxes change.
pub struct Map {
    /// Its spec.
    pub spec: GaitSweepSpec,
    /// Its rows.
    pub rows: Axis,
    /// Its columns.
    pub cols: Axis,
    /// Its cells, by index.
    pub cells: std::collections::BTreeMap<usize, GaitCell>,
}

/// The explorer's state.
pub struct Explorer {
    /// The map's rows.
    pub rows: Axis,
    /// The map's columns.
    pub cols: Axis,
    /// Values per axis.
    pub n: usize,
    /// The map computed: its spec, its rows and columns, and its cells, by index.
    pub map: Option<Map>,
    job: Option<SweepJob>,
    /// Why the last map failed.
    pub error: Option<String>,
    /// How the robot's limits judge the cells: the session's, set by the window.
    pub capability: crate::robot::CapabilityConfig,
    /// The engine of the closed-loop runs: the viewer's.
    pub engine: crate::sim::Engine,
}

impl Default for Explorer {
    fn default() -> Self {
        Self {
            rows: Axis::Omega,
            cols: Axis::Vx,
            n: 7,
            map: None,
            job: None,
            error: None,
            capability: Default::default(),
            engine: Default::default(),
        }
    }
}

impl Explorer {
    /// The map's spec around `gait`, judged by `stepper`, at `torque_limit`.
    pub fn spec(
        &self,
        gait: &GaitParams,
        stepper: &crate::stepper::StepperConfig,
        torque_limit: f64,
        nominal_only: bool,
    ) -> GaitSweepSpec {
        let range = |axis: Axis| {
            if axis == self.rows || axis == self.cols {
                let (a, b) = axis.range();
                Range {
                    from: a,
                    to: b,
                    count: self.n,
                }
            } else {
                let v = axis.get(gait);
                Range {
                    from: v,
                    to: v,
                    count: 1,
                }
            }
        };
        GaitSweepSpec {
            omega: range(Axis::Omega),
            stance_time: range(Axis::StanceTime),
            vx: range(Axis::Vx),
            vy: range(Axis::Vy),
            com_height: gait.com_height,
            pelvis_width: gait.pelvis_width,
            mode: gait.mode.filter(|m| *m == crate::gait::Mode::Sneaking),
            stepper: *stepper,
            torque_limit,
            capability: self.capability,
            switch_at: crate::sweep::gait::SWITCH_AT,
            run_for: crate::sweep::gait::RUN_FOR,
            nominal_only,
            engine: self.engine,
        }
    }

    /// Computes the stepper's verdict on every cell now, and starts the closed-loop runs of
    /// the accepted ones in the background.
    pub fn compute(
        &mut self,
        gait: &GaitParams,
        stepper: &crate::stepper::StepperConfig,
        torque_limit: f64,
    ) {
        self.error = None;
        if self.rows == self.cols {
            self.error = Some("choose two different axes".into());
            return;
        }
        let nominal = self.spec(gait, stepper, torque_limit, true);
        let cells = match SweepSpec::Gait(Box::new(nominal.clone())).prepare() {
            Ok(p) => (0..nominal.cell_count())
                .map(|i| {
                    let cell = p.run_cell(i)?;
                    Ok((i, record::<GaitCell>(&cell)?.cell))
                })
                .collect::<anyhow::Result<std::collections::BTreeMap<_, _>>>(),
            Err(e) => Err(e),
        };
        let cells = match cells {
            Ok(c) => c,
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                return;
            }
        };
        let accepted: Vec<usize> = cells
            .iter()
            .filter(|(_, c)| c.outcome == Outcome::Nominal)
            .map(|(i, _)| *i)
            .collect();
        let run = self.spec(gait, stepper, torque_limit, false);
        self.job = Some(SweepJob::spawn(
            SweepSpec::Gait(Box::new(run.clone())),
            accepted,
        ));
        self.map = Some(Map {
            spec: run,
            rows: self.rows,
            cols: self.cols,
            cells,
        });
    }

    /// Takes the background runs' results into the map.
    pub fn poll(&mut self) {
        let Some(job) = &mut self.job else { return };
        job.poll();
        if let Some(map) = &mut self.map {
            for (i, c) in std::mem::take(&mut job.cells) {
                match record::<GaitCell>(&c) {
                    Ok(r) => {
                        map.cells.insert(i, r.cell);
                    }
                    Err(e) => self.error = Some(format!("cell {i}: {e:#}")),
                }
            }
        }
        if job.finished() {
            self.error = job.error.take();
            self.job = None;
        }
    }

    /// Cells run and cells to run, while the runs go on.
    pub fn progress(&self) -> Option<(usize, usize)> {
        self.job.as_ref().map(SweepJob::progress)
    }
}

/// The colour of a cell, as the sweep's heat maps have it.
fn color(cell: &GaitCell) -> Color32 {
    let [r, g, b] = cell.color();
    Color32::from_rgb(r, g, b)
}

/// The explorer panel; a click on a cell returns its gait (the current gait with the two
/// axes' values).
pub(crate) fn explorer_panel(
    ui: &mut Ui,
    e: &mut Explorer,
    gait: &GaitParams,
    stepper: &crate::stepper::StepperConfig,
    torque_limit: f64,
) -> Option<GaitParams> {
    explorer_controls(ui, e, gait, stepper, torque_limit);
    let map = e.map.as_ref()?;
    map_view(ui, map, gait)
}

/// The axes' pickers, the map button (or cancel), the progress and the last error.
fn explorer_controls(
    ui: &mut Ui,
    e: &mut Explorer,
    gait: &GaitParams,
    stepper: &crate::stepper::StepperConfig,
    torque_limit: f64,
) {
    ui.horizontal(|ui| {
        for (id, axis) in [("rows", &mut e.rows), ("columns", &mut e.cols)] {
            egui::ComboBox::from_id_salt(id)
                .selected_text(axis.label())
                .show_ui(ui, |ui| {
                    for a in Axis::ALL {
                        ui.selectable_value(axis, a, a.label());
                    }
                });
        }
    });
    ui.horizontal(|ui| {
        if e.job.is_some() {
            if ui.button("Cancel").clicked()
                && let Some(job) = &e.job
            {
                job.cancel();
            }
        } else if ui
            .button("Map the gaits")
            .on_hover_text("the stepper's verdict at once; then 5 s on the robot per accepted cell, on a spare core")
            .clicked()
        {
            e.compute(gait, stepper, torque_limit);
        }
    });
    if let Some((done, total)) = e.progress() {
        ui.add(
            egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                .text(format!("{done}/{total} runs")),
        );
    }
    if let Some(err) = &e.error {
        ui.colored_label(Color32::from_rgb(220, 60, 60), err);
    }
}

/// What a cell's hover says: why it was refused, or its run and its nominal gait.
fn cell_text(cell: &GaitCell) -> String {
    let outcome = cell.outcome;
    match (&cell.refused, &cell.nominal) {
        (Some(why), _) => format!("refused: {why}"),
        (None, nominal) => {
            let nominal = nominal.as_ref().map_or(String::new(), |n| {
                format!(
                    "nominal {}, T_f {:.3} s, step {:.3} m",
                    n.mode, n.ballistic_time, n.step_length
                )
            });
            match &cell.run {
                Some(run) => format!(
                    "{outcome}: speed error {:.3} m/s, flight {:.3} s, peak torque {:.2}/{:.2} N·m; {nominal}",
                    run.speed_error, run.flight_time, run.peak_torque, run.torque_limit
                ),
                None => format!("{outcome}; {nominal}"),
            }
        }
    }
}

/// The map: a square per cell in its outcome's colour, the hover, the axes' labels; the gait
/// of a clicked cell.
fn map_view(ui: &mut Ui, map: &Map, gait: &GaitParams) -> Option<GaitParams> {
    let (spec, cells, row_axis, col_axis) = (&map.spec, &map.cells, map.rows, map.cols);
    let ranges = [&spec.omega, &spec.stance_time, &spec.vx, &spec.vy];
    let index = |a: Axis| Axis::ALL.iter().position(|x| *x == a).unwrap_or(0);
    let (rows, cols) = (
        ranges[index(row_axis)].values(),
        ranges[index(col_axis)].values(),
    );
    let size = 26.0;
    let (response, painter) = ui.allocate_painter(
        egui::vec2(
            size * cols.len() as f32 + 40.0,
            size * rows.len() as f32 + 20.0,
        ),
        Sense::click(),
    );
    let origin = response.rect.min + egui::vec2(40.0, 0.0);
    let mut picked = None;
    let hover = response.hover_pos();
    for (i, cell) in cells {
        let at = |values: &[f64], v: f64| values.iter().position(|x| (x - v).abs() < 1e-9);
        let (Some(r), Some(c)) = (
            at(&rows, cell.axis(index(row_axis))),
            at(&cols, cell.axis(index(col_axis))),
        ) else {
            continue;
        };
        // ω grows upwards, vx to the right.
        let min = origin + egui::vec2(size * c as f32, size * (rows.len() - 1 - r) as f32);
        let rect = egui::Rect::from_min_size(min, egui::vec2(size - 2.0, size - 2.0));
        painter.rect_filled(rect, 2.0, color(cell));
        if hover.is_some_and(|p| rect.contains(p)) {
            let mut g = *gait;
            row_axis.set(&mut g, rows[r]);
            col_axis.set(&mut g, cols[c]);
            let text = cell_text(cell);
            response.clone().on_hover_text(format!(
                "{} {:.3}, {} {:.3}: {text} (cell {i})",
                row_axis.label(),
                rows[r],
                col_axis.label(),
                cols[c]
            ));
            if response.clicked() {
                picked = Some(g);
            }
        }
    }
    // The current setting: the nearest cell on the map's axes, outlined.
    let nearest = |values: &[f64], v: f64| {
        (0..values.len()).min_by(|&a, &b| (values[a] - v).abs().total_cmp(&(values[b] - v).abs()))
    };
    if let (Some(r), Some(c)) = (
        nearest(&rows, row_axis.get(gait)),
        nearest(&cols, col_axis.get(gait)),
    ) {
        let min = origin + egui::vec2(size * c as f32, size * (rows.len() - 1 - r) as f32);
        let rect = egui::Rect::from_min_size(min, egui::vec2(size - 2.0, size - 2.0));
        painter.rect_stroke(
            rect,
            2.0,
            egui::Stroke::new(2.5, Color32::WHITE),
            egui::StrokeKind::Inside,
        );
    }
    axis_labels(ui, &painter, origin, size, (&rows, &cols));
    ui.small(format!(
        "rows {}, columns {}; the white outline is the current setting ({} {:.3}, {} {:.3}); green walks, blue runs, red falls, grey refused by the paper's bounds, mauve beyond the robot (hover for the bound or the limit), pale yellow accepted and not yet run",
        row_axis.label(),
        col_axis.label(),
        row_axis.label(),
        row_axis.get(gait),
        col_axis.label(),
        col_axis.get(gait)
    ));
    picked
}

/// The first and last values of the rows (left) and the columns (below) of a map whose
/// cells of `size` points start at `origin`.
fn axis_labels(
    ui: &Ui,
    painter: &egui::Painter,
    origin: egui::Pos2,
    size: f32,
    (rows, cols): (&[f64], &[f64]),
) {
    let text = ui.visuals().text_color();
    for (k, v) in [(0, rows[0]), (rows.len() - 1, rows[rows.len() - 1])] {
        painter.text(
            origin + egui::vec2(-4.0, size * (rows.len() - 1 - k) as f32 + size / 2.0),
            egui::Align2::RIGHT_CENTER,
            format!("{v:.2}"),
            egui::FontId::proportional(11.0),
            text,
        );
    }
    for (k, v) in [(0, cols[0]), (cols.len() - 1, cols[cols.len() - 1])] {
        painter.text(
            origin + egui::vec2(size * k as f32 + size / 2.0, size * rows.len() as f32 + 2.0),
            egui::Align2::CENTER_TOP,
            format!("{v:.2}"),
            egui::FontId::proportional(11.0),
            text,
        );
    }
}
