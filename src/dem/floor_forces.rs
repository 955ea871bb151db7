//! Step 3 for the floor: the force of the fixed floor grains on the bed grains (normal
//! spring–dashpot only, its own damping; `contact.rs` holds the law), the floor's vertical force
//! on the bed and the count of floor contacts. A floor contact that opens during a step gets the
//! same end-of-contact correction as a grain–grain one.

use super::contact::{end_correction, onset_fraction};
use super::integrate::Simulation;
use super::neighbors::min_image;

impl Simulation {
    /// The floor forces, added to the grains' force sums; with an active set, those of the
    /// awake grains only (a frozen grain's are unchanged).
    #[inline(never)]
    pub(super) fn floor_forces(&mut self) {
        let law = self.params.law;
        let dt = self.params.dt;
        let l = self.params.box_l;
        let hl = 0.5 * l;
        let (x, z) = (&self.grains.x, &self.grains.z);
        let mo = &self.motion;
        let (fx, fz) = (&mut self.fx, &mut self.fz);
        let fl = &mut self.neighbors.floor;
        let floor_x = &self.floor.x;
        let mut support = 0.0;
        let mut count = 0;
        // The loop body, expanded in both loops below (a closure would not always be inlined).
        macro_rules! pair {
            ($k:expr) => {{
                let k: usize = $k;
                let i = fl.first[k] as usize;
                let dx = min_image(floor_x[fl.second[k] as usize] - x[i], l, hl);
                let dz = -z[i];
                let r2 = dx * dx + dz * dz;
                let s = fl.rsum[k];
                let s2 = s * s;
                let ov_prev = fl.overlap[k];
                if r2 >= s2 {
                    if ov_prev >= 0.0 {
                        let r = r2.sqrt();
                        let f = fl.dashpot_force[k] * end_correction(ov_prev, s - r);
                        let inv_r = 1.0 / r;
                        fx[i] += f * dx * inv_r;
                        fz[i] += f * dz * inv_r;
                        support += f * dz * inv_r;
                        fl.dashpot_force[k] = 0.0;
                        fl.overlap[k] = -1.0;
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
                fl.dashpot_force[k] = f_damp;
                fl.overlap[k] = delta;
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
                for k in 0..fl.first.len() {
                    pair!(k);
                }
            }
        }
        self.floor_force = support;
        self.counts.floor_contacts = count;
    }
}
