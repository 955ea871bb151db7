//! The bootstrap by groups: whole groups (e.g. all ejecta of one injection) are resampled with
//! replacement by a seeded `ChaCha8Rng`, any statistic of the resampled groups is recomputed, and
//! the percentile 95% interval and the bootstrap standard error are returned. The result is a
//! deterministic function of the groups, the statistic, the number of resamples and the seed.

use super::{Result, StatsError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A bootstrap summary.
#[derive(Clone, Debug, PartialEq)]
pub struct BootstrapResult {
    /// The statistic on the original groups.
    pub estimate: f64,
    /// Standard deviation of the finite replicates (n − 1 denominator).
    pub std_error: f64,
    /// Lower end of the percentile 95% interval (2.5% quantile of the replicates).
    pub ci_low: f64,
    /// Upper end of the percentile 95% interval (97.5% quantile).
    pub ci_high: f64,
    /// Number of finite replicates used.
    pub n_replicates: usize,
    /// Number of resamples whose statistic was not finite (left out).
    pub n_failed: usize,
    /// The finite replicates, in resampling order.
    pub replicates: Vec<f64>,
}

/// Quantile q of sorted data by linear interpolation between order statistics (NaN when empty).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let f = pos - i as f64;
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Resample `groups` with replacement `n_resamples` times (each resample has as many groups as
/// the original), apply `statistic` to the resampled groups and summarise. The statistic sees
/// references to the drawn groups, in draw order.
pub fn bootstrap_groups<G, F>(
    groups: &[G],
    statistic: F,
    n_resamples: usize,
    seed: u64,
) -> Result<BootstrapResult>
where
    F: Fn(&[&G]) -> f64,
{
    if groups.is_empty() {
        return Err(StatsError::NotEnoughData("no groups to resample".into()));
    }
    if n_resamples < 2 {
        return Err(StatsError::Invalid("need at least 2 resamples".into()));
    }
    let all: Vec<&G> = groups.iter().collect();
    let estimate = statistic(&all);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = groups.len();
    let mut draw: Vec<&G> = Vec::with_capacity(n);
    let mut reps = Vec::with_capacity(n_resamples);
    let mut failed = 0;
    for _ in 0..n_resamples {
        draw.clear();
        draw.extend((0..n).map(|_| &groups[rng.random_range(0..n)]));
        let v = statistic(&draw);
        if v.is_finite() {
            reps.push(v);
        } else {
            failed += 1;
        }
    }
    if reps.len() < 2 {
        return Err(StatsError::FitFailed(
            "fewer than 2 finite replicates".into(),
        ));
    }
    let m = reps.len() as f64;
    let mean = reps.iter().sum::<f64>() / m;
    let var = reps.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0);
    let mut sorted = reps.clone();
    sorted.sort_by(f64::total_cmp);
    Ok(BootstrapResult {
        estimate,
        std_error: var.sqrt(),
        ci_low: quantile(&sorted, 0.025),
        ci_high: quantile(&sorted, 0.975),
        n_replicates: reps.len(),
        n_failed: failed,
        replicates: reps,
    })
}
