//! `[contact]`: the force law's coefficients, checked here and handed to the engine as its
//! [`ContactLaw`](crate::dem::ContactLaw).

use super::{Checks, ConfigError, NON_NEGATIVE, POSITIVE};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSection {
    /// Normal stiffness k_n (N/m).
    pub kn: f64,
    /// Tangential stiffness k_t (N/m).
    pub kt: f64,
    /// Normal damping eta_n (kg/s).
    pub eta_n: f64,
    /// Tangential damping eta_t (kg/s).
    pub eta_t: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Normal damping of floor contacts eta_f (kg/s).
    pub eta_floor: f64,
    /// Clamp the normal force so that the dashpot never pulls (the paper does not).
    pub clamp_normal: bool,
}

impl Default for ContactSection {
    fn default() -> Self {
        let l = crate::dem::ContactLaw::default();
        ContactSection {
            kn: l.kn,
            kt: l.kt,
            eta_n: l.eta_n,
            eta_t: l.eta_t,
            mu: l.mu,
            eta_floor: l.eta_floor,
            clamp_normal: l.clamp_normal,
        }
    }
}

impl ContactSection {
    pub fn law(&self) -> crate::dem::ContactLaw {
        crate::dem::ContactLaw {
            kn: self.kn,
            kt: self.kt,
            eta_n: self.eta_n,
            eta_t: self.eta_t,
            mu: self.mu,
            eta_floor: self.eta_floor,
            clamp_normal: self.clamp_normal,
        }
    }
}

impl ContactSection {
    /// Stiffnesses > 0; dampings and friction >= 0.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "contact");
        c.number("kn", self.kn, self.kn > 0.0, POSITIVE)?;
        c.number("kt", self.kt, self.kt > 0.0, POSITIVE)?;
        c.number("eta_n", self.eta_n, self.eta_n >= 0.0, NON_NEGATIVE)?;
        c.number("eta_t", self.eta_t, self.eta_t >= 0.0, NON_NEGATIVE)?;
        c.number("mu", self.mu, self.mu >= 0.0, NON_NEGATIVE)?;
        c.number(
            "eta_floor",
            self.eta_floor,
            self.eta_floor >= 0.0,
            NON_NEGATIVE,
        )
    }
}
