//! `splash`: a 2-D discrete-element study of the grain–bed collision ("splash") process.
//!
//! - [`dem`]: the engine (grains, contact law, neighbour list, time step); no files, no CLI.
//! - [`stats`]: histograms, distribution families, least-squares and maximum-likelihood fits,
//!   goodness of fit and the bootstrap by groups; no files, no CLI.
//! - [`config`]: the TOML configuration, its defaults (the published study) and validation.

pub mod config;
pub mod dem;
pub mod stats;
