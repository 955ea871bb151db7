//! The shipped relaxed bed (data/beds/paper_seed1.h5, made by `splash generate` and
//! `splash relax` with data/paper.toml): at rest by the stated criterion, the floor carrying
//! the weight, and the figures docs/model.md §9 expects.

use splash::config::Config;
use splash::dem::Simulation;
use splash::io::read_bed;
use splash::prep;
use std::path::Path;

#[test]
fn shipped_bed_is_at_rest_and_carried_by_the_floor() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let bed = read_bed(&path).unwrap();
    let cfg = Config::from_toml(&bed.config_toml, "bed").unwrap();
    // The paper's config apart from its [run] section (which names this very bed).
    let mut paper =
        Config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("data/paper.toml")).unwrap();
    paper.run = Default::default();
    let mut made_with = cfg.clone();
    made_with.run = Default::default();
    // The study's fast computation (`[sweep]`, which a bed does not depend on) was turned on in
    // data/paper.toml after the bed was made.
    assert!(!made_with.sweep.active_set && !made_with.sweep.free_flight);
    made_with.sweep.active_set = paper.sweep.active_set;
    made_with.sweep.free_flight = paper.sweep.free_flight;
    assert_eq!(made_with, paper);
    assert!(bed.info.at_rest);
    assert_eq!(bed.state.grains.len(), 2048);
    let mut sim = Simulation::new(cfg.sim_params(), bed.state.clone()).unwrap();
    // One step evaluates the floor force from the stored state.
    sim.step();
    let s = prep::summarize(&sim);
    eprintln!(
        "z_b = {:.3} mm, packing fraction {:.4} (bulk {:.4}), {} contacts, {} floor contacts, \
         max speed {:.2e} m/s, floor force / weight = {:.6}",
        s.z_b * 1e3,
        s.packing_fraction,
        s.bulk_packing_fraction,
        s.contacts,
        s.floor_contacts,
        s.max_speed,
        s.floor_force_over_weight
    );
    assert!(
        prep::at_rest(&sim, &cfg.relax),
        "not at rest by the criterion"
    );
    assert!(s.max_speed < cfg.relax.max_speed);
    assert_eq!(s.free_grains, 0, "grains touching nothing");
    assert!((s.floor_force_over_weight - 1.0).abs() < 1e-3);
    assert!((4.5e-3..5.8e-3).contains(&s.z_b), "z_b = {}", s.z_b);
    assert!((0.70..0.85).contains(&s.bulk_packing_fraction));
    assert!((2800..3600).contains(&s.contacts));
}
