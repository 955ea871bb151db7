//! `splash`: a 2-D discrete-element study of the grain–bed collision ("splash") process.
//!
//! - [`dem`]: the engine (grains, contact law, neighbour list, time step); no files, no CLI.
//! - [`config`]: the TOML configuration, its defaults (the published study) and validation.
//! - [`plot`]: the study's figures from plain data, written as SVG and PNG.

pub mod config;
pub mod dem;
pub mod plot;
