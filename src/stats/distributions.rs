//! The candidate distribution families of docs/model.md §8, each with its parameters, pdf,
//! log-pdf, cdf and a sampler (used by tests and synthetic studies).
//!
//! Two families carry a free amplitude because the published fits are curve fits to histograms:
//! [`Exponential`] is f(θ) = (1/A) exp(−θ/B) and [`LogNormal`] is alpha × the log-normal density.
//! They are probability densities only when A = B (on [0, ∞)) and alpha = 1; their cdf is the
//! integral of the curve from 0 (so it tends to B/A or alpha), and their samplers always draw from
//! the normalised shape. [`TruncatedExponential`] is the exponential normalised on [lo, hi], the
//! form the maximum-likelihood fit uses. [`Maxwell`] is the 3-D Maxwell–Boltzmann speed
//! distribution with scale a, f(v) = sqrt(2/π) v² / a³ exp(−v²/(2a²)).

use super::{Result, StatsError};
use rand::Rng;
use statrs::function::erf::{erf, erfc};
use statrs::function::gamma::{gamma_lr, gamma_ur, ln_gamma};
use std::f64::consts::{PI, SQRT_2};

/// A one-dimensional continuous distribution (or amplitude × distribution, see the module doc).
pub trait ContinuousDistribution {
    /// Family name, e.g. "log-normal".
    fn family(&self) -> &'static str;
    /// Parameter names, in the order of [`ContinuousDistribution::params`].
    fn param_names(&self) -> Vec<&'static str>;
    /// Parameter values.
    fn params(&self) -> Vec<f64>;
    /// Density (curve value) at x; 0 outside the support.
    fn pdf(&self, x: f64) -> f64;
    /// Natural log of [`ContinuousDistribution::pdf`]; −∞ outside the support.
    fn ln_pdf(&self, x: f64) -> f64;
    /// Integral of the pdf from the lower end of the support to x.
    fn cdf(&self, x: f64) -> f64;
    /// Integral of the pdf from x to the upper end of the support, computed without the
    /// cancellation of 1 − cdf where a family allows (the truncated fits of `stats::tail`
    /// divide by it far out in the tail).
    fn survival(&self, x: f64) -> f64 {
        self.cdf(f64::INFINITY) - self.cdf(x)
    }
    /// One draw from the normalised shape.
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64
    where
        Self: Sized;
    /// `n` draws from the normalised shape.
    fn sample_n<R: Rng + ?Sized>(&self, rng: &mut R, n: usize) -> Vec<f64>
    where
        Self: Sized,
    {
        (0..n).map(|_| self.sample(rng)).collect()
    }
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(StatsError::Invalid(format!(
            "{name} = {v} must be finite and > 0"
        )))
    }
}

/// A uniform draw in (0, 1].
pub(crate) fn uniform_open0<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    1.0 - rng.random::<f64>()
}

/// A standard normal draw (Box–Muller).
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = uniform_open0(rng);
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// The standard normal cdf Φ(z).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / SQRT_2)
}

/// The exponential angle curve f(θ) = (1/A) exp(−θ/B) on θ ≥ 0 (degrees, or any unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exponential {
    /// Amplitude parameter A (f(0) = 1/A).
    pub a: f64,
    /// Decay length B.
    pub b: f64,
}

impl Exponential {
    /// The curve with given A and B (both > 0).
    pub fn new(a: f64, b: f64) -> Result<Self> {
        positive("A", a)?;
        positive("B", b)?;
        Ok(Exponential { a, b })
    }
    /// The normalised density on [0, ∞): A = B.
    pub fn density(b: f64) -> Result<Self> {
        Self::new(b, b)
    }
}

impl ContinuousDistribution for Exponential {
    fn family(&self) -> &'static str {
        "exponential"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["A", "B"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.a, self.b]
    }
    fn pdf(&self, x: f64) -> f64 {
        if x < 0.0 {
            0.0
        } else {
            (-x / self.b).exp() / self.a
        }
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        if x < 0.0 {
            f64::NEG_INFINITY
        } else {
            -x / self.b - self.a.ln()
        }
    }
    fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            -(self.b / self.a) * (-x / self.b).exp_m1()
        }
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        -self.b * uniform_open0(rng).ln()
    }
}

/// The exponential exp(−θ/B) normalised on [lo, hi] (hi may be +∞): f(θ) = (1/A) exp(−θ/B)
/// with A = B (exp(−lo/B) − exp(−hi/B)), see [`TruncatedExponential::a`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruncatedExponential {
    /// Decay length B.
    pub b: f64,
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range (may be +∞).
    pub hi: f64,
}

impl TruncatedExponential {
    /// B > 0 and lo < hi (lo finite).
    pub fn new(b: f64, lo: f64, hi: f64) -> Result<Self> {
        positive("B", b)?;
        if !(lo.is_finite() && hi > lo) {
            return Err(StatsError::Invalid(format!(
                "range [{lo}, {hi}] must have finite lo < hi"
            )));
        }
        Ok(TruncatedExponential { b, lo, hi })
    }
    /// The amplitude A of the same curve written as (1/A) exp(−θ/B): A = B (e^{−lo/B} − e^{−hi/B}).
    pub fn a(&self) -> f64 {
        self.b * ((-self.lo / self.b).exp() - (-self.hi / self.b).exp())
    }
    /// ln of the normaliser relative to lo: ln(B (1 − e^{−(hi−lo)/B})).
    fn ln_norm_shifted(&self) -> f64 {
        let l = self.hi - self.lo;
        (self.b * -(-l / self.b).exp_m1()).ln()
    }
}

impl ContinuousDistribution for TruncatedExponential {
    fn family(&self) -> &'static str {
        "truncated exponential"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["B"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.b]
    }
    fn pdf(&self, x: f64) -> f64 {
        self.ln_pdf(x).exp()
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        if x < self.lo || x > self.hi {
            f64::NEG_INFINITY
        } else {
            -(x - self.lo) / self.b - self.ln_norm_shifted()
        }
    }
    fn cdf(&self, x: f64) -> f64 {
        if x <= self.lo {
            0.0
        } else if x >= self.hi {
            1.0
        } else {
            let l = self.hi - self.lo;
            (-(x - self.lo) / self.b).exp_m1() / (-l / self.b).exp_m1()
        }
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u = rng.random::<f64>();
        let l = self.hi - self.lo;
        // Inverse cdf: x = lo − B ln(1 + u (e^{−L/B} − 1)).
        let x = self.lo - self.b * (u * (-l / self.b).exp_m1()).ln_1p();
        x.clamp(self.lo, self.hi)
    }
}

/// The log-normal curve f(v) = alpha / (sqrt(2π) σ v) exp(−(ln v − μ)² / (2σ²)), v > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogNormal {
    /// Amplitude (1 for a density).
    pub alpha: f64,
    /// Mean of ln v.
    pub mu: f64,
    /// Standard deviation of ln v.
    pub sigma: f64,
}

impl LogNormal {
    /// The curve with amplitude alpha.
    pub fn new(alpha: f64, mu: f64, sigma: f64) -> Result<Self> {
        positive("alpha", alpha)?;
        positive("sigma", sigma)?;
        if !mu.is_finite() {
            return Err(StatsError::Invalid(format!("mu = {mu} must be finite")));
        }
        Ok(LogNormal { alpha, mu, sigma })
    }
    /// The probability density (alpha = 1).
    pub fn density(mu: f64, sigma: f64) -> Result<Self> {
        Self::new(1.0, mu, sigma)
    }
}

impl ContinuousDistribution for LogNormal {
    fn family(&self) -> &'static str {
        "log-normal"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["alpha", "mu", "sigma"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.alpha, self.mu, self.sigma]
    }
    fn pdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            self.ln_pdf(x).exp()
        }
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let z = (x.ln() - self.mu) / self.sigma;
        self.alpha.ln() - 0.5 * (2.0 * PI).ln() - self.sigma.ln() - x.ln() - 0.5 * z * z
    }
    fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            self.alpha * normal_cdf((x.ln() - self.mu) / self.sigma)
        }
    }
    fn survival(&self, x: f64) -> f64 {
        if x <= 0.0 {
            self.alpha
        } else {
            self.alpha * 0.5 * erfc((x.ln() - self.mu) / (self.sigma * SQRT_2))
        }
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        (self.mu + self.sigma * standard_normal(rng)).exp()
    }
}

/// The 3-D Maxwell–Boltzmann speed density with scale a:
/// f(v) = sqrt(2/π) v² / a³ exp(−v² / (2a²)), v ≥ 0 (mean 2a sqrt(2/π)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maxwell {
    /// Scale a (the per-component standard deviation).
    pub a: f64,
}

impl Maxwell {
    /// a > 0.
    pub fn new(a: f64) -> Result<Self> {
        positive("a", a)?;
        Ok(Maxwell { a })
    }
}

impl ContinuousDistribution for Maxwell {
    fn family(&self) -> &'static str {
        "Maxwell"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["a"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.a]
    }
    fn pdf(&self, x: f64) -> f64 {
        if x < 0.0 {
            0.0
        } else {
            (2.0 / PI).sqrt() * x * x / self.a.powi(3) * (-x * x / (2.0 * self.a * self.a)).exp()
        }
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return f64::NEG_INFINITY;
        }
        0.5 * (2.0 / PI).ln() + 2.0 * x.ln() - 3.0 * self.a.ln() - x * x / (2.0 * self.a * self.a)
    }
    fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let y = x / self.a;
        erf(y / SQRT_2) - (2.0 / PI).sqrt() * y * (-y * y / 2.0).exp()
    }
    fn survival(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 1.0;
        }
        let y = x / self.a;
        erfc(y / SQRT_2) + (2.0 / PI).sqrt() * y * (-y * y / 2.0).exp()
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let (x, y, z) = (
            standard_normal(rng),
            standard_normal(rng),
            standard_normal(rng),
        );
        self.a * (x * x + y * y + z * z).sqrt()
    }
}

/// The gamma density with shape k and scale θ: f(x) = x^{k−1} e^{−x/θ} / (Γ(k) θ^k), x > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gamma {
    /// Shape k.
    pub k: f64,
    /// Scale θ.
    pub theta: f64,
}

impl Gamma {
    /// k > 0, θ > 0.
    pub fn new(k: f64, theta: f64) -> Result<Self> {
        positive("k", k)?;
        positive("theta", theta)?;
        Ok(Gamma { k, theta })
    }
}

/// A standard gamma draw (scale 1), Marsaglia–Tsang.
fn gamma_draw<R: Rng + ?Sized>(rng: &mut R, k: f64) -> f64 {
    if k < 1.0 {
        let u = uniform_open0(rng);
        return gamma_draw(rng, k + 1.0) * u.powf(1.0 / k);
    }
    let d = k - 1.0 / 3.0;
    let c = 1.0 / (9.0 * d).sqrt();
    loop {
        let x = standard_normal(rng);
        let v = 1.0 + c * x;
        if v <= 0.0 {
            continue;
        }
        let v = v * v * v;
        let u = uniform_open0(rng);
        if u.ln() < 0.5 * x * x + d - d * v + d * v.ln() {
            return d * v;
        }
    }
}

impl ContinuousDistribution for Gamma {
    fn family(&self) -> &'static str {
        "gamma"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["k", "theta"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.k, self.theta]
    }
    fn pdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            self.ln_pdf(x).exp()
        }
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return f64::NEG_INFINITY;
        }
        (self.k - 1.0) * x.ln() - x / self.theta - ln_gamma(self.k) - self.k * self.theta.ln()
    }
    fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            gamma_lr(self.k, x / self.theta)
        }
    }
    fn survival(&self, x: f64) -> f64 {
        if x <= 0.0 {
            1.0
        } else {
            gamma_ur(self.k, x / self.theta)
        }
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.theta * gamma_draw(rng, self.k)
    }
}

/// The Lévy density with location μ and scale c:
/// f(x) = sqrt(c/(2π)) exp(−c/(2(x−μ))) / (x−μ)^{3/2}, x > μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Levy {
    /// Location μ (the lower end of the support).
    pub mu: f64,
    /// Scale c.
    pub c: f64,
}

impl Levy {
    /// c > 0, μ finite.
    pub fn new(mu: f64, c: f64) -> Result<Self> {
        positive("c", c)?;
        if !mu.is_finite() {
            return Err(StatsError::Invalid(format!("mu = {mu} must be finite")));
        }
        Ok(Levy { mu, c })
    }
}

impl ContinuousDistribution for Levy {
    fn family(&self) -> &'static str {
        "Levy"
    }
    fn param_names(&self) -> Vec<&'static str> {
        vec!["mu", "c"]
    }
    fn params(&self) -> Vec<f64> {
        vec![self.mu, self.c]
    }
    fn pdf(&self, x: f64) -> f64 {
        if x <= self.mu {
            0.0
        } else {
            self.ln_pdf(x).exp()
        }
    }
    fn ln_pdf(&self, x: f64) -> f64 {
        let y = x - self.mu;
        if y <= 0.0 {
            return f64::NEG_INFINITY;
        }
        0.5 * (self.c / (2.0 * PI)).ln() - self.c / (2.0 * y) - 1.5 * y.ln()
    }
    fn cdf(&self, x: f64) -> f64 {
        let y = x - self.mu;
        if y <= 0.0 {
            0.0
        } else {
            erfc((self.c / (2.0 * y)).sqrt())
        }
    }
    fn survival(&self, x: f64) -> f64 {
        let y = x - self.mu;
        if y <= 0.0 {
            1.0
        } else {
            erf((self.c / (2.0 * y)).sqrt())
        }
    }
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        loop {
            let z = standard_normal(rng);
            if z != 0.0 {
                return self.mu + self.c / (z * z);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    /// survival(x) = 1 − cdf(x) where both can be computed, and stays accurate far out.
    #[test]
    fn survival_is_one_minus_cdf_and_keeps_its_precision_in_the_tail() {
        let ds: Vec<Box<dyn ContinuousDistribution>> = vec![
            Box::new(LogNormal::density(-0.3, 0.7).unwrap()),
            Box::new(Maxwell::new(0.6).unwrap()),
            Box::new(Gamma::new(0.4, 0.8).unwrap()),
            Box::new(Levy::new(0.0, 0.2).unwrap()),
        ];
        for d in &ds {
            for x in [0.05, 0.3, 1.0, 2.5] {
                let (s, c) = (d.survival(x), d.cdf(x));
                assert!(
                    (s - (1.0 - c)).abs() < 1e-12,
                    "{} at {x}: {s} vs {c}",
                    d.family()
                );
            }
        }
        // A gamma of shape 1e-6 keeps mass ~1e-6 E1(x) above x: 1 − cdf rounds it away.
        let g = Gamma::new(1e-6, 1.0).unwrap();
        let e1_of_1 = 0.219_383_934_395_520_3;
        assert!(
            (g.survival(1.0) / (1e-6 * e1_of_1) - 1.0).abs() < 1e-4,
            "{}",
            g.survival(1.0)
        );
        let m = Maxwell::new(1.0).unwrap();
        assert!(m.survival(12.0) > 0.0 && m.cdf(12.0) == 1.0);
    }

    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Trapezoid integral of the pdf from lo to hi compared with the cdf difference.
    fn check_pdf_cdf<D: ContinuousDistribution>(d: &D, lo: f64, hi: f64) {
        let n = 20000;
        let h = (hi - lo) / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let x = lo + i as f64 * h;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            s += w * d.pdf(x);
            let lp = d.ln_pdf(x);
            if d.pdf(x) > 1e-300 {
                assert!(
                    (lp - d.pdf(x).ln()).abs() < 1e-9,
                    "{} ln_pdf at {x}",
                    d.family()
                );
            }
        }
        s *= h;
        let c = d.cdf(hi) - d.cdf(lo);
        assert!(
            (s - c).abs() < 1e-6,
            "{}: ∫pdf = {s}, Δcdf = {c}",
            d.family()
        );
    }

    fn check_sampler<D: ContinuousDistribution>(d: &D, total: f64, probes: &[f64]) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let xs = d.sample_n(&mut rng, 40000);
        for &p in probes {
            let emp = xs.iter().filter(|&&x| x <= p).count() as f64 / xs.len() as f64;
            let model = d.cdf(p) / total;
            assert!(
                (emp - model).abs() < 0.012,
                "{} at {p}: {emp} vs {model}",
                d.family()
            );
        }
    }

    #[test]
    fn pdf_cdf_consistent_and_samplers_match() {
        let e = Exponential::new(8.2, 40.6).unwrap();
        check_pdf_cdf(&e, 0.0, 90.0);
        check_sampler(&e, 40.6 / 8.2, &[10.0, 40.0, 100.0]);
        let t = TruncatedExponential::new(40.0, 35.0, 180.0).unwrap();
        check_pdf_cdf(&t, 35.0, 180.0);
        assert!((t.cdf(180.0) - 1.0).abs() < 1e-12);
        assert!((t.pdf(50.0) - (-50.0f64 / 40.0).exp() / t.a()).abs() < 1e-12);
        check_sampler(&t, 1.0, &[40.0, 60.0, 100.0]);
        let t_inf = TruncatedExponential::new(30.0, 35.0, f64::INFINITY).unwrap();
        check_pdf_cdf(&t_inf, 35.0, 300.0);
        check_sampler(&t_inf, 1.0, &[40.0, 60.0, 100.0]);
        let l = LogNormal::new(0.129, 0.919f64.ln(), 0.668).unwrap();
        check_pdf_cdf(&l, 1e-6, 8.0);
        check_sampler(&l, 0.129, &[0.5, 1.0, 2.0]);
        let m = Maxwell::new(0.6).unwrap();
        check_pdf_cdf(&m, 0.0, 5.0);
        check_sampler(&m, 1.0, &[0.5, 1.0, 1.5]);
        for k in [0.6, 2.0, 5.0] {
            let g = Gamma::new(k, 0.5).unwrap();
            check_pdf_cdf(&g, 0.1, 10.0);
            check_sampler(&g, 1.0, &[0.3, 1.0, 2.0]);
        }
        let v = Levy::new(0.1, 0.5).unwrap();
        check_pdf_cdf(&v, 0.1, 50.0);
        check_sampler(&v, 1.0, &[0.3, 1.0, 5.0]);
    }
}
