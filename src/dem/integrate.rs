//! The time step: velocity Verlet with a predicted full-step velocity for the dashpots, periodic
//! wrapping in x and gravity; the [`Simulation`] that holds the state and the working arrays, its
//! drift and kick loops, the neighbour-list rebuilds, and the operations a run needs between steps
//! (removing a grain, skipping a free flight, reading the state back).
//!
//! One step from t to t + dt:
//! 1. r(t+dt) = r + v dt + a dt^2 / 2;
//! 2. the dashpots see the predicted velocity v* = v + (3 a - a_prev) dt / 2, a second-order
//!    (Adams–Bashforth) estimate of v(t+dt). The half-step velocity v + a dt/2 lags by half a
//!    step, and even the first-order v + a dt leaves a 2 % error in the restitution of the
//!    strongly damped 160 um contacts at dt = t_c,min / 20; this one keeps every case of the
//!    collision tests within 0.7 %;
//! 3. a(t+dt) from the contact forces at r(t+dt), v* (`pair_forces.rs`, `floor_forces.rs`);
//! 4. v(t+dt) = v + (a + a(t+dt)) dt / 2.
//!
//! With the optional active set (`active.rs`) a step first applies its freeze and wake rules,
//! then runs the same loops over the awake grains and the pairs with an awake grain only (the
//! drift and kick over all grains while many are awake: on a frozen grain they change nothing).
//! The loops are compiled for AVX2 where the CPU has it (`simd.rs`); the energy and contact
//! diagnostics are in `diagnostics.rs`.

use super::active::{ActiveSet, SLEEP_EVERY};
use super::contact::ContactLaw;
use super::grains::{BedState, Floor, Grains};
use super::neighbors::NeighborList;
use super::pair_forces::PairScratch;
use super::simd::{dispatch, Isa, Kernel, Simd, SimdRuns};

/// Parameters of a run (SI units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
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

/// What the force loops need of a grain's motion in the current step, grain-major so that a
/// pair's differences take one load per grain: the dashpots' predicted velocity (vx*, vz*)
/// (m/s) and the displacement (sx, sz) of the step (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(super) struct Motion([f64; 4]);

impl Motion {
    /// (vx*, vz*, sx, sz).
    #[cfg(test)]
    pub(super) fn new(v_sx_sz: [f64; 4]) -> Motion {
        Motion(v_sx_sz)
    }

    /// The four values (vx*, vz*, sx, sz), 32-byte aligned.
    #[inline(always)]
    pub(super) fn lanes(&self) -> &[f64; 4] {
        &self.0
    }

    /// The four differences self - other: (dvx*, dvz*, dsx, dsz).
    #[inline(always)]
    pub(super) fn minus(&self, other: &Motion) -> [f64; 4] {
        let (a, b) = (&self.0, &other.0);
        [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
    }

    /// The dashpots' predicted velocity (vx*, vz*) (m/s).
    #[inline(always)]
    pub(super) fn velocity(&self) -> (f64, f64) {
        (self.0[0], self.0[1])
    }

    /// The squared displacement sx^2 + sz^2 (m^2).
    #[inline(always)]
    fn shift2(&self) -> f64 {
        self.0[2] * self.0[2] + self.0[3] * self.0[3]
    }
}

/// With rotation, what the force loops need of a grain's spin in the current step, one
/// 32-byte record per grain loaded at once (as [`Motion`]): the predicted spin w* (rad/s), the
/// rotation of the step (rad), the radius d/2 (m) and a zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(super) struct SpinMotion(pub(super) [f64; 4]);

impl SpinMotion {
    /// A grain of radius `r` (m) at rest.
    pub(super) fn at_rest(r: f64) -> SpinMotion {
        SpinMotion([0.0, 0.0, r, 0.0])
    }

    /// The four values (w*, rotation, radius, 0), 32-byte aligned.
    #[inline(always)]
    pub(super) fn lanes(&self) -> &[f64; 4] {
        &self.0
    }

    /// (w*, rotation of the step).
    #[inline(always)]
    pub(super) fn spin(&self) -> (f64, f64) {
        (self.0[0], self.0[1])
    }

    /// The radius d/2 (m).
    #[inline(always)]
    pub(super) fn radius(&self) -> f64 {
        self.0[2]
    }

    /// No spin and no rotation in this step (the radius kept).
    #[inline(always)]
    pub(super) fn stop(&mut self) {
        (self.0[0], self.0[1]) = (0.0, 0.0);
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

/// The rotational working arrays of a simulation with the rotation option (see
/// [`ContactLaw::rotation`]); the state itself (spin and angular accelerations) is in
/// [`Grains`].
#[derive(Clone, Debug, Default)]
pub(super) struct Spin {
    /// Inverse moment of inertia of each grain (1/(kg m^2)); 0 for a removed or frozen grain.
    pub(super) inv_i: Vec<f64>,
    /// Each grain's predicted spin w* = w + (3 aw - aw_prev) dt / 2 (rad/s), rotation of the
    /// step w dt + aw dt^2 / 2 (rad) and radius, the counterparts of [`Motion`].
    pub(super) motion: Vec<SpinMotion>,
    /// Torque sum on each grain in the current step (N m), cleared after the kick.
    pub(super) torque: Vec<f64>,
}

/// With an active set, the drift and kick loops run over the list of awake grains while fewer
/// than 1 / PACKED_ABOVE of the grains are awake, and over all grains (packed) otherwise (the
/// default of [`Simulation::set_packed_above`]).
pub const PACKED_ABOVE: usize = 3;

/// Counters of the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepCounts {
    pub contacts: usize,
    pub floor_contacts: usize,
    pub sliding: usize,
}

/// A running simulation: the state plus the working arrays of the step.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The contact law, gravity, period, time step and Verlet skin of the run (SI units).
    pub params: SimParams,
    /// The moving grains: positions (m), velocities (m/s), accelerations now and one step
    /// earlier (m/s^2), diameters (m) and masses (kg), one entry per grain.
    pub grains: Grains,
    /// The fixed floor row (centres at z = 0, m).
    pub floor: Floor,
    /// Physical time (s) and steps taken.
    pub t: f64,
    pub steps: u64,
    /// Grains taken out of the simulation (not integrated, never in contact).
    pub removed: Vec<bool>,
    /// The Verlet lists of grain pairs and (grain, floor grain) pairs within contact distance
    /// plus the skin, each pair carrying its contact history (see [`NeighborList`]).
    pub(super) neighbors: NeighborList,
    /// Inverse mass of each grain (1/kg); 0 for a removed or frozen grain.
    pub(super) inv_m: Vec<f64>,
    /// Gravity of each grain (m/s^2): g, or 0 for a removed grain.
    pub(super) grav: Vec<f64>,
    /// Upper bound of any grain's displacement since the last neighbour-list build (m).
    pub(super) moved: f64,
    /// Each grain's dashpot-predicted velocity (m/s) and displacement (m) in the current step,
    /// grain-major (see [`Motion`]).
    pub(super) motion: Vec<Motion>,
    /// Scratch of the force loop.
    pub(super) scratch: PairScratch,
    /// Force sum on each grain in the current step (N), cleared after the kick.
    pub(super) fx: Vec<f64>,
    pub(super) fz: Vec<f64>,
    /// Vertical force of the floor on the grains at the last step (N).
    pub floor_force: f64,
    /// Tangential spring energy dropped when contacts opened, summed since the start (J).
    pub dropped_tangential: f64,
    pub counts: StepCounts,
    /// The optional active set (None: every grain integrated every step, the exact computation).
    pub(super) active: Option<ActiveSet>,
    /// With an active set: the packed drift and kick loops run while more than 1/this of the
    /// grains are awake (see `step`).
    pub(super) packed_above: usize,
    /// The compiled form of the step's loops.
    pub(super) simd: Simd,
    /// The forms the step's loops ran in, counted.
    pub(super) simd_runs: SimdRuns,
    /// The rotational working arrays, with the rotation option only.
    pub(super) spin: Option<Spin>,
    /// Rolling-spring energy dropped when contacts opened, summed since the start (J).
    pub dropped_rolling: f64,
}

impl Simulation {
    /// Start from a bed state. Its contact history is loaded into the neighbour lists; a
    /// contact of the history between grains that do not touch is an error (the state is
    /// inconsistent).
    pub fn new(params: SimParams, state: BedState) -> Result<Simulation, String> {
        let n = state.grains.len();
        let mut sim = Simulation {
            params,
            inv_m: state.grains.m.iter().map(|m| 1.0 / m).collect(),
            grav: vec![params.gravity; n],
            moved: 0.0,
            grains: state.grains,
            floor: state.floor,
            t: state.t,
            steps: state.steps,
            removed: vec![false; n],
            neighbors: NeighborList::new(params.skin),
            motion: vec![Motion::default(); n],
            scratch: PairScratch::default(),
            fx: vec![0.0; n],
            fz: vec![0.0; n],
            floor_force: 0.0,
            dropped_tangential: 0.0,
            counts: StepCounts::default(),
            active: None,
            packed_above: PACKED_ABOVE,
            simd: Simd::Auto,
            simd_runs: SimdRuns::default(),
            spin: None,
            dropped_rolling: 0.0,
        };
        if params.law.rotation {
            let g = &sim.grains;
            sim.spin = Some(Spin {
                inv_i: (0..n).map(|i| 1.0 / g.inertia(i)).collect(),
                motion: g.d.iter().map(|d| SpinMotion::at_rest(0.5 * d)).collect(),
                torque: vec![0.0; n],
            });
        } else if let Some(i) = (0..n).find(|&i| {
            sim.grains.w[i] != 0.0 || sim.grains.aw[i] != 0.0 || sim.grains.aw_prev[i] != 0.0
        }) {
            return Err(format!(
                "grain {i} spins (w = {} rad/s) but the contact law has no rotation; relax the \
                 bed with rotation = false",
                sim.grains.w[i]
            ));
        }
        sim.rebuild();
        // The overlaps of the last evaluation are those at the current positions.
        for k in 0..sim.neighbors.pairs.len() {
            let (i, j) = (
                sim.neighbors.pairs.first[k] as usize,
                sim.neighbors.pairs.second[k] as usize,
            );
            sim.neighbors.pairs.overlap[k] = sim.pair_overlap(i, j, sim.neighbors.pairs.rsum[k]);
        }
        for k in 0..sim.neighbors.floor.len() {
            let (i, f) = (
                sim.neighbors.floor.first[k] as usize,
                sim.neighbors.floor.second[k] as usize,
            );
            sim.neighbors.floor.overlap[k] = sim.floor_overlap(i, f, sim.neighbors.floor.rsum[k]);
        }
        for c in &state.contacts {
            match sim.neighbors.pairs.find(c.i, c.j) {
                Some(k) if sim.neighbors.pairs.overlap[k] >= 0.0 => {
                    sim.neighbors.pairs.hist[k] = c.delta_t;
                    sim.neighbors.pairs.dashpot_force[k] = c.f_damp;
                    sim.neighbors.pairs.tangential_force[k] = c.f_t;
                    sim.neighbors.pairs.roll[k] = c.m_roll;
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
            match sim.neighbors.floor.find(c.i, c.k) {
                Some(k) if sim.neighbors.floor.overlap[k] >= 0.0 => sim.neighbors.floor.dashpot_force[k] = c.f_damp,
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

    /// Build the neighbour lists anew (the contact history carried over).
    pub(super) fn rebuild(&mut self) {
        self.moved = 0.0;
        self.scratch.lists_valid = false;
        // With an active set, grains frozen since the last build keep their pairs.
        self.neighbors.build(
            &self.grains.x,
            &self.grains.z,
            &self.grains.d,
            &self.removed,
            self.active.as_ref().map(|a| &a.moved_since_build[..]),
            &self.floor.x,
            self.floor.d,
            self.params.box_l,
        );
        if let Some(act) = &mut self.active {
            act.refresh_pairs(&self.neighbors.pairs, &self.neighbors.floor);
            act.list_built();
        }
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

    /// How many of the step's loop runs so far were in each compiled form (the AVX2 one only
    /// under `Simd::Auto` on a CPU with AVX2): which form was really exercised.
    pub fn simd_runs(&self) -> SimdRuns {
        self.simd_runs
    }

    /// The current state, with the history of every contact, sorted.
    pub fn state(&self) -> BedState {
        BedState {
            grains: self.grains.clone(),
            floor: self.floor.clone(),
            contacts: self.contacts(),
            floor_contacts: self.floor_contacts(),
            t: self.t,
            steps: self.steps,
        }
    }

    /// Number of listed grain–grain and floor pairs.
    pub fn listed_pairs(&self) -> (usize, usize) {
        (self.neighbors.pairs.len(), self.neighbors.floor.len())
    }

    /// Number of neighbour-list builds so far.
    pub fn list_builds(&self) -> u64 {
        self.neighbors.builds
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
        self.stop_grain(i);
        // Rebuild at once so that no pair slot refers to it.
        self.rebuild();
    }

    /// Hold grain `i` fixed where it is: it keeps its position, takes part in its contacts
    /// with the full law (friction and, with rotation, torques included) and is never moved
    /// (inverse mass, inverse moment of inertia and gravity zero, velocity and spin zero), as
    /// an immovable grain of infinite mass would. Not for use with an active set, whose wake
    /// rule would release it.
    pub fn hold(&mut self, i: usize) {
        self.stop_grain(i);
    }

    /// Grain `i` at rest and not integrated: inverse mass, inverse moment of inertia and
    /// gravity zero, velocity, spin, accelerations and the step's motion zero. What a removed,
    /// held or frozen grain is (waking undoes it, `active.rs`).
    pub(super) fn stop_grain(&mut self, i: usize) {
        self.inv_m[i] = 0.0;
        self.grav[i] = 0.0;
        let g = &mut self.grains;
        (
            g.vx[i],
            g.vz[i],
            g.ax[i],
            g.az[i],
            g.ax_prev[i],
            g.az_prev[i],
        ) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        (g.w[i], g.aw[i], g.aw_prev[i]) = (0.0, 0.0, 0.0);
        self.motion[i] = Motion::default();
        if let Some(sp) = &mut self.spin {
            sp.inv_i[i] = 0.0;
            sp.motion[i].stop();
        }
    }

    /// Advance the grains `flying`, which touch nothing, along their free-flight parabolas by
    /// `n` steps' worth of time (exactly, not stepwise), leaving every other grain as it is; the
    /// step count is not advanced (those steps were not integrated). The caller guarantees that
    /// nothing would have touched them meanwhile.
    pub fn skip_free_flight(&mut self, flying: &[usize], n: u64) {
        let tau = n as f64 * self.params.dt;
        let g = self.params.gravity;
        for &i in flying {
            let (x, z) = self.flight_position(i, tau);
            let gr = &mut self.grains;
            (gr.x[i], gr.z[i]) = (x, z);
            gr.vz[i] -= g * tau;
            gr.ax[i] = 0.0;
            gr.az[i] = -g;
            gr.ax_prev[i] = 0.0;
            gr.az_prev[i] = -g;
            // A free grain keeps its spin: no torque acts on it.
            gr.aw[i] = 0.0;
            gr.aw_prev[i] = 0.0;
        }
        self.t += tau;
        self.rebuild();
    }

    /// Where `tau` seconds of free flight take grain `i` from where it is now: its parabola, x
    /// wrapped into the period (the skip's formula, also for frames inside a skip).
    pub fn flight_position(&self, i: usize, tau: f64) -> (f64, f64) {
        let g = &self.grains;
        (
            (g.x[i] + g.vx[i] * tau).rem_euclid(self.params.box_l),
            g.z[i] + (g.vz[i] * tau - 0.5 * self.params.gravity * tau * tau),
        )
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
            .filter(|l| self.packed_above * l.len() < self.grains.x.len());
        // 1–2: drift and predicted velocity.
        let s2max = self.drift(list);
        // Every grain has moved at most `moved` since the last build; listed pairs are
        // complete while that is under half the skin. (A bound from the two largest
        // displacements would rebuild less often, but the active set's wake rule acts on
        // listed pairs: rebuilding later wakes grains later and changes the computation.)
        self.moved += s2max.sqrt();
        if self.moved > 0.5 * self.params.skin {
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
        self.t += self.params.dt;
        self.steps += 1;
    }

    /// Steps 1–2, the drift and the dashpots' predicted velocity, over every grain or over the
    /// `list` of awake grains; returns the largest squared displacement (m^2). Removed grains
    /// have zero velocity and acceleration and no gravity, so the loops need no branch for them.
    fn drift(&mut self, list: Option<&[u32]>) -> f64 {
        let (m, ran) = dispatch(self.simd, Drift { sim: self, list });
        self.simd_runs.count(ran);
        m
    }

    #[inline(always)]
    fn drift_body(&mut self, list: Option<&[u32]>) -> f64 {
        let dt = self.params.dt;
        let half_dt2 = 0.5 * dt * dt;
        let l = self.params.box_l;
        let g = &mut self.grains;
        let n = g.x.len();
        let (x, z) = (&mut g.x[..n], &mut g.z[..n]);
        let (vx, vz) = (&g.vx[..n], &g.vz[..n]);
        let (ax, az) = (&g.ax[..n], &g.az[..n]);
        let (apx, apz) = (&g.ax_prev[..n], &g.az_prev[..n]);
        let mo = &mut self.motion[..n];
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
        let ((), ran) = dispatch(self.simd, Kick { sim: self, list });
        self.simd_runs.count(ran);
    }

    #[inline(always)]
    fn kick_body(&mut self, list: Option<&[u32]>) {
        let dt = self.params.dt;
        let half_dt = 0.5 * dt;
        let g = &mut self.grains;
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
}

impl Simulation {
    /// Steps 1–2 for the spins (rotation option): each grain's predicted spin and rotation of
    /// the step, by the same scheme as the translation (no orientation is tracked: nothing
    /// depends on it). In the drift's kernel, after the translation's.
    #[inline(always)]
    fn drift_spin(&mut self, list: Option<&[u32]>) {
        let dt = self.params.dt;
        let half_dt2 = 0.5 * dt * dt;
        let Some(sp) = &mut self.spin else { return };
        let g = &self.grains;
        let n = g.w.len();
        let (w, aw, awp) = (&g.w[..n], &g.aw[..n], &g.aw_prev[..n]);
        let mo = &mut sp.motion[..n];
        macro_rules! drift {
            ($i:expr) => {{
                let i: usize = $i;
                // The radius stays in the record.
                let r = &mut mo[i].0;
                r[0] = w[i] + (1.5 * aw[i] - 0.5 * awp[i]) * dt;
                r[1] = w[i] * dt + aw[i] * half_dt2;
            }};
        }
        match list {
            None => {
                for i in 0..n {
                    drift!(i);
                }
            }
            Some(list) => {
                for &i in list {
                    drift!(i as usize);
                }
            }
        }
    }

    /// Step 4 for the spins: the new angular accelerations and spins; torques cleared. In the
    /// kick's kernel, after the translation's.
    #[inline(always)]
    fn kick_spin(&mut self, list: Option<&[u32]>) {
        let half_dt = 0.5 * self.params.dt;
        let Some(sp) = &mut self.spin else { return };
        let g = &mut self.grains;
        let n = g.w.len();
        let (w, aw, awp) = (&mut g.w[..n], &mut g.aw[..n], &mut g.aw_prev[..n]);
        let (torque, inv_i) = (&mut sp.torque[..n], &sp.inv_i[..n]);
        macro_rules! kick {
            ($i:expr) => {{
                let i: usize = $i;
                let awi = torque[i] * inv_i[i];
                w[i] += (aw[i] + awi) * half_dt;
                awp[i] = aw[i];
                aw[i] = awi;
                torque[i] = 0.0;
            }};
        }
        match list {
            None => {
                for i in 0..n {
                    kick!(i);
                }
            }
            Some(list) => {
                for &i in list {
                    kick!(i as usize);
                }
            }
        }
    }
}

/// The drift loop as a [`Kernel`], the spins' after the translation's (no hand-written SIMD: the
/// compiler packs them).
struct Drift<'a> {
    sim: &'a mut Simulation,
    list: Option<&'a [u32]>,
}

impl Kernel for Drift<'_> {
    type Output = f64;
    #[inline(always)]
    fn run<I: Isa>(self, _isa: I) -> f64 {
        let s2max = self.sim.drift_body(self.list);
        self.sim.drift_spin(self.list);
        s2max
    }
}

/// The kick loop as a [`Kernel`], the spins' after the translation's.
struct Kick<'a> {
    sim: &'a mut Simulation,
    list: Option<&'a [u32]>,
}

impl Kernel for Kick<'_> {
    type Output = ();
    #[inline(always)]
    fn run<I: Isa>(self, _isa: I) {
        self.sim.kick_body(self.list);
        self.sim.kick_spin(self.list);
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::{max_square, Motion};

    /// A deterministic scramble of magnitudes over several decades, signs mixed.
    pub(crate) fn scramble(k: usize, s: u64) -> f64 {
        let h = (k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15 ^ s);
        let mant = (h >> 11) as f64 / (1u64 << 53) as f64;
        let sign = if h & 1 == 0 { 1.0 } else { -1.0 };
        sign * mant * 10f64.powi((h % 7) as i32 - 9)
    }

    #[test]
    fn max_square_is_the_plain_maximum_for_any_length() {
        let v = scramble;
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
}
