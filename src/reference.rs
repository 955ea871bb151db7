//! The published and literature values that results are set beside (`data/reference.toml`),
//! each with its units and source. They are compared with, never used to set a physical
//! parameter. This module owns reading and checking that file; the stages that draw or tabulate
//! the values record its SHA-256 ([`Reference::sha256`]) so that a change of the file reruns
//! them.

use serde::Deserialize;
use std::path::Path;

/// The text of `data/reference.toml` as built into the binary.
pub const BUILTIN: &str = include_str!("../data/reference.toml");

/// One reference value.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Value {
    pub value: f64,
    pub units: String,
    /// Paper, and table, figure or page where known.
    pub source: String,
}

/// Wind-tunnel fits of the same forms as the study's (ejection angle: (1/A) exp(−θₑ/B);
/// v*: alpha × log-normal(mu, sigma) with mu = ln exp_mu).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindTunnel {
    #[serde(rename = "A")]
    pub a: Value,
    #[serde(rename = "B")]
    pub b: Value,
    pub alpha: Value,
    pub exp_mu: Value,
    pub sigma: Value,
}

impl WindTunnel {
    /// mu of the log-normal, ln exp_mu.
    pub fn mu(&self) -> f64 {
        self.exp_mu.value.ln()
    }
}

/// A column of values, one per impact speed of a published table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    pub values: Vec<f64>,
    pub units: String,
}

/// The study's Table 1: its fits per impact speed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyTable1 {
    pub source: String,
    pub speed: Column,
    #[serde(rename = "A")]
    pub a: Column,
    #[serde(rename = "B")]
    pub b: Column,
    pub alpha: Column,
    pub exp_mu: Column,
    pub sigma: Column,
}

/// One row of [`StudyTable1`]: A, B (deg), alpha, mu (= ln exp_mu), sigma.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table1Row {
    pub a: f64,
    pub b: f64,
    pub alpha: f64,
    pub mu: f64,
    pub sigma: f64,
}

impl StudyTable1 {
    /// The row of impact speed `speed` (m/s, matched to 1e-9), if the table has one.
    pub fn row(&self, speed: f64) -> Option<Table1Row> {
        let i = self
            .speed
            .values
            .iter()
            .position(|&s| (s - speed).abs() <= 1e-9 * speed.abs().max(1.0))?;
        Some(Table1Row {
            a: self.a.values[i],
            b: self.b.values[i],
            alpha: self.alpha.values[i],
            mu: self.exp_mu.values[i].ln(),
            sigma: self.sigma.values[i],
        })
    }
}

/// The study's mean ejection speeds at v_i = 2 m/s (all, rebound, bed ejecta).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanSpeeds {
    pub source: String,
    pub all: Value,
    pub rebound: Value,
    pub bed: Value,
}

/// The published values of the study being reproduced.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    pub table1: StudyTable1,
    pub mean_speed_2ms: MeanSpeeds,
}

/// A measured restitution law e(θ) = a − b sin θ.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestitutionLaw {
    /// Short label for legends.
    pub label: String,
    /// Paper, and table, figure or page where known.
    pub source: String,
    /// What was shot onto what.
    pub grains: String,
    pub a: Value,
    pub b: Value,
}

impl RestitutionLaw {
    /// e at impact angle `theta_deg` (degrees).
    pub fn eval(&self, theta_deg: f64) -> f64 {
        self.a.value - self.b.value * theta_deg.to_radians().sin()
    }
}

/// Measured splash laws beside the splash function.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Literature {
    pub restitution: Vec<RestitutionLaw>,
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Tables {
    wind_tunnel: WindTunnel,
    study: Study,
    literature: Literature,
}

/// The reference values with the hash of the text they were read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub wind_tunnel: WindTunnel,
    pub study: Study,
    pub literature: Literature,
    /// Where they were read from: a file's name, or "built-in data/reference.toml".
    pub origin: String,
    sha256: String,
}

impl Reference {
    /// Parse and check reference text; `origin` names it in messages.
    pub fn from_toml(text: &str, origin: &str) -> anyhow::Result<Reference> {
        let t: Tables = toml::from_str(text)
            .map_err(|e| anyhow::anyhow!("reference values {origin}: {}", e.message()))?;
        let w = &t.wind_tunnel;
        for (name, v) in [
            ("A", &w.a),
            ("B", &w.b),
            ("alpha", &w.alpha),
            ("exp_mu", &w.exp_mu),
            ("sigma", &w.sigma),
        ] {
            if !(v.value.is_finite() && v.value > 0.0) {
                anyhow::bail!(
                    "reference values {origin}: wind_tunnel.{name}.value = {}: must be a finite \
                     number > 0",
                    v.value
                );
            }
            if v.source.trim().is_empty() {
                anyhow::bail!(
                    "reference values {origin}: wind_tunnel.{name}.source is empty: every value \
                     names its source"
                );
            }
        }
        let tb = &t.study.table1;
        let n = tb.speed.values.len();
        for (name, c) in [
            ("speed", &tb.speed),
            ("A", &tb.a),
            ("B", &tb.b),
            ("alpha", &tb.alpha),
            ("exp_mu", &tb.exp_mu),
            ("sigma", &tb.sigma),
        ] {
            if c.values.len() != n {
                anyhow::bail!(
                    "reference values {origin}: study.table1.{name} has {} values, \
                     study.table1.speed {n}: one value per speed",
                    c.values.len()
                );
            }
            if let Some(v) = c.values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                anyhow::bail!(
                    "reference values {origin}: study.table1.{name} holds {v}: every value must \
                     be a finite number > 0"
                );
            }
        }
        if tb.source.trim().is_empty() || t.study.mean_speed_2ms.source.trim().is_empty() {
            anyhow::bail!("reference values {origin}: a [study] table has an empty source");
        }
        for (i, l) in t.literature.restitution.iter().enumerate() {
            if l.source.trim().is_empty()
                || l.a.source.trim().is_empty()
                || l.b.source.trim().is_empty()
            {
                anyhow::bail!(
                    "reference values {origin}: literature.restitution[{i}] ({}) has an empty \
                     source: every value names its source",
                    l.label
                );
            }
            if !(l.a.value.is_finite() && l.b.value.is_finite()) {
                anyhow::bail!(
                    "reference values {origin}: literature.restitution[{i}] ({}): a and b must \
                     be finite numbers",
                    l.label
                );
            }
        }
        Ok(Reference {
            study: t.study,
            literature: t.literature,
            wind_tunnel: t.wind_tunnel,
            origin: origin.to_string(),
            sha256: crate::io::h5::sha256_hex(text.as_bytes()),
        })
    }

    /// The values built into the binary (`data/reference.toml` at build time).
    pub fn builtin() -> Reference {
        Reference::from_toml(BUILTIN, "built-in data/reference.toml")
            .expect("the built-in data/reference.toml is checked by the tests")
    }

    /// The values of `path`, or the built-in ones without a path.
    pub fn load(path: Option<&Path>) -> anyhow::Result<Reference> {
        match path {
            None => Ok(Reference::builtin()),
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    anyhow::anyhow!("cannot read the reference values {}: {e}", p.display())
                })?;
                Reference::from_toml(&text, &p.display().to_string())
            }
        }
    }

    /// SHA-256 of the text the values were read from (hex).
    pub fn sha256(&self) -> &str {
        &self.sha256
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_values_parse_and_name_their_sources() {
        let r = Reference::builtin();
        assert_eq!(r.wind_tunnel.b.value, 40.6);
        assert_eq!(r.wind_tunnel.mu(), 0.919f64.ln());
        assert_eq!(r.sha256().len(), 64);
        let row = r.study.table1.row(2.0).unwrap();
        assert_eq!((row.b, row.mu), (17.3, 0.64f64.ln()));
        assert!(r.study.table1.row(2.5).is_none());
        assert_eq!(r.study.mean_speed_2ms.rebound.value, 0.61);
        let bel = &r.literature.restitution[0];
        assert!(bel.label.starts_with("Beladjine"));
        assert!((bel.eval(90.0) - 0.15).abs() < 1e-12 && bel.eval(0.0) == 0.87);
    }

    #[test]
    fn bad_values_are_named() {
        let bad = BUILTIN.replace("value = 40.6", "value = -1.0");
        let e = Reference::from_toml(&bad, "r.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("wind_tunnel.B.value") && e.contains("r.toml"),
            "{e}"
        );
        let bad = BUILTIN.replace("units = \"deg\", source", "units = \"deg\", sauce");
        let e = Reference::from_toml(&bad, "r.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sauce"), "{e}");
        let bad = BUILTIN.replace("[14.6, 17.3, 25.8, 28.6]", "[14.6, 17.3, 25.8]");
        let e = Reference::from_toml(&bad, "r.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("study.table1.B has 3 values"), "{e}");
        let other = BUILTIN.replace("value = 40.6", "value = 41.0");
        assert_ne!(
            Reference::from_toml(&other, "o").unwrap().sha256(),
            Reference::builtin().sha256()
        );
    }
}
