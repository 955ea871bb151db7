//! The superposition of impact-angle cells (docs/model.md §7), without files: the normalised
//! weight of each cell of one impact speed, the weight of every ejectum under either
//! normalisation, and the weighted histograms of ejection angle and of v* = vₑ / ⟨vₑ⟩ for one
//! population (all ejecta, the rebound only, bed ejecta only).
//!
//! Weights: cell j of a speed gets wⱼ = f(θⱼ) / Σₖ f(θₖ) over the angles present. With
//! `per_injection` (the default) every ejectum of an injection in cell j weighs wⱼ / Nⱼ, Nⱼ the
//! number of injections of the cell (empty injections count), so the superposition is one of
//! ejecta *per impact*; otherwise it weighs wⱼ / Mⱼ, Mⱼ the cell's ejecta of the population, so
//! each cell's distribution is normalised before weighting. The same function computes the
//! weights of a bootstrap resample from the injections drawn, so resampled cell counts are
//! honoured. ⟨vₑ⟩ is the weighted mean ejection speed of the population itself.
//!
//! [`fast_angle_shares`]: the weighted shares of a population's fast grains (faster than its
//! speed quantile q) in ejection-angle bands, with bootstrap intervals over whole injections.
//!
//! - [`cells`]: the cell weights, the weighted sample of a population, its histograms and its
//!   figures (ejecta per impact, mean speed, backward fraction).
//! - [`select`]: what the weighting reads of a sweep: the ejecta files pooled, the injections
//!   of each impact speed at the configured height, velocity and bed, and the weighted
//!   distributions of each speed as the weighted file stores them.
//! - [`time_windows`]: the bed ejecta of each ejection-time window (`[weighting] time_windows`).
//! - [`fast_angles`]: the shares of the fast grains in ejection-angle bands.

pub mod cells;
pub mod fast_angles;
pub mod select;
pub mod time_windows;

pub use crate::params::{Bins, WeightFn};
pub use cells::{
    all_samples, cell_weights, distributions, figures, mean_speed, weigh, Distributions, Figures,
    WeightedEject,
};
pub use fast_angles::{fast_angle_shares, fast_shares, AngleBand, FastShares, SampleShares};
pub use select::{
    population_hists, speed_groups, weigh_speeds, weight_kind, EjectaPool, SpeedGroup,
};
pub use time_windows::{in_time_window, time_window_samples, window_edges, WindowEject};

use crate::stats::Normalisation;

/// Which ejecta a distribution is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Population {
    /// Every recorded grain, the rebound included (as the study did).
    All,
    /// The incident grain's rebound only.
    Rebound,
    /// Grains splashed out of the bed only.
    Bed,
}

impl Population {
    /// All three, in file order.
    pub const ALL: [Population; 3] = [Population::All, Population::Rebound, Population::Bed];
    /// "all", "rebound", "bed".
    pub fn as_str(self) -> &'static str {
        match self {
            Population::All => "all",
            Population::Rebound => "rebound",
            Population::Bed => "bed",
        }
    }
    /// Whether an ejectum belongs to the population.
    pub fn holds(self, is_rebound: bool) -> bool {
        match self {
            Population::All => true,
            Population::Rebound => is_rebound,
            Population::Bed => !is_rebound,
        }
    }
}

/// One ejectum as the weighting sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eject {
    /// Ejection angle (deg).
    pub angle: f64,
    /// Ejection speed (m/s).
    pub speed: f64,
    /// The incident grain's rebound?
    pub is_rebound: bool,
}

/// One injection (impact) of one speed: its cell and its ejecta. Injections are the groups of
/// the bootstrap.
#[derive(Clone, Debug, PartialEq)]
pub struct Impact {
    /// Index of the impact-angle cell within the speed (0-based, into the cell weights).
    pub cell: usize,
    /// Its ejecta.
    pub ejecta: Vec<Eject>,
}

/// The stored name of the angle histogram's density normalisation.
pub const ANGLE_NORMALISATION: &str = "probability per degree (density over [0, angle_max])";
/// The stored name of the v* histogram's density normalisation.
pub const VSTAR_NORMALISATION: &str = "probability per unit v* (density over [0, vstar_max])";
/// The normalisation the histograms are fitted and drawn in.
pub const NORM: Normalisation = Normalisation::Density;
