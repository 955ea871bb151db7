//! Drawing the series of an x–y panel (lines, dashed lines, markers, bars, histogram
//! outlines, error bars) and their legend glyphs.

use plotters::chart::SeriesAnno;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::window::Window;
use super::{color, draw_err, u, ui, Chart};
use crate::plot::{PlotError, Series, Style, SUPERSAMPLE};

/// Where a series is drawn: the window, the bars' base, and the map of ordinates that puts
/// non-positive values of a log axis at its lower end.
pub(super) struct Place<'f> {
    pub win: Window,
    pub base: f64,
    pub floor_y: &'f dyn Fn(f64) -> f64,
}

/// Draws `s` with its error bars; a labelled series gets its legend entry.
pub(super) fn draw_series<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    s: &Series,
    at: &Place,
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let anno = draw_body(chart, s, at)?;
    if let Some(label) = &s.label {
        legend_entry(anno, s, label);
    }
    if let Some(err) = &s.y_err {
        draw_error_bars(chart, s, err, at)?;
    }
    Ok(())
}

/// The series' lines, markers or bars; returns the annotation of the last element series
/// drawn, which carries the legend entry.
fn draw_body<'c, 'a, 'b, X, Y>(
    chart: &'c mut Chart<'a, 'b, X, Y>,
    s: &Series,
    at: &Place,
) -> Result<&'c mut SeriesAnno<'a, SVGBackend<'b>>, PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (win, base, floor_y) = (&at.win, at.base, at.floor_y);
    let c = color(s.color);
    let line = c.stroke_width(u(s.width));
    let n = s.y.len();
    Ok(match s.style {
        Style::Line | Style::Dashed | Style::Steps => {
            let pts: Vec<(f64, f64)> = if s.style == Style::Steps {
                step_outline(s, base, floor_y)
            } else {
                (0..n).map(|i| (s.x[i], floor_y(s.y[i]))).collect()
            };
            let runs = win.clip(&pts);
            if s.style == Style::Dashed {
                chart
                    .draw_series(
                        runs.into_iter()
                            .map(|r| DashedPathElement::new(r, ui(6.0), ui(4.0), line)),
                    )
                    .map_err(draw_err)?
            } else {
                chart
                    .draw_series(runs.into_iter().map(|r| PathElement::new(r, line)))
                    .map_err(draw_err)?
            }
        }
        Style::Points => {
            let fill = c.mix(s.opacity).filled();
            let r = s.width * SUPERSAMPLE as f64;
            chart
                .draw_series(
                    (0..n)
                        .map(|i| (s.x[i], floor_y(s.y[i])))
                        .filter(|&p| win.contains(p))
                        .map(|p| Circle::new(p, r, fill)),
                )
                .map_err(draw_err)?
        }
        Style::Bars => {
            let fill = c.mix(s.opacity).filled();
            let xr = win.x;
            chart
                .draw_series(
                    (0..n)
                        .filter(|&i| s.x[i + 1] >= xr.0 && s.x[i] <= xr.1 && s.y[i].is_finite())
                        .map(|i| {
                            Rectangle::new(
                                [
                                    win.clamp((s.x[i], base)),
                                    win.clamp((s.x[i + 1], floor_y(s.y[i]))),
                                ],
                                fill,
                            )
                        }),
                )
                .map_err(draw_err)?;
            let runs = win.clip(&step_outline(s, base, floor_y));
            chart
                .draw_series(
                    runs.into_iter()
                        .map(|r| PathElement::new(r, c.stroke_width(u(0.75)))),
                )
                .map_err(draw_err)?
        }
    })
}

/// The series' entry in the legend: its label and a glyph of its style.
fn legend_entry<'a, 'b: 'a>(anno: &mut SeriesAnno<'a, SVGBackend<'b>>, s: &Series, label: &str) {
    let c = color(s.color);
    let line = c.stroke_width(u(s.width));
    let len = ui(22.0);
    let fill = c.mix(s.opacity.max(0.3)).filled();
    let r = u(s.width.max(2.5));
    let anno = anno.label(label);
    match s.style {
        Style::Line | Style::Steps => {
            anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], line));
        }
        Style::Dashed => {
            anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (len * 2 / 5, 0)], line)
                    + PathElement::new(vec![(len * 3 / 5, 0), (len, 0)], line)
            });
        }
        Style::Points => {
            anno.legend(move |(x, y)| Circle::new((x + len / 2, y), r, fill));
        }
        Style::Bars => {
            anno.legend(move |(x, y)| {
                Rectangle::new(
                    [(x + len / 6, y - ui(5.0)), (x + len * 5 / 6, y + ui(5.0))],
                    fill,
                )
            });
        }
    }
}

/// Vertical error bars of `s`, ±`err`, clamped into the window.
fn draw_error_bars<X, Y>(
    chart: &mut Chart<X, Y>,
    s: &Series,
    err: &[f64],
    at: &Place,
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (win, floor_y) = (&at.win, at.floor_y);
    let xr = win.x;
    let eb = color(s.color).stroke_width(u(s.width.clamp(0.75, 1.5)));
    chart
        .draw_series(
            (0..s.y.len())
                .filter(|&i| err[i].is_finite() && s.y[i].is_finite())
                .filter(|&i| {
                    let x = point_x(s, i);
                    x >= xr.0 && x <= xr.1
                })
                .map(|i| {
                    let x = point_x(s, i);
                    let y = s.y[i];
                    let lo = win.clamp((x, floor_y(y - err[i]))).1;
                    let mid = win.clamp((x, floor_y(y))).1;
                    let hi = win.clamp((x, floor_y(y + err[i]))).1;
                    ErrorBar::new_vertical(x, lo, mid, hi, eb, u(6.0))
                }),
        )
        .map_err(draw_err)?;
    Ok(())
}

pub(super) fn check_series(s: &Series) -> Result<(), PlotError> {
    let name = s.label.as_deref().unwrap_or("(unlabelled)");
    let want = match s.style {
        Style::Bars | Style::Steps => s.y.len() + 1,
        _ => s.y.len(),
    };
    if s.x.len() != want && !(s.x.is_empty() && s.y.is_empty()) {
        return Err(PlotError::InvalidData(format!(
            "series {name}: {} x values for {} y values (bars and steps take bin edges, one more than y)",
            s.x.len(),
            s.y.len()
        )));
    }
    if let Some(e) = &s.y_err {
        if e.len() != s.y.len() {
            return Err(PlotError::InvalidData(format!(
                "series {name}: {} y errors for {} y values",
                e.len(),
                s.y.len()
            )));
        }
    }
    Ok(())
}

/// Abscissa of point `i`: the bin centre for binned styles.
fn point_x(s: &Series, i: usize) -> f64 {
    match s.style {
        Style::Bars | Style::Steps => 0.5 * (s.x[i] + s.x[i + 1]),
        _ => s.x[i],
    }
}

/// The outline of a histogram: down to `base` at both ends.
pub(super) fn step_outline(s: &Series, base: f64, floor_y: &dyn Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let n = s.y.len();
    let mut pts = Vec::with_capacity(2 * n + 2);
    if n == 0 {
        return pts;
    }
    pts.push((s.x[0], base));
    for i in 0..n {
        let y = floor_y(s.y[i]);
        pts.push((s.x[i], y));
        pts.push((s.x[i + 1], y));
    }
    pts.push((s.x[n], base));
    pts
}
