//! `[fit]`: the range of the ejection-angle fit, its least squares, and the bootstrap.

use super::{Checks, ConfigError};
use serde::{Deserialize, Serialize};

/// Section `[fit]`: the range of the ejection-angle fit and the bootstrap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitSection {
    /// Lower end of the ejection-angle fit (deg); the published fit uses theta_e >= 35.
    pub angle_min: f64,
    /// Upper end of the ejection-angle fit (deg).
    pub angle_max: f64,
    /// Bootstrap resamples (whole injections drawn with replacement).
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// How the ejection-angle histogram is normalised for its least-squares fit: "density"
    /// (probability per degree, the curve averaged over each bin; the default) or
    /// "fraction-per-bin" (the fraction of all ejecta in each bin, the curve taken at the bin
    /// centres: the paper's A, docs/reproduction.md §1). Written only when not the default.
    #[serde(skip_serializing_if = "is_default_angle_normalisation")]
    pub angle_normalisation: AngleNormalisation,
    /// The errors of the ejection-angle least squares: "poisson" (from the model, iterated; the
    /// default) or "unweighted" (every bin alike, on the linear histogram: what a plotting
    /// program's curve fit does by default). Written only when not the default.
    #[serde(skip_serializing_if = "is_default_angle_errors")]
    pub angle_errors: AngleErrors,
}

/// The normalisation of the ejection-angle histogram fitted by least squares (`[fit]
/// angle_normalisation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleNormalisation {
    /// Probability per degree; the curve averaged over each bin.
    #[default]
    Density,
    /// Fraction of all ejecta per bin; the curve at the bin centres.
    FractionPerBin,
}

/// The error model of the ejection-angle least squares (`[fit] angle_errors`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AngleErrors {
    /// Poisson errors from the model, iterated.
    #[default]
    Poisson,
    /// All bins weigh the same.
    Unweighted,
}

fn is_default_angle_normalisation(n: &AngleNormalisation) -> bool {
    *n == AngleNormalisation::Density
}

fn is_default_angle_errors(e: &AngleErrors) -> bool {
    *e == AngleErrors::Poisson
}

impl Default for FitSection {
    fn default() -> Self {
        FitSection {
            angle_min: 35.0,
            angle_max: 180.0,
            bootstrap_resamples: 200,
            seed: 1,
            angle_normalisation: AngleNormalisation::Density,
            angle_errors: AngleErrors::Poisson,
        }
    }
}

impl FitSection {
    /// 0 <= angle_min < angle_max <= 180; at least 2 bootstrap resamples.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "fit");
        c.number(
            "angle_min",
            self.angle_min,
            self.angle_min >= 0.0 && self.angle_min < self.angle_max,
            "must be >= 0 and below fit.angle_max",
        )?;
        c.number(
            "angle_max",
            self.angle_max,
            self.angle_max <= 180.0,
            "must be at most 180 degrees",
        )?;
        if self.bootstrap_resamples < 2 {
            return Err(c.invalid(
                "bootstrap_resamples",
                self.bootstrap_resamples.to_string(),
                "must be >= 2",
            ));
        }
        Ok(())
    }
}
