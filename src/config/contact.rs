//! `[contact]`: the force law's coefficients. The section deserialises straight into the
//! engine's [`ContactLaw`] (its defaults are the paper's); its ranges are checked here, so the
//! engine knows nothing of files.

use super::{Checks, ConfigError, NON_NEGATIVE, POSITIVE};
use crate::dem::ContactLaw;

impl ContactLaw {
    /// Stiffnesses > 0; dampings and friction >= 0; with rotation, rolling_friction in [0, 1],
    /// rolling_stiffness > 0 and rolling_damping in [0, 1]; without, rolling_friction 0.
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
        )?;
        if !self.rotation && self.rolling_friction != 0.0 {
            return Err(c.invalid(
                "rolling_friction",
                format!("{}", self.rolling_friction),
                "must be 0 without rotation (rolling resistance acts on spinning grains: set \
                 contact.rotation = true, or remove rolling_friction)",
            ));
        }
        c.number(
            "rolling_friction",
            self.rolling_friction,
            (0.0..=1.0).contains(&self.rolling_friction),
            "must be a finite number in [0, 1]",
        )?;
        c.number(
            "rolling_stiffness",
            self.rolling_stiffness,
            self.rolling_stiffness > 0.0,
            POSITIVE,
        )?;
        c.number(
            "rolling_damping",
            self.rolling_damping,
            (0.0..=1.0).contains(&self.rolling_damping),
            "must be a finite number in [0, 1] (a fraction of the critical rolling damping)",
        )
    }
}
