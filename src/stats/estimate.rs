//! A value with its standard error, and the per-cell splash-function summary made of them.

/// A value and its standard error.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    pub mean: f64,
    pub se: f64,
}

/// Bit for bit: an estimate read back from a file equals the one written, NaN included.
impl PartialEq for Estimate {
    fn eq(&self, o: &Estimate) -> bool {
        self.mean.to_bits() == o.mean.to_bits() && self.se.to_bits() == o.se.to_bits()
    }
}

impl Estimate {
    /// Mean and standard error of the mean of independent values (NaN when empty; the error is
    /// NaN for a single value).
    pub fn of(values: &[f64]) -> Estimate {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        Estimate {
            mean,
            se: (var / n).sqrt(),
        }
    }

    /// A ratio of sums over clusters, sum(y_k) / sum(n_k), with the standard error of the
    /// ratio estimator: the ejecta of one injection are not independent of each other.
    pub fn ratio(y: &[f64], n: &[f64]) -> Estimate {
        let k = y.len() as f64;
        let (sy, sn) = (y.iter().sum::<f64>(), n.iter().sum::<f64>());
        let mean = sy / sn;
        let nbar = sn / k;
        let var = y
            .iter()
            .zip(n)
            .map(|(yk, nk)| ((yk - mean * nk) / nbar).powi(2))
            .sum::<f64>()
            / (k * (k - 1.0));
        Estimate {
            mean,
            se: var.sqrt(),
        }
    }
}

/// The splash function of one (speed, angle) cell, each figure with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellSummary {
    pub speed: f64,
    pub angle: f64,
    pub injections: u64,
    /// Bed ejecta per injection.
    pub bed_ejecta: Estimate,
    /// Fraction of injections with a rebound.
    pub rebound_probability: Estimate,
    /// Rebound speed over impact speed, over the injections with a rebound (m/s per m/s).
    pub restitution: Estimate,
    /// Mean speed of the bed ejecta (m/s), a ratio over injections.
    pub ejecta_speed: Estimate,
    /// Mass of the bed ejecta per injection (kg).
    pub ejected_mass: Estimate,
}
