//! A bed saved in mid-fall (contacts forming and sliding) and restarted must continue
//! bit-identically to an uninterrupted run.

use crate::util::bits;
use splash::config::Config;
use splash::dem::{BedState, Simulation};
use splash::prep;

/// A quarter-width box with a proportional bed: small enough for a quick test, the same physics.
pub fn small_config() -> Config {
    let mut cfg = Config::default();
    cfg.box_.length = 0.006;
    cfg.bed.counts = vec![26, 51, 103, 51, 26];
    cfg
}

pub fn assert_same_state(a: &BedState, b: &BedState) {
    let (ga, gb) = (&a.grains, &b.grains);
    for (name, x, y) in [
        ("x", &ga.x, &gb.x),
        ("z", &ga.z, &gb.z),
        ("vx", &ga.vx, &gb.vx),
        ("vz", &ga.vz, &gb.vz),
        ("ax", &ga.ax, &gb.ax),
        ("az", &ga.az, &gb.az),
        ("ax_prev", &ga.ax_prev, &gb.ax_prev),
        ("az_prev", &ga.az_prev, &gb.az_prev),
    ] {
        assert!(bits(x) == bits(y), "grains.{name} differ");
    }
    assert_eq!(a.contacts.len(), b.contacts.len());
    for (c, d) in a.contacts.iter().zip(&b.contacts) {
        assert_eq!((c.i, c.j), (d.i, d.j));
        assert_eq!(c.delta_t.to_bits(), d.delta_t.to_bits());
        assert_eq!(c.f_damp.to_bits(), d.f_damp.to_bits());
        assert_eq!(c.f_t.to_bits(), d.f_t.to_bits());
    }
    assert_eq!(a.floor_contacts, b.floor_contacts);
    assert_eq!(a.t.to_bits(), b.t.to_bits());
    assert_eq!(a.steps, b.steps);
}

#[test]
fn restart_in_mid_fall_is_bit_identical() {
    let cfg = small_config();
    let st = prep::generate(&prep::GenerateParams::of(&cfg), 7).unwrap();
    let mut sim = Simulation::new(cfg.sim_params(), st).unwrap();
    // Run into the collapse: grains landing on the floor and on each other.
    while sim.counts.contacts < 150 || sim.counts.sliding < 20 {
        sim.run(1000);
        assert!(sim.t < 0.1, "the bed never got busy");
    }
    let checkpoint = sim.state();
    let (_, vmax) = sim.kinetic_and_max_speed();
    assert!(vmax > 0.05, "not in mid-fall: max speed {vmax}");
    assert!(
        sim.counts.contacts > 50 && sim.counts.sliding > 5,
        "{:?}",
        sim.counts
    );
    let tangential = checkpoint
        .contacts
        .iter()
        .filter(|c| c.delta_t != 0.0)
        .count();
    assert!(tangential > 50);
    let mut resumed = Simulation::new(cfg.sim_params(), checkpoint).unwrap();
    sim.run(20_000);
    resumed.run(20_000);
    assert_same_state(&sim.state(), &resumed.state());
    assert!(resumed.list_builds() > 1);
}
