//! The sweeps' pictures, drawn with plotters as SVG and rasterised to PNG by resvg with egui's
//! bundled font (plotters' bitmap backend would need the system's fonts):
//! - a push sweep: `push-envelope.png` (and `.svg`), a polar plot of the largest recovered Δv
//!   per direction, one curve per phase and the minimum over the phases in bold, circles where
//!   the largest impulse tried was recovered; seen from above with the robot facing up, its
//!   left to the left;
//! - a gait map: `gait-map-K.png` (and `.svg`), one heat map per 2-D slice: the first two axes
//!   of (ω, Ts, vx, vy) that vary, ω down and vx across in the usual case, at each combination
//!   of the other axes' values; each cell coloured by its outcome.

use super::Record;
use super::gait::{GaitCell, Outcome};
use super::push::PushCell;
use super::{Merged, SweepSpec};
use anyhow::{Context, anyhow};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Writes the pictures of `merged` into `out`.
pub fn pictures(merged: &Merged, out: &Path) -> anyhow::Result<()> {
    match &merged.spec {
        SweepSpec::Push(spec) => {
            let title = format!(
                "Push recovery: {} ({:?}), largest Δv of the CoM [m/s]",
                spec.scenario, spec.model
            );
            let svg = push_envelope(&merged.push_cells()?, spec.phase_count(), &title, None)?;
            write(&svg, &out.join("push-envelope"))
        }
        SweepSpec::Gait(spec) => {
            for (k, svg) in gait_maps(&merged.gait_cells()?, spec)?.iter().enumerate() {
                write(svg, &out.join(format!("gait-map-{k}")))?;
            }
            Ok(())
        }
    }
}

/// Writes `svg` to `stem.svg` and its rasterisation to `stem.png`, each atomically.
pub fn write(svg: &str, stem: &Path) -> anyhow::Result<()> {
    super::write_atomic(&stem.with_extension("svg"), svg)?;
    super::write_atomic(&stem.with_extension("png"), rasterise(svg)?)
}

/// An SVG as PNG bytes, its text in egui's Ubuntu Light.
pub fn rasterise(svg: &str) -> anyhow::Result<Vec<u8>> {
    let mut db = resvg::usvg::fontdb::Database::new();
    db.load_font_data(epaint_default_fonts::UBUNTU_LIGHT.to_vec());
    let family = db
        .faces()
        .next()
        .and_then(|f| f.families.first().map(|(name, _)| name.clone()))
        .context("egui's font did not load")?;
    db.set_sans_serif_family(family);
    let options = resvg::usvg::Options {
        fontdb: std::sync::Arc::new(db),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &options).context("plotters wrote a bad SVG")?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .context("the picture has no area")?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    // Opaque (a white ground), so the premultiplied pixels are the plain ones.
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, size.width(), size.height());
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(pixmap.data())?;
    }
    Ok(png)
}

/// Plot coordinates of a Δv `r` at `deg` from forward: forward up, left to the left.
pub fn polar(r: f64, deg: f64) -> (f64, f64) {
    let a = deg.to_radians();
    (-r * a.sin(), r * a.cos())
}

/// The minimum over the phases of a push sweep's Δv, per direction, in direction order.
pub(crate) fn envelope_minimum(cells: &[Record<PushCell>]) -> Vec<(f64, f64)> {
    minimum_by_direction(cells.iter().map(|c| (c.cell.direction_deg, c.cell.max_dv)))
}

/// The smallest Δv per direction of (direction [°], Δv) pairs, in direction order.
pub(crate) fn minimum_by_direction(points: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let mut by = std::collections::BTreeMap::<i64, f64>::new();
    for (d, r) in points {
        let e = by.entry((d * 1e6).round() as i64).or_insert(f64::INFINITY);
        *e = e.min(r);
    }
    by.into_iter().map(|(d, r)| (d as f64 * 1e-6, r)).collect()
}

/// What a push sweep pushed: the template, or the robot on its engine.
fn pushed(spec: &super::push::PushSpec) -> String {
    match spec.model {
        super::push::Model::Template => "template".into(),
        super::push::Model::Robot => {
            let engine = crate::scenario::Scenario::parse(&spec.scenario_toml, &spec.scenario)
                .map_or("?", |s| s.file.sim.engine.name());
            format!("robot on {engine}")
        }
    }
}

/// Two push sweeps of the same cells side by side (say the robot's and the template's): the
/// first drawn in full, the second's minimum over the phases on top.
pub fn compare(first: &Merged, second: &Merged) -> anyhow::Result<String> {
    let (SweepSpec::Push(a), SweepSpec::Push(b)) = (&first.spec, &second.spec) else {
        anyhow::bail!("both sweeps must be push sweeps");
    };
    if (a.directions, a.phases, a.steps) != (b.directions, b.phases, b.steps) {
        anyhow::bail!(
            "the sweeps cover different cells: {}×{}×{} and {}×{}×{} directions × phases × steps",
            a.directions,
            a.phases,
            a.steps,
            b.directions,
            b.phases,
            b.steps
        );
    }
    // The second is named by its scenario too when that differs (stones against flat ground).
    let second_name = if a.scenario == b.scenario {
        pushed(b)
    } else {
        format!("{} ({})", b.scenario, pushed(b))
    };
    let title = format!(
        "Push recovery: {} ({}) against {second_name}, largest Δv [m/s]",
        a.scenario,
        pushed(a),
    );
    let label = format!("{second_name}: minimum over the phases");
    push_envelope(
        &first.push_cells()?,
        a.phase_count(),
        &title,
        Some((&label, envelope_minimum(&second.push_cells()?))),
    )
}

/// The polar plot of a push sweep, with a reference curve (direction [°], Δv) when given.
pub(crate) fn push_envelope(
    cells: &[Record<PushCell>],
    phases: usize,
    title: &str,
    reference: Option<(&str, Vec<(f64, f64)>)>,
) -> anyhow::Result<String> {
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw the envelope: {e}");
    let rmax = cells
        .iter()
        .map(|c| c.cell.max_dv)
        .chain(reference.iter().flat_map(|(_, r)| r.iter().map(|p| p.1)))
        .filter(|v| v.is_finite())
        .fold(0.1, f64::max)
        * 1.15;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(30)
            .build_cartesian_2d(-rmax..rmax, -rmax..rmax)
            .map_err(|e| err(&e))?;
        polar_grid(&mut chart, rmax)?;
        // Per phase, the directions in order, closed.
        phase_curves(&mut chart, cells, phases)?;
        // Cells recovered at the largest impulse tried: the envelope lies beyond them.
        let beyond: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| c.cell.beyond_range)
            .map(|c| polar(c.cell.max_dv, c.cell.direction_deg))
            .collect();
        if !beyond.is_empty() {
            chart
                .draw_series(
                    beyond
                        .into_iter()
                        .map(|p| Circle::new(p, 7, BLACK.stroke_width(2))),
                )
                .map_err(|e| err(&e))?
                .label("recovered at the largest impulse tried: at least this")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
        }
        let min = envelope_minimum(cells);
        chart
            .draw_series(LineSeries::new(closed_curve(&min), BLACK.stroke_width(4)))
            .map_err(|e| err(&e))?
            .label("minimum over the phases")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(4)));
        if let Some((label, values)) = &reference {
            let color = RGBColor(60, 150, 230);
            chart
                .draw_series(LineSeries::new(closed_curve(values), color.stroke_width(3)))
                .map_err(|e| err(&e))?
                .label(*label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// The chart of a polar plot: Δv in x and y [m/s].
type PolarChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A polar plot's rings (labelled in m/s) and its four directions, out to `rmax`.
fn polar_grid(chart: &mut PolarChart, rmax: f64) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw the envelope: {e}");
    let ring = [0.05, 0.1, 0.2, 0.25, 0.5, 1.0]
        .into_iter()
        .find(|s| rmax / s <= 6.0)
        .unwrap_or(1.0);
    let grey = RGBColor(190, 190, 190);
    let mut r = ring;
    while r < rmax {
        let circle: Vec<(f64, f64)> = (0..=120).map(|k| polar(r, 3.0 * k as f64)).collect();
        chart
            .draw_series(LineSeries::new(circle, grey.stroke_width(1)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{r:.2} m/s"),
                polar(r, 45.0),
                ("sans-serif", 14)
                    .into_font()
                    .color(&RGBColor(120, 120, 120)),
            )))
            .map_err(|e| err(&e))?;
        r += ring;
    }
    for (deg, label) in [
        (0.0, "forward"),
        (90.0, "left"),
        (180.0, "back"),
        (270.0, "right"),
    ] {
        chart
            .draw_series(LineSeries::new(
                [(0.0, 0.0), polar(rmax, deg)],
                grey.stroke_width(1),
            ))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(std::iter::once(Text::new(
                label,
                polar(0.93 * rmax, deg),
                ("sans-serif", 16),
            )))
            .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Points (direction [°], Δv) in direction order as a closed curve of plot coordinates.
pub(crate) fn closed_curve(values: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = values.iter().map(|&(d, r)| polar(r, d)).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

/// One closed curve per phase of the step, its directions in order, labelled with the phase
/// and its part of the step.
fn phase_curves(
    chart: &mut PolarChart,
    cells: &[Record<PushCell>],
    phases: usize,
) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw the envelope: {e}");
    for k in 0..phases {
        let mut values: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| c.index % phases == k)
            .map(|c| (c.cell.direction_deg, c.cell.max_dv))
            .collect();
        values.sort_by(|a, b| a.0.total_cmp(&b.0));
        let color = Palette99::pick(k).to_rgba();
        let phase = values
            .first()
            .and_then(|_| cells.iter().find(|c| c.index % phases == k))
            .map(|c| format!("phase {:.2} ({})", c.cell.phase, c.cell.part))
            .unwrap_or_default();
        chart
            .draw_series(LineSeries::new(
                closed_curve(&values),
                color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?
            .label(phase)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    Ok(())
}

/// The map's axes, with their units, in the order of [`super::gait::AXES`].
const AXIS_LABELS: [&str; 4] = ["ω [rad/s]", "Ts [s]", "vx [m/s]", "vy [m/s]"];

/// A gait map's legend, right of the map in a picture of `size` pixels, and what a cell says.
fn outcome_legend(
    root: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    (w, h): (u32, u32),
) -> anyhow::Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw the gait map: {e}");
    let entries = Outcome::ALL
        .into_iter()
        .map(|o| (o.name(), o.color()))
        .chain([("beyond the robot", super::gait::BEYOND_ROBOT_COLOR)]);
    for (k, (name, [r, g, b])) in entries.enumerate() {
        let (x, y) = (w as i32 - 125, 80 + 26 * k as i32);
        root.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            RGBColor(r, g, b).filled(),
        ))
        .map_err(|e| err(&e))?;
        root.draw(&Text::new(name, (x + 22, y), ("sans-serif", 14)))
            .map_err(|e| err(&e))?;
    }
    root.draw(&Text::new(
        "in a cell: the speed error [m/s]",
        (20, h as i32 - 22),
        ("sans-serif", 13),
    ))
    .map_err(|e| err(&e))?;
    Ok(())
}

/// The heat maps of a gait sweep, one per 2-D slice.
pub(crate) fn gait_maps(
    cells: &[Record<GaitCell>],
    spec: &super::gait::GaitSweepSpec,
) -> anyhow::Result<Vec<String>> {
    use super::gait::AXES;
    let ranges = [&spec.omega, &spec.stance_time, &spec.vx, &spec.vy];
    let varying: Vec<usize> = (0..4).filter(|&a| ranges[a].count > 1).collect();
    // Rows and columns: the first two axes that vary (a single row or cell when fewer do).
    let row_axis = varying.first().copied().unwrap_or(0);
    let col_axis = varying
        .get(1)
        .copied()
        .unwrap_or(if row_axis == 3 { 2 } else { 3 });
    let (rows, cols) = (ranges[row_axis].values(), ranges[col_axis].values());
    let others: Vec<usize> = (0..4)
        .filter(|a| *a != row_axis && *a != col_axis)
        .collect();
    let value = |c: &Record<GaitCell>, a: usize| c.cell.axis(a);
    let mut slices = std::collections::BTreeMap::<Vec<i64>, Vec<&Record<GaitCell>>>::new();
    for c in cells {
        let key = others
            .iter()
            .map(|&a| (value(c, a) * 1e9).round() as i64)
            .collect();
        slices.entry(key).or_default().push(c);
    }
    let mut out = Vec::new();
    for slice in slices.values() {
        let fixed: Vec<String> = others
            .iter()
            .map(|&a| format!("{} {:.3}", AXES[a], value(slice[0], a)))
            .collect();
        let title = format!(
            "Gait map at {} N·m, z0 {} m ({})",
            spec.torque_limit,
            spec.com_height,
            fixed.join(", ")
        );
        out.push(gait_slice(
            slice,
            &title,
            (row_axis, &rows),
            (col_axis, &cols),
        )?);
    }
    Ok(out)
}

/// One 2-D slice of a gait map: a square per cell, its outcome and speed error, the legend.
/// The rows and columns are (axis, its values).
// Over 80 lines by design: plotters' chart, its mesh and one square and label per cell, in
// drawing order on the same chart.
fn gait_slice(
    slice: &[&Record<GaitCell>],
    title: &str,
    (row_axis, rows): (usize, &[f64]),
    (col_axis, cols): (usize, &[f64]),
) -> anyhow::Result<String> {
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw the gait map: {e}");
    let value = |c: &Record<GaitCell>, a: usize| c.cell.axis(a);
    let index_of = |values: &[f64], v: f64| {
        values
            .iter()
            .position(|x| (x - v).abs() <= 1e-9 * x.abs().max(1.0))
            .unwrap_or(0)
    };
    let mut svg = String::new();
    {
        let (w, h) = (
            (300 + 90 * cols.len()).clamp(640, 1900) as u32,
            (200 + 50 * rows.len()).clamp(400, 1400) as u32,
        );
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (nc, nr) = (cols.len() as f64, rows.len() as f64);
        let label = |values: Vec<f64>| {
            move |v: &f64| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < values.len() {
                    format!("{:.3}", values[i as usize])
                } else {
                    String::new()
                }
            }
        };
        let (col_label, row_label) = (label(cols.to_vec()), label(rows.to_vec()));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(20)
            .margin_right(150)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..nc - 0.5, -0.5..nr - 0.5)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(cols.len() * 2 + 1)
            .y_labels(rows.len() * 2 + 1)
            .x_label_formatter(&col_label)
            .y_label_formatter(&row_label)
            .x_desc(AXIS_LABELS[col_axis])
            .y_desc(AXIS_LABELS[row_axis])
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        for c in slice {
            let (i, j) = (
                index_of(cols, value(c, col_axis)) as f64,
                index_of(rows, value(c, row_axis)) as f64,
            );
            let outcome = c.cell.outcome;
            let [r, g, b] = c.cell.color();
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(i - 0.48, j - 0.48), (i + 0.48, j + 0.48)],
                    RGBColor(r, g, b).filled(),
                )))
                .map_err(|e| err(&e))?;
            let text = match &c.cell.run {
                Some(run) if outcome != Outcome::Falls => {
                    format!("{outcome} {:.3}", run.speed_error)
                }
                _ if c.cell.beyond_robot() => "robot".to_string(),
                _ => outcome.to_string(),
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (i - 0.42, j + 0.1),
                    ("sans-serif", 12),
                )))
                .map_err(|e| err(&e))?;
        }
        outcome_legend(&root, (w, h))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
