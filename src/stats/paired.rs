//! Two sweeps of one plan compared figure by figure: the difference candidate − reference with
//! its standard error (that of the paired differences where the samples pair, else that of
//! independent samples), the 90 % interval of the relative difference, and the equivalence test
//! (two one-sided tests at 5 %: the interval inside ±margin of the reference value).

use super::Estimate;

/// z of the standard normal at 95% (one-sided 5%: the 90% two-sided interval).
pub const Z90: f64 = 1.644_853_626_951_472_2;

/// One compared figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Compared {
    pub quantity: String,
    /// Impact speed (m/s), or None for all injections together.
    pub speed: Option<f64>,
    pub reference: Estimate,
    pub candidate: Estimate,
    /// Standard error of the difference from paired injections (None: independent samples).
    pub paired_se: Option<f64>,
}

impl Compared {
    /// Candidate - reference and its standard error.
    pub fn difference(&self) -> Estimate {
        Estimate {
            mean: self.candidate.mean - self.reference.mean,
            se: self
                .paired_se
                .unwrap_or(self.reference.se.hypot(self.candidate.se)),
        }
    }

    /// The 90% interval of the relative difference (fractions of the reference value).
    pub fn interval90(&self) -> (f64, f64) {
        let d = self.difference();
        let r = self.reference.mean.abs();
        ((d.mean - Z90 * d.se) / r, (d.mean + Z90 * d.se) / r)
    }

    /// The 90% interval lies inside +-margin.
    pub fn equivalent(&self, margin: f64) -> bool {
        let (lo, hi) = self.interval90();
        lo > -margin && hi < margin
    }
}

/// Linearised contributions of each injection to the ratio sum(y) / sum(n): their mean is 0 and
/// their spread gives the ratio's error (as in [`Estimate::ratio`]).
pub fn ratio_terms(y: &[f64], n: &[f64]) -> Vec<f64> {
    let k = y.len() as f64;
    let (sy, sn) = (y.iter().sum::<f64>(), n.iter().sum::<f64>());
    let (r, nbar) = (sy / sn, sn / k);
    y.iter()
        .zip(n)
        .map(|(yk, nk)| (yk - r * nk) / nbar)
        .collect()
}

/// The standard deviation of the finite values among `replicates` (a bootstrap standard error).
pub fn replicate_spread(replicates: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = replicates.filter(|x| x.is_finite()).collect();
    Estimate::of(&v).se * (v.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_and_equivalence() {
        let c = Compared {
            quantity: "q".into(),
            speed: None,
            reference: Estimate {
                mean: 10.0,
                se: 0.1,
            },
            candidate: Estimate {
                mean: 10.2,
                se: 0.1,
            },
            paired_se: None,
        };
        let d = c.difference();
        assert!((d.mean - 0.2).abs() < 1e-12);
        assert!((d.se - 0.1 * 2f64.sqrt()).abs() < 1e-12);
        let (lo, hi) = c.interval90();
        assert!((lo - (0.2 - Z90 * d.se) / 10.0).abs() < 1e-12);
        assert!((hi - (0.2 + Z90 * d.se) / 10.0).abs() < 1e-12);
        // [-0.33%, +4.33%]: inside +-5%, not inside +-4%.
        assert!(c.equivalent(0.05));
        assert!(!c.equivalent(0.04));
        // A wide interval is not equivalence, however small the difference.
        let wide = Compared {
            reference: Estimate {
                mean: 10.0,
                se: 1.0,
            },
            candidate: Estimate {
                mean: 10.0,
                se: 1.0,
            },
            ..c
        };
        assert!(!wide.equivalent(0.05));
        // Paired: the error of the differences replaces the independent one.
        let paired = Compared {
            paired_se: Some(0.01),
            ..wide
        };
        assert!((paired.difference().se - 0.01).abs() < 1e-15);
        assert!(paired.equivalent(0.05));
    }

    #[test]
    fn ratio_terms_reproduce_the_ratio_error() {
        let y = [1.0, 2.5, 0.0, 4.0, 1.5];
        let n = [2.0, 3.0, 1.0, 5.0, 2.0];
        let t = ratio_terms(&y, &n);
        assert!(t.iter().sum::<f64>().abs() < 1e-12);
        let se = Estimate::of(&t).se;
        assert!((se - Estimate::ratio(&y, &n).se).abs() < 1e-12);
    }
}
