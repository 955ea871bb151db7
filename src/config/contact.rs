//! `[contact]`: the force law's coefficients. The section deserialises straight into the
//! engine's [`ContactLaw`] (its defaults are the paper's); its ranges are checked here, so the
//! engine knows nothing of files.

use super::{Checks, ConfigError, NON_NEGATIVE, POSITIVE};
use crate::dem::ContactLaw;

impl ContactLaw {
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
