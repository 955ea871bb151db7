//! The integration tests, one crate (each crate links the library anew): one module per
//! concern, the helpers they share in `util`. `cargo test --test it gold::` runs one module,
//! `cargo test --test it gold::beds` one test. The library-only statistics tests are unit
//! tests beside their code (`src/stats/`).

mod util;

mod active_set;
mod analysis;
mod bed;
mod cli;
mod collisions;
mod config_doc;
mod energy;
mod fast_angles;
mod fit_normalisation;
mod gold;
mod inject;
mod interop_h5py;
mod io_bed;
mod lock;
mod provenance;
mod resume_exact;
mod run;
mod sensitivity;
mod shipped_results;
mod simd;
mod splash_function;
mod time_windows;
mod trajectory;
