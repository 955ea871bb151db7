//! Drawing a [`Figure`] into an SVG string with plotters.
//!
//! Every length handed to plotters is in internal units, [`SUPERSAMPLE`] per logical pixel; the
//! SVG's `width`/`height` are then set back to the logical size (its `viewBox` keeps the internal
//! units). Data outside a panel's window is drawn, then masked with white before the axes are
//! drawn, which clips it to the plotting area.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Content, Disk, Figure, GrainRole, LegendPos, Panel, PlotError, Rgb, Series, Snapshots, Style,
    FONT_FAMILY, SUPERSAMPLE,
};

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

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
                    draw_frame(cell, s, i)?;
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

/// Tick label: decades on log axes as powers of ten, other values in short decimal form.
fn fmt_tick(v: f64, log: bool, decades_only: bool) -> String {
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
fn axis_range(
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

fn check_series(s: &Series) -> Result<(), PlotError> {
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

fn draw_panel(cell: &Area, panel: &Panel) -> Result<(), PlotError> {
    for s in &panel.series {
        check_series(s)?;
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
    let xr = axis_range(&xs, panel.x.log, panel.x.range, true)?;
    let yr = axis_range(&ys, panel.y.log, panel.y.range, true)?;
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

    let (xlog, ylog) = (panel.x.log, panel.y.log);
    let x_decades = xlog && decade_count(chart.x_range()) >= 1;
    let y_decades = ylog && decade_count(chart.y_range()) >= 1;
    let xfmt = move |v: &f64| fmt_tick(*v, xlog, x_decades);
    let yfmt = move |v: &f64| fmt_tick(*v, ylog, y_decades);
    let grid = RGBColor(225, 225, 225);

    // Grid first, under the data.
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .x_labels(8)
        .y_labels(8)
        .bold_line_style(grid.stroke_width(u(0.75)))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(draw_err)?;

    // Log axes: non-positive values sit at the lower end.
    let floor_y = |y: f64| if ylog && y <= 0.0 { yr.0 } else { y };
    let base = if ylog { yr.0 } else { 0f64.clamp(yr.0, yr.1) };
    let win = Window {
        x: xr,
        y: yr,
        xlog,
        ylog,
    };

    for s in &panel.series {
        let c = color(s.color);
        let line = c.stroke_width(u(s.width));
        let n = s.y.len();
        let anno = match s.style {
            Style::Line | Style::Dashed | Style::Steps => {
                let pts: Vec<(f64, f64)> = if s.style == Style::Steps {
                    step_outline(s, base, &floor_y)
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
                let runs = win.clip(&step_outline(s, base, &floor_y));
                chart
                    .draw_series(
                        runs.into_iter()
                            .map(|r| PathElement::new(r, c.stroke_width(u(0.75)))),
                    )
                    .map_err(draw_err)?
            }
        };
        let anno = Some(anno);
        if let (Some(anno), Some(label)) = (anno, &s.label) {
            let len = ui(22.0);
            let style = s.style;
            let fill = c.mix(s.opacity.max(0.3)).filled();
            let r = u(s.width.max(2.5));
            let anno = anno.label(label.clone());
            match style {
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
        if let Some(err) = &s.y_err {
            let eb = c.stroke_width(u(s.width.clamp(0.75, 1.5)));
            chart
                .draw_series(
                    (0..n)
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
        }
    }

    mask_outside(area, chart.plotting_area().get_pixel_range())?;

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
        .map_err(draw_err)?;

    let legend = match panel.legend {
        LegendPos::Auto => {
            let (px, py) = chart.plotting_area().get_pixel_range();
            let plot = (
                (px.end - px.start) as f64 / SUPERSAMPLE as f64,
                (py.end - py.start) as f64 / SUPERSAMPLE as f64,
            );
            auto_legend(panel, &win, plot, base, floor_y)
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

/// The visible window of a panel, in data units, with its axis scales.
#[derive(Clone, Copy)]
struct Window {
    x: (f64, f64),
    y: (f64, f64),
    xlog: bool,
    ylog: bool,
}

impl Window {
    fn fwd(v: f64, log: bool) -> f64 {
        if log {
            v.log10()
        } else {
            v
        }
    }

    fn inv(v: f64, log: bool) -> f64 {
        if log {
            10f64.powf(v)
        } else {
            v
        }
    }

    /// Transformed (linear-in-pixels) coordinates; `None` if not drawable.
    fn t(&self, p: (f64, f64)) -> Option<(f64, f64)> {
        let q = (Self::fwd(p.0, self.xlog), Self::fwd(p.1, self.ylog));
        (q.0.is_finite() && q.1.is_finite()).then_some(q)
    }

    fn back(&self, q: (f64, f64)) -> (f64, f64) {
        (Self::inv(q.0, self.xlog), Self::inv(q.1, self.ylog))
    }

    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        (
            (
                Self::fwd(self.x.0, self.xlog),
                Self::fwd(self.x.1, self.xlog),
            ),
            (
                Self::fwd(self.y.0, self.ylog),
                Self::fwd(self.y.1, self.ylog),
            ),
        )
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        let ((x0, x1), (y0, y1)) = self.bounds();
        self.t(p)
            .is_some_and(|q| q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1)
    }

    /// Clamps a point into the window (for bars and error bars).
    fn clamp(&self, p: (f64, f64)) -> (f64, f64) {
        (p.0.clamp(self.x.0, self.x.1), p.1.clamp(self.y.0, self.y.1))
    }

    /// Clips a polyline to the window (Liang–Barsky per segment, in pixel-linear coordinates):
    /// plotters would otherwise pull outside points onto the edge and bend the line.
    fn clip(&self, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut open = false;
        for w in pts.windows(2) {
            let (Some(a), Some(b)) = (self.t(w[0]), self.t(w[1])) else {
                open = false;
                continue;
            };
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            let mut inside = true;
            for (p, q) in [
                (-dx, a.0 - x0),
                (dx, x1 - a.0),
                (-dy, a.1 - y0),
                (dy, y1 - a.1),
            ] {
                if p == 0.0 {
                    if q < 0.0 {
                        inside = false;
                    }
                } else {
                    let r = q / p;
                    if p < 0.0 {
                        t0 = t0.max(r);
                    } else {
                        t1 = t1.min(r);
                    }
                }
            }
            if !inside || t0 > t1 {
                open = false;
                continue;
            }
            let ca = (a.0 + t0 * dx, a.1 + t0 * dy);
            let cb = (a.0 + t1 * dx, a.1 + t1 * dy);
            if !(open && t0 == 0.0) {
                runs.push(vec![self.back(ca)]);
            }
            if let Some(run) = runs.last_mut() {
                run.push(self.back(cb));
            }
            open = t1 == 1.0;
        }
        runs
    }
}

/// The corner whose (estimated) legend box covers the fewest data samples.
fn auto_legend(
    panel: &Panel,
    win: &Window,
    plot: (f64, f64),
    base: f64,
    floor_y: impl Fn(f64) -> f64,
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
                    step_outline(s, base, &floor_y)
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

/// Number of whole decades a log range spans.
fn decade_count(r: std::ops::Range<f64>) -> i32 {
    (r.end / r.start).log10().floor() as i32
}

/// The outline of a histogram: down to `base` at both ends.
fn step_outline(s: &Series, base: f64, floor_y: &dyn Fn(f64) -> f64) -> Vec<(f64, f64)> {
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

fn draw_frame(cell: &Area, snaps: &Snapshots, i: usize) -> Result<(), PlotError> {
    let frame = &snaps.frames[i];
    let area = titled(cell, &frame.title)?;
    let mm = |v: f64| v * 1e3;
    let (x0, x1) = (mm(snaps.x_range.0), mm(snaps.x_range.1));
    let (z0, z1) = (mm(snaps.z_range.0), mm(snaps.z_range.1));
    let mut chart = ChartBuilder::on(&area)
        .margin(u(MARGIN as f64))
        .x_label_area_size(u(X_LABEL_AREA as f64))
        .y_label_area_size(u(Y_LABEL_AREA as f64))
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(draw_err)?;
    // Grains are drawn on the panel area in pixel coordinates: through the chart, plotters
    // would pull the centre of a grain straddling the window's edge onto that edge.
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    let sx = (px.end - px.start) as f64 / (x1 - x0);
    let sz = (py.end - py.start) as f64 / (z1 - z0);
    let to_px = |x: f64, z: f64| {
        (
            (px.start - bx) + ((mm(x) - x0) * sx).round() as i32,
            (py.start - by) + ((z1 - mm(z)) * sz).round() as i32,
        )
    };
    let visible = |g: &&Disk| {
        let r = g.d / 2.0;
        g.x + r >= snaps.x_range.0
            && g.x - r <= snaps.x_range.1
            && g.z + r >= snaps.z_range.0
            && g.z - r <= snaps.z_range.1
    };
    let outline = RGBColor(60, 60, 60).stroke_width(u(0.6));

    // Bed grains first, then ejecta, then the incident grain on top.
    for role in [GrainRole::Bed, GrainRole::Ejected, GrainRole::Incident] {
        let fill = match role {
            GrainRole::Bed => None,
            GrainRole::Ejected => Some(RGBColor(150, 150, 150).filled()),
            GrainRole::Incident => Some(BLACK.filled()),
        };
        for g in frame
            .grains
            .iter()
            .filter(|g| g.role == role)
            .filter(visible)
        {
            let c = to_px(g.x, g.z);
            let r = mm(g.d) / 2.0 * sx;
            if let Some(f) = fill {
                area.draw(&Circle::new(c, r, f)).map_err(draw_err)?;
            }
            if role != GrainRole::Incident {
                area.draw(&Circle::new(c, r, outline)).map_err(draw_err)?;
            }
        }
    }
    if let Some(h) = frame.z0 {
        let blue = RGBColor(0, 114, 178).stroke_width(u(1.25));
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, mm(h)), (x1, mm(h))],
                ui(6.0),
                ui(4.0),
                blue,
            ))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "z₀".to_owned(),
                (x0 + 0.01 * (x1 - x0), mm(h)),
                font(TICK_FONT)
                    .color(&RGBColor(0, 114, 178))
                    .pos(Pos::new(HPos::Left, VPos::Bottom)),
            )))
            .map_err(draw_err)?;
    }

    mask_outside(&area, chart.plotting_area().get_pixel_range())?;
    let fmt = |v: &f64| fmt_tick(*v, false, false);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(8)
        .y_labels(6)
        .x_desc("x (mm)")
        .y_desc("z (mm)")
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(DESC_FONT))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .set_all_tick_mark_size(ui(4.0))
        .axis_style(BLACK.stroke_width(u(1.0)))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
pub(crate) fn fmt_tick_for_test(v: f64, log: bool) -> String {
    fmt_tick(v, log, true)
}
