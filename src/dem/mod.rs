//! The discrete-element engine of docs/model.md §1–3: spheres in a vertical plane that translate
//! (the published model) and, with the rotation option (§2.10), spin. One concern a file:
//! - `grains.rs`: the state (grains, floor, contact history) a run starts from and hands back;
//! - `contact.rs`: the contact law, the only file that knows it, and the analytic contact time;
//! - `neighbors.rs`: a cell grid with a Verlet half list that carries the per-contact history;
//! - `integrate.rs`: the [`Simulation`] and its second-order time step (drift, kick, rebuilds),
//!   with the spins' own drift and kick under the rotation option;
//! - `pair_forces.rs`, `floor_forces.rs`: the force loops of the step;
//! - `simd.rs`: the AVX2 form of the loops, the engine's only `unsafe` code;
//! - `active.rs`: the optional active set that freezes grains at rest and wakes them;
//! - `diagnostics.rs`: energies, contacts and coordination read off between steps.
//!
//! The engine knows nothing of files, of the command line or of stages: it
//! takes a [`BedState`] and parameters, advances them, and hands a [`BedState`] back.

pub mod active;
pub mod contact;
mod diagnostics;
mod floor_forces;
pub mod grains;
pub mod integrate;
pub mod neighbors;
mod pair_forces;
mod simd;

pub use active::ActiveSetParams;
pub use contact::{contact_time, ContactLaw, RollingCoefficients};
pub use diagnostics::Energy;
pub use grains::{BedState, Contact, Floor, FloorContact, Grains};
pub use integrate::{SimParams, Simulation, StepCounts, PACKED_ABOVE};
pub use simd::{Simd, SimdRuns};
