//! Figures as PNG, SVG and PDF, drawn with plotters as SVG, with the DejaVu Sans and DejaVu
//! Sans Bold fonts shipped in `assets/fonts` (no system font libraries needed). The PDF
//! (svg2pdf) and the PNG (resvg) are both made from that SVG, so the three show the same
//! shaped text. Each file is rendered in memory and written under a temporary name, then
//! renamed, like every other output.
//!
//! A figure has a print size (its panels' size in points): the PNG is [`DPI`] dots per inch
//! at that size (stated in its pHYs chunk), anti-aliased; the SVG states the size in
//! points. Text is [`TICK_PT`] points or more at print size. Labels are Unicode (λ, ε̇₀, Fₘ/F₀, ẋ); an axis with an SI unit has
//! its ticks in the prefixed unit that keeps them between 1 and 1000 (mW, mm s⁻¹).

use crate::error::Error;
use crate::io::atomic::AtomicOutput;
use crate::model::bezier::CompositeCurve;
use crate::model::curves::CurveKind;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: Once = Once::new();

/// The shipped DejaVu Sans, for plotters and for the PDF.
const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The shipped DejaVu Sans Bold (the panel letters), for plotters and for the PDF.
const BOLD_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-Bold.ttf");

fn register() {
    FONT.call_once(|| {
        // Only fails on a malformed font, which the shipped ones are not.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
        let _ = register_font("sans-serif", FontStyle::Bold, BOLD_BYTES);
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Mark {
    /// A line through the points.
    #[default]
    Line,
    /// Markers only (data, control points): crosses.
    Points,
    /// A line with markers at its vertices (a control polygon).
    LinePoints,
    /// Filled circles (an event, e.g. stimulation on).
    Dots,
    /// Open circles (an event, e.g. stimulation off).
    Rings,
    /// A dashed line through the points (an unstable part of a branch).
    Dashed,
}

/// One data series of a panel.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend entry (empty: not in the legend).
    pub label: String,
    /// The (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Index into the palette.
    pub color: usize,
    /// Arrowheads along a line, evenly spaced by point index, pointing the way the points
    /// run (a loop's direction); 0 for none.
    pub arrows: usize,
    /// A text label beside each point (empty: none), e.g. the tolerance of a run.
    pub point_labels: Vec<String>,
}

/// A curve drawn as a line through `n` + 1 uniform samples of x in `range` (extensions
/// included where the range goes past its ends), and its control points marked: the two
/// series of the Fig 2-style plots (`curves`, `fit`).
pub fn curve_series(
    curve: &CompositeCurve,
    label: &str,
    range: (f64, f64),
    n: usize,
) -> [Series; 2] {
    let (lo, hi) = range;
    [
        Series {
            label: label.into(),
            points: (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .map(|x| (x, curve.value(x)))
                .collect(),
            mark: Mark::Line,
            color: 0,
            ..Default::default()
        },
        Series {
            label: "control points".into(),
            points: curve.points().iter().map(|p| (p[0], p[1])).collect(),
            mark: Mark::Points,
            color: 1,
            ..Default::default()
        },
    ]
}

/// The x axis of a muscle curve's plot (normalised, so without a unit).
pub fn curve_x_label(kind: CurveKind) -> &'static str {
    match kind {
        CurveKind::ForceVelocity => "velocity vₘ/(l₀ε̇₀)",
        CurveKind::ActiveForceLength | CurveKind::PassiveForceLength => "length lₘ/l₀",
    }
}

/// One plot: axes with their labels and the series drawn on them.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// The panel letter (A, B, ...; empty: none), in bold before the title, as journals
    /// print them.
    pub letter: String,
    /// Title above the plot, after the letter.
    pub title: String,
    /// x axis label, without its unit.
    pub x_label: String,
    /// y axis label, without its unit.
    pub y_label: String,
    /// The x axis' SI unit ("W", "m s⁻¹"; empty: dimensionless). Ticks are in the prefixed
    /// unit that keeps them between 1 and 1000 (mW, not 8.0e-5 W), named in the label.
    pub x_unit: String,
    /// The y axis' SI unit, as `x_unit`.
    pub y_unit: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Log scale on x (values must be > 0).
    pub log_x: bool,
    /// Log scale on y (values must be > 0).
    pub log_y: bool,
    /// Vertical marks at these x (in the x unit), each with a short label at the top (e.g.
    /// the start of each cycle and its number).
    pub v_marks: Vec<(f64, String)>,
    /// Room above the data for the legend, as a fraction of the data's y span (linear y
    /// only; 0: none). The legend goes in a corner where it covers no data, or, when every
    /// corner has some, above the data in room made for it.
    pub legend_room: f64,
}

/// Panels laid out on a grid, `cols` wide, at their print size.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
    /// Size of one panel at print size, in points (1/72 inch): the PNG has [`DPI`] at this
    /// size, the SVG states it (`width="...pt"`), and text is [`TICK_PT`] points or more.
    pub panel_size: (u32, u32),
}

/// The PNG's resolution at the figure's print size (stated in its pHYs chunk).
pub const DPI: f64 = 300.0;
/// Tick and legend text, in points at print size: the smallest text of a figure.
pub const TICK_PT: f64 = 8.0;
/// Axis labels and titles, in points.
pub const LABEL_PT: f64 = 9.0;
/// SVG user units per point (so that lines can be thinner than a point).
const SVG_UNITS_PER_PT: f64 = 4.0;

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(150, 150, 150),
    RGBColor(220, 130, 0),
];

/// The SI prefix that puts `m` (a largest magnitude) between 1 and 1000: (factor, prefix).
fn si_prefix(m: f64) -> (f64, &'static str) {
    const PREFIXES: [(i32, &str); 7] = [
        (-9, "n"),
        (-6, "µ"),
        (-3, "m"),
        (0, ""),
        (3, "k"),
        (6, "M"),
        (9, "G"),
    ];
    if !(m.is_finite() && m > 0.0) {
        return (1.0, "");
    }
    let e = ((m.log10() + 1e-9) / 3.0).floor() as i32 * 3;
    let e = e.clamp(-9, 9);
    let p = PREFIXES.iter().find(|p| p.0 == e).map_or("", |p| p.1);
    (10f64.powi(e), p)
}

/// "label (prefixed unit)", or the label alone when dimensionless.
fn axis_label(label: &str, prefix: &str, unit: &str) -> String {
    if unit.is_empty() {
        label.to_string()
    } else {
        format!("{label} ({prefix}{unit})")
    }
}

/// A panel with its data in the prefixed units: the panel, and its axis labels.
fn scaled(panel: &Panel) -> (Panel, String, String) {
    let (mut mx, mut my) = (0f64, 0f64);
    for s in &panel.series {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() {
                mx = mx.max(a.abs());
                my = my.max(b.abs());
            }
        }
    }
    let (fx, px) = if panel.x_unit.is_empty() || panel.log_x {
        (1.0, "")
    } else {
        si_prefix(mx)
    };
    let (fy, py) = if panel.y_unit.is_empty() || panel.log_y {
        (1.0, "")
    } else {
        si_prefix(my)
    };
    let mut p = panel.clone();
    for s in &mut p.series {
        for pt in &mut s.points {
            *pt = (pt.0 / fx, pt.1 / fy);
        }
    }
    for m in &mut p.v_marks {
        m.0 /= fx;
    }
    let xl = axis_label(&panel.x_label, px, &panel.x_unit);
    let yl = axis_label(&panel.y_label, py, &panel.y_unit);
    (p, xl, yl)
}

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(a, b) in &s.points {
            if a.is_finite()
                && b.is_finite()
                && (!panel.log_y || b > 0.0)
                && (!panel.log_x || a > 0.0)
            {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    let pad = |(lo, hi): (f64, f64), log: bool| {
        if !lo.is_finite() {
            return (if log { 0.1 } else { 0.0 }, 1.0);
        }
        if log {
            return (lo / 2.0, hi * 2.0);
        }
        let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
        (lo - 0.05 * span, hi + 0.05 * span)
    };
    let (x, mut y) = (pad(x, panel.log_x), pad(y, panel.log_y));
    if !panel.v_marks.is_empty() && !panel.log_y {
        // Headroom for the marks' labels above the data.
        y.1 += 0.12 * (y.1 - y.0);
    }
    if panel.legend_room > 0.0 && !panel.log_y {
        y.1 += panel.legend_room * (y.1 - y.0);
    }
    (x, y)
}

/// A tick label: no trailing ".0"; exponent form for small magnitudes (dimensionless axes);
/// a real minus sign.
fn tick(v: f64) -> String {
    // A tick meant as zero can come out as 1e-18 of rounding.
    if v.abs() < 1e-12 {
        return "0".into();
    }
    let s = if v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else {
        let s = format!("{:.6}", v);
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    if s == "-0" {
        "0".into()
    } else {
        s.replace('-', "−")
    }
}

/// A log axis' tick label: 10ⁿ with a superscript exponent at the decades; 2 and 5 times a
/// decade as plain numbers where `minor_labels` and they are short (0.02 ... 50000); else
/// nothing (an unlabelled minor tick).
fn log_tick(v: f64, minor_labels: bool) -> String {
    let e = v.log10().round();
    if (v.log10() - e).abs() > 1e-6 {
        let m = v / 10f64.powf(v.log10().floor());
        let short = (0.01..1e5).contains(&v);
        if minor_labels && short && ((m - 2.0).abs() < 1e-6 || (m - 5.0).abs() < 1e-6) {
            return tick(v);
        }
        return String::new();
    }
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let e = e as i64;
    let mut out = String::from("10");
    if e < 0 {
        out.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        out.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
}

/// A log axis with at least this many points per decade at print size (a few decades) has
/// minor ticks at 2 ... 9 times each decade.
const MINOR_TICKS_PT_PER_DECADE: f64 = 25.0;

/// An axis' ticks over `lo..hi`: `n` or so for a linear one (plotters' choice); for a log
/// one its decades (every k-th where they are crowded) and, where a decade has room
/// ([`MINOR_TICKS_PT_PER_DECADE`]), minor ticks at 2 ... 9 times it, those at 2 and 5
/// labelled when labels `min_gap_pt` apart fit. Returns the ticks and whether 2 and 5 are
/// labelled.
fn axis_ticks(
    (lo, hi): (f64, f64),
    log: bool,
    n: usize,
    len_pt: f64,
    min_gap_pt: f64,
) -> (Vec<f64>, bool) {
    if !log {
        return (RangedCoordf64::from(lo..hi).key_points(n), false);
    }
    let decades = (hi / lo).log10().max(1e-9);
    let per_decade = len_pt / decades;
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let minor = per_decade >= MINOR_TICKS_PT_PER_DECADE;
    // 5 to 10 is 0.3 of a decade: the closest two labelled ticks.
    let minor_labels = minor && 0.3 * per_decade >= min_gap_pt;
    let step = (min_gap_pt / per_decade).ceil().max(1.0) as i32;
    let mut out = Vec::new();
    for d in d0..=d1 {
        let base = 10f64.powi(d);
        if d.rem_euclid(step) == 0 && inside(base) {
            out.push(base);
        }
        if minor {
            out.extend((2..=9).map(|m| f64::from(m) * base).filter(|&v| inside(v)));
        }
    }
    (out, minor_labels)
}

/// A tick's label on a linear or log axis.
fn tick_label(v: f64, log: bool, minor_labels: bool) -> String {
    if log {
        log_tick(v, minor_labels)
    } else {
        tick(v)
    }
}

/// `v`'s place along `lo..hi`, 0 to 1.
fn frac(v: f64, (lo, hi): (f64, f64), log: bool) -> f64 {
    if log {
        (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
    } else {
        (v - lo) / (hi - lo)
    }
}

/// Where in the plotting area (`pw` x `ph` backend units, y down) a panel's data are: every
/// marker, and every line sampled at least every `step` units, so that a box can be tested
/// for covering any of it.
fn data_pixels(
    panel: &Panel,
    (xr, yr): ((f64, f64), (f64, f64)),
    (pw, ph): (f64, f64),
    step: f64,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for s in &panel.series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .filter(|p| (!panel.log_x || p.0 > 0.0) && (!panel.log_y || p.1 > 0.0))
            .map(|p| {
                (
                    frac(p.0, xr, panel.log_x) * pw,
                    (1.0 - frac(p.1, yr, panel.log_y)) * ph,
                )
            })
            .collect();
        out.extend(pts.iter().copied());
        if matches!(s.mark, Mark::Line | Mark::LinePoints | Mark::Dashed) {
            for w in pts.windows(2) {
                let (a, b) = (w[0], w[1]);
                let n = ((b.0 - a.0).hypot(b.1 - a.1) / step).ceil().min(1e4) as usize;
                for i in 1..n {
                    let t = i as f64 / n as f64;
                    out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
        }
    }
    out
}

/// The top-left corners of a `w` x `h` legend box in the four corners of a `pw` x `ph`
/// plotting area, `inset` from its edges (`top` from its top): upper left, upper right,
/// lower left, lower right.
fn legend_corners(
    (pw, ph): (f64, f64),
    (w, h): (f64, f64),
    inset: f64,
    top: f64,
) -> [(f64, f64); 4] {
    [
        (inset, top),
        (pw - inset - w, top),
        (inset, ph - inset - h),
        (pw - inset - w, ph - inset - h),
    ]
}

/// How many of `data` a `w` x `h` box at `at` covers, each point `pad` around.
fn covered(data: &[(f64, f64)], at: (f64, f64), (w, h): (f64, f64), pad: f64) -> usize {
    data.iter()
        .filter(|p| {
            p.0 >= at.0 - pad && p.0 <= at.0 + w + pad && p.1 >= at.1 - pad && p.1 <= at.1 + h + pad
        })
        .count()
}

/// Of `corners`, the first that covers the fewest of `data`, and how many it covers.
fn emptiest(
    data: &[(f64, f64)],
    corners: &[(f64, f64)],
    wh: (f64, f64),
    pad: f64,
) -> ((f64, f64), usize) {
    corners
        .iter()
        .map(|&at| (at, covered(data, at, wh, pad)))
        .min_by_key(|c| c.1)
        .unwrap_or(((0.0, 0.0), 0))
}

/// An axis (linear or log) with its ticks chosen here ([`axis_ticks`]): they are its mesh
/// lines and labelled ticks, and it has no light lines.
struct Ticked<R> {
    inner: R,
    ticks: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(v, limit)
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

/// Sizes in backend units: `k` units per point.
#[derive(Clone, Copy)]
struct Scale(f64);

impl Scale {
    /// `pt` points in backend units (at least 1).
    fn px(self, pt: f64) -> u32 {
        (pt * self.0).round().max(1.0) as u32
    }
    /// A font of `pt` points: plotters' size is the font's ascent-to-descent height, about
    /// 1.24 em in its SVG backend, so an em of `pt` points or a little more.
    fn font(self, pt: f64) -> f64 {
        // Rounded up: plotters truncates the size to whole units.
        (pt * self.0 * 1.24).ceil()
    }
}

/// Draws the panel's heading (its letter in bold, then its title, centred together) at the
/// top of `area` and returns the area below it.
fn heading<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
    k: Scale,
) -> Result<DrawingArea<DB, plotters::coord::Shift>, String> {
    let regular = TextStyle::from(("sans-serif", k.font(LABEL_PT)).into_font());
    let bold = TextStyle::from(("sans-serif", k.font(LABEL_PT), FontStyle::Bold).into_font());
    let size = |t: &str, st: &TextStyle| -> Result<(u32, u32), String> {
        if t.is_empty() {
            return Ok((0, 0));
        }
        area.estimate_text_size(t, st).map_err(|e| e.to_string())
    };
    let (_, text_h) = size("Ag", &regular)?;
    let pad = k.px(2.0);
    let (wl, _) = size(&panel.letter, &bold)?;
    let (wt, _) = size(&panel.title, &regular)?;
    let gap = if wl > 0 && wt > 0 {
        k.px(LABEL_PT * 0.6)
    } else {
        0
    };
    let (aw, _) = area.dim_in_pixel();
    let x = (i64::from(aw) - i64::from(wl + gap + wt)).max(0) / 2;
    let (x, y) = (x as i32, pad as i32);
    let top_left = Pos::new(HPos::Left, VPos::Top);
    if wl > 0 {
        area.draw_text(&panel.letter, &bold.pos(top_left), (x, y))
            .map_err(|e| e.to_string())?;
    }
    if wt > 0 {
        area.draw_text(
            &panel.title,
            &regular.pos(top_left),
            (x + (wl + gap) as i32, y),
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(area.split_vertically(2 * pad + text_h).1)
}

/// The widest and the tallest of `labels` in `style`, in backend units.
fn text_extent<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    labels: &[String],
    style: &TextStyle,
) -> Result<(u32, u32), String> {
    let mut out = (0, 0);
    for l in labels.iter().filter(|l| !l.is_empty()) {
        let (w, h) = area
            .estimate_text_size(l, style)
            .map_err(|e| e.to_string())?;
        out = (out.0.max(w), out.1.max(h));
    }
    Ok(out)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
    k: Scale,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let rows = fig.panels.len().div_ceil(fig.cols);
    let areas = root.split_evenly((rows, fig.cols));
    let tick_font = ("sans-serif", k.font(TICK_PT));
    let label_font = ("sans-serif", k.font(LABEL_PT));
    let tick_style = TextStyle::from(tick_font.into_font());
    let label_style = TextStyle::from(label_font.into_font());
    let line = k.px(1.0);
    // Tick marks, outward; plotters puts the labels twice that from the axis.
    let tick_len = k.px(2.0);
    let margin = k.px(4.0);
    for (panel, area) in fig.panels.iter().zip(areas) {
        let (panel, x_desc, y_desc) = scaled(panel);
        let panel = &panel;
        let body_area = heading(&area, panel, k)?;
        let ((x0, x1), (y0, mut y1)) = bounds(panel);
        let (aw, ah) = body_area.dim_in_pixel();
        let (aw, ah) = (f64::from(aw), f64::from(ah));
        let n_x = (fig.panel_size.0 / 40).clamp(3, 10) as usize;
        let n_y = (fig.panel_size.1 / 22).clamp(3, 10) as usize;
        let to_pt = |u: f64| u / k.0;
        // The layout from the labels' sizes: the x axis' label area holds its tick labels
        // and its description; the y axis' the widest tick label and the (rotated)
        // description; the right margin the half of the last x tick label past the axis'
        // end. So no label is clipped or runs into the next panel.
        let (_, desc_h) = text_extent(&body_area, &[x_desc.clone(), y_desc.clone()], &label_style)?;
        let (xt, x_minor_labels) =
            axis_ticks((x0, x1), panel.log_x, n_x, to_pt(aw) * 0.75, TICK_PT * 2.8);
        let x_labels: Vec<String> = xt
            .iter()
            .map(|&v| tick_label(v, panel.log_x, x_minor_labels))
            .collect();
        let (_, x_label_h) = text_extent(&body_area, &x_labels, &tick_style)?;
        let x_area = 2 * tick_len + x_label_h + k.px(3.0) + desc_h + k.px(1.0);
        let plot_h = (ah - f64::from(x_area + 2 * margin)).max(1.0);
        let y_ticks = |y1: f64| {
            let (yt, minor_labels) =
                axis_ticks((y0, y1), panel.log_y, n_y, to_pt(plot_h), TICK_PT * 1.5);
            let labels: Vec<String> = yt
                .iter()
                .map(|&v| tick_label(v, panel.log_y, minor_labels))
                .collect();
            (yt, minor_labels, labels)
        };
        let (_, _, y_labels) = y_ticks(y1);
        let y_area_for = |labels: &[String]| -> Result<u32, String> {
            let (w, _) = text_extent(&body_area, labels, &tick_style)?;
            Ok(desc_h + k.px(3.0) + w + 2 * tick_len + k.px(1.0))
        };
        let y_area = y_area_for(&y_labels)?;
        let right_for = |y_area: u32| -> Result<u32, String> {
            let pw = aw - f64::from(y_area + 2 * margin);
            let mut over = 0f64;
            for (v, l) in xt.iter().zip(&x_labels) {
                if l.is_empty() {
                    continue;
                }
                let (w, _) = body_area
                    .estimate_text_size(l, &tick_style)
                    .map_err(|e| e.to_string())?;
                let past = frac(*v, (x0, x1), panel.log_x) * pw + f64::from(w) / 2.0 - pw;
                over = over.max(past);
            }
            Ok(margin.max((over + f64::from(k.px(1.5))).ceil() as u32))
        };
        let right = right_for(y_area)?;

        // The legend: its size as plotters lays it out (lines 1.25 font heights apart, the
        // mark's area before the text, a margin all round).
        let legend_labels: Vec<String> = panel
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| s.label.clone())
            .collect();
        let legend_mark = k.px(14.0);
        let legend_margin = k.px(3.0);
        let mut legend_at = None;
        if !legend_labels.is_empty() {
            let (tw, _) = text_extent(&body_area, &legend_labels, &tick_style)?;
            let line_h = tick_style.font.get_size() * 1.25;
            let box_wh = (
                f64::from(tw + legend_mark + 2 * legend_margin),
                legend_labels.len() as f64 * line_h + f64::from(2 * legend_margin),
            );
            let inset = f64::from(k.px(3.0));
            // Below the cycle numbers at the top, if any.
            let top = inset
                + if panel.v_marks.is_empty() {
                    0.0
                } else {
                    f64::from(x_label_h) * 1.1
                };
            let pad = f64::from(k.px(2.5));
            let pw = aw - f64::from(y_area + margin + right);
            let data = data_pixels(
                panel,
                ((x0, x1), (y0, y1)),
                (pw, plot_h),
                f64::from(k.px(1.0)),
            );
            let corners = legend_corners((pw, plot_h), box_wh, inset, top);
            let (mut at, covering) = emptiest(&data, &corners, box_wh, pad);
            let need = top + box_wh.1 + pad;
            if covering > 0 && need < 0.6 * plot_h {
                // Every corner has data: room above them, and the emptier upper corner.
                let ymax = panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter())
                    .filter(|p| p.0.is_finite() && p.1.is_finite() && (!panel.log_y || p.1 > 0.0))
                    .map(|p| p.1)
                    .fold(f64::NEG_INFINITY, f64::max);
                if ymax.is_finite() {
                    // The data's top `need` below the plot's top, and a marker's size more.
                    let q = (need + pad) / plot_h;
                    y1 = if panel.log_y {
                        ((ymax.ln() - q * y0.ln()) / (1.0 - q)).exp().max(y1)
                    } else {
                        ((ymax - q * y0) / (1.0 - q)).max(y1)
                    };
                    let data = data_pixels(
                        panel,
                        ((x0, x1), (y0, y1)),
                        (pw, plot_h),
                        f64::from(k.px(1.0)),
                    );
                    let corners = legend_corners((pw, plot_h), box_wh, inset, top);
                    at = emptiest(&data, &corners[..2], box_wh, pad).0;
                }
            }
            legend_at = Some(at);
        }
        let (yt, y_minor_labels, y_labels) = y_ticks(y1);
        let y_area = y_area_for(&y_labels)?.max(y_area);
        let right = right_for(y_area)?.max(right);

        let mut builder = ChartBuilder::on(&body_area);
        builder
            .margin(margin)
            .margin_right(right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(x_desc.as_str())
                    .y_desc(y_desc.as_str())
                    .label_style(tick_font)
                    .axis_desc_style(label_font)
                    .set_all_tick_mark_size(tick_len)
                    .axis_style(BLACK.stroke_width(k.px(0.5)))
                    .bold_line_style(RGBColor(235, 235, 235).stroke_width(k.px(0.4)))
                    .light_line_style(WHITE)
                    .x_label_formatter(&|v: &f64| tick_label(*v, panel.log_x, x_minor_labels))
                    .y_label_formatter(&|v: &f64| tick_label(*v, panel.log_y, y_minor_labels))
                    .draw()
                    .map_err(|e| e.to_string())?;
                // Vertical marks (cycle starts), with their labels just inside the top.
                for (x, text) in &panel.v_marks {
                    let gray = RGBColor(160, 160, 160);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(*x, y0), (*x, y1)],
                            gray.stroke_width(k.px(0.4)),
                        )))
                        .map_err(|e| e.to_string())?;
                    chart
                        .draw_series(std::iter::once(Text::new(
                            text.clone(),
                            (*x, y1),
                            ("sans-serif", k.font(TICK_PT)).into_font().color(&gray),
                        )))
                        .map_err(|e| e.to_string())?;
                }
                let (xr, yr) = chart.plotting_area().get_pixel_range();
                let (pw, ph) = (f64::from(xr.end - xr.start), f64::from(yr.end - yr.start));
                let mut labelled = false;
                for s in &panel.series {
                    let color = PALETTE[s.color % PALETTE.len()];
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect();
                    let style = color.stroke_width(line);
                    let legend_ok = !s.label.is_empty();
                    match s.mark {
                        Mark::Line | Mark::LinePoints => {
                            let a = chart
                                .draw_series(LineSeries::new(pts.clone(), style))
                                .map_err(|e| e.to_string())?;
                            if legend_ok {
                                let w = k.px(12.0) as i32;
                                a.label(s.label.as_str()).legend(move |(x, y)| {
                                    PathElement::new(vec![(x, y), (x + w, y)], style)
                                });
                                labelled = true;
                            }
                        }
                        Mark::Dashed => {
                            let (dash, gap) = (k.px(3.0) as i32, k.px(2.0) as i32);
                            let a = chart
                                .draw_series(DashedLineSeries::new(pts.clone(), dash, gap, style))
                                .map_err(|e| e.to_string())?;
                            if legend_ok {
                                let w = k.px(12.0) as i32;
                                a.label(s.label.as_str()).legend(move |(x, y)| {
                                    plotters::element::DashedPathElement::new(
                                        vec![(x, y), (x + w, y)],
                                        dash,
                                        gap,
                                        style,
                                    )
                                });
                                labelled = true;
                            }
                        }
                        _ => {}
                    }
                    let r = k.px(2.0);
                    match s.mark {
                        Mark::Points | Mark::LinePoints => {
                            let a = chart
                                .draw_series(pts.iter().map(|&p| Cross::new(p, r, style)))
                                .map_err(|e| e.to_string())?;
                            if s.mark == Mark::Points && legend_ok {
                                let w = k.px(6.0) as i32;
                                a.label(s.label.as_str())
                                    .legend(move |(x, y)| Cross::new((x + w, y), r, style));
                                labelled = true;
                            }
                        }
                        Mark::Dots | Mark::Rings => {
                            let fill = s.mark == Mark::Dots;
                            let st = if fill { color.filled() } else { style };
                            let a = chart
                                .draw_series(pts.iter().map(|&p| Circle::new(p, r, st)))
                                .map_err(|e| e.to_string())?;
                            if legend_ok {
                                let w = k.px(6.0) as i32;
                                a.label(s.label.as_str())
                                    .legend(move |(x, y)| Circle::new((x + w, y), r, st));
                                labelled = true;
                            }
                        }
                        _ => {}
                    }
                    // Arrowheads along the line (linear axes), pointing the way it runs.
                    if s.arrows > 0 && pts.len() > 2 && !panel.log_x && !panel.log_y {
                        let to_px = |p: (f64, f64)| {
                            ((p.0 - x0) / (x1 - x0) * pw, (p.1 - y0) / (y1 - y0) * ph)
                        };
                        let to_data =
                            |q: (f64, f64)| (x0 + q.0 / pw * (x1 - x0), y0 + q.1 / ph * (y1 - y0));
                        let len = k.0 * 4.5;
                        let n = pts.len() - 1;
                        for j in 0..s.arrows {
                            let i = (n * (2 * j + 1)) / (2 * s.arrows);
                            let (a, b) = (to_px(pts[i]), to_px(pts[(i + 1).min(n)]));
                            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                            let d = dx.hypot(dy);
                            if d <= 0.0 {
                                continue;
                            }
                            let (ux, uy) = (dx / d, dy / d);
                            let tip = (a.0 + ux * len * 0.5, a.1 + uy * len * 0.5);
                            let base = (tip.0 - ux * len, tip.1 - uy * len);
                            let (nx, ny) = (-uy * len * 0.4, ux * len * 0.4);
                            let tri = vec![
                                to_data(tip),
                                to_data((base.0 + nx, base.1 + ny)),
                                to_data((base.0 - nx, base.1 - ny)),
                            ];
                            chart
                                .draw_series(std::iter::once(Polygon::new(tri, color.filled())))
                                .map_err(|e| e.to_string())?;
                        }
                    }
                    for (p, text) in pts.iter().zip(&s.point_labels) {
                        if text.is_empty() {
                            continue;
                        }
                        let off = k.px(2.5) as i32;
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at(*p)
                                    + Text::new(
                                        text.clone(),
                                        (off, -off - k.px(TICK_PT) as i32),
                                        ("sans-serif", k.font(TICK_PT)).into_font().color(&color),
                                    ),
                            ))
                            .map_err(|e| e.to_string())?;
                    }
                }
                if let (true, Some(legend_at)) = (labelled, legend_at) {
                    chart
                        .configure_series_labels()
                        .position(SeriesLabelPosition::Coordinate(
                            legend_at.0.round() as i32,
                            legend_at.1.round() as i32,
                        ))
                        .label_font(tick_font)
                        .legend_area_size(legend_mark)
                        .margin(legend_margin)
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK.stroke_width(k.px(0.4)))
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
            }};
        }
        // The ticks chosen above, on both kinds of axis.
        let lin = |r: (f64, f64), t: &[f64]| Ticked {
            inner: RangedCoordf64::from(r.0..r.1),
            ticks: t.to_vec(),
        };
        let log = |r: (f64, f64), t: &[f64]| Ticked {
            inner: LogCoord::from((r.0..r.1).log_scale()),
            ticks: t.to_vec(),
        };
        let (xr, yr) = ((x0, x1), (y0, y1));
        match (panel.log_x, panel.log_y) {
            (false, false) => body!(builder
                .build_cartesian_2d(lin(xr, &xt), lin(yr, &yt))
                .map_err(|e| e.to_string())?),
            (false, true) => body!(builder
                .build_cartesian_2d(lin(xr, &xt), log(yr, &yt))
                .map_err(|e| e.to_string())?),
            (true, false) => body!(builder
                .build_cartesian_2d(log(xr, &xt), lin(yr, &yt))
                .map_err(|e| e.to_string())?),
            (true, true) => body!(builder
                .build_cartesian_2d(log(xr, &xt), log(yr, &yt))
                .map_err(|e| e.to_string())?),
        }
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// A figure's three files, `stem.png`, `stem.svg` and `stem.pdf`, claimed before the work
/// that fills them.
pub struct FigureOutput {
    png: AtomicOutput,
    svg: AtomicOutput,
    pdf: AtomicOutput,
}

/// Claims `stem.png`, `stem.svg` and `stem.pdf` (see [`AtomicOutput::prepare`]).
pub fn claim(stem: &Path, force: bool) -> Result<FigureOutput, Error> {
    Ok(FigureOutput {
        png: AtomicOutput::prepare(&stem.with_extension("png"), force)?,
        svg: AtomicOutput::prepare(&stem.with_extension("svg"), force)?,
        pdf: AtomicOutput::prepare(&stem.with_extension("pdf"), force)?,
    })
}

/// Writes `stem.png`, `stem.svg` and `stem.pdf`. Returns the three paths.
pub fn save(fig: &Figure, stem: &Path, force: bool) -> Result<Vec<PathBuf>, Error> {
    claim(stem, force)?.write(fig)
}

impl FigureOutput {
    /// Draws `fig` into the three files and commits them. Returns the three paths.
    pub fn write(self, fig: &Figure) -> Result<Vec<PathBuf>, Error> {
        write_figure(fig, self.png, self.svg, self.pdf)
    }
}

/// The SVG `text` (its size in points) parsed once, with DejaVu Sans for every text (the
/// SVG's "sans-serif") and DejaVu Sans Bold for the bold ones (the panel letters): the PDF
/// and the PNG are both made from it, so they show the same shaped text.
fn svg_tree(text: &str) -> Result<usvg::Tree, String> {
    let mut opt = usvg::Options {
        font_family: "DejaVu Sans".into(),
        ..Default::default()
    };
    let db = opt.fontdb_mut();
    db.load_font_data(FONT_BYTES.to_vec());
    db.load_font_data(BOLD_BYTES.to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    usvg::Tree::from_str(text, &opt).map_err(|e| e.to_string())
}

/// `tree` as a one-page PDF of its size in points, the fonts embedded.
fn tree_to_pdf(tree: &usvg::Tree) -> Result<Vec<u8>, String> {
    // usvg reads a size in points as CSS pixels (96 per inch): 96 dpi gives the page in points.
    svg2pdf::to_pdf(
        tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions { dpi: 96.0 },
    )
    .map_err(|e| e.to_string())
}

/// `tree` rasterised (anti-aliased, by resvg) at `dpi` on a white ground, as RGB.
fn tree_to_rgb(tree: &usvg::Tree, dpi: f64) -> Result<image::RgbImage, String> {
    // The tree's size is in CSS pixels, 96 per inch.
    let scale = (dpi / 96.0) as f32;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).round() as u32,
        (size.height() * scale).round() as u32,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| format!("cannot make a {w} x {h} bitmap"))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    // Opaque on white, so the premultiplied channels are the colours.
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| "bitmap of the wrong size".to_string())
}

fn write_figure(
    fig: &Figure,
    out_png: AtomicOutput,
    out_svg: AtomicOutput,
    out_pdf: AtomicOutput,
) -> Result<Vec<PathBuf>, Error> {
    register();
    let rows = fig.panels.len().div_ceil(fig.cols) as u32;
    // The print size in points.
    let pt = (
        f64::from(fig.panel_size.0 * fig.cols as u32),
        f64::from(fig.panel_size.1 * rows),
    );
    let png = out_png.path().to_path_buf();
    let svg = out_svg.path().to_path_buf();
    let pdf = out_pdf.path().to_path_buf();
    let fail = |path: &Path, m: String| Error::output_write(path, "cannot draw the figure", m);

    // SVG: SVG_UNITS_PER_PT user units per point, its size stated in points.
    let units = (
        (pt.0 * SVG_UNITS_PER_PT).round() as u32,
        (pt.1 * SVG_UNITS_PER_PT).round() as u32,
    );
    let mut text = String::new();
    draw(
        SVGBackend::with_string(&mut text, units).into_drawing_area(),
        fig,
        Scale(SVG_UNITS_PER_PT),
    )
    .map_err(|m| fail(&svg, m))?;
    let text = text.replacen(
        &format!("<svg width=\"{}\" height=\"{}\"", units.0, units.1),
        &format!("<svg width=\"{}pt\" height=\"{}pt\"", pt.0, pt.1),
        1,
    );
    // PDF (vector throughout) and PNG (DPI at print size), both from the SVG.
    let tree = svg_tree(&text).map_err(|m| fail(&svg, m))?;
    let bytes = tree_to_pdf(&tree).map_err(|m| fail(&pdf, m))?;
    let image = tree_to_rgb(&tree, DPI).map_err(|m| fail(&png, m))?;
    write_png(out_png.tmp_path(), &image, DPI).map_err(|e| fail(&png, e))?;
    std::fs::write(out_svg.tmp_path(), text).map_err(|e| fail(&svg, e.to_string()))?;
    std::fs::write(out_pdf.tmp_path(), bytes).map_err(|e| fail(&pdf, e.to_string()))?;

    out_png.commit()?;
    out_svg.commit()?;
    out_pdf.commit()?;
    Ok(vec![png, svg, pdf])
}

/// `image` as an RGB PNG at `path` with its resolution `dpi` in the pHYs chunk.
fn write_png(path: &Path, image: &image::RgbImage, dpi: f64) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), image.width(), image.height());
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let per_metre = (dpi / 0.0254).round() as u32;
    enc.set_pixel_dims(Some(png::PixelDimensions {
        xppu: per_metre,
        yppu: per_metre,
        unit: png::Unit::Meter,
    }));
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(image.as_raw())
        .map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())
}
