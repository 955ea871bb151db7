//! The study's figures from its results: Fig 1 (snapshots of one collision, from a trajectory),
//! Fig 2 (ejection-angle distributions with the exponential fits, log y, one panel per speed),
//! Fig 3 (v* distribution per speed with the log-normal LS fit, the ML fits of the other
//! families and the wind-tunnel log-normal), Fig 4 (ejection angle against speed, (a) rebound,
//! (b) bed ejecta, per speed) and the splash-function overview (bed ejecta per impact and the
//! rebound's restitution at lift-off against impact angle, per speed: the splash function's
//! cells with their bootstrap errors, computed from the injections as `splash splash-function`
//! computes them). With ejection-time windows in the weighted file (`[weighting]
//! time_windows`), also `vstar_time_windows`: per speed, the survival function of each window's
//! v* and v_z* with the fitted power-law tail and the best other family.
//!
//! The results come in as read by `io` (the fits, the weighted distributions, the injection
//! records, a trajectory) with the reference values; this module evaluates the fitted curves
//! and hands the data to the builders of [`figures`].

use super::figures::{self, AngleHistogram, Curve, ErrorLine, ExpFit, TailGroup};
use super::{Disk, Figure, GrainRole};
use crate::inject::InjectionRecord;
use crate::io::analysis_file::{fits_of, StoredFit, TimeWindowSample, WeightedFile};
use crate::io::trajectory_file::Trajectory;
use crate::params::SplashFunctionParams;
use crate::reference::Reference;
use crate::splash_function::{cell_figures, DEFAULT_RESTITUTION};
use crate::stats::tail::family_distribution;
use crate::stats::{ContinuousDistribution, Gamma, Levy, LogNormal, Maxwell};

/// What the study's figures are drawn from.
pub struct StudyResults<'a> {
    /// The fits (from `splash fit`).
    pub fits: &'a [StoredFit],
    /// The weighted distributions (from `splash weight`).
    pub weighted: &'a WeightedFile,
    /// The injections (from `splash inject`).
    pub records: &'a [InjectionRecord],
    /// What the splash-function overview computes its cells with.
    pub splash_function: &'a SplashFunctionParams,
    /// The published and wind-tunnel values drawn beside the results.
    pub reference: &'a Reference,
}

/// Every figure of the study but Fig 1, as (file stem, figure).
pub fn study_figures(r: &StudyResults) -> Vec<(String, Figure)> {
    let mut out = ejection_angle_figures(r);
    out.extend(speed_figures(r));
    if !r.weighted.time_windows.is_empty() {
        let speeds = &r.weighted.speeds;
        out.push((
            "vstar_time_windows".into(),
            time_window_figure(&r.weighted.time_windows, r.fits, |k| {
                speeds.get(k).map_or(f64::NAN, |s| s.speed)
            }),
        ));
    }
    out.extend(angle_speed_figures(r.records));
    let (ejecta_lines, rest_lines) = overview_lines(r.records, r.splash_function);
    out.push((
        "splash_function".into(),
        figures::splash_function(&ejecta_lines, &rest_lines),
    ));
    out
}

fn speed_tag(v: f64) -> String {
    format!("{v}").replace('.', "p")
}

fn find<'a>(fits: &'a [StoredFit], k: usize, pop: &str, name: &str) -> Option<&'a StoredFit> {
    fits.iter()
        .find(|f| f.speed_index == k && f.population == pop && f.name == name)
}

fn curve<D: ContinuousDistribution>(label: String, d: &D, hi: f64) -> Curve {
    let n = 200;
    Curve {
        label,
        points: (1..=n)
            .map(|i| {
                let x = hi * i as f64 / n as f64;
                (x, d.pdf(x))
            })
            .filter(|p| p.1.is_finite())
            .collect(),
    }
}

/// Fig 1 from a trajectory: every frame, 3 per row, in a window of ±3 mm around the
/// launch point and the ejected grains, and the recording height z0 (dashed). Grains are wrapped periodically into the
/// window's x range; a grain whose position is NaN in a frame (taken out of the simulation in
/// single-impact mode) is not drawn in it.
pub fn fig1(tr: &Trajectory) -> Figure {
    let half = 3.0e-3;
    let (l, n) = (tr.box_length, tr.d.len());
    // Centre between the launch point and the ejected grains of the last frame (the last
    // frame with the grain in it: one taken out in single-impact mode is NaN from its
    // crossing on, and not drawn).
    let wrap = |x: f64| x - l * ((x - (tr.x0 - 0.5 * l)) / l).floor();
    let mut xs: Vec<f64> = (0..n)
        .filter(|&i| tr.role[i] == 2)
        .filter_map(|i| {
            (0..tr.t.len())
                .rev()
                .filter_map(|f| tr.x.get(f * n + i).copied())
                .find(|x| x.is_finite())
                .map(wrap)
        })
        .collect();
    xs.push(tr.x0);
    let xc = xs.iter().sum::<f64>() / xs.len() as f64;
    let x_range = (xc - half, xc + half);
    let z_range = (tr.z0 - 3.0e-3, tr.z0 + 2.0e-3);
    let n = tr.d.len();
    let frames =
        tr.t.iter()
            .enumerate()
            .map(|(f, &t)| {
                let grains = (0..n)
                    .filter_map(|i| {
                        let mut x = tr.x[f * n + i];
                        x -= l * ((x - (xc - 0.5 * l)) / l).floor();
                        let z = tr.z[f * n + i];
                        let r = tr.d[i];
                        let inside = x + r > x_range.0
                            && x - r < x_range.1
                            && z + r > z_range.0
                            && z - r < z_range.1;
                        inside.then_some(Disk {
                            x,
                            z,
                            d: tr.d[i],
                            role: match tr.role[i] {
                                1 => GrainRole::Incident,
                                2 => GrainRole::Ejected,
                                _ => GrainRole::Bed,
                            },
                        })
                    })
                    .collect();
                figures::frame_at(t, grains, Some(tr.z0))
            })
            .collect();
    figures::collision_snapshots(frames, x_range, z_range, 3)
}

/// Fig 2: the ejection-angle distributions per speed and all speeds together, with the
/// exponential fits and the published shapes.
fn ejection_angle_figures(r: &StudyResults) -> Vec<(String, Figure)> {
    let mut hists: Vec<AngleHistogram> = r
        .weighted
        .speeds
        .iter()
        .enumerate()
        .filter_map(|(k, s)| {
            let all = s.populations.iter().find(|p| p.population == "all")?;
            let fit = find(r.fits, k, "all", "angle_exp_ls").map(|f| ExpFit {
                a: f.value("A"),
                b: f.value("B"),
                range: (f.attr_f64("range_lo"), f.attr_f64("range_hi")),
            });
            Some(AngleHistogram {
                speed: s.speed,
                edges: all.angle.edges.clone(),
                density: all.angle.density.clone(),
                fit,
                published: None,
            })
        })
        .collect();
    // The published A depend on the histograms' normalisation: draw the published shapes
    // (their B) over 35-180 deg, each scaled to the simulated probability above 35 deg — the
    // wind tunnel's with the mean over speeds, the study's of each speed with that speed's.
    let p35: Vec<f64> = hists
        .iter()
        .map(|h| {
            h.edges
                .windows(2)
                .zip(&h.density)
                .filter(|(e, _)| 0.5 * (e[0] + e[1]) >= 35.0)
                .map(|(e, d)| d * (e[1] - e[0]))
                .sum::<f64>()
        })
        .collect();
    let shape = |b: f64, p: f64| ExpFit {
        a: b * ((-35.0 / b).exp() - (-180.0 / b).exp()) / p.max(1e-12),
        b,
        range: (35.0, 180.0),
    };
    for (h, &p) in hists.iter_mut().zip(&p35) {
        h.published = r.reference.study.table1.row(h.speed).map(|row| Curve {
            label: format!("published shape, B = {} deg", row.b),
            points: shape(row.b, p).points(60),
        });
    }
    let b = r.reference.wind_tunnel.b.value;
    let wt_curve = Curve {
        label: format!("wind tunnel shape, B = {b} deg"),
        points: shape(b, p35.iter().sum::<f64>() / p35.len().max(1) as f64).points(60),
    };
    vec![
        (
            "fig2_ejection_angle".into(),
            figures::ejection_angle_panels(&hists, Some(&wt_curve)),
        ),
        (
            "fig2_ejection_angle_all_speeds".into(),
            figures::ejection_angle_distribution(&hists, Some(&wt_curve)),
        ),
    ]
}

/// The curves of Fig 3 at speed index `k` (speed `speed`) over (0, hi]: the fits, the
/// published shape and the wind tunnel's.
fn speed_curves(r: &StudyResults, k: usize, speed: f64, hi: f64) -> Vec<Curve> {
    let fits = r.fits;
    let mut curves = Vec::new();
    if let Some(f) = find(fits, k, "all", "vstar_lognormal_ls") {
        if let Ok(d) = LogNormal::new(f.value("alpha"), f.value("mu"), f.value("sigma")) {
            curves.push(curve(
                format!("log-normal (LS): μ = {:.3}, σ = {:.3}", d.mu, d.sigma),
                &d,
                hi,
            ));
        }
    }
    let rank = |f: &StoredFit| f.attr_f64("aic_rank");
    if let Some(f) = find(fits, k, "all", "vstar_gamma_ml") {
        if let Ok(d) = Gamma::new(f.value("k"), f.value("theta")) {
            let l = format!("gamma (ML, AIC rank {})", rank(f));
            curves.push(curve(l, &d, hi));
        }
    }
    if let Some(f) = find(fits, k, "all", "vstar_maxwell_ml") {
        if let Ok(d) = Maxwell::new(f.value("a")) {
            let l = format!("Maxwell (ML, AIC rank {})", rank(f));
            curves.push(curve(l, &d, hi));
        }
    }
    if let Some(f) = find(fits, k, "all", "vstar_levy_ml") {
        if let Ok(d) = Levy::new(f.value("mu"), f.value("c")) {
            let l = format!("Lévy (ML, AIC rank {})", rank(f));
            curves.push(curve(l, &d, hi));
        }
    }
    // The published alphas depend on the binning: draw the shapes, area 1.
    if let Some(row) = r.reference.study.table1.row(speed) {
        if let Ok(d) = LogNormal::new(1.0, row.mu, row.sigma) {
            curves.push(curve(
                format!(
                    "published shape: μ = ln {:.2}, σ = {}",
                    row.mu.exp(),
                    row.sigma
                ),
                &d,
                hi,
            ));
        }
    }
    let wt = &r.reference.wind_tunnel;
    if let Ok(d) = LogNormal::new(1.0, wt.mu(), wt.sigma.value) {
        curves.push(curve(
            format!(
                "wind tunnel shape: μ = ln {}, σ = {}",
                wt.exp_mu.value, wt.sigma.value
            ),
            &d,
            hi,
        ));
    }
    curves
}

/// Fig 3: per speed, the v* distribution with its curves, linear and log.
fn speed_figures(r: &StudyResults) -> Vec<(String, Figure)> {
    let mut out = Vec::new();
    for (k, s) in r.weighted.speeds.iter().enumerate() {
        let Some(all) = s.populations.iter().find(|p| p.population == "all") else {
            continue;
        };
        let hi = *all.vstar.edges.last().unwrap_or(&5.0);
        let curves = speed_curves(r, k, s.speed, hi);
        let title = format!("Ejection speed, vᵢ = {} m/s", s.speed);
        for (log, suffix) in [(false, ""), (true, "_log")] {
            out.push((
                format!("fig3_vstar_v{}{suffix}", speed_tag(s.speed)),
                figures::speed_distribution(
                    &title,
                    &all.vstar.edges,
                    &all.vstar.density,
                    &curves,
                    log,
                ),
            ));
        }
    }
    out
}

/// Fig 4: per speed, the ejection angle against the ejection speed of the rebounds and the
/// bed ejecta.
fn angle_speed_figures(records: &[InjectionRecord]) -> Vec<(String, Figure)> {
    crate::inject::speeds(records)
        .into_iter()
        .map(|v| {
            let recs: Vec<_> = records.iter().filter(|r| r.result.speed == v).collect();
            let pts = |reb: bool| -> Vec<(f64, f64)> {
                recs.iter()
                    .flat_map(|r| r.result.ejecta.iter())
                    .filter(|e| e.is_rebound == reb)
                    .map(|e| (e.speed, e.angle))
                    .collect()
            };
            (
                format!("fig4_angle_speed_v{}", speed_tag(v)),
                figures::angle_speed_scatter(&pts(true), &pts(false)),
            )
        })
        .collect()
}

/// The lines of the splash-function overview (`splash_function`): per impact speed, (a) the
/// bed ejecta per impact and (b) the restitution at lift-off (the splash function's default,
/// [`DEFAULT_RESTITUTION`]) against the impact angle, each with its bootstrap error: the
/// splash function's own cells ([`cell_figures`], with the gravity, bootstrap resamples and
/// seed of `p`), so that the overview draws what `splash_function.csv` holds when `p` is what
/// the splash function was computed with.
pub fn overview_lines(
    records: &[InjectionRecord],
    p: &SplashFunctionParams,
) -> (Vec<ErrorLine>, Vec<ErrorLine>) {
    let cells = cell_figures(records, p.gravity, p.bootstrap_resamples, p.seed);
    let mut speeds: Vec<f64> = cells.iter().map(|c| c.speed).collect();
    speeds.dedup();
    let line = |v: f64, fig: &str| {
        let mut l = ErrorLine {
            label: format!("vᵢ = {v} m/s"),
            x: vec![],
            y: vec![],
            err: vec![],
        };
        for c in cells
            .iter()
            .filter(|c| c.speed == v && c.value(fig).is_finite())
        {
            l.x.push(c.angle);
            l.y.push(c.value(fig));
            l.err.push(if c.se(fig).is_finite() {
                c.se(fig)
            } else {
                0.0
            });
        }
        l
    };
    (
        speeds.iter().map(|&v| line(v, "bed_ejecta")).collect(),
        speeds
            .iter()
            .map(|&v| line(v, DEFAULT_RESTITUTION))
            .collect(),
    )
}

/// (x, P(X ≥ x)) of a weighted sample, at most about 300 points.
fn survival_points(xs: &[f64], ws: &[f64]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = xs
        .iter()
        .zip(ws)
        .filter(|(x, w)| x.is_finite() && **x > 0.0 && **w > 0.0)
        .map(|(&x, &w)| (x, w))
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = p.iter().map(|x| x.1).sum();
    let step = p.len().div_ceil(300).max(1);
    let mut above = total;
    let mut out = Vec::new();
    for (i, &(x, w)) in p.iter().enumerate() {
        if i % step == 0 || i + 1 == p.len() {
            out.push((x, above / total));
        }
        above -= w;
    }
    out
}

/// Per speed (rows) the survival functions of v* and v_z* (columns) of every ejection-time
/// window, with the fitted power law above its cut-off and the best other family by AIC.
fn time_window_figure(
    windows: &[TimeWindowSample],
    fits: &[StoredFit],
    speed: impl Fn(usize) -> f64,
) -> Figure {
    let mut ks: Vec<usize> = windows.iter().map(|w| w.speed_index).collect();
    ks.dedup();
    let mut panels = Vec::new();
    for &k in &ks {
        for (var, label) in [
            ("vstar", "v* = vₑ/⟨vₑ⟩ of the window"),
            ("vzstar", "v_z* = v_z/⟨v_z⟩ of the window"),
        ] {
            let groups: Vec<TailGroup> = windows
                .iter()
                .filter(|w| w.speed_index == k)
                .map(|w| tail_group(w, fits, var))
                .collect();
            panels.push(figures::tail_panel(
                &format!("vᵢ = {} m/s, bed ejecta by ejection time", speed(k)),
                label,
                &groups,
            ));
        }
    }
    Figure {
        panel_size: (640, 520),
        // Eight panels: a lighter PNG (the SVG is exact at any size).
        png_scale: 1.25,
        ..Figure::panels(None, 2, panels)
    }
}

/// One window's survival function of `var` ("vstar" or "vzstar") with its fitted tails: the
/// power law above its cut-off and the best other family by AIC.
fn tail_group(w: &TimeWindowSample, fits: &[StoredFit], var: &str) -> TailGroup {
    let ms = |t: f64| format!("{}", (t * 1e4).round() / 10.0);
    let xs = if var == "vstar" {
        &w.v_star
    } else {
        &w.vz_star
    };
    let pop = format!("time_window_{}", w.window);
    let here = fits_of(fits, w.speed_index, &pop, var);
    let best_aic = here
        .iter()
        .map(|f| f.attr_f64("aic"))
        .fold(f64::INFINITY, f64::min);
    let mut curves = Vec::new();
    if let Some(pl) = here.iter().find(|f| f.attr_str("family") == "power law") {
        let (x0, x1) = (pl.attr_f64("x_min"), pl.attr_f64("range_hi"));
        let (a, frac) = (pl.value("alpha"), pl.attr_f64("tail_fraction"));
        curves.push(Curve {
            label: format!(
                "power law α = {a:.2} above {x0:.2} (ΔAIC {:+.1})",
                pl.attr_f64("aic") - best_aic
            ),
            points: (0..=40)
                .map(|i| {
                    let x = x0 * (x1 / x0).powf(i as f64 / 40.0);
                    (x, frac * (x / x0).powf(1.0 - a))
                })
                .collect(),
        });
    }
    let other = here
        .iter()
        .filter(|f| f.attr_str("family") != "power law")
        .min_by(|a, b| a.attr_f64("aic").total_cmp(&b.attr_f64("aic")));
    if let Some((f, d)) = other.and_then(|f| {
        Some((
            f,
            family_distribution(&f.attr_str("family"), |p| f.value(p))?,
        ))
    }) {
        let (x0, x1) = (f.attr_f64("x_min"), f.attr_f64("range_hi"));
        let (frac, s0) = (f.attr_f64("tail_fraction"), d.survival(x0));
        curves.push(Curve {
            label: format!(
                "{} (ΔAIC {:+.1})",
                f.attr_str("family"),
                f.attr_f64("aic") - best_aic
            ),
            points: (0..=40)
                .map(|i| {
                    let x = x0 * (x1 / x0).powf(i as f64 / 40.0);
                    (x, frac * d.survival(x) / s0)
                })
                .filter(|p| p.1 > 0.0 && p.1.is_finite())
                .collect(),
        });
    }
    let t = if w.t_hi.is_finite() {
        format!("t = {}–{} ms", ms(w.t_lo), ms(w.t_hi))
    } else {
        format!("t ≥ {} ms", ms(w.t_lo))
    };
    TailGroup {
        label: format!("{t} ({} ejecta)", xs.len()),
        survival: survival_points(xs, &w.weights),
        fits: curves,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::inject::{Ejectum, InjectionResult, StopReason};

    /// A rebound whose speed at lift-off (0.6, 0.8) differs from its speed at z0 (0.6, 0.7),
    /// after an impact at 2 m/s, 30° whose first contact comes 1 ms after launch.
    fn record(k: u64) -> InjectionRecord {
        let (vx, vz) = (0.6, 0.7);
        InjectionRecord {
            index: k,
            cell: 0,
            k,
            seed: k,
            result: InjectionResult {
                speed: 2.0,
                angle: 30.0,
                x0: 0.0,
                ejecta: vec![Ejectum {
                    grain: 0,
                    d: 2.4e-4,
                    m: 1e-8,
                    is_rebound: true,
                    vx,
                    vz,
                    speed: f64::hypot(vx, vz),
                    angle: f64::atan2(vz, vx).to_degrees(),
                    t: 0.01,
                    x: 0.0,
                    after_rebound: false,
                    height_index: 0,
                    lift_t: 0.005,
                    lift_vx: 0.6,
                    lift_vz: 0.8,
                    t_contact: 0.004,
                    w: 0.0,
                    lift_w: 0.0,
                }],
                other_heights: vec![],
                first_contact: 0.001,
                duration: 0.1,
                steps: 1,
                stop: StopReason::Settled,
            },
        }
    }

    #[test]
    fn the_overview_draws_the_default_restitution_at_lift_off() {
        let cfg = Config::from_toml("", "test").unwrap();
        let rs: Vec<InjectionRecord> = (0..4).map(record).collect();
        let (_, rest) = overview_lines(&rs, &SplashFunctionParams::of(&cfg));
        // |v| at lift-off over |v| at first contact, after the free flight to it.
        let g = cfg.material.gravity;
        let th = 30f64.to_radians();
        let vin = f64::hypot(2.0 * th.cos(), -2.0 * th.sin() - g * 0.001);
        let want = 1.0 / vin;
        assert_eq!(rest.len(), 1);
        let got = rest[0].y[0];
        assert!(
            (got - want).abs() < 1e-12,
            "the overview draws e = {got}, not the restitution at lift-off {want}"
        );
    }
}
