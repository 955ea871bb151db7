//! The weighted shares of a population's fast grains (faster than its speed quantile q) in
//! ejection-angle bands, with bootstrap intervals over whole injections.

use super::{weigh, Impact, Population, WeightedEject};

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

/// The shares of one weighted sample, per quantile: the speed cut, the fast ejecta and their
/// share in each band.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleShares {
    /// The speed cut (m/s) at each quantile (0 for q = 0).
    pub speed_cut: Vec<f64>,
    /// Ejecta (not weighted) faster than the cut, per quantile.
    pub n_fast: Vec<usize>,
    /// The weighted share of the fast grains in each band: `share[band][quantile]`.
    pub share: Vec<Vec<f64>>,
}

/// The shares of [`FastShares`] for one weighted sample `s`, as [`weigh`] makes it. The cut of
/// quantile q > 0 is the smallest speed whose cumulative weight reaches q × the total; the fast
/// grains are those strictly faster. Shares are NaN where no grain is fast.
pub fn fast_shares(s: &[WeightedEject], bands: &[AngleBand], quantiles: &[f64]) -> SampleShares {
    let mut by_speed: Vec<&WeightedEject> = s.iter().collect();
    by_speed.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    let total: f64 = by_speed.iter().map(|x| x.weight).sum();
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
                cum += by_speed[i].weight;
                if cum >= q * total {
                    break;
                }
                i += 1;
            }
            let cut = by_speed[i].speed;
            let mut first = i + 1;
            while first < by_speed.len() && by_speed[first].speed <= cut {
                first += 1;
            }
            (cut, first)
        };
        let fast = &by_speed[first..];
        let w: f64 = fast.iter().map(|x| x.weight).sum();
        cuts.push(cut);
        n_fast.push(fast.len());
        for (b, band) in bands.iter().enumerate() {
            // A fold from +0 (an empty f64 sum is -0).
            let in_band = fast
                .iter()
                .filter(|x| x.angle >= band.lo && x.angle < band.hi)
                .fold(0.0, |a, x| a + x.weight);
            share[b].push(if w > 0.0 { in_band / w } else { f64::NAN });
        }
    }
    SampleShares {
        speed_cut: cuts,
        n_fast,
        share,
    }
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
    let estimate = fast_shares(&weigh(&refs, cell_w, per_injection, pop), bands, quantiles);
    let reps: std::cell::RefCell<Vec<Vec<Vec<f64>>>> = std::cell::RefCell::new(Vec::new());
    if !impacts.is_empty() && n_resamples >= 2 {
        let _ = crate::stats::bootstrap_groups(
            impacts,
            |draw: &[&Impact]| {
                let s = weigh(draw, cell_w, per_injection, pop);
                reps.borrow_mut()
                    .push(fast_shares(&s, bands, quantiles).share);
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
        speed_cut: estimate.speed_cut,
        n_fast: estimate.n_fast,
        share: estimate.share,
        boot_se,
        ci_low,
        ci_high,
        n_resamples,
    })
}
