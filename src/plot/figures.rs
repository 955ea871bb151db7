//! The study's figures (docs/model.md §5, §7–8), built from plain data into [`Figure`]s.
//!
//! Each builder only arranges what it is given: it computes no statistics and knows no fitted
//! distribution's formula except the exponential of the ejection-angle fit, whose parameters it
//! takes. Curves (log-normal, Maxwell, …) come in as evaluated points. The returned [`Figure`] is
//! plain data, so a caller may still change titles, ranges or styles before writing it.

use super::{Axis, Content, Disk, Figure, Frame, LegendPos, Panel, Rgb, Series, Snapshots, Style};

/// An exponential fit f(θ) = (1/A) exp(−θ/B) of an ejection-angle histogram (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpFit {
    /// Normalisation A (in the histogram's normalisation: f is then "probability per degree"
    /// when the histogram is).
    pub a: f64,
    /// Decay angle B (deg).
    pub b: f64,
    /// The angle range the fit used (deg); the line is drawn over it.
    pub range: (f64, f64),
}

impl ExpFit {
    /// f(θ) at `theta` degrees.
    pub fn eval(&self, theta: f64) -> f64 {
        (-theta / self.b).exp() / self.a
    }

    /// `n` evaluated points over `range`.
    pub fn points(&self, n: usize) -> Vec<(f64, f64)> {
        let (lo, hi) = self.range;
        let n = n.max(2);
        (0..n)
            .map(|i| {
                let t = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                (t, self.eval(t))
            })
            .collect()
    }
}

/// One weighted ejection-angle histogram.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleHistogram {
    /// Impact speed v_i (m/s), for the label.
    pub speed: f64,
    /// Bin edges (deg), one more than `density`.
    pub edges: Vec<f64>,
    /// Probability per degree in each bin.
    pub density: Vec<f64>,
    /// The exponential fit, if any.
    pub fit: Option<ExpFit>,
    /// A published curve for this speed to draw beside it (dashed, in its own colour), if any.
    pub published: Option<Curve>,
}

/// A named curve, already evaluated (a fitted pdf, a reference).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend text, e.g. "log-normal: μ = −0.08, σ = 0.67".
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// A line of means with errors, e.g. one impact speed of the splash function.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorLine {
    /// Legend text, e.g. "vᵢ = 2 m/s".
    pub label: String,
    /// Abscissae (impact angles, deg).
    pub x: Vec<f64>,
    /// Means.
    pub y: Vec<f64>,
    /// Errors of the means (e.g. standard errors), one per point.
    pub err: Vec<f64>,
}

/// "t = 0.5 ms" from a time in seconds.
pub fn time_title(t: f64) -> String {
    let ms = t * 1e3;
    let s = format!("{ms:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("t = {s} ms")
}

/// A frame titled by its time (s).
pub fn frame_at(t: f64, grains: Vec<Disk>, z0: Option<f64>) -> Frame {
    Frame {
        title: time_title(t),
        grains,
        z0,
    }
}

/// Fig 1: snapshots of one collision, `columns` frames per row, in the window given in metres.
pub fn collision_snapshots(
    frames: Vec<Frame>,
    x_range: (f64, f64),
    z_range: (f64, f64),
    columns: usize,
) -> Figure {
    Figure {
        title: None,
        columns,
        panel_size: (520, 0),
        png_scale: 2.0,
        content: Content::Snapshots(Snapshots {
            frames,
            x_range,
            z_range,
        }),
    }
}

fn speed_label(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("vᵢ = {s} m/s")
}

const ANGLE_LABEL: &str = "ejection angle θₑ (deg)";
const PER_DEGREE: &str = "probability per degree (1/deg)";

/// Fig 2: ejection-angle histograms (log y) with their exponential fits, all speeds in one
/// panel, plus an optional reference fit (e.g. the wind tunnel's, drawn dashed over its range).
pub fn ejection_angle_distribution(hists: &[AngleHistogram], reference: Option<&Curve>) -> Figure {
    let mut series = Vec::new();
    for (i, h) in hists.iter().enumerate() {
        let c = Rgb::palette(i);
        series.push(
            Series::histogram(
                Some(&speed_label(h.speed)),
                &h.edges,
                &h.density,
                Style::Steps,
            )
            .color(c)
            .width(1.25),
        );
        if let Some(fit) = &h.fit {
            let label = format!("fit, B = {:.1} deg", fit.b);
            series.push(
                Series::new(Some(&label), &fit.points(60), Style::Line)
                    .color(c)
                    .width(2.0),
            );
        }
    }
    if let Some(r) = reference {
        series.push(Series::new(Some(&r.label), &r.points, Style::Dashed).width(1.75));
    }
    Figure {
        panel_size: (720, 520),
        ..Figure::panels(
            None,
            1,
            vec![Panel {
                title: "Ejection angle, weighted over impact angles".into(),
                x: Axis::linear(ANGLE_LABEL).range(0.0, 180.0),
                y: Axis::log(PER_DEGREE),
                series,
                legend: LegendPos::Auto,
            }],
        )
    }
}

/// Fig 2, one panel per impact speed (2 per row).
pub fn ejection_angle_panels(hists: &[AngleHistogram], reference: Option<&Curve>) -> Figure {
    let panels = hists
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let mut series =
                vec![
                    Series::histogram(Some("simulation"), &h.edges, &h.density, Style::Bars)
                        .color(Rgb::palette(0)),
                ];
            if let Some(fit) = &h.fit {
                let label = format!("fit: A = {:.3}, B = {:.1} deg", fit.a, fit.b);
                series.push(
                    Series::new(Some(&label), &fit.points(60), Style::Line)
                        .color(Rgb::palette(1))
                        .width(2.0),
                );
            }
            if let Some(r) = reference {
                series.push(Series::new(Some(&r.label), &r.points, Style::Dashed));
            }
            if let Some(p) = &h.published {
                series.push(
                    Series::new(Some(&p.label), &p.points, Style::Dashed)
                        .color(Rgb::palette(2))
                        .width(2.0),
                );
            }
            Panel {
                title: format!("({}) {}", (b'a' + i as u8) as char, speed_label(h.speed)),
                x: Axis::linear(ANGLE_LABEL).range(0.0, 180.0),
                y: Axis::log(PER_DEGREE),
                series,
                legend: LegendPos::Auto,
            }
        })
        .collect();
    Figure::panels(None, 2, panels)
}

/// Fig 3: histogram of v* = vₑ/⟨vₑ⟩ with fitted curves (log-normal first, drawn solid; the others
/// dashed). `log_y` draws the density on a log axis.
pub fn speed_distribution(
    title: &str,
    edges: &[f64],
    density: &[f64],
    curves: &[Curve],
    log_y: bool,
) -> Figure {
    // On a log axis, bars from the bottom edge would only fill the panel: draw the outline.
    let hist_style = if log_y { Style::Steps } else { Style::Bars };
    let hist_color = if log_y { Rgb::BLACK } else { Rgb::GREY };
    let mut series = vec![
        Series::histogram(Some("simulation"), edges, density, hist_style)
            .color(hist_color)
            .opacity(0.45),
    ];
    for (i, c) in curves.iter().enumerate() {
        let style = if i == 0 { Style::Line } else { Style::Dashed };
        series.push(
            Series::new(Some(&c.label), &c.points, style)
                .color(Rgb::palette(i))
                .width(2.0),
        );
    }
    let y_label = "probability density (per unit v*)";
    Figure {
        panel_size: (720, 520),
        ..Figure::panels(
            None,
            1,
            vec![Panel {
                title: title.to_owned(),
                x: Axis::linear("normalised ejection speed v* = vₑ/⟨vₑ⟩ (dimensionless)"),
                // A log axis spans the histogram's decades; curves leaving them are clipped.
                y: match decade_range(density) {
                    Some((lo, hi)) if log_y => Axis::log(y_label).range(lo, hi),
                    _ if log_y => Axis::log(y_label),
                    _ => Axis::linear(y_label),
                },
                series,
                legend: LegendPos::Auto,
            }],
        )
    }
}

/// The whole decades spanned by the positive values, if any.
fn decade_range(values: &[f64]) -> Option<(f64, f64)> {
    let pos = values.iter().copied().filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = pos.fold(None, |acc: Option<(f64, f64)>, v| match acc {
        None => Some((v, v)),
        Some((a, b)) => Some((a.min(v), b.max(v))),
    })?;
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    Some((lo * (1.0 - 1e-9), hi * (1.0 + 1e-9)))
}

/// Fig 4: ejection angle against ejection speed, (a) the rebound, (b) the bed ejecta.
/// Points are (speed in m/s, angle in deg).
pub fn angle_speed_scatter(rebound: &[(f64, f64)], bed: &[(f64, f64)]) -> Figure {
    let panel = |title: &str, pts: &[(f64, f64)], c: Rgb| {
        let r = if pts.len() > 2000 { 1.2 } else { 2.0 };
        Panel {
            title: title.to_owned(),
            x: Axis::linear("ejection speed vₑ (m/s)"),
            y: Axis::linear(ANGLE_LABEL).range(0.0, 180.0),
            series: vec![Series::new(None, pts, Style::Points)
                .color(c)
                .width(r)
                .opacity(0.5)],
            legend: LegendPos::None,
        }
    };
    Figure::panels(
        None,
        2,
        vec![
            panel(
                "(a) rebound of the incident grain",
                rebound,
                Rgb::palette(1),
            ),
            panel("(b) grains ejected from the bed", bed, Rgb::palette(0)),
        ],
    )
}

/// One panel of lines with error bars against the impact angle (deg), one line per speed.
pub fn versus_impact_angle(title: &str, y_label: &str, lines: &[ErrorLine]) -> Panel {
    let mut series = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let c = Rgb::palette(i);
        let pts: Vec<(f64, f64)> = l.x.iter().copied().zip(l.y.iter().copied()).collect();
        // Mismatched error lengths are reported by the renderer.
        series.push(
            Series::new(Some(&l.label), &pts, Style::Line)
                .color(c)
                .y_err(&l.err),
        );
        series.push(Series::new(None, &pts, Style::Points).color(c).width(3.0));
    }
    Panel {
        title: title.to_owned(),
        x: Axis::linear("impact angle θᵢ (deg)").range(0.0, 92.0),
        y: Axis::linear(y_label),
        series,
        legend: LegendPos::Auto,
    }
}

/// The splash function: (a) bed ejecta per impact, (b) the rebound's restitution coefficient
/// at lift-off (the splash function's default), each against the impact angle, one line per
/// impact speed.
pub fn splash_function(ejecta: &[ErrorLine], restitution: &[ErrorLine]) -> Figure {
    let b = versus_impact_angle(
        "(b) restitution at lift-off e = |v_out|/|v_in|",
        "e at lift-off (dimensionless)",
        restitution,
    );
    Figure::panels(
        None,
        2,
        vec![
            versus_impact_angle(
                "(a) bed ejecta per impact",
                "bed ejecta per impact (grains)",
                ejecta,
            ),
            b,
        ],
    )
}

/// Measured points with error bars and, optionally, the law fitted to them (a curve in the same
/// colour): one group of a [`law_panel`].
#[derive(Debug, Clone, PartialEq)]
pub struct LawGroup {
    /// Legend text, e.g. "vᵢ = 2 m/s".
    pub label: String,
    /// The points (x, y) and the errors of y.
    pub points: Vec<(f64, f64)>,
    pub err: Vec<f64>,
    /// The fitted law, evaluated, if any.
    pub fit: Option<Curve>,
}

/// One panel of a splash-function law: each group's points with error bars and its fitted law
/// (solid; in the legend only if its label is not empty), then `extra` curves (dashed: a
/// literature law, say).
pub fn law_panel(title: &str, x: Axis, y: Axis, groups: &[LawGroup], extra: &[Curve]) -> Panel {
    let mut series = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let c = Rgb::palette(i);
        series.push(
            Series::new(Some(&g.label), &g.points, Style::Points)
                .color(c)
                .width(3.0)
                .y_err(&g.err),
        );
        if let Some(f) = &g.fit {
            let label = (!f.label.is_empty()).then_some(f.label.as_str());
            series.push(
                Series::new(label, &f.points, Style::Line)
                    .color(c)
                    .width(1.5),
            );
        }
    }
    for (j, e) in extra.iter().enumerate() {
        series.push(
            Series::new(Some(&e.label), &e.points, Style::Dashed)
                .color(Rgb::palette(groups.len() + j))
                .width(1.75),
        );
    }
    Panel {
        title: title.to_owned(),
        x,
        y,
        series,
        legend: LegendPos::Auto,
    }
}

/// One ejection-time window in a [`tail_panel`]: the empirical survival function of its sample
/// and the fitted tails.
#[derive(Debug, Clone, PartialEq)]
pub struct TailGroup {
    /// Legend text of the empirical line, e.g. "t = 2–5 ms (412 ejecta)".
    pub label: String,
    /// (x, P(X ≥ x)) of the sample.
    pub survival: Vec<(f64, f64)>,
    /// Fitted tails, evaluated as P(X ≥ x), drawn dashed in the group's colour.
    pub fits: Vec<Curve>,
}

/// A panel of survival functions on log–log axes, one colour per group (ejecta by ejection
/// time): the sample solid, its fitted tails dashed.
pub fn tail_panel(title: &str, x_label: &str, groups: &[TailGroup]) -> Panel {
    let mut series = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let c = Rgb::palette(i);
        series.push(
            Series::new(Some(&g.label), &g.survival, Style::Line)
                .color(c)
                .width(2.0),
        );
        for f in &g.fits {
            series.push(
                Series::new(Some(&f.label), &f.points, Style::Dashed)
                    .color(c)
                    .width(1.5),
            );
        }
    }
    Panel {
        title: title.to_owned(),
        x: Axis::log(x_label),
        y: Axis::log("P(X ≥ x) (dimensionless)"),
        series,
        legend: LegendPos::LowerLeft,
    }
}
