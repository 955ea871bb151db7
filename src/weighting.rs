//! The superposition of impact-angle cells (docs/model.md §7), without files: the normalised
//! weight of each cell of one impact speed, the weight of every ejectum under either
//! normalisation, and the weighted histograms of ejection angle and of v* = vₑ / ⟨vₑ⟩ for one
//! population (all ejecta, the rebound only, bed ejecta only).
//!
//! Weights: cell j of a speed gets wⱼ = f(θⱼ) / Σₖ f(θₖ) over the angles present. With
//! `per_injection` (the default) every ejectum of an injection in cell j weighs wⱼ / Nⱼ, Nⱼ the
//! number of injections of the cell (empty injections count), so the superposition is one of
//! ejecta *per impact*; otherwise it weighs wⱼ / Mⱼ, Mⱼ the cell's ejecta of the population, so
//! each cell's distribution is normalised before weighting. The same function computes the
//! weights of a bootstrap resample from the injections drawn, so resampled cell counts are
//! honoured. ⟨vₑ⟩ is the weighted mean ejection speed of the population itself.
//!
//! [`fast_angle_shares`]: the weighted shares of a population's fast grains (faster than its
//! speed quantile q) in ejection-angle bands, with bootstrap intervals over whole injections.

pub use crate::params::{Bins, WeightFn};
use crate::stats::{Histogram, Normalisation};

/// Which ejecta a distribution is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Population {
    /// Every recorded grain, the rebound included (as the study did).
    All,
    /// The incident grain's rebound only.
    Rebound,
    /// Grains splashed out of the bed only.
    Bed,
}

impl Population {
    /// All three, in file order.
    pub const ALL: [Population; 3] = [Population::All, Population::Rebound, Population::Bed];
    /// "all", "rebound", "bed".
    pub fn as_str(self) -> &'static str {
        match self {
            Population::All => "all",
            Population::Rebound => "rebound",
            Population::Bed => "bed",
        }
    }
    /// Whether an ejectum belongs to the population.
    pub fn holds(self, is_rebound: bool) -> bool {
        match self {
            Population::All => true,
            Population::Rebound => is_rebound,
            Population::Bed => !is_rebound,
        }
    }
}

/// One ejectum as the weighting sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eject {
    /// Ejection angle (deg).
    pub angle: f64,
    /// Ejection speed (m/s).
    pub speed: f64,
    /// The incident grain's rebound?
    pub is_rebound: bool,
}

/// One injection (impact) of one speed: its cell and its ejecta. Injections are the groups of
/// the bootstrap.
#[derive(Clone, Debug, PartialEq)]
pub struct Impact {
    /// Index of the impact-angle cell within the speed (0-based, into the cell weights).
    pub cell: usize,
    /// Its ejecta.
    pub ejecta: Vec<Eject>,
}

/// The normalised weights of the angle cells of one speed (sum 1), or an error naming the cell.
pub fn cell_weights(w: &WeightFn, speed: f64, angles: &[f64]) -> Result<Vec<f64>, String> {
    let raw: Vec<f64> = angles
        .iter()
        .map(|&a| {
            w.raw_weight(speed, a).ok_or_else(|| {
                format!("weighting.table has no weight for impact speed {speed} m/s, angle {a} deg")
            })
        })
        .collect::<Result<_, _>>()?;
    let sum: f64 = raw.iter().sum();
    if sum.is_nan() || sum <= 0.0 {
        return Err(format!(
            "weighting: the weights of speed {speed} m/s add up to {sum}; need a positive total"
        ));
    }
    Ok(raw.iter().map(|v| v / sum).collect())
}

/// The weighted ejecta of `pop` among `impacts`: (angle, speed, weight) for every ejectum.
pub fn weigh(
    impacts: &[&Impact],
    cell_w: &[f64],
    per_injection: bool,
    pop: Population,
) -> Vec<(f64, f64, f64)> {
    let mut n = vec![0usize; cell_w.len()];
    for i in impacts {
        n[i.cell] += if per_injection {
            1
        } else {
            i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)).count()
        };
    }
    let mut out = Vec::new();
    for i in impacts {
        let w = cell_w[i.cell] / n[i.cell].max(1) as f64;
        for e in i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)) {
            out.push((e.angle, e.speed, w));
        }
    }
    out
}

/// The bed ejecta of `impacts` that crossed z0 in the ejection-time window [lo, hi):
/// `times[i][j]` is ejectum j of impact i's time since the incident grain's first contact (s;
/// NaN, never in a window, if it never touched). Weighted as [`weigh`] weighs the population
/// `Bed` restricted to the window (so without `per_injection` each cell's window sample is
/// normalised). Returns (speed, vertical speed, weight) per ejectum; the vertical speed is
/// speed × sin(angle), the angle being atan2(v_z, v_x).
pub fn in_time_window(
    impacts: &[Impact],
    times: &[Vec<f64>],
    cell_w: &[f64],
    per_injection: bool,
    (lo, hi): (f64, f64),
) -> Vec<(f64, f64, f64)> {
    let kept: Vec<Impact> = impacts
        .iter()
        .zip(times)
        .map(|(i, t)| Impact {
            cell: i.cell,
            ejecta: i
                .ejecta
                .iter()
                .zip(t)
                .filter(|(e, &t)| !e.is_rebound && t >= lo && t < hi)
                .map(|(e, _)| *e)
                .collect(),
        })
        .collect();
    let refs: Vec<&Impact> = kept.iter().collect();
    weigh(&refs, cell_w, per_injection, Population::Bed)
        .into_iter()
        .map(|(a, v, w)| (v, v * a.to_radians().sin(), w))
        .collect()
}

/// The weight and v* of every ejectum of `impacts` in the population "all" (what the weighted
/// file stores per ejectum): impacts in order, each impact's ejecta in order.
pub fn all_samples(
    impacts: &[Impact],
    cell_w: &[f64],
    per_injection: bool,
) -> (Vec<f64>, Vec<f64>) {
    let refs: Vec<&Impact> = impacts.iter().collect();
    let smp = weigh(&refs, cell_w, per_injection, Population::All);
    let mean = mean_speed(&smp);
    smp.iter().map(|&(_, v, w)| (w, v / mean)).unzip()
}

/// The figures of one population at one speed that are not fits: ejecta per impact (cell
/// j's mean count Mⱼ / Nⱼ weighted by wⱼ, whatever `per_injection` says), the weighted mean
/// ejection speed (m/s) and the weighted fraction leaving backward (θₑ > 90°), both with the
/// configured weighting, as the histograms use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Weighted ejecta of the population per impact.
    pub per_impact: f64,
    /// Weighted mean ejection speed (m/s).
    pub mean_speed: f64,
    /// Weighted fraction with θₑ > 90° (against the incident grain's horizontal motion).
    pub backward_fraction: f64,
}

/// [`Figures`] of `pop` among `impacts`, given `s`, the population's weighted sample as
/// [`weigh`] makes it with the configured `per_injection`, and `mean`, its [`mean_speed`]
/// (both already at hand wherever the histograms are made).
pub fn figures(
    impacts: &[&Impact],
    cell_w: &[f64],
    pop: Population,
    s: &[(f64, f64, f64)],
    mean: f64,
) -> Figures {
    // Cells without an impact (possible in a bootstrap resample) drop out, and the weights of
    // the cells present are renormalised.
    let mut n = vec![0usize; cell_w.len()];
    for i in impacts {
        n[i.cell] += 1;
    }
    let w_present: f64 = cell_w
        .iter()
        .zip(&n)
        .filter(|x| *x.1 > 0)
        .map(|x| x.0)
        .sum();
    // Each ejectum weighs w_j / N_j (per injection), summed in the order `weigh` lists them.
    let mut per_impact = 0.0;
    for i in impacts {
        let w = cell_w[i.cell] / n[i.cell] as f64;
        for _ in i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)) {
            per_impact += w;
        }
    }
    let (sw, sb) = s.iter().fold((0.0, 0.0), |(a, b), &(th, _, w)| {
        (a + w, b + if th > 90.0 { w } else { 0.0 })
    });
    Figures {
        per_impact: per_impact / w_present,
        mean_speed: mean,
        backward_fraction: if sw > 0.0 { sb / sw } else { f64::NAN },
    }
}

/// Weighted mean of the speeds (NaN without weight).
pub fn mean_speed(s: &[(f64, f64, f64)]) -> f64 {
    let (sw, swv) = s
        .iter()
        .fold((0.0, 0.0), |(a, b), &(_, v, w)| (a + w, b + w * v));
    if sw > 0.0 {
        swv / sw
    } else {
        f64::NAN
    }
}

/// The weighted distributions of one population at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct Distributions {
    /// Ejection-angle histogram (deg), weighted counts.
    pub angle: Histogram,
    /// v* histogram, weighted counts.
    pub vstar: Histogram,
    /// Weighted mean ejection speed ⟨vₑ⟩ (m/s).
    pub mean_speed: f64,
    /// Angles (deg) of the ejecta.
    pub angles: Vec<f64>,
    /// v* of the ejecta.
    pub vstars: Vec<f64>,
    /// Weights of the ejecta.
    pub weights: Vec<f64>,
}

/// Histograms of angle and v* on the bins `w` for the weighted sample `s`.
pub fn distributions(w: &Bins, s: &[(f64, f64, f64)]) -> Distributions {
    let na = (w.angle_max / w.angle_bin_width).round().max(1.0) as usize;
    let nv = (w.vstar_max / w.vstar_bin_width).round().max(1.0) as usize;
    let mut angle = Histogram::uniform(0.0, w.angle_max, na).expect("validated bins");
    let mut vstar = Histogram::uniform(0.0, w.vstar_max, nv).expect("validated bins");
    let mean = mean_speed(s);
    let angles: Vec<f64> = s.iter().map(|x| x.0).collect();
    let vstars: Vec<f64> = s.iter().map(|x| x.1 / mean).collect();
    let weights: Vec<f64> = s.iter().map(|x| x.2).collect();
    for i in 0..s.len() {
        angle.fill_weighted(angles[i], weights[i]);
        vstar.fill_weighted(vstars[i], weights[i]);
    }
    Distributions {
        angle,
        vstar,
        mean_speed: mean,
        angles,
        vstars,
        weights,
    }
}

/// An ejection-angle band [lo, hi) in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleBand {
    /// Lower end (deg), included.
    pub lo: f64,
    /// Upper end (deg), excluded.
    pub hi: f64,
}

/// The weighted shares of a population's fast grains in ejection-angle bands, against a speed
/// cut relative to the population (docs/reproduction.md §3, the paper's Fig. 4 statement).
/// Indices: `[band][quantile]`.
#[derive(Clone, Debug, PartialEq)]
pub struct FastShares {
    /// The speed quantiles q (0 ≤ q < 1): the fast grains are those faster than the
    /// population's weighted speed quantile q (q = 0: every grain).
    pub quantiles: Vec<f64>,
    /// The bands.
    pub bands: Vec<AngleBand>,
    /// The speed cut (m/s) at each quantile on the whole sample (0 for q = 0).
    pub speed_cut: Vec<f64>,
    /// Ejecta (not weighted) faster than the cut.
    pub n_fast: Vec<usize>,
    /// The weighted share of the fast grains with lo ≤ θe < hi.
    pub share: Vec<Vec<f64>>,
    /// Bootstrap standard error of the share (resampled whole injections).
    pub boot_se: Vec<Vec<f64>>,
    /// Lower end of the bootstrap 95 % percentile interval.
    pub ci_low: Vec<Vec<f64>>,
    /// Upper end of the bootstrap 95 % percentile interval.
    pub ci_high: Vec<Vec<f64>>,
    /// Bootstrap resamples.
    pub n_resamples: usize,
}

/// The shares of [`FastShares`] for one weighted sample `s` (angle, speed, weight), as
/// [`weigh`] makes it: (speed cut, fast ejecta, `share[band][quantile]`). The cut of quantile
/// q > 0 is the smallest speed whose cumulative weight reaches q × the total; the fast grains
/// are those strictly faster. Shares are NaN where no grain is fast.
pub fn fast_shares(
    s: &[(f64, f64, f64)],
    bands: &[AngleBand],
    quantiles: &[f64],
) -> (Vec<f64>, Vec<usize>, Vec<Vec<f64>>) {
    let mut by_speed: Vec<&(f64, f64, f64)> = s.iter().collect();
    by_speed.sort_by(|a, b| a.1.total_cmp(&b.1));
    let total: f64 = by_speed.iter().map(|x| x.2).sum();
    let mut cuts = Vec::with_capacity(quantiles.len());
    let mut n_fast = Vec::with_capacity(quantiles.len());
    let mut share = vec![Vec::with_capacity(quantiles.len()); bands.len()];
    for &q in quantiles {
        // First index of the fast grains.
        let (cut, first) = if q <= 0.0 || by_speed.is_empty() {
            (0.0, 0)
        } else {
            let mut cum = 0.0;
            let mut i = 0;
            while i + 1 < by_speed.len() {
                cum += by_speed[i].2;
                if cum >= q * total {
                    break;
                }
                i += 1;
            }
            let cut = by_speed[i].1;
            let mut first = i + 1;
            while first < by_speed.len() && by_speed[first].1 <= cut {
                first += 1;
            }
            (cut, first)
        };
        let fast = &by_speed[first..];
        let w: f64 = fast.iter().map(|x| x.2).sum();
        cuts.push(cut);
        n_fast.push(fast.len());
        for (b, band) in bands.iter().enumerate() {
            // A fold from +0 (an empty f64 sum is -0).
            let in_band = fast
                .iter()
                .filter(|x| x.0 >= band.lo && x.0 < band.hi)
                .fold(0.0, |a, x| a + x.2);
            share[b].push(if w > 0.0 { in_band / w } else { f64::NAN });
        }
    }
    (cuts, n_fast, share)
}

/// The weighted shares of the fast grains of `pop` among `impacts` (cell weights `cell_w`,
/// [`weigh`] with `per_injection`) in each of `bands`, for each speed quantile of
/// `quantiles`, with bootstrap intervals from `n_resamples` resamples of whole injections
/// (seeded by `seed`; every resample reweighs the cells drawn and recomputes its own speed
/// cut). An error names a quantile outside [0, 1) or an empty band.
#[allow(clippy::too_many_arguments)]
pub fn fast_angle_shares(
    impacts: &[Impact],
    cell_w: &[f64],
    per_injection: bool,
    pop: Population,
    bands: &[AngleBand],
    quantiles: &[f64],
    n_resamples: usize,
    seed: u64,
) -> Result<FastShares, String> {
    if let Some(q) = quantiles.iter().find(|q| !(**q >= 0.0 && **q < 1.0)) {
        return Err(format!(
            "speed quantile {q}: a quantile must lie in [0, 1) (0: every grain)"
        ));
    }
    if let Some(b) = bands
        .iter()
        .find(|b| b.lo.partial_cmp(&b.hi) != Some(std::cmp::Ordering::Less))
    {
        return Err(format!(
            "ejection-angle band [{}, {}) deg is empty: give lo < hi",
            b.lo, b.hi
        ));
    }
    let refs: Vec<&Impact> = impacts.iter().collect();
    let (speed_cut, n_fast, share) =
        fast_shares(&weigh(&refs, cell_w, per_injection, pop), bands, quantiles);
    let reps: std::cell::RefCell<Vec<Vec<Vec<f64>>>> = std::cell::RefCell::new(Vec::new());
    if !impacts.is_empty() && n_resamples >= 2 {
        let _ = crate::stats::bootstrap_groups(
            impacts,
            |draw: &[&Impact]| {
                let s = weigh(draw, cell_w, per_injection, pop);
                reps.borrow_mut().push(fast_shares(&s, bands, quantiles).2);
                0.0
            },
            n_resamples,
            seed,
        );
    }
    let reps = reps.into_inner();
    // The first call of the statistic is the estimate on the original injections.
    let reps = &reps[1.min(reps.len())..];
    let nb = bands.len();
    let nq = quantiles.len();
    let (mut boot_se, mut ci_low, mut ci_high) = (
        vec![vec![f64::NAN; nq]; nb],
        vec![vec![f64::NAN; nq]; nb],
        vec![vec![f64::NAN; nq]; nb],
    );
    for b in 0..nb {
        for k in 0..nq {
            let mut v: Vec<f64> = reps
                .iter()
                .map(|r| r[b][k])
                .filter(|x| x.is_finite())
                .collect();
            if v.len() < 2 {
                continue;
            }
            v.sort_by(f64::total_cmp);
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            boot_se[b][k] = var.sqrt();
            ci_low[b][k] = crate::stats::bootstrap::quantile(&v, 0.025);
            ci_high[b][k] = crate::stats::bootstrap::quantile(&v, 0.975);
        }
    }
    Ok(FastShares {
        quantiles: quantiles.to_vec(),
        bands: bands.to_vec(),
        speed_cut,
        n_fast,
        share,
        boot_se,
        ci_low,
        ci_high,
        n_resamples,
    })
}

/// The stored name of the angle histogram's density normalisation.
pub const ANGLE_NORMALISATION: &str = "probability per degree (density over [0, angle_max])";
/// The stored name of the v* histogram's density normalisation.
pub const VSTAR_NORMALISATION: &str = "probability per unit v* (density over [0, vstar_max])";
/// The normalisation the histograms are fitted and drawn in.
pub const NORM: Normalisation = Normalisation::Density;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Weighting;

    /// The two histograms have the same normalised bins.
    fn assert_same(a: &crate::stats::histogram::Histogram, b: &crate::stats::histogram::Histogram) {
        let (na, nb) = (a.normalised(NORM), b.normalised(NORM));
        // Bin by bin: as many bins on both sides (a zip would stop at the shorter), some.
        assert!(
            !na.is_empty() && na.len() == nb.len(),
            "{} vs {} bins",
            na.len(),
            nb.len()
        );
        for (x, y) in na.iter().zip(&nb) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }
    use crate::config::{WeightKind, WeightTable};

    fn impacts() -> Vec<Impact> {
        let mut v = Vec::new();
        let mut x = 0.37f64;
        for k in 0..30 {
            let cell = k % 3;
            let n = (k * 7) % 5;
            let ejecta = (0..n)
                .map(|j| {
                    x = (x * 97.13 + 0.29).fract();
                    Eject {
                        angle: 10.0 + 150.0 * x,
                        speed: 0.1 + x + 0.1 * cell as f64,
                        is_rebound: j == 0,
                    }
                })
                .collect();
            v.push(Impact { cell, ejecta });
        }
        v
    }

    /// [`figures`] with the sample made as the fit stage makes it.
    fn fig(impacts: &[&Impact], cw: &[f64], per_injection: bool, pop: Population) -> Figures {
        let s = weigh(impacts, cw, per_injection, pop);
        figures(impacts, cw, pop, &s, mean_speed(&s))
    }

    #[test]
    fn figures_are_the_weighted_counts_speeds_and_backward_share() {
        let e = |angle: f64, speed: f64, is_rebound: bool| Eject {
            angle,
            speed,
            is_rebound,
        };
        // Cell 0 (weight 0.25): two impacts with 1 and 3 bed ejecta; cell 1 (weight 0.75):
        // one impact with 2 bed ejecta, one of them backward, and a rebound.
        let imp = [
            Impact {
                cell: 0,
                ejecta: vec![e(40.0, 1.0, false)],
            },
            Impact {
                cell: 0,
                ejecta: vec![
                    e(50.0, 1.0, false),
                    e(60.0, 1.0, false),
                    e(70.0, 1.0, false),
                ],
            },
            Impact {
                cell: 1,
                ejecta: vec![
                    e(20.0, 4.0, true),
                    e(120.0, 2.0, false),
                    e(80.0, 2.0, false),
                ],
            },
        ];
        let refs: Vec<&Impact> = imp.iter().collect();
        let cw = [0.25, 0.75];
        let f = fig(&refs, &cw, true, Population::Bed);
        // 0.25 x (1 + 3) / 2 + 0.75 x 2 / 1
        assert!((f.per_impact - 2.0).abs() < 1e-15, "{f:?}");
        // Weights: 0.125 for each of cell 0's four, 0.75 for each of cell 1's two.
        assert!(
            (f.mean_speed - (0.5 * 1.0 + 1.5 * 2.0) / 2.0).abs() < 1e-15,
            "{f:?}"
        );
        assert!((f.backward_fraction - 0.75 / 2.0).abs() < 1e-15, "{f:?}");
        // Per cell: each cell's bed ejecta weigh w_j / M_j; the count per impact does not change.
        let g = fig(&refs, &cw, false, Population::Bed);
        assert!((g.per_impact - 2.0).abs() < 1e-15);
        assert!(
            (g.mean_speed - (0.25 * 1.0 + 0.75 * 2.0)).abs() < 1e-15,
            "{g:?}"
        );
        assert!((g.backward_fraction - 0.375).abs() < 1e-15, "{g:?}");
        // Without cell 1's impact, cell 0 alone: its own mean, 2.
        let only0: Vec<&Impact> = imp.iter().filter(|i| i.cell == 0).collect();
        assert!((fig(&only0, &cw, true, Population::Bed).per_impact - 2.0).abs() < 1e-15);
        let r = fig(&refs, &cw, true, Population::Rebound);
        assert!((r.per_impact - 0.75).abs() < 1e-15 && r.mean_speed == 4.0);
        assert_eq!(r.backward_fraction, 0.0);
    }

    #[test]
    fn single_cell_equals_that_cells_histogram() {
        let w = Weighting::default();
        let all = impacts();
        let one: Vec<&Impact> = all.iter().filter(|i| i.cell == 1).collect();
        let cw = cell_weights(&WeightFn::of(&w), 2.0, &[40.0]).unwrap();
        let re: Vec<Impact> = one
            .iter()
            .map(|i| Impact {
                cell: 0,
                ejecta: i.ejecta.clone(),
            })
            .collect();
        let refs: Vec<&Impact> = re.iter().collect();
        let d = distributions(&Bins::of(&w), &weigh(&refs, &cw, true, Population::All));
        let raw: Vec<(f64, f64, f64)> = one
            .iter()
            .flat_map(|i| i.ejecta.iter().map(|e| (e.angle, e.speed, 1.0)))
            .collect();
        let r = distributions(&Bins::of(&w), &raw);
        assert_same(&d.angle, &r.angle);
        assert_same(&d.vstar, &r.vstar);
    }

    #[test]
    fn uniform_weights_equal_the_pooled_histogram() {
        // Equal weights and equal injections per cell: per-injection weighting is pooling.
        let w = Weighting {
            kind: WeightKind::Table,
            table: WeightTable {
                speeds: vec![2.0],
                angles: vec![10.0, 20.0, 30.0],
                weights: vec![vec![3.0, 3.0, 3.0]],
            },
            ..Weighting::default()
        };
        let all = impacts();
        let refs: Vec<&Impact> = all.iter().collect();
        let cw = cell_weights(&WeightFn::of(&w), 2.0, &[10.0, 20.0, 30.0]).unwrap();
        let d = distributions(&Bins::of(&w), &weigh(&refs, &cw, true, Population::Bed));
        let raw: Vec<(f64, f64, f64)> = all
            .iter()
            .flat_map(|i| i.ejecta.iter().filter(|e| !e.is_rebound))
            .map(|e| (e.angle, e.speed, 1.0))
            .collect();
        let r = distributions(&Bins::of(&w), &raw);
        assert!((d.mean_speed - r.mean_speed).abs() < 1e-12);
        assert_same(&d.angle, &r.angle);
    }

    #[test]
    fn independent_joint_table_equals_the_product_form() {
        let angles = [10.0, 20.0, 30.0];
        let speeds = [1.5, 2.0];
        let expo = Weighting::default();
        let g = [0.3, 2.5];
        let table = Weighting {
            kind: WeightKind::Table,
            table: WeightTable {
                speeds: speeds.to_vec(),
                angles: angles.to_vec(),
                weights: g
                    .iter()
                    .map(|gs| {
                        angles
                            .iter()
                            .map(|&a| gs * (-a / 36.3f64).exp() / 7.4)
                            .collect()
                    })
                    .collect(),
            },
            ..Weighting::default()
        };
        let all = impacts();
        let refs: Vec<&Impact> = all.iter().collect();
        for &s in &speeds {
            let a = cell_weights(&WeightFn::of(&expo), s, &angles).unwrap();
            let b = cell_weights(&WeightFn::of(&table), s, &angles).unwrap();
            assert_eq!((a.len(), b.len()), (angles.len(), angles.len()));
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-14);
            }
            for per in [true, false] {
                let da = distributions(&Bins::of(&expo), &weigh(&refs, &a, per, Population::All));
                let db = distributions(&Bins::of(&table), &weigh(&refs, &b, per, Population::All));
                assert_eq!(da.angle.counts().len(), db.angle.counts().len());
                assert!(da.angle.total_weight() > 0.0);
                for (x, y) in da.angle.counts().iter().zip(db.angle.counts()) {
                    assert!((x - y).abs() < 1e-12);
                }
            }
        }
        assert!(cell_weights(&WeightFn::of(&table), 3.0, &angles)
            .unwrap_err()
            .contains("weighting.table"));
    }
}
