//! The TOML configuration: one type per section, each in its own file beside the ranges it
//! checks (`validate`), defaults equal to the published study (docs/model.md), unknown keys
//! rejected, and every field validated with its name, value and the allowed range. `[contact]`
//! is the engine's own [`ContactLaw`](crate::dem::ContactLaw). [`Config::validate`] calls each
//! section's and adds the checks that span two sections. Stages read the config through their
//! parameter structs (`crate::params`); [`Config::section_toml`] gives the canonical text of a
//! section, which provenance hashes.

mod bed;
mod contact;
mod fit;
mod integration;
mod material;
mod probe;
mod run;
mod sweep;
mod weighting;

pub use bed::{BedSection, BoxSection, Structure};
pub use fit::{AngleErrors, AngleNormalisation, FitSection};
pub use integration::{Integration, Relax};
pub use material::Material;
pub use run::RunSection;
pub use sweep::{Airborne, Sweep, SweepMode};
pub use weighting::{Velocity, WeightKind, WeightTable, Weighting};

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

/// The range most numbers of the config are held to.
const POSITIVE: &str = "must be a finite number > 0";
/// The range of dampings, friction, gravity and weights.
const NON_NEGATIVE: &str = "must be a finite number >= 0";

/// The checks of one section of the config file `path`: each offence names its field
/// "section.key".
struct Checks<'a> {
    path: &'a str,
    section: &'a str,
}

impl<'a> Checks<'a> {
    fn new(path: &'a str, section: &'a str) -> Checks<'a> {
        Checks { path, section }
    }

    /// The number `value` of the field `key` must be finite and `ok`, else `allowed` says what
    /// it may be.
    fn number(&self, key: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(key, format!("{value}"), allowed))
        }
    }

    /// The field `key`, written `value`, is not `allowed`.
    fn invalid(
        &self,
        key: &str,
        value: impl Into<String>,
        allowed: impl Into<String>,
    ) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.to_string(),
            field: format!("{}.{key}", self.section),
            value: value.into(),
            allowed: allowed.into(),
        }
    }
}

/// The whole configuration.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub material: Material,
    pub contact: crate::dem::ContactLaw,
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
        Config::deserialize(probe::Probe {
            path: String::new(),
            out: &mut out,
        })
        .expect("the probe deserialises every field");
        out
    })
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
    /// Check every field; the first offence is reported with its name and allowed range. Each
    /// section checks its own fields, in the order of the file; the checks that need two
    /// sections are made here, after the section they concern. `[run]` is not checked here (the
    /// run stage reports a bed it cannot read), nor are `[weighting] height` and `bed` (the
    /// weight stage checks them against the sweep it reads).
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        self.material.validate(path)?;
        self.contact.validate(path)?;
        self.box_.validate(path)?;
        self.bed.validate(path)?;
        // Across sections: every grain, and the incident one, fits three times in the box.
        let third = self.box_.length / 3.0;
        let grains = Checks::new(path, "bed");
        for (k, &d) in self.bed.diameters.iter().enumerate() {
            grains.number(
                &format!("diameters[{k}]"),
                d,
                d < third,
                bed::DIAMETER_RANGE,
            )?;
        }
        self.bed.validate_rows(path, self.box_.length)?;
        self.integration.validate(path)?;
        self.relax.validate(path)?;
        self.sweep.validate(path)?;
        let d = self.sweep.incident_diameter;
        Checks::new(path, "sweep").number(
            "incident_diameter",
            d,
            d < third,
            sweep::INCIDENT_DIAMETER_RANGE,
        )?;
        self.weighting.validate(path)?;
        self.fit.validate(path)
    }

    /// Mass of a grain of diameter `d` (kg).
    pub fn mass(&self, d: f64) -> f64 {
        crate::params::mass(self.material.density, d)
    }

    /// The smallest bed grain diameter of the recipe (m).
    pub fn smallest_diameter(&self) -> f64 {
        self.bed
            .diameters
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }

    /// The shortest grain–grain contact time of the recipe (s): two grains of the smallest size.
    pub fn shortest_contact_time(&self) -> f64 {
        let dmin = self.smallest_diameter();
        let m = self.mass(dmin);
        let c = &self.contact;
        crate::dem::contact_time(0.5 * m, c.kn, c.eta_n)
            .map(|(tc, _)| tc)
            .unwrap_or(std::f64::consts::PI * (0.5 * m / c.kn).sqrt())
    }

    /// The engine parameters: time step t_c,min / steps_per_contact, skin from the smallest grain.
    pub fn sim_params(&self) -> crate::dem::SimParams {
        let dmin = self.smallest_diameter();
        crate::dem::SimParams {
            law: self.contact,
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
        let text = include_str!("../../data/paper.toml");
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
        let paper = Config::from_toml(include_str!("../../data/paper.toml"), "paper.toml").unwrap();
        let mut c = Config::from_toml(
            include_str!("../../data/paper-beds.toml"),
            "paper-beds.toml",
        )
        .unwrap();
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
