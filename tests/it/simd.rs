//! The two compiled forms of the step, AVX2 (`Simd::Auto` on a CPU with it) and portable
//! (`Simd::Portable`, what a CPU without AVX2 runs), give bit-identical runs: a grain striking
//! the shipped bed obliquely, a few thousand steps in which contacts close, slide (reach the
//! Coulomb limit) and open, exact and with the active set, every position and velocity after
//! every step and the whole state (accelerations, contact histories) every 100 steps; and the
//! same with rotation and rolling resistance (spins and their history compared too).
//!
//! The engine counts the loop runs made in each form (`Simulation::simd_runs`): the `Auto` run
//! must have run every loop in the AVX2 form where the CPU has AVX2, the `Portable` run never.
//! On a CPU without AVX2 both runs take the portable path, so the comparison compares that path
//! with itself: the test says it SKIPS, and fails under CI=true on x86-64, where AVX2 is
//! expected.

use crate::util::{self, bits, shipped_bed};

use splash::dem::{BedState, Simd, SimdRuns, Simulation};

const D: f64 = 240e-6;
const STEPS: u64 = 4000;

/// The pairs in contact, sorted.
fn touching(sim: &Simulation) -> Vec<(u32, u32)> {
    let mut c: Vec<(u32, u32)> = sim.contacts().iter().map(|c| (c.i, c.j)).collect();
    c.sort_unstable();
    c
}

/// Pairs of `a` not in `b` (both sorted).
fn not_in(a: &[(u32, u32)], b: &[(u32, u32)]) -> usize {
    a.iter().filter(|p| b.binary_search(p).is_err()).count()
}

fn same_motion(a: &Simulation, b: &Simulation, step: u64) {
    let (ga, gb) = (&a.grains, &b.grains);
    for (name, x, y) in [
        ("x", &ga.x, &gb.x),
        ("z", &ga.z, &gb.z),
        ("vx", &ga.vx, &gb.vx),
        ("vz", &ga.vz, &gb.vz),
        ("w", &ga.w, &gb.w),
    ] {
        if let Some(i) = (0..x.len()).find(|&i| x[i].to_bits() != y[i].to_bits()) {
            panic!(
                "step {step}: {name} of grain {i}: AVX2 {:e}, portable {:e}",
                x[i], y[i]
            );
        }
    }
}

fn same_state(a: &Simulation, b: &Simulation, step: u64) {
    same_motion(a, b, step);
    let (sa, sb) = (a.state(), b.state());
    let (ga, gb) = (&sa.grains, &sb.grains);
    for (name, x, y) in [
        ("ax", &ga.ax, &gb.ax),
        ("az", &ga.az, &gb.az),
        ("ax_prev", &ga.ax_prev, &gb.ax_prev),
        ("az_prev", &ga.az_prev, &gb.az_prev),
        ("aw", &ga.aw, &gb.aw),
        ("aw_prev", &ga.aw_prev, &gb.aw_prev),
    ] {
        assert!(bits(x) == bits(y), "step {step}: grains.{name} differ");
    }
    let hist = |s: &BedState| -> Vec<(u32, u32, [u64; 4])> {
        s.contacts
            .iter()
            .map(|c| {
                (
                    c.i,
                    c.j,
                    [c.delta_t, c.f_damp, c.f_t, c.m_roll].map(f64::to_bits),
                )
            })
            .collect()
    };
    assert!(
        hist(&sa) == hist(&sb),
        "step {step}: contact histories differ"
    );
    let floor = |s: &BedState| -> Vec<(u32, u32, u64)> {
        s.floor_contacts
            .iter()
            .map(|c| (c.i, c.k, c.f_damp.to_bits()))
            .collect()
    };
    assert!(
        floor(&sa) == floor(&sb),
        "step {step}: floor contacts differ"
    );
    assert_eq!(a.counts, b.counts, "step {step}");
    assert_eq!(
        (a.t.to_bits(), a.steps, a.frozen_count()),
        (b.t.to_bits(), b.steps, b.frozen_count())
    );
    assert_eq!(
        (a.floor_force.to_bits(), a.dropped_tangential.to_bits()),
        (b.floor_force.to_bits(), b.dropped_tangential.to_bits()),
        "step {step}"
    );
}

/// Did the CPU have AVX2, by the standard library's own detection (not the engine's)?
fn cpu_has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// `rolling`: None for the published model, Some(mu_r) for rotation with that rolling friction.
fn impact_both_ways(who: &str, active: bool, rolling: Option<f64>) {
    let (cfg, mut p, mut s) = shipped_bed();
    if let Some(mu_r) = rolling {
        p.law.rotation = true;
        p.law.rolling_friction = mu_r;
    }
    let z = s.z_top() + 0.6 * D;
    s.grains
        .push(0.0071, z, 2.0, -2.0, p.gravity, D, cfg.mass(D));
    let mut avx2 = Simulation::new(p, s).unwrap();
    if active {
        avx2.enable_active_set(cfg.active_set_params());
    }
    let mut portable = avx2.clone();
    portable.set_simd(Simd::Portable);
    assert_eq!((avx2.simd(), portable.simd()), (Simd::Auto, Simd::Portable));
    let rest_sliding = {
        let mut at_rest = avx2.clone();
        at_rest.step();
        at_rest.counts.sliding
    };
    let runs_before = (avx2.simd_runs(), portable.simd_runs());
    let (mut closed, mut opened, mut most_sliding) = (0, 0, 0);
    let mut before = touching(&avx2);
    for k in 1..=STEPS {
        avx2.step();
        portable.step();
        same_motion(&avx2, &portable, k);
        let now = touching(&avx2);
        closed += not_in(&now, &before);
        opened += not_in(&before, &now);
        most_sliding = most_sliding.max(avx2.counts.sliding);
        before = now;
        if k % 100 == 0 {
            same_state(&avx2, &portable, k);
        }
    }
    eprintln!(
        "active set {active}: {closed} contacts closed, {opened} opened, up to {most_sliding} sliding at once ({rest_sliding} at rest), {} frozen at the end",
        avx2.frozen_count()
    );
    // The bed alone, at rest, closes 1 contact and opens none in these steps, with up to 30
    // sliding (29 in its first step).
    assert!(
        closed >= 500 && opened >= 500,
        "{closed} closed, {opened} opened"
    );
    assert!(
        most_sliding >= rest_sliding + 200,
        "up to {most_sliding} sliding, {rest_sliding} at rest"
    );
    // Which forms the two runs really took: at least the drift, kick and pair-force loops of
    // every step, so 3 runs a step.
    let runs = |now: SimdRuns, before: SimdRuns| SimdRuns {
        portable: now.portable - before.portable,
        avx2: now.avx2 - before.avx2,
    };
    let (a, p) = (
        runs(avx2.simd_runs(), runs_before.0),
        runs(portable.simd_runs(), runs_before.1),
    );
    eprintln!("loop runs: Auto {a:?}, Portable {p:?}");
    assert!(p.portable >= 3 * STEPS && p.avx2 == 0, "Portable ran {p:?}");
    if cpu_has_avx2() {
        assert!(
            a.avx2 >= 3 * STEPS && a.portable == 0,
            "this CPU has AVX2, but the Auto run ran {a:?}: the two runs compared the portable \
             path with itself"
        );
    } else {
        assert!(a == p, "no AVX2, yet Auto ran {a:?} and Portable {p:?}");
        let why = "this CPU has no AVX2: both runs took the portable path, compared with itself";
        if cfg!(target_arch = "x86_64") {
            util::skip_or_fail(who, why);
        } else {
            util::skipped(who, why);
        }
    }
}

#[test]
fn avx2_and_portable_steps_are_bit_identical_exact() {
    impact_both_ways(
        "avx2_and_portable_steps_are_bit_identical_exact",
        false,
        None,
    );
}

#[test]
fn avx2_and_portable_steps_are_bit_identical_with_the_active_set() {
    impact_both_ways(
        "avx2_and_portable_steps_are_bit_identical_with_the_active_set",
        true,
        None,
    );
}

#[test]
fn avx2_and_portable_steps_are_bit_identical_with_rotation() {
    impact_both_ways(
        "avx2_and_portable_steps_are_bit_identical_with_rotation",
        true,
        Some(0.1),
    );
}
