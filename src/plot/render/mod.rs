//! Drawing a [`Figure`] into an SVG string with plotters.
//!
//! Every length handed to plotters is in internal units, [`SUPERSAMPLE`] per logical pixel; the
//! SVG's `width`/`height` are then set back to the logical size (its `viewBox` keeps the internal
//! units). Data outside a panel's window is drawn, then masked with white before the axes are
//! drawn, which clips it to the plotting area.

//!
//! One concern a file: [`axes`] (ranges, tick labels, grid and axes), [`series`] (the data and
//! its legend glyphs), [`legend`] (its place and box), [`window`] (the visible window and the
//! clipping of lines to it), [`snapshots`] (the frames of a collision); the PNG is rendered
//! from the SVG in `png`.

mod axes;
mod legend;
mod series;
mod snapshots;
mod window;

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Content, Figure, Panel, PlotError, Rgb, FONT_FAMILY, SUPERSAMPLE};
use series::Place;
use window::Window;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// An x–y chart on an SVG canvas, with the axes' coordinate types.
type Chart<'a, 'b, X, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>;

/// Logical-pixel layout constants.
const FIG_TITLE_H: u32 = 34;
const PANEL_TITLE_H: u32 = 26;
const MARGIN: u32 = 14;
const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 68;
const TICK_FONT: f64 = 12.0;
const DESC_FONT: f64 = 14.0;
const TITLE_FONT: f64 = 15.0;
const FIG_TITLE_FONT: f64 = 17.0;
const LEGEND_FONT: f64 = 12.0;

/// Logical pixels → internal units.
fn u(v: f64) -> u32 {
    (v * SUPERSAMPLE as f64).round().max(0.0) as u32
}

/// Logical pixels → internal units, signed.
fn ui(v: f64) -> i32 {
    (v * SUPERSAMPLE as f64).round() as i32
}

/// A text style whose SVG font-size is `px` logical pixels (plotters divides sizes by 1.24).
fn font(px: f64) -> TextStyle<'static> {
    (FONT_FAMILY, px * SUPERSAMPLE as f64 * 1.24)
        .into_font()
        .color(&BLACK)
}

fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Where everything goes, in logical pixels.
pub(crate) struct Layout {
    /// Whole figure.
    pub size: (u32, u32),
    title_h: u32,
    rows: usize,
    cols: usize,
}

pub(crate) fn layout(fig: &Figure) -> Result<Layout, PlotError> {
    let n = match &fig.content {
        Content::Panels(p) => p.len(),
        Content::Snapshots(s) => s.frames.len(),
    };
    if n == 0 {
        return Err(PlotError::InvalidData(
            "a figure needs at least one panel".into(),
        ));
    }
    let cols = fig.columns.clamp(1, n);
    let rows = n.div_ceil(cols);
    let (pw, mut ph) = fig.panel_size;
    if let Content::Snapshots(s) = &fig.content {
        let xs = s.x_range.1 - s.x_range.0;
        let zs = s.z_range.1 - s.z_range.0;
        if !(xs > 0.0 && zs > 0.0 && xs.is_finite() && zs.is_finite()) {
            return Err(PlotError::InvalidData(format!(
                "snapshot window must be non-empty, got x {:?}, z {:?}",
                s.x_range, s.z_range
            )));
        }
        let plot_w = pw.saturating_sub(Y_LABEL_AREA + 2 * MARGIN) as f64;
        ph = PANEL_TITLE_H + 2 * MARGIN + X_LABEL_AREA + (plot_w * zs / xs).round() as u32;
    }
    if pw < Y_LABEL_AREA + 2 * MARGIN + 40 || ph < PANEL_TITLE_H + X_LABEL_AREA + 2 * MARGIN + 40 {
        return Err(PlotError::InvalidData(format!(
            "panel size {pw}×{ph} is too small to draw"
        )));
    }
    let title_h = if fig.title.is_some() { FIG_TITLE_H } else { 0 };
    Ok(Layout {
        size: (pw * cols as u32, title_h + ph * rows as u32),
        title_h,
        rows,
        cols,
    })
}

/// Renders the figure as an SVG document (logical size in `width`/`height`).
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    let lay = layout(fig)?;
    let (w, h) = lay.size;
    let mut buf = String::new();
    {
        let root =
            SVGBackend::with_string(&mut buf, (u(w as f64), u(h as f64))).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let body = if let Some(title) = &fig.title {
            let (top, body) = root.split_vertically(u(lay.title_h as f64));
            centred_text(&top, title, FIG_TITLE_FONT)?;
            body
        } else {
            root.clone()
        };
        let cells = body.split_evenly((lay.rows, lay.cols));
        match &fig.content {
            Content::Panels(panels) => {
                for (panel, cell) in panels.iter().zip(&cells) {
                    draw_panel(cell, panel)?;
                }
            }
            Content::Snapshots(s) => {
                for (i, cell) in cells.iter().enumerate().take(s.frames.len()) {
                    snapshots::draw_frame(cell, s, i)?;
                }
            }
        }
        root.present().map_err(draw_err)?;
    }
    let internal = format!("<svg width=\"{}\" height=\"{}\"", u(w as f64), u(h as f64));
    if !buf.contains(&internal) {
        return Err(PlotError::Draw(
            "unexpected SVG header from plotters".into(),
        ));
    }
    Ok(buf.replacen(&internal, &format!("<svg width=\"{w}\" height=\"{h}\""), 1))
}

fn centred_text(area: &Area, text: &str, px: f64) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let style = font(px).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(
        text.to_owned(),
        (w as i32 / 2, h as i32 / 2),
        style,
    ))
    .map_err(draw_err)
}

/// Splits off the panel title strip and draws the title.
fn titled<'a>(cell: &Area<'a>, title: &str) -> Result<Area<'a>, PlotError> {
    let (top, rest) = cell.split_vertically(u(PANEL_TITLE_H as f64));
    if !title.is_empty() {
        centred_text(&top, title, TITLE_FONT)?;
    }
    Ok(rest)
}

/// Covers everything of `area` outside the plotting pixel range with white, then draws its frame.
fn mask_outside(
    area: &Area,
    plot: (std::ops::Range<i32>, std::ops::Range<i32>),
) -> Result<(), PlotError> {
    let (bx, by) = area.get_base_pixel();
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let (x0, x1) = (plot.0.start - bx, plot.0.end - bx);
    let (y0, y1) = (plot.1.start - by, plot.1.end - by);
    let white = WHITE.filled();
    for r in [
        [(0, 0), (x0, h)],
        [(x1, 0), (w, h)],
        [(0, 0), (w, y0)],
        [(0, y1), (w, h)],
    ] {
        area.draw(&Rectangle::new(r, white)).map_err(draw_err)?;
    }
    area.draw(&PathElement::new(
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
        BLACK.stroke_width(u(1.0)),
    ))
    .map_err(draw_err)
}

fn draw_panel(cell: &Area, panel: &Panel) -> Result<(), PlotError> {
    for s in &panel.series {
        series::check_series(s)?;
    }
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in &panel.series {
        xs.extend_from_slice(&s.x);
        ys.extend_from_slice(&s.y);
        if let Some(e) = &s.y_err {
            for (y, e) in s.y.iter().zip(e) {
                ys.push(y + e);
                if !panel.y.log {
                    ys.push(y - e);
                }
            }
        }
    }
    let xr = axes::axis_range(&xs, panel.x.log, panel.x.range, true)?;
    let yr = axes::axis_range(&ys, panel.y.log, panel.y.range, true)?;
    let area = titled(cell, &panel.title)?;
    match (panel.x.log, panel.y.log) {
        (false, false) => draw_xy(&area, panel, xr.0..xr.1, yr.0..yr.1, xr, yr),
        (false, true) => draw_xy(&area, panel, xr.0..xr.1, (yr.0..yr.1).log_scale(), xr, yr),
        (true, false) => draw_xy(&area, panel, (xr.0..xr.1).log_scale(), yr.0..yr.1, xr, yr),
        (true, true) => draw_xy(
            &area,
            panel,
            (xr.0..xr.1).log_scale(),
            (yr.0..yr.1).log_scale(),
            xr,
            yr,
        ),
    }
}

/// Draws `panel` in `area` on the given axes: the grid, the series, the mask that clips them
/// to the plotting area, the axes over it, the legend.
fn draw_xy<XS, YS>(
    area: &Area,
    panel: &Panel,
    xspec: XS,
    yspec: YS,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), PlotError>
where
    XS: AsRangedCoord<Value = f64>,
    YS: AsRangedCoord<Value = f64>,
    XS::CoordDescType: ValueFormatter<f64>,
    YS::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(u(MARGIN as f64))
        .x_label_area_size(u(X_LABEL_AREA as f64))
        .y_label_area_size(u(Y_LABEL_AREA as f64))
        .build_cartesian_2d(xspec, yspec)
        .map_err(draw_err)?;
    axes::draw_grid(&mut chart)?;
    let ylog = panel.y.log;
    // Log axes: non-positive values sit at the lower end.
    let floor_y = |y: f64| if ylog && y <= 0.0 { yr.0 } else { y };
    let at = Place {
        win: Window {
            x: xr,
            y: yr,
            xlog: panel.x.log,
            ylog,
        },
        base: if ylog { yr.0 } else { 0f64.clamp(yr.0, yr.1) },
        floor_y: &floor_y,
    };
    for s in &panel.series {
        series::draw_series(&mut chart, s, &at)?;
    }
    mask_outside(area, chart.plotting_area().get_pixel_range())?;
    axes::draw_axes(&mut chart, panel)?;
    legend::draw_legend(&mut chart, panel, &at)
}

#[cfg(test)]
pub(crate) fn fmt_tick_for_test(v: f64, log: bool) -> String {
    axes::fmt_tick(v, log, true)
}
