//! The result of every fit ([`FitResult`]: family, method, parameters with standard errors,
//! goodness of fit, data used), and the small numerical tools the fits share: a symmetric matrix
//! inverse, a central-difference Hessian, a Levenberg–Marquardt least-squares solver, a 1-D
//! bracketing maximiser and the trigamma function.

use super::{Result, StatsError};

/// How a fit was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitMethod {
    /// Amplitude × shape fitted to normalised histogram bins.
    LeastSquaresHistogram,
    /// Maximum likelihood on the raw (optionally weighted) sample.
    MaximumLikelihood,
    /// An unweighted straight line through the logarithm of the histogram bins (what a
    /// plotting program's "exponential fit" does).
    LogLinear,
}

impl FitMethod {
    /// "least-squares on histogram" or "maximum likelihood".
    pub fn as_str(&self) -> &'static str {
        match self {
            FitMethod::LeastSquaresHistogram => "least-squares on histogram",
            FitMethod::MaximumLikelihood => "maximum likelihood",
            FitMethod::LogLinear => "unweighted straight line through ln(histogram)",
        }
    }
}

/// One fitted (or derived) parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParameter {
    /// Name, e.g. "B" or "sigma".
    pub name: String,
    /// Estimate.
    pub value: f64,
    /// Standard error (NaN if not available).
    pub std_error: f64,
    /// True if the parameter follows from the others (e.g. A of the truncated exponential MLE)
    /// and is not a free parameter of the fit; its error is propagated by the delta method.
    pub derived: bool,
}

/// Goodness-of-fit values; those a method does not produce are `None`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GoodnessOfFit {
    /// Maximised log-likelihood (ML fits; weights normalised to the effective sample size).
    pub log_likelihood: Option<f64>,
    /// Akaike information criterion 2k − 2 ln L (ML fits).
    pub aic: Option<f64>,
    /// Kolmogorov–Smirnov distance between the (weighted) empirical and fitted cdf (ML fits).
    pub ks_distance: Option<f64>,
    /// χ² on histogram bins (LS fits: the minimised χ²; ML fits: Pearson χ² on bins if computed).
    pub chi2: Option<f64>,
    /// Degrees of freedom of `chi2`.
    pub dof: Option<usize>,
    /// chi2 / dof.
    pub chi2_per_dof: Option<f64>,
}

/// A plain fit result.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// Family name, e.g. "log-normal".
    pub family: String,
    /// How the fit was made.
    pub method: FitMethod,
    /// Parameters in the family's order, derived ones last.
    pub params: Vec<FitParameter>,
    /// Number of free parameters.
    pub n_free: usize,
    /// Covariance matrix of the free parameters (row-major, n_free × n_free).
    pub covariance: Vec<Vec<f64>>,
    /// Goodness of fit.
    pub gof: GoodnessOfFit,
    /// Data used: number of bins (LS) or of sample values (ML) inside the range.
    pub n_used: usize,
    /// Effective number of values, (Σw)²/Σw² (ML), or the histogram's effective entries (LS).
    pub n_effective: f64,
    /// Range of data used (LS: lower edge of the first bin to upper edge of the last bin).
    pub range: (f64, f64),
    /// Histogram normalisation of the fitted values (LS) — `None` for ML.
    pub normalisation: Option<String>,
    /// Weighting: the LS error model, or whether ML used sample weights.
    pub weighting: String,
}

impl FitResult {
    /// The parameter with this name.
    pub fn param(&self, name: &str) -> Option<&FitParameter> {
        self.params.iter().find(|p| p.name == name)
    }
    /// Value of a parameter (NaN if absent).
    pub fn value(&self, name: &str) -> f64 {
        self.param(name).map_or(f64::NAN, |p| p.value)
    }
    /// Standard error of a parameter (NaN if absent).
    pub fn std_error(&self, name: &str) -> f64 {
        self.param(name).map_or(f64::NAN, |p| p.std_error)
    }
    /// Parameter names.
    pub fn param_names(&self) -> Vec<&str> {
        self.params.iter().map(|p| p.name.as_str()).collect()
    }
}

/// A fit result together with the fitted distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct Fitted<D> {
    /// The fitted distribution (or curve).
    pub dist: D,
    /// The plain result.
    pub result: FitResult,
}

/// Build the parameter list from names, values and a covariance.
pub(crate) fn params_from(names: &[&str], values: &[f64], cov: &[Vec<f64>]) -> Vec<FitParameter> {
    names
        .iter()
        .zip(values)
        .enumerate()
        .map(|(i, (n, &v))| FitParameter {
            name: (*n).to_string(),
            value: v,
            std_error: cov.get(i).and_then(|r| r.get(i)).map_or(f64::NAN, |&c| {
                if c >= 0.0 {
                    c.sqrt()
                } else {
                    f64::NAN
                }
            }),
            derived: false,
        })
        .collect()
}

/// Inverse of a small square matrix by Gauss–Jordan with partial pivoting.
pub fn invert(m: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = r.clone();
            row.extend((0..n).map(|j| if i == j { 1.0 } else { 0.0 }));
            row
        })
        .collect();
    let scale = m
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |s, v| s.max(v.abs()));
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap_or(c);
        if !(a[p][c].abs() > 1e-14 * scale) {
            return Err(StatsError::FitFailed("singular matrix".into()));
        }
        a.swap(c, p);
        let piv = a[c][c];
        a[c].iter_mut().for_each(|v| *v /= piv);
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                if f != 0.0 {
                    let pivot_row = a[c].clone();
                    for (v, pv) in a[r].iter_mut().zip(&pivot_row) {
                        *v -= f * pv;
                    }
                }
            }
        }
    }
    Ok(a.into_iter().map(|r| r[n..].to_vec()).collect())
}

/// Solve (small) A x = b.
pub(crate) fn solve(a: &[Vec<f64>], b: &[f64]) -> Result<Vec<f64>> {
    let inv = invert(a)?;
    Ok(inv
        .iter()
        .map(|r| r.iter().zip(b).map(|(x, y)| x * y).sum())
        .collect())
}

fn step_for(p: f64) -> f64 {
    1e-4 * p.abs().max(1e-3)
}

/// Central-difference Hessian of f at p with given steps.
fn numerical_hessian_steps<F: Fn(&[f64]) -> f64>(f: &F, p: &[f64], h: &[f64]) -> Vec<Vec<f64>> {
    let n = p.len();
    let mut out = vec![vec![0.0; n]; n];
    let f0 = f(p);
    let eval = |d: &[(usize, f64)]| {
        let mut q = p.to_vec();
        for &(i, s) in d {
            q[i] += s;
        }
        f(&q)
    };
    for i in 0..n {
        out[i][i] = (eval(&[(i, h[i])]) - 2.0 * f0 + eval(&[(i, -h[i])])) / (h[i] * h[i]);
        for j in 0..i {
            let v = (eval(&[(i, h[i]), (j, h[j])])
                - eval(&[(i, h[i]), (j, -h[j])])
                - eval(&[(i, -h[i]), (j, h[j])])
                + eval(&[(i, -h[i]), (j, -h[j])]))
                / (4.0 * h[i] * h[j]);
            out[i][j] = v;
            out[j][i] = v;
        }
    }
    out
}

/// Covariance of ML estimates: inverse of the observed information (Hessian of −ln L).
pub(crate) fn covariance_from_nll<F: Fn(&[f64]) -> f64>(
    nll: &F,
    p: &[f64],
) -> Result<Vec<Vec<f64>>> {
    let h: Vec<f64> = p.iter().map(|&v| step_for(v)).collect();
    covariance_from_nll_steps(nll, p, &h)
}

/// As [`covariance_from_nll`] with given difference steps.
pub(crate) fn covariance_from_nll_steps<F: Fn(&[f64]) -> f64>(
    nll: &F,
    p: &[f64],
    steps: &[f64],
) -> Result<Vec<Vec<f64>>> {
    let h = numerical_hessian_steps(nll, p, steps);
    if h.iter().flatten().any(|v| !v.is_finite()) {
        return Err(StatsError::FitFailed(
            "non-finite information matrix".into(),
        ));
    }
    let cov = invert(&h)?;
    if (0..p.len()).any(|i| !(cov[i][i] > 0.0)) {
        return Err(StatsError::FitFailed(
            "information matrix is not positive definite".into(),
        ));
    }
    Ok(cov)
}

/// Output of [`levenberg_marquardt`].
pub(crate) struct LmOutput {
    pub params: Vec<f64>,
    pub chi2: f64,
    /// JᵀJ of the weighted residuals at the solution.
    pub jtj: Vec<Vec<f64>>,
}

/// Minimise Σ r_i(p)² with Levenberg–Marquardt; `resid` returns the weighted residuals
/// (y − model)/σ, or `None` if p is not allowed. Numerical (central) Jacobian.
pub(crate) fn levenberg_marquardt<F>(resid: &F, p0: &[f64], max_iter: usize) -> Result<LmOutput>
where
    F: Fn(&[f64]) -> Option<Vec<f64>>,
{
    let chi2_of = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut p = p0.to_vec();
    let mut r = resid(&p)
        .filter(|r| r.iter().all(|v| v.is_finite()))
        .ok_or_else(|| StatsError::FitFailed("initial parameters not allowed".into()))?;
    let mut chi2 = chi2_of(&r);
    let k = p.len();
    let m = r.len();
    let jac = |p: &[f64]| -> Option<Vec<Vec<f64>>> {
        // J[i][j] = d model_i / d p_j / σ_i = −d r_i / d p_j.
        let mut j = vec![vec![0.0; k]; m];
        for c in 0..k {
            let h = 1e-6 * p[c].abs().max(1e-4);
            let mut q = p.to_vec();
            q[c] = p[c] + h;
            let rp = resid(&q)?;
            q[c] = p[c] - h;
            let rm = resid(&q)?;
            for i in 0..m {
                j[i][c] = -(rp[i] - rm[i]) / (2.0 * h);
            }
        }
        Some(j)
    };
    let normal = |j: &[Vec<f64>], r: &[f64]| {
        let mut a = vec![vec![0.0; k]; k];
        let mut g = vec![0.0; k];
        for i in 0..m {
            for c in 0..k {
                g[c] += j[i][c] * r[i];
                for d in 0..k {
                    a[c][d] += j[i][c] * j[i][d];
                }
            }
        }
        (a, g)
    };
    let mut lambda = 1e-3;
    let mut j = jac(&p).ok_or_else(|| StatsError::FitFailed("Jacobian not defined".into()))?;
    let (mut a, mut g) = normal(&j, &r);
    for _ in 0..max_iter {
        let mut damped = a.clone();
        for c in 0..k {
            damped[c][c] += lambda * a[c][c].max(1e-300);
        }
        let step = match solve(&damped, &g) {
            Ok(s) => s,
            Err(_) => {
                lambda *= 10.0;
                if lambda > 1e15 {
                    break;
                }
                continue;
            }
        };
        let q: Vec<f64> = p.iter().zip(&step).map(|(x, s)| x + s).collect();
        match resid(&q).filter(|r| r.iter().all(|v| v.is_finite())) {
            Some(rq) if chi2_of(&rq) <= chi2 => {
                let new_chi2 = chi2_of(&rq);
                let small = step
                    .iter()
                    .zip(&p)
                    .all(|(s, x)| s.abs() <= 1e-10 * x.abs().max(1e-10));
                let dchi = chi2 - new_chi2;
                p = q;
                r = rq;
                chi2 = new_chi2;
                lambda = (lambda / 10.0).max(1e-12);
                j = jac(&p).ok_or_else(|| StatsError::FitFailed("Jacobian not defined".into()))?;
                (a, g) = normal(&j, &r);
                if small || dchi <= 1e-10 * chi2.max(1e-300) {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e15 {
                    break;
                }
            }
        }
    }
    Ok(LmOutput {
        params: p,
        chi2,
        jtj: a,
    })
}

/// Maximise a unimodal-ish function of one variable on [lo, hi]: a coarse grid, then golden
/// section around the best grid point. Returns the argmax.
pub(crate) fn maximise_1d<F: Fn(f64) -> f64>(f: &F, lo: f64, hi: f64) -> f64 {
    let n = 60;
    let xs: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let best = (0..=n)
        .max_by(|&i, &j| {
            let (a, b) = (f(xs[i]), f(xs[j]));
            a.partial_cmp(&b).unwrap_or(if a.is_nan() {
                std::cmp::Ordering::Less
            } else {
                std::cmp::Ordering::Greater
            })
        })
        .unwrap_or(0);
    let (mut a, mut b) = (xs[best.saturating_sub(1)], xs[(best + 1).min(n)]);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - gr * (b - a);
    let mut d = a + gr * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-12 * (a.abs() + b.abs()).max(1e-12) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// Trigamma ψ'(x), x > 0 (recurrence then asymptotic series).
pub fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    acc + 1.0 / x
        + x2 / 2.0
        + (1.0 / x) * x2 * (1.0 / 6.0 - x2 * (1.0 / 30.0 - x2 * (1.0 / 42.0 - x2 / 30.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_and_trigamma() {
        let m = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let inv = invert(&m).unwrap();
        for (i, row) in m.iter().enumerate() {
            for j in 0..3 {
                let v: f64 = row.iter().zip(&inv).map(|(a, r)| a * r[j]).sum();
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // ψ'(1) = π²/6, ψ'(0.5) = π²/2.
        let pi2 = std::f64::consts::PI.powi(2);
        assert!((trigamma(1.0) - pi2 / 6.0).abs() < 1e-10);
        assert!((trigamma(0.5) - pi2 / 2.0).abs() < 1e-10);
        let x = maximise_1d(&|x: f64| -(x - 1.3).powi(2), -5.0, 5.0);
        assert!((x - 1.3).abs() < 1e-7);
    }

    #[test]
    fn lm_fits_a_line() {
        let xs: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 2.0 + 0.5 * x).collect();
        let r = |p: &[f64]| {
            Some(
                xs.iter()
                    .zip(&ys)
                    .map(|(x, y)| y - p[0] - p[1] * x)
                    .collect(),
            )
        };
        let out = levenberg_marquardt(&r, &[0.0, 0.0], 100).unwrap();
        assert!((out.params[0] - 2.0).abs() < 1e-8 && (out.params[1] - 0.5).abs() < 1e-8);
    }
}
