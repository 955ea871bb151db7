//! Maximum-likelihood fits on raw samples, optionally weighted: the truncated exponential in
//! angle on [lo, hi] (B by a 1-D root of the mean equation; A follows from normalisation and is
//! reported as a derived parameter), the log-normal (closed form), the gamma (Newton on the
//! shape), the Maxwell (closed form) and the Lévy (scale in closed form for a given location;
//! the location fixed or fitted by profiling).
//!
//! Weights: the log-likelihood is Σ w_i ln f(x_i) with the weights rescaled to sum to the Kish
//! effective sample size n_eff = (Σw)²/Σw², so that standard errors — from the inverse of the
//! observed information, a central-difference Hessian of −ln L at the estimate — and AIC have
//! their unweighted meaning for unit weights and a sensible one otherwise.

use super::distributions::{
    ContinuousDistribution, Gamma, Levy, LogNormal, Maxwell, TruncatedExponential,
};
use super::fit::{
    covariance_from_nll, covariance_from_nll_steps, maximise_1d, params_from, trigamma, FitMethod,
    FitParameter, FitResult, Fitted, GoodnessOfFit,
};
use super::gof::{aic, ks_distance};
use super::{Result, StatsError};
use statrs::function::gamma::digamma;

/// Values kept for a fit with their rescaled weights.
struct Prepared {
    xs: Vec<f64>,
    ws: Vec<f64>,
    n_eff: f64,
    weighted: bool,
}

impl Prepared {
    fn n(&self) -> f64 {
        self.n_eff
    }
    fn wsum<F: Fn(f64) -> f64>(&self, f: F) -> f64 {
        self.xs.iter().zip(&self.ws).map(|(&x, &w)| w * f(x)).sum()
    }
    fn mean<F: Fn(f64) -> f64>(&self, f: F) -> f64 {
        self.wsum(f) / self.n_eff
    }
    fn range(&self) -> (f64, f64) {
        self.xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    }
}

fn prepare<F: Fn(f64) -> bool>(
    values: &[f64],
    weights: Option<&[f64]>,
    keep: F,
    min_n: usize,
) -> Result<Prepared> {
    if let Some(w) = weights {
        if w.len() != values.len() {
            return Err(StatsError::Invalid(format!(
                "{} values but {} weights",
                values.len(),
                w.len()
            )));
        }
        if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(StatsError::Invalid(
                "weights must be finite and >= 0".into(),
            ));
        }
    }
    let mut xs = Vec::new();
    let mut ws = Vec::new();
    for (i, &x) in values.iter().enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        if x.is_finite() && keep(x) && w > 0.0 {
            xs.push(x);
            ws.push(w);
        }
    }
    if xs.len() < min_n {
        return Err(StatsError::NotEnoughData(format!(
            "{} usable values, need at least {min_n}",
            xs.len()
        )));
    }
    let s: f64 = ws.iter().sum();
    let s2: f64 = ws.iter().map(|w| w * w).sum();
    let n_eff = s * s / s2;
    ws.iter_mut().for_each(|w| *w *= n_eff / s);
    Ok(Prepared {
        xs,
        ws,
        n_eff,
        weighted: weights.is_some(),
    })
}

#[allow(clippy::too_many_arguments)]
fn finish<D: ContinuousDistribution>(
    dist: D,
    family: &str,
    names: &[&str],
    values: &[f64],
    cov: Vec<Vec<f64>>,
    data: &Prepared,
    range: (f64, f64),
) -> Fitted<D> {
    let ll = data.wsum(|x| dist.ln_pdf(x));
    let k = values.len();
    let ks = ks_distance(&data.xs, Some(&data.ws), &dist);
    let result = FitResult {
        family: family.to_string(),
        method: FitMethod::MaximumLikelihood,
        params: params_from(names, values, &cov),
        n_free: k,
        covariance: cov,
        gof: GoodnessOfFit {
            log_likelihood: Some(ll),
            aic: Some(aic(ll, k)),
            ks_distance: Some(ks),
            ..GoodnessOfFit::default()
        },
        n_used: data.xs.len(),
        n_effective: data.n_eff,
        range,
        normalisation: None,
        weighting: if data.weighted {
            "sample weights (rescaled to effective sample size)".into()
        } else {
            "unit weights".into()
        },
    };
    Fitted { dist, result }
}

/// ML fit of the exponential exp(−θ/B) truncated to [lo, hi] (hi may be +∞); values outside the
/// range are not used. Parameters: B (free) and A = B (e^{−lo/B} − e^{−hi/B}) (derived), so that
/// (1/A) exp(−θ/B) integrates to 1 on [lo, hi].
pub fn fit_truncated_exponential(
    values: &[f64],
    weights: Option<&[f64]>,
    lo: f64,
    hi: f64,
) -> Result<Fitted<TruncatedExponential>> {
    TruncatedExponential::new(1.0, lo, hi)?;
    let data = prepare(values, weights, |x| x >= lo && x <= hi, 2)?;
    let target = data.mean(|x| x) - lo;
    let l = hi - lo;
    // Mean above lo of the truncated exponential with scale B: B − L / (e^{L/B} − 1).
    let shifted_mean = |b: f64| {
        if l.is_infinite() {
            b
        } else {
            b - l / (l / b).exp_m1()
        }
    };
    if !(target > 0.0) || (l.is_finite() && target >= 0.5 * l) {
        return Err(StatsError::FitFailed(format!(
            "sample mean {:.4} above lo is outside (0, L/2) of range [{lo}, {hi}]: no finite B",
            target
        )));
    }
    let b = if l.is_infinite() {
        target
    } else {
        let (mut a, mut c) = (target, 2.0 * target);
        while shifted_mean(c) < target {
            c *= 2.0;
            if c > 1e12 * target {
                return Err(StatsError::FitFailed("no finite B".into()));
            }
        }
        for _ in 0..200 {
            let m = 0.5 * (a + c);
            if shifted_mean(m) < target {
                a = m;
            } else {
                c = m;
            }
            if c - a <= 1e-14 * c {
                break;
            }
        }
        0.5 * (a + c)
    };
    let n = data.n();
    let sum_shift = data.wsum(|x| x - lo);
    let nll = |p: &[f64]| {
        let b = p[0];
        if !(b > 0.0) {
            return f64::INFINITY;
        }
        let ln_norm = if l.is_infinite() {
            b.ln()
        } else {
            (b * -(-l / b).exp_m1()).ln()
        };
        sum_shift / b + n * ln_norm
    };
    let cov = covariance_from_nll(&nll, &[b])?;
    let dist = TruncatedExponential::new(b, lo, hi)?;
    let mut fitted = finish(
        dist,
        "truncated exponential",
        &["B"],
        &[b],
        cov,
        &data,
        (lo, hi),
    );
    // Derived amplitude A and its delta-method error.
    let a_of = |b: f64| TruncatedExponential { b, lo, hi }.a();
    let h = 1e-6 * b;
    let da = (a_of(b + h) - a_of(b - h)) / (2.0 * h);
    let se_b = fitted.result.params[0].std_error;
    fitted.result.params.push(FitParameter {
        name: "A".into(),
        value: dist.a(),
        std_error: (da * se_b).abs(),
        derived: true,
    });
    Ok(fitted)
}

/// ML fit of the log-normal density (alpha = 1): μ = mean of ln x, σ² = mean of (ln x − μ)².
/// Values ≤ 0 are not used.
pub fn fit_lognormal(values: &[f64], weights: Option<&[f64]>) -> Result<Fitted<LogNormal>> {
    let data = prepare(values, weights, |x| x > 0.0, 2)?;
    let mu = data.mean(|x| x.ln());
    let sigma = data.mean(|x| (x.ln() - mu).powi(2)).sqrt();
    let dist = LogNormal::density(mu, sigma)?;
    let nll = |p: &[f64]| {
        if !(p[1] > 0.0) {
            return f64::INFINITY;
        }
        let d = LogNormal {
            alpha: 1.0,
            mu: p[0],
            sigma: p[1],
        };
        -data.wsum(|x| d.ln_pdf(x))
    };
    let cov = covariance_from_nll(&nll, &[mu, sigma])?;
    let range = data.range();
    Ok(finish(
        dist,
        "log-normal",
        &["mu", "sigma"],
        &[mu, sigma],
        cov,
        &data,
        range,
    ))
}

/// ML fit of the gamma density: Newton on ln k − ψ(k) = ln(mean x) − mean(ln x), then
/// θ = mean x / k. Values ≤ 0 are not used.
pub fn fit_gamma(values: &[f64], weights: Option<&[f64]>) -> Result<Fitted<Gamma>> {
    let data = prepare(values, weights, |x| x > 0.0, 2)?;
    let mean = data.mean(|x| x);
    let s = mean.ln() - data.mean(|x| x.ln());
    if !(s > 0.0) {
        return Err(StatsError::FitFailed(
            "all values equal: no gamma fit".into(),
        ));
    }
    let mut k = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    for _ in 0..100 {
        let f = k.ln() - digamma(k) - s;
        let df = 1.0 / k - trigamma(k);
        let next = k - f / df;
        let next = if next > 0.0 { next } else { 0.5 * k };
        let done = (next - k).abs() <= 1e-13 * k;
        k = next;
        if done {
            break;
        }
    }
    let theta = mean / k;
    let dist = Gamma::new(k, theta)?;
    let nll = |p: &[f64]| {
        if !(p[0] > 0.0 && p[1] > 0.0) {
            return f64::INFINITY;
        }
        let d = Gamma {
            k: p[0],
            theta: p[1],
        };
        -data.wsum(|x| d.ln_pdf(x))
    };
    let cov = covariance_from_nll(&nll, &[k, theta])?;
    let range = data.range();
    Ok(finish(
        dist,
        "gamma",
        &["k", "theta"],
        &[k, theta],
        cov,
        &data,
        range,
    ))
}

/// ML fit of the 3-D Maxwell speed density: a² = mean(v²) / 3. Values ≤ 0 are not used.
pub fn fit_maxwell(values: &[f64], weights: Option<&[f64]>) -> Result<Fitted<Maxwell>> {
    let data = prepare(values, weights, |x| x > 0.0, 1)?;
    let a = (data.mean(|x| x * x) / 3.0).sqrt();
    let dist = Maxwell::new(a)?;
    let nll = |p: &[f64]| {
        if !(p[0] > 0.0) {
            return f64::INFINITY;
        }
        let d = Maxwell { a: p[0] };
        -data.wsum(|x| d.ln_pdf(x))
    };
    let cov = covariance_from_nll(&nll, &[a])?;
    let range = data.range();
    Ok(finish(dist, "Maxwell", &["a"], &[a], cov, &data, range))
}

/// ML fit of the Lévy density. With `location = Some(μ)` only c is fitted,
/// c = n / Σ 1/(x − μ) (values ≤ μ are not used); with `None` the location is fitted too, by
/// maximising the profile likelihood over μ < min x, and both are free parameters.
pub fn fit_levy(
    values: &[f64],
    weights: Option<&[f64]>,
    location: Option<f64>,
) -> Result<Fitted<Levy>> {
    let c_of = |data: &Prepared, mu: f64| data.n() / data.wsum(|x| 1.0 / (x - mu));
    let ll_of = |data: &Prepared, mu: f64, c: f64| {
        let d = Levy { mu, c };
        data.wsum(|x| d.ln_pdf(x))
    };
    match location {
        Some(mu) => {
            if !mu.is_finite() {
                return Err(StatsError::Invalid(format!("location {mu} must be finite")));
            }
            let data = prepare(values, weights, |x| x > mu, 1)?;
            let c = c_of(&data, mu);
            let dist = Levy::new(mu, c)?;
            let nll = |p: &[f64]| {
                if !(p[0] > 0.0) {
                    return f64::INFINITY;
                }
                -ll_of(&data, mu, p[0])
            };
            let cov = covariance_from_nll(&nll, &[c])?;
            let range = data.range();
            Ok(finish(dist, "Levy", &["c"], &[c], cov, &data, range))
        }
        None => {
            let data = prepare(values, weights, |_| true, 3)?;
            let (xmin, _) = data.range();
            let mut sorted = data.xs.clone();
            sorted.sort_by(f64::total_cmp);
            let spread = (sorted[sorted.len() / 2] - xmin).max(1e-12 * xmin.abs().max(1.0));
            // μ = xmin − spread · e^t.
            let mu_of = |t: f64| xmin - spread * t.exp();
            let profile = |t: f64| {
                let mu = mu_of(t);
                let c = c_of(&data, mu);
                let v = ll_of(&data, mu, c);
                if v.is_finite() {
                    v
                } else {
                    f64::NEG_INFINITY
                }
            };
            let t = maximise_1d(&profile, (1e-8f64).ln(), (1e3f64).ln());
            let mu = mu_of(t);
            let c = c_of(&data, mu);
            let dist = Levy::new(mu, c)?;
            let nll = |p: &[f64]| {
                if !(p[1] > 0.0) || p[0] >= xmin {
                    return f64::INFINITY;
                }
                -ll_of(&data, p[0], p[1])
            };
            let steps = [1e-3 * (xmin - mu), 1e-4 * c];
            let cov = covariance_from_nll_steps(&nll, &[mu, c], &steps)?;
            let range = data.range();
            Ok(finish(
                dist,
                "Levy",
                &["mu", "c"],
                &[mu, c],
                cov,
                &data,
                range,
            ))
        }
    }
}
