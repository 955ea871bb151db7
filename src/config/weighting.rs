//! `[weighting]`: how the impact-angle cells of one speed are superposed, and the bins of the
//! weighted distributions.

use super::{Checks, ConfigError, NON_NEGATIVE, POSITIVE};
use serde::{Deserialize, Serialize};

/// The impact-angle weight function of docs/model.md §7.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightKind {
    /// f(theta_i) = (1/A) exp(-theta_i/B), the same at every impact speed.
    Exponential,
    /// A joint table of weights per (impact speed, impact angle).
    Table,
}

/// A joint weight table: `weights[i][j]` is the weight of (speeds[i], angles[j]).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WeightTable {
    /// Impact speeds of the rows (m/s).
    pub speeds: Vec<f64>,
    /// Impact angles of the columns (deg).
    pub angles: Vec<f64>,
    /// One row per speed, one weight per angle (any non-negative scale).
    pub weights: Vec<Vec<f64>>,
}

impl WeightTable {
    /// The weight of the cell (speed, angle), if the table has it (values matched to 1e-9).
    pub fn lookup(&self, speed: f64, angle: f64) -> Option<f64> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
        let i = self.speeds.iter().position(|&s| close(s, speed))?;
        let j = self.angles.iter().position(|&a| close(a, angle))?;
        self.weights.get(i)?.get(j).copied()
    }
}

/// Section `[weighting]`: how the impact-angle cells of one speed are superposed
/// (docs/model.md §7), and the histogram bins of the weighted distributions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weighting {
    /// "exponential" (parameters a, b) or "table" (section [weighting.table]).
    pub kind: WeightKind,
    /// A of the exponential impact-angle distribution (deg).
    pub a: f64,
    /// B of the exponential impact-angle distribution (deg).
    pub b: f64,
    /// true: every injection of a cell carries the cell's weight / injections in the cell, so a
    /// cell with more ejecta per impact counts more (the physical superposition); false: each
    /// cell's distribution is normalised to 1 before weighting.
    pub per_injection: bool,
    /// Width of the ejection-angle bins (deg), on [0, angle_max].
    pub angle_bin_width: f64,
    /// Upper end of the ejection-angle histogram (deg).
    pub angle_max: f64,
    /// Width of the v* bins (dimensionless), on [0, vstar_max].
    pub vstar_bin_width: f64,
    /// Upper end of the v* histogram (dimensionless).
    pub vstar_max: f64,
    /// The joint table (kind = "table").
    pub table: WeightTable,
    /// The ejection height to analyse, one of `[sweep] heights` (mean diameters above z_b;
    /// default 1.0, the published one). Written only when not the default.
    #[serde(skip_serializing_if = "is_default_height")]
    pub height: f64,
    /// Which velocity of an ejectum is analysed: "crossing" (as it crosses z0, the published
    /// definition; the default) or "lift-off" (when it last lost contact before crossing).
    /// Written only when not the default.
    #[serde(skip_serializing_if = "is_default_velocity")]
    pub velocity: Velocity,
    /// Analyse only the injections made on one bed of a several-bed sweep (`[run] beds`):
    /// its 0-based position in that list (injection k ran on bed k mod their number). Absent
    /// (the default): every injection.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed: Option<u64>,
    /// Ejection-time windows (s, time of the z0 crossing since the incident grain's first
    /// contact): the edges between them, e.g. `[0.002]` for "the first 2 ms" and "after". With
    /// edges, `splash weight` also stores each window's bed ejecta (v* and v_z*) and `splash
    /// fit` fits them with a power law above a fitted cut-off and the other families. Empty
    /// (the default): no windows. Written only when not empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub time_windows: Vec<f64>,
}

/// Which velocity of an ejectum the analysis uses (`[weighting] velocity`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Velocity {
    /// At the upward crossing of z0 (the published definition).
    #[default]
    Crossing,
    /// At the grain's last lift-off before the crossing.
    LiftOff,
}

fn is_default_velocity(v: &Velocity) -> bool {
    *v == Velocity::Crossing
}

fn is_default_height(h: &f64) -> bool {
    *h == 1.0
}

impl Default for Weighting {
    fn default() -> Self {
        Weighting {
            kind: WeightKind::Exponential,
            a: 7.4,
            b: 36.3,
            per_injection: true,
            angle_bin_width: 5.0,
            angle_max: 180.0,
            vstar_bin_width: 0.1,
            vstar_max: 5.0,
            table: WeightTable::default(),
            height: 1.0,
            velocity: Velocity::Crossing,
            bed: None,
            time_windows: Vec::new(),
        }
    }
}

impl Weighting {
    /// a, b > 0; the bins (see each); increasing time-window edges > 0; with kind = "table",
    /// the table. `height` and `bed` are checked by the weight stage, against the heights and
    /// the beds of the sweep it reads.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "weighting");
        c.number("a", self.a, self.a > 0.0, POSITIVE)?;
        c.number("b", self.b, self.b > 0.0, POSITIVE)?;
        c.number(
            "angle_max",
            self.angle_max,
            self.angle_max > 0.0 && self.angle_max <= 180.0,
            "must be in (0, 180] degrees",
        )?;
        c.number(
            "angle_bin_width",
            self.angle_bin_width,
            self.angle_bin_width > 0.0 && self.angle_bin_width <= self.angle_max / 2.0,
            "must be > 0 and at most weighting.angle_max / 2",
        )?;
        c.number("vstar_max", self.vstar_max, self.vstar_max > 0.0, POSITIVE)?;
        c.number(
            "vstar_bin_width",
            self.vstar_bin_width,
            self.vstar_bin_width > 0.0 && self.vstar_bin_width <= self.vstar_max / 2.0,
            "must be > 0 and at most weighting.vstar_max / 2",
        )?;
        for (i, &t) in self.time_windows.iter().enumerate() {
            let after_previous = i == 0 || t > self.time_windows[i - 1];
            c.number(
                &format!("time_windows[{i}]"),
                t,
                t > 0.0 && after_previous,
                "must be a finite time > 0 (s), each edge after the one before",
            )?;
        }
        if self.kind == WeightKind::Table {
            self.table.validate(&c)?;
        }
        Ok(())
    }
}

impl WeightTable {
    /// Speeds and angles given, one row per speed of one weight per angle, each weight >= 0.
    fn validate(&self, c: &Checks) -> Result<(), ConfigError> {
        if self.speeds.is_empty() || self.angles.is_empty() {
            return Err(c.invalid(
                "table",
                "empty",
                "kind = \"table\" needs weighting.table.speeds, .angles and .weights",
            ));
        }
        if self.weights.len() != self.speeds.len()
            || self.weights.iter().any(|r| r.len() != self.angles.len())
        {
            return Err(c.invalid(
                "table.weights",
                format!("{} rows", self.weights.len()),
                format!(
                    "needs one row per speed ({}) of one weight per angle ({})",
                    self.speeds.len(),
                    self.angles.len()
                ),
            ));
        }
        for (i, r) in self.weights.iter().enumerate() {
            for (j, &v) in r.iter().enumerate() {
                c.number(
                    &format!("table.weights[{i}][{j}]"),
                    v,
                    v >= 0.0,
                    NON_NEGATIVE,
                )?;
            }
        }
        Ok(())
    }
}
