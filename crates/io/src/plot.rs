//! PNG figures: line plots (stress–strain curves, speed-vs-error, Table-3 comparisons), crack
//! patterns and per-particle field maps.
//!
//! Text is drawn with DejaVu Sans, embedded in the crate (no system font lookup), so figures
//! look the same on every machine. Every PNG is written atomically: rendered to a temporary
//! `.png` in the destination directory, then renamed.

use crate::atomic::with_temp_path;
use crate::style::{self, Rgb};
use crate::IoError;
use hotfrac_core::record::{CellFrame, CrackCause, CrackMode, CrackRow, ParticleFrame, RunRecord};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::error::Error;
use std::path::Path;
use std::sync::OnceLock;

/// One curve of a [`LinePlot`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    /// Legend text (a curve with an empty label gets no legend entry).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa.
    pub y: Vec<f64>,
}

/// A 2D line plot with a legend, one distinct colour per curve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinePlot {
    /// Caption above the plot.
    pub title: String,
    /// Label of the x axis (with unit, e.g. `"axial strain (%)"`).
    pub x_label: String,
    /// Label of the y axis (with unit).
    pub y_label: String,
    /// The curves, drawn in order.
    pub curves: Vec<Curve>,
    /// Logarithmic x axis (samples with x ≤ 0 are skipped).
    pub log_x: bool,
    /// Logarithmic y axis (samples with y ≤ 0 are skipped).
    pub log_y: bool,
    /// Also mark every sample with a dot (the connecting line is always drawn).
    pub points: bool,
}

/// A labelled point drawn over a [`LinePlot`] (e.g. the breakdown pressure on the borehole
/// pressure curve): a dark red dot with its label beside it, on the side with more room.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Marker {
    /// Abscissa, in the plot's x unit.
    pub x: f64,
    /// Ordinate, in the plot's y unit.
    pub y: f64,
    /// Text beside the dot.
    pub label: String,
}

/// Width × height of a line plot, px.
const LINE_PLOT_SIZE: (u32, u32) = (1000, 700);
/// Longer side of the specimen drawing area, px.
const SPECIMEN_PX: f64 = 800.0;
/// Width of the colour-bar panel right of a specimen drawing, px.
const PANEL_PX: u32 = 240;
/// Margin and axis label areas of the specimen drawing, px.
const MARGIN: u32 = 15;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 70;
/// Height of the caption strip, px.
const CAPTION_PX: u32 = 50;

/// Tableau-10 colours: distinct and colour-blind friendly.
const PALETTE: [Rgb; 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

type DrawResult<T = ()> = Result<T, Box<dyn Error>>;
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draw `plot` to the PNG `path`.
pub fn line_plot_png(path: &Path, plot: &LinePlot) -> Result<(), IoError> {
    line_plot_marked_png(path, plot, &[])
}

/// Draw `plot` to the PNG `path` with `markers` on top (markers with a non-finite coordinate,
/// or a non-positive one on a logarithmic axis, are skipped).
pub fn line_plot_marked_png(
    path: &Path,
    plot: &LinePlot,
    markers: &[Marker],
) -> Result<(), IoError> {
    render(path, LINE_PLOT_SIZE, |root| {
        draw_line_plot(root, plot, markers)
    })
}

/// Draw a crack pattern: the particles of `frame` as light-grey discs to scale (equal aspect,
/// axes in mm), the initial `specimen_box` `[xmin, ymin, xmax, ymax]` (m) as a thin outline,
/// and each crack as a segment through its midpoint, perpendicular to the line joining the
/// centres of its two particles in `frame`, as long as the smaller diameter. Segments are
/// coloured by normalised width ω/ω_max: viridis for mechanical cracks, yellow–red for thermal
/// ones; a side panel holds a colour bar per kind of crack present and the tensile/shear counts
/// (split into mechanical and thermal when both are present).
pub fn crack_pattern_png(
    path: &Path,
    frame: &ParticleFrame,
    cracks: &[CrackRow],
    specimen_box: [f64; 4],
    title: &str,
) -> Result<(), IoError> {
    let view = SpecimenView::new(frame, specimen_box);
    render(path, view.image_size(), |root| {
        let (chart_area, panel) = view.layout(root, title)?;
        let mut chart = view.chart(&chart_area)?;
        view.draw_discs(&mut chart, |_| ((205, 205, 205), Some((150, 150, 150))))?;
        draw_cracks(&mut chart, &view, cracks, false)?;
        crack_panel(&panel, 20, cracks, BAR_H)?;
        Ok(())
    })
}

/// The chart of a to-scale specimen drawing (mm on both axes).
type SpecimenChart<'a> =
    ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Each crack of `cracks` with a geometry in the view's frame as a segment (see
/// [`crack_pattern_png`]) coloured by normalised width, the widest last; with `halo`, each on a
/// white segment two pixels wider so that it stands out on a coloured background.
fn draw_cracks(
    chart: &mut SpecimenChart<'_>,
    view: &SpecimenView<'_>,
    cracks: &[CrackRow],
    halo: bool,
) -> DrawResult {
    let max_width = style::max_width(cracks);
    let mut order: Vec<&CrackRow> = cracks.iter().collect();
    order.sort_by(|a, b| a.width_m.total_cmp(&b.width_m));
    let stroke = crack_stroke(view);
    draw_crack_segments(chart, view, &order, |c| CrackInk {
        colour: style::crack_colour(c, max_width),
        stroke,
        halo: halo.then_some((255, 255, 255)),
    })
}

/// Stroke width of a crack segment in `view`, px: about a third of the smallest disc radius.
fn crack_stroke(view: &SpecimenView<'_>) -> u32 {
    (view.px_per_mm * 1e3 * min_radius(view.frame) * 0.35).clamp(2.0, 5.0) as u32
}

/// How one crack segment is drawn.
struct CrackInk {
    colour: Rgb,
    /// Stroke width, px.
    stroke: u32,
    /// Colour of a segment two pixels wider drawn underneath, if any.
    halo: Option<Rgb>,
}

/// The cracks of `order` with a geometry in the view's frame as segments through their
/// midpoints (see [`crack_pattern_png`]), drawn as `ink` says, in that order: every halo first,
/// then the segments over them.
fn draw_crack_segments(
    chart: &mut SpecimenChart<'_>,
    view: &SpecimenView<'_>,
    order: &[&CrackRow],
    ink: impl Fn(&CrackRow) -> CrackInk,
) -> DrawResult {
    let segments: Vec<(Vec<(f64, f64)>, CrackInk)> = order
        .iter()
        .filter_map(|c| {
            let [a, b] = style::crack_segment(view.frame, c)?;
            let pts = vec![(a.0 * 1e3, a.1 * 1e3), (b.0 * 1e3, b.1 * 1e3)];
            Some((pts, ink(c)))
        })
        .collect();
    chart.draw_series(segments.iter().filter_map(|(pts, k)| {
        let h = k.halo?;
        Some(PathElement::new(
            pts.clone(),
            rgb(h).stroke_width(k.stroke + 2),
        ))
    }))?;
    chart.draw_series(
        segments
            .into_iter()
            .map(|(pts, k)| PathElement::new(pts, rgb(k.colour).stroke_width(k.stroke))),
    )?;
    Ok(())
}

/// Colour of a crack that slipped more than it opened (D_s > D_n) in [`crack_slip_png`].
const SLIPPED: Rgb = PALETTE[3];
/// Colour of a crack that opened at least as much as it slipped (D_n ≥ D_s).
const OPENED: Rgb = PALETTE[0];
/// Colour of the outline (halo) of a thermal crack in [`crack_slip_png`].
const THERMAL_OUTLINE: Rgb = (0, 0, 0);

/// A crack map of what each crack of the finished `run` did by its stop: the particles of its
/// last frame as in [`crack_pattern_png`], each crack a segment, red ([`SLIPPED`]) where its
/// record has D_s > D_n (Eq. 28; the crack rows of a finished run hold the openings at the stop)
/// and blue ([`OPENED`]) otherwise; thermal cracks (formed in the furnace) one pixel wider on
/// each side and outlined in black, drawn over the loading cracks. The side panel holds the
/// legend and, for thermal, loading and all cracks, how many there are and how many slipped
/// more than they opened. Fails without writing when the run has no particle frame.
pub fn crack_slip_png(path: &Path, run: &RunRecord, title: &str) -> Result<(), IoError> {
    let frame = run
        .frames
        .last()
        .ok_or_else(|| IoError::format(path, "the run has no particle frame"))?;
    let view = SpecimenView::new(frame, run.specimen_box);
    render(path, view.image_size(), |root| {
        draw_slip_map(root, &view, &run.cracks, title)
    })
}

/// The drawing of [`crack_slip_png`] on `root` (of the view's image size).
fn draw_slip_map(
    root: &Area<'_>,
    view: &SpecimenView<'_>,
    cracks: &[CrackRow],
    title: &str,
) -> DrawResult {
    let (chart_area, panel) = view.layout(root, title)?;
    let mut chart = view.chart(&chart_area)?;
    view.draw_discs(&mut chart, |_| ((215, 215, 215), Some((165, 165, 165))))?;
    let stroke = crack_stroke(view);
    let colour = |c: &CrackRow| if c.slipped() { SLIPPED } else { OPENED };
    let (thermal, loading): (Vec<&CrackRow>, Vec<&CrackRow>) =
        cracks.iter().partition(|c| c.is_thermal());
    draw_crack_segments(&mut chart, view, &loading, |c| CrackInk {
        colour: colour(c),
        stroke,
        halo: None,
    })?;
    draw_crack_segments(&mut chart, view, &thermal, |c| CrackInk {
        colour: colour(c),
        stroke: stroke + 2,
        halo: Some(THERMAL_OUTLINE),
    })?;
    slip_panel(&panel, stroke, &thermal, &loading)
}

/// The legend and the counts of [`crack_slip_png`]'s side panel.
fn slip_panel(
    panel: &Area<'_>,
    stroke: u32,
    thermal: &[&CrackRow],
    loading: &[&CrackRow],
) -> DrawResult {
    let mut y = text_lines(panel, 20, &["at the stop (Eq. 28)"], 18)?;
    let entries = [
        (SLIPPED, stroke, None, "D_s > D_n: slipped"),
        (OPENED, stroke, None, "D_n ≥ D_s: opened"),
        ((120, 120, 120), stroke, None, "loading crack"),
        (
            (120, 120, 120),
            stroke + 2,
            Some(THERMAL_OUTLINE),
            "thermal crack (outlined)",
        ),
    ];
    for (colour, width, halo, label) in entries {
        let seg = vec![(16, y + 9), (44, y + 9)];
        if let Some(h) = halo {
            panel.draw(&PathElement::new(
                seg.clone(),
                rgb(h).stroke_width(width + 2),
            ))?;
        }
        panel.draw(&PathElement::new(seg, rgb(colour).stroke_width(width)))?;
        panel.draw(&Text::new(
            label,
            (53, y + 9),
            font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += 26;
    }
    let count = |v: &[&CrackRow]| {
        let k = v.iter().filter(|c| c.slipped()).count();
        let share = if v.is_empty() {
            "-".to_string()
        } else {
            format!("{:.3}", k as f64 / v.len() as f64)
        };
        format!("  {k} of {} slipped: {share}", v.len())
    };
    let all: Vec<&CrackRow> = thermal.iter().chain(loading).copied().collect();
    let lines = [
        "thermal cracks".to_string(),
        count(thermal),
        "loading cracks".to_string(),
        count(loading),
        "all cracks".to_string(),
        count(&all),
    ];
    let lines: Vec<&str> = lines.iter().map(String::as_str).collect();
    text_lines(panel, y + 14, &lines, 14)?;
    Ok(())
}

/// The crack part of a side panel from pixel row `y`: a width colour bar (of height `bar_h`)
/// per kind of crack present, the counts and ω_max; returns the row below it.
fn crack_panel(panel: &Area<'_>, y: i32, cracks: &[CrackRow], bar_h: i32) -> DrawResult<i32> {
    let thermal = cracks.iter().filter(|c| c.is_thermal()).count();
    let mechanical = cracks.len() - thermal;
    let mut y = text_lines(panel, y, &["normalised crack width", "ω / ω_max"], 18)?;
    // A bar per kind of crack present (the mechanical one also when there are none at all).
    let mut gap = 8;
    if mechanical > 0 || thermal == 0 {
        let title = if cracks.iter().any(|c| c.cause == CrackCause::Hydraulic) {
            "mechanical, hydraulic"
        } else {
            "mechanical"
        };
        y = colour_bar(panel, y + gap, title, style::viridis, &unit_ticks(), bar_h)?;
        gap = 12;
    }
    if thermal > 0 {
        y = colour_bar(
            panel,
            y + gap,
            "thermal",
            style::thermal,
            &unit_ticks(),
            bar_h,
        )?;
    }
    let mut lines = crack_count_lines(cracks);
    let hydraulic = cracks
        .iter()
        .filter(|c| c.cause == CrackCause::Hydraulic)
        .count();
    if hydraulic > 0 {
        lines.push(format!("hydraulic {hydraulic}"));
    }
    lines.push("ω_max (95th percentile)".into());
    lines.push(format!(
        "  = {} µm",
        fmt_tick(style::max_width(cracks) * 1e6)
    ));
    let lines: Vec<&str> = lines.iter().map(String::as_str).collect();
    text_lines(panel, y + 16, &lines, 18)
}

/// Name of the per-domain pressure field of a [`CellFrame`], MPa.
pub const PRESSURE_MPA_FIELD: &str = "pressure_mpa";
/// Name of the per-domain saturation field of a [`CellFrame`] (V_f / V_cap).
pub const SATURATION_FIELD: &str = "saturation";
/// Fill of a dry domain (saturation 0) in [`fluid_map_png`].
const DRY: Rgb = (222, 222, 222);

/// The pressure colour range of fluid maps: 0 (or the lowest finite `pressure_mpa` of a wet
/// domain, if negative) to the highest, MPa, over every frame of `cells`; `None` when no wet
/// domain has a finite pressure.
pub fn pressure_range<'c>(cells: impl IntoIterator<Item = &'c CellFrame>) -> Option<(f64, f64)> {
    let (lo, hi) = cells
        .into_iter()
        .flat_map(|c| {
            let (p, s) = (
                cell_field(c, PRESSURE_MPA_FIELD),
                cell_field(c, SATURATION_FIELD),
            );
            let p = p.unwrap_or(&[]);
            (0..p.len())
                .filter(move |&k| is_wet(s, k))
                .map(move |k| p[k])
        })
        .filter(|v| v.is_finite())
        .fold((0.0f64, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The field `name` of a cell frame.
fn cell_field<'c>(cells: &'c CellFrame, name: &str) -> Option<&'c [f64]> {
    cells
        .fields
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, v)| v.as_slice())
}

/// Whether domain `k` holds fluid: saturation above 0 (every domain without a saturation
/// field).
fn is_wet(saturation: Option<&[f64]>, k: usize) -> bool {
    saturation.is_none_or(|s| s.get(k).is_some_and(|&v| v > 0.0))
}

/// A fluid map: the domains of `cells` (polygons, m) filled by their `pressure_mpa` (ColorBrewer
/// Blues on `range`, MPa; see [`pressure_range`]; dry domains, saturation 0, light grey), the
/// particles of `frame` outlined thinly on top, then the cracks as in [`crack_pattern_png`]
/// (coloured by normalised width, each on a thin white halo), with the initial `specimen_box`
/// outlined. The side panel holds the pressure bar (with the number of wet and dry domains)
/// and the crack bars and counts. Fails without writing when `cells` has no `pressure_mpa`
/// field, a field or the offsets do not match its polygons, or `range` is not a finite
/// interval.
pub fn fluid_map_png(
    path: &Path,
    frame: &ParticleFrame,
    cells: &CellFrame,
    cracks: &[CrackRow],
    specimen_box: [f64; 4],
    range: (f64, f64),
    title: &str,
) -> Result<(), IoError> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(IoError::format(
            path,
            format!("colour range [{lo}, {hi}] is not a finite interval"),
        ));
    }
    let polygons = cell_polygons(cells).map_err(|m| IoError::format(path, m))?;
    cell_field(cells, PRESSURE_MPA_FIELD).ok_or_else(|| {
        let known: Vec<&str> = cells.fields.iter().map(|(n, _)| n.as_str()).collect();
        IoError::format(
            path,
            format!(
                "cells have no field {PRESSURE_MPA_FIELD:?} (they have: {})",
                known.join(", ")
            ),
        )
    })?;
    let saturation = cell_field(cells, SATURATION_FIELD);
    for (name, values) in &cells.fields {
        if values.len() != polygons.len() {
            return Err(IoError::format(
                path,
                format!(
                    "cell field {name:?} has {} values for {} domains",
                    values.len(),
                    polygons.len()
                ),
            ));
        }
    }
    let fill = |k: usize| cell_colour(cells, k, Some(range));
    let wet = (0..polygons.len())
        .filter(|&k| is_wet(saturation, k))
        .count();
    let view = SpecimenView::new(frame, specimen_box);
    render(path, view.image_size(), |root| {
        let (chart_area, panel) = view.layout(root, title)?;
        let mut chart = view.chart(&chart_area)?;
        chart.draw_series(polygons.iter().enumerate().map(|(k, poly)| {
            let pts: Vec<(f64, f64)> = poly.iter().map(|&(x, y)| (x * 1e3, y * 1e3)).collect();
            Polygon::new(pts, rgb(fill(k)).filled())
        }))?;
        let f = view.frame;
        let n = f.x.len().min(f.y.len()).min(f.radius.len());
        let outline = RGBColor(95, 95, 95).stroke_width(1);
        chart.draw_series((0..n).map(|p| {
            let px = (f.radius[p] * 1e3 * view.px_per_mm).round().max(1.0) as i32;
            Circle::new((f.x[p] * 1e3, f.y[p] * 1e3), px, outline)
        }))?;
        draw_cracks(&mut chart, &view, cracks, true)?;

        let ticks = if hi > lo {
            field_ticks(lo, hi)
        } else {
            vec![(0.5, fmt_tick(lo))]
        };
        let bar_h = fluid_panel_bar_height(panel.dim_in_pixel().1, cracks);
        let y = text_lines(&panel, 20, &["fluid pressure (MPa)"], 18)?;
        let y = colour_bar(&panel, y + 8, "", style::blues, &ticks, bar_h)?;
        dry_swatch(&panel, y, "dry")?;
        let domains = format!("domains: {wet} wet, {} dry", polygons.len() - wet);
        let y = text_lines(&panel, y + 28, &[&domains], 14)?;
        crack_panel(&panel, y + 14, cracks, bar_h)?;
        Ok(())
    })
}

/// Height of each colour bar of the fluid map's panel of `panel_h` px: [`SHORT_BAR_H`], or less
/// (down to 60 px) so that the pressure bar, the crack bars and every text line fit.
fn fluid_panel_bar_height(panel_h: u32, cracks: &[CrackRow]) -> i32 {
    let thermal = cracks.iter().any(|c| c.is_thermal());
    let other = cracks.iter().any(|c| !c.is_thermal());
    let crack_bars = 1 + i32::from(thermal && other);
    let hydraulic = cracks.iter().any(|c| c.cause == CrackCause::Hydraulic);
    let lines = crack_count_lines(cracks).len() as i32 + i32::from(hydraulic) + 2;
    // Pressure title, swatch and domain count; crack titles; per crack bar its title and gaps;
    // the text lines (24 px each) and a bottom margin.
    let fixed = 200 + 56 + 44 * crack_bars + 16 + 24 * lines + 10;
    ((panel_h as i32 - fixed) / (1 + crack_bars)).clamp(60, SHORT_BAR_H)
}

/// The colour of domain `k` of `cells`: light grey when dry (saturation 0), else its
/// `pressure_mpa` on ColorBrewer Blues over `range` (MPa; the middle of the map when the range
/// is a single value); mid grey without a finite pressure or a range.
pub(crate) fn cell_colour(cells: &CellFrame, k: usize, range: Option<(f64, f64)>) -> Rgb {
    let p = cell_field(cells, PRESSURE_MPA_FIELD).and_then(|p| p.get(k).copied());
    if !is_wet(cell_field(cells, SATURATION_FIELD), k) {
        return DRY;
    }
    match (p, range) {
        (Some(p), Some((lo, hi))) if p.is_finite() => {
            style::blues(if hi > lo { (p - lo) / (hi - lo) } else { 0.5 })
        }
        _ => (160, 160, 160),
    }
}

/// The polygons of a cell frame as vertex lists (m), or what is wrong with its offsets.
pub(crate) fn cell_polygons(cells: &CellFrame) -> Result<Vec<Vec<(f64, f64)>>, String> {
    let o = &cells.offsets;
    let n = cells.x.len();
    if cells.y.len() != n {
        return Err(format!(
            "cells at step {}: {n} x but {} y",
            cells.step,
            cells.y.len()
        ));
    }
    if o.is_empty() && n == 0 {
        return Ok(Vec::new());
    }
    if o.first() != Some(&0)
        || o.last().map(|&v| v as usize) != Some(n)
        || o.windows(2).any(|w| w[0] > w[1])
    {
        return Err(format!(
            "cells at step {}: offsets must rise from 0 to the {n} vertices",
            cells.step
        ));
    }
    Ok(o.windows(2)
        .map(|w| {
            (w[0] as usize..w[1] as usize)
                .map(|k| (cells.x[k], cells.y[k]))
                .collect()
        })
        .collect())
}

/// The crack counts of the crack-pattern panel: the total, then tensile/shear counts, split into
/// mechanical and thermal when both kinds are present.
fn crack_count_lines(cracks: &[CrackRow]) -> Vec<String> {
    let modes = |thermal: Option<bool>| {
        let of = |mode| {
            cracks
                .iter()
                .filter(|c| c.mode == mode && thermal.is_none_or(|t| c.is_thermal() == t))
                .count()
        };
        format!(
            "tensile {}, shear {}",
            of(CrackMode::Tensile),
            of(CrackMode::Shear)
        )
    };
    let thermal = cracks.iter().filter(|c| c.is_thermal()).count();
    let mechanical = cracks.len() - thermal;
    match (mechanical, thermal) {
        (_, 0) => vec![format!("cracks: {mechanical}"), modes(None)],
        (0, _) => vec![format!("cracks: {thermal}, all thermal"), modes(None)],
        _ => vec![
            format!("cracks: {}", cracks.len()),
            format!("mechanical {mechanical}"),
            format!("  {}", modes(Some(false))),
            format!("thermal {thermal}"),
            format!("  {}", modes(Some(true))),
        ],
    }
}

/// One panel of an [`injection_grid_png`]: a specimen after injection.
#[derive(Clone, Copy, Debug)]
pub struct InjectionPanel<'a> {
    /// Caption above the panel (e.g. `"25 °C, 5 MPa"`).
    pub label: &'a str,
    /// The particles (m).
    pub frame: &'a ParticleFrame,
    /// Temperature of each particle of `frame`, °C (`None`: 25 °C everywhere).
    pub temperature_c: Option<&'a [f64]>,
    /// The domains with their `pressure_mpa` and `saturation` fields.
    pub cells: &'a CellFrame,
    /// The cracks (widths in m).
    pub cracks: &'a [CrackRow],
    /// Specimen box `[xmin, ymin, xmax, ymax]`, m.
    pub specimen_box: [f64; 4],
    /// The borehole, drawn as a disc of its pressure under the domains (`None`: not drawn).
    pub borehole: Option<BoreholeMark>,
}

/// The borehole of an [`InjectionPanel`]. Drawn under the domains, the disc shows only where
/// no domain covers the hole: a borehole that is a domain of the cells is filled by its own
/// polygon (at the same pressure), one that opened to the rim (the outer face, which the cells
/// leave out) by the disc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoreholeMark {
    /// Centre `(x, y)`, m.
    pub centre_m: (f64, f64),
    /// Radius, m (the distance to the nearest particle centre fills the hole to its lining).
    pub radius_m: f64,
    /// Fluid pressure in the borehole, MPa.
    pub pressure_mpa: f64,
}

/// The pressure colour bar of one row of an [`injection_grid_png`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureRow<'a> {
    /// What the row's panels share, shown under the bar's title (e.g. `"σ 5 MPa"`).
    pub label: &'a str,
    /// The row's pressure colour range `(lo, hi)`, MPa.
    pub range_mpa: (f64, f64),
}

/// The particle colour of an injection grid at `t` ∈ [0, 1] of the temperature range: the
/// upper part of inferno (purple → orange → pale yellow), so that cool particles stay light
/// enough for the cracks drawn over them.
fn grid_temperature_colour(t: f64) -> Rgb {
    style::inferno(0.4 + 0.6 * t.clamp(0.0, 1.0))
}

/// Side of one panel of an injection grid, px.
const GRID_PANEL_PX: u32 = 380;
/// Height of a panel's caption in an injection grid, px.
const GRID_CAPTION_PX: u32 = 30;
/// Width of the column of per-row pressure bars right of an injection grid, px.
const GRID_PRESSURE_PX: u32 = 210;

/// A grid of injection maps like the paper's Figs 8, 9, 11, 12, 15, 16, 18 (`cols` panels per
/// row): in each panel the domains filled by their pressure (ColorBrewer Blues over
/// `pressure_mpa`; dry domains light grey) over the borehole's disc ([`BoreholeMark`]), the
/// particles as discs at 70 % of their radius filled by their temperature (inferno over
/// `temperature_c`, °C), and the cracks as segments across their pairs coloured by width
/// (viridis from 0 to `width_max_m`; wider ones drawn last).
///
/// Each row has its own pressure colour range, `pressure[r]` for row `r` (one entry per row, so
/// one for a one-row grid), with its bar, titled with the row's label, beside the row: a row
/// at 5 MPa confinement and one at 30 MPa differ several-fold in pressure, and one shared range
/// would draw the low row's borehole and fracture pale. Right of these, one column of bars shared
/// by every panel: temperature (°C), the dry swatch, crack width (µm). Fails without writing
/// when a panel's cells are malformed, a range is not a finite interval, or `pressure` does not
/// hold one range per row.
pub fn injection_grid_png(
    path: &Path,
    title: &str,
    panels: &[InjectionPanel<'_>],
    cols: usize,
    temperature_c: (f64, f64),
    pressure: &[PressureRow<'_>],
    width_max_m: f64,
) -> Result<(), IoError> {
    let grid = InjectionGrid::new(title, panels, cols, temperature_c, pressure, width_max_m)
        .map_err(|m| IoError::format(path, m))?;
    render(path, grid.size(), |root| grid.draw(root))
}

/// A checked [`injection_grid_png`]: its panels' polygons and its layout.
struct InjectionGrid<'g, 'a> {
    title: &'g str,
    panels: &'g [InjectionPanel<'a>],
    polys: Vec<Vec<Vec<(f64, f64)>>>,
    cols: usize,
    rows: usize,
    temperature_c: (f64, f64),
    pressure: &'g [PressureRow<'g>],
    width_max_m: f64,
}

impl<'g, 'a> InjectionGrid<'g, 'a> {
    fn new(
        title: &'g str,
        panels: &'g [InjectionPanel<'a>],
        cols: usize,
        temperature_c: (f64, f64),
        pressure: &'g [PressureRow<'g>],
        width_max_m: f64,
    ) -> Result<Self, String> {
        let ranges = [temperature_c, (0.0, width_max_m)]
            .into_iter()
            .chain(pressure.iter().map(|p| p.range_mpa));
        for (lo, hi) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(format!(
                    "colour range [{lo}, {hi}] is not a finite interval"
                ));
            }
        }
        let cols = cols.clamp(1, panels.len().max(1));
        let rows = panels.len().div_ceil(cols).max(1);
        if pressure.len() != rows {
            return Err(format!(
                "{} pressure ranges for a grid of {rows} rows (one per row)",
                pressure.len()
            ));
        }
        let mut polys = Vec::new();
        for p in panels {
            let poly = cell_polygons(p.cells)?;
            for (name, v) in &p.cells.fields {
                if v.len() != poly.len() {
                    return Err(format!(
                        "cell field {name:?} has {} values for {} domains",
                        v.len(),
                        poly.len()
                    ));
                }
            }
            polys.push(poly);
        }
        Ok(Self {
            title,
            panels,
            polys,
            cols,
            rows,
            temperature_c,
            pressure,
            width_max_m,
        })
    }

    /// Height of one row: a panel and its caption, px.
    const ROW_PX: u32 = GRID_PANEL_PX + GRID_CAPTION_PX;

    /// Width × height of the figure, px.
    fn size(&self) -> (u32, u32) {
        (
            self.cols as u32 * GRID_PANEL_PX + GRID_PRESSURE_PX + PANEL_PX,
            self.rows as u32 * Self::ROW_PX + CAPTION_PX,
        )
    }

    fn draw(&self, root: &Area<'_>) -> DrawResult {
        let size = self.size();
        let (top, body) = root.split_vertically(CAPTION_PX);
        top.draw(&Text::new(
            self.title.to_string(),
            (size.0 as i32 / 2, CAPTION_PX as i32 / 2),
            font(22).pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        let (grid, right) = body.split_horizontally(self.cols as u32 * GRID_PANEL_PX);
        let (pressure_bars, bars) = right.split_horizontally(GRID_PRESSURE_PX);
        for (k, p) in self.panels.iter().enumerate() {
            let (r, c) = (k / self.cols, (k % self.cols) as i32);
            let area = grid.clone().shrink(
                (c * GRID_PANEL_PX as i32, r as i32 * Self::ROW_PX as i32),
                (GRID_PANEL_PX, Self::ROW_PX),
            );
            self.draw_panel(&area, p, &self.polys[k], self.pressure[r].range_mpa)?;
        }
        let ticks = |(lo, hi): (f64, f64)| {
            if hi > lo {
                field_ticks(lo, hi)
            } else {
                vec![(0.5, fmt_tick(lo))]
            }
        };
        // Each row's pressure bar beside it, level with its panels' tops.
        let row_bar_h = (Self::ROW_PX as i32 - 2 * 24 - 60).clamp(60, BAR_H);
        for (r, row) in self.pressure.iter().enumerate() {
            let area = pressure_bars.clone().shrink(
                (0, r as i32 * Self::ROW_PX as i32),
                (GRID_PRESSURE_PX, Self::ROW_PX),
            );
            let y = text_lines(
                &area,
                GRID_CAPTION_PX as i32 + 4,
                &["fluid pressure (MPa)"],
                18,
            )?;
            let y = text_lines(&area, y, &[row.label], 16)?;
            colour_bar(
                &area,
                y + 4,
                "",
                style::blues,
                &ticks(row.range_mpa),
                row_bar_h,
            )?;
        }
        let bar_h = ((size.1 as i32 - CAPTION_PX as i32 - 170) / 2).clamp(60, BAR_H);
        let y = colour_bar(
            &bars,
            GRID_CAPTION_PX as i32 + 4,
            "particle temperature (°C)",
            grid_temperature_colour,
            &ticks(self.temperature_c),
            bar_h,
        )?;
        dry_swatch(&bars, y + 4, "dry domain")?;
        colour_bar(
            &bars,
            y + 40,
            "crack width (µm)",
            style::viridis,
            &ticks((0.0, self.width_max_m * 1e6)),
            bar_h,
        )?;
        Ok(())
    }

    /// One panel (caption and map) in `area`, its domains coloured over `pressure_mpa`.
    fn draw_panel(
        &self,
        area: &Area<'_>,
        p: &InjectionPanel<'_>,
        polys: &[Vec<(f64, f64)>],
        pressure_mpa: (f64, f64),
    ) -> DrawResult {
        let norm = |v: f64, (lo, hi): (f64, f64)| {
            if hi > lo {
                ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.5
            }
        };
        let (cap, plot) = area.split_vertically(GRID_CAPTION_PX);
        cap.draw(&Text::new(
            p.label.to_string(),
            (GRID_PANEL_PX as i32 / 2, GRID_CAPTION_PX as i32 / 2),
            font(16).pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        let b = p.specimen_box;
        let (w_mm, h_mm) = ((b[2] - b[0]) * 1e3, (b[3] - b[1]) * 1e3);
        let side = (GRID_PANEL_PX - 16) as f64;
        let px_per_mm = side / w_mm.max(h_mm);
        let mut chart = ChartBuilder::on(&plot.margin(4, 4, 8, 8)).build_cartesian_2d(
            b[0] * 1e3..b[0] * 1e3 + side / px_per_mm,
            b[1] * 1e3..b[1] * 1e3 + side / px_per_mm,
        )?;
        if let Some(h) = p.borehole.filter(|h| h.radius_m > 0.0) {
            let colour = style::blues(norm(h.pressure_mpa, pressure_mpa));
            chart.draw_series(std::iter::once(Circle::new(
                (h.centre_m.0 * 1e3, h.centre_m.1 * 1e3),
                (h.radius_m * 1e3 * px_per_mm).round().max(1.0) as i32,
                rgb(colour).filled(),
            )))?;
        }
        chart.draw_series(polys.iter().enumerate().map(|(d, poly)| {
            let pts: Vec<(f64, f64)> = poly.iter().map(|&(x, y)| (x * 1e3, y * 1e3)).collect();
            Polygon::new(
                pts,
                rgb(cell_colour(p.cells, d, Some(pressure_mpa))).filled(),
            )
        }))?;
        let f = p.frame;
        let n = f.x.len().min(f.y.len()).min(f.radius.len());
        chart.draw_series((0..n).map(|q| {
            let t = p
                .temperature_c
                .and_then(|t| t.get(q).copied())
                .unwrap_or(25.0);
            let px = (0.7 * f.radius[q] * 1e3 * px_per_mm).round().max(1.0) as i32;
            Circle::new(
                (f.x[q] * 1e3, f.y[q] * 1e3),
                px,
                rgb(grid_temperature_colour(norm(t, self.temperature_c))).filled(),
            )
        }))?;
        let mut order: Vec<&CrackRow> = p.cracks.iter().collect();
        order.sort_by(|a, b| a.width_m.total_cmp(&b.width_m));
        let segments: Vec<(Vec<(f64, f64)>, Rgb)> = order
            .iter()
            .filter_map(|c| {
                let [a, e] = style::crack_segment(f, c)?;
                let colour = style::viridis(norm(c.width_m, (0.0, self.width_max_m)));
                Some((vec![(a.0 * 1e3, a.1 * 1e3), (e.0 * 1e3, e.1 * 1e3)], colour))
            })
            .collect();
        chart.draw_series(
            segments
                .iter()
                .map(|(pts, _)| PathElement::new(pts.clone(), WHITE.stroke_width(6))),
        )?;
        chart.draw_series(
            segments
                .into_iter()
                .map(|(pts, colour)| PathElement::new(pts, rgb(colour).stroke_width(4))),
        )?;
        plot.draw(&Rectangle::new(
            [
                (8, 4),
                (GRID_PANEL_PX as i32 - 8, GRID_PANEL_PX as i32 - 12),
            ],
            RGBColor(120, 120, 120).stroke_width(1),
        ))?;
        Ok(())
    }
}

/// A crack-direction rose: for each of `roses` (label, crack directions in radians, any
/// angle; a crack's direction is the line it runs along), the share of cracks per 15° sector
/// of [0°, 180°), drawn as a half rose mirrored to a full one (0° = horizontal, x), one rose per
/// panel in a row. Fails on an empty list.
pub fn crack_rose_png(
    path: &Path,
    title: &str,
    roses: &[(String, Vec<f64>)],
) -> Result<(), IoError> {
    if roses.is_empty() {
        return Err(IoError::format(path, "no rose to draw".to_string()));
    }
    const SIDE: u32 = 300;
    const SECTORS: usize = 12;
    let cols = roses.len().min(4);
    let rows = roses.len().div_ceil(cols);
    let size = (cols as u32 * SIDE, rows as u32 * (SIDE + 30) + CAPTION_PX);
    render(path, size, |root| {
        let (top, body) = root.split_vertically(CAPTION_PX);
        top.draw(&Text::new(
            title.to_string(),
            (size.0 as i32 / 2, CAPTION_PX as i32 / 2),
            font(20).pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        for (k, (label, dirs)) in roses.iter().enumerate() {
            let (r, c) = ((k / cols) as i32, (k % cols) as i32);
            let area = body
                .clone()
                .shrink((c * SIDE as i32, r * (SIDE as i32 + 30)), (SIDE, SIDE + 30));
            area.draw(&Text::new(
                format!("{label} ({} cracks)", dirs.len()),
                (SIDE as i32 / 2, 14),
                font(14).pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
            let mut hist = [0usize; SECTORS];
            for d in dirs {
                let a = d.rem_euclid(std::f64::consts::PI);
                let s = ((a / std::f64::consts::PI * SECTORS as f64) as usize).min(SECTORS - 1);
                hist[s] += 1;
            }
            let max = hist.iter().copied().max().unwrap_or(0).max(1) as f64;
            let (cx, cy) = (SIDE as i32 / 2, 30 + SIDE as i32 / 2);
            let rmax = (SIDE as f64 / 2.0 - 20.0).max(10.0);
            for ring in [0.5, 1.0] {
                area.draw(&Circle::new(
                    (cx, cy),
                    (ring * rmax) as i32,
                    RGBColor(190, 190, 190).stroke_width(1),
                ))?;
            }
            area.draw(&PathElement::new(
                vec![(cx - rmax as i32, cy), (cx + rmax as i32, cy)],
                RGBColor(190, 190, 190),
            ))?;
            area.draw(&PathElement::new(
                vec![(cx, cy - rmax as i32), (cx, cy + rmax as i32)],
                RGBColor(190, 190, 190),
            ))?;
            for (s, &h) in hist.iter().enumerate() {
                if h == 0 {
                    continue;
                }
                let len = rmax * h as f64 / max;
                for half in [0.0, std::f64::consts::PI] {
                    let a0 = half + s as f64 * std::f64::consts::PI / SECTORS as f64;
                    let a1 = a0 + std::f64::consts::PI / SECTORS as f64;
                    let mut pts = vec![(cx, cy)];
                    for t in 0..=8 {
                        let a = a0 + (a1 - a0) * f64::from(t) / 8.0;
                        // Screen y runs down: an angle above the x axis is drawn upwards.
                        pts.push((
                            cx + (len * a.cos()).round() as i32,
                            cy - (len * a.sin()).round() as i32,
                        ));
                    }
                    area.draw(&Polygon::new(pts, rgb(PALETTE[0]).filled()))?;
                }
            }
        }
        Ok(())
    })
}

/// A colour map for per-particle fields.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourMap {
    /// Matplotlib's viridis (dark blue → green → yellow): the default for any field.
    #[default]
    Viridis,
    /// Matplotlib's inferno (black → purple → red → pale yellow): warm and perceptually
    /// ordered, for temperatures.
    Inferno,
}

impl ColourMap {
    /// The colour function of the map, `t` ∈ [0, 1].
    fn function(self) -> fn(f64) -> Rgb {
        match self {
            Self::Viridis => style::viridis,
            Self::Inferno => style::inferno,
        }
    }
}

/// Draw the particles of `frame` as discs to scale, coloured (viridis) by the per-particle field
/// `field_name`, with a colour bar labelled `colorbar_label` showing the field's range.
/// Particles whose value is not finite are drawn grey.
pub fn particle_field_png(
    path: &Path,
    frame: &ParticleFrame,
    field_name: &str,
    colorbar_label: &str,
    title: &str,
) -> Result<(), IoError> {
    let values = field_values(path, frame, field_name)?;
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let range = (lo <= hi).then_some((lo, hi));
    draw_field(
        path,
        frame,
        values,
        range,
        ColourMap::Viridis,
        colorbar_label,
        title,
    )
}

/// Like [`particle_field_png`], but on the fixed colour range `range = (lo, hi)` (in the field's
/// unit; values outside saturate at the ends of the map) and with the colour map `map`, so that
/// several maps of one run share one scale. `lo == hi` colours every finite value with the
/// middle of the map. Fails without writing if the range is not finite or `lo > hi`.
pub fn particle_field_scaled_png(
    path: &Path,
    frame: &ParticleFrame,
    field_name: &str,
    colorbar_label: &str,
    title: &str,
    range: (f64, f64),
    map: ColourMap,
) -> Result<(), IoError> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(IoError::format(
            path,
            format!("colour range [{lo}, {hi}] is not a finite interval"),
        ));
    }
    let values = field_values(path, frame, field_name)?;
    draw_field(path, frame, values, Some(range), map, colorbar_label, title)
}

/// A temperature map: the discs of `frame` coloured (inferno) by their `temperature_c` field on
/// the colour range `range_c = (lo, hi)`, °C, with a colour bar labelled "temperature (°C)".
/// See [`particle_field_scaled_png`].
pub fn temperature_map_png(
    path: &Path,
    frame: &ParticleFrame,
    range_c: (f64, f64),
    title: &str,
) -> Result<(), IoError> {
    particle_field_scaled_png(
        path,
        frame,
        TEMPERATURE_FIELD,
        TEMPERATURE_LABEL,
        title,
        range_c,
        ColourMap::Inferno,
    )
}

/// Name of the per-particle temperature field, °C.
pub const TEMPERATURE_FIELD: &str = "temperature_c";
/// Colour-bar label of the temperature maps.
pub const TEMPERATURE_LABEL: &str = "temperature (°C)";

/// The values of the per-particle field `field_name` of `frame`, or an error listing the fields
/// the frame has.
fn field_values<'f>(
    path: &Path,
    frame: &'f ParticleFrame,
    field_name: &str,
) -> Result<&'f [f64], IoError> {
    frame
        .fields
        .iter()
        .find(|(n, _)| n == field_name)
        .map(|(_, v)| v.as_slice())
        .ok_or_else(|| {
            let known: Vec<&str> = frame.fields.iter().map(|(n, _)| n.as_str()).collect();
            IoError::format(
                path,
                format!(
                    "frame has no field {field_name:?} (it has: {})",
                    known.join(", ")
                ),
            )
        })
}

/// Draw a field map of `values` with colour map `map` on `range` (`None`: no finite values).
fn draw_field(
    path: &Path,
    frame: &ParticleFrame,
    values: &[f64],
    range: Option<(f64, f64)>,
    map: ColourMap,
    colorbar_label: &str,
    title: &str,
) -> Result<(), IoError> {
    let colour = map.function();
    let normalise = move |v: f64| match range {
        Some((lo, hi)) if hi > lo => (v - lo) / (hi - lo),
        _ => 0.5,
    };
    // Specimen box = the frame's own extent.
    let view = SpecimenView::new(frame, [f64::NAN; 4]);
    render(path, view.image_size(), |root| {
        let (chart_area, panel) = view.layout(root, title)?;
        let mut chart = view.chart(&chart_area)?;
        view.draw_discs(&mut chart, |p| match values.get(p) {
            Some(v) if v.is_finite() => (colour(normalise(*v)), None),
            _ => ((160, 160, 160), None),
        })?;
        let ticks: Vec<(f64, String)> = match range {
            Some((lo, hi)) if hi > lo => field_ticks(lo, hi),
            Some((lo, _)) => vec![(0.5, fmt_tick(lo))],
            None => vec![(0.5, "no finite values".to_string())],
        };
        let y = text_lines(&panel, 20, &[colorbar_label], 18)?;
        colour_bar(&panel, y + 8, "", colour, &ticks, BAR_H)?;
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Shared drawing machinery

/// Register the embedded font once (plotters looks fonts up by family name).
fn ensure_font() -> DrawResult {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded DejaVu Sans font could not be loaded".into())
    }
}

/// The text style of every figure.
///
/// Use sizes 14, 18, 20, 24, 26 or 28: at other small sizes plotters' ab_glyph renderer puts
/// some glyphs (like the decimal point) a pixel off the baseline.
fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

/// Convert a colour-map colour.
fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Render a `size` PNG to `path` (atomically) with `draw`.
fn render<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), IoError>
where
    F: FnOnce(&Area<'_>) -> DrawResult,
{
    with_temp_path(path, |tmp| {
        let result = (|| -> DrawResult {
            ensure_font()?;
            let root = BitMapBackend::new(tmp, size).into_drawing_area();
            root.fill(&WHITE)?;
            draw(&root)?;
            root.present()?;
            Ok(())
        })();
        result.map_err(|e| IoError::plot(path, e))
    })
}

/// Compact tick text: no float noise, scientific notation for very large or small magnitudes.
fn fmt_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.50e-4 -> 1.5e-4
        match s.split_once('e') {
            Some((m, e)) => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            None => s,
        }
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// Ticks of a colour bar spanning `lo < hi`: both ends, and the round values (multiples of 1, 2
/// or 5 × 10ᵏ, about six over the span) not too close to an end to share its label's row.
fn field_ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let span = hi - lo;
    let mut ticks = vec![(0.0, fmt_tick(lo))];
    let raw = span / 6.0;
    let decade = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * decade);
    if step.is_finite() && step > 0.0 {
        let mut k = (lo / step).ceil();
        while k * step < hi {
            let t = (k * step - lo) / span;
            if (0.08..=0.92).contains(&t) {
                ticks.push((t, fmt_tick(k * step)));
            }
            k += 1.0;
        }
    }
    ticks.push((1.0, fmt_tick(hi)));
    ticks
}

/// Ticks 0, 0.5, 1 of a normalised colour bar.
fn unit_ticks() -> Vec<(f64, String)> {
    vec![(0.0, "0".into()), (0.5, "0.5".into()), (1.0, "1".into())]
}

/// Draw lines of text from pixel row `y`; returns the row below the last line.
fn text_lines(panel: &Area<'_>, mut y: i32, lines: &[&str], size: u32) -> DrawResult<i32> {
    for line in lines {
        panel.draw(&Text::new(line.to_string(), (12, y), font(size)))?;
        y += size as i32 + 6;
    }
    Ok(y)
}

/// Height of a colour bar, px.
const BAR_H: i32 = 220;
/// Height of a colour bar in a panel holding several, px.
const SHORT_BAR_H: i32 = 160;

/// A vertical colour bar (value 1 at the top, `bar_h` px high) with tick labels at normalised positions and an
/// optional title above; returns the pixel row below it.
/// The legend entry of a dry domain at height `y`: a swatch of [`DRY`] and its label.
fn dry_swatch(panel: &Area<'_>, y: i32, label: &str) -> DrawResult<()> {
    panel.draw(&Rectangle::new([(16, y), (44, y + 18)], rgb(DRY).filled()))?;
    panel.draw(&Rectangle::new(
        [(16, y), (44, y + 18)],
        BLACK.stroke_width(1),
    ))?;
    panel.draw(&Text::new(
        label,
        (53, y + 9),
        font(14).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    Ok(())
}

fn colour_bar(
    panel: &Area<'_>,
    top: i32,
    title: &str,
    map: fn(f64) -> Rgb,
    ticks: &[(f64, String)],
    bar_h: i32,
) -> DrawResult<i32> {
    const BAR_W: i32 = 28;
    const X0: i32 = 16;
    let mut y0 = top;
    if !title.is_empty() {
        y0 = text_lines(panel, top, &[title], 18)?;
    }
    for k in 0..bar_h {
        let t = 1.0 - f64::from(k) / f64::from(bar_h - 1);
        panel.draw(&Rectangle::new(
            [(X0, y0 + k), (X0 + BAR_W, y0 + k + 1)],
            rgb(map(t)).filled(),
        ))?;
    }
    panel.draw(&Rectangle::new(
        [(X0, y0), (X0 + BAR_W, y0 + bar_h)],
        BLACK.stroke_width(1),
    ))?;
    let label = font(14).pos(Pos::new(HPos::Left, VPos::Center));
    for (t, text) in ticks {
        let y = y0 + ((1.0 - t) * f64::from(bar_h - 1)).round() as i32;
        panel.draw(&PathElement::new(
            vec![(X0 + BAR_W, y), (X0 + BAR_W + 5, y)],
            BLACK,
        ))?;
        panel.draw(&Text::new(text.clone(), (X0 + BAR_W + 9, y), label.clone()))?;
    }
    Ok(y0 + bar_h + 8)
}

/// The smallest positive radius of a frame (0 for an empty frame).
fn min_radius(frame: &ParticleFrame) -> f64 {
    let r = frame
        .radius
        .iter()
        .copied()
        .filter(|r| *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Geometry of a to-scale specimen drawing: the region shown (mm) and its pixel scale.
struct SpecimenView<'f> {
    frame: &'f ParticleFrame,
    /// Initial box in mm, if finite.
    specimen_mm: Option<[f64; 4]>,
    /// Region shown, mm: `[xmin, ymin, xmax, ymax]`.
    region: [f64; 4],
    /// Pixels per millimetre, equal on both axes.
    px_per_mm: f64,
}

impl<'f> SpecimenView<'f> {
    /// The region covering `specimen_box` (m, ignored if not finite) and every disc, padded 3 %.
    fn new(frame: &'f ParticleFrame, specimen_box: [f64; 4]) -> Self {
        let specimen_mm = specimen_box
            .iter()
            .all(|v| v.is_finite())
            .then(|| specimen_box.map(|v| v * 1e3))
            .filter(|b| b[2] > b[0] && b[3] > b[1]);
        let mut r = specimen_mm.unwrap_or([
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ]);
        for p in 0..frame.x.len() {
            let (Some(&x), Some(&y)) = (frame.x.get(p), frame.y.get(p)) else {
                continue;
            };
            let rad = frame.radius.get(p).copied().unwrap_or(0.0);
            if !(x.is_finite() && y.is_finite() && rad.is_finite()) {
                continue;
            }
            let (x, y, rad) = (x * 1e3, y * 1e3, rad * 1e3);
            r = [
                r[0].min(x - rad),
                r[1].min(y - rad),
                r[2].max(x + rad),
                r[3].max(y + rad),
            ];
        }
        if !(r[2] > r[0] && r[3] > r[1]) {
            r = [0.0, 0.0, 1.0, 1.0];
        }
        let pad = 0.03 * (r[2] - r[0]).max(r[3] - r[1]);
        let region = [r[0] - pad, r[1] - pad, r[2] + pad, r[3] + pad];
        let (w, h) = (region[2] - region[0], region[3] - region[1]);
        // Long side SPECIMEN_PX, short side at least 40 % of it (the region widens to fit).
        let px_per_mm = SPECIMEN_PX / w.max(h);
        let mut view = Self {
            frame,
            specimen_mm,
            region,
            px_per_mm,
        };
        let min_side = 0.4 * SPECIMEN_PX / px_per_mm;
        view.widen(min_side.max(w), min_side.max(h));
        view
    }

    /// Grow the region symmetrically to `w × h` mm.
    fn widen(&mut self, w: f64, h: f64) {
        let r = &mut self.region;
        let (cx, cy) = ((r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0);
        *r = [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0];
    }

    /// Plotting area size in px.
    fn plot_px(&self) -> (u32, u32) {
        let w = (self.region[2] - self.region[0]) * self.px_per_mm;
        let h = (self.region[3] - self.region[1]) * self.px_per_mm;
        (w.round() as u32, h.round() as u32)
    }

    /// Whole image size in px.
    fn image_size(&self) -> (u32, u32) {
        let (w, h) = self.plot_px();
        (
            w + 2 * MARGIN + Y_LABEL_AREA + PANEL_PX,
            h + 2 * MARGIN + X_LABEL_AREA + CAPTION_PX,
        )
    }

    /// Split the image into caption, chart area and side panel.
    fn layout<'a>(&self, root: &Area<'a>, title: &str) -> DrawResult<(Area<'a>, Area<'a>)> {
        let (caption, body) = root.split_vertically(CAPTION_PX);
        let (w, _) = caption.dim_in_pixel();
        caption.draw(&Text::new(
            title.to_string(),
            (w as i32 / 2, CAPTION_PX as i32 / 2 + 4),
            font(26).pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        let (plot_w, _) = self.plot_px();
        Ok(body.split_horizontally(plot_w + 2 * MARGIN + Y_LABEL_AREA))
    }

    /// The to-scale chart, in mm, with axes and the initial specimen outline.
    fn chart<'a>(
        &self,
        area: &Area<'a>,
    ) -> DrawResult<ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>>
    {
        let r = self.region;
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(r[0]..r[2], r[1]..r[3])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (mm)")
            .y_desc("y (mm)")
            .x_label_formatter(&|v| fmt_tick(*v))
            .y_label_formatter(&|v| fmt_tick(*v))
            .label_style(font(14))
            .axis_desc_style(font(18))
            .draw()?;
        if let Some(b) = self.specimen_mm {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(b[0], b[1]), (b[2], b[3])],
                RGBColor(120, 140, 170).stroke_width(1),
            )))?;
        }
        Ok(chart)
    }

    /// Every disc to scale, filled with `colour(p).0` and outlined with `colour(p).1`.
    fn draw_discs<'a, F>(
        &self,
        chart: &mut ChartContext<
            'a,
            BitMapBackend<'a>,
            Cartesian2d<RangedCoordf64, RangedCoordf64>,
        >,
        colour: F,
    ) -> DrawResult
    where
        F: Fn(usize) -> (Rgb, Option<Rgb>),
    {
        let f = self.frame;
        let n = f.x.len().min(f.y.len()).min(f.radius.len());
        let discs = (0..n).flat_map(|p| {
            let centre = (f.x[p] * 1e3, f.y[p] * 1e3);
            let px = (f.radius[p] * 1e3 * self.px_per_mm).round().max(1.0) as i32;
            // An outline is a slightly larger disc underneath (a stroked circle leaves gaps).
            let (fill, outline) = colour(p);
            let mut shapes = Vec::with_capacity(2);
            if let Some(o) = outline.filter(|_| px >= 3) {
                shapes.push(Circle::new(centre, px, rgb(o).filled()));
                shapes.push(Circle::new(centre, px - 1, rgb(fill).filled()));
            } else {
                shapes.push(Circle::new(centre, px, rgb(fill).filled()));
            }
            shapes
        });
        chart.draw_series(discs)?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Line plots

/// Finite samples of a curve, and only positive ones on logarithmic axes.
fn visible_points(plot: &LinePlot, curve: &Curve) -> Vec<(f64, f64)> {
    curve
        .x
        .iter()
        .zip(&curve.y)
        .map(|(&x, &y)| (x, y))
        .filter(|&(x, y)| {
            x.is_finite() && y.is_finite() && (!plot.log_x || x > 0.0) && (!plot.log_y || y > 0.0)
        })
        .collect()
}

/// The padded axis range of `values` (linear: ±5 % of the span; log: a factor 1.25).
fn axis_range(values: impl Iterator<Item = f64>, log: bool) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    match (lo.is_finite(), log) {
        (false, false) => 0.0..1.0,
        (false, true) => 1.0..10.0,
        (true, true) => {
            let (lo, hi) = if hi > lo {
                (lo, hi)
            } else {
                (lo / 2.0, hi * 2.0)
            };
            lo / 1.25..hi * 1.25
        }
        (true, false) => {
            let span = hi - lo;
            let pad = if span > 0.0 {
                0.05 * span
            } else {
                0.1 * lo.abs().max(1e-300).max(if lo == 0.0 { 1.0 } else { 0.0 })
            };
            lo - pad..hi + pad
        }
    }
}

/// The legend corner that covers the fewest samples (in normalised plot coordinates).
fn legend_corner(
    points: &[(f64, f64)],
    x: &std::ops::Range<f64>,
    y: &std::ops::Range<f64>,
    log_x: bool,
    log_y: bool,
) -> SeriesLabelPosition {
    let norm = normalised;
    let corners = [
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperLeft);
    for (pos, right, upper) in corners {
        let covered = points
            .iter()
            .filter(|&&(px, py)| {
                let (u, v) = (norm(px, x, log_x), norm(py, y, log_y));
                let in_x = if right { u > 0.6 } else { u < 0.4 };
                let in_y = if upper { v > 0.65 } else { v < 0.35 };
                in_x && in_y
            })
            .count();
        if covered < best.0 {
            best = (covered, pos);
        }
    }
    best.1
}

/// Formats one tick value of an axis.
type TickFormatter = Box<dyn Fn(&f64) -> String>;

/// Legend position and tick texts of a line plot.
struct Layout {
    corner: SeriesLabelPosition,
    x_ticks: TickFormatter,
    y_ticks: TickFormatter,
}

/// Tick texts of an axis. A logarithmic axis has a tick at every 1–9 × 10ᵏ; only 1, 2 and 5
/// × 10ᵏ are labelled (only 10ᵏ beyond three decades) so that the labels do not overlap.
fn tick_formatter(log: bool, range: &std::ops::Range<f64>) -> TickFormatter {
    if !log {
        return Box::new(|v| fmt_tick(*v));
    }
    let decades = (range.end / range.start).log10();
    let nice: &'static [f64] = if decades > 3.0 {
        &[1.0, 10.0]
    } else {
        &[1.0, 2.0, 5.0, 10.0]
    };
    Box::new(move |v| {
        let mantissa = v / 10f64.powf(v.log10().floor());
        if nice.iter().any(|n| (mantissa - n).abs() < 1e-6 * n) {
            fmt_tick(*v)
        } else {
            String::new()
        }
    })
}

/// Dispatch on the four linear/log axis combinations.
fn draw_line_plot(root: &Area<'_>, plot: &LinePlot, markers: &[Marker]) -> DrawResult {
    let curves: Vec<Vec<(f64, f64)>> = plot
        .curves
        .iter()
        .map(|c| visible_points(plot, c))
        .collect();
    let markers: Vec<&Marker> = markers
        .iter()
        .filter(|m| {
            let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
            ok(m.x, plot.log_x) && ok(m.y, plot.log_y)
        })
        .collect();
    let all: Vec<(f64, f64)> = curves
        .iter()
        .flatten()
        .copied()
        .chain(markers.iter().map(|m| (m.x, m.y)))
        .collect();
    let xr = axis_range(all.iter().map(|p| p.0), plot.log_x);
    let yr = axis_range(all.iter().map(|p| p.1), plot.log_y);
    // A marker's label goes left of its dot in the right 40 % of the plot.
    let markers: Vec<(&Marker, bool)> = markers
        .into_iter()
        .map(|m| (m, normalised(m.x, &xr, plot.log_x) > 0.6))
        .collect();
    let layout = Layout {
        corner: legend_corner(&all, &xr, &yr, plot.log_x, plot.log_y),
        x_ticks: tick_formatter(plot.log_x, &xr),
        y_ticks: tick_formatter(plot.log_y, &yr),
    };
    let m = &markers;
    match (plot.log_x, plot.log_y) {
        (false, false) => draw_curves(root, plot, &curves, m, xr, yr, layout),
        (true, false) => draw_curves(root, plot, &curves, m, xr.log_scale(), yr, layout),
        (false, true) => draw_curves(root, plot, &curves, m, xr, yr.log_scale(), layout),
        (true, true) => draw_curves(
            root,
            plot,
            &curves,
            m,
            xr.log_scale(),
            yr.log_scale(),
            layout,
        ),
    }
}

/// Position of `v` in the axis range `r`, 0 at the start and 1 at the end.
fn normalised(v: f64, r: &std::ops::Range<f64>, log: bool) -> f64 {
    if log {
        (v.ln() - r.start.ln()) / (r.end.ln() - r.start.ln())
    } else {
        (v - r.start) / (r.end - r.start)
    }
}

/// Draw the axes, curves, markers (each with whether its label goes left of the dot) and
/// legend on coordinates `x` × `y`.
fn draw_curves<X, Y>(
    root: &Area<'_>,
    plot: &LinePlot,
    curves: &[Vec<(f64, f64)>],
    markers: &[(&Marker, bool)],
    x: X,
    y: Y,
    layout: Layout,
) -> DrawResult
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, font(26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(85)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .x_label_formatter(&layout.x_ticks)
        .y_label_formatter(&layout.y_ticks)
        .label_style(font(18))
        .axis_desc_style(font(20))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()?;
    let mut any_label = false;
    for (k, (curve, pts)) in plot.curves.iter().zip(curves).enumerate() {
        // Past the palette's ten colours the curves are told apart by dashed lines and hollow
        // markers (curves 10–19), so no two curves of a plot look alike below 20.
        let colour = rgb(PALETTE[k % PALETTE.len()]);
        let second = k / PALETTE.len() % 2 == 1;
        let marker_style = if second {
            colour.stroke_width(2)
        } else {
            colour.filled()
        };
        let line = if second {
            chart.draw_series(DashedLineSeries::new(
                pts.iter().copied(),
                8,
                5,
                colour.stroke_width(2),
            ))?
        } else {
            chart.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
        };
        if !curve.label.is_empty() {
            any_label = true;
            let marker = if plot.points { 4 } else { 0 };
            let gap = if second { (9, 15) } else { (12, 12) };
            line.label(curve.label.as_str()).legend(move |(lx, ly)| {
                EmptyElement::at((lx, ly))
                    + PathElement::new(vec![(0, 0), (gap.0, 0)], colour.stroke_width(2))
                    + PathElement::new(vec![(gap.1, 0), (24, 0)], colour.stroke_width(2))
                    + Circle::new((12, 0), marker, marker_style)
            });
        }
        if plot.points {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, marker_style)))?;
        }
    }
    let mark = RGBColor(150, 0, 20);
    for &(m, left) in markers {
        let (offset, anchor) = if left {
            (-12, HPos::Right)
        } else {
            (12, HPos::Left)
        };
        let label = font(18).color(&mark).pos(Pos::new(anchor, VPos::Center));
        chart.draw_series(std::iter::once(
            EmptyElement::at((m.x, m.y))
                + Circle::new((0, 0), 7, WHITE.filled())
                + Circle::new((0, 0), 5, mark.filled())
                + Text::new(m.label.clone(), (offset, 0), label),
        ))?;
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(layout.corner)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(18))
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{check_png, sample_cracks, sample_frame, test_dir};

    fn stress_strain_family() -> LinePlot {
        let curves = [25.0, 200.0, 400.0, 600.0]
            .iter()
            .map(|&temp| {
                let peak = 180.0 * (1.0 - temp / 1200.0);
                let x: Vec<f64> = (0..200).map(|k| k as f64 * 0.002).collect();
                let y = x
                    .iter()
                    .map(|&e| {
                        let s = e / 0.2;
                        peak * s * (1.0 - s).exp()
                    })
                    .collect();
                Curve {
                    label: format!("{temp} °C"),
                    x,
                    y,
                }
            })
            .collect();
        LinePlot {
            title: "Uniaxial compression after heating".into(),
            x_label: "axial strain (%)".into(),
            y_label: "axial stress σ₁ (MPa)".into(),
            curves,
            ..LinePlot::default()
        }
    }

    #[test]
    fn line_plots_render_as_pngs() {
        let dir = test_dir("plot_lines");
        let p = dir.join("stress_strain.png");
        line_plot_png(&p, &stress_strain_family()).unwrap();
        assert_eq!(check_png(&p, 20_000), LINE_PLOT_SIZE);

        let speed = LinePlot {
            title: "Speed vs error".into(),
            x_label: "time step (s)".into(),
            y_label: "relative error".into(),
            curves: vec![Curve {
                label: "energy balance".into(),
                x: vec![1e-9, 3e-9, 1e-8, 3e-8, 0.0],
                y: vec![1e-4, 4e-4, 2e-3, 9e-3, 1.0],
            }],
            log_x: true,
            log_y: true,
            points: true,
        };
        let p = dir.join("speed.png");
        line_plot_png(&p, &speed).unwrap();
        check_png(&p, 10_000);

        // Degenerate inputs still draw (no data, a single point).
        let p = dir.join("empty.png");
        line_plot_png(&p, &LinePlot::default()).unwrap();
        check_png(&p, 2_000);
        let p = dir.join("single.png");
        let single = LinePlot {
            curves: vec![Curve {
                label: "one".into(),
                x: vec![2.0],
                y: vec![2.0],
            }],
            points: true,
            ..LinePlot::default()
        };
        line_plot_png(&p, &single).unwrap();
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            4,
            "temporary files left"
        );
    }

    /// Pixels of `colour` in the line plot of `plot`, drawn into memory.
    fn pixels_of(plot: &LinePlot, colour: Rgb) -> usize {
        let (w, h) = LINE_PLOT_SIZE;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        ensure_font().unwrap();
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            draw_line_plot(&root, plot, &[]).unwrap();
            root.present().unwrap();
        }
        buf.chunks(3)
            .filter(|p| (p[0], p[1], p[2]) == colour)
            .count()
    }

    #[test]
    fn curves_past_the_palette_are_dashed_and_hollow() {
        let line = Curve {
            label: String::new(),
            x: (0..50).map(f64::from).collect(),
            y: (0..50).map(|k| f64::from(k % 7)).collect(),
        };
        let one = LinePlot {
            curves: vec![line.clone()],
            points: true,
            ..LinePlot::default()
        };
        // The same curve as the 11th of a plot whose first ten are empty: it takes the first
        // colour again, dashed with hollow markers.
        let mut eleven = one.clone();
        eleven.curves = vec![Curve::default(); 10];
        eleven.curves.push(line);
        let solid = pixels_of(&one, PALETTE[0]);
        let dashed = pixels_of(&eleven, PALETTE[0]);
        assert!(solid > 2000, "{solid}");
        assert!(
            dashed > solid / 4 && dashed < solid * 9 / 10,
            "dashed {dashed} against solid {solid}"
        );
    }

    #[test]
    fn crack_pattern_renders_to_scale() {
        let dir = test_dir("plot_cracks");
        let p = dir.join("cracks.png");
        let frame = sample_frame(1.0, 10);
        let specimen = [0.0, 0.0, 12.0e-3, 14.0e-3];
        crack_pattern_png(&p, &frame, &sample_cracks(), specimen, "Crack pattern").unwrap();
        let (w, h) = check_png(&p, 20_000);
        let view = SpecimenView::new(&frame, specimen);
        assert_eq!((w, h), view.image_size());
        // Equal aspect: the plotting area has the region's proportions.
        let (pw, ph) = view.plot_px();
        let r = view.region;
        let ratio = (r[2] - r[0]) / (r[3] - r[1]);
        assert!((f64::from(pw) / f64::from(ph) - ratio).abs() < 0.01);
        // No cracks and no frame geometry still draw.
        let p = dir.join("empty.png");
        crack_pattern_png(&p, &ParticleFrame::default(), &[], [f64::NAN; 4], "empty").unwrap();
        check_png(&p, 2_000);
    }

    /// Pixels of each of `colours` (within 40 per channel: the edges of thick lines are
    /// blended) in the chart of the slip map of `cracks` on `frame`, drawn into memory.
    fn slip_pixels(frame: &ParticleFrame, cracks: &[CrackRow], colours: &[Rgb]) -> Vec<usize> {
        let view = SpecimenView::new(frame, [0.0, 0.0, 12.0e-3, 14.0e-3]);
        let (w, h) = view.image_size();
        let mut buf = vec![0u8; (w * h * 3) as usize];
        ensure_font().unwrap();
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            draw_slip_map(&root, &view, cracks, "slip").unwrap();
            root.present().unwrap();
        }
        // The chart only (left of the panel, below the caption): the panel's text changes
        // with the counts.
        let chart_w = (view.plot_px().0 + 2 * MARGIN + Y_LABEL_AREA) as usize;
        let (w, top) = (w as usize, CAPTION_PX as usize);
        let in_chart = |k: usize| (k % w) < chart_w && (k / w) >= top;
        let near = |p: &[u8], c: Rgb| {
            [(p[0], c.0), (p[1], c.1), (p[2], c.2)]
                .iter()
                .all(|&(a, b)| a.abs_diff(b) <= 40)
        };
        colours
            .iter()
            .map(|&c| {
                buf.chunks(3)
                    .enumerate()
                    .filter(|(k, p)| in_chart(*k) && near(p, c))
                    .count()
            })
            .collect()
    }

    #[test]
    fn the_slip_map_colours_each_crack_by_what_it_did() {
        let dir = test_dir("plot_slip");
        let mut run = crate::test_support::sample_record();
        let frame = run.frames.last().unwrap().clone();
        // The sample's cracks all opened more than they slipped; make the first (mechanical)
        // and the last (thermal) slip.
        let opened = run.cracks.clone();
        assert!(opened.iter().all(|c| !c.slipped()));
        let mut mixed = opened.clone();
        for k in [0, mixed.len() - 1] {
            mixed[k].ds_m = 3.0 * mixed[k].dn_m;
        }
        assert!(mixed[mixed.len() - 1].is_thermal() && !mixed[0].is_thermal());
        run.cracks = mixed.clone();
        let p = dir.join("slip.png");
        crack_slip_png(&p, &run, "slip").unwrap();
        assert_eq!(
            check_png(&p, 10_000),
            SpecimenView::new(&frame, run.specimen_box).image_size()
        );
        let before = slip_pixels(&frame, &opened, &[SLIPPED, OPENED]);
        let after = slip_pixels(&frame, &mixed, &[SLIPPED, OPENED]);
        // No red before; two cracks turn from blue to red.
        assert_eq!(before[0], 0);
        assert!(after[0] > before[0] + 20, "{before:?} -> {after:?}");
        assert!(after[1] + 20 < before[1], "{before:?} -> {after:?}");
        // A thermal crack is outlined (black around it), a loading one is not: the thermal
        // cracks alone give more black than no cracks, the loading cracks alone add none to
        // the black of the axes.
        let (th, mech): (Vec<CrackRow>, Vec<CrackRow>) =
            opened.iter().cloned().partition(|c| c.is_thermal());
        let black = |v: &[CrackRow]| slip_pixels(&frame, v, &[THERMAL_OUTLINE])[0];
        let (none, with_th, with_mech) = (black(&[]), black(&th), black(&mech));
        assert!(with_th > none + 20, "{none} {with_th}");
        assert!(with_mech <= none + 5, "{none} {with_mech}");
        // No cracks still draws; no frame is refused, nothing written.
        run.cracks.clear();
        let p = dir.join("empty.png");
        crack_slip_png(&p, &run, "empty").unwrap();
        check_png(&p, 2_000);
        run.frames.clear();
        let p = dir.join("none.png");
        let e = crack_slip_png(&p, &run, "none").unwrap_err();
        assert!(e.to_string().contains("no particle frame"), "{e}");
        assert!(!p.exists());
    }

    #[test]
    fn fluid_map_renders_and_refuses_bad_cells() {
        let dir = test_dir("plot_fluid_map");
        let run = crate::test_support::sample_injection_record();
        let fluid = run.physics("fluid").unwrap();
        let range = pressure_range(&fluid.cells).unwrap();
        assert_eq!(range.0, 0.0);
        assert!(range.1 > 10.0 && range.1 < 12.5, "{range:?}");
        let p = dir.join("fluid_map.png");
        let (frame, cells) = (&run.frames[1], &fluid.cells[1]);
        let b = run.specimen_box;
        fluid_map_png(&p, frame, cells, &run.cracks, b, range, "Fluid").unwrap();
        let (w, h) = check_png(&p, 20_000);
        assert_eq!((w, h), SpecimenView::new(frame, b).image_size());
        // Colours: dry light grey, the highest pressure darkest blue, 0 MPa the palest.
        assert_eq!(cell_colour(cells, 34, Some(range)), DRY);
        assert_eq!(cell_colour(cells, 0, Some((0.0, 0.0))), style::blues(0.5));
        let top = (0..cells.len())
            .max_by(|&i, &j| cells.fields[0].1[i].total_cmp(&cells.fields[0].1[j]))
            .unwrap();
        assert_eq!(cell_colour(cells, top, Some(range)), style::blues(1.0));
        assert_eq!(cell_colour(cells, 29, Some(range)), style::blues(0.0));
        // No pressure anywhere wet: no range; an empty frame still draws.
        assert_eq!(pressure_range(&[CellFrame::default()]), None);
        let empty = dir.join("empty.png");
        let e = CellFrame {
            fields: vec![("pressure_mpa".into(), vec![])],
            ..CellFrame::default()
        };
        fluid_map_png(&empty, frame, &e, &[], b, (0.0, 0.0), "").unwrap();
        // Bad input: an error naming the file, nothing written.
        let bad = dir.join("bad.png");
        let mut c = cells.clone();
        c.fields.remove(0);
        let err = fluid_map_png(&bad, frame, &c, &[], b, range, "").unwrap_err();
        assert!(
            err.to_string().contains("no field \"pressure_mpa\""),
            "{err}"
        );
        let mut c = cells.clone();
        c.fields[1].1.pop();
        let err = fluid_map_png(&bad, frame, &c, &[], b, range, "").unwrap_err();
        assert!(err.to_string().contains("34 values for 35"), "{err}");
        let mut c = cells.clone();
        c.offsets.pop();
        let err = fluid_map_png(&bad, frame, &c, &[], b, range, "").unwrap_err();
        assert!(err.to_string().contains("offsets must rise"), "{err}");
        let err = fluid_map_png(&bad, frame, cells, &[], b, (1.0, 0.0), "").unwrap_err();
        assert!(err.to_string().contains("not a finite interval"), "{err}");
        assert!(!bad.exists());
        // The panel fits: shorter bars with mechanical and thermal cracks in a short image.
        let (_, h) = SpecimenView::new(frame, b).image_size();
        let panel_h = h - CAPTION_PX;
        let tall = fluid_panel_bar_height(panel_h, &[]);
        let mixed = fluid_panel_bar_height(panel_h, &run.cracks);
        assert_eq!(tall, SHORT_BAR_H);
        assert!(mixed < tall && mixed >= 60, "{mixed}");
    }

    #[test]
    fn markers_draw_and_bad_ones_are_skipped() {
        let dir = test_dir("plot_markers");
        let plot = stress_strain_family();
        let p = dir.join("marked.png");
        let markers = [
            Marker {
                x: 0.2,
                y: 150.0,
                label: "peak".into(),
            },
            Marker {
                x: f64::NAN,
                y: 1.0,
                label: "skipped".into(),
            },
        ];
        line_plot_marked_png(&p, &plot, &markers).unwrap();
        let marked = std::fs::read(&p).unwrap();
        let q = dir.join("plain.png");
        line_plot_png(&q, &plot).unwrap();
        assert_ne!(
            marked,
            std::fs::read(&q).unwrap(),
            "the marker drew nothing"
        );
        // Only the non-finite marker: the same picture as none.
        line_plot_marked_png(&p, &plot, &markers[1..]).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
    }

    #[test]
    fn particle_field_renders_and_unknown_field_is_an_error() {
        let dir = test_dir("plot_field");
        let p = dir.join("temperature.png");
        let frame = sample_frame(1.0, 10);
        particle_field_png(
            &p,
            &frame,
            "temperature_c",
            "temperature (°C)",
            "Temperature",
        )
        .unwrap();
        check_png(&p, 20_000);
        let err = particle_field_png(&dir.join("x.png"), &frame, "nope", "", "").unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("x.png") && text.contains("temperature_c, speed_m_s"),
            "{text}"
        );
        assert!(!dir.join("x.png").exists());
    }

    #[test]
    fn scaled_field_maps_take_a_fixed_range_and_refuse_bad_ones() {
        let dir = test_dir("plot_scaled");
        let frame = sample_frame(1.0, 10);
        let p = dir.join("temperature.png");
        temperature_map_png(&p, &frame, (25.0, 600.0), "Temperature at 10 h").unwrap();
        let (w, h) = check_png(&p, 20_000);
        assert_eq!(
            (w, h),
            SpecimenView::new(&frame, [f64::NAN; 4]).image_size()
        );
        // A range narrower than the data saturates; a single value is a valid range.
        let p = dir.join("speed.png");
        particle_field_scaled_png(
            &p,
            &frame,
            "speed_m_s",
            "speed (m/s)",
            "Speed",
            (1e-3, 1e-3),
            ColourMap::Viridis,
        )
        .unwrap();
        check_png(&p, 20_000);
        for range in [(600.0, 25.0), (f64::NAN, 1.0), (0.0, f64::INFINITY)] {
            let bad = dir.join("bad.png");
            let err = temperature_map_png(&bad, &frame, range, "").unwrap_err();
            assert!(err.to_string().contains("not a finite interval"), "{err}");
            assert!(!bad.exists());
        }
        let err = temperature_map_png(
            &dir.join("x.png"),
            &ParticleFrame::default(),
            (0.0, 1.0),
            "",
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("no field \"temperature_c\""),
            "{err}"
        );
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
    }

    #[test]
    fn field_ticks_are_round_between_the_ends() {
        let text =
            |lo, hi| -> Vec<String> { field_ticks(lo, hi).into_iter().map(|(_, s)| s).collect() };
        assert_eq!(
            text(25.0, 600.0),
            ["25", "100", "200", "300", "400", "500", "600"]
        );
        // Step 2 over a span of 7.2; 30 would crowd the end's label 30.1: dropped.
        assert_eq!(text(22.9, 30.1), ["22.9", "24", "26", "28", "30.1"]);
        let ticks = field_ticks(0.0, 1.0e-3);
        assert_eq!(ticks.len(), 6);
        assert_eq!(ticks[1].1, "2e-4");
        assert!((ticks[1].0 - 0.2).abs() < 1e-12);
        assert!(ticks.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn colour_maps_differ() {
        assert_eq!(ColourMap::default(), ColourMap::Viridis);
        assert_eq!(ColourMap::Viridis.function()(0.0), style::viridis(0.0));
        assert_eq!(ColourMap::Inferno.function()(0.3), style::inferno(0.3));
        assert_ne!(ColourMap::Inferno.function()(0.3), style::viridis(0.3));
    }

    #[test]
    fn injection_grid_and_rose_render_and_refuse_bad_input() {
        let dir = test_dir("plot_injection_grid");
        let run = crate::test_support::sample_injection_record();
        let fluid = run.physics("fluid").unwrap();
        let (frame, cells) = (&run.frames[1], &fluid.cells[1]);
        let t: Vec<f64> = (0..frame.x.len()).map(|k| 25.0 + k as f64).collect();
        let panel = InjectionPanel {
            label: "a",
            frame,
            temperature_c: Some(&t),
            cells,
            cracks: &run.cracks,
            specimen_box: run.specimen_box,
            borehole: None,
        };
        let path = dir.join("grid.png");
        let row = |lo, hi| PressureRow {
            label: "σ 5 MPa",
            range_mpa: (lo, hi),
        };
        let (pr, tr) = ([row(0.0, 12.0), row(0.0, 8.0)], (25.0, 600.0));
        injection_grid_png(&path, "grid", &[panel, panel, panel], 2, tr, &pr, 5e-6).unwrap();
        let (w, h) = check_png(&path, 20_000);
        assert_eq!(
            (w, h),
            (
                2 * GRID_PANEL_PX + GRID_PRESSURE_PX + PANEL_PX,
                2 * (GRID_PANEL_PX + GRID_CAPTION_PX) + CAPTION_PX
            )
        );
        // One row: one range.
        let one = dir.join("one.png");
        injection_grid_png(&one, "one", &[panel, panel], 2, tr, &pr[..1], 5e-6).unwrap();
        assert_eq!(
            check_png(&one, 10_000).1,
            GRID_PANEL_PX + GRID_CAPTION_PX + CAPTION_PX
        );
        let bad = dir.join("bad.png");
        let one_row = [row(0.0, 12.0)];
        assert!(
            injection_grid_png(&bad, "g", &[panel], 1, (0.0, f64::NAN), &one_row, 1e-6).is_err()
        );
        let nan_row = [row(0.0, f64::NAN)];
        assert!(injection_grid_png(&bad, "g", &[panel], 1, tr, &nan_row, 1e-6).is_err());
        // A range per row, not one for three rows nor two for one.
        let err = injection_grid_png(&bad, "g", &[panel; 3], 1, tr, &pr, 1e-6).unwrap_err();
        assert!(
            err.to_string()
                .contains("2 pressure ranges for a grid of 3 rows"),
            "{err}"
        );
        assert!(injection_grid_png(&bad, "g", &[panel], 1, tr, &pr, 1e-6).is_err());
        let mut broken = cells.clone();
        broken.fields[0].1.push(1.0);
        let p2 = InjectionPanel {
            cells: &broken,
            ..panel
        };
        assert!(injection_grid_png(&bad, "g", &[p2], 1, tr, &one_row, 1e-6).is_err());
        assert!(!bad.exists());
        let rose = dir.join("rose.png");
        let roses = [
            ("h".to_string(), vec![0.0, 0.1, 3.1]),
            ("v".to_string(), vec![1.57]),
        ];
        crack_rose_png(&rose, "rose", &roses).unwrap();
        check_png(&rose, 2_000);
        assert!(crack_rose_png(&bad, "rose", &[]).is_err());
    }

    /// The pixels (RGB rows) of an injection grid drawn into memory, and its width.
    fn grid_pixels(
        panels: &[InjectionPanel<'_>],
        cols: usize,
        pressure: &[PressureRow<'_>],
    ) -> (Vec<u8>, u32) {
        let g = InjectionGrid::new("g", panels, cols, (25.0, 600.0), pressure, 5e-6).unwrap();
        let (w, h) = g.size();
        let mut buf = vec![0u8; (w * h * 3) as usize];
        ensure_font().unwrap();
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            g.draw(&root).unwrap();
            root.present().unwrap();
        }
        (buf, w)
    }

    /// Pixels of `colour` in the columns `x` and rows `y` of a [`grid_pixels`] image.
    fn count_in(
        img: &(Vec<u8>, u32),
        x: std::ops::Range<u32>,
        y: std::ops::Range<u32>,
        colour: Rgb,
    ) -> usize {
        count_near(img, x, y, colour, 0)
    }

    /// Pixels within `tol` of `colour` in each channel, as [`count_in`].
    fn count_near(
        (buf, w): &(Vec<u8>, u32),
        x: std::ops::Range<u32>,
        y: std::ops::Range<u32>,
        colour: Rgb,
        tol: u8,
    ) -> usize {
        let near = |a: u8, b: u8| a.abs_diff(b) <= tol;
        y.flat_map(|r| x.clone().map(move |c| ((r * w + c) * 3) as usize))
            .filter(|&k| {
                near(buf[k], colour.0) && near(buf[k + 1], colour.1) && near(buf[k + 2], colour.2)
            })
            .count()
    }

    /// Two rows, as the paper's Figs 8–12: a 5 MPa row whose pressures span 5–30 MPa above a
    /// 30 MPa row spanning 30–100 MPa. With a range per row the low row's borehole (a domain at
    /// its row's top, 30 MPa) is drawn in the darkest blue of the map, which a shared 5–100 MPa
    /// range would draw pale (30 MPa is a third of the way up); each row has its bar.
    #[test]
    fn each_row_of_an_injection_grid_has_its_own_pressure_range_and_bar() {
        let run = crate::test_support::sample_injection_record();
        let fluid = run.physics("fluid").unwrap();
        let frame = &run.frames[2];
        // The domain nearest the centre is the borehole at the row's top pressure; the others
        // fall from the row's bottom at the rim to 80 % of the way up near the borehole.
        let row_cells = |(lo, hi): (f64, f64)| {
            let mut c = fluid.cells[2].clone();
            let polys = cell_polygons(&c).unwrap();
            let dist: Vec<f64> = polys
                .iter()
                .map(|p| {
                    let n = p.len() as f64;
                    let (x, y) = p.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0, a.1 + q.1));
                    (x / n - 6.0e-3).hypot(y / n - 7.0e-3)
                })
                .collect();
            let hole = (0..dist.len())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
                .unwrap();
            let p = &mut c.fields[0].1;
            for (k, v) in p.iter_mut().enumerate() {
                let d = (dist[k] / 7.0e-3).min(1.0);
                *v = lo + 0.8 * (hi - lo) * (1.0 - d);
            }
            p[hole] = hi;
            c.fields[1].1 = vec![1.01; dist.len()];
            c
        };
        let (low, high) = ((5.0, 30.0), (30.0, 100.0));
        let (c5, c30) = (row_cells(low), row_cells(high));
        let panel = |label, cells| InjectionPanel {
            label,
            frame,
            temperature_c: None,
            cells,
            cracks: &[],
            specimen_box: run.specimen_box,
            borehole: None,
        };
        let panels = [panel("5 MPa", &c5), panel("30 MPa", &c30)];
        let rows = [
            PressureRow {
                label: "σ 5 MPa",
                range_mpa: low,
            },
            PressureRow {
                label: "σ 30 MPa",
                range_mpa: high,
            },
        ];
        let img = grid_pixels(&panels, 1, &rows);
        let row_px = InjectionGrid::ROW_PX;
        let row_band = |r: u32| CAPTION_PX + r * row_px..CAPTION_PX + (r + 1) * row_px;
        let top = style::blues(1.0);
        let (maps, bars) = (
            0..GRID_PANEL_PX,
            GRID_PANEL_PX..GRID_PANEL_PX + GRID_PRESSURE_PX,
        );
        // The low row's borehole domain (a triangle of the 2 mm lattice, ~1700 px² at 26 px/mm,
        // less the particles over its corners) in its row's top colour; the high row's too.
        let hole5 = count_in(&img, maps.clone(), row_band(0), top);
        let hole30 = count_in(&img, maps.clone(), row_band(1), top);
        assert!(hole5 > 100, "{hole5} px of the top colour in the 5 MPa row");
        assert!(
            hole30 > 100,
            "{hole30} px of the top colour in the 30 MPa row"
        );
        // Shared 5–100 MPa: the low row's borehole is pale, none of it the darkest blue.
        let shared = [PressureRow {
            label: "all",
            range_mpa: (5.0, 100.0),
        }; 2];
        let pale = grid_pixels(&panels, 1, &shared);
        assert_eq!(count_in(&pale, maps.clone(), row_band(0), top), 0);
        let third = style::blues((30.0 - 5.0) / 95.0);
        assert!(count_in(&pale, maps, row_band(0), third) > 100);
        // A bar beside each row: its top rows of pixels in the darkest blue, its bottom ones in
        // the palest (within 2 of each channel: the outline covers the end rows), both within
        // the row's band of the pressure column.
        for r in 0..2 {
            let band = row_band(r);
            let n = count_near(&img, bars.clone(), band.clone(), top, 2);
            assert!(n >= 20, "row {r}: {n} px of the bar's top");
            let n = count_near(&img, bars.clone(), band, style::blues(0.0), 2);
            assert!(n >= 20, "row {r}: {n} px of the bar's bottom");
        }
        // The shared column holds no pressure bar.
        let shared_col =
            GRID_PANEL_PX + GRID_PRESSURE_PX..GRID_PANEL_PX + GRID_PRESSURE_PX + PANEL_PX;
        let all_rows = CAPTION_PX..CAPTION_PX + 2 * row_px;
        assert_eq!(count_near(&img, shared_col, all_rows, top, 2), 0);
    }

    /// A borehole that is no domain of the cells (it opened to the rim) is drawn as a disc of its
    /// pressure; without its mark the hole stays white.
    #[test]
    fn a_borehole_outside_the_domains_is_drawn_at_its_pressure() {
        let run = crate::test_support::sample_injection_record();
        let centre = (6.0e-3, 7.0e-3);
        let mut frame = run.frames[2].clone();
        let keep: Vec<usize> = (0..frame.x.len())
            .filter(|&k| (frame.x[k] - centre.0).hypot(frame.y[k] - centre.1) > 2.5e-3)
            .collect();
        frame.x = keep.iter().map(|&k| frame.x[k]).collect();
        frame.y = keep.iter().map(|&k| frame.y[k]).collect();
        frame.radius = keep.iter().map(|&k| frame.radius[k]).collect();
        frame.fields.clear();
        let cells = CellFrame::default();
        let mark = BoreholeMark {
            centre_m: centre,
            radius_m: 2.5e-3,
            pressure_mpa: 30.0,
        };
        let panel = InjectionPanel {
            label: "5 MPa",
            frame: &frame,
            temperature_c: None,
            cells: &cells,
            cracks: &[],
            specimen_box: run.specimen_box,
            borehole: Some(mark),
        };
        let rows = [PressureRow {
            label: "σ 5 MPa",
            range_mpa: (5.0, 30.0),
        }];
        let band = CAPTION_PX..CAPTION_PX + InjectionGrid::ROW_PX;
        let top = style::blues(1.0);
        let img = grid_pixels(&[panel], 1, &rows);
        // The disc of 2.5 mm at 26 px/mm: ~13 000 px², less the lining particles' overlap.
        let n = count_in(&img, 0..GRID_PANEL_PX, band.clone(), top);
        assert!(n > 5_000, "{n} px of the borehole's colour");
        let none = InjectionPanel {
            borehole: None,
            ..panel
        };
        let img = grid_pixels(&[none], 1, &rows);
        assert_eq!(count_in(&img, 0..GRID_PANEL_PX, band, top), 0);
    }

    #[test]
    fn crack_counts_read_well_for_each_mix() {
        let all = sample_cracks();
        assert_eq!(
            crack_count_lines(&all),
            [
                "cracks: 7",
                "mechanical 5",
                "  tensile 4, shear 1",
                "thermal 2",
                "  tensile 1, shear 1"
            ]
        );
        let thermal: Vec<CrackRow> = all.iter().filter(|c| c.is_thermal()).cloned().collect();
        assert_eq!(
            crack_count_lines(&thermal),
            ["cracks: 2, all thermal", "tensile 1, shear 1"]
        );
        let mechanical: Vec<CrackRow> = all.iter().filter(|c| !c.is_thermal()).cloned().collect();
        assert_eq!(
            crack_count_lines(&mechanical),
            ["cracks: 5", "tensile 4, shear 1"]
        );
        assert_eq!(crack_count_lines(&[]), ["cracks: 0", "tensile 0, shear 0"]);
        // Only thermal cracks still draw.
        let dir = test_dir("plot_thermal_cracks");
        let p = dir.join("cracks_thermal.png");
        let specimen = [0.0, 0.0, 12.0e-3, 14.0e-3];
        crack_pattern_png(&p, &sample_frame(1.0, 10), &thermal, specimen, "Thermal").unwrap();
        check_png(&p, 20_000);
    }

    #[test]
    fn tick_text_is_compact() {
        assert_eq!(fmt_tick(0.0), "0");
        assert_eq!(fmt_tick(0.1 + 0.2), "0.3");
        assert_eq!(fmt_tick(150.0), "150");
        assert_eq!(fmt_tick(2.5e-6), "2.5e-6");
        assert_eq!(fmt_tick(1.0e9), "1e9");
        assert_eq!(fmt_tick(-0.0125), "-0.0125");
        assert_eq!(fmt_tick(12345.0), "12345");
    }

    #[test]
    fn axis_ranges_pad_and_survive_degenerate_data() {
        let r = axis_range([0.0, 10.0].into_iter(), false);
        assert_eq!((r.start, r.end), (-0.5, 10.5));
        let r = axis_range([5.0].into_iter(), false);
        assert!(r.start < 5.0 && r.end > 5.0);
        let r = axis_range(std::iter::empty(), true);
        assert_eq!((r.start, r.end), (1.0, 10.0));
        let r = axis_range([1e-3, 1e1].into_iter(), true);
        assert!(r.start > 0.0 && r.start < 1e-3 && r.end > 10.0);
        let r = axis_range([0.0].into_iter(), false);
        assert!(r.start < 0.0 && r.end > 0.0);
    }

    #[test]
    fn log_ticks_label_only_nice_values() {
        let f = tick_formatter(true, &(1e-9..4e-8));
        assert_eq!(f(&1e-9), "1e-9");
        assert_eq!(f(&2e-9), "2e-9");
        assert_eq!(f(&3e-9), "");
        assert_eq!(f(&5e-9), "5e-9");
        assert_eq!(f(&9e-9), "");
        let f = tick_formatter(true, &(1e-9..1e-3));
        assert_eq!(f(&2e-9), "");
        assert_eq!(f(&1e-6), "1e-6");
        assert_eq!(tick_formatter(false, &(0.0..1.0))(&0.25), "0.25");
    }

    #[test]
    fn legend_avoids_the_data() {
        // A rising line from lower left to upper right leaves the upper-left corner... and the
        // lower-right one; with an extra point in the upper left, lower right wins.
        let mut pts: Vec<(f64, f64)> = (0..=10).map(|k| (k as f64, k as f64)).collect();
        pts.push((0.5, 9.5));
        let pos = legend_corner(&pts, &(0.0..10.0), &(0.0..10.0), false, false);
        assert!(matches!(pos, SeriesLabelPosition::LowerRight));
    }
}
