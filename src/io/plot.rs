//! Figures as PNG and SVG, drawn with plotters and the DejaVu Sans font shipped in
//! `assets/fonts` (no system font libraries needed). Each file is rendered in memory and
//! written under a temporary name, then renamed, like every other output.

use crate::error::Error;
use crate::io::atomic::AtomicOutput;
use crate::model::bezier::CompositeCurve;
use crate::model::curves::CurveKind;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: Once = Once::new();

fn register() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // Only fails on a malformed font, which the shipped one is not.
        let _ = register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A line through the points.
    Line,
    /// Markers only (data, control points).
    Points,
    /// A line with markers at its vertices (a control polygon).
    LinePoints,
}

/// One data series of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry (empty: not in the legend).
    pub label: String,
    /// The (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Index into the palette.
    pub color: usize,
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
        },
        Series {
            label: "control points".into(),
            points: curve.points().iter().map(|p| (p[0], p[1])).collect(),
            mark: Mark::Points,
            color: 1,
        },
    ]
}

/// The x axis of a muscle curve's plot.
pub fn curve_x_label(kind: CurveKind) -> &'static str {
    match kind {
        CurveKind::ForceVelocity => "normalised velocity vh",
        CurveKind::ActiveForceLength | CurveKind::PassiveForceLength => "normalised length lh",
    }
}

/// One plot: axes with their labels and the series drawn on them.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Log scale on y (values must be > 0).
    pub log_y: bool,
}

/// Panels laid out on a grid, `cols` wide.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(150, 150, 150),
    RGBColor(220, 130, 0),
];

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() && (!panel.log_y || b > 0.0) {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    let pad = |(lo, hi): (f64, f64), log: bool| {
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        if log {
            return (lo / 2.0, hi * 2.0);
        }
        let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
        (lo - 0.05 * span, hi + 0.05 * span)
    };
    (pad(x, false), pad(y, panel.log_y))
}

/// A tick label: no trailing ".0"; exponent form for small magnitudes.
fn tick(v: f64) -> String {
    // A tick meant as zero can come out as 1e-18 of rounding.
    if v.abs() < 1e-12 {
        return "0".into();
    }
    if v.abs() < 1e-3 {
        return format!("{v:.1e}");
    }
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The corner of the panel with the fewest data points, for the legend.
fn emptiest_corner(
    panel: &Panel,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> SeriesLabelPosition {
    let count = |left: bool, top: bool| {
        let pts = panel.series.iter().flat_map(|s| s.points.iter());
        pts.filter(|&&(x, y)| {
            let fx = (x - x0) / (x1 - x0);
            let fy = if panel.log_y {
                (y.ln() - y0.ln()) / (y1.ln() - y0.ln())
            } else {
                (y - y0) / (y1 - y0)
            };
            (if left { fx < 0.4 } else { fx > 0.6 }) && (if top { fy > 0.6 } else { fy < 0.4 })
        })
        .count()
    };
    let corners = [
        (count(true, true), SeriesLabelPosition::UpperLeft),
        (count(false, true), SeriesLabelPosition::UpperRight),
        (count(true, false), SeriesLabelPosition::LowerLeft),
        (count(false, false), SeriesLabelPosition::LowerRight),
    ];
    corners
        .into_iter()
        .min_by_key(|c| c.0)
        .map(|c| c.1)
        .unwrap_or(SeriesLabelPosition::UpperLeft)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let rows = fig.panels.len().div_ceil(fig.cols);
    let areas = root.split_evenly((rows, fig.cols));
    for (panel, area) in fig.panels.iter().zip(areas) {
        let ((x0, x1), (y0, y1)) = bounds(panel);
        let corner = emptiest_corner(panel, ((x0, x1), (y0, y1)));
        let mut builder = ChartBuilder::on(&area);
        builder
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(66);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(panel.x_label.as_str())
                    .y_desc(panel.y_label.as_str())
                    .label_style(("sans-serif", 12))
                    .axis_desc_style(("sans-serif", 13))
                    .light_line_style(WHITE)
                    .x_label_formatter(&|v: &f64| tick(*v))
                    .y_label_formatter(&|v: &f64| {
                        if panel.log_y {
                            format!("{v:.0e}")
                        } else {
                            tick(*v)
                        }
                    })
                    .draw()
                    .map_err(|e| e.to_string())?;
                let mut labelled = false;
                for s in &panel.series {
                    let color = PALETTE[s.color % PALETTE.len()];
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect();
                    if matches!(s.mark, Mark::Line | Mark::LinePoints) {
                        let a = chart
                            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                            .map_err(|e| e.to_string())?;
                        if !s.label.is_empty() {
                            a.label(s.label.as_str()).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                            });
                            labelled = true;
                        }
                    }
                    if matches!(s.mark, Mark::Points | Mark::LinePoints) {
                        let a = chart
                            .draw_series(
                                pts.iter().map(|&p| Cross::new(p, 4, color.stroke_width(2))),
                            )
                            .map_err(|e| e.to_string())?;
                        if s.mark == Mark::Points && !s.label.is_empty() {
                            a.label(s.label.as_str()).legend(move |(x, y)| {
                                Cross::new((x + 8, y), 4, color.stroke_width(2))
                            });
                            labelled = true;
                        }
                    }
                }
                if labelled {
                    chart
                        .configure_series_labels()
                        .position(corner.clone())
                        .label_font(("sans-serif", 12))
                        .background_style(WHITE.mix(0.8))
                        .border_style(BLACK)
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
            }};
        }
        if panel.log_y {
            body!(builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| e.to_string())?);
        } else {
            body!(builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?);
        }
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// A figure's two files, `stem.png` and `stem.svg`, claimed before the work that fills them.
pub struct FigureOutput {
    png: AtomicOutput,
    svg: AtomicOutput,
}

/// Claims `stem.png` and `stem.svg` (see [`AtomicOutput::prepare`]).
pub fn claim(stem: &Path, force: bool) -> Result<FigureOutput, Error> {
    Ok(FigureOutput {
        png: AtomicOutput::prepare(&stem.with_extension("png"), force)?,
        svg: AtomicOutput::prepare(&stem.with_extension("svg"), force)?,
    })
}

/// Writes `stem.png` and `stem.svg`. Returns the two paths.
pub fn save(fig: &Figure, stem: &Path, force: bool) -> Result<Vec<PathBuf>, Error> {
    claim(stem, force)?.write(fig)
}

impl FigureOutput {
    /// Draws `fig` into both files and commits them. Returns the two paths.
    pub fn write(self, fig: &Figure) -> Result<Vec<PathBuf>, Error> {
        write_figure(fig, self.png, self.svg)
    }
}

fn write_figure(
    fig: &Figure,
    out_png: AtomicOutput,
    out_svg: AtomicOutput,
) -> Result<Vec<PathBuf>, Error> {
    register();
    let rows = fig.panels.len().div_ceil(fig.cols) as u32;
    let size = (fig.panel_size.0 * fig.cols as u32, fig.panel_size.1 * rows);
    let png = out_png.path().to_path_buf();
    let svg = out_svg.path().to_path_buf();
    let fail = |path: &Path, m: String| Error::output_write(path, "cannot draw the figure", m);

    let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut buf, size).into_drawing_area(),
        fig,
    )
    .map_err(|m| fail(&png, m))?;
    image::save_buffer_with_format(
        out_png.tmp_path(),
        &buf,
        size.0,
        size.1,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| fail(&png, e.to_string()))?;

    let mut text = String::new();
    draw(
        SVGBackend::with_string(&mut text, size).into_drawing_area(),
        fig,
    )
    .map_err(|m| fail(&svg, m))?;
    std::fs::write(out_svg.tmp_path(), text).map_err(|e| fail(&svg, e.to_string()))?;

    out_png.commit()?;
    out_svg.commit()?;
    Ok(vec![png, svg])
}
