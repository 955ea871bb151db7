//! The time step: velocity Verlet with a predicted full-step velocity for the dashpots, periodic
//! wrapping in x, gravity, the grain–grain and floor contact loops, and the bookkeeping a run
//! needs (energies, floor force, contact counts). Also the analytic binary-contact formulas used
//! to choose the time step.
//!
//! One step from t to t + dt:
//! 1. r(t+dt) = r + v dt + a dt^2 / 2;
//! 2. the dashpots see the predicted velocity v* = v + a dt (a first-order estimate of v(t+dt);
//!    the half-step velocity v + a dt/2 lags by half a step and needs a step several times
//!    smaller for the same restitution accuracy);
//! 3. a(t+dt) from the contact forces at r(t+dt), v*;
//! 4. v(t+dt) = v + (a + a(t+dt)) dt / 2.

use super::contact::ContactLaw;
use super::grains::{BedState, Contact, Floor, Grains};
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
    vxe: Vec<f64>,
    vze: Vec<f64>,
    fx: Vec<f64>,
    fz: Vec<f64>,
    /// Vertical force of the floor on the grains at the last step (N).
    pub floor_force: f64,
    /// Tangential spring energy dropped when contacts opened, summed since the start (J).
    pub dropped_tangential: f64,
    pub counts: StepCounts,
}

impl Simulation {
    /// Start from a bed state. Its contact history is loaded into the neighbour list; contacts
    /// that are not within reach are an error (the state is inconsistent).
    pub fn new(p: SimParams, state: BedState) -> Result<Simulation, String> {
        let n = state.grains.len();
        let mut sim = Simulation {
            p,
            inv_m: state.grains.m.iter().map(|m| 1.0 / m).collect(),
            g: state.grains,
            floor: state.floor,
            t: state.t,
            steps: state.steps,
            removed: vec![false; n],
            nl: NeighborList::new(p.skin),
            vxe: vec![0.0; n],
            vze: vec![0.0; n],
            fx: vec![0.0; n],
            fz: vec![0.0; n],
            floor_force: 0.0,
            dropped_tangential: 0.0,
            counts: StepCounts::default(),
        };
        sim.nl
            .build(&sim.g.x, &sim.g.z, &sim.g.d, &sim.removed, p.box_l);
        let missing = sim.nl.load_history(&state.contacts);
        if let Some(c) = missing.first() {
            return Err(format!(
                "{} contacts of the history are not between neighbouring grains (first: grains {} and {})",
                missing.len(),
                c.i,
                c.j
            ));
        }
        Ok(sim)
    }

    /// The current state, with the history of every pair in contact, sorted by (i, j).
    pub fn state(&self) -> BedState {
        BedState {
            grains: self.g.clone(),
            floor: self.floor.clone(),
            contacts: self.contacts(),
            t: self.t,
            steps: self.steps,
        }
    }

    /// Grain–grain pairs in contact now, with their tangential history.
    pub fn contacts(&self) -> Vec<Contact> {
        let hl = 0.5 * self.p.box_l;
        let nl = &self.nl;
        (0..nl.len())
            .filter_map(|k| {
                let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
                let dx = min_image(self.g.x[j] - self.g.x[i], self.p.box_l, hl);
                let dz = self.g.z[j] - self.g.z[i];
                let s = nl.rsum[k];
                (dx * dx + dz * dz < s * s).then_some(Contact {
                    i: i as u32,
                    j: j as u32,
                    delta_t: nl.hist[k],
                })
            })
            .collect()
    }

    /// Number of neighbour-list builds so far.
    pub fn list_builds(&self) -> u64 {
        self.nl.builds
    }

    /// Take grain `i` out of the simulation: it stops moving and touches nothing from now on.
    pub fn remove(&mut self, i: usize) {
        self.removed[i] = true;
        // Rebuild at once so that no pair slot refers to it.
        self.nl
            .build(&self.g.x, &self.g.z, &self.g.d, &self.removed, self.p.box_l);
    }

    /// Advance `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Advance one time step.
    pub fn step(&mut self) {
        let dt = self.p.dt;
        let half_dt2 = 0.5 * dt * dt;
        let l = self.p.box_l;
        let n = self.g.len();
        // 1–2: drift and predicted velocity.
        {
            let g = &mut self.g;
            for i in 0..n {
                if self.removed[i] {
                    continue;
                }
                let mut x = g.x[i] + g.vx[i] * dt + g.ax[i] * half_dt2;
                if x >= l {
                    x -= l;
                } else if x < 0.0 {
                    x += l;
                }
                g.x[i] = x;
                g.z[i] += g.vz[i] * dt + g.az[i] * half_dt2;
                self.vxe[i] = g.vx[i] + g.ax[i] * dt;
                self.vze[i] = g.vz[i] + g.az[i] * dt;
            }
        }
        if self.nl.needs_rebuild(&self.g.x, &self.g.z, l) {
            self.nl
                .build(&self.g.x, &self.g.z, &self.g.d, &self.removed, l);
        }
        // 3: forces.
        self.fx.iter_mut().for_each(|f| *f = 0.0);
        self.fz.iter_mut().for_each(|f| *f = 0.0);
        self.pair_forces();
        self.floor_forces();
        // 4: accelerations and velocities.
        let gz = self.p.gravity;
        let half_dt = 0.5 * dt;
        let g = &mut self.g;
        for i in 0..n {
            if self.removed[i] {
                continue;
            }
            let ax = self.fx[i] * self.inv_m[i];
            let az = self.fz[i] * self.inv_m[i] - gz;
            g.vx[i] += (g.ax[i] + ax) * half_dt;
            g.vz[i] += (g.az[i] + az) * half_dt;
            g.ax[i] = ax;
            g.az[i] = az;
        }
        self.t += dt;
        self.steps += 1;
    }

    fn pair_forces(&mut self) {
        let law = self.p.law;
        let dt = self.p.dt;
        let l = self.p.box_l;
        let hl = 0.5 * l;
        let (x, z) = (&self.g.x, &self.g.z);
        let (vxe, vze) = (&self.vxe, &self.vze);
        let (fx, fz) = (&mut self.fx, &mut self.fz);
        let nl = &mut self.nl;
        let mut contacts = 0;
        let mut sliding = 0;
        let mut dropped = 0.0;
        for k in 0..nl.pi.len() {
            let i = nl.pi[k] as usize;
            let j = nl.pj[k] as usize;
            let dx = min_image(x[j] - x[i], l, hl);
            let dz = z[j] - z[i];
            let r2 = dx * dx + dz * dz;
            let s = nl.rsum[k];
            if r2 >= s * s {
                let h = nl.hist[k];
                if h != 0.0 {
                    dropped += law.tangential_energy(h);
                    nl.hist[k] = 0.0;
                }
                continue;
            }
            let r = r2.sqrt();
            let nx = dx / r;
            let nz = dz / r;
            let dvx = vxe[i] - vxe[j];
            let dvz = vze[i] - vze[j];
            let rate_n = dvx * nx + dvz * nz;
            let rate_t = dvz * nx - dvx * nz;
            let pf = law.pair(s - r, rate_n, nl.hist[k], rate_t, dt);
            nl.hist[k] = pf.delta_t;
            let fxk = pf.f_n * nx - pf.f_t * nz;
            let fzk = pf.f_n * nz + pf.f_t * nx;
            fx[i] += fxk;
            fz[i] += fzk;
            fx[j] -= fxk;
            fz[j] -= fzk;
            contacts += 1;
            sliding += pf.sliding as usize;
        }
        self.dropped_tangential += dropped;
        self.counts.contacts = contacts;
        self.counts.sliding = sliding;
    }

    fn floor_forces(&mut self) {
        let law = self.p.law;
        let l = self.p.box_l;
        let hl = 0.5 * l;
        let nf = self.floor.x.len();
        if nf == 0 {
            self.floor_force = 0.0;
            self.counts.floor_contacts = 0;
            return;
        }
        let spacing = l / nf as f64;
        let df = self.floor.d;
        let mut support = 0.0;
        let mut count = 0;
        for i in 0..self.g.len() {
            let reach = 0.5 * (self.g.d[i] + df);
            let zi = self.g.z[i];
            if zi >= reach || self.removed[i] {
                continue;
            }
            let xi = self.g.x[i];
            let k_lo = ((xi - reach) / spacing - 0.5).floor() as isize;
            let k_hi = (((xi + reach) / spacing - 0.5).ceil() as isize).min(k_lo + nf as isize - 1);
            for k in k_lo..=k_hi {
                let kk = k.rem_euclid(nf as isize) as usize;
                let dx = min_image(self.floor.x[kk] - xi, l, hl);
                let dz = -zi;
                let r2 = dx * dx + dz * dz;
                if r2 >= reach * reach {
                    continue;
                }
                let r = r2.sqrt();
                let nx = dx / r;
                let nz = dz / r;
                let rate_n = self.vxe[i] * nx + self.vze[i] * nz;
                let f = law.floor(reach - r, rate_n);
                self.fx[i] += f * nx;
                self.fz[i] += f * nz;
                support += f * nz;
                count += 1;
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
        let hl = 0.5 * self.p.box_l;
        let nl = &self.nl;
        for k in 0..nl.len() {
            let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
            let dx = min_image(g.x[j] - g.x[i], self.p.box_l, hl);
            let dz = g.z[j] - g.z[i];
            let r = (dx * dx + dz * dz).sqrt();
            if r < nl.rsum[k] {
                e.normal_spring += law.normal_energy(nl.rsum[k] - r);
                e.tangential_spring += law.tangential_energy(nl.hist[k]);
            }
        }
        let nf = self.floor.x.len();
        for i in 0..g.len() {
            let reach = 0.5 * (g.d[i] + self.floor.d);
            if self.removed[i] || g.z[i] >= reach {
                continue;
            }
            for k in 0..nf {
                let dx = min_image(self.floor.x[k] - g.x[i], self.p.box_l, hl);
                let r = (dx * dx + g.z[i] * g.z[i]).sqrt();
                if r < reach {
                    e.normal_spring += law.normal_energy(reach - r);
                }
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

    /// Number of contacts (grain–grain and floor) of every grain at the current positions.
    pub fn coordination(&self) -> Vec<u32> {
        let g = &self.g;
        let mut c = vec![0u32; g.len()];
        for ct in self.contacts() {
            c[ct.i as usize] += 1;
            c[ct.j as usize] += 1;
        }
        let hl = 0.5 * self.p.box_l;
        for i in 0..g.len() {
            let reach = 0.5 * (g.d[i] + self.floor.d);
            if g.z[i] >= reach {
                continue;
            }
            for &xf in &self.floor.x {
                let dx = min_image(xf - g.x[i], self.p.box_l, hl);
                if dx * dx + g.z[i] * g.z[i] < reach * reach {
                    c[i] += 1;
                }
            }
        }
        c
    }
}
