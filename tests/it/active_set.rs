//! The optional active set (engine `active.rs`): a bed at rest freezes (after the quiet checks
//! asked) and then does not move at all; a grain in flight never freezes; an impact wakes the
//! grains it disturbs, so that the rebound of a grain dropped on a frozen bed is that of the
//! exact computation; and a frozen bed struck by a grain ends up frozen again. The statistical comparison with the exact
//! computation over a whole sweep is in docs/validation.md.

use crate::util::shipped_bed;
use splash::config::Config;
use splash::dem::active::SLEEP_EVERY;
use splash::dem::{ActiveSetParams, BedState, SimParams, Simulation};

const D: f64 = 240e-6;

/// The shipped bed with a 240 um grain released `h` above the bed top at `x`, `vz`.
fn with_grain(cfg: &Config, state: &BedState, x: f64, h: f64, vz: f64, p: &SimParams) -> BedState {
    let mut s = state.clone();
    let z = s.z_top() + h;
    s.grains.push(x, z, 0.0, vz, p.gravity, D, cfg.mass(D));
    s
}

#[test]
fn a_bed_at_rest_freezes_and_then_does_not_move() {
    let (cfg, p, state) = shipped_bed();
    let mut sim = Simulation::new(p, state).unwrap();
    sim.enable_active_set(cfg.active_set_params());
    sim.run(500);
    let n = sim.grains.len();
    assert_eq!(
        sim.frozen_count(),
        n,
        "every grain of the resting bed froze"
    );
    assert_eq!(sim.awake().unwrap().len(), 0);
    let before = sim.state();
    sim.run(1000);
    let after = sim.state();
    assert_eq!(before.grains.x, after.grains.x);
    assert_eq!(before.grains.z, after.grains.z);
    assert_eq!(
        before.contacts, after.contacts,
        "contact history kept as it was"
    );
    assert!(after
        .grains
        .vx
        .iter()
        .chain(&after.grains.vz)
        .all(|&v| v == 0.0));
}

#[test]
fn each_quiet_check_asked_makes_a_resting_bed_wait_one_check_longer_to_freeze() {
    let (cfg, p, state) = shipped_bed();
    let steps_to_first_freeze = |q: u8| {
        let mut sim = Simulation::new(p, state.clone()).unwrap();
        sim.enable_active_set(ActiveSetParams {
            quiet_checks: q,
            ..cfg.active_set_params()
        });
        let mut k = 0;
        while sim.frozen_count() == 0 {
            sim.step();
            k += 1;
            assert!(k < 10 * SLEEP_EVERY, "quiet_checks = {q}: nothing froze");
        }
        k
    };
    let k: Vec<u64> = (1..=3).map(steps_to_first_freeze).collect();
    assert_eq!(
        [k[1] - k[0], k[2] - k[1]],
        [SLEEP_EVERY, SLEEP_EVERY],
        "{k:?}"
    );
}

#[test]
fn a_grain_in_flight_never_freezes() {
    let (cfg, p, state) = shipped_bed();
    // A grain far above the bed, launched upward so that it passes its apex (where it is
    // slower than the sleep speed) during the run.
    let mut s = state.clone();
    let vz0 = 0.05;
    let z0 = s.z_top() + 0.02;
    s.grains.push(0.01, z0, 0.0, vz0, p.gravity, D, cfg.mass(D));
    let i = s.grains.len() - 1;
    let mut sim = Simulation::new(p, s).unwrap();
    sim.enable_active_set(cfg.active_set_params());
    let steps = (2.0 * vz0 / p.gravity / p.dt) as u64;
    for _ in 0..steps {
        sim.step();
        assert!(!sim.is_frozen(i), "the flying grain froze at t = {}", sim.t);
    }
    let t = steps as f64 * p.dt;
    let z = z0 + vz0 * t - 0.5 * p.gravity * t * t;
    assert!(
        (sim.grains.z[i] - z).abs() < 1e-9,
        "it followed its parabola"
    );
    assert_eq!(sim.frozen_count(), sim.grains.len() - 1);
}

/// Vertical velocity of the dropped grain `steps` steps after it was released above the bed,
/// exact and with the active set; and the fewest frozen grains seen with the active set once
/// the bed had frozen (after 500 steps).
fn drop_and_rebound(vz: f64, steps: u64) -> (f64, f64, usize, usize) {
    let (cfg, p, state) = shipped_bed();
    let s = with_grain(&cfg, &state, 0.0123, 2e-3, vz, &p);
    let i = s.grains.len() - 1;
    let mut exact = Simulation::new(p, s.clone()).unwrap();
    exact.run(steps);
    let mut act = Simulation::new(p, s).unwrap();
    act.enable_active_set(cfg.active_set_params());
    let mut least = usize::MAX;
    for k in 0..steps {
        act.step();
        if k >= 500 {
            least = least.min(act.frozen_count());
        }
    }
    (
        exact.grains.vz[i],
        act.grains.vz[i],
        least,
        act.frozen_count(),
    )
}

#[test]
fn an_impact_wakes_the_bed_it_disturbs_and_rebounds_as_in_the_exact_computation() {
    // Released 2 mm above the bed top at 2 m/s downward: it hits the bed after about 1 ms,
    // when the bed has long been frozen, and rebounds; 25,000 steps (2.2 ms) after the release
    // it is in flight again.
    let (vz_exact, vz_active, least, frozen_end) = drop_and_rebound(-2.0, 25_000);
    eprintln!(
        "rebound vz: exact {vz_exact:.6} m/s, active set {vz_active:.6} m/s; \
         fewest frozen {least}, frozen at the end {frozen_end}"
    );
    assert!(
        vz_exact > 0.05,
        "the exact grain rebounded ({vz_exact} m/s)"
    );
    assert!(
        (vz_active - vz_exact).abs() < 0.01 * vz_exact,
        "rebound with the active set {vz_active} m/s, exact {vz_exact} m/s"
    );
    assert!(
        least < 1900,
        "the impact woke the grains around it ({least} frozen at least)"
    );
}

#[test]
fn a_struck_frozen_bed_comes_back_to_rest_frozen() {
    let (cfg, p, state) = shipped_bed();
    let s = with_grain(&cfg, &state, 0.0071, 0.6 * D, -0.2, &p);
    let mut sim = Simulation::new(p, s).unwrap();
    sim.enable_active_set(cfg.active_set_params());
    let steps = (0.05 / p.dt) as u64;
    let n = sim.grains.len();
    // The bed is frozen before the strike (the grain still falling, awake)...
    let first = 500;
    sim.run(first);
    assert_eq!(
        sim.frozen_count(),
        n - 1,
        "the bed froze before the grain struck it"
    );
    // ... the strike wakes some of it (else the bed was never struck, and ending frozen would
    // say nothing) ...
    let (mut done, mut least) = (first, n);
    while done < steps {
        let k = (steps - done).min(1000);
        sim.run(k);
        done += k;
        least = least.min(sim.frozen_count());
    }
    eprintln!("fewest frozen after the bed froze: {least} of {n}");
    // (Seen: 1505 of 2049 frozen at the fewest.)
    assert!(least < n - 1, "the strike woke no bed grain");
    // ... and it all comes back to rest, frozen.
    assert_eq!(
        sim.frozen_count(),
        n,
        "every grain frozen 50 ms after a 0.2 m/s drop"
    );
}

/// With an active set, a step's drift and kick run over the list of awake grains or over all
/// grains (packed), depending on how many are awake: the two give bit-identical runs.
#[test]
fn the_packed_and_listed_loops_give_identical_runs() {
    let (cfg, p, state) = shipped_bed();
    let s = with_grain(&cfg, &state, 0.0071, 0.6 * D, -2.0, &p);
    let run = |k: usize| {
        let mut sim = Simulation::new(p, s.clone()).unwrap();
        sim.enable_active_set(cfg.active_set_params());
        sim.set_packed_above(k);
        let mut frozen = Vec::new();
        for _ in 0..40 {
            sim.run(200);
            frozen.push(sim.frozen_count());
        }
        (sim.state(), frozen)
    };
    let n = s.grains.len();
    let (listed, f1) = run(0);
    let (packed, f2) = run(n);
    assert_eq!(f1, f2);
    assert!(f1.iter().any(|&f| f > n / 2), "frozen counts {f1:?}");
    assert!(f1.iter().any(|&f| f < n), "frozen counts {f1:?}");
    assert_eq!(listed, packed);
}
