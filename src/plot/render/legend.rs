//! The legend of an x–y panel: where it goes (given, or the corner where it hides the least
//! data) and its box.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use super::series::{step_outline, Place};
use super::window::Window;
use super::{draw_err, font, u, Chart, LEGEND_FONT};
use crate::plot::{LegendPos, Panel, PlotError, Style, SUPERSAMPLE};

/// Draws the legend of the panel's labelled series, if it has any and a legend position.
pub(super) fn draw_legend<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    panel: &Panel,
    at: &Place,
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let legend = match panel.legend {
        LegendPos::Auto => {
            let (px, py) = chart.plotting_area().get_pixel_range();
            let plot = (
                (px.end - px.start) as f64 / SUPERSAMPLE as f64,
                (py.end - py.start) as f64 / SUPERSAMPLE as f64,
            );
            auto_legend(panel, &at.win, plot, at.base, at.floor_y)
        }
        other => other,
    };
    let pos = match legend {
        LegendPos::None | LegendPos::Auto => None,
        LegendPos::UpperRight => Some(SeriesLabelPosition::UpperRight),
        LegendPos::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        LegendPos::LowerRight => Some(SeriesLabelPosition::LowerRight),
        LegendPos::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
    };
    if let Some(pos) = pos {
        if panel.series.iter().any(|s| s.label.is_some()) {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(u(8.0))
                .legend_area_size(u(28.0))
                .border_style(BLACK.stroke_width(u(0.75)))
                .background_style(WHITE.mix(0.9))
                .label_font(font(LEGEND_FONT))
                .draw()
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// The corner whose (estimated) legend box covers the fewest data samples.
fn auto_legend(
    panel: &Panel,
    win: &Window,
    plot: (f64, f64),
    base: f64,
    floor_y: &dyn Fn(f64) -> f64,
) -> LegendPos {
    let labels: Vec<&str> = panel
        .series
        .iter()
        .filter_map(|s| s.label.as_deref())
        .collect();
    if labels.is_empty() {
        return LegendPos::None;
    }
    // plotters sizes the box from a crude estimate: 0.7 em per byte of text.
    let chars = labels.iter().map(|l| l.len()).max().unwrap_or(0) as f64;
    let w = (8.0 + 28.0 + 0.7 * LEGEND_FONT / 1.24 * chars + 16.0) / plot.0;
    let h = (8.0 + labels.len() as f64 * LEGEND_FONT * 1.45 + 10.0) / plot.1;
    let ((x0, x1), (y0, y1)) = win.bounds();
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let norm = |q: (f64, f64)| ((q.0 - x0) / (x1 - x0), (q.1 - y0) / (y1 - y0));
    for s in &panel.series {
        let n = s.y.len();
        match s.style {
            Style::Points => samples.extend(
                (0..n)
                    .filter_map(|i| win.t((s.x[i], floor_y(s.y[i]))))
                    .map(norm),
            ),
            Style::Line | Style::Dashed | Style::Steps => {
                let pts: Vec<(f64, f64)> = if s.style == Style::Steps {
                    step_outline(s, base, floor_y)
                } else {
                    (0..n).map(|i| (s.x[i], floor_y(s.y[i]))).collect()
                };
                for run in win.clip(&pts) {
                    for w in run.windows(2) {
                        let (Some(a), Some(b)) = (win.t(w[0]), win.t(w[1])) else {
                            continue;
                        };
                        for k in 0..12 {
                            let f = k as f64 / 12.0;
                            let q = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                            samples.push(norm(q));
                        }
                    }
                }
            }
            Style::Bars => {
                for i in 0..n {
                    let x = 0.5 * (s.x[i] + s.x[i + 1]);
                    let Some(top) = win.t((x, floor_y(s.y[i]))) else {
                        continue;
                    };
                    let Some(bot) = win.t((x, base)) else {
                        continue;
                    };
                    for k in 0..=8 {
                        let q = (top.0, bot.1 + (top.1 - bot.1) * k as f64 / 8.0);
                        samples.push(norm(q));
                    }
                }
            }
        }
    }
    let corners = [
        (LegendPos::UpperRight, (1.0 - w, 1.0), (1.0 - h, 1.0)),
        (LegendPos::UpperLeft, (0.0, w), (1.0 - h, 1.0)),
        (LegendPos::LowerRight, (1.0 - w, 1.0), (0.0, h)),
        (LegendPos::LowerLeft, (0.0, w), (0.0, h)),
    ];
    let mut best = (LegendPos::UpperRight, usize::MAX);
    for (pos, (bx0, bx1), (by0, by1)) in corners {
        let n = samples
            .iter()
            .filter(|q| q.0 >= bx0 && q.0 <= bx1 && q.1 >= by0 && q.1 <= by1)
            .count();
        if n < best.1 {
            best = (pos, n);
        }
    }
    best.0
}
