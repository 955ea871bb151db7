//! `[box]` and `[bed]`: the periodic box with its floor, and the recipe of the grains.

use super::{Checks, ConfigError, POSITIVE};
use serde::{Deserialize, Serialize};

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

    /// length > 0; floor_diameter in (0, length / 3].
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "box");
        c.number("length", self.length, self.length > 0.0, POSITIVE)?;
        c.number(
            "floor_diameter",
            self.floor_diameter,
            self.floor_diameter > 0.0 && self.floor_diameter <= self.length / 3.0,
            "must be > 0 and at most box.length / 3",
        )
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
    /// How the grains are placed before they settle: "random" (the published loose column,
    /// docs/model.md §4.2) or "hexagonal" (rows of equal grains in close packing, §4.7).
    /// Written only when not the default, so that the configs (and content hashes) of files
    /// made before it existed are unchanged.
    #[serde(skip_serializing_if = "Structure::is_random")]
    pub structure: Structure,
}

/// `[bed] structure`: the placement of the grains before they settle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Structure {
    /// Uniform random non-overlapping positions in a loose column (the published generation).
    #[default]
    Random,
    /// The 2-D close packing of equal grains: rows of floor(L / d) grains, alternate rows offset
    /// by half a spacing, the first resting on the floor.
    Hexagonal,
}

impl Structure {
    fn is_random(&self) -> bool {
        *self == Structure::Random
    }
}

impl Default for BedSection {
    fn default() -> Self {
        BedSection {
            diameters: vec![160e-6, 200e-6, 240e-6, 280e-6, 320e-6],
            counts: vec![204, 409, 822, 409, 204],
            area_fraction: 0.35,
            seed: 1,
            structure: Structure::Random,
        }
    }
}

/// The allowed diameters; their upper end, below the box's length / 3, is checked by
/// `Config::validate` (it needs `[box]`).
pub(super) const DIAMETER_RANGE: &str = "must be > 0 and below box.length / 3";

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

    /// Grains per row of the hexagonal structure in a box of period `box_l`: as many as fit,
    /// floor(L / d) of the one diameter (0 without exactly one size class).
    pub fn hexagonal_row(&self, box_l: f64) -> usize {
        match self.diameters[..] {
            [d] if d > 0.0 => (box_l / d).floor() as usize,
            _ => 0,
        }
    }

    /// With structure = "hexagonal", the count must fill whole rows of `hexagonal_row` grains
    /// (checked by `Config::validate`, which knows the box).
    pub(super) fn validate_rows(&self, path: &str, box_l: f64) -> Result<(), ConfigError> {
        if self.structure != Structure::Hexagonal {
            return Ok(());
        }
        let n = self.hexagonal_row(box_l);
        let total = self.total();
        if n == 0 || total % n != 0 {
            let rows = (total as f64 / n.max(1) as f64).round().max(1.0) as usize;
            return Err(Checks::new(path, "bed").invalid(
                "counts",
                format!("{:?}", self.counts),
                format!(
                    "with structure = \"hexagonal\" the grains fill whole rows of \
                     floor(box.length / d) = {n} grains: give a multiple of {n} (e.g. {} for {rows} \
                     rows)",
                    rows * n
                ),
            ));
        }
        Ok(())
    }

    /// One count per diameter (at least one), each diameter > 0, at least one grain,
    /// area_fraction in (0, 0.5]; with structure = "hexagonal", exactly one size class.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        let c = Checks::new(path, "bed");
        if self.diameters.is_empty() || self.diameters.len() != self.counts.len() {
            return Err(c.invalid(
                "counts",
                format!("{:?}", self.counts),
                format!(
                    "needs one count per entry of bed.diameters ({} entries), at least one",
                    self.diameters.len()
                ),
            ));
        }
        for (k, &d) in self.diameters.iter().enumerate() {
            c.number(&format!("diameters[{k}]"), d, d > 0.0, DIAMETER_RANGE)?;
        }
        if self.total() == 0 {
            return Err(c.invalid(
                "counts",
                format!("{:?}", self.counts),
                "must add up to at least one grain",
            ));
        }
        c.number(
            "area_fraction",
            self.area_fraction,
            self.area_fraction > 0.0 && self.area_fraction <= 0.5,
            "must be in (0, 0.5]: the column must be loose enough to place grains at random",
        )?;
        if self.structure == Structure::Hexagonal && self.diameters.len() != 1 {
            return Err(c.invalid(
                "diameters",
                format!("{:?}", self.diameters),
                "structure = \"hexagonal\" packs equal grains: give exactly one size class \
                 (diameters = [d], counts = [N]), or structure = \"random\"",
            ));
        }
        Ok(())
    }
}
