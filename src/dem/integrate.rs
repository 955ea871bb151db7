//! The time step: velocity Verlet with a predicted full-step velocity for the dashpots, periodic
//! wrapping in x, gravity, the grain–grain and floor contact loops, and the bookkeeping a run
//! needs (energies, floor force, contact counts). Also the analytic binary-contact formulas used
//! to choose the time step.
//!
//! One step from t to t + dt:
//! 1. r(t+dt) = r + v dt + a dt^2 / 2;
//! 2. the dashpots see the predicted velocity v* = v + (3 a - a_prev) dt / 2, a second-order
//!    (Adams–Bashforth) estimate of v(t+dt). The half-step velocity v + a dt/2 lags by half a
//!    step, and even the first-order v + a dt leaves a 2 % error in the restitution of the
//!    strongly damped 160 um contacts at dt = t_c,min / 20; this one keeps every case of the
//!    collision tests within 0.7 %;
//! 3. a(t+dt) from the contact forces at r(t+dt), v*;
//! 4. v(t+dt) = v + (a + a(t+dt)) dt / 2.
//!
//! With the optional active set (`active.rs`) a step first applies its freeze and wake rules,
//! then runs the same loops over the awake grains and the pairs with an awake grain only (the
//! drift and kick over all grains while many are awake: on a frozen grain they change nothing).

use super::active::{merge_sorted, ActiveSet, ActiveSetParams, SLEEP_EVERY};
use super::contact::{end_correction, onset_fraction, ContactLaw};
use super::grains::{BedState, Contact, Floor, FloorContact, Grains};
use super::neighbors::{min_image, NeighborList};

/// Parameters of a run (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    pub law: ContactLaw,
    /// Gravitational acceleration g, acting along -z (m/s^2).
    pub gravity: f64,
    /// Horizontal period L (m).
    pub box_l: f64,
    /// Time step (s).
    pub dt: f64,
    /// Verlet skin (m).
    pub skin: f64,
}

/// Analytic contact time t_c = pi / (omega0 sqrt(1 - zeta^2)) (s) and restitution coefficient
/// e = exp(-pi zeta / sqrt(1 - zeta^2)) of a linear spring–dashpot contact with reduced mass
/// `m_red` (kg), stiffness `kn` and damping `eta`. Returns None when overdamped (zeta >= 1).
pub fn contact_time(m_red: f64, kn: f64, eta: f64) -> Option<(f64, f64)> {
    let omega0 = (kn / m_red).sqrt();
    let zeta = eta / (2.0 * (m_red * kn).sqrt());
    if zeta >= 1.0 {
        return None;
    }
    let s = (1.0 - zeta * zeta).sqrt();
    Some((
        std::f64::consts::PI / (omega0 * s),
        libm::exp(-std::f64::consts::PI * zeta / s),
    ))
}

/// What the force loops need of a grain's motion in the current step, grain-major so that a
/// pair's differences take one load per grain: the dashpots' predicted velocity (vx*, vz*)
/// (m/s) and the displacement (sx, sz) of the step (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
struct Motion([f64; 4]);

impl Motion {
    /// The four differences self - other: (dvx*, dvz*, dsx, dsz).
    #[inline(always)]
    fn minus(&self, other: &Motion) -> [f64; 4] {
        let (a, b) = (&self.0, &other.0);
        [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
    }

    /// The dashpots' predicted velocity (vx*, vz*) (m/s).
    #[inline(always)]
    fn velocity(&self) -> (f64, f64) {
        (self.0[0], self.0[1])
    }

    /// The squared displacement sx^2 + sz^2 (m^2).
    #[inline(always)]
    fn shift2(&self) -> f64 {
        self.0[2] * self.0[2] + self.0[3] * self.0[3]
    }
}

/// Rows 4..8 of a chunk's inputs: for each lane q with grains `ij[q]` = (i, j), the
/// differences i - j of (vx*, vz*, sx, sz). With `AVX2` (the caller guarantees the CPU has it)
/// as four packed subtractions and a 4 x 4 transpose; the same values either way.
#[inline(always)]
fn motion_differences<const AVX2: bool>(
    mo: &[Motion],
    ij: &[(usize, usize); LANES],
    a: &mut [[f64; LANES]; 8],
) {
    #[cfg(target_arch = "x86_64")]
    if AVX2 {
        // SAFETY: AVX2 is there (the caller's guarantee); the indices are checked.
        unsafe { motion_differences_avx2(mo, ij, a) };
        return;
    }
    for (q, &(i, j)) in ij.iter().enumerate() {
        let d = mo[i].minus(&mo[j]);
        for r in 0..4 {
            a[4 + r][q] = d[r];
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn motion_differences_avx2(
    mo: &[Motion],
    ij: &[(usize, usize); LANES],
    a: &mut [[f64; LANES]; 8],
) {
    use std::arch::x86_64::*;
    const _: () = assert!(LANES == 4);
    let d = |q: usize| {
        let (i, j) = ij[q];
        let (mi, mj) = (&mo[i].0, &mo[j].0);
        // SAFETY: `Motion` is 32 bytes, aligned to 32.
        unsafe { _mm256_sub_pd(_mm256_load_pd(mi.as_ptr()), _mm256_load_pd(mj.as_ptr())) }
    };
    let (d0, d1, d2, d3) = (d(0), d(1), d(2), d(3));
    let t0 = _mm256_unpacklo_pd(d0, d1);
    let t1 = _mm256_unpackhi_pd(d0, d1);
    let t2 = _mm256_unpacklo_pd(d2, d3);
    let t3 = _mm256_unpackhi_pd(d2, d3);
    // SAFETY: each row holds LANES = 4 values.
    unsafe {
        _mm256_storeu_pd(a[4].as_mut_ptr(), _mm256_permute2f128_pd(t0, t2, 0x20));
        _mm256_storeu_pd(a[5].as_mut_ptr(), _mm256_permute2f128_pd(t1, t3, 0x20));
        _mm256_storeu_pd(a[6].as_mut_ptr(), _mm256_permute2f128_pd(t0, t2, 0x31));
        _mm256_storeu_pd(a[7].as_mut_ptr(), _mm256_permute2f128_pd(t1, t3, 0x31));
    }
}

/// max_i (sx_i^2 + sz_i^2), written as eight lanes of selects so that it compiles to packed
/// instructions with independent accumulators (a maximum does not depend on the order).
#[inline(always)]
fn max_square(mo: &[Motion]) -> f64 {
    const W: usize = 8;
    let mut m = [0.0f64; W];
    let chunks = mo.chunks_exact(W);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..W {
            let s2 = c[l].shift2();
            m[l] = if s2 > m[l] { s2 } else { m[l] };
        }
    }
    let mut best = 0.0;
    for v in m {
        best = if v > best { v } else { best };
    }
    for c in rest {
        let s2 = c.shift2();
        best = if s2 > best { s2 } else { best };
    }
    best
}

/// Energy bookkeeping of the current state (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    pub kinetic: f64,
    /// m g z summed over grains.
    pub potential: f64,
    /// Elastic energy of normal overlaps (grain–grain and floor).
    pub normal_spring: f64,
    /// Elastic energy of tangential springs of open contacts.
    pub tangential_spring: f64,
    /// Tangential spring energy that was dropped when contacts opened (cumulative).
    pub dropped_tangential: f64,
}

impl Energy {
    /// Kinetic + potential + elastic (without the dropped part).
    pub fn mechanical(&self) -> f64 {
        self.kinetic + self.potential + self.normal_spring + self.tangential_spring
    }
}

/// Contacts computed side by side in the force loop.
const LANES: usize = 4;

/// A step that opens or closes more contacts than this makes the next step sort the pairs into
/// those in contact and apart again (see `PairScratch`).
const MAX_LIST_EDITS: usize = 32;

/// With an active set, the drift and kick loops run over the list of awake grains while fewer
/// than 1 / PACKED_ABOVE of the grains are awake, and over all grains (packed) otherwise.
const PACKED_ABOVE: usize = 3;

/// Scratch of the force loop: compacted pair lists and per-pair forces.
#[derive(Clone, Debug, Default)]
struct PairScratch {
    /// Pairs in contact at the last evaluation.
    cont: Vec<u32>,
    /// Pairs apart at the last evaluation that may touch now.
    cand: Vec<u32>,
    /// Pairs whose contact opened in this step, then those that closed.
    edge: Vec<u32>,
    /// Pairs in contact now or at the last evaluation, when some contact closed.
    live: Vec<u32>,
    /// Force on the pair's first grain (N).
    fxp: Vec<f64>,
    fzp: Vec<f64>,
    /// Kept from step to step until the next list build (or, with an active set, until grains
    /// freeze or wake): the pairs evaluated (all, or those with an awake grain) that were in
    /// contact (`cont[..n_cont]`) and apart (`apart`) at the last evaluation, in pair order,
    /// so that a step scans the pairs apart for candidates instead of sorting every pair.
    lists_valid: bool,
    n_cont: usize,
    apart: Vec<u32>,
}

/// What an established contact's force needs: separation (j - i), contact distance, stored
/// tangential elongation, predicted relative velocity and step displacement (i - j).
#[derive(Clone, Copy, Debug, Default)]
struct ContactInput {
    dx: f64,
    dz: f64,
    s: f64,
    hist: f64,
    dvx: f64,
    dvz: f64,
    dsx: f64,
    dsz: f64,
}

/// An established contact's new history and its force on the first grain.
#[derive(Clone, Copy, Debug, Default)]
struct ContactOutput {
    hist: f64,
    fd: f64,
    ft: f64,
    ov: f64,
    fx: f64,
    fz: f64,
    sliding: bool,
    /// Still in contact (|r_j - r_i| < contact distance); if not, the rest is meaningless.
    touch: bool,
}

/// The force of a contact that was already closed at the last evaluation and still is.
#[inline(always)]
fn established_contact(law: &ContactLaw, c: &ContactInput) -> ContactOutput {
    let r2 = c.dx * c.dx + c.dz * c.dz;
    let r = r2.sqrt();
    let inv_r = 1.0 / r;
    let nx = c.dx * inv_r;
    let nz = c.dz * inv_r;
    let rate_n = c.dvx * nx + c.dvz * nz;
    let rate_t = c.dvz * nx - c.dvx * nz;
    let shift_t = c.dsz * nx - c.dsx * nz;
    let delta = c.s - r;
    let pf = law.pair(delta, rate_n, c.hist, rate_t, shift_t, None);
    ContactOutput {
        hist: pf.delta_t,
        fd: pf.f_damp,
        ft: pf.f_t,
        ov: delta,
        fx: pf.f_n * nx - pf.f_t * nz,
        fz: pf.f_n * nz + pf.f_t * nx,
        sliding: pf.sliding,
        touch: r2 < c.s * c.s,
    }
}

/// Counters of the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepCounts {
    pub contacts: usize,
    pub floor_contacts: usize,
    pub sliding: usize,
}

/// Which compiled form of the drift, kick and grain–grain force loops a simulation runs. Both
/// do the same IEEE operations (no fused multiply–add), so a run is the same bit for bit either
/// way; `Portable` lets a machine with AVX2 run, and test, the code other machines run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Simd {
    /// The AVX2 form where the CPU has it (looked up once per loop and step), the portable
    /// one elsewhere.
    #[default]
    Auto,
    /// The portable form, whatever the CPU.
    Portable,
}

/// A running simulation: the state plus the working arrays of the step.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub p: SimParams,
    pub g: Grains,
    pub floor: Floor,
    /// Physical time (s) and steps taken.
    pub t: f64,
    pub steps: u64,
    /// Grains taken out of the simulation (not integrated, never in contact).
    pub removed: Vec<bool>,
    nl: NeighborList,
    inv_m: Vec<f64>,
    /// Gravity of each grain (m/s^2): g, or 0 for a removed grain.
    grav: Vec<f64>,
    /// Upper bound of any grain's displacement since the last neighbour-list build (m).
    moved: f64,
    /// Each grain's predicted velocity and displacement in the current step, grain-major (see
    /// [`Motion`]).
    mo: Vec<Motion>,
    /// Scratch of the force loop.
    scratch: PairScratch,
    fx: Vec<f64>,
    fz: Vec<f64>,
    /// Vertical force of the floor on the grains at the last step (N).
    pub floor_force: f64,
    /// Tangential spring energy dropped when contacts opened, summed since the start (J).
    pub dropped_tangential: f64,
    pub counts: StepCounts,
    /// The optional active set (None: every grain integrated every step, the exact computation).
    active: Option<ActiveSet>,
    /// With an active set: the packed drift and kick loops run while more than 1/this of the
    /// grains are awake (see `step`).
    packed_above: usize,
    /// The compiled form of the step's loops.
    simd: Simd,
}

impl Simulation {
    /// Start from a bed state. Its contact history is loaded into the neighbour lists; a
    /// contact of the history between grains that do not touch is an error (the state is
    /// inconsistent).
    pub fn new(p: SimParams, state: BedState) -> Result<Simulation, String> {
        let n = state.grains.len();
        let mut sim = Simulation {
            p,
            inv_m: state.grains.m.iter().map(|m| 1.0 / m).collect(),
            grav: vec![p.gravity; n],
            moved: 0.0,
            g: state.grains,
            floor: state.floor,
            t: state.t,
            steps: state.steps,
            removed: vec![false; n],
            nl: NeighborList::new(p.skin),
            mo: vec![Motion::default(); n],
            scratch: PairScratch::default(),
            fx: vec![0.0; n],
            fz: vec![0.0; n],
            floor_force: 0.0,
            dropped_tangential: 0.0,
            counts: StepCounts::default(),
            active: None,
            packed_above: PACKED_ABOVE,
            simd: Simd::Auto,
        };
        sim.rebuild();
        // The overlaps of the last evaluation are those at the current positions.
        for k in 0..sim.nl.pairs.len() {
            let (i, j) = (sim.nl.pairs.a[k] as usize, sim.nl.pairs.b[k] as usize);
            sim.nl.pairs.ov[k] = sim.pair_overlap(i, j, sim.nl.pairs.rsum[k]);
        }
        for k in 0..sim.nl.floor.len() {
            let (i, f) = (sim.nl.floor.a[k] as usize, sim.nl.floor.b[k] as usize);
            sim.nl.floor.ov[k] = sim.floor_overlap(i, f, sim.nl.floor.rsum[k]);
        }
        for c in &state.contacts {
            match sim.nl.pairs.find(c.i, c.j) {
                Some(k) if sim.nl.pairs.ov[k] >= 0.0 => {
                    sim.nl.pairs.hist[k] = c.delta_t;
                    sim.nl.pairs.fd[k] = c.f_damp;
                    sim.nl.pairs.ft[k] = c.f_t;
                }
                _ => {
                    return Err(format!(
                        "the contact history lists grains {} and {}, which do not touch",
                        c.i, c.j
                    ))
                }
            }
        }
        for c in &state.floor_contacts {
            match sim.nl.floor.find(c.i, c.k) {
                Some(k) if sim.nl.floor.ov[k] >= 0.0 => sim.nl.floor.fd[k] = c.f_damp,
                _ => {
                    return Err(format!(
                        "the floor contact history lists grain {} on floor grain {}, which do not touch",
                        c.i, c.k
                    ))
                }
            }
        }
        Ok(sim)
    }

    fn rebuild(&mut self) {
        self.moved = 0.0;
        self.scratch.lists_valid = false;
        // With an active set, grains frozen since the last build keep their pairs.
        self.nl.build(
            &self.g.x,
            &self.g.z,
            &self.g.d,
            &self.removed,
            self.active.as_ref().map(|a| &a.moved_since_build[..]),
            &self.floor.x,
            self.floor.d,
            self.p.box_l,
        );
        if let Some(act) = &mut self.active {
            act.refresh_pairs(&self.nl.pairs, &self.nl.floor);
            act.list_built();
        }
    }

    /// Switch the active set on (see `active.rs`): from now on grains at rest far from moving
    /// ones are frozen and woken when a neighbour moves. Not the exact computation.
    pub fn enable_active_set(&mut self, params: ActiveSetParams) {
        let mut act = ActiveSet::new(params, self.g.len());
        act.refresh_pairs(&self.nl.pairs, &self.nl.floor);
        act.refresh_awake(&self.removed);
        self.active = Some(act);
        self.scratch.lists_valid = false;
    }

    /// With an active set, run the packed drift and kick loops while more than 1/`k` of the
    /// grains are awake (default 3; 0: never). The results do not depend on it, only the speed.
    pub fn set_packed_above(&mut self, k: usize) {
        self.packed_above = k;
    }

    /// Run the step's loops in their AVX2 form where the CPU has it (`Simd::Auto`, the default)
    /// or in the portable form (`Simd::Portable`). The results do not depend on it, only the
    /// speed.
    pub fn set_simd(&mut self, simd: Simd) {
        self.simd = simd;
    }

    /// The compiled form of the step's loops asked for (see [`Simulation::set_simd`]).
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Number of frozen grains (0 without an active set).
    pub fn frozen_count(&self) -> usize {
        self.active.as_ref().map_or(0, |a| a.n_frozen)
    }

    /// With an active set, the grains it integrates (awake, still in the simulation), in order;
    /// the others did not move in the last step. None without an active set.
    pub fn awake(&self) -> Option<&[u32]> {
        self.active.as_ref().map(|a| &a.awake[..])
    }

    /// Whether grain `i` is frozen by the active set.
    pub fn is_frozen(&self, i: usize) -> bool {
        self.active.as_ref().is_some_and(|a| a.frozen[i])
    }

    /// Stop grain `i`: at rest, no gravity, not integrated.
    fn freeze(&mut self, i: usize) {
        self.inv_m[i] = 0.0;
        self.grav[i] = 0.0;
        let g = &mut self.g;
        (
            g.vx[i],
            g.vz[i],
            g.ax[i],
            g.az[i],
            g.ax_prev[i],
            g.az_prev[i],
        ) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        self.mo[i] = Motion::default();
    }

    /// The active set's wake rule, before the drift of a step.
    fn wake_moving_neighbours(&mut self) {
        let Some(act) = &mut self.active else { return };
        let g = &self.g;
        let wake = act.to_wake(&self.nl.pairs.a, &self.nl.pairs.b, |m| {
            (
                g.vx[m] * g.vx[m] + g.vz[m] * g.vz[m],
                g.ax[m] * g.ax[m] + g.az[m] * g.az[m],
            )
        });
        if wake.is_empty() {
            return;
        }
        self.scratch.lists_valid = false;
        for &i in &wake {
            act.mark_awake(i);
            self.inv_m[i] = 1.0 / self.g.m[i];
            self.grav[i] = self.p.gravity;
            // Forces from awake neighbours were summed into it while frozen.
            (self.fx[i], self.fz[i]) = (0.0, 0.0);
        }
        act.woken(&wake, &self.nl.pairs, &self.nl.floor);
        #[cfg(debug_assertions)]
        {
            let mut full = act.clone();
            full.refresh_pairs(&self.nl.pairs, &self.nl.floor);
            full.refresh_awake(&self.removed);
            assert_eq!(
                (&act.pairs, &act.boundary, &act.floor_pairs, &act.awake),
                (&full.pairs, &full.boundary, &full.floor_pairs, &full.awake),
                "incremental wake lists differ from a full refresh"
            );
        }
    }

    /// The active set's freeze rule, every `SLEEP_EVERY` steps.
    fn freeze_quiet(&mut self) {
        // Quiet grains touch something: a grain at the top of a hop is slow but flying.
        let coord = self.coordination();
        let Some(act) = &mut self.active else { return };
        let (s2, a2) = (
            act.params.speed * act.params.speed,
            act.params.accel * act.params.accel,
        );
        let g = &self.g;
        let freeze = act.to_freeze(&self.nl.pairs.a, &self.nl.pairs.b, |i| {
            coord[i] > 0
                && g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i] < s2
                && g.ax[i] * g.ax[i] + g.az[i] * g.az[i] < a2
        });
        if freeze.is_empty() {
            return;
        }
        self.scratch.lists_valid = false;
        for &i in &freeze {
            act.mark_frozen(i);
        }
        act.refresh_pairs(&self.nl.pairs, &self.nl.floor);
        act.refresh_awake(&self.removed);
        for i in freeze {
            self.freeze(i);
        }
    }

    /// Overlap (d_i + d_j)/2 - |r_j - r_i| of two grains (m), or -1 if they do not touch,
    /// computed exactly as the force loop computes it.
    fn pair_overlap(&self, i: usize, j: usize, s: f64) -> f64 {
        let l = self.p.box_l;
        let dx = min_image(self.g.x[j] - self.g.x[i], l, 0.5 * l);
        let dz = self.g.z[j] - self.g.z[i];
        let r2 = dx * dx + dz * dz;
        if r2 >= s * s {
            -1.0
        } else {
            s - r2.sqrt()
        }
    }

    /// Overlap of grain i with floor grain f (m), or -1 if they do not touch.
    fn floor_overlap(&self, i: usize, f: usize, s: f64) -> f64 {
        let l = self.p.box_l;
        let dx = min_image(self.floor.x[f] - self.g.x[i], l, 0.5 * l);
        let dz = -self.g.z[i];
        let r2 = dx * dx + dz * dz;
        if r2 >= s * s {
            -1.0
        } else {
            s - r2.sqrt()
        }
    }

    /// The current state, with the history of every contact, sorted.
    pub fn state(&self) -> BedState {
        BedState {
            grains: self.g.clone(),
            floor: self.floor.clone(),
            contacts: self.contacts(),
            floor_contacts: self.floor_contacts(),
            t: self.t,
            steps: self.steps,
        }
    }

    /// Grain–grain pairs in contact (at the last evaluation), with their history.
    pub fn contacts(&self) -> Vec<Contact> {
        let pl = &self.nl.pairs;
        (0..pl.len())
            .filter(|&k| pl.ov[k] >= 0.0)
            .map(|k| Contact {
                i: pl.a[k],
                j: pl.b[k],
                delta_t: pl.hist[k],
                f_damp: pl.fd[k],
                f_t: pl.ft[k],
            })
            .collect()
    }

    /// Grain–floor contacts (at the last evaluation), with their history.
    pub fn floor_contacts(&self) -> Vec<FloorContact> {
        let fl = &self.nl.floor;
        (0..fl.len())
            .filter(|&k| fl.ov[k] >= 0.0)
            .map(|k| FloorContact {
                i: fl.a[k],
                k: fl.b[k],
                f_damp: fl.fd[k],
            })
            .collect()
    }

    /// Number of listed grain–grain and floor pairs.
    pub fn listed_pairs(&self) -> (usize, usize) {
        (self.nl.pairs.len(), self.nl.floor.len())
    }

    /// Number of neighbour-list builds so far.
    pub fn list_builds(&self) -> u64 {
        self.nl.builds
    }

    /// Take grain `i` out of the simulation: it stops moving and touches nothing from now on.
    pub fn remove(&mut self, i: usize) {
        self.removed[i] = true;
        if let Some(act) = &mut self.active {
            if act.frozen[i] {
                act.mark_awake(i);
            }
            act.refresh_awake(&self.removed);
        }
        self.inv_m[i] = 0.0;
        self.grav[i] = 0.0;
        self.g.ax_prev[i] = 0.0;
        self.g.az_prev[i] = 0.0;
        self.g.vx[i] = 0.0;
        self.g.vz[i] = 0.0;
        self.g.ax[i] = 0.0;
        self.g.az[i] = 0.0;
        // Rebuild at once so that no pair slot refers to it.
        self.rebuild();
    }

    /// Advance the grains `flying`, which touch nothing, along their free-flight parabolas by
    /// `n` steps' worth of time (exactly, not stepwise), leaving every other grain as it is; the
    /// step count is not advanced (those steps were not integrated). The caller guarantees that
    /// nothing would have touched them meanwhile.
    pub fn skip_free_flight(&mut self, flying: &[usize], n: u64) {
        let tau = n as f64 * self.p.dt;
        let g = self.p.gravity;
        let l = self.p.box_l;
        for &i in flying {
            let gr = &mut self.g;
            gr.x[i] = (gr.x[i] + gr.vx[i] * tau).rem_euclid(l);
            gr.z[i] += gr.vz[i] * tau - 0.5 * g * tau * tau;
            gr.vz[i] -= g * tau;
            gr.ax[i] = 0.0;
            gr.az[i] = -g;
            gr.ax_prev[i] = 0.0;
            gr.az_prev[i] = -g;
        }
        self.t += tau;
        self.rebuild();
    }

    /// Advance `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Advance one time step.
    pub fn step(&mut self) {
        if self.active.is_some() {
            if self.steps % SLEEP_EVERY == 0 {
                self.freeze_quiet();
            }
            self.wake_moving_neighbours();
        }
        // With an active set only the awake grains move (a frozen grain has zero velocity,
        // acceleration, displacement, inverse mass and gravity); without, every grain, in loops
        // the compiler packs. The packed loops leave a frozen grain exactly as it is (they add
        // zeros; its force sum, cleared anyway when it wakes, is cleared every step), so they
        // also serve an active set while many grains are awake: the same results, faster than
        // the loops over the list of awake grains.
        let awake = self.active.as_mut().map(|a| std::mem::take(&mut a.awake));
        let list = awake
            .as_deref()
            .filter(|l| self.packed_above * l.len() < self.g.x.len());
        // 1–2: drift and predicted velocity.
        let s2max = self.drift(list);
        // Every grain has moved at most `moved` since the last build; listed pairs are
        // complete while that is under half the skin. (A bound from the two largest
        // displacements would rebuild less often, but the active set's wake rule acts on
        // listed pairs: rebuilding later wakes grains later and changes the computation.)
        self.moved += s2max.sqrt();
        if self.moved > 0.5 * self.p.skin {
            self.rebuild();
        }
        // 3: forces.
        self.pair_forces();
        self.floor_forces();
        // 4: accelerations and velocities; forces cleared for the next step.
        self.kick(list);
        if let (Some(act), Some(list)) = (&mut self.active, awake) {
            act.awake = list;
        }
        self.t += self.p.dt;
        self.steps += 1;
    }

    /// Steps 1–2, the drift and the dashpots' predicted velocity, over every grain or over the
    /// `list` of awake grains; returns the largest squared displacement (m^2). Removed grains
    /// have zero velocity and acceleration and no gravity, so the loops need no branch for them.
    fn drift(&mut self, list: Option<&[u32]>) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.simd == Simd::Auto && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { self.drift_avx2(list) };
        }
        self.drift_body(list)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn drift_avx2(&mut self, list: Option<&[u32]>) -> f64 {
        self.drift_body(list)
    }

    #[inline(always)]
    fn drift_body(&mut self, list: Option<&[u32]>) -> f64 {
        let dt = self.p.dt;
        let half_dt2 = 0.5 * dt * dt;
        let l = self.p.box_l;
        let g = &mut self.g;
        let n = g.x.len();
        let (x, z) = (&mut g.x[..n], &mut g.z[..n]);
        let (vx, vz) = (&g.vx[..n], &g.vz[..n]);
        let (ax, az) = (&g.ax[..n], &g.az[..n]);
        let (apx, apz) = (&g.ax_prev[..n], &g.az_prev[..n]);
        let mo = &mut self.mo[..n];
        // The loop body, expanded in both loops below (a closure would not always be inlined).
        macro_rules! drift {
            ($i:expr) => {{
                let i: usize = $i;
                let sx = vx[i] * dt + ax[i] * half_dt2;
                let sz = vz[i] * dt + az[i] * half_dt2;
                let mut xi = x[i] + sx;
                xi = if xi >= l { xi - l } else { xi };
                xi = if xi < 0.0 { xi + l } else { xi };
                x[i] = xi;
                z[i] += sz;
                mo[i] = Motion([
                    vx[i] + (1.5 * ax[i] - 0.5 * apx[i]) * dt,
                    vz[i] + (1.5 * az[i] - 0.5 * apz[i]) * dt,
                    sx,
                    sz,
                ]);
            }};
        }
        match list {
            None => {
                for i in 0..n {
                    drift!(i);
                }
                max_square(mo)
            }
            Some(list) => {
                let mut m = 0.0;
                for &i in list {
                    let i = i as usize;
                    drift!(i);
                    let s2 = mo[i].shift2();
                    m = if s2 > m { s2 } else { m };
                }
                m
            }
        }
    }

    /// Step 4, the new accelerations and velocities, over every grain or over the `list` of
    /// awake grains; the force sums are cleared for the next step.
    fn kick(&mut self, list: Option<&[u32]>) {
        #[cfg(target_arch = "x86_64")]
        if self.simd == Simd::Auto && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { self.kick_avx2(list) };
            return;
        }
        self.kick_body(list)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn kick_avx2(&mut self, list: Option<&[u32]>) {
        self.kick_body(list)
    }

    #[inline(always)]
    fn kick_body(&mut self, list: Option<&[u32]>) {
        let dt = self.p.dt;
        let half_dt = 0.5 * dt;
        let g = &mut self.g;
        let n = g.x.len();
        let (vx, vz) = (&mut g.vx[..n], &mut g.vz[..n]);
        let (ax, az) = (&mut g.ax[..n], &mut g.az[..n]);
        let (apx, apz) = (&mut g.ax_prev[..n], &mut g.az_prev[..n]);
        let (fx, fz) = (&mut self.fx[..n], &mut self.fz[..n]);
        let (inv_m, grav) = (&self.inv_m[..n], &self.grav[..n]);
        macro_rules! kick {
            ($i:expr) => {{
                let i: usize = $i;
                let axi = fx[i] * inv_m[i];
                let azi = fz[i] * inv_m[i] - grav[i];
                vx[i] += (ax[i] + axi) * half_dt;
                vz[i] += (az[i] + azi) * half_dt;
                apx[i] = ax[i];
                apz[i] = az[i];
                ax[i] = axi;
                az[i] = azi;
                fx[i] = 0.0;
                fz[i] = 0.0;
            }};
        }
        match list {
            None => {
                // Over every grain the new accelerations go to the previous ones' arrays,
                // which then trade places with the current ones: two stores fewer per
                // grain, the same values.
                for i in 0..n {
                    let axi = fx[i] * inv_m[i];
                    let azi = fz[i] * inv_m[i] - grav[i];
                    vx[i] += (ax[i] + axi) * half_dt;
                    vz[i] += (az[i] + azi) * half_dt;
                    apx[i] = axi;
                    apz[i] = azi;
                    fx[i] = 0.0;
                    fz[i] = 0.0;
                }
                std::mem::swap(&mut g.ax, &mut g.ax_prev);
                std::mem::swap(&mut g.az, &mut g.az_prev);
            }
            Some(list) => {
                for &i in list {
                    kick!(i as usize);
                }
            }
        }
    }

    /// The grain–grain forces, compiled for AVX2 where the CPU has it (the same IEEE
    /// operations on wider registers: identical results, no fused multiply–add).
    fn pair_forces(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if self.simd == Simd::Auto && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { self.pair_forces_avx2() };
            return;
        }
        self.pair_forces_body::<false>();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn pair_forces_avx2(&mut self) {
        self.pair_forces_body::<true>();
    }

    /// With `AVX2` (only where the CPU has it) the motion differences of a chunk of pairs are
    /// loaded and transposed with AVX intrinsics: the same subtractions.
    #[inline(always)]
    fn pair_forces_body<const AVX2: bool>(&mut self) {
        let law = self.p.law;
        let dt = self.p.dt;
        let l = self.p.box_l;
        let hl = 0.5 * l;
        // A pair apart at the last evaluation can touch only if its grains came closer by
        // more than its gap at the list build: by at most 2 x `moved` (plus a margin far
        // above round-off).
        let reach = 2.0 * self.moved + 1e-6 * self.p.skin;
        let n = self.g.x.len();
        let (x, z) = (&self.g.x[..n], &self.g.z[..n]);
        let mo = &self.mo[..n];
        let (fx, fz) = (&mut self.fx[..n], &mut self.fz[..n]);
        let pl = &mut self.nl.pairs;
        let np = pl.a.len();
        let (pa, pb, rsum, gaps) = (&pl.a[..np], &pl.b[..np], &pl.rsum[..np], &pl.gap[..np]);
        let (hist, ovs) = (&mut pl.hist[..np], &mut pl.ov[..np]);
        let (fds, fts) = (&mut pl.fd[..np], &mut pl.ft[..np]);
        // Pass 1, branch-free and without touching the grains: the pairs in contact at the
        // last evaluation (`cont`) and those apart then that may touch now (`cand`). Which
        // pairs touch is data-dependent with no pattern a branch predictor could learn;
        // compacting them first leaves the later loops with predictable branches only.
        let sc = &mut self.scratch;
        sc.cont.resize(np, 0);
        sc.cand.resize(np, 0);
        sc.edge.resize(np, 0);
        sc.fxp.resize(np, 0.0);
        sc.fzp.resize(np, 0.0);
        let (mut nc, mut nq) = (0, 0);
        {
            // Local slices of length np: the counters never pass the position p in the loops,
            // so `c.min(p)` (= c) lets the compiler drop the bounds checks, and the Vec fields
            // are not reloaded.
            let (cont, cand) = (&mut sc.cont[..np], &mut sc.cand[..np]);
            if sc.lists_valid {
                // The pairs in contact as kept from the last step; the candidates from the
                // pairs apart then.
                nc = sc.n_cont;
                #[cfg(debug_assertions)]
                {
                    let listed: Vec<u32> = match &self.active {
                        Some(act) => act.pairs.clone(),
                        None => (0..np as u32).collect(),
                    };
                    let (touch, apart): (Vec<u32>, Vec<u32>) =
                        listed.iter().partition(|&&k| ovs[k as usize] >= 0.0);
                    assert_eq!(
                        (&sc.cont[..nc], &sc.apart[..]),
                        (&touch[..], &apart[..]),
                        "kept contact lists differ from a full sort"
                    );
                }
                for (p, &k) in sc.apart.iter().enumerate() {
                    cand[nq.min(p)] = k;
                    nq += (gaps[k as usize] < reach) as usize;
                }
            } else {
                // Every evaluated pair into those in contact and apart, and the candidates.
                sc.apart.resize(np, 0);
                let apart = &mut sc.apart[..np];
                let mut na = 0;
                // The loop body, expanded in both loops below.
                macro_rules! split {
                    ($p:expr, $k:expr) => {{
                        let (p, k): (usize, usize) = ($p, $k);
                        let was = ovs[k] >= 0.0;
                        let maybe = !was & (gaps[k] < reach);
                        cont[nc.min(p)] = k as u32;
                        nc += was as usize;
                        apart[na.min(p)] = k as u32;
                        na += !was as usize;
                        cand[nq.min(p)] = k as u32;
                        nq += maybe as usize;
                    }};
                }
                match &self.active {
                    // Only the pairs with an awake grain.
                    Some(act) => {
                        for (p, &k) in act.pairs.iter().enumerate() {
                            split!(p, k as usize);
                        }
                    }
                    None => {
                        for k in 0..np {
                            split!(k, k);
                        }
                    }
                }
                sc.apart.truncate(na);
                sc.n_cont = nc;
                sc.lists_valid = true;
            }
        }
        let mut sliding = 0;
        let mut dropped = 0.0;
        // Pass 2: the contacts of the last evaluation, LANES at a time (packed arithmetic),
        // then the rest. Those still closed get their force; those that opened keep their
        // history for the edge loop below (selects, not branches).
        let (fxp, fzp) = (&mut sc.fxp[..np], &mut sc.fzp[..np]);
        let edge = &mut sc.edge[..np];
        let mut nb = 0;
        let cont = &sc.cont[..nc];
        let mut chunks = cont.chunks_exact(LANES);
        for ks in &mut chunks {
            // Structure of arrays across the lanes, so the lane loop compiles to packed code.
            let mut a = [[0.0f64; LANES]; 8];
            let mut ij = [(0usize, 0usize); LANES];
            for (q, &k) in ks.iter().enumerate() {
                let k = k as usize;
                let (i, j) = (pa[k] as usize, pb[k] as usize);
                a[0][q] = min_image(x[j] - x[i], l, hl);
                a[1][q] = z[j] - z[i];
                a[2][q] = rsum[k];
                a[3][q] = hist[k];
                ij[q] = (i, j);
            }
            motion_differences::<AVX2>(mo, &ij, &mut a);
            let mut o = [[0.0f64; LANES]; 8];
            for q in 0..LANES {
                let c = established_contact(
                    &law,
                    &ContactInput {
                        dx: a[0][q],
                        dz: a[1][q],
                        s: a[2][q],
                        hist: a[3][q],
                        dvx: a[4][q],
                        dvz: a[5][q],
                        dsx: a[6][q],
                        dsz: a[7][q],
                    },
                );
                o[0][q] = c.hist;
                o[1][q] = c.fd;
                o[2][q] = c.ft;
                o[3][q] = c.ov;
                o[4][q] = c.fx;
                o[5][q] = c.fz;
                o[6][q] = if c.sliding { 1.0 } else { 0.0 };
                o[7][q] = if c.touch { 1.0 } else { 0.0 };
            }
            for (q, &k) in ks.iter().enumerate() {
                let k = k as usize;
                let touch = o[7][q] != 0.0;
                hist[k] = if touch { o[0][q] } else { hist[k] };
                fds[k] = if touch { o[1][q] } else { fds[k] };
                fts[k] = if touch { o[2][q] } else { fts[k] };
                ovs[k] = if touch { o[3][q] } else { ovs[k] };
                fxp[k] = o[4][q];
                fzp[k] = o[5][q];
                sliding += (touch & (o[6][q] != 0.0)) as usize;
                edge[nb.min(k)] = k as u32;
                nb += !touch as usize;
            }
        }
        for &k in chunks.remainder() {
            let k = k as usize;
            let (i, j) = (pa[k] as usize, pb[k] as usize);
            let [dvx, dvz, dsx, dsz] = mo[i].minus(&mo[j]);
            let o = established_contact(
                &law,
                &ContactInput {
                    dx: min_image(x[j] - x[i], l, hl),
                    dz: z[j] - z[i],
                    s: rsum[k],
                    hist: hist[k],
                    dvx,
                    dvz,
                    dsx,
                    dsz,
                },
            );
            if o.touch {
                hist[k] = o.hist;
                fds[k] = o.fd;
                fts[k] = o.ft;
                ovs[k] = o.ov;
                fxp[k] = o.fx;
                fzp[k] = o.fz;
                sliding += o.sliding as usize;
            } else {
                edge[nb] = k as u32;
                nb += 1;
            }
        }
        let ne = nc - nb;
        // The candidates: pairs apart at the last evaluation that touch now.
        let n_open = nb;
        for &k in &sc.cand[..nq] {
            let k = k as usize;
            let (i, j) = (pa[k] as usize, pb[k] as usize);
            let dx = min_image(x[j] - x[i], l, hl);
            let dz = z[j] - z[i];
            let s = rsum[k];
            edge[nb] = k as u32;
            nb += (dx * dx + dz * dz < s * s) as usize;
        }
        // Contacts closing or opening in this step.
        let mut onsets = 0;
        for &k in &edge[..nb] {
            let k = k as usize;
            let i = pa[k] as usize;
            let j = pb[k] as usize;
            let dx = min_image(x[j] - x[i], l, hl);
            let dz = z[j] - z[i];
            let r2 = dx * dx + dz * dz;
            let s = rsum[k];
            let r = r2.sqrt();
            let inv_r = 1.0 / r;
            let nx = dx * inv_r;
            let nz = dz * inv_r;
            let [dvx, dvz, dsx, dsz] = mo[i].minus(&mo[j]);
            let shift_t = dsz * nx - dsx * nz;
            if r2 >= s * s {
                // The contact opened during this step.
                let late = end_correction(ovs[k], s - r);
                let f = fds[k] * late;
                let ft = fts[k] * late;
                // The spring's elongation when the contact opened, a fraction
                // late + 1/2 into this step: its energy is what is dropped.
                let at_open = hist[k] + (late + 0.5) * shift_t;
                fxp[k] = f * nx - ft * nz;
                fzp[k] = f * nz + ft * nx;
                dropped += law.tangential_energy(at_open);
                hist[k] = 0.0;
                fds[k] = 0.0;
                fts[k] = 0.0;
                ovs[k] = -1.0;
                continue;
            }
            // A new contact.
            let rate_n = dvx * nx + dvz * nz;
            let rate_t = dvz * nx - dvx * nz;
            let delta = s - r;
            let onset = Some(onset_fraction(delta, rate_n, dt));
            let pf = law.pair(delta, rate_n, hist[k], rate_t, shift_t, onset);
            hist[k] = pf.delta_t;
            fds[k] = pf.f_damp;
            fts[k] = pf.f_t;
            ovs[k] = delta;
            fxp[k] = pf.f_n * nx - pf.f_t * nz;
            fzp[k] = pf.f_n * nz + pf.f_t * nx;
            onsets += 1;
            sliding += pf.sliding as usize;
        }
        // Pass 3: forces summed in the canonical pair order, over the pairs in contact now or
        // at the last evaluation: `cont` merged with the onsets. The pairs come sorted by
        // their first grain, so that grain's sum stays in registers over its run of pairs (no
        // other pair of the run has it as second grain, j > i): the same additions in the
        // same order.
        let onset_list = &edge[n_open..nb];
        let live: &[u32] = if onset_list.is_empty() {
            cont
        } else {
            let merged = &mut sc.live;
            merge_sorted(cont, onset_list, merged);
            merged
        };
        let mut cur = usize::MAX;
        let (mut sum_x, mut sum_z) = (0.0, 0.0);
        for &k in live {
            let k = k as usize;
            let (i, j) = (pa[k] as usize, pb[k] as usize);
            if i != cur {
                if cur != usize::MAX {
                    fx[cur] = sum_x;
                    fz[cur] = sum_z;
                }
                cur = i;
                sum_x = fx[i];
                sum_z = fz[i];
            }
            sum_x += fxp[k];
            sum_z += fzp[k];
            fx[j] -= fxp[k];
            fz[j] -= fzp[k];
        }
        if cur != usize::MAX {
            fx[cur] = sum_x;
            fz[cur] = sum_z;
        }
        // The lists of the next step: the pairs in contact now and apart now. Most steps open
        // or close no contact or a few: those move between the two sorted lists; after many,
        // the next step sorts every listed pair again.
        if nb > 0 {
            let opened = &edge[..n_open];
            if nb > MAX_LIST_EDITS {
                sc.lists_valid = false;
            } else {
                // `cont` keeps its length (the pairs evaluated); its first `nc` are the list.
                let mut nc = nc;
                let cont = &mut sc.cont;
                for k in opened {
                    if let Ok(p) = cont[..nc].binary_search(k) {
                        cont.copy_within(p + 1..nc, p);
                        nc -= 1;
                    }
                    if let Err(p) = sc.apart.binary_search(k) {
                        sc.apart.insert(p, *k);
                    }
                }
                for k in onset_list {
                    if let Ok(p) = sc.apart.binary_search(k) {
                        sc.apart.remove(p);
                    }
                    if let Err(p) = cont[..nc].binary_search(k) {
                        cont.copy_within(p..nc, p + 1);
                        cont[p] = *k;
                        nc += 1;
                    }
                }
                sc.n_cont = nc;
            }
        }
        let contacts = ne + onsets;
        self.dropped_tangential += dropped;
        self.counts.contacts = contacts;
        self.counts.sliding = sliding;
    }

    #[inline(never)]
    fn floor_forces(&mut self) {
        let law = self.p.law;
        let dt = self.p.dt;
        let l = self.p.box_l;
        let hl = 0.5 * l;
        let (x, z) = (&self.g.x, &self.g.z);
        let mo = &self.mo;
        let (fx, fz) = (&mut self.fx, &mut self.fz);
        let fl = &mut self.nl.floor;
        let floor_x = &self.floor.x;
        let mut support = 0.0;
        let mut count = 0;
        // The loop body, expanded in both loops below (a closure would not always be inlined).
        macro_rules! pair {
            ($k:expr) => {{
                let k: usize = $k;
                let i = fl.a[k] as usize;
                let dx = min_image(floor_x[fl.b[k] as usize] - x[i], l, hl);
                let dz = -z[i];
                let r2 = dx * dx + dz * dz;
                let s = fl.rsum[k];
                let s2 = s * s;
                let ov_prev = fl.ov[k];
                if r2 >= s2 {
                    if ov_prev >= 0.0 {
                        let r = r2.sqrt();
                        let f = fl.fd[k] * end_correction(ov_prev, s - r);
                        let inv_r = 1.0 / r;
                        fx[i] += f * dx * inv_r;
                        fz[i] += f * dz * inv_r;
                        support += f * dz * inv_r;
                        fl.fd[k] = 0.0;
                        fl.ov[k] = -1.0;
                    }
                    continue;
                }
                let r = r2.sqrt();
                let nx = dx / r;
                let nz = dz / r;
                let (vx, vz) = mo[i].velocity();
                let rate_n = vx * nx + vz * nz;
                let delta = s - r;
                let onset = (ov_prev < 0.0).then(|| onset_fraction(delta, rate_n, dt));
                let (f, f_damp) = law.floor(delta, rate_n, onset);
                fl.fd[k] = f_damp;
                fl.ov[k] = delta;
                fx[i] += f * nx;
                fz[i] += f * nz;
                support += f * nz;
                count += 1;
            }};
        }
        // With an active set, the floor pairs of awake grains (a frozen grain's are unchanged).
        match &self.active {
            Some(act) => {
                for &k in &act.floor_pairs {
                    pair!(k as usize);
                }
            }
            None => {
                for k in 0..fl.a.len() {
                    pair!(k);
                }
            }
        }
        self.floor_force = support;
        self.counts.floor_contacts = count;
    }

    /// Energy bookkeeping at the current positions and velocities.
    pub fn energy(&self) -> Energy {
        let g = &self.g;
        let law = self.p.law;
        let mut e = Energy {
            dropped_tangential: self.dropped_tangential,
            ..Energy::default()
        };
        for i in 0..g.len() {
            if self.removed[i] {
                continue;
            }
            e.kinetic += 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]);
            e.potential += g.m[i] * self.p.gravity * g.z[i];
        }
        let pl = &self.nl.pairs;
        for k in 0..pl.len() {
            let ov = self.pair_overlap(pl.a[k] as usize, pl.b[k] as usize, pl.rsum[k]);
            if ov >= 0.0 {
                e.normal_spring += law.normal_energy(ov);
                e.tangential_spring += law.tangential_energy(pl.hist[k]);
            }
        }
        let fl = &self.nl.floor;
        for k in 0..fl.len() {
            let ov = self.floor_overlap(fl.a[k] as usize, fl.b[k] as usize, fl.rsum[k]);
            if ov >= 0.0 {
                e.normal_spring += law.normal_energy(ov);
            }
        }
        e
    }

    /// Kinetic energy (J) and largest speed (m/s) of the grains still in the simulation.
    pub fn kinetic_and_max_speed(&self) -> (f64, f64) {
        let g = &self.g;
        let mut ke = 0.0;
        let mut v2max: f64 = 0.0;
        for i in 0..g.len() {
            if self.removed[i] {
                continue;
            }
            let v2 = g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i];
            ke += 0.5 * g.m[i] * v2;
            v2max = v2max.max(v2);
        }
        (ke, v2max.sqrt())
    }

    /// Number of contacts (grain–grain and floor) of every grain at the last evaluation. With an
    /// active set, the count of an awake grain is exact and that of a frozen grain covers only
    /// its contacts with awake grains (contacts between frozen grains are not evaluated).
    pub fn coordination(&self) -> Vec<u32> {
        let mut c = vec![0u32; self.g.len()];
        let (pl, fl) = (&self.nl.pairs, &self.nl.floor);
        // Branch-free: which pairs touch has no pattern a branch predictor could learn.
        let mut pair = |k: usize| {
            let touch = (pl.ov[k] >= 0.0) as u32;
            c[pl.a[k] as usize] += touch;
            c[pl.b[k] as usize] += touch;
        };
        match &self.active {
            Some(act) => act.pairs.iter().for_each(|&k| pair(k as usize)),
            None => (0..pl.len()).for_each(&mut pair),
        }
        let mut floor = |k: usize| c[fl.a[k] as usize] += (fl.ov[k] >= 0.0) as u32;
        match &self.active {
            Some(act) => act.floor_pairs.iter().for_each(|&k| floor(k as usize)),
            None => (0..fl.len()).for_each(&mut floor),
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::{max_square, motion_differences, Motion, LANES};

    /// A deterministic scramble of magnitudes over several decades, signs mixed.
    fn v(k: usize, s: u64) -> f64 {
        let h = (k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15 ^ s);
        let mant = (h >> 11) as f64 / (1u64 << 53) as f64;
        let sign = if h & 1 == 0 { 1.0 } else { -1.0 };
        sign * mant * 10f64.powi((h % 7) as i32 - 9)
    }

    #[test]
    fn max_square_is_the_plain_maximum_for_any_length() {
        for n in 0..40 {
            let a: Vec<f64> = (0..n).map(|k| v(k, 1)).collect();
            let b: Vec<f64> = (0..n).map(|k| v(k, 2)).collect();
            let plain = a
                .iter()
                .zip(&b)
                .map(|(x, y)| x * x + y * y)
                .fold(0.0, f64::max);
            let mo: Vec<Motion> = a
                .iter()
                .zip(&b)
                .map(|(&x, &y)| Motion([v(1, 3), -1.0, x, y]))
                .collect();
            assert_eq!(max_square(&mo).to_bits(), plain.to_bits(), "n = {n}");
        }
    }

    #[test]
    fn packed_motion_differences_are_the_plain_ones() {
        let mo: Vec<Motion> = (0..64)
            .map(|k| Motion([v(k, 4), v(k, 5), v(k, 6), v(k, 7)]))
            .collect();
        let bits = |a: &[[f64; LANES]; 8]| a.map(|row| row.map(f64::to_bits));
        for c in 0..40usize {
            let ij: [(usize, usize); LANES] =
                std::array::from_fn(|q| ((c * 7 + q * 13) % 64, (c * 11 + q * 5 + 1) % 64));
            let mut plain = [[0.0; LANES]; 8];
            for (q, &(i, j)) in ij.iter().enumerate() {
                for r in 0..4 {
                    plain[4 + r][q] = mo[i].0[r] - mo[j].0[r];
                }
            }
            let mut portable = [[0.0; LANES]; 8];
            motion_differences::<false>(&mo, &ij, &mut portable);
            assert_eq!(bits(&portable), bits(&plain));
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let mut packed = [[0.0; LANES]; 8];
                motion_differences::<true>(&mo, &ij, &mut packed);
                assert_eq!(bits(&packed), bits(&plain));
            }
        }
    }
}
