//! With every dissipation switched off (all eta = 0, mu large), the settled bed struck by a grain
//! conserves energy: kinetic + gravitational + elastic (normal and tangential springs), with the
//! tangential spring energy dropped when a contact opens tallied apart; and with the rotation
//! option, with the rotational kinetic energy (1/2) I w^2 in the balance.

use splash::config::Config;
use splash::dem::Simulation;
use splash::io::read_bed;
use std::path::Path;

/// The impact of a 240 um grain at 3 m/s, 30 degrees, on the shipped bed with every dissipation
/// off, run for 1e5 steps of t_c,min / `steps_per_contact`; returns max |E(t) - E(0)| / E_inc.
fn max_energy_deviation(steps_per_contact: f64, rotation: bool) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let bed = read_bed(&path).unwrap();
    let cfg = Config::from_toml(&bed.config_toml, "bed").unwrap();
    let mut p = cfg.sim_params();
    p.dt = cfg.shortest_contact_time() / steps_per_contact;
    p.law.eta_n = 0.0;
    p.law.eta_t = 0.0;
    p.law.eta_floor = 0.0;
    p.law.mu = 1e6;
    p.law.rotation = rotation;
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
    let i = state.grains.len() - 1;
    let mut sim = Simulation::new(p, state).unwrap();
    let e0 = sim.energy().mechanical();
    let e_inc = 0.5 * m * v * v;
    let mut max_dev: f64 = 0.0;
    let mut max_dv: f64 = 0.0;
    let mut max_rot: f64 = 0.0;
    for _ in 0..100_000 {
        sim.step();
        let e = sim.energy();
        max_rot = max_rot.max(e.rotational);
        max_dev = max_dev.max((e.mechanical() + e.dropped_tangential - e0).abs());
        let dv = (sim.grains.vx[i] - v * theta.cos()).hypot(sim.grains.vz[i] + v * theta.sin());
        max_dv = max_dv.max(dv);
    }
    // The grain did strike the bed (a flight alone would conserve energy trivially): in free
    // fall over these 1e5 steps its velocity would change by g t, 2.5 % of v; the strike turns
    // it round.
    assert!(
        max_dv > 0.5 * v,
        "the incident grain's velocity changed by {max_dv:.3} m/s at most: it never struck the bed"
    );
    // With rotation the grains do spin (a balance without spin would hold trivially).
    assert_eq!(
        max_rot > 1e-3 * e_inc,
        rotation,
        "rotational energy up to {max_rot:e} J"
    );
    let e = sim.energy();
    eprintln!(
        "dt = t_c,min / {steps_per_contact}, rotation {rotation}: max |E(t) - E(0)| / E_inc = \
         {:.3e} over 1e5 steps; dropped tangential spring energy {:.3e} E_inc; final kinetic \
         {:.3e} E_inc; rotational energy up to {:.3e} E_inc",
        max_dev / e_inc,
        e.dropped_tangential / e_inc,
        e.kinetic / e_inc,
        max_rot / e_inc
    );
    max_dev / e_inc
}

/// Velocity Verlet's energy measured at the step times oscillates during a contact by about
/// (omega dt)^2 / 4 of that contact's energy (2e-3 for a hard 240 um collision at the default
/// step; the default-step figure is printed by `undamped_impact_at_the_default_step`). At half
/// the default step the whole impact, its splash and 1e5 steps stay within 1e-3 of the incident
/// energy.
#[test]
fn undamped_impact_conserves_energy() {
    let dev = max_energy_deviation(40.0, false);
    assert!(
        dev <= 1e-3,
        "max deviation {dev:.3e} of the incident energy"
    );
}

/// The same at the default step: no drift beyond the transient of the collisions.
#[test]
fn undamped_impact_at_the_default_step() {
    let dev = max_energy_deviation(20.0, false);
    assert!(
        dev <= 3e-3,
        "max deviation {dev:.3e} of the incident energy"
    );
}

/// With rotation (every dissipation off, the friction limit never reached): translation,
/// rotation, gravity and the springs together conserve energy as tightly as without.
#[test]
fn undamped_impact_with_rotation_conserves_energy() {
    let dev = max_energy_deviation(40.0, true);
    assert!(
        dev <= 1e-3,
        "max deviation {dev:.3e} of the incident energy"
    );
}
