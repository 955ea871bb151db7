//! One injection (docs/model.md §5), engine-side and without files: a grain (diameter
//! `[sweep] incident_diameter`, by default d_bar) is shot into a clone of a prepared bed, and
//! every grain that comes up through the height z0 = z_b + d_bar is recorded once, at its
//! crossing. What an injection reads is [`InjectParams`], built from the config by the stage;
//! d_bar is [`D_MEAN`]. Also the seed derivation of the sweep
//! (docs/model.md §6): each injection's x0 comes from a generator seeded by its *values*
//! (master seed, speed, angle, k), never by its position in a list, a thread or a shard.
//!
//! Files: `records` (ejecta, results, records, the per-cell summary), `plan` (the canonical
//! order, seeds, launch positions), `injection` ([`Launch`], the per-step bookkeeping,
//! [`inject`], and [`inject_observed`], the same run showing an [`Observer`] the frames it asks
//! for, in the bed's own grain order, free-flight skips included), `stop` (the stopping rule's conditions, [`probe_stop`]), `free_flight` (the
//! free-flight skip and the rule's evaluation on the awake grains).
//!
//! # Crossing rule
//! After every step, a grain i not yet recorded is recorded when z_prev < z0 <= z_now and
//! v_z > 0. The incident grain counts (as the rebound) only after its first contact, detected
//! as an acceleration other than free fall (0, -g) after a step. In single-impact mode a
//! recorded grain leaves the simulation at once ([`Simulation::remove`]).
//!
//! With several ejection heights (`sweep.heights`, units of d_bar above z_b), each height has
//! its own z0 and its own record of every grain; the first listed height is the primary one
//! ([`InjectionResult::ejecta`]; the others in [`InjectionResult::other_heights`]), the one a
//! grain leaves at in single-impact mode. The stopping rule, the freeze and the free-flight skip
//! use the lowest z0. The launch is at z_b + d_bar whatever the heights.
//!
//! # Lift-off
//! A grain is in contact after a step when its acceleration is not free fall (the test above).
//! Its lift-off is the end of the last step in which it went from contact to no contact before
//! its crossing: [`Ejectum::lift_t`], [`Ejectum::lift_vx`], [`Ejectum::lift_vz`] (from there on
//! it flies a parabola to z0). A grain still in contact as it crosses lifts off at the crossing
//! (the lift-off values equal the crossing's); a grain never in contact since the launch lifts
//! off at the launch. Each record also carries the time since the incident grain's first
//! contact ([`Ejectum::t_contact`]).
//!
//! # Stopping rule
//! Checked every [`CHECK_EVERY`] steps, in short: the injection ends ("settled") when (1) no
//! grain can still reach z0 ballistically, (2) every grain that has been at or above z0 since
//! the launch (with `airborne = "none"`: every grain) touches a grain or the floor, and (3) the
//! kinetic energy is below `energy_fraction` x the incident one; else at the hard cap
//! `max_time` ("time cap"). The rule in full, its reasons and its validation (`splash
//! check-stop`): docs/model.md §5.6.

mod free_flight;
mod injection;
mod plan;
mod records;
mod stop;

pub use injection::{
    awake_band, inject, inject_measured, inject_observed, Band, Frame, Launch, Observer, Work,
    AWAKE_BANDS,
};
pub use plan::{in_spatial_order, injection_seed, launch_x, plan, PlannedInjection};
pub use records::{
    cell_summary, speeds, Ejectum, InjectionRecord, InjectionResult, StopReason, Tally,
};
pub use stop::{probe_stop, StopProbe, StopVariant, VariantStop};

use crate::config::{Airborne, SweepMode};
use crate::dem::{BedState, Simulation};
use crate::params::{Incident, SweepPlan};
pub use crate::params::{InjectParams, D_MEAN};
use crate::stats::{CellSummary, Estimate};
use free_flight::free_flight_plan;
use injection::Injection;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use stop::StopState;

/// Steps between two checks of the stopping rule.
pub const CHECK_EVERY: u64 = 100;

#[cfg(test)]
mod tests {
    use super::*;

    /// Each band holds the counts above the previous end up to its own; the last the rest.
    #[test]
    fn awake_bands_cover_every_count_once() {
        assert_eq!(awake_band(0), 0);
        assert_eq!(awake_band(1), 0);
        for (k, &end) in AWAKE_BANDS.iter().enumerate() {
            assert_eq!(awake_band(end), k, "end {end}");
            assert_eq!(awake_band(end + 1), k + 1, "after {end}");
        }
        assert_eq!(awake_band(usize::MAX), AWAKE_BANDS.len());
    }

    #[test]
    fn estimates_and_cell_summary() {
        let e = Estimate::of(&[1.0, 2.0, 3.0]);
        assert_eq!(e.mean, 2.0);
        assert!((e.se - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        // With one ejectum per injection the ratio estimator is the plain mean and its error.
        let r = Estimate::ratio(&[1.0, 2.0, 3.0], &[1.0, 1.0, 1.0]);
        assert!((r.mean - 2.0).abs() < 1e-15 && (r.se - e.se).abs() < 1e-15);
        let ej = |speed: f64, is_rebound: bool| Ejectum {
            grain: 0,
            d: 2e-4,
            m: 1e-8,
            is_rebound,
            vx: speed,
            vz: 0.0,
            speed,
            angle: 0.0,
            t: 0.0,
            x: 0.0,
            after_rebound: false,
            height_index: 0,
            lift_t: 0.0,
            lift_vx: 0.0,
            lift_vz: 0.0,
            t_contact: 0.0,
            w: 0.0,
            lift_w: 0.0,
        };
        let rec = |k: u64, ejecta: Vec<Ejectum>| InjectionRecord {
            index: k,
            cell: 0,
            k,
            seed: k,
            result: InjectionResult {
                speed: 2.0,
                angle: 30.0,
                x0: 0.0,
                ejecta,
                other_heights: vec![],
                first_contact: 0.0,
                duration: 0.01,
                steps: 100,
                stop: StopReason::Settled,
            },
        };
        let recs = vec![
            rec(0, vec![ej(1.0, true), ej(0.2, false), ej(0.4, false)]),
            rec(1, vec![ej(0.6, false)]),
        ];
        let c = cell_summary(&recs);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].injections, 2);
        assert_eq!(c[0].bed_ejecta.mean, 1.5);
        assert_eq!(c[0].rebound_probability.mean, 0.5);
        assert_eq!(c[0].restitution.mean, 0.5);
        assert!((c[0].ejecta_speed.mean - 0.4).abs() < 1e-12);
        assert!((c[0].ejected_mass.mean - 1.5e-8).abs() < 1e-20);
        // No bed ejecta: zero mass and energy, +0 (not the -0.0 of an empty `sum`).
        let none = cell_summary(&[rec(0, vec![ej(1.0, true)]), rec(1, vec![])]);
        assert_eq!(none[0].ejected_mass.mean.to_bits(), 0.0f64.to_bits());
        assert!(recs[1].result.ejecta_energy() > 0.0);
        assert_eq!(none[0].bed_ejecta.mean.to_bits(), 0.0f64.to_bits());
        let empty = rec(2, vec![]).result;
        assert_eq!(empty.ejecta_energy().to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn seeds_depend_on_values_only() {
        let a = injection_seed(1, 3.0, 30.0, 7);
        assert_eq!(a, injection_seed(1, 3.0, 30.0, 7));
        assert_ne!(a, injection_seed(2, 3.0, 30.0, 7));
        assert_ne!(a, injection_seed(1, 3.0, 35.0, 7));
        assert_ne!(a, injection_seed(1, 3.0, 30.0, 8));
        let x = launch_x(a, 0.025);
        assert!((0.0..0.025).contains(&x));
    }
}
