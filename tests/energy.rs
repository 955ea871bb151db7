//! With every dissipation switched off (all eta = 0, mu large), the settled bed struck by a grain
//! conserves energy: kinetic + gravitational + elastic (normal and tangential springs), with the
//! tangential spring energy dropped when a contact opens tallied apart.

use splash::config::Config;
use splash::dem::Simulation;
use splash::io::read_bed;
use std::path::Path;

#[test]
fn undamped_impact_conserves_energy() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let bed = read_bed(&path).unwrap();
    let cfg = Config::from_toml(&bed.config_toml, "bed").unwrap();
    let mut p = cfg.sim_params();
    if let Ok(v) = std::env::var("SPC") {
        p.dt = cfg.shortest_contact_time() / v.parse::<f64>().unwrap();
    }
    if let Ok(v) = std::env::var("KT") {
        p.law.kt = v.parse().unwrap();
    }
    p.law.eta_n = 0.0;
    p.law.eta_t = 0.0;
    p.law.eta_floor = 0.0;
    p.law.mu = 1e6;
    let mut state = bed.state.clone();
    let d = 240e-6;
    let m = cfg.mass(d);
    let (v, theta) = (3.0f64, 30f64.to_radians());
    let z_b = state.z_top();
    state.grains.push(
        0.0125,
        z_b + d,
        v * theta.cos(),
        -v * theta.sin(),
        p.gravity,
        d,
        m,
    );
    let mut sim = Simulation::new(p, state).unwrap();
    let e0 = sim.energy().mechanical();
    let e_inc = 0.5 * m * v * v;
    let mut max_dev: f64 = 0.0;
    let mut max_contacts = 0;
    for step in 0..100_000 {
        sim.step();
        let e = sim.energy();
        let dev = (e.mechanical() + e.dropped_tangential - e0).abs();
        if std::env::var("TRACE").is_ok() && dev > max_dev * 1.05 {
            eprintln!(
                "{step} dev {:+.3e} dropped {:.3e}",
                (e.mechanical() + e.dropped_tangential - e0) / e_inc,
                e.dropped_tangential / e_inc
            );
        }
        max_dev = max_dev.max(dev);
        max_contacts = max_contacts.max(sim.counts.contacts);
    }
    let e = sim.energy();
    eprintln!(
        "max |E(t) - E(0)| / E_inc = {:.3e} over 1e5 steps (dt = {:.3e} s); dropped tangential energy {:.3e} E_inc; final kinetic {:.3e} E_inc",
        max_dev / e_inc,
        sim.p.dt,
        e.dropped_tangential / e_inc,
        e.kinetic / e_inc
    );
    assert!(
        max_dev <= 1e-3 * e_inc,
        "max deviation {:.3e} of the incident energy",
        max_dev / e_inc
    );
}
