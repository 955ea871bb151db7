//! The discrete-element engine of docs/model.md §1–3: translation-only spheres in a vertical
//! plane, the contact law (`contact.rs`, the only file that knows it), a cell grid with a Verlet
//! half list that carries the per-contact tangential history (`neighbors.rs`), and the
//! second-order time step (`integrate.rs`), and the optional active set that freezes grains at
//! rest (`active.rs`). The engine knows nothing of files, of the command line or of stages: it
//! takes a [`BedState`] and parameters, advances them, and hands a [`BedState`] back.

pub mod active;
pub mod contact;
pub mod grains;
pub mod integrate;
pub mod neighbors;

pub use active::ActiveSetParams;
pub use contact::ContactLaw;
pub use grains::{BedState, Contact, Floor, FloorContact, Grains};
pub use integrate::{contact_time, SimParams, Simd, Simulation};
