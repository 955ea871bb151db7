//! `[sweep]`: the impacts to inject (speeds, angles, repeats), how ejecta are counted, when an
//! injection stops, and the faster computations (free-flight skip, active set).

use super::{Checks, ConfigError, POSITIVE};
use serde::{Deserialize, Serialize};

/// How ejecta are counted (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SweepMode {
    /// Every grain stays in the simulation; each is recorded the first time it reaches z0.
    Study,
    /// A recorded grain leaves the simulation at once: only the first impact's splash counts.
    SingleImpact,
}

/// Which airborne grains the stopping rule lets fly at the stop (condition 2 of the rule,
/// docs/model.md §5.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Airborne {
    /// "none": every grain must touch a grain or the floor.
    #[serde(rename = "none")]
    Nothing,
    /// Grains that have stayed below z0 since the launch (hops inside the bed's surface, with
    /// energy from the bed) may still fly; a grain that has been at or above z0 (the incident
    /// grain, and in study mode the recorded ones) must have landed.
    BelowZ0,
}

impl SweepMode {
    pub fn as_str(self) -> &'static str {
        match self {
            SweepMode::Study => "study",
            SweepMode::SingleImpact => "single-impact",
        }
    }

    /// The mode named `s` ("study" or "single-impact").
    pub fn parse(s: &str) -> Option<SweepMode> {
        match s {
            "study" => Some(SweepMode::Study),
            "single-impact" => Some(SweepMode::SingleImpact),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sweep {
    /// Impact speeds v_i (m/s).
    pub speeds: Vec<f64>,
    /// Impact angles theta_i below the horizontal (degrees).
    pub angles: Vec<f64>,
    /// Injections per (speed, angle) cell, each with its own random x0.
    pub injections_per_cell: u64,
    /// Master seed; each injection's seed is derived from it and the injection's values.
    pub seed: u64,
    /// Counting mode: "study" or "single-impact".
    pub mode: SweepMode,
    /// Hard cap on one injection's physical time (s).
    pub max_time: f64,
    /// An injection may stop once the grains' kinetic energy is below this fraction of the
    /// incident grain's.
    pub energy_fraction: f64,
    /// Airborne grains allowed at the stop: "below-z0" or "none".
    pub airborne: Airborne,
    /// Free-flight skip (off by default; on with the active set in `data/paper.toml`, where the
    /// two are shown statistically equivalent to the exact computation in study mode;
    /// docs/validation.md): while the bed is at rest by the `[relax]` criterion and the only moving
    /// grains fly touching nothing, advance them along their parabolas to just before the first
    /// comes within reach of the bed, another flying grain, or z0 on its way up.
    pub free_flight: bool,
    /// Active set (off by default; on in the presets): grains at rest far from moving ones are
    /// frozen, and woken when a neighbour moves; docs/model.md §5.7. Both off: the exact
    /// computation, every grain integrated every step.
    pub active_set: bool,
    /// With the active set: a grain slower than this (m/s)...
    pub sleep_speed: f64,
    /// ...whose net acceleration is below this (m/s^2) is quiet; quiet grains with quiet
    /// neighbours freeze.
    pub sleep_acceleration: f64,
    /// With the active set: a frozen grain wakes when a listed awake neighbour is at least this
    /// fast (m/s)...
    pub wake_speed: f64,
    /// ...or accelerated by at least this (m/s^2).
    pub wake_acceleration: f64,
    /// With the active set: consecutive quiet checks, 100 steps apart, before a grain may
    /// freeze (1 to 255). Written only when not the default, so that the configs (and the
    /// content hashes) of files made before it existed are unchanged.
    #[serde(skip_serializing_if = "is_default_quiet_checks")]
    pub quiet_checks: u32,
    /// Ejection heights, in units of the mean diameter d̄ above the bed's top z_b: a grain is
    /// recorded at its first upward crossing of z_b + h d̄ for each listed h (default `[1.0]`,
    /// the published z0 = z_b + d̄). The first listed height is the primary one: the records of
    /// `/ejecta` with `height_index` 0, the height a grain leaves at in single-impact mode, and
    /// the one the per-injection and per-cell figures use. The stopping rule, the freeze rule and
    /// the free-flight skip use the lowest. Written only when not the default, so that the
    /// configs (and content hashes) of files made before it existed are unchanged.
    #[serde(skip_serializing_if = "is_default_heights")]
    pub heights: Vec<f64>,
    /// Diameter of the incident grain (m; default 240e-6, the recipe's mean d̄). Its size and
    /// mass only: the launch height, the ejection heights and √(g d̄) stay tied to d̄. Written
    /// only when not the default, so that the configs (and content hashes) of files made before
    /// it existed are unchanged.
    #[serde(skip_serializing_if = "is_default_incident_diameter")]
    pub incident_diameter: f64,
}

fn is_default_incident_diameter(d: &f64) -> bool {
    d.to_bits() == crate::params::D_MEAN.to_bits()
}

fn is_default_heights(h: &[f64]) -> bool {
    h == [1.0]
}

fn is_default_quiet_checks(q: &u32) -> bool {
    *q == crate::dem::active::QUIET_CHECKS as u32
}

impl Default for Sweep {
    fn default() -> Self {
        Sweep {
            speeds: vec![1.5, 2.0, 3.0, 4.0],
            angles: (1..=18).map(|k| 5.0 * k as f64).collect(),
            injections_per_cell: 100,
            seed: 1,
            mode: SweepMode::Study,
            max_time: 1.0,
            energy_fraction: 3e-3,
            airborne: Airborne::BelowZ0,
            free_flight: false,
            active_set: false,
            sleep_speed: 1e-3,
            sleep_acceleration: 100.0,
            wake_speed: 1e-3,
            wake_acceleration: 100.0,
            quiet_checks: crate::dem::active::QUIET_CHECKS as u32,
            heights: vec![1.0],
            incident_diameter: crate::params::D_MEAN,
        }
    }
}

impl Sweep {
    /// The canonical TOML text of this section (what the inject stage's provenance hashes).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("sweep section serialises")
    }

    /// Number of injections of the whole sweep.
    pub fn total(&self) -> u64 {
        (self.speeds.len() * self.angles.len()) as u64 * self.injections_per_cell
    }

    /// The cells, the stopping rule, the active set's thresholds, the heights and the quiet
    /// checks. The upper end of `incident_diameter`, below the box's length / 3, is checked by
    /// `Config::validate` (it needs `[box]`).
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "sweep");
        self.validate_cells(&c)?;
        c.number("max_time", self.max_time, self.max_time > 0.0, POSITIVE)?;
        c.number(
            "energy_fraction",
            self.energy_fraction,
            self.energy_fraction > 0.0 && self.energy_fraction < 1.0,
            "must be in (0, 1)",
        )?;
        self.validate_active_set(&c)?;
        self.validate_heights(&c)?;
        if !(1..=255).contains(&self.quiet_checks) {
            return Err(c.invalid(
                "quiet_checks",
                self.quiet_checks.to_string(),
                "must be an integer from 1 to 255",
            ));
        }
        c.number(
            "incident_diameter",
            self.incident_diameter,
            self.incident_diameter > 0.0,
            INCIDENT_DIAMETER_RANGE,
        )
    }

    /// At least one speed (each > 0) and one angle (each in (0, 90]), none repeated; at least
    /// one injection per cell.
    fn validate_cells(&self, c: &Checks) -> Result<(), ConfigError> {
        if self.speeds.is_empty() || self.angles.is_empty() {
            let key = if self.speeds.is_empty() {
                "speeds"
            } else {
                "angles"
            };
            return Err(c.invalid(key, "[]", "needs at least one value"));
        }
        for (k, &v) in self.speeds.iter().enumerate() {
            c.number(&format!("speeds[{k}]"), v, v > 0.0, POSITIVE)?;
        }
        for (k, &a) in self.angles.iter().enumerate() {
            c.number(
                &format!("angles[{k}]"),
                a,
                a > 0.0 && a <= 90.0,
                "must be in (0, 90] degrees below the horizontal",
            )?;
        }
        no_repeats(c, "speeds", &self.speeds)?;
        no_repeats(c, "angles", &self.angles)?;
        if self.injections_per_cell == 0 {
            return Err(c.invalid("injections_per_cell", "0", "must be >= 1"));
        }
        Ok(())
    }

    /// Sleep thresholds > 0, wake thresholds at least the sleep ones.
    fn validate_active_set(&self, c: &Checks) -> Result<(), ConfigError> {
        c.number(
            "sleep_speed",
            self.sleep_speed,
            self.sleep_speed > 0.0,
            POSITIVE,
        )?;
        c.number(
            "sleep_acceleration",
            self.sleep_acceleration,
            self.sleep_acceleration > 0.0,
            POSITIVE,
        )?;
        c.number(
            "wake_speed",
            self.wake_speed,
            self.wake_speed >= self.sleep_speed,
            "must be at least sweep.sleep_speed",
        )?;
        c.number(
            "wake_acceleration",
            self.wake_acceleration,
            self.wake_acceleration >= self.sleep_acceleration,
            "must be at least sweep.sleep_acceleration",
        )
    }

    /// 1 to 16 heights, each in (0, 20] mean diameters, none repeated.
    fn validate_heights(&self, c: &Checks) -> Result<(), ConfigError> {
        if self.heights.is_empty() || self.heights.len() > 16 {
            return Err(c.invalid(
                "heights",
                format!("{:?}", self.heights),
                "needs 1 to 16 heights (units of the mean diameter above z_b)",
            ));
        }
        for (k, &h) in self.heights.iter().enumerate() {
            c.number(
                &format!("heights[{k}]"),
                h,
                h > 0.0 && h <= 20.0,
                "must be in (0, 20] mean diameters above z_b",
            )?;
        }
        no_repeats(c, "heights", &self.heights)
    }
}

/// The allowed incident diameters; the upper end is checked by `Config::validate`.
pub(super) const INCIDENT_DIAMETER_RANGE: &str = "must be > 0 and below box.length / 3 (m)";

/// `list` (the field `key`) must not hold a value twice.
fn no_repeats(c: &Checks, key: &str, list: &[f64]) -> Result<(), ConfigError> {
    let mut v = list.to_vec();
    v.sort_by(f64::total_cmp);
    if v.windows(2).any(|w| w[0] == w[1]) {
        return Err(c.invalid(key, format!("{list:?}"), "must not repeat a value"));
    }
    Ok(())
}
