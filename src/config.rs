//! The TOML configuration: one struct per section, defaults equal to the published study
//! (docs/model.md), unknown keys rejected, and every field validated with its name, value and the
//! allowed range. Stages read it through their parameter structs (`crate::params`); [`Config::section_toml`]
//! gives the canonical text of a section, which provenance hashes.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// A configuration error: the field, what was wrong, and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("config {path}: {message}")]
    Parse { path: String, message: String },
    #[error("config {path}: field `{field}` = {value}: {allowed}")]
    Invalid {
        path: String,
        field: String,
        value: String,
        allowed: String,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Grain density rho_p (kg/m^3).
    pub density: f64,
    /// Gravitational acceleration g (m/s^2), along -z.
    pub gravity: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            density: 2500.0,
            gravity: 9.81,
        }
    }
}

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

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoxSection {
    /// Horizontal period L (m).
    pub length: f64,
    /// Diameter of the fixed floor grains d_f (m); L / d_f of them touch along z = 0.
    pub floor_diameter: f64,
}

impl Default for BoxSection {
    fn default() -> Self {
        BoxSection {
            length: 0.025,
            floor_diameter: 1.0e-4,
        }
    }
}

impl BoxSection {
    pub fn floor_count(&self) -> usize {
        (self.length / self.floor_diameter).round() as usize
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BedSection {
    /// Grain diameters of the size classes (m).
    pub diameters: Vec<f64>,
    /// Number of grains of each class.
    pub counts: Vec<usize>,
    /// Area fraction of the loose column the grains are placed in before they fall.
    pub area_fraction: f64,
    /// Seed of the random placement and size order.
    pub seed: u64,
}

impl Default for BedSection {
    fn default() -> Self {
        BedSection {
            diameters: vec![160e-6, 200e-6, 240e-6, 280e-6, 320e-6],
            counts: vec![204, 409, 822, 409, 204],
            area_fraction: 0.35,
            seed: 1,
        }
    }
}

impl BedSection {
    pub fn total(&self) -> usize {
        self.counts.iter().sum()
    }

    /// Number-weighted mean diameter (m).
    pub fn mean_diameter(&self) -> f64 {
        let n = self.total() as f64;
        self.diameters
            .iter()
            .zip(&self.counts)
            .map(|(d, &c)| d * c as f64)
            .sum::<f64>()
            / n
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Integration {
    /// The time step is t_c / steps_per_contact, t_c the contact time of two grains of the
    /// smallest size (1.771 us for the paper's 160 um grains).
    pub steps_per_contact: f64,
    /// Verlet skin as a fraction of the smallest diameter.
    pub skin_fraction: f64,
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            steps_per_contact: 20.0,
            skin_fraction: 0.25,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Relax {
    /// The bed is at rest when every grain is slower than this (m/s) ...
    pub max_speed: f64,
    /// ... and every grain touches another grain or the floor ...
    pub require_contact: bool,
    /// ... and the floor carries the bed's weight: |sum of floor forces / weight - 1| below this.
    pub max_force_imbalance: f64,
    /// The criterion is checked every this many steps.
    pub check_every: u64,
    /// Give up after this much physical time (s).
    pub max_time: f64,
}

impl Default for Relax {
    fn default() -> Self {
        Relax {
            max_speed: 1e-5,
            require_contact: true,
            max_force_imbalance: 1e-4,
            check_every: 1000,
            max_time: 1.0,
        }
    }
}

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
}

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

/// Section `[run]`: what `splash run` uses beyond the physics. No stage output depends on it.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// A prepared bed to use instead of generating and relaxing one; a relative path is taken
    /// from the config file's folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed: Option<String>,
    /// Several prepared beds instead (paths as for `bed`): injection k of every cell runs on
    /// bed k mod their number, so the statistics include bed-to-bed variation.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub beds: Vec<String>,
}

/// The whole configuration.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub material: Material,
    pub contact: ContactSection,
    #[serde(rename = "box")]
    pub box_: BoxSection,
    pub bed: BedSection,
    pub integration: Integration,
    pub relax: Relax,
    pub sweep: Sweep,
    pub weighting: Weighting,
    pub fit: FitSection,
    pub run: RunSection,
}

/// The section names of [`Config`], in declaration order (the file's), read from `Config`'s
/// own `Deserialize` implementation: a section added to the struct is listed with no other edit.
pub fn sections() -> &'static [&'static str] {
    static NAMES: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    NAMES.get_or_init(|| {
        let mut names: Vec<&'static str> = Vec::new();
        for f in fields() {
            let s = f.split('.').next().expect("a field has a section");
            if names.last() != Some(&s) {
                names.push(s);
            }
        }
        names
    })
}

/// Every leaf field of [`Config`] as "section.key" ("weighting.table.speeds" for the nested
/// table), in declaration order, read from the structs' own `Deserialize` implementations: a
/// field added to a section is listed with no other edit (keys left out of the canonical TOML
/// at their default included).
pub fn fields() -> &'static [&'static str] {
    static NAMES: std::sync::OnceLock<Vec<&'static str>> = std::sync::OnceLock::new();
    NAMES.get_or_init(|| {
        let mut out = Vec::new();
        Config::deserialize(field_names::Probe {
            path: String::new(),
            out: &mut out,
        })
        .expect("the probe deserialises every field");
        out
    })
}

/// A serde `Deserializer` that walks a struct's fields, nested structs included, records the
/// path of every leaf it is asked for and hands back a neutral value (0, false, "", an empty
/// list, none, the first variant): how [`fields`] reads the field list off [`Config`].
mod field_names {
    use serde::de::{self, value::StrDeserializer, IntoDeserializer, Visitor};

    pub struct Probe<'a> {
        pub path: String,
        pub out: &'a mut Vec<&'static str>,
    }

    #[derive(Debug)]
    pub struct Stop(String);

    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }

    impl std::error::Error for Stop {}

    impl de::Error for Stop {
        fn custom<T: std::fmt::Display>(t: T) -> Self {
            Stop(t.to_string())
        }
    }

    impl Probe<'_> {
        fn leaf(self) {
            self.out.push(Box::leak(self.path.into_boxed_str()));
        }
    }

    /// The fields of one struct, offered as the keys of a map.
    struct Fields<'a, 'b> {
        path: &'b str,
        fields: &'static [&'static str],
        next: usize,
        out: &'a mut Vec<&'static str>,
    }

    impl<'de> de::MapAccess<'de> for Fields<'_, '_> {
        type Error = Stop;

        fn next_key_seed<K: de::DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, Stop> {
            match self.fields.get(self.next) {
                None => Ok(None),
                Some(&f) => seed
                    .deserialize(IntoDeserializer::<Stop>::into_deserializer(f))
                    .map(Some),
            }
        }

        fn next_value_seed<V: de::DeserializeSeed<'de>>(
            &mut self,
            seed: V,
        ) -> Result<V::Value, Stop> {
            let f = self.fields[self.next];
            self.next += 1;
            let path = if self.path.is_empty() {
                f.to_string()
            } else {
                format!("{}.{f}", self.path)
            };
            seed.deserialize(Probe {
                path,
                out: self.out,
            })
        }
    }

    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = Stop;

        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop(format!(
                "{}: a field of an unexpected type",
                self.path
            )))
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, Stop> {
            visitor.visit_map(Fields {
                path: &self.path,
                fields,
                next: 0,
                out: self.out,
            })
        }

        fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_bool(false)
        }

        fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_f64(0.0)
        }

        fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_u64(0)
        }

        fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.deserialize_u64(v)
        }

        fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_str("")
        }

        fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_seq(de::value::SeqDeserializer::<_, Stop>::new(
                std::iter::empty::<f64>(),
            ))
        }

        fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Stop> {
            self.leaf();
            v.visit_none()
        }

        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _name: &'static str,
            variants: &'static [&'static str],
            v: V,
        ) -> Result<V::Value, Stop> {
            self.leaf();
            let first: StrDeserializer<Stop> = variants[0].into_deserializer();
            v.visit_enum(first)
        }

        serde::forward_to_deserialize_any! {
            i8 i16 i32 i64 i128 u8 u16 u128 f32 char str bytes
            byte_buf unit unit_struct newtype_struct tuple tuple_struct map
            identifier ignored_any
        }
    }
}

fn check(path: &str, field: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            path: path.to_string(),
            field: field.to_string(),
            value: format!("{value}"),
            allowed: allowed.to_string(),
        })
    }
}

impl Config {
    /// Parse and validate TOML text; `origin` names it in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: e.message().to_string()
                + &e.span()
                    .map(|s| {
                        let line = text[..s.start].matches('\n').count() + 1;
                        format!(" (line {line})")
                    })
                    .unwrap_or_default(),
        })?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Read, parse and validate a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.display().to_string(),
            source: e,
        })?;
        Config::from_toml(&text, &path.display().to_string())
    }

    /// The canonical TOML text of the whole config (defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }

    /// The canonical TOML text of one section (defaults filled in, comments and key order of the
    /// file dropped), e.g. `section_toml("sweep")`; `None` for a name that is not a section.
    /// A prepared bed's check compares these for the sections it must share with a sweep.
    pub fn section_toml(&self, name: &str) -> Option<String> {
        let value: toml::Table = toml::from_str(&self.to_toml()).ok()?;
        let mut one = toml::Table::new();
        one.insert(
            name.to_string(),
            value
                .get(name)
                .cloned()
                .unwrap_or_else(|| toml::Value::Table(toml::Table::new())),
        );
        sections()
            .contains(&name)
            .then(|| toml::to_string(&one).expect("a section serialises"))
    }

    /// Check every field; the first offence is reported with its name and allowed range.
    pub fn validate(&self, p: &str) -> Result<(), ConfigError> {
        let pos = "must be a finite number > 0";
        let nonneg = "must be a finite number >= 0";
        let m = &self.material;
        check(p, "material.density", m.density, m.density > 0.0, pos)?;
        check(p, "material.gravity", m.gravity, m.gravity >= 0.0, nonneg)?;
        let c = &self.contact;
        check(p, "contact.kn", c.kn, c.kn > 0.0, pos)?;
        check(p, "contact.kt", c.kt, c.kt > 0.0, pos)?;
        check(p, "contact.eta_n", c.eta_n, c.eta_n >= 0.0, nonneg)?;
        check(p, "contact.eta_t", c.eta_t, c.eta_t >= 0.0, nonneg)?;
        check(p, "contact.mu", c.mu, c.mu >= 0.0, nonneg)?;
        check(
            p,
            "contact.eta_floor",
            c.eta_floor,
            c.eta_floor >= 0.0,
            nonneg,
        )?;
        let b = &self.box_;
        check(p, "box.length", b.length, b.length > 0.0, pos)?;
        check(
            p,
            "box.floor_diameter",
            b.floor_diameter,
            b.floor_diameter > 0.0 && b.floor_diameter <= b.length / 3.0,
            "must be > 0 and at most box.length / 3",
        )?;
        let bed = &self.bed;
        if bed.diameters.is_empty() || bed.diameters.len() != bed.counts.len() {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "bed.counts".into(),
                value: format!("{:?}", bed.counts),
                allowed: format!(
                    "needs one count per entry of bed.diameters ({} entries), at least one",
                    bed.diameters.len()
                ),
            });
        }
        for (k, &d) in bed.diameters.iter().enumerate() {
            check(
                p,
                &format!("bed.diameters[{k}]"),
                d,
                d > 0.0 && d < b.length / 3.0,
                "must be > 0 and below box.length / 3",
            )?;
        }
        if bed.total() == 0 {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "bed.counts".into(),
                value: format!("{:?}", bed.counts),
                allowed: "must add up to at least one grain".into(),
            });
        }
        check(
            p,
            "bed.area_fraction",
            bed.area_fraction,
            bed.area_fraction > 0.0 && bed.area_fraction <= 0.5,
            "must be in (0, 0.5]: the column must be loose enough to place grains at random",
        )?;
        let it = &self.integration;
        check(
            p,
            "integration.steps_per_contact",
            it.steps_per_contact,
            it.steps_per_contact >= 5.0,
            "must be >= 5 (the contact must be resolved by several steps)",
        )?;
        check(
            p,
            "integration.skin_fraction",
            it.skin_fraction,
            it.skin_fraction > 0.0 && it.skin_fraction <= 2.0,
            "must be in (0, 2]",
        )?;
        let r = &self.relax;
        check(p, "relax.max_speed", r.max_speed, r.max_speed > 0.0, pos)?;
        check(p, "relax.max_time", r.max_time, r.max_time > 0.0, pos)?;
        check(
            p,
            "relax.max_force_imbalance",
            r.max_force_imbalance,
            r.max_force_imbalance > 0.0,
            pos,
        )?;
        if r.check_every == 0 {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "relax.check_every".into(),
                value: "0".into(),
                allowed: "must be >= 1 (steps)".into(),
            });
        }
        let sw = &self.sweep;
        if sw.speeds.is_empty() || sw.angles.is_empty() {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: if sw.speeds.is_empty() {
                    "sweep.speeds"
                } else {
                    "sweep.angles"
                }
                .into(),
                value: "[]".into(),
                allowed: "needs at least one value".into(),
            });
        }
        for (k, &v) in sw.speeds.iter().enumerate() {
            check(p, &format!("sweep.speeds[{k}]"), v, v > 0.0, pos)?;
        }
        for (k, &a) in sw.angles.iter().enumerate() {
            check(
                p,
                &format!("sweep.angles[{k}]"),
                a,
                a > 0.0 && a <= 90.0,
                "must be in (0, 90] degrees below the horizontal",
            )?;
        }
        for (name, list) in [("sweep.speeds", &sw.speeds), ("sweep.angles", &sw.angles)] {
            let mut v = list.clone();
            v.sort_by(f64::total_cmp);
            if v.windows(2).any(|w| w[0] == w[1]) {
                return Err(ConfigError::Invalid {
                    path: p.into(),
                    field: name.into(),
                    value: format!("{list:?}"),
                    allowed: "must not repeat a value".into(),
                });
            }
        }
        if sw.injections_per_cell == 0 {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "sweep.injections_per_cell".into(),
                value: "0".into(),
                allowed: "must be >= 1".into(),
            });
        }
        check(p, "sweep.max_time", sw.max_time, sw.max_time > 0.0, pos)?;
        check(
            p,
            "sweep.energy_fraction",
            sw.energy_fraction,
            sw.energy_fraction > 0.0 && sw.energy_fraction < 1.0,
            "must be in (0, 1)",
        )?;
        check(
            p,
            "sweep.sleep_speed",
            sw.sleep_speed,
            sw.sleep_speed > 0.0,
            pos,
        )?;
        check(
            p,
            "sweep.sleep_acceleration",
            sw.sleep_acceleration,
            sw.sleep_acceleration > 0.0,
            pos,
        )?;
        check(
            p,
            "sweep.wake_speed",
            sw.wake_speed,
            sw.wake_speed >= sw.sleep_speed,
            "must be at least sweep.sleep_speed",
        )?;
        check(
            p,
            "sweep.wake_acceleration",
            sw.wake_acceleration,
            sw.wake_acceleration >= sw.sleep_acceleration,
            "must be at least sweep.sleep_acceleration",
        )?;
        if sw.heights.is_empty() || sw.heights.len() > 16 {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "sweep.heights".into(),
                value: format!("{:?}", sw.heights),
                allowed: "needs 1 to 16 heights (units of the mean diameter above z_b)".into(),
            });
        }
        for (k, &h) in sw.heights.iter().enumerate() {
            check(
                p,
                &format!("sweep.heights[{k}]"),
                h,
                h > 0.0 && h <= 20.0,
                "must be in (0, 20] mean diameters above z_b",
            )?;
        }
        let mut hs = sw.heights.clone();
        hs.sort_by(f64::total_cmp);
        if hs.windows(2).any(|w| w[0] == w[1]) {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "sweep.heights".into(),
                value: format!("{:?}", sw.heights),
                allowed: "must not repeat a value".into(),
            });
        }
        if !(1..=255).contains(&sw.quiet_checks) {
            return Err(ConfigError::Invalid {
                path: p.into(),
                field: "sweep.quiet_checks".into(),
                value: sw.quiet_checks.to_string(),
                allowed: "must be an integer from 1 to 255".into(),
            });
        }
        check(
            p,
            "sweep.incident_diameter",
            sw.incident_diameter,
            sw.incident_diameter > 0.0 && sw.incident_diameter < b.length / 3.0,
            "must be > 0 and below box.length / 3 (m)",
        )?;
        let w = &self.weighting;
        let inv = |field: &str, value: String, allowed: &str| ConfigError::Invalid {
            path: p.into(),
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        check(p, "weighting.a", w.a, w.a > 0.0, pos)?;
        check(p, "weighting.b", w.b, w.b > 0.0, pos)?;
        check(
            p,
            "weighting.angle_max",
            w.angle_max,
            w.angle_max > 0.0 && w.angle_max <= 180.0,
            "must be in (0, 180] degrees",
        )?;
        check(
            p,
            "weighting.angle_bin_width",
            w.angle_bin_width,
            w.angle_bin_width > 0.0 && w.angle_bin_width <= w.angle_max / 2.0,
            "must be > 0 and at most weighting.angle_max / 2",
        )?;
        check(
            p,
            "weighting.vstar_max",
            w.vstar_max,
            w.vstar_max > 0.0,
            pos,
        )?;
        check(
            p,
            "weighting.vstar_bin_width",
            w.vstar_bin_width,
            w.vstar_bin_width > 0.0 && w.vstar_bin_width <= w.vstar_max / 2.0,
            "must be > 0 and at most weighting.vstar_max / 2",
        )?;
        for (i, &t) in w.time_windows.iter().enumerate() {
            let after_previous = i == 0 || t > w.time_windows[i - 1];
            check(
                p,
                &format!("weighting.time_windows[{i}]"),
                t,
                t > 0.0 && after_previous,
                "must be a finite time > 0 (s), each edge after the one before",
            )?;
        }
        if w.kind == WeightKind::Table {
            let t = &w.table;
            if t.speeds.is_empty() || t.angles.is_empty() {
                return Err(inv(
                    "weighting.table",
                    "empty".into(),
                    "kind = \"table\" needs weighting.table.speeds, .angles and .weights",
                ));
            }
            if t.weights.len() != t.speeds.len()
                || t.weights.iter().any(|r| r.len() != t.angles.len())
            {
                return Err(inv(
                    "weighting.table.weights",
                    format!("{} rows", t.weights.len()),
                    &format!(
                        "needs one row per speed ({}) of one weight per angle ({})",
                        t.speeds.len(),
                        t.angles.len()
                    ),
                ));
            }
            for (i, r) in t.weights.iter().enumerate() {
                for (j, &v) in r.iter().enumerate() {
                    check(
                        p,
                        &format!("weighting.table.weights[{i}][{j}]"),
                        v,
                        v >= 0.0,
                        nonneg,
                    )?;
                }
            }
        }
        let f = &self.fit;
        check(
            p,
            "fit.angle_min",
            f.angle_min,
            f.angle_min >= 0.0 && f.angle_min < f.angle_max,
            "must be >= 0 and below fit.angle_max",
        )?;
        check(
            p,
            "fit.angle_max",
            f.angle_max,
            f.angle_max <= 180.0,
            "must be at most 180 degrees",
        )?;
        if f.bootstrap_resamples < 2 {
            return Err(inv(
                "fit.bootstrap_resamples",
                f.bootstrap_resamples.to_string(),
                "must be >= 2",
            ));
        }
        Ok(())
    }

    /// Mass of a grain of diameter `d` (kg).
    pub fn mass(&self, d: f64) -> f64 {
        crate::params::mass(self.material.density, d)
    }

    /// The shortest grain–grain contact time of the recipe (s): two grains of the smallest size.
    pub fn shortest_contact_time(&self) -> f64 {
        let dmin = self
            .bed
            .diameters
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let m = self.mass(dmin);
        let c = &self.contact;
        crate::dem::contact_time(0.5 * m, c.kn, c.eta_n)
            .map(|(tc, _)| tc)
            .unwrap_or(std::f64::consts::PI * (0.5 * m / c.kn).sqrt())
    }

    /// The engine parameters: time step t_c,min / steps_per_contact, skin from the smallest grain.
    pub fn sim_params(&self) -> crate::dem::SimParams {
        let dmin = self
            .bed
            .diameters
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        crate::dem::SimParams {
            law: self.contact.law(),
            gravity: self.material.gravity,
            box_l: self.box_.length,
            dt: self.shortest_contact_time() / self.integration.steps_per_contact,
            skin: self.integration.skin_fraction * dmin,
        }
    }

    /// The active set's rules (used when `sweep.active_set` is on).
    pub fn active_set_params(&self) -> crate::dem::ActiveSetParams {
        let sw = &self.sweep;
        crate::dem::ActiveSetParams {
            speed: sw.sleep_speed,
            accel: sw.sleep_acceleration,
            wake_speed: sw.wake_speed,
            wake_accel: sw.wake_acceleration,
            // Checked by `validate` to be 1 to 255.
            quiet_checks: sw.quiet_checks.clamp(1, 255) as u8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_and_validate() {
        let c = Config::default();
        c.validate("default").unwrap();
        assert_eq!(c.bed.total(), 2048);
        assert!((c.bed.mean_diameter() - 240e-6).abs() < 1e-9);
        assert_eq!(c.box_.floor_count(), 250);
        let tc = c.shortest_contact_time();
        assert!((tc - 1.771e-6).abs() < 0.002e-6, "t_c = {tc}");
    }

    #[test]
    fn bad_fields_are_named() {
        let e = Config::from_toml("[contact]\nkn = -1.0\n", "t.toml").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("contact.kn") && s.contains("-1"), "{s}");
        let e = Config::from_toml("[contact]\nkx = 1.0\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field `kx`"), "{e}");
        let e = Config::from_toml("[bed]\ncounts = [1, 2]\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("bed.counts"), "{e}");
        let e = Config::from_toml("[sweep]\nangles = [5.0, 95.0]\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("sweep.angles[1]"), "{e}");
        let e = Config::from_toml("[sweep]\nmode = \"both\"\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("t.toml"), "{e}");
        let e = Config::from_toml("[sweep]\nquiet_checks = 0\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("sweep.quiet_checks"), "{e}");
        let c = Config::from_toml("[sweep]\nmode = \"single-impact\"\n", "t.toml").unwrap();
        assert_eq!(c.sweep.mode, SweepMode::SingleImpact);
        assert_eq!(Config::default().sweep.total(), 7200);
    }

    #[test]
    fn paper_toml_is_the_defaults_but_for_the_validated_fast_computation() {
        let text = include_str!("../data/paper.toml");
        let mut c = Config::from_toml(text, "paper.toml").unwrap();
        assert_eq!(c.run.bed.as_deref(), Some("beds/paper_seed1.h5"));
        c.run = RunSection::default();
        // The study runs the active set with the free-flight skip, shown equivalent to the
        // exact computation (docs/validation.md); the defaults are the exact computation.
        assert!(c.sweep.active_set && c.sweep.free_flight);
        (c.sweep.active_set, c.sweep.free_flight) = (false, false);
        assert_eq!(c, Config::default());
    }

    #[test]
    fn paper_beds_toml_is_paper_toml_on_the_eight_shipped_beds() {
        let paper = Config::from_toml(include_str!("../data/paper.toml"), "paper.toml").unwrap();
        let mut c =
            Config::from_toml(include_str!("../data/paper-beds.toml"), "paper-beds.toml").unwrap();
        let beds: Vec<String> = (1..=8).map(|k| format!("beds/paper_seed{k}.h5")).collect();
        assert_eq!(c.run.beds, beds);
        // 12 injections per cell on each bed.
        assert_eq!(c.sweep.injections_per_cell, 96);
        c.sweep.injections_per_cell = paper.sweep.injections_per_cell;
        c.run = paper.run.clone();
        assert_eq!(c, paper);
    }

    #[test]
    fn the_sections_are_read_off_the_struct() {
        assert_eq!(
            sections(),
            [
                "material",
                "contact",
                "box",
                "bed",
                "integration",
                "relax",
                "sweep",
                "weighting",
                "fit",
                "run"
            ]
        );
        // Every table of the serialised config is a listed section, and each has its text.
        let mut c = Config::default();
        c.run.bed = Some("b.h5".into());
        let value: toml::Table = toml::from_str(&c.to_toml()).unwrap();
        for key in value.keys() {
            assert!(sections().contains(&key.as_str()), "{key}");
        }
        for &name in sections() {
            assert!(c.section_toml(name).is_some(), "{name}");
        }
        let a = Config::from_toml("[fit]\nbootstrap_resamples = 50\n", "a").unwrap();
        assert_ne!(a.section_toml("fit"), c.section_toml("fit"));
        assert_eq!(a.section_toml("weighting"), c.section_toml("weighting"));
    }

    #[test]
    fn the_fields_are_read_off_the_structs() {
        let f = fields();
        for want in [
            "material.density",
            "box.length",
            "relax.max_speed",
            "sweep.heights",
            "sweep.quiet_checks",
            "weighting.table.weights",
            "weighting.bed",
            "run.beds",
        ] {
            assert!(f.contains(&want), "{want} not in {f:?}");
        }
        // Each field is a key the parser takes, and leaves only: no section or table itself.
        assert!(!f.contains(&"weighting.table") && !f.contains(&"sweep"));
        let mut seen = std::collections::BTreeSet::new();
        for name in f {
            assert!(seen.insert(*name), "{name} twice");
        }
        assert!(f.len() > 50, "{} fields", f.len());
    }

    #[test]
    fn sections_are_canonical() {
        let a = Config::from_toml("[sweep]\nseed = 2 # x\n", "a").unwrap();
        let b = Config::from_toml("[sweep]\n\nseed =   2\n", "b").unwrap();
        for &name in sections() {
            assert_eq!(a.section_toml(name), b.section_toml(name), "{name}");
        }
        assert_ne!(
            a.section_toml("sweep"),
            Config::default().section_toml("sweep")
        );
        assert_eq!(a.section_toml("box"), Config::default().section_toml("box"));
        assert!(a.section_toml("nope").is_none());
        assert!(a.section_toml("sweep").unwrap().starts_with("[sweep]"));
    }

    #[test]
    fn round_trip() {
        let mut c = Config::default();
        let back = Config::from_toml(&c.to_toml(), "rt").unwrap();
        assert_eq!(c, back);
        // The default number of quiet checks is not written (configs of older files).
        assert!(!c.to_toml().contains("quiet_checks"));
        c.sweep.quiet_checks = 2;
        assert!(c.to_toml().contains("quiet_checks = 2"));
        assert_eq!(c, Config::from_toml(&c.to_toml(), "rt").unwrap());
        // Nor the default ejection height(s) and analysed velocity.
        assert!(!c.to_toml().contains("height"));
        assert!(!c.to_toml().contains("velocity"));
        assert!(!c.to_toml().contains("time_windows"));
        let t = Config::from_toml("[weighting]\ntime_windows = [0.002, 0.005]\n", "t").unwrap();
        assert_eq!(t.weighting.time_windows, [0.002, 0.005]);
        assert!(t.to_toml().contains("time_windows = [0.002, 0.005]"));
        let e = Config::from_toml("[weighting]\ntime_windows = [0.005, 0.002]\n", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("weighting.time_windows[1]"), "{e}");
        let v = Config::from_toml("[weighting]\nvelocity = \"lift-off\"\n", "v").unwrap();
        assert_eq!(v.weighting.velocity, Velocity::LiftOff);
        assert!(v.to_toml().contains("velocity = \"lift-off\""));
        c.sweep.heights = vec![1.0, 0.5, 2.0];
        assert!(c.to_toml().contains("heights = [1.0, 0.5, 2.0]"));
        assert_eq!(c, Config::from_toml(&c.to_toml(), "rt").unwrap());
        for bad in ["[]", "[1.0, 1.0]", "[0.0]", "[-1.0]"] {
            let e = Config::from_toml(&format!("[sweep]\nheights = {bad}\n"), "h.toml");
            assert!(
                e.unwrap_err().to_string().contains("sweep.heights"),
                "{bad}"
            );
        }
    }
}
