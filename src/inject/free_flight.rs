//! The free-flight skip and the stopping rule's evaluation on the awake grains: when to jump a
//! flight over a bed at rest, and how far.

use super::*;

/// The free-flight skip (`sweep.free_flight`, off by default): when the grains in contact are
/// at rest (frozen by the active set, or slower than `rest_speed`, the `[relax]` criterion's) and some
/// grains fly touching nothing, the flying grains' parabolas are followed exactly up to a margin before the first event that stepping
/// would have to resolve: a flying grain's bottom coming within d_max + skin of the bed's top, two
/// flying grains coming within their contact distance plus the skin, an unrecorded grain
/// reaching z0 on its way up, or the time cap. Returns the flying grains and the number of steps
/// to skip, or None when nothing is worth skipping.
pub(super) fn free_flight_plan(
    sim: &Simulation,
    rest_speed: f64,
    z0s: &[f64],
    recorded: &[Vec<bool>],
    time_left: f64,
) -> Option<(Vec<usize>, u64)> {
    let g = &sim.grains;
    let grav = sim.params.gravity;
    let dt = sim.params.dt;
    if grav <= 0.0 {
        return None;
    }
    // Bed grains: touching something, or frozen by the active set (at rest, touching when
    // they froze: the sub-nanometre overlaps of a bed at rest may open under a neighbour's
    // slow motion).
    let mut coord = sim.coordination();
    for (i, c) in coord.iter_mut().enumerate() {
        if sim.is_frozen(i) {
            *c = (*c).max(1);
        }
    }
    let live = |i: usize| !sim.removed[i];
    let flying: Vec<usize> = match sim.awake() {
        // A frozen grain counts as touching: only awake grains fly.
        Some(awake) => awake
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| coord[i] == 0)
            .collect(),
        None => (0..g.len()).filter(|&i| live(i) && coord[i] == 0).collect(),
    };
    if flying.is_empty() {
        return None;
    }
    // The bed (the grains touching something) must be at rest. A grain frozen by the active
    // set is at rest by that set's rule, so with one only the awake grains are looked at.
    // With rotation a grain's surface speed |w| d/2 counts as a speed where it touches another
    // grain (a grain on floor grains alone keeps its spin for ever: the floor exerts no torque,
    // and that spin touches nothing); a flying grain keeps its spin through the skip.
    let spinning_against = sim.params.law.rotation.then(|| sim.grain_coordination());
    let moving = |i: usize| {
        let mut speed = (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]).sqrt();
        if let Some(gc) = &spinning_against {
            if gc[i] > 0 {
                speed = speed.max((0.5 * g.d[i] * g.w[i]).abs());
            }
        }
        coord[i] > 0 && !sim.is_frozen(i) && speed >= rest_speed
    };
    let bed_moves = match sim.awake() {
        Some(awake) => awake.iter().any(|&i| moving(i as usize)),
        None => (0..g.len()).filter(|&i| live(i)).any(moving),
    };
    if bed_moves {
        return None;
    }
    let mut z_bed = f64::NEG_INFINITY;
    let mut d_max: f64 = 0.0;
    for i in (0..g.len()).filter(|&i| live(i)) {
        d_max = d_max.max(g.d[i]);
        if coord[i] > 0 {
            z_bed = z_bed.max(g.z[i] + 0.5 * g.d[i]);
        }
    }
    let margin = d_max + sim.params.skin;
    let mut tau = time_left;
    for &i in &flying {
        let (z, vz, r) = (g.z[i], g.vz[i], 0.5 * g.d[i]);
        let h = z - r - z_bed - margin;
        if h <= 0.0 {
            return None;
        }
        tau = tau.min((vz + (vz * vz + 2.0 * grav * h).sqrt()) / grav);
        for (&z0, rec) in z0s.iter().zip(recorded) {
            if !rec[i] && z < z0 && vz > 0.0 {
                let disc = vz * vz - 2.0 * grav * (z0 - z);
                if disc >= 0.0 {
                    tau = tau.min((vz - disc.sqrt()) / grav);
                }
            }
        }
    }
    // Pairs of flying grains: relative motion is uniform (gravity cancels).
    let l = sim.params.box_l;
    for (a, &i) in flying.iter().enumerate() {
        for &j in &flying[a + 1..] {
            let reach = 0.5 * (g.d[i] + g.d[j]) + sim.params.skin;
            let (ux, uz) = (g.vx[j] - g.vx[i], g.vz[j] - g.vz[i]);
            for shift in [-l, 0.0, l] {
                let px = g.x[j] - g.x[i] + shift;
                let pz = g.z[j] - g.z[i];
                // |p + u t|^2 = reach^2: earliest t >= 0.
                let aa = ux * ux + uz * uz;
                let bb = 2.0 * (px * ux + pz * uz);
                let cc = px * px + pz * pz - reach * reach;
                if cc <= 0.0 {
                    return None;
                }
                let disc = bb * bb - 4.0 * aa * cc;
                if aa > 0.0 && disc >= 0.0 && bb < 0.0 {
                    tau = tau.min((-bb - disc.sqrt()) / (2.0 * aa));
                }
            }
        }
    }
    let n = (tau / dt).floor() as u64;
    // Leave a few checks' worth of steps to resolve the event by stepping.
    let n = n.saturating_sub(2 * CHECK_EVERY);
    (n >= 10 * CHECK_EVERY).then_some((flying, n))
}

impl Injection {
    /// The highest point grain i can reach in free flight (m).
    pub(super) fn ballistic_top(&self, i: usize) -> f64 {
        let (g, grav) = (&self.sim.grains, self.sim.params.gravity);
        let up = g.vz[i].max(0.0);
        if grav > 0.0 {
            g.z[i] + up * up / (2.0 * grav)
        } else if up > 0.0 {
            f64::INFINITY
        } else {
            g.z[i]
        }
    }

    /// Whether the stopping rule holds now: `stop_state().holds(ke_max, airborne)`, decided
    /// with an active set from the awake grains first. A frozen grain is at rest and grounded,
    /// so it matters only through its height (condition 1), looked at last; its kinetic
    /// energy is zero, so summing the awake grains' in order gives the same sum.
    pub(super) fn stop_holds(&self, ke_max: f64, airborne: Airborne) -> bool {
        let sim = &self.sim;
        let Some(awake) = sim.awake() else {
            return self.stop_state().holds(ke_max, airborne);
        };
        let g = &sim.grains;
        let c = sim.coordination();
        let moving_ok = awake.iter().all(|&i| {
            let i = i as usize;
            let reach = self.ballistic_top(i);
            let grounded = c[i] > 0
                || match airborne {
                    Airborne::Nothing => false,
                    Airborne::BelowZ0 => !self.reached_z0[i],
                };
            reach < self.z0 && grounded
        });
        let holds = moving_ok
            && {
                let mut ke = 0.0;
                for &i in awake {
                    let i = i as usize;
                    let v2 = g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i];
                    ke += 0.5 * g.m[i] * v2;
                }
                if sim.params.law.rotation {
                    // In the order of `kinetic_and_max_speed`: translation, then rotation.
                    for &i in awake {
                        let i = i as usize;
                        ke += 0.5 * g.inertia(i) * g.w[i] * g.w[i];
                    }
                }
                ke < ke_max
            }
            && (0..g.len()).all(|i| !sim.is_frozen(i) || g.z[i] < self.z0);
        debug_assert_eq!(holds, self.stop_state().holds(ke_max, airborne));
        holds
    }

    /// The conditions of the stopping rule (docs/model.md §5.6), now.
    pub(super) fn stop_state(&self) -> StopState {
        let sim = &self.sim;
        let g = &sim.grains;
        let live = |i: &usize| !sim.removed[*i];
        let out_of_reach = (0..g.len())
            .filter(live)
            .all(|i| self.ballistic_top(i) < self.z0);
        // A grain frozen by the active set was touching when it froze and is at rest.
        let c = sim.coordination();
        let grounded = |i: usize| c[i] > 0 || sim.is_frozen(i);
        StopState {
            out_of_reach,
            all_grounded: (0..g.len()).filter(live).all(grounded),
            above_grounded: (0..g.len())
                .filter(live)
                .all(|i| grounded(i) || !self.reached_z0[i]),
            ke: sim.kinetic_and_max_speed().0,
        }
    }
}
