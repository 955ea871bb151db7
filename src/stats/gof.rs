//! Goodness of fit and ranking: the Kolmogorov–Smirnov distance of a (weighted) sample from a
//! fitted cdf, AIC from a log-likelihood, a Pearson χ² of a sample against a fitted distribution
//! on histogram bins, and [`rank_speed_fits`], which fits every candidate speed family by
//! maximum likelihood and ranks them by AIC (smallest first).

use super::distributions::ContinuousDistribution;
use super::fit::FitResult;
use super::mle::{fit_gamma, fit_levy, fit_lognormal, fit_maxwell};
use super::{Result, StatsError};

/// Akaike information criterion 2k − 2 ln L.
pub fn aic(log_likelihood: f64, n_params: usize) -> f64 {
    2.0 * n_params as f64 - 2.0 * log_likelihood
}

/// Kolmogorov–Smirnov distance sup |F_n(x) − F(x)| between the (weighted) empirical cdf of
/// `values` and the cdf of `dist`. Non-finite values are ignored.
pub fn ks_distance(
    values: &[f64],
    weights: Option<&[f64]>,
    dist: &dyn ContinuousDistribution,
) -> f64 {
    let mut pts: Vec<(f64, f64)> = values
        .iter()
        .enumerate()
        .map(|(i, &x)| (x, weights.map_or(1.0, |w| w[i])))
        .filter(|(x, w)| x.is_finite() && *w > 0.0)
        .collect();
    if pts.is_empty() {
        return f64::NAN;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pts.iter().map(|p| p.1).sum();
    let mut below = 0.0;
    let mut d = 0.0f64;
    let mut i = 0;
    while i < pts.len() {
        let x = pts[i].0;
        let mut at = 0.0;
        while i < pts.len() && pts[i].0 == x {
            at += pts[i].1;
            i += 1;
        }
        let f = dist.cdf(x);
        d = d.max((below / total - f).abs());
        below += at;
        d = d.max((below / total - f).abs());
    }
    d
}

/// Pearson χ² of a sample against `dist` on the bins given by `edges`. Weights are rescaled to
/// the effective sample size of the in-range values; the expected count of a bin is that size ×
/// the model probability of the bin relative to the whole range; adjacent bins are merged until
/// each expects at least 5. Returns (χ², dof) with dof = merged bins − 1 − `n_params`.
pub fn chi2_binned(
    values: &[f64],
    weights: Option<&[f64]>,
    dist: &dyn ContinuousDistribution,
    edges: &[f64],
    n_params: usize,
) -> Result<(f64, usize)> {
    if edges.len() < 2 || edges.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(StatsError::Invalid(
            "edges must be increasing, at least 2".into(),
        ));
    }
    let nb = edges.len() - 1;
    let (lo, hi) = (edges[0], edges[nb]);
    let mut obs = vec![0.0; nb];
    let (mut s, mut s2) = (0.0, 0.0);
    for (i, &x) in values.iter().enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        if !(x >= lo && x <= hi && w > 0.0) {
            continue;
        }
        let b = edges
            .partition_point(|&e| e <= x)
            .saturating_sub(1)
            .min(nb - 1);
        obs[b] += w;
        s += w;
        s2 += w * w;
    }
    if s <= 0.0 {
        return Err(StatsError::NotEnoughData(
            "no values inside the bins".into(),
        ));
    }
    let n_eff = s * s / s2;
    obs.iter_mut().for_each(|o| *o *= n_eff / s);
    let mass = dist.cdf(hi) - dist.cdf(lo);
    if !(mass > 0.0) {
        return Err(StatsError::FitFailed(
            "model has no mass on the bins".into(),
        ));
    }
    let exp: Vec<f64> = edges
        .windows(2)
        .map(|w| n_eff * (dist.cdf(w[1]) - dist.cdf(w[0])) / mass)
        .collect();
    let mut merged: Vec<(f64, f64)> = Vec::new();
    let (mut o, mut e) = (0.0, 0.0);
    for i in 0..nb {
        o += obs[i];
        e += exp[i];
        if e >= 5.0 {
            merged.push((o, e));
            o = 0.0;
            e = 0.0;
        }
    }
    if e > 0.0 || o > 0.0 {
        match merged.last_mut() {
            Some(last) => {
                last.0 += o;
                last.1 += e;
            }
            None => merged.push((o, e)),
        }
    }
    if merged.len() < n_params + 2 {
        return Err(StatsError::NotEnoughData(format!(
            "{} bins after merging for {} parameters",
            merged.len(),
            n_params
        )));
    }
    let chi2 = merged
        .iter()
        .map(|(o, e)| if *e > 0.0 { (o - e).powi(2) / e } else { 0.0 })
        .sum();
    Ok((chi2, merged.len() - 1 - n_params))
}

fn set_chi2(r: &mut FitResult, c: Result<(f64, usize)>) {
    if let Ok((chi2, dof)) = c {
        r.gof.chi2 = Some(chi2);
        r.gof.dof = Some(dof);
        r.gof.chi2_per_dof = Some(chi2 / dof.max(1) as f64);
    }
}

/// Fit every candidate speed family — log-normal, gamma, Maxwell and Lévy (location fitted) — by
/// maximum likelihood to a (optionally weighted) speed sample and rank them by AIC, smallest
/// (best) first. Each result carries ln L, AIC, the KS distance and a Pearson χ² on 20
/// equal-count bins of the sample (see [`chi2_binned`]). Families whose fit fails are left out;
/// an error is returned only if all fail.
pub fn rank_speed_fits(values: &[f64], weights: Option<&[f64]>) -> Result<Vec<FitResult>> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let edges: Option<Vec<f64>> = (sorted.len() >= 40).then(|| {
        let nb = 20;
        let mut e: Vec<f64> = (0..=nb)
            .map(|i| sorted[(i * (sorted.len() - 1)) / nb])
            .collect();
        e.dedup();
        e
    });
    let chi2_for = |d: &dyn ContinuousDistribution, k: usize| match &edges {
        Some(e) => chi2_binned(values, weights, d, e, k),
        None => Err(StatsError::NotEnoughData(
            "too few values for χ² bins".into(),
        )),
    };
    let mut out = Vec::new();
    let mut errors = Vec::new();
    match fit_lognormal(values, weights) {
        Ok(mut f) => {
            set_chi2(&mut f.result, chi2_for(&f.dist, 2));
            out.push(f.result);
        }
        Err(e) => errors.push(format!("log-normal: {e}")),
    }
    match fit_gamma(values, weights) {
        Ok(mut f) => {
            set_chi2(&mut f.result, chi2_for(&f.dist, 2));
            out.push(f.result);
        }
        Err(e) => errors.push(format!("gamma: {e}")),
    }
    match fit_maxwell(values, weights) {
        Ok(mut f) => {
            set_chi2(&mut f.result, chi2_for(&f.dist, 1));
            out.push(f.result);
        }
        Err(e) => errors.push(format!("Maxwell: {e}")),
    }
    match fit_levy(values, weights, None) {
        Ok(mut f) => {
            set_chi2(&mut f.result, chi2_for(&f.dist, 2));
            out.push(f.result);
        }
        Err(e) => errors.push(format!("Levy: {e}")),
    }
    if out.is_empty() {
        return Err(StatsError::FitFailed(errors.join("; ")));
    }
    out.sort_by(|a, b| {
        let (x, y) = (
            a.gof.aic.unwrap_or(f64::INFINITY),
            b.gof.aic.unwrap_or(f64::INFINITY),
        );
        x.total_cmp(&y)
    });
    Ok(out)
}
