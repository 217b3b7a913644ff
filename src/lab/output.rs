//! The outputs of `workloop analyze`: an HDF5 file (netCDF-4 compatible, like every workloop
//! file) and a figure of the loops.
//!
//! HDF5 layout (`(n)` is a dimension of length n; every variable has CF `units` and
//! `long_name`, and its group's dimension scale attached on axis 0):
//!
//! ```text
//! /                     attributes (str): Conventions "CF-1.11", title, software,
//!                         source (the file analysed), format (csv or ddf),
//!                         cycles_by (length or stim), sign_convention,
//!                         protocol (a DDF's protocol section, verbatim; "" for CSV),
//!                         input_units (the file's units: "time=s length=mm force=mN")
//!                       attribute l0 (f64, m) when --l0 was given
//! /series               the recording, in SI units:
//!                         t(t)          f64  s (dimension scale)
//!                         length(t)     f64  m
//!                         force(t)      f64  N
//!                         stim(t)       f64  1 (only with a stimulus column)
//!                         cycle(t)      i64  cycle of the sample (-1 outside every cycle;
//!                                            a boundary sample belongs to the later cycle)
//! /cycles               one entry per cycle:
//!                         cycle(cycle)             i64  index from 0 (dimension scale)
//!                         start, end, duration     f64  s
//!                         work                     f64  J (done by the muscle, -∮ F dl)
//!                         net_power                f64  W
//!                         strain                   f64  1 (NaN when not defined)
//!                         length_amplitude         f64  m
//!                         mean_length              f64  m
//!                         peak_force               f64  N
//!                         stim_onset               f64  s (NaN when none)
//!                         first_sample, last_sample i64 1 (indices into /series)
//! ```

use super::analysis::Analysis;
use super::read::Recording;
use crate::error::Error;
use crate::io::h5::{create_file, dimension, group, num_attr, str_attr, variable, H5Result, TIME};
use crate::io::plot::{Figure, Mark, Panel, Series};
use std::path::Path;

/// The sign convention, as stored in the file.
pub const SIGN_CONVENTION: &str = "work done by the muscle, W = -closed integral of F dl: positive for a counter-clockwise loop of force against length";

/// The file's units for each quantity, "time=s length=mm force=mN".
pub fn input_units(rec: &Recording) -> String {
    format!(
        "time={} length={} force={}",
        if rec.format == super::read::Format::Ddf {
            "s"
        } else {
            rec.columns.time.unit.as_str()
        },
        rec.columns.length.unit,
        rec.columns.force.unit
    )
}

/// Writes the recording and its cycles into the HDF5 file `path` (created or truncated).
pub fn write_h5(path: &Path, rec: &Recording, analysis: &Analysis) -> Result<(), Error> {
    create_file(path, |file| write_all(file, rec, analysis))
}

fn write_all(file: &hdf5::File, rec: &Recording, a: &Analysis) -> H5Result<()> {
    str_attr(file, "Conventions", "CF-1.11")?;
    str_attr(file, "title", "measured work loops (workloop analyze)")?;
    str_attr(
        file,
        "software",
        &format!("workloop {}", env!("CARGO_PKG_VERSION")),
    )?;
    str_attr(file, "source", &rec.path.display().to_string())?;
    str_attr(file, "format", rec.format.name())?;
    str_attr(file, "cycles_by", a.cycles_by.name())?;
    str_attr(file, "sign_convention", SIGN_CONVENTION)?;
    str_attr(file, "protocol", &rec.protocol)?;
    str_attr(file, "input_units", &input_units(rec))?;
    if let Some(l0) = a.l0 {
        num_attr(file, "l0", l0)?;
    }

    let s = group(file, "series")?;
    let time = dimension(&s, TIME, &rec.t, "s", "time")?;
    variable(&s, &time, "length", &rec.length, "m", length_name(rec))?;
    variable(&s, &time, "force", &rec.force, "N", "force")?;
    if let Some(stim) = &rec.stim {
        variable(&s, &time, "stim", stim, "1", "stimulus (on above 0.5)")?;
    }
    let mut cycle_of = vec![-1i64; rec.t.len()];
    for c in &a.cycles {
        for v in &mut cycle_of[c.first_sample..=c.last_sample] {
            *v = c.index as i64;
        }
    }
    variable(
        &s,
        &time,
        "cycle",
        &cycle_of,
        "1",
        "cycle of the sample (-1: outside every cycle)",
    )?;

    let g = group(file, "cycles")?;
    let cs = &a.cycles;
    let idx: Vec<i64> = cs.iter().map(|c| c.index as i64).collect();
    let cycle = dimension(&g, "cycle", &idx, "1", "cycle index (from 0)")?;
    let col = |f: &dyn Fn(&super::analysis::CycleStats) -> f64| -> Vec<f64> {
        cs.iter().map(f).collect()
    };
    let rows: [(&str, Vec<f64>, &str, &str); 10] = [
        (
            "start",
            col(&|c| c.start),
            "s",
            "time of the cycle's first sample",
        ),
        (
            "end",
            col(&|c| c.end),
            "s",
            "time of the cycle's last sample",
        ),
        ("duration", col(&|c| c.duration), "s", "cycle duration"),
        (
            "work",
            col(&|c| c.work),
            "J",
            "work done by the muscle over the cycle (-closed integral of F dl)",
        ),
        (
            "net_power",
            col(&|c| c.net_power),
            "W",
            "net power (work / duration)",
        ),
        (
            "strain",
            col(&|c| c.strain.unwrap_or(f64::NAN)),
            "1",
            "strain amplitude (half the length range over L0 or the mean length)",
        ),
        (
            "length_amplitude",
            col(&|c| c.length_amplitude),
            "m",
            "half the length range",
        ),
        (
            "mean_length",
            col(&|c| c.mean_length),
            "m",
            "time-averaged length over the cycle",
        ),
        ("peak_force", col(&|c| c.peak_force), "N", "largest force"),
        (
            "stim_onset",
            col(&|c| c.stim_onset.unwrap_or(f64::NAN)),
            "s",
            "first stimulus onset in the cycle (NaN: none)",
        ),
    ];
    for (name, data, units, long_name) in &rows {
        variable(&g, &cycle, name, data, units, long_name)?;
    }
    let first: Vec<i64> = cs.iter().map(|c| c.first_sample as i64).collect();
    let last: Vec<i64> = cs.iter().map(|c| c.last_sample as i64).collect();
    variable(
        &g,
        &cycle,
        "first_sample",
        &first,
        "1",
        "index of the cycle's first sample in /series",
    )?;
    variable(
        &g,
        &cycle,
        "last_sample",
        &last,
        "1",
        "index of the cycle's last sample in /series (the next cycle's first)",
    )?;
    Ok(())
}

fn length_name(rec: &Recording) -> &'static str {
    if rec.absolute_length {
        "muscle length"
    } else {
        "lever position"
    }
}

/// The loops, force against length in the file's units, one colour per cycle.
pub fn figure(rec: &Recording, a: &Analysis) -> Figure {
    use super::read::Quantity;
    let lk = Quantity::Length
        .factor(&rec.columns.length.unit)
        .unwrap_or(1.0);
    let fk = Quantity::Force
        .factor(&rec.columns.force.unit)
        .unwrap_or(1.0);
    let series: Vec<Series> = a
        .cycles
        .iter()
        .map(|c| Series {
            label: format!("cycle {}: W = {:.4e} J", c.index, c.work),
            points: (c.first_sample..=c.last_sample)
                .map(|k| (rec.length[k] / lk, rec.force[k] / fk))
                .collect(),
            mark: Mark::Line,
            color: c.index,
            arrows: 2,
            ..Default::default()
        })
        .collect();
    let name = rec
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let legend_lines = series.iter().filter(|s| !s.label.is_empty()).count();
    Figure {
        panels: vec![Panel {
            title: format!("work loops of {name} (counter-clockwise: work > 0)"),
            x_label: format!("{} ({})", length_name(rec), rec.columns.length.unit),
            y_label: format!("force ({})", rec.columns.force.unit),
            // The legend (one line per cycle) above the loops.
            legend_room: (0.1 * legend_lines as f64).min(0.6_f64),
            series,
            ..Default::default()
        }],
        cols: 1,
        // 120 mm wide.
        panel_size: (340, 255),
    }
}
