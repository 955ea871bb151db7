//! Head-on binary collisions against docs/model.md §2's analytic restitution coefficient and
//! contact time, at the default time step, for several contact-onset phases within a step;
//! and a contact across the periodic boundary behaving like one inside the box.

use splash::config::Config;
use splash::dem::{contact_time, BedState, Floor, Grains, Simulation};

struct Outcome {
    e: f64,
    tc: f64,
}

/// Two grains (or one grain and a floor grain when `d2` is None) approach head-on along `axis`
/// (0 = x, 1 = z) with relative speed `v`; the gap at t = 0 is such that contact begins a
/// fraction `phase` of a step after a whole step.
fn collide(cfg: &Config, d1: f64, d2: Option<f64>, v: f64, phase: f64, x0: f64) -> Outcome {
    let mut p = cfg.sim_params();
    p.gravity = 0.0;
    let dt = p.dt;
    let mut g = Grains::default();
    let floor;
    let gap = v * dt * (10.0 + phase);
    match d2 {
        Some(d2) => {
            let rsum = 0.5 * (d1 + d2);
            let m1 = cfg.mass(d1);
            let m2 = cfg.mass(d2);
            // Centre-of-mass frame.
            let v1 = v * m2 / (m1 + m2);
            let v2 = -v * m1 / (m1 + m2);
            g.push(x0, 0.003, v1, 0.0, 0.0, d1, m1);
            let mut x2 = x0 + rsum + gap;
            if x2 >= p.box_l {
                x2 -= p.box_l;
            }
            g.push(x2, 0.003, v2, 0.0, 0.0, d2, m2);
            floor = Floor {
                x: vec![],
                d: cfg.box_.floor_diameter,
            };
        }
        None => {
            floor = Floor::uniform(cfg.box_.floor_count(), cfg.box_.floor_diameter, p.box_l);
            let reach = 0.5 * (d1 + floor.d);
            g.push(floor.x[100], reach + gap, 0.0, -v, 0.0, d1, cfg.mass(d1));
        }
    }
    let state = BedState {
        grains: g,
        floor,
        contacts: vec![],
        floor_contacts: vec![],
        t: 0.0,
        steps: 0,
    };
    let mut sim = Simulation::new(p, state).unwrap();
    let overlap = |sim: &Simulation| -> f64 {
        let g = &sim.grains;
        match d2 {
            Some(d2) => {
                let mut dx = g.x[1] - g.x[0];
                let l = sim.params.box_l;
                if dx > 0.5 * l {
                    dx -= l;
                } else if dx < -0.5 * l {
                    dx += l;
                }
                0.5 * (d1 + d2) - (dx * dx + (g.z[1] - g.z[0]).powi(2)).sqrt()
            }
            None => 0.5 * (d1 + sim.floor.d) - g.z[0],
        }
    };
    let rel_v = |sim: &Simulation| -> f64 {
        match d2 {
            Some(_) => sim.grains.vx[0] - sim.grains.vx[1],
            None => -sim.grains.vz[0],
        }
    };
    let v_in = rel_v(&sim);
    let (mut prev_t, mut prev_o) = (sim.t, overlap(&sim));
    let mut t_on = None;
    let mut t_off = None;
    for _ in 0..100_000 {
        sim.step();
        let o = overlap(&sim);
        let cross = |t0: f64, o0: f64, t1: f64, o1: f64| t0 + (t1 - t0) * o0 / (o0 - o1);
        if t_on.is_none() && prev_o <= 0.0 && o > 0.0 {
            t_on = Some(cross(prev_t, prev_o, sim.t, o));
        }
        if t_on.is_some() && prev_o > 0.0 && o <= 0.0 {
            t_off = Some(cross(prev_t, prev_o, sim.t, o));
            break;
        }
        prev_t = sim.t;
        prev_o = o;
    }
    // Run one more step so the velocity is that of free flight.
    sim.step();
    Outcome {
        e: -rel_v(&sim) / v_in,
        tc: t_off.expect("contact never ended") - t_on.expect("contact never began"),
    }
}

fn check(name: &str, d1: f64, d2: Option<f64>, e_doc: f64, tc_doc: Option<f64>) {
    let cfg = Config::default();
    let c = &cfg.contact;
    let m1 = cfg.mass(d1);
    let (m_red, eta) = match d2 {
        Some(d2) => (m1 * cfg.mass(d2) / (m1 + cfg.mass(d2)), c.eta_n),
        None => (m1, c.eta_floor),
    };
    let (tc_a, e_a) = contact_time(m_red, c.kn, eta).unwrap();
    // The analytic values are the ones docs/model.md §2.6 quotes.
    assert!(
        (e_a - e_doc).abs() < 0.0015,
        "{name}: analytic e = {e_a}, doc {e_doc}"
    );
    if let Some(t) = tc_doc {
        assert!(
            (tc_a - t).abs() / t < 0.003,
            "{name}: analytic t_c = {tc_a}, doc {t}"
        );
    }
    for &phase in &[0.0, 0.13, 0.37, 0.5, 0.71, 0.94] {
        for &v in &[0.5, 1.0, 3.0] {
            let o = collide(&cfg, d1, d2, v, phase, 0.01);
            let de = (o.e - e_a).abs() / e_a;
            let dt = (o.tc - tc_a).abs() / tc_a;
            eprintln!(
                "{name} v={v} phase={phase}: e = {:.5} (analytic {e_a:.5}, {:+.3}%), t_c = {:.4} us (analytic {:.4}, {:+.3}%)",
                o.e,
                100.0 * (o.e - e_a) / e_a,
                o.tc * 1e6,
                tc_a * 1e6,
                100.0 * (o.tc - tc_a) / tc_a
            );
            assert!(de < 0.01, "{name} phase {phase}: e = {} vs {e_a}", o.e);
            assert!(dt < 0.01, "{name} phase {phase}: t_c = {} vs {tc_a}", o.tc);
        }
    }
}

#[test]
fn head_on_240_240() {
    check("240-240", 240e-6, Some(240e-6), 0.500, Some(3.06e-6));
}

#[test]
fn head_on_160_160() {
    check("160-160", 160e-6, Some(160e-6), 0.258, Some(1.771e-6));
}

#[test]
fn head_on_320_320() {
    check("320-320", 320e-6, Some(320e-6), 0.64, None);
}

#[test]
fn head_on_160_on_floor_grain() {
    check("160-floor", 160e-6, None, 0.053, Some(3.15e-6));
}

#[test]
fn contact_across_the_periodic_boundary_acts_like_one_inside() {
    let cfg = Config::default();
    let l = cfg.box_.length;
    let inside = collide(&cfg, 240e-6, Some(200e-6), 1.0, 0.3, 0.01);
    // Grain 1 just left of x = L: grain 2 starts across the boundary, near x = 0.
    let across = collide(&cfg, 240e-6, Some(200e-6), 1.0, 0.3, l - 100e-6);
    assert!(
        (inside.e - across.e).abs() < 1e-9 * inside.e,
        "{} vs {}",
        inside.e,
        across.e
    );
    assert!((inside.tc - across.tc).abs() < 1e-6 * inside.tc);
}
