//! The axes of an x–y panel: their ranges, the tick labels, the grid under the data and the
//! axes with their labels over it.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use super::{draw_err, font, u, ui, Chart, DESC_FONT, TICK_FONT};
use crate::plot::{Panel, PlotError};

/// The grid, drawn first, under the data.
pub(super) fn draw_grid<X, Y>(chart: &mut Chart<X, Y>) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let grid = RGBColor(225, 225, 225);
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .x_labels(8)
        .y_labels(8)
        .bold_line_style(grid.stroke_width(u(0.75)))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(draw_err)
}

/// The axes with their ticks and labels, drawn over the masked data. On a log axis spanning
/// a decade or more only the decades are labelled.
pub(super) fn draw_axes<X, Y>(chart: &mut Chart<X, Y>, panel: &Panel) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xlog, ylog) = (panel.x.log, panel.y.log);
    let x_decades = xlog && decade_count(chart.x_range()) >= 1;
    let y_decades = ylog && decade_count(chart.y_range()) >= 1;
    let xfmt = move |v: &f64| fmt_tick(*v, xlog, x_decades);
    let yfmt = move |v: &f64| fmt_tick(*v, ylog, y_decades);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(8)
        .y_labels(8)
        .x_desc(panel.x.label.clone())
        .y_desc(panel.y.label.clone())
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(DESC_FONT))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .set_all_tick_mark_size(ui(4.0))
        .axis_style(BLACK.stroke_width(u(1.0)))
        .draw()
        .map_err(draw_err)
}

/// Tick label: decades on log axes as powers of ten, other values in short decimal form.
pub(super) fn fmt_tick(v: f64, log: bool, decades_only: bool) -> String {
    if log && v > 0.0 {
        let k = v.log10();
        if (k - k.round()).abs() < 1e-6 {
            return pow10(k.round() as i32);
        }
        if decades_only {
            return String::new();
        }
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_owned()
    }
}

fn pow10(k: i32) -> String {
    match k {
        0 => "1".into(),
        1 => "10".into(),
        _ => {
            const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
            let mut s = String::from("10");
            if k < 0 {
                s.push('⁻');
            }
            for c in k.unsigned_abs().to_string().chars() {
                s.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
            }
            s
        }
    }
}

/// The range an axis shows: the panel's, or fitted to the data.
pub(super) fn axis_range(
    values: &[f64],
    log: bool,
    given: Option<(f64, f64)>,
    start_at_zero: bool,
) -> Result<(f64, f64), PlotError> {
    if let Some((lo, hi)) = given {
        if !(lo < hi && lo.is_finite() && hi.is_finite()) || (log && lo <= 0.0) {
            return Err(PlotError::InvalidData(format!(
                "invalid axis range {lo}..{hi}"
            )));
        }
        return Ok((lo, hi));
    }
    let vals: Vec<f64> = values
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    let (mut lo, mut hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if vals.is_empty() {
        return Ok(if log { (0.1, 10.0) } else { (0.0, 1.0) });
    }
    if log {
        lo = 10f64.powf(lo.log10().floor());
        hi = 10f64.powf(hi.log10().ceil());
        if hi <= lo {
            hi = lo * 10.0;
        }
        // A hair beyond the decades, so that plotters' rounding keeps both end ticks.
        return Ok((lo * (1.0 - 1e-9), hi * (1.0 + 1e-9)));
    }
    if start_at_zero && lo >= 0.0 && lo <= 0.25 * hi {
        lo = 0.0;
    } else {
        lo -= 0.04 * (hi - lo);
    }
    if hi <= lo {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return Ok((lo - d, hi + d));
    }
    hi += 0.04 * (hi - lo);
    Ok((lo, hi))
}

/// Number of whole decades a log range spans.
fn decade_count(r: std::ops::Range<f64>) -> i32 {
    (r.end / r.start).log10().floor() as i32
}
