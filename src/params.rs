//! What each stage reads of the configuration: one parameter struct per stage, built from a
//! [`Config`] and holding exactly the values the stage's computation uses. A stage takes its
//! struct, never the whole config; `prep` and `inject` see nothing else.
//!
//! Provenance: every output stores the config it was made with (its `config` attribute), and
//! `splash run` rebuilds the stage's struct from that stored text and compares it with the one
//! built from the current config ([`changed_fields`]). What is checked is therefore exactly
//! what the stage reads: a value read through the struct cannot change unnoticed, and a value
//! the stage does not read reruns nothing. No list of sections is kept by hand.

use crate::config::{
    Airborne, BedSection, BoxSection, Config, FitSection, Relax, SweepMode, Velocity, WeightKind,
    WeightTable, Weighting,
};
use crate::dem::{ActiveSetParams, SimParams};
use serde::Serialize;

/// d̄, the recipe's mean diameter (m): the launch height above the bed's top z_b, the unit of
/// the ejection heights and of √(g d̄). Tied to the published recipe (240 µm), not to the
/// incident grain, whose diameter is `[sweep] incident_diameter`.
pub const D_MEAN: f64 = 240e-6;

/// `splash generate`: the recipe, the box and the grains' material; the time step is stored
/// with the bed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GenerateParams {
    pub recipe: BedSection,
    #[serde(rename = "box")]
    pub box_: BoxSection,
    /// Grain density (kg/m^3): the masses.
    pub density: f64,
    /// Gravitational acceleration (m/s^2): the grains' initial acceleration.
    pub gravity: f64,
    /// The time step the bed will be integrated with (s), stored in the file.
    pub dt: f64,
}

impl GenerateParams {
    pub fn of(cfg: &Config) -> GenerateParams {
        GenerateParams {
            recipe: cfg.bed.clone(),
            box_: cfg.box_.clone(),
            density: cfg.material.density,
            gravity: cfg.material.gravity,
            dt: cfg.sim_params().dt,
        }
    }

    /// Mass of a grain of diameter `d` (kg).
    pub fn mass(&self, d: f64) -> f64 {
        mass(self.density, d)
    }
}

/// `splash relax`: the engine and the rest criterion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RelaxParams {
    pub sim: SimParams,
    pub rest: Relax,
}

impl RelaxParams {
    pub fn of(cfg: &Config) -> RelaxParams {
        RelaxParams {
            sim: cfg.sim_params(),
            rest: cfg.relax.clone(),
        }
    }
}

/// The grain shot into the bed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Incident {
    /// Diameter (m), `[sweep] incident_diameter`.
    pub diameter: f64,
    /// Mass (kg), from the diameter and the grains' density.
    pub mass: f64,
}

/// The injections of a sweep: the cells, how many per cell, the master seed, the box period
/// the launch positions are drawn on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPlan {
    /// Impact speeds (m/s).
    pub speeds: Vec<f64>,
    /// Impact angles below the horizontal (deg).
    pub angles: Vec<f64>,
    pub injections_per_cell: u64,
    pub seed: u64,
    /// Horizontal period (m).
    pub box_length: f64,
}

/// The stopping rule of an injection (the `inject` module's doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StopRule {
    /// Hard cap on the injection's physical time (s).
    pub max_time: f64,
    /// Kinetic energy left, as a fraction of the incident grain's.
    pub energy_fraction: f64,
    pub airborne: Airborne,
}

/// The free-flight skip's rule: the bed is at rest when every grain in contact is slower than
/// this (m/s, the `[relax]` criterion's speed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FreeFlight {
    pub rest_speed: f64,
}

/// `splash inject` (and what `trajectory`, `bench` and `check-stop` run): the engine, the sweep,
/// the counting mode, the ejection heights, the stopping rule, the active set and the
/// free-flight skip when on, and the incident grain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InjectParams {
    pub sim: SimParams,
    pub plan: SweepPlan,
    pub mode: SweepMode,
    /// Ejection heights, in units of [`D_MEAN`] above the bed's top; the first is the primary.
    pub heights: Vec<f64>,
    pub stop: StopRule,
    /// The active set's rules, when it is on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub active_set: Option<ActiveSetParams>,
    /// The free-flight skip's rule, when it is on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub free_flight: Option<FreeFlight>,
    pub incident: Incident,
}

impl InjectParams {
    pub fn of(cfg: &Config) -> InjectParams {
        let sw = &cfg.sweep;
        InjectParams {
            sim: cfg.sim_params(),
            plan: SweepPlan {
                speeds: sw.speeds.clone(),
                angles: sw.angles.clone(),
                injections_per_cell: sw.injections_per_cell,
                seed: sw.seed,
                box_length: cfg.box_.length,
            },
            mode: sw.mode,
            heights: sw.heights.clone(),
            stop: StopRule {
                max_time: sw.max_time,
                energy_fraction: sw.energy_fraction,
                airborne: sw.airborne,
            },
            active_set: sw.active_set.then(|| cfg.active_set_params()),
            free_flight: sw.free_flight.then_some(FreeFlight {
                rest_speed: cfg.relax.max_speed,
            }),
            incident: Incident {
                diameter: sw.incident_diameter,
                mass: mass(cfg.material.density, sw.incident_diameter),
            },
        }
    }
}

/// The impact-angle weight function (docs/model.md §7): what `weighting::cell_weights` reads.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightFn {
    /// f(θ_i) = (1/A) exp(−θ_i/B) (deg), the same at every impact speed.
    Exponential { a: f64, b: f64 },
    /// A joint table of weights per (impact speed, impact angle).
    Table(WeightTable),
}

impl WeightFn {
    pub fn of(w: &Weighting) -> WeightFn {
        match w.kind {
            WeightKind::Exponential => WeightFn::Exponential { a: w.a, b: w.b },
            WeightKind::Table => WeightFn::Table(w.table.clone()),
        }
    }

    /// The (unnormalised) weight of the cell (impact speed, impact angle).
    pub fn raw_weight(&self, speed: f64, angle: f64) -> Option<f64> {
        match self {
            WeightFn::Exponential { a, b } => Some((-angle / b).exp() / a),
            WeightFn::Table(t) => t.lookup(speed, angle),
        }
    }
}

/// The histogram bins of the weighted distributions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bins {
    /// Ejection-angle bin width (deg), on [0, angle_max].
    pub angle_bin_width: f64,
    pub angle_max: f64,
    /// v* bin width (dimensionless), on [0, vstar_max].
    pub vstar_bin_width: f64,
    pub vstar_max: f64,
}

impl Bins {
    pub fn of(w: &Weighting) -> Bins {
        Bins {
            angle_bin_width: w.angle_bin_width,
            angle_max: w.angle_max,
            vstar_bin_width: w.vstar_bin_width,
            vstar_max: w.vstar_max,
        }
    }
}

/// `splash weight`: the weight function, the histograms' bins and which ejecta are analysed.
/// `splash fit` reads the same struct back from the weighted file's stored config.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WeightParams {
    pub weights: WeightFn,
    pub bins: Bins,
    /// Each injection carries its cell's weight / injections in the cell (else each cell's
    /// distribution is normalised to 1).
    pub per_injection: bool,
    /// The ejection height analysed (units of d̄ above z_b).
    pub height: f64,
    pub velocity: Velocity,
    /// One bed of a several-bed sweep (its position in `[run] beds`), or every injection.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed: Option<u64>,
    /// Edges of the ejection-time windows (s).
    pub time_windows: Vec<f64>,
}

impl WeightParams {
    pub fn of(cfg: &Config) -> WeightParams {
        let w = &cfg.weighting;
        WeightParams {
            weights: WeightFn::of(w),
            bins: Bins::of(w),
            per_injection: w.per_injection,
            height: w.height,
            velocity: w.velocity,
            bed: w.bed,
            time_windows: w.time_windows.clone(),
        }
    }
}

/// `splash fit`: the `[fit]` section (the weighting comes with the weighted file).
pub type FitParams = FitSection;

/// `splash splash-function`: the weight function of the angle-weighted laws, g for √(g d̄), and
/// the bootstrap of the per-cell standard errors.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SplashFunctionParams {
    pub weights: WeightFn,
    /// Gravitational acceleration (m/s^2).
    pub gravity: f64,
    pub bootstrap_resamples: usize,
    pub seed: u64,
}

impl SplashFunctionParams {
    pub fn of(cfg: &Config) -> SplashFunctionParams {
        SplashFunctionParams {
            weights: WeightFn::of(&cfg.weighting),
            gravity: cfg.material.gravity,
            bootstrap_resamples: cfg.fit.bootstrap_resamples,
            seed: cfg.fit.seed,
        }
    }
}

/// Mass of a sphere of diameter `d` (m) and density `density` (kg/m^3), in kg.
pub fn mass(density: f64, d: f64) -> f64 {
    density * std::f64::consts::PI * d * d * d / 6.0
}

/// The fields in which two parameter structs differ ("sim.dt", "free_flight.rest_speed"), in
/// their order; empty when they are equal. Compared through their serialised values, so a
/// field present in one and absent in the other (an option switched on) counts too.
pub fn changed_fields<P: Serialize>(stored: &P, now: &P) -> Vec<String> {
    let a = toml::Value::try_from(stored).expect("parameters serialise");
    let b = toml::Value::try_from(now).expect("parameters serialise");
    let mut out = Vec::new();
    diff("", &a, &b, &mut out);
    out
}

fn diff(path: &str, a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
    match (a, b) {
        (toml::Value::Table(ta), toml::Value::Table(tb)) => {
            let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (ta.get(k), tb.get(k)) {
                    (Some(x), Some(y)) => diff(&p, x, y, out),
                    _ => out.push(p),
                }
            }
        }
        _ if a != b => out.push(if path.is_empty() {
            "(all)".into()
        } else {
            path.into()
        }),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_fields_name_what_differs() {
        let cfg = Config::default();
        let a = InjectParams::of(&cfg);
        assert!(changed_fields(&a, &a).is_empty());
        let mut c = cfg.clone();
        c.relax.max_speed = 2e-5;
        // Read only with the free-flight skip on.
        assert!(changed_fields(&a, &InjectParams::of(&c)).is_empty());
        c.sweep.free_flight = true;
        assert_eq!(
            changed_fields(&a, &InjectParams::of(&c)),
            ["free_flight"],
            "switched on"
        );
        let mut d = c.clone();
        d.relax.max_speed = 3e-5;
        assert_eq!(
            changed_fields(&InjectParams::of(&c), &InjectParams::of(&d)),
            ["free_flight.rest_speed"]
        );
        let mut e = cfg.clone();
        e.bed.diameters[0] = 150e-6;
        assert_eq!(
            changed_fields(&a, &InjectParams::of(&e)),
            ["sim.dt", "sim.skin"]
        );
    }

    /// The incident grain's default is the published 240 µm, d̄ itself, bit for bit.
    #[test]
    fn the_default_incident_grain_is_the_mean_one() {
        let p = InjectParams::of(&Config::default());
        assert_eq!(p.incident.diameter.to_bits(), D_MEAN.to_bits());
        assert_eq!(
            p.incident.mass.to_bits(),
            Config::default().mass(D_MEAN).to_bits()
        );
    }
}
