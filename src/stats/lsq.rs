//! Least-squares fits of amplitude × shape to normalised histogram bins — the published method of
//! docs/model.md §8: f(θ) = (1/A) exp(−θ/B) over a range of angle bins (e.g. θ ≥ 35°) and
//! alpha × log-normal(μ, σ) over speed bins, plus amplitude × gamma / Maxwell / Lévy for
//! comparison.
//!
//! A bin is used if its centre lies in the stated range. The model value of a bin is, by default,
//! the average of the curve over the bin (cdf difference / width); optionally the curve at the bin
//! centre. The solver is Levenberg–Marquardt with a numerical Jacobian; the covariance is
//! (JᵀWJ)⁻¹, multiplied by the reduced χ² (χ²/dof) unless that is switched off. χ², dof and
//! χ²/dof are reported with the number of bins and the range used.

use super::distributions::{ContinuousDistribution, Exponential, Gamma, Levy, LogNormal, Maxwell};
use super::fit::{
    invert, levenberg_marquardt, params_from, FitMethod, FitResult, Fitted, GoodnessOfFit,
};
use super::histogram::{Histogram, Normalisation};
use super::mle;
use super::{Result, StatsError};
use rand::Rng;

/// The error model of a least-squares fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LsWeighting {
    /// All bins weigh the same (σ_i = 1); the scale of the errors comes from χ²/dof.
    Unweighted,
    /// Poisson-type errors from the data, σ_i = sqrt(Σw²)_i × normalisation factor; empty bins
    /// are left out (they have no error). Biased when bins hold few entries.
    PoissonData,
    /// Poisson-type errors from the model, σ_i² = model_i × factor_i × (Σw²/Σw), iterated to
    /// convergence (equivalent to a Poisson likelihood fit of the bins); empty bins are used.
    PoissonModel,
}

impl LsWeighting {
    /// A description stored with the result.
    pub fn as_str(&self) -> &'static str {
        match self {
            LsWeighting::Unweighted => "unweighted",
            LsWeighting::PoissonData => "Poisson errors from bin contents",
            LsWeighting::PoissonModel => "Poisson errors from the model (iterated)",
        }
    }
}

/// Options of a least-squares histogram fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsOptions {
    /// Normalisation of the fitted bin values (the amplitude depends on it).
    pub normalisation: Normalisation,
    /// Bins whose centre lies in [range.0, range.1] are fitted.
    pub range: (f64, f64),
    /// Error model.
    pub weighting: LsWeighting,
    /// Compare the model averaged over each bin (true) or at the bin centre (false).
    pub bin_average: bool,
    /// Multiply (JᵀWJ)⁻¹ by χ²/dof (true, the usual curve-fit convention).
    pub scale_by_chi2: bool,
}

impl Default for LsOptions {
    /// Density normalisation, all bins, Poisson model errors, bin averages, χ²/dof scaling.
    fn default() -> Self {
        LsOptions {
            normalisation: Normalisation::Density,
            range: (f64::NEG_INFINITY, f64::INFINITY),
            weighting: LsWeighting::PoissonModel,
            bin_average: true,
            scale_by_chi2: true,
        }
    }
}

impl LsOptions {
    /// Default options with the given range.
    pub fn with_range(lo: f64, hi: f64) -> Self {
        LsOptions {
            range: (lo, hi),
            ..Self::default()
        }
    }
}

/// amplitude × a normalised distribution, as a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaled<D> {
    /// Amplitude.
    pub amplitude: f64,
    /// The normalised shape.
    pub dist: D,
}

impl<D: ContinuousDistribution> ContinuousDistribution for Scaled<D> {
    fn family(&self) -> &'static str {
        self.dist.family()
    }
    fn param_names(&self) -> Vec<&'static str> {
        let mut v = vec!["amplitude"];
        v.extend(self.dist.param_names());
        v
    }
    fn params(&self) -> Vec<f64> {
        let mut v = vec![self.amplitude];
        v.extend(self.dist.params());
        v
    }
    fn pdf(&self, x: f64) -> f64 {
        self.amplitude * self.dist.pdf(x)
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        self.amplitude.ln() + self.dist.ln_pdf(x)
    }
    fn cdf(&self, x: f64) -> f64 {
        self.amplitude * self.dist.cdf(x)
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.dist.sample(rng)
    }
}

/// The bins of a fit.
struct Bins {
    lo: Vec<f64>,
    hi: Vec<f64>,
    y: Vec<f64>,
    sigma_data: Vec<f64>,
    factor: Vec<f64>,
}

fn select_bins(h: &Histogram, opts: &LsOptions) -> Result<Bins> {
    if !(h.total_weight() > 0.0) {
        return Err(StatsError::NotEnoughData("histogram is empty".into()));
    }
    let norm = opts.normalisation;
    let y = h.normalised(norm);
    let err = h.errors(norm);
    let e = h.edges();
    let mut b = Bins {
        lo: vec![],
        hi: vec![],
        y: vec![],
        sigma_data: vec![],
        factor: vec![],
    };
    for (i, c) in h.centres().into_iter().enumerate() {
        if c < opts.range.0 || c > opts.range.1 {
            continue;
        }
        if opts.weighting == LsWeighting::PoissonData && !(err[i] > 0.0) {
            continue;
        }
        b.lo.push(e[i]);
        b.hi.push(e[i + 1]);
        b.y.push(y[i]);
        b.sigma_data.push(err[i]);
        b.factor.push(h.norm_factor(norm, i));
    }
    Ok(b)
}

/// The model value of a bin: average over the bin or value at the centre.
fn bin_value<D: ContinuousDistribution>(d: &D, lo: f64, hi: f64, average: bool) -> f64 {
    if average {
        (d.cdf(hi) - d.cdf(lo)) / (hi - lo)
    } else {
        d.pdf(0.5 * (lo + hi))
    }
}

/// The shared least-squares driver: `curve(p)` builds the curve from parameters (None if not
/// allowed).
fn ls_fit<D, F>(
    h: &Histogram,
    opts: &LsOptions,
    family: &str,
    names: &[&str],
    curve: F,
    p0: Vec<f64>,
) -> Result<Fitted<D>>
where
    D: ContinuousDistribution,
    F: Fn(&[f64]) -> Option<D>,
{
    let bins = select_bins(h, opts)?;
    let m = bins.y.len();
    let k = p0.len();
    if m <= k {
        return Err(StatsError::NotEnoughData(format!(
            "{m} bins in range [{}, {}] for {k} parameters",
            opts.range.0, opts.range.1
        )));
    }
    let model = |p: &[f64]| -> Option<Vec<f64>> {
        let d = curve(p)?;
        if !opts.bin_average {
            return Some(
                (0..m)
                    .map(|i| bin_value(&d, bins.lo[i], bins.hi[i], false))
                    .collect(),
            );
        }
        // Bin averages (cdf(hi) − cdf(lo)) / (hi − lo), the cdf at an edge shared by two
        // neighbouring bins computed once (the same values as `bin_value`, half the cost).
        let mut out = Vec::with_capacity(m);
        let mut prev: Option<(f64, f64)> = None;
        for i in 0..m {
            let (lo, hi) = (bins.lo[i], bins.hi[i]);
            let c_lo = match prev {
                Some((edge, c)) if edge == lo => c,
                _ => d.cdf(lo),
            };
            let c_hi = d.cdf(hi);
            out.push((c_hi - c_lo) / (hi - lo));
            prev = Some((hi, c_hi));
        }
        Some(out)
    };
    let ratio = h.total_w2() / h.total_weight();
    let sigmas_for = |p: &[f64]| -> Option<Vec<f64>> {
        Some(match opts.weighting {
            LsWeighting::Unweighted => vec![1.0; m],
            LsWeighting::PoissonData => bins.sigma_data.clone(),
            LsWeighting::PoissonModel => {
                let mv = model(p)?;
                let floor = bins.y.iter().fold(0.0f64, |a, &v| a.max(v)) * 1e-9;
                (0..m)
                    .map(|i| (mv[i].max(floor).max(1e-300) * bins.factor[i] * ratio).sqrt())
                    .collect()
            }
        })
    };
    let mut p = p0;
    let mut sig = sigmas_for(&p).ok_or_else(|| StatsError::FitFailed("bad start".into()))?;
    let outer = if opts.weighting == LsWeighting::PoissonModel {
        50
    } else {
        1
    };
    let mut lm = None;
    for _ in 0..outer {
        let resid = |q: &[f64]| -> Option<Vec<f64>> {
            let mv = model(q)?;
            Some((0..m).map(|i| (bins.y[i] - mv[i]) / sig[i]).collect())
        };
        let out = levenberg_marquardt(&resid, &p, 500)?;
        let moved = out
            .params
            .iter()
            .zip(&p)
            .any(|(a, b)| (a - b).abs() > 1e-7 * b.abs().max(1e-12));
        p = out.params.clone();
        lm = Some(out);
        if !moved {
            break;
        }
        sig = sigmas_for(&p).ok_or_else(|| StatsError::FitFailed("bad parameters".into()))?;
    }
    let lm = lm.ok_or_else(|| StatsError::FitFailed("no iteration".into()))?;
    let dof = m - k;
    let chi2 = lm.chi2;
    let mut cov = invert(&lm.jtj)?;
    if opts.scale_by_chi2 {
        let s = chi2 / dof as f64;
        cov.iter_mut().flatten().for_each(|v| *v *= s);
    }
    let dist =
        curve(&p).ok_or_else(|| StatsError::FitFailed("fit left the allowed region".into()))?;
    let result = FitResult {
        family: family.to_string(),
        method: FitMethod::LeastSquaresHistogram,
        params: params_from(names, &p, &cov),
        n_free: k,
        covariance: cov,
        gof: GoodnessOfFit {
            chi2: Some(chi2),
            dof: Some(dof),
            chi2_per_dof: Some(chi2 / dof as f64),
            ..GoodnessOfFit::default()
        },
        n_used: m,
        n_effective: h.effective_entries(),
        range: (bins.lo[0], bins.hi[m - 1]),
        normalisation: Some(opts.normalisation.as_str().to_string()),
        weighting: opts.weighting.as_str().to_string(),
    };
    Ok(Fitted { dist, result })
}

/// Bin centres, bin areas (value × width), total area, first and last edge in range.
type Pseudo = (Vec<f64>, Vec<f64>, f64, f64, f64);

/// Bin centres and bin areas (value × width) in range, as a weighted pseudo-sample for starts.
fn pseudo_sample(h: &Histogram, opts: &LsOptions) -> Result<Pseudo> {
    let bins = select_bins(h, opts)?;
    if bins.y.is_empty() {
        return Err(StatsError::NotEnoughData("no bins in range".into()));
    }
    let xs: Vec<f64> = bins
        .lo
        .iter()
        .zip(&bins.hi)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let ws: Vec<f64> = (0..xs.len())
        .map(|i| bins.y[i].max(0.0) * (bins.hi[i] - bins.lo[i]))
        .collect();
    let area: f64 = ws.iter().sum();
    Ok((xs, ws, area, bins.lo[0], *bins.hi.last().unwrap_or(&0.0)))
}

/// LS fit of f(θ) = (1/A) exp(−θ/B) to the histogram bins in range. Parameters A, B.
pub fn fit_ls_exponential(h: &Histogram, opts: &LsOptions) -> Result<Fitted<Exponential>> {
    let (xs, ws, area, lo, hi) = pseudo_sample(h, opts)?;
    // Start: weighted regression of ln y on x.
    let bins = select_bins(h, opts)?;
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &x) in xs.iter().enumerate() {
        if bins.y[i] > 0.0 {
            let (w, y) = (ws[i], bins.y[i].ln());
            sw += w;
            sx += w * x;
            sy += w * y;
            sxx += w * x * x;
            sxy += w * x * y;
        }
    }
    let slope = (sw * sxy - sx * sy) / (sw * sxx - sx * sx);
    let b0 = if slope.is_finite() && slope < 0.0 {
        -1.0 / slope
    } else {
        (hi - lo).max(1e-12)
    };
    let shape_area = b0 * ((-lo / b0).exp() - (-hi / b0).exp());
    let a0 = if area > 0.0 { shape_area / area } else { 1.0 };
    ls_fit(
        h,
        opts,
        "exponential",
        &["A", "B"],
        |p| (p[0] > 0.0 && p[1] > 0.0).then_some(Exponential { a: p[0], b: p[1] }),
        vec![a0, b0],
    )
}

/// f(θ) = (1/A) exp(−θ/B) by an unweighted least-squares straight line through ln y of the
/// non-empty bins in range against their centres (`opts.range` and `opts.normalisation`; the
/// other options do not apply): slope −1/B, intercept −ln A. For the bin averages of an exact
/// exponential, ln y is exactly linear in the centre, so B is recovered exactly; A carries the
/// bin-averaging factor (B/w)(e^{w/2B} − e^{−w/2B}) of bins of width w. Standard errors from the
/// line's residual variance, propagated to A and B.
pub fn fit_loglin_exponential(h: &Histogram, opts: &LsOptions) -> Result<FitResult> {
    let bins = select_bins(h, opts)?;
    let pts: Vec<(f64, f64)> = (0..bins.y.len())
        .filter(|&i| bins.y[i] > 0.0)
        .map(|i| (0.5 * (bins.lo[i] + bins.hi[i]), bins.y[i].ln()))
        .collect();
    let m = pts.len();
    if m < 3 {
        return Err(StatsError::NotEnoughData(format!(
            "{m} non-empty bins in range; the log-linear fit needs 3"
        )));
    }
    let n = m as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if !(slope < 0.0 && slope.is_finite()) {
        return Err(StatsError::FitFailed(format!(
            "the log-linear slope is {slope}: no decaying exponential"
        )));
    }
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let s2 = rss / (n - 2.0);
    let var_slope = s2 / sxx;
    let var_int = s2 * (1.0 / n + mx * mx / sxx);
    let cov_is = -mx * s2 / sxx;
    let (a, b) = ((-intercept).exp(), -1.0 / slope);
    // A = e^{-c}, B = -1/s: dA = -A dc, dB = ds / s².
    let (ja, jb) = (-a, 1.0 / (slope * slope));
    let cov = vec![
        vec![ja * ja * var_int, ja * jb * cov_is],
        vec![ja * jb * cov_is, jb * jb * var_slope],
    ];
    let lo = pts.first().map_or(f64::NAN, |_| bins.lo[0]);
    Ok(FitResult {
        family: "exponential".into(),
        method: FitMethod::LogLinear,
        params: params_from(&["A", "B"], &[a, b], &cov),
        n_free: 2,
        covariance: cov,
        gof: GoodnessOfFit {
            chi2: Some(rss),
            dof: Some(m - 2),
            chi2_per_dof: Some(s2),
            ..GoodnessOfFit::default()
        },
        n_used: m,
        n_effective: h.effective_entries(),
        range: (lo, *bins.hi.last().unwrap_or(&f64::NAN)),
        normalisation: Some(opts.normalisation.as_str().to_string()),
        weighting: "none (residuals of ln y; chi2 is their sum of squares)".into(),
    })
}

/// LS fit of alpha × log-normal(μ, σ) to the histogram bins in range. Parameters alpha, mu, sigma.
pub fn fit_ls_lognormal(h: &Histogram, opts: &LsOptions) -> Result<Fitted<LogNormal>> {
    let (xs, ws, area, lo, hi) = pseudo_sample(h, opts)?;
    let start = mle::fit_lognormal(&xs, Some(&ws))?.dist;
    let mass = start.cdf(hi) - start.cdf(lo.max(0.0));
    let alpha0 = if mass > 0.0 { area / mass } else { 1.0 };
    ls_fit(
        h,
        opts,
        "log-normal",
        &["alpha", "mu", "sigma"],
        |p| {
            (p[0] > 0.0 && p[2] > 0.0 && p[1].is_finite()).then_some(LogNormal {
                alpha: p[0],
                mu: p[1],
                sigma: p[2],
            })
        },
        vec![alpha0, start.mu, start.sigma],
    )
}

fn amplitude0<D: ContinuousDistribution>(d: &D, area: f64, lo: f64, hi: f64) -> f64 {
    let mass = d.cdf(hi) - d.cdf(lo);
    if mass > 0.0 {
        area / mass
    } else {
        1.0
    }
}

/// LS fit of amplitude × gamma(k, θ). Parameters amplitude, k, theta.
pub fn fit_ls_gamma(h: &Histogram, opts: &LsOptions) -> Result<Fitted<Scaled<Gamma>>> {
    let (xs, ws, area, lo, hi) = pseudo_sample(h, opts)?;
    let g = mle::fit_gamma(&xs, Some(&ws))?.dist;
    let a0 = amplitude0(&g, area, lo, hi);
    ls_fit(
        h,
        opts,
        "gamma",
        &["amplitude", "k", "theta"],
        |p| {
            (p[0] > 0.0 && p[1] > 0.0 && p[2] > 0.0).then_some(Scaled {
                amplitude: p[0],
                dist: Gamma {
                    k: p[1],
                    theta: p[2],
                },
            })
        },
        vec![a0, g.k, g.theta],
    )
}

/// LS fit of amplitude × Maxwell(a). Parameters amplitude, a.
pub fn fit_ls_maxwell(h: &Histogram, opts: &LsOptions) -> Result<Fitted<Scaled<Maxwell>>> {
    let (xs, ws, area, lo, hi) = pseudo_sample(h, opts)?;
    let d = mle::fit_maxwell(&xs, Some(&ws))?.dist;
    let a0 = amplitude0(&d, area, lo, hi);
    ls_fit(
        h,
        opts,
        "Maxwell",
        &["amplitude", "a"],
        |p| {
            (p[0] > 0.0 && p[1] > 0.0).then_some(Scaled {
                amplitude: p[0],
                dist: Maxwell { a: p[1] },
            })
        },
        vec![a0, d.a],
    )
}

/// LS fit of amplitude × Lévy(location, c) with the location fixed. Parameters amplitude, c.
pub fn fit_ls_levy(h: &Histogram, opts: &LsOptions, location: f64) -> Result<Fitted<Scaled<Levy>>> {
    let (xs, ws, area, lo, hi) = pseudo_sample(h, opts)?;
    let d = mle::fit_levy(&xs, Some(&ws), Some(location))?.dist;
    let a0 = amplitude0(&d, area, lo, hi);
    ls_fit(
        h,
        opts,
        "Levy",
        &["amplitude", "c"],
        |p| {
            (p[0] > 0.0 && p[1] > 0.0).then_some(Scaled {
                amplitude: p[0],
                dist: Levy {
                    mu: location,
                    c: p[1],
                },
            })
        },
        vec![a0, d.c],
    )
}
