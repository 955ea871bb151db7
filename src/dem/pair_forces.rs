//! Step 3 for grain–grain contacts, the hot loop of the engine: every listed pair's contact force
//! (`contact.rs` holds the law), the per-contact history, and the force sums, in five passes.
//!
//! 1. [`PairScratch::classify`]: without touching the grains, the pairs in contact at the last
//!    evaluation and those apart then that may touch now (branch-free compaction: which pairs
//!    touch has no pattern a branch predictor could learn, so the later loops see predictable
//!    branches only).
//! 2. [`established`]: the contacts of the last evaluation, [`LANES`] at a time in packed
//!    arithmetic; those still closed get their force, those that opened are set aside.
//! 3. [`touching_candidates`] and [`closing_and_opening`]: the candidates that touch now, and
//!    every contact that closes or opens in this step (onset and end corrections).
//! 4. [`sum_forces`]: the per-pair forces summed into the grains in the canonical pair order, so
//!    that the result does not depend on how the pairs were visited.
//! 5. [`PairScratch::edit_lists`]: the lists of pairs in contact and apart carried to the next
//!    step, edited in place when few contacts changed.
//!
//! With an active set only the pairs with an awake grain are evaluated. With the rotation option
//! the loops are compiled a second time (`ROT = true`): the grains' spins enter the tangential
//! rate and displacement, and each pair's torques on its two grains (the tangential force's and
//! the rolling resistance's) are summed beside the forces. Without it the loops are those of the
//! published model, instruction for instruction.

use super::active::merge_sorted;
use super::contact::{end_correction, onset_fraction, ContactLaw};
use super::integrate::{Motion, Simulation, SpinMotion};
use super::neighbors::min_image;
use super::simd::{dispatch, Isa, Kernel, LaneDiffs, LaneSpins, LANES};

/// A step that opens or closes more contacts than this makes the next step sort the pairs into
/// those in contact and apart again (see [`PairScratch`]).
const MAX_LIST_EDITS: usize = 32;

/// Scratch of the force loop: compacted pair lists (indices into the pair list) and per-pair
/// forces.
#[derive(Clone, Debug, Default)]
pub(super) struct PairScratch {
    /// Pairs in contact at the last evaluation; its first `n_in_contact` are kept from step to
    /// step (see `lists_valid`).
    in_contact: Vec<u32>,
    /// Pairs apart at the last evaluation that may touch now.
    candidates: Vec<u32>,
    /// Pairs whose contact opened in this step, then those that closed.
    edges: Vec<u32>,
    /// Pairs in contact now or at the last evaluation, when some contact closed.
    live: Vec<u32>,
    /// Force of each pair on its first grain (N).
    fx: Vec<f64>,
    fz: Vec<f64>,
    /// With rotation: torque of each pair on its first and second grain (N m).
    ti: Vec<f64>,
    tj: Vec<f64>,
    /// Kept from step to step until the next list build (or, with an active set, until grains
    /// freeze or wake): the pairs evaluated (all, or those with an awake grain) that were in
    /// contact (`in_contact[..n_in_contact]`) and apart (`apart`) at the last evaluation, in
    /// pair order, so that a step scans the pairs apart for candidates instead of sorting every
    /// pair.
    pub(super) lists_valid: bool,
    n_in_contact: usize,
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
    /// Normal force on i along n (N), for the rolling resistance.
    f_n: f64,
    hist: f64,
    dashpot_force: f64,
    tangential_force: f64,
    overlap: f64,
    fx: f64,
    fz: f64,
    sliding: bool,
    /// Still in contact (|r_j - r_i| < contact distance); if not, the rest is meaningless.
    touch: bool,
}

/// With rotation, the spins' part of a contact's tangential rate and displacement, before the
/// branch lengths b = r - delta/2 are known: rate (r_i w*_i + r_j w*_j) - delta (w*_i + w*_j)/2
/// and displacement (r_i p_i + r_j p_j) - delta (p_i + p_j)/2, with the predicted spins w* and
/// the step's rotations p.
#[derive(Clone, Copy, Debug, Default)]
struct SpinTerms {
    rate: f64,
    rate_half: f64,
    shift: f64,
    shift_half: f64,
}

impl SpinTerms {
    /// The terms of pair (i, j).
    #[inline(always)]
    fn of(sv: &SpinView, i: usize, j: usize) -> SpinTerms {
        let ((wi, pi), (wj, pj)) = (sv.motion[i].spin(), sv.motion[j].spin());
        SpinTerms::from_spins(
            sv.motion[i].radius(),
            sv.motion[j].radius(),
            (wi, pi),
            (wj, pj),
        )
    }

    /// The terms of a pair whose grains have radii `ri`, `rj` (m), predicted spins `wi`, `wj`
    /// (rad/s) and rotations of the step `pi`, `pj` (rad).
    #[inline(always)]
    fn from_spins(ri: f64, rj: f64, (wi, pi): (f64, f64), (wj, pj): (f64, f64)) -> SpinTerms {
        SpinTerms {
            rate: ri * wi + rj * wj,
            rate_half: 0.5 * (wi + wj),
            shift: ri * pi + rj * pj,
            shift_half: 0.5 * (pi + pj),
        }
    }

    /// The tangential rate and displacement with the spins' part added, at overlap `delta`.
    #[inline(always)]
    fn add(&self, rate_t: f64, shift_t: f64, delta: f64) -> (f64, f64) {
        (
            rate_t + (self.rate - delta * self.rate_half),
            shift_t + (self.shift - delta * self.shift_half),
        )
    }
}

/// The force of a contact that was already closed at the last evaluation and still is; with
/// `ROT`, the spins' `spin` terms in its tangential motion.
#[inline(always)]
fn established_contact<const ROT: bool>(
    law: &ContactLaw,
    c: &ContactInput,
    spin: &SpinTerms,
) -> ContactOutput {
    let r2 = c.dx * c.dx + c.dz * c.dz;
    let r = r2.sqrt();
    let inv_r = 1.0 / r;
    let nx = c.dx * inv_r;
    let nz = c.dz * inv_r;
    let rate_n = c.dvx * nx + c.dvz * nz;
    let mut rate_t = c.dvz * nx - c.dvx * nz;
    let mut shift_t = c.dsz * nx - c.dsx * nz;
    let delta = c.s - r;
    if ROT {
        (rate_t, shift_t) = spin.add(rate_t, shift_t, delta);
    }
    let pf = law.pair(delta, rate_n, c.hist, rate_t, shift_t, None);
    ContactOutput {
        f_n: pf.f_n,
        hist: pf.delta_t,
        dashpot_force: pf.f_damp,
        tangential_force: pf.f_t,
        overlap: delta,
        fx: pf.f_n * nx - pf.f_t * nz,
        fz: pf.f_n * nz + pf.f_t * nx,
        sliding: pf.sliding,
        touch: r2 < c.s * c.s,
    }
}

/// A chunk's geometry, one row per quantity and one column per lane: the separation (j - i)
/// (m), the contact distance (m) and the stored tangential elongation (m).
#[derive(Clone, Copy, Debug, Default)]
struct ChunkGeometry {
    dx: [f64; LANES],
    dz: [f64; LANES],
    s: [f64; LANES],
    hist: [f64; LANES],
}

/// A chunk's results per lane (see [`ContactOutput`]); the flags as 0.0 / 1.0, so that every
/// row is packed arithmetic.
#[derive(Clone, Copy, Debug, Default)]
struct ChunkForces {
    f_n: [f64; LANES],
    hist: [f64; LANES],
    dashpot_force: [f64; LANES],
    tangential_force: [f64; LANES],
    overlap: [f64; LANES],
    fx: [f64; LANES],
    fz: [f64; LANES],
    sliding: [f64; LANES],
    touching: [f64; LANES],
    /// With rotation: the tangential force's torques on the first and second grain (N m).
    ti: [f64; LANES],
    tj: [f64; LANES],
}

/// With rotation, the grains' spins as the pair loops read them (empty slices without).
struct SpinView<'a> {
    /// Mass of each grain (kg).
    mass: &'a [f64],
    /// Each grain's predicted spin (rad/s), rotation of the step (rad) and radius (m).
    motion: &'a [SpinMotion],
}

impl SpinView<'_> {
    /// The torques of pair (i, j) on its grains (N m) and its new rolling-spring torque: the
    /// tangential force `f_t` (N) at the branch lengths b = r - `delta`/2, and the rolling
    /// resistance of the normal force `f_n` with the stored spring torque `m_old`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn torques(
        &self,
        law: &ContactLaw,
        i: usize,
        j: usize,
        delta: f64,
        f_n: f64,
        f_t: f64,
        m_old: f64,
        onset: Option<f64>,
    ) -> (f64, f64, f64) {
        let (ti, tj) =
            tangential_torques(self.motion[i].radius(), self.motion[j].radius(), delta, f_t);
        self.with_rolling(law, i, j, (ti, tj), f_n, m_old, onset)
    }

    /// The tangential force's torques `t` of pair (i, j) with the rolling resistance's added,
    /// and the new rolling-spring torque (zero without rolling friction).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn with_rolling(
        &self,
        law: &ContactLaw,
        i: usize,
        j: usize,
        (ti, tj): (f64, f64),
        f_n: f64,
        m_old: f64,
        onset: Option<f64>,
    ) -> (f64, f64, f64) {
        if law.rolling_friction == 0.0 {
            return (ti, tj, 0.0);
        }
        let ((wi, pi), (wj, pj)) = (self.motion[i].spin(), self.motion[j].spin());
        let coef = law.rolling_coefficients(
            self.motion[i].radius(),
            self.motion[j].radius(),
            self.mass[i],
            self.mass[j],
        );
        let (m, spring) = law.rolling(m_old, f_n, wi - wj, pi - pj, &coef, onset);
        (ti + m, tj - m, spring)
    }
}

/// The tangential force's torques on the two grains of radii `ri`, `rj` (m) of a contact at
/// overlap `delta` (m): b F_t with the branch lengths b = r - delta/2 (N m).
#[inline(always)]
fn tangential_torques(ri: f64, rj: f64, delta: f64, f_t: f64) -> (f64, f64) {
    ((ri - 0.5 * delta) * f_t, (rj - 0.5 * delta) * f_t)
}

/// The grains as the pair loops read them.
struct GrainView<'a> {
    x: &'a [f64],
    z: &'a [f64],
    /// Each grain's predicted velocity and step displacement.
    motion: &'a [Motion],
    /// With rotation, their spins.
    spin: SpinView<'a>,
    /// The horizontal period and its half (m).
    l: f64,
    hl: f64,
}

impl GrainView<'_> {
    /// The separation r_j - r_i (m), x by the minimum image.
    #[inline(always)]
    fn separation(&self, i: usize, j: usize) -> (f64, f64) {
        (
            min_image(self.x[j] - self.x[i], self.l, self.hl),
            self.z[j] - self.z[i],
        )
    }
}

/// The listed pairs as the pair loops use them: their grains, contact distance, and the
/// per-contact history the loops update (elongation, overlap, dashpot and tangential force).
struct PairView<'a> {
    first: &'a [u32],
    second: &'a [u32],
    rsum: &'a [f64],
    hist: &'a mut [f64],
    overlap: &'a mut [f64],
    dashpot_force: &'a mut [f64],
    tangential_force: &'a mut [f64],
    /// With rotation: the rolling-spring torque on the first grain (N m).
    roll: &'a mut [f64],
}

impl PairView<'_> {
    #[inline(always)]
    fn grains(&self, k: usize) -> (usize, usize) {
        (self.first[k] as usize, self.second[k] as usize)
    }
}

/// The per-pair forces on the pairs' first grains (N), and with rotation the torques on both
/// grains (N m; empty without).
struct PairForceSlots<'a> {
    fx: &'a mut [f64],
    fz: &'a mut [f64],
    ti: &'a mut [f64],
    tj: &'a mut [f64],
}

/// The grain–grain force loop as a [`Kernel`] (compiled for AVX2 where the CPU has it: the same
/// IEEE operations on wider registers, identical results).
struct PairForces<'a> {
    sim: &'a mut Simulation,
}

impl Kernel for PairForces<'_> {
    type Output = ();
    #[inline(always)]
    fn run<I: Isa>(self, isa: I) {
        if self.sim.spin.is_some() {
            self.sim.pair_forces_body::<I, true>(isa)
        } else {
            self.sim.pair_forces_body::<I, false>(isa)
        }
    }
}

impl Simulation {
    /// The grain–grain forces, added to the grains' force sums; counts and dropped tangential
    /// energy updated.
    pub(super) fn pair_forces(&mut self) {
        let ((), ran) = dispatch(self.simd, PairForces { sim: self });
        self.simd_runs.count(ran);
    }

    #[inline(always)]
    fn pair_forces_body<I: Isa, const ROT: bool>(&mut self, isa: I) {
        let law = self.params.law;
        let dt = self.params.dt;
        // A pair apart at the last evaluation can touch only if its grains came closer by
        // more than its gap at the list build: by at most 2 x `moved` (plus a margin far
        // above round-off).
        let reach = 2.0 * self.moved + 1e-6 * self.params.skin;
        let n = self.grains.x.len();
        let (spin, torque) = match &mut self.spin {
            Some(sp) if ROT => (
                SpinView {
                    mass: &self.grains.m[..n],
                    motion: &sp.motion[..n],
                },
                &mut sp.torque[..n],
            ),
            _ => (
                SpinView {
                    mass: &[],
                    motion: &[],
                },
                &mut [][..],
            ),
        };
        let grains = GrainView {
            x: &self.grains.x[..n],
            z: &self.grains.z[..n],
            motion: &self.motion[..n],
            spin,
            l: self.params.box_l,
            hl: 0.5 * self.params.box_l,
        };
        let (fx, fz) = (&mut self.fx[..n], &mut self.fz[..n]);
        let pl = &mut self.neighbors.pairs;
        let np = pl.first.len();
        let gaps = &pl.gap[..np];
        let mut pairs = PairView {
            first: &pl.first[..np],
            second: &pl.second[..np],
            rsum: &pl.rsum[..np],
            hist: &mut pl.hist[..np],
            overlap: &mut pl.overlap[..np],
            dashpot_force: &mut pl.dashpot_force[..np],
            tangential_force: &mut pl.tangential_force[..np],
            roll: &mut pl.roll[..np],
        };
        let sc = &mut self.scratch;
        sc.prepare::<ROT>(np);
        let evaluated = self.active.as_ref().map(|a| &a.pairs[..]);
        let (n_in_contact, n_candidates) = sc.classify(pairs.overlap, gaps, reach, evaluated);
        let (n_opened, n_edges, n_still_closed, onsets, sliding, dropped, dropped_rolling);
        {
            let PairScratch {
                in_contact,
                candidates,
                edges,
                live,
                fx: fxp,
                fz: fzp,
                ti,
                tj,
                ..
            } = &mut *sc;
            let nt = if ROT { np } else { 0 };
            let mut slots = PairForceSlots {
                fx: &mut fxp[..np],
                fz: &mut fzp[..np],
                ti: &mut ti[..nt],
                tj: &mut tj[..nt],
            };
            let edges = &mut edges[..np];
            let in_contact = &in_contact[..n_in_contact];
            let kept = established::<I, ROT>(
                isa, &law, &grains, &mut pairs, in_contact, &mut slots, edges,
            );
            n_opened = kept.opened;
            n_still_closed = n_in_contact - n_opened;
            n_edges = touching_candidates(
                &grains,
                &pairs,
                &candidates[..n_candidates],
                edges,
                n_opened,
            );
            let changed = closing_and_opening::<ROT>(
                &law,
                dt,
                &grains,
                &mut pairs,
                &edges[..n_edges],
                &mut slots,
            );
            (onsets, sliding, dropped, dropped_rolling) = (
                changed.onsets,
                kept.sliding + changed.sliding,
                changed.dropped,
                changed.dropped_rolling,
            );
            // The pairs in contact now or at the last evaluation: those of the last evaluation
            // merged with the onsets.
            let onset_list = &edges[n_opened..n_edges];
            let live: &[u32] = if onset_list.is_empty() {
                in_contact
            } else {
                merge_sorted(in_contact, onset_list, live);
                live
            };
            sum_forces::<ROT>(live, &pairs, &slots, fx, fz, torque);
        }
        sc.edit_lists(n_in_contact, n_opened, n_edges);
        self.dropped_tangential += dropped;
        if ROT {
            self.dropped_rolling += dropped_rolling;
        }
        self.counts.contacts = n_still_closed + onsets;
        self.counts.sliding = sliding;
    }
}

impl PairScratch {
    /// Room for `np` pairs in every per-pair array.
    #[inline(always)]
    fn prepare<const ROT: bool>(&mut self, np: usize) {
        self.in_contact.resize(np, 0);
        self.candidates.resize(np, 0);
        self.edges.resize(np, 0);
        self.fx.resize(np, 0.0);
        self.fz.resize(np, 0.0);
        if ROT {
            self.ti.resize(np, 0.0);
            self.tj.resize(np, 0.0);
        }
    }

    /// Pass 1, branch-free and without touching the grains: the pairs in contact at the last
    /// evaluation (`in_contact`) and those apart then whose gap at the list build is under
    /// `reach` (`candidates`), among the `evaluated` pairs (None: all). From the lists kept
    /// from the last step when they are valid, from every pair otherwise. Returns the two
    /// counts.
    #[inline(always)]
    fn classify(
        &mut self,
        overlaps: &[f64],
        gaps: &[f64],
        reach: f64,
        evaluated: Option<&[u32]>,
    ) -> (usize, usize) {
        let np = gaps.len();
        let (mut n_in_contact, mut n_candidates) = (0, 0);
        // Local slices of length np: the counters never pass the position p in the loops, so
        // `c.min(p)` (= c) lets the compiler drop the bounds checks, and the Vec fields are
        // not reloaded.
        let (in_contact, candidates) = (&mut self.in_contact[..np], &mut self.candidates[..np]);
        if self.lists_valid {
            // The pairs in contact as kept from the last step; the candidates from the pairs
            // apart then.
            n_in_contact = self.n_in_contact;
            #[cfg(debug_assertions)]
            {
                let listed: Vec<u32> = match evaluated {
                    Some(e) => e.to_vec(),
                    None => (0..np as u32).collect(),
                };
                let (touch, apart): (Vec<u32>, Vec<u32>) =
                    listed.iter().partition(|&&k| overlaps[k as usize] >= 0.0);
                assert_eq!(
                    (&in_contact[..n_in_contact], &self.apart[..]),
                    (&touch[..], &apart[..]),
                    "kept contact lists differ from a full sort"
                );
            }
            for (p, &k) in self.apart.iter().enumerate() {
                candidates[n_candidates.min(p)] = k;
                n_candidates += (gaps[k as usize] < reach) as usize;
            }
            return (n_in_contact, n_candidates);
        }
        // Every evaluated pair into those in contact and apart, and the candidates.
        let mut n_apart = 0;
        // The loop body, expanded in both loops below (`apart` sized to the pairs evaluated).
        macro_rules! split {
            ($apart:expr, $p:expr, $k:expr) => {{
                let (p, k): (usize, usize) = ($p, $k);
                let was = overlaps[k] >= 0.0;
                let maybe = !was & (gaps[k] < reach);
                in_contact[n_in_contact.min(p)] = k as u32;
                n_in_contact += was as usize;
                $apart[n_apart.min(p)] = k as u32;
                n_apart += !was as usize;
                candidates[n_candidates.min(p)] = k as u32;
                n_candidates += maybe as usize;
            }};
        }
        match evaluated {
            // Only the pairs with an awake grain.
            Some(evaluated) => {
                let ne = evaluated.len();
                self.apart.resize(ne, 0);
                let apart = &mut self.apart[..ne];
                for (p, &k) in evaluated.iter().enumerate() {
                    split!(apart, p, k as usize);
                }
            }
            None => {
                self.apart.resize(np, 0);
                let apart = &mut self.apart[..np];
                for k in 0..np {
                    split!(apart, k, k);
                }
            }
        }
        self.apart.truncate(n_apart);
        self.n_in_contact = n_in_contact;
        self.lists_valid = true;
        (n_in_contact, n_candidates)
    }

    /// Pass 5, the lists of the next step: the pairs in contact now and apart now. Most steps
    /// open or close no contact or a few (`edges[..n_opened]` opened, `edges[n_opened..n_edges]`
    /// closed): those move between the two sorted lists; after many, the next step sorts every
    /// listed pair again.
    #[inline(always)]
    fn edit_lists(&mut self, n_in_contact: usize, n_opened: usize, n_edges: usize) {
        if n_edges == 0 {
            return;
        }
        if n_edges > MAX_LIST_EDITS {
            self.lists_valid = false;
            return;
        }
        let (opened, closed) = self.edges[..n_edges].split_at(n_opened);
        // `in_contact` keeps its length (the pairs evaluated); its first `n` are the list.
        let mut n = n_in_contact;
        let (in_contact, apart) = (&mut self.in_contact, &mut self.apart);
        for k in opened {
            if let Ok(p) = in_contact[..n].binary_search(k) {
                in_contact.copy_within(p + 1..n, p);
                n -= 1;
            }
            if let Err(p) = apart.binary_search(k) {
                apart.insert(p, *k);
            }
        }
        for k in closed {
            if let Ok(p) = apart.binary_search(k) {
                apart.remove(p);
            }
            if let Err(p) = in_contact[..n].binary_search(k) {
                in_contact.copy_within(p..n, p + 1);
                in_contact[p] = *k;
                n += 1;
            }
        }
        self.n_in_contact = n;
    }
}

/// What pass 2 found: how many of the contacts of the last evaluation opened (their pair
/// indices at the front of `edges`), and how many of those still closed slide.
struct Established {
    opened: usize,
    sliding: usize,
}

/// Pass 2: the contacts of the last evaluation (`in_contact`), LANES at a time (packed
/// arithmetic), then the rest. Those still closed get their force and new history; those that
/// opened keep their history for [`closing_and_opening`] and are listed at the front of
/// `edges` (selects, not branches).
#[inline(always)]
fn established<I: Isa, const ROT: bool>(
    isa: I,
    law: &ContactLaw,
    g: &GrainView,
    pairs: &mut PairView,
    in_contact: &[u32],
    slots: &mut PairForceSlots,
    edges: &mut [u32],
) -> Established {
    let mut sliding = 0;
    let mut n_opened = 0;
    let mut chunks = in_contact.chunks_exact(LANES);
    for ks in &mut chunks {
        // Structure of arrays across the lanes, so the lane loop compiles to packed code.
        let mut geo = ChunkGeometry::default();
        let mut ij = [(0usize, 0usize); LANES];
        let mut spin = LaneSpins::default();
        for (q, &k) in ks.iter().enumerate() {
            let k = k as usize;
            let (i, j) = pairs.grains(k);
            (geo.dx[q], geo.dz[q]) = g.separation(i, j);
            geo.s[q] = pairs.rsum[k];
            geo.hist[q] = pairs.hist[k];
            ij[q] = (i, j);
        }
        let mut diffs = LaneDiffs::default();
        isa.motion_differences::<ROT>(g.motion, &ij, &mut diffs);
        if ROT {
            isa.spin_rows(g.spin.motion, &ij, &mut spin);
        }
        let mut out = ChunkForces::default();
        // One lane index across every row (the packed form), not an iterator over one row.
        #[allow(clippy::needless_range_loop)]
        for q in 0..LANES {
            let c = established_contact::<ROT>(
                law,
                &ContactInput {
                    dx: geo.dx[q],
                    dz: geo.dz[q],
                    s: geo.s[q],
                    hist: geo.hist[q],
                    dvx: diffs.dvx[q],
                    dvz: diffs.dvz[q],
                    dsx: diffs.dsx[q],
                    dsz: diffs.dsz[q],
                },
                &SpinTerms::from_spins(
                    spin.ri[q],
                    spin.rj[q],
                    (spin.wi[q], spin.pi[q]),
                    (spin.wj[q], spin.pj[q]),
                ),
            );
            if ROT {
                (out.ti[q], out.tj[q]) =
                    tangential_torques(spin.ri[q], spin.rj[q], c.overlap, c.tangential_force);
            }
            out.f_n[q] = c.f_n;
            out.hist[q] = c.hist;
            out.dashpot_force[q] = c.dashpot_force;
            out.tangential_force[q] = c.tangential_force;
            out.overlap[q] = c.overlap;
            out.fx[q] = c.fx;
            out.fz[q] = c.fz;
            out.sliding[q] = if c.sliding { 1.0 } else { 0.0 };
            out.touching[q] = if c.touch { 1.0 } else { 0.0 };
        }
        for (q, &k) in ks.iter().enumerate() {
            let k = k as usize;
            let touch = out.touching[q] != 0.0;
            pairs.hist[k] = if touch { out.hist[q] } else { pairs.hist[k] };
            pairs.dashpot_force[k] = if touch {
                out.dashpot_force[q]
            } else {
                pairs.dashpot_force[k]
            };
            pairs.tangential_force[k] = if touch {
                out.tangential_force[q]
            } else {
                pairs.tangential_force[k]
            };
            pairs.overlap[k] = if touch {
                out.overlap[q]
            } else {
                pairs.overlap[k]
            };
            slots.fx[k] = out.fx[q];
            slots.fz[k] = out.fz[q];
            if ROT && touch {
                let (i, j) = ij[q];
                let (ti, tj, roll) = g.spin.with_rolling(
                    law,
                    i,
                    j,
                    (out.ti[q], out.tj[q]),
                    out.f_n[q],
                    pairs.roll[k],
                    None,
                );
                (slots.ti[k], slots.tj[k], pairs.roll[k]) = (ti, tj, roll);
            }
            sliding += (touch & (out.sliding[q] != 0.0)) as usize;
            edges[n_opened.min(k)] = k as u32;
            n_opened += !touch as usize;
        }
    }
    for &k in chunks.remainder() {
        let k = k as usize;
        let (i, j) = pairs.grains(k);
        let [dvx, dvz, dsx, dsz] = g.motion[i].minus(&g.motion[j]);
        let (dx, dz) = g.separation(i, j);
        let spin = if ROT {
            SpinTerms::of(&g.spin, i, j)
        } else {
            SpinTerms::default()
        };
        let c = established_contact::<ROT>(
            law,
            &ContactInput {
                dx,
                dz,
                s: pairs.rsum[k],
                hist: pairs.hist[k],
                dvx,
                dvz,
                dsx,
                dsz,
            },
            &spin,
        );
        if c.touch {
            pairs.hist[k] = c.hist;
            pairs.dashpot_force[k] = c.dashpot_force;
            pairs.tangential_force[k] = c.tangential_force;
            pairs.overlap[k] = c.overlap;
            slots.fx[k] = c.fx;
            slots.fz[k] = c.fz;
            if ROT {
                let (ti, tj, roll) = g.spin.torques(
                    law,
                    i,
                    j,
                    c.overlap,
                    c.f_n,
                    c.tangential_force,
                    pairs.roll[k],
                    None,
                );
                (slots.ti[k], slots.tj[k], pairs.roll[k]) = (ti, tj, roll);
            }
            sliding += c.sliding as usize;
        } else {
            edges[n_opened] = k as u32;
            n_opened += 1;
        }
    }
    Established {
        opened: n_opened,
        sliding,
    }
}

/// Pass 3a: the `candidates` (pairs apart at the last evaluation) that touch now, appended to
/// `edges` after its first `n_edges`; returns the new count.
#[inline(always)]
fn touching_candidates(
    g: &GrainView,
    pairs: &PairView,
    candidates: &[u32],
    edges: &mut [u32],
    mut n_edges: usize,
) -> usize {
    for &k in candidates {
        let k = k as usize;
        let (i, j) = pairs.grains(k);
        let (dx, dz) = g.separation(i, j);
        let s = pairs.rsum[k];
        edges[n_edges] = k as u32;
        n_edges += (dx * dx + dz * dz < s * s) as usize;
    }
    n_edges
}

/// What pass 3b found: contacts that closed, of them those sliding, and the tangential spring
/// energy dropped by those that opened (J).
struct Changed {
    onsets: usize,
    sliding: usize,
    dropped: f64,
    /// With rotation: the rolling-spring energy dropped by those that opened (J).
    dropped_rolling: f64,
}

/// Pass 3b: the contacts that close or open in this step (`edges`). An opening one exerts its
/// dashpot force for the part of the step it was still closed (the end correction) and drops
/// its tangential spring; a closing one starts with the onset correction.
#[inline(always)]
fn closing_and_opening<const ROT: bool>(
    law: &ContactLaw,
    dt: f64,
    g: &GrainView,
    pairs: &mut PairView,
    edges: &[u32],
    slots: &mut PairForceSlots,
) -> Changed {
    let (mut onsets, mut sliding, mut dropped, mut dropped_rolling) = (0, 0, 0.0, 0.0);
    for &k in edges {
        let k = k as usize;
        let (i, j) = pairs.grains(k);
        let (dx, dz) = g.separation(i, j);
        let r2 = dx * dx + dz * dz;
        let s = pairs.rsum[k];
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let nx = dx * inv_r;
        let nz = dz * inv_r;
        let [dvx, dvz, dsx, dsz] = g.motion[i].minus(&g.motion[j]);
        let mut shift_t = dsz * nx - dsx * nz;
        let mut rate_t = dvz * nx - dvx * nz;
        let delta = s - r;
        if ROT {
            (rate_t, shift_t) = SpinTerms::of(&g.spin, i, j).add(rate_t, shift_t, delta);
        }
        if r2 >= s * s {
            // The contact opened during this step.
            let late = end_correction(pairs.overlap[k], delta);
            let f = pairs.dashpot_force[k] * late;
            let ft = pairs.tangential_force[k] * late;
            // The spring's elongation when the contact opened, a fraction late + 1/2 into
            // this step: its energy is what is dropped.
            let at_open = pairs.hist[k] + (late + 0.5) * shift_t;
            slots.fx[k] = f * nx - ft * nz;
            slots.fz[k] = f * nz + ft * nx;
            dropped += law.tangential_energy(at_open);
            if ROT {
                // The tangential force's torques over the same part of the step; the rolling
                // spring is dropped as the contact opens (its energy tallied).
                let (ri, rj) = (g.spin.motion[i].radius(), g.spin.motion[j].radius());
                (slots.ti[k], slots.tj[k]) = tangential_torques(ri, rj, delta, ft);
                if law.rolling_friction > 0.0 {
                    let coef = law.rolling_coefficients(ri, rj, g.spin.mass[i], g.spin.mass[j]);
                    dropped_rolling += law.rolling_energy(pairs.roll[k], coef.k_r);
                }
                pairs.roll[k] = 0.0;
            }
            pairs.hist[k] = 0.0;
            pairs.dashpot_force[k] = 0.0;
            pairs.tangential_force[k] = 0.0;
            pairs.overlap[k] = -1.0;
            continue;
        }
        // A new contact.
        let rate_n = dvx * nx + dvz * nz;
        let onset = Some(onset_fraction(delta, rate_n, dt));
        let pf = law.pair(delta, rate_n, pairs.hist[k], rate_t, shift_t, onset);
        pairs.hist[k] = pf.delta_t;
        pairs.dashpot_force[k] = pf.f_damp;
        pairs.tangential_force[k] = pf.f_t;
        pairs.overlap[k] = delta;
        slots.fx[k] = pf.f_n * nx - pf.f_t * nz;
        slots.fz[k] = pf.f_n * nz + pf.f_t * nx;
        if ROT {
            let (ti, tj, roll) =
                g.spin
                    .torques(law, i, j, delta, pf.f_n, pf.f_t, pairs.roll[k], onset);
            (slots.ti[k], slots.tj[k], pairs.roll[k]) = (ti, tj, roll);
        }
        onsets += 1;
        sliding += pf.sliding as usize;
    }
    Changed {
        onsets,
        sliding,
        dropped,
        dropped_rolling,
    }
}

/// Pass 4: the per-pair forces summed into the grains' force sums `fx`, `fz` over the `live`
/// pairs, in the canonical pair order. The pairs come sorted by their first grain, so that
/// grain's sum stays in registers over its run of pairs (no other pair of the run has it as
/// second grain, j > i): the same additions in the same order. With `ROT` the pairs' torques
/// go into `torque` in the same pass, the first grain's in a register as its forces.
#[inline(always)]
fn sum_forces<const ROT: bool>(
    live: &[u32],
    pairs: &PairView,
    slots: &PairForceSlots,
    fx: &mut [f64],
    fz: &mut [f64],
    torque: &mut [f64],
) {
    let mut cur = usize::MAX;
    let (mut sum_x, mut sum_z, mut sum_t) = (0.0, 0.0, 0.0);
    for &k in live {
        let k = k as usize;
        let (i, j) = pairs.grains(k);
        if i != cur {
            if cur != usize::MAX {
                fx[cur] = sum_x;
                fz[cur] = sum_z;
                if ROT {
                    torque[cur] = sum_t;
                }
            }
            cur = i;
            sum_x = fx[i];
            sum_z = fz[i];
            if ROT {
                sum_t = torque[i];
            }
        }
        sum_x += slots.fx[k];
        sum_z += slots.fz[k];
        fx[j] -= slots.fx[k];
        fz[j] -= slots.fz[k];
        if ROT {
            sum_t += slots.ti[k];
            torque[j] += slots.tj[k];
        }
    }
    if cur != usize::MAX {
        fx[cur] = sum_x;
        fz[cur] = sum_z;
        if ROT {
            torque[cur] = sum_t;
        }
    }
}
