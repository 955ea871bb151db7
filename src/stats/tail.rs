//! The tail of a speed sample: a power law p(x) = (α − 1)/x_min (x/x_min)^−α above a lower
//! cut-off x_min chosen as the one that minimises the Kolmogorov–Smirnov distance between the
//! tail and its fitted power law (the method of Clauset, Shalizi and Newman, 2009), and every
//! family of [`super::gof::rank_speed_fits`] (log-normal, gamma, Maxwell, Lévy at location 0)
//! fitted by maximum likelihood to the same tail, each truncated to x ≥ x_min (density
//! f(x)/(1 − F(x_min))), so that all are compared on the same data by AIC.
//!
//! Weights as in [`super::mle`]: rescaled to sum to the tail's Kish effective size, so that
//! standard errors (inverse observed information) and AIC have their unweighted meaning for unit
//! weights. The cut-off is conditioned on (every family is fitted to the same values above it), so
//! it is not counted among a family's parameters in AIC; it has no standard error. A truncated
//! family is searched among members with at least 1e-12 of their mass above the cut-off (below
//! that its survival function is not computed reliably); a fit that ends on that bound, or on a
//! boundary of its parameters (a gamma shape going to 0), keeps its likelihood and AIC, with
//! unknown (NaN) errors.

use super::distributions::{ContinuousDistribution, Gamma, Levy, LogNormal, Maxwell};
use super::fit::{covariance_from_nll, params_from, FitMethod, FitResult, GoodnessOfFit};
use super::gof::aic;
use super::{Result, StatsError};

/// The fewest values above a cut-off that a tail fit accepts.
pub const MIN_TAIL: usize = 50;
/// The least mass above the cut-off of a family member that a truncated fit considers.
const MIN_SURVIVAL: f64 = 1e-12;
/// Most cut-off candidates scanned (evenly spaced in rank).
const MAX_CANDIDATES: usize = 400;

/// The power law fitted above its cut-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLawTail {
    /// Lower cut-off (same units as the sample).
    pub x_min: f64,
    /// Exponent α (> 1) and its standard error.
    pub alpha: f64,
    pub alpha_se: f64,
    /// KS distance of the tail from the fitted power law (the minimised one).
    pub ks: f64,
    /// Values at or above x_min, and their weighted fraction of the whole sample.
    pub n_tail: usize,
    pub fraction: f64,
}

impl PowerLawTail {
    /// P(X ≥ x | X ≥ x_min).
    pub fn survival(&self, x: f64) -> f64 {
        if x <= self.x_min {
            1.0
        } else {
            (x / self.x_min).powf(1.0 - self.alpha)
        }
    }
}

/// (value, weight) pairs with finite positive values and positive weights, sorted by value.
fn sorted_pairs(xs: &[f64], ws: Option<&[f64]>) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| (x, ws.map_or(1.0, |w| w[i])))
        .filter(|&(x, w)| x.is_finite() && x > 0.0 && w.is_finite() && w > 0.0)
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p
}

/// Weights of `tail` rescaled to sum to its Kish effective size; returns (weights, n_eff).
fn rescaled(tail: &[(f64, f64)]) -> (Vec<f64>, f64) {
    let (s, s2) = tail
        .iter()
        .fold((0.0, 0.0), |(a, b), &(_, w)| (a + w, b + w * w));
    let n_eff = s * s / s2;
    (tail.iter().map(|&(_, w)| w * n_eff / s).collect(), n_eff)
}

/// A power law fitted above a given cut-off.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PowerLawFit {
    /// Exponent α and its standard error.
    alpha: f64,
    alpha_se: f64,
    /// KS distance of the tail from the fitted power law.
    ks: f64,
}

/// The power-law exponent of `tail` above `x_min` (weighted MLE) and the KS distance.
fn power_law_at(tail: &[(f64, f64)], x_min: f64) -> PowerLawFit {
    let (w, n_eff) = rescaled(tail);
    let sl: f64 = tail
        .iter()
        .zip(&w)
        .map(|(&(x, _), &wi)| wi * (x / x_min).ln())
        .sum();
    let alpha = 1.0 + n_eff / sl;
    // KS: weighted empirical cdf against 1 − (x/x_min)^(1−α), at both sides of every step.
    let total: f64 = w.iter().sum();
    let mut below = 0.0;
    let mut d = 0.0f64;
    let mut i = 0;
    while i < tail.len() {
        let x = tail[i].0;
        let f = 1.0 - (x / x_min).powf(1.0 - alpha);
        d = d.max((below / total - f).abs());
        while i < tail.len() && tail[i].0 == x {
            below += w[i];
            i += 1;
        }
        d = d.max((below / total - f).abs());
    }
    PowerLawFit {
        alpha,
        alpha_se: (alpha - 1.0) / n_eff.sqrt(),
        ks: d,
    }
}

/// The power law fitted to the values at or above a given cut-off `x_min`.
pub fn power_law_above(xs: &[f64], ws: Option<&[f64]>, x_min: f64) -> Result<PowerLawTail> {
    let p = sorted_pairs(xs, ws);
    let total: f64 = p.iter().map(|x| x.1).sum();
    let s = p.partition_point(|&(x, _)| x < x_min);
    let tail = &p[s..];
    if tail.len() < MIN_TAIL || !tail.iter().any(|&(x, _)| x > x_min) {
        return Err(StatsError::NotEnoughData(format!(
            "{} distinct values at or above {x_min}; a power-law tail needs {MIN_TAIL}",
            tail.len()
        )));
    }
    Ok(tail_above(tail, x_min, total))
}

/// The power law of the sorted `tail` whose smallest value is `x_min`; `total` is the weight of
/// the whole sample.
fn tail_above(tail: &[(f64, f64)], x_min: f64, total: f64) -> PowerLawTail {
    let PowerLawFit {
        alpha,
        alpha_se,
        ks,
    } = power_law_at(tail, x_min);
    PowerLawTail {
        x_min,
        alpha,
        alpha_se,
        ks,
        n_tail: tail.len(),
        fraction: tail.iter().map(|x| x.1).sum::<f64>() / total,
    }
}

/// Fit the power law with its cut-off: every candidate x_min (the sample's own values, at most
/// [`MAX_CANDIDATES`] of them evenly spaced in rank, each leaving at least [`MIN_TAIL`] values at
/// or above it) is tried, and the one whose tail is closest to its fitted power law (KS) kept.
pub fn power_law_tail(xs: &[f64], ws: Option<&[f64]>) -> Result<PowerLawTail> {
    let p = sorted_pairs(xs, ws);
    if p.len() < MIN_TAIL + 1 {
        return Err(StatsError::NotEnoughData(format!(
            "{} values; a power-law tail needs more than {MIN_TAIL}",
            p.len()
        )));
    }
    let total: f64 = p.iter().map(|x| x.1).sum();
    let last = p.len() - MIN_TAIL;
    let step = last.div_ceil(MAX_CANDIDATES).max(1);
    let mut best: Option<PowerLawTail> = None;
    let mut i = 0;
    while i <= last {
        // Start a tail at the first of equal values.
        let mut s = i;
        while s > 0 && p[s - 1].0 == p[i].0 {
            s -= 1;
        }
        let tail = &p[s..];
        let x_min = p[s].0;
        if tail.iter().any(|&(x, _)| x > x_min) {
            let t = tail_above(tail, x_min, total);
            if t.alpha.is_finite() && best.is_none_or(|b| t.ks < b.ks) {
                best = Some(t);
            }
        }
        i += step;
    }
    best.ok_or_else(|| StatsError::FitFailed("no cut-off leaves a usable tail".into()))
}

/// Minimise `f` from `p0` by Nelder–Mead (initial simplex steps `step`).
fn nelder_mead<F: Fn(&[f64]) -> f64>(f: &F, p0: &[f64], step: f64) -> Vec<f64> {
    let n = p0.len();
    let mut s: Vec<(Vec<f64>, f64)> = (0..=n)
        .map(|i| {
            let mut p = p0.to_vec();
            if i > 0 {
                p[i - 1] += step;
            }
            let v = f(&p);
            (p, v)
        })
        .collect();
    let val = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    for _ in 0..2000 * n {
        s.sort_by(|a, b| val(a.1).total_cmp(&val(b.1)));
        if (val(s[n].1) - val(s[0].1)).abs() <= 1e-12 * (1.0 + val(s[0].1).abs()) {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| s[..n].iter().map(|x| x.0[j]).sum::<f64>() / n as f64)
            .collect();
        let at = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|j| centroid[j] + t * (s[n].0[j] - centroid[j]))
                .collect()
        };
        let r = at(-1.0);
        let fr = val(f(&r));
        if fr < val(s[0].1) {
            let e = at(-2.0);
            let fe = val(f(&e));
            s[n] = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < val(s[n - 1].1) {
            s[n] = (r, fr);
        } else {
            let c = at(if fr < val(s[n].1) { -0.5 } else { 0.5 });
            let fc = val(f(&c));
            if fc < val(s[n].1).min(fr) {
                s[n] = (c, fc);
            } else {
                let b = s[0].0.clone();
                for x in s.iter_mut().skip(1) {
                    x.0 = (0..n).map(|j| b[j] + 0.5 * (x.0[j] - b[j])).collect();
                    x.1 = f(&x.0);
                }
            }
        }
    }
    s.sort_by(|a, b| val(a.1).total_cmp(&val(b.1)));
    s.swap_remove(0).0
}

/// A family fitted to the tail: how to build it from (unconstrained) parameters.
struct Family {
    name: &'static str,
    params: &'static [&'static str],
    /// Natural parameters from the unconstrained ones the search moves.
    natural: fn(&[f64]) -> Vec<f64>,
    start: fn(mean_ln: f64, sd_ln: f64, mean: f64) -> Vec<f64>,
    make: fn(&[f64]) -> Option<Box<dyn ContinuousDistribution>>,
}

fn boxed<D: ContinuousDistribution + 'static>(
    d: Result<D>,
) -> Option<Box<dyn ContinuousDistribution>> {
    d.ok()
        .map(|d| Box::new(d) as Box<dyn ContinuousDistribution>)
}

const FAMILIES: [Family; 4] = [
    Family {
        name: "log-normal",
        params: &["mu", "sigma"],
        natural: |u| vec![u[0], u[1].exp()],
        start: |m, s, _| vec![m, s.max(1e-3).ln()],
        make: |p| boxed(LogNormal::density(p[0], p[1])),
    },
    Family {
        name: "gamma",
        params: &["k", "theta"],
        natural: |u| vec![u[0].exp(), u[1].exp()],
        start: |_, _, mean| vec![0.0, mean.max(1e-9).ln()],
        make: |p| boxed(Gamma::new(p[0], p[1])),
    },
    Family {
        name: "Maxwell",
        params: &["a"],
        natural: |u| vec![u[0].exp()],
        start: |_, _, mean| vec![(mean / 1.6).max(1e-9).ln()],
        make: |p| boxed(Maxwell::new(p[0])),
    },
    Family {
        name: "Levy",
        params: &["c"],
        natural: |u| vec![u[0].exp()],
        start: |_, _, mean| vec![(mean / 4.0).max(1e-9).ln()],
        make: |p| boxed(Levy::new(0.0, p[0])),
    },
];

fn result(
    family: &str,
    names: &[&str],
    values: &[f64],
    cov: Vec<Vec<f64>>,
    ln_l: f64,
    (tail, n_eff, x_max): (&PowerLawTail, f64, f64),
) -> FitResult {
    FitResult {
        family: family.to_string(),
        method: FitMethod::MaximumLikelihood,
        params: params_from(names, values, &cov),
        n_free: names.len(),
        covariance: cov,
        gof: GoodnessOfFit {
            log_likelihood: Some(ln_l),
            aic: Some(aic(ln_l, names.len())),
            ..GoodnessOfFit::default()
        },
        n_used: tail.n_tail,
        n_effective: n_eff,
        range: (tail.x_min, x_max),
        normalisation: None,
        weighting: "weighted sample, truncated to x >= x_min".into(),
    }
}

/// The distribution of a truncated family of [`tail_fits`] by its name ("log-normal", "gamma",
/// "Maxwell", "Levy", the Lévy at location 0), with `value` giving each parameter by name:
/// what a stored fit is redrawn from. `None` for the power law (closed form) and other names.
pub fn family_distribution(
    family: &str,
    value: impl Fn(&str) -> f64,
) -> Option<Box<dyn ContinuousDistribution>> {
    let fam = FAMILIES.iter().find(|f| f.name == family)?;
    let params: Vec<f64> = fam.params.iter().map(|p| value(p)).collect();
    (fam.make)(&params)
}

/// Every family fitted to the values at or above `tail.x_min`, the power law first then the
/// others; each [`FitResult`] carries ln L and AIC on the same data. Families whose fit fails
/// are left out. Sorting by AIC is the caller's.
pub fn tail_fits(xs: &[f64], ws: Option<&[f64]>, tail: &PowerLawTail) -> Vec<FitResult> {
    let p = sorted_pairs(xs, ws);
    let data: Vec<(f64, f64)> = p.into_iter().filter(|&(x, _)| x >= tail.x_min).collect();
    if data.is_empty() {
        return Vec::new();
    }
    let (w, n_eff) = rescaled(&data);
    let x_max = data.last().map_or(f64::NAN, |d| d.0);
    let mut out = Vec::new();
    // The power law: ln L in closed form at its MLE.
    let pl_nll = |a: &[f64]| -> f64 {
        let alpha = a[0];
        if !(alpha > 1.0) {
            return f64::INFINITY;
        }
        -data
            .iter()
            .zip(&w)
            .map(|(&(x, _), &wi)| {
                wi * (((alpha - 1.0) / tail.x_min).ln() - alpha * (x / tail.x_min).ln())
            })
            .sum::<f64>()
    };
    let ln_l = -pl_nll(&[tail.alpha]);
    let cov = vec![vec![tail.alpha_se * tail.alpha_se]];
    out.push(result(
        "power law",
        &["alpha"],
        &[tail.alpha],
        cov,
        ln_l,
        (tail, n_eff, x_max),
    ));
    let (sl, sl2, sx) = data
        .iter()
        .zip(&w)
        .fold((0.0, 0.0, 0.0), |(a, b, c), (&(x, _), &wi)| {
            (a + wi * x.ln(), b + wi * x.ln() * x.ln(), c + wi * x)
        });
    let mean_ln = sl / n_eff;
    let sd_ln = (sl2 / n_eff - mean_ln * mean_ln).max(0.0).sqrt();
    let mean = sx / n_eff;
    for fam in &FAMILIES {
        let nll = |nat: &[f64]| -> f64 {
            let Some(d) = (fam.make)(nat) else {
                return f64::INFINITY;
            };
            // Members with almost no mass above the cut-off are left out: there the survival
            // function's floating-point value is no longer reliable.
            let surv = d.survival(tail.x_min);
            if !(surv > MIN_SURVIVAL) {
                return f64::INFINITY;
            }
            let ls = surv.ln();
            -data
                .iter()
                .zip(&w)
                .map(|(&(x, _), &wi)| wi * (d.ln_pdf(x) - ls))
                .sum::<f64>()
        };
        let u = nelder_mead(
            &|u: &[f64]| nll(&(fam.natural)(u)),
            &(fam.start)(mean_ln, sd_ln, mean),
            0.5,
        );
        let nat = (fam.natural)(&u);
        let v = nll(&nat);
        if !v.is_finite() {
            continue;
        }
        // At a boundary of the parameter space (a gamma shape going to 0 on a power-law tail,
        // say) the likelihood is still a fair comparison; only the errors are unknown.
        let k = nat.len();
        let cov = covariance_from_nll(&nll, &nat).unwrap_or_else(|_| vec![vec![f64::NAN; k]; k]);
        out.push(result(
            fam.name,
            fam.params,
            &nat,
            cov,
            -v,
            (tail, n_eff, x_max),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::distributions::uniform_open0;
    use rand::SeedableRng;

    fn power_law_sample(n: usize, alpha: f64, x_min: f64, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| x_min * uniform_open0(&mut rng).powf(-1.0 / (alpha - 1.0)))
            .collect()
    }

    /// A power-law tail above 1 under a body of uniform values below it: the cut-off and the
    /// exponent are found, and the power law wins AIC over every other family on the tail.
    #[test]
    fn a_power_law_tail_is_found_and_ranked_first() {
        let mut xs = power_law_sample(3000, 3.5, 1.0, 7);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        xs.extend((0..2000).map(|_| 0.2 + 0.8 * uniform_open0(&mut rng)));
        let t = power_law_tail(&xs, None).unwrap();
        assert!((t.x_min - 1.0).abs() < 0.1, "{t:?}");
        assert!((t.alpha - 3.5).abs() < 3.0 * t.alpha_se + 0.1, "{t:?}");
        assert!((t.fraction - 0.6).abs() < 0.05, "{t:?}");
        let fits = tail_fits(&xs, None, &t);
        assert!(
            fits.len() >= 3,
            "{:?}",
            fits.iter().map(|f| &f.family).collect::<Vec<_>>()
        );
        let best = fits
            .iter()
            .min_by(|a, b| a.gof.aic.unwrap().total_cmp(&b.gof.aic.unwrap()))
            .unwrap();
        assert_eq!(best.family, "power law");
    }

    /// A log-normal sample: the truncated log-normal fitted above the chosen cut-off recovers
    /// mu and sigma within its errors and beats the power law by AIC.
    #[test]
    fn a_lognormal_sample_keeps_its_parameters_above_the_cut_off() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let d = LogNormal::density(-0.2, 0.6).unwrap();
        let xs = d.sample_n(&mut rng, 5000);
        // Weights do not change the estimates' targets.
        let ws: Vec<f64> = (0..xs.len()).map(|i| 1.0 + (i % 3) as f64).collect();
        let t = power_law_tail(&xs, Some(&ws)).unwrap();
        let fits = tail_fits(&xs, Some(&ws), &t);
        let ln = fits.iter().find(|f| f.family == "log-normal").unwrap();
        for (name, truth) in [("mu", -0.2), ("sigma", 0.6)] {
            let p = ln.param(name).unwrap();
            assert!(
                (p.value - truth).abs() < 3.0 * p.std_error,
                "{name}: {} ± {} (cut-off {})",
                p.value,
                p.std_error,
                t.x_min
            );
        }
        // Far out in the tail a log-normal looks locally like a power law, so the comparison
        // is made on a tail that includes the body: above the median the log-normal wins.
        let t = power_law_above(&xs, Some(&ws), (-0.2f64).exp()).unwrap();
        assert!((t.fraction - 0.5).abs() < 0.05, "{t:?}");
        let fits = tail_fits(&xs, Some(&ws), &t);
        let aic_of = |f: &str| {
            fits.iter()
                .find(|x| x.family == f)
                .and_then(|x| x.gof.aic)
                .unwrap()
        };
        assert!(aic_of("log-normal") + 10.0 < aic_of("power law"));
    }

    #[test]
    fn too_few_values_are_refused() {
        assert!(matches!(
            power_law_tail(&[1.0; 20], None),
            Err(StatsError::NotEnoughData(_))
        ));
    }
}
