//! What the analysis stages compute from the weighted and fits files, without files: the fits of
//! `splash fit` with their bootstrap, the records a fits file stores, Table 1 and its text, the
//! tail fits of the ejection-time windows, and the comparison of two sweeps of one plan.
//!
//! - [`fits`]: the core fits of one population, their bootstrap over whole injections, and
//!   every fit of one speed and population (`population_fits`).
//! - [`stored`]: a fit as the fits file stores it (`StoredFit`).
//! - [`table1`]: Table 1 from the fits' cells, as columns, CSV and Markdown.
//! - [`time_windows`]: the tail fits of each ejection-time window.
//! - [`comparison`]: two sweeps of one plan compared figure by figure (`splash compare`).

pub mod comparison;
pub mod fits;
pub mod stored;
pub mod table1;
pub mod time_windows;

pub use fits::{
    angle_ls_options, bootstraps, core_fits, core_fits_with, core_values, population_fits,
    BootSummary, Core, PopulationFits, BOOT,
};
pub use table1::{table1, table_text, Cell, SpeedRow};
