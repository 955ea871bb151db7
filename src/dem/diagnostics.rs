//! What a run reads off the simulation between steps, none of it used by the step itself: the
//! energy bookkeeping (`tests/it/energy.rs` checks its balance), the kinetic energy and largest
//! speed the stopping rule watches, the contacts with their history (saved with a bed), and
//! each grain's coordination number (the active set's quiet rule).

use super::grains::{Contact, FloorContact};
use super::integrate::Simulation;
use super::neighbors::min_image;

/// Energy bookkeeping of the current state (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Translational and, with rotation, rotational kinetic energy.
    pub kinetic: f64,
    /// The rotational part of `kinetic`, (1/2) I w^2 summed (0 without rotation).
    pub rotational: f64,
    /// m g z summed over grains.
    pub potential: f64,
    /// Elastic energy of normal overlaps (grain–grain and floor).
    pub normal_spring: f64,
    /// Elastic energy of tangential springs of open contacts.
    pub tangential_spring: f64,
    /// Tangential spring energy that was dropped when contacts opened (cumulative).
    pub dropped_tangential: f64,
    /// Elastic energy of the rolling-resistance springs of open contacts (rotation only).
    pub rolling_spring: f64,
    /// Rolling spring energy dropped when contacts opened (cumulative).
    pub dropped_rolling: f64,
}

impl Energy {
    /// Kinetic + potential + elastic (without the dropped part).
    pub fn mechanical(&self) -> f64 {
        self.kinetic
            + self.potential
            + self.normal_spring
            + self.tangential_spring
            + self.rolling_spring
    }
}

/// The diagnostics of a simulation.
impl Simulation {
    /// Overlap (d_i + d_j)/2 - |r_j - r_i| of two grains (m), or -1 if they do not touch,
    /// computed exactly as the force loop computes it.
    pub(super) fn pair_overlap(&self, i: usize, j: usize, s: f64) -> f64 {
        let l = self.params.box_l;
        let dx = min_image(self.grains.x[j] - self.grains.x[i], l, 0.5 * l);
        let dz = self.grains.z[j] - self.grains.z[i];
        let r2 = dx * dx + dz * dz;
        if r2 >= s * s {
            -1.0
        } else {
            s - r2.sqrt()
        }
    }

    /// Overlap of grain i with floor grain f (m), or -1 if they do not touch.
    pub(super) fn floor_overlap(&self, i: usize, f: usize, s: f64) -> f64 {
        let l = self.params.box_l;
        let dx = min_image(self.floor.x[f] - self.grains.x[i], l, 0.5 * l);
        let dz = -self.grains.z[i];
        let r2 = dx * dx + dz * dz;
        if r2 >= s * s {
            -1.0
        } else {
            s - r2.sqrt()
        }
    }

    /// Grain–grain pairs in contact (at the last evaluation), with their history.
    pub fn contacts(&self) -> Vec<Contact> {
        let pl = &self.neighbors.pairs;
        (0..pl.len())
            .filter(|&k| pl.overlap[k] >= 0.0)
            .map(|k| Contact {
                i: pl.first[k],
                j: pl.second[k],
                delta_t: pl.hist[k],
                f_damp: pl.dashpot_force[k],
                f_t: pl.tangential_force[k],
                m_roll: pl.roll[k],
            })
            .collect()
    }

    /// Grain–floor contacts (at the last evaluation), with their history.
    pub fn floor_contacts(&self) -> Vec<FloorContact> {
        let fl = &self.neighbors.floor;
        (0..fl.len())
            .filter(|&k| fl.overlap[k] >= 0.0)
            .map(|k| FloorContact {
                i: fl.first[k],
                k: fl.second[k],
                f_damp: fl.dashpot_force[k],
            })
            .collect()
    }

    /// Energy bookkeeping at the current positions and velocities.
    pub fn energy(&self) -> Energy {
        let g = &self.grains;
        let law = self.params.law;
        let mut e = Energy {
            dropped_tangential: self.dropped_tangential,
            dropped_rolling: self.dropped_rolling,
            ..Energy::default()
        };
        for i in 0..g.len() {
            if self.removed[i] {
                continue;
            }
            e.kinetic += 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]);
            e.potential += g.m[i] * self.params.gravity * g.z[i];
            if self.spin.is_some() {
                e.rotational += 0.5 * g.inertia(i) * g.w[i] * g.w[i];
            }
        }
        e.kinetic += e.rotational;
        let pl = &self.neighbors.pairs;
        for k in 0..pl.len() {
            let (i, j) = (pl.first[k] as usize, pl.second[k] as usize);
            let ov = self.pair_overlap(i, j, pl.rsum[k]);
            if ov >= 0.0 {
                e.normal_spring += law.normal_energy(ov);
                e.tangential_spring += law.tangential_energy(pl.hist[k]);
                if self.spin.is_some() && law.rolling_friction > 0.0 {
                    let c = law.rolling_coefficients(0.5 * g.d[i], 0.5 * g.d[j], g.m[i], g.m[j]);
                    e.rolling_spring += law.rolling_energy(pl.roll[k], c.k_r);
                }
            }
        }
        let fl = &self.neighbors.floor;
        for k in 0..fl.len() {
            let ov = self.floor_overlap(fl.first[k] as usize, fl.second[k] as usize, fl.rsum[k]);
            if ov >= 0.0 {
                e.normal_spring += law.normal_energy(ov);
            }
        }
        e
    }

    /// Kinetic energy (J) and largest speed |v| (m/s) of the grains still in the simulation;
    /// with rotation the rotational energy is included in the former, not in the latter: a grain
    /// touching nothing but floor grains keeps its spin for ever (the floor exerts no torque,
    /// docs/model.md §2.4), so the rest criterion watches the grains' translation.
    pub fn kinetic_and_max_speed(&self) -> (f64, f64) {
        let g = &self.grains;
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
        if self.spin.is_some() {
            for i in 0..g.len() {
                if self.removed[i] {
                    continue;
                }
                ke += 0.5 * g.inertia(i) * g.w[i] * g.w[i];
            }
        }
        (ke, v2max.sqrt())
    }

    /// Number of grain–grain contacts of every grain at the last evaluation (floor contacts not
    /// counted), with the caveat of [`Simulation::coordination`] for an active set.
    pub fn grain_coordination(&self) -> Vec<u32> {
        let mut c = vec![0u32; self.grains.len()];
        self.count_grain_contacts(&mut c);
        c
    }

    /// Add each grain's grain–grain contacts at the last evaluation to `c`.
    fn count_grain_contacts(&self, c: &mut [u32]) {
        let pl = &self.neighbors.pairs;
        // Branch-free: which pairs touch has no pattern a branch predictor could learn.
        let mut pair = |k: usize| {
            let touch = (pl.overlap[k] >= 0.0) as u32;
            c[pl.first[k] as usize] += touch;
            c[pl.second[k] as usize] += touch;
        };
        match &self.active {
            Some(act) => act.pairs.iter().for_each(|&k| pair(k as usize)),
            None => (0..pl.len()).for_each(&mut pair),
        }
    }

    /// Number of contacts (grain–grain and floor) of every grain at the last evaluation. With an
    /// active set, the count of an awake grain is exact and that of a frozen grain covers only
    /// its contacts with awake grains (contacts between frozen grains are not evaluated).
    pub fn coordination(&self) -> Vec<u32> {
        let mut c = vec![0u32; self.grains.len()];
        self.count_grain_contacts(&mut c);
        let fl = &self.neighbors.floor;
        let mut floor = |k: usize| c[fl.first[k] as usize] += (fl.overlap[k] >= 0.0) as u32;
        match &self.active {
            Some(act) => act.floor_pairs.iter().for_each(|&k| floor(k as usize)),
            None => (0..fl.len()).for_each(&mut floor),
        }
        c
    }
}
