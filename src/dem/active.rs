//! The optional active set: grains at rest far from the action are frozen (not integrated, their
//! mutual contacts not evaluated) and woken when a neighbour moves. It changes the computation,
//! so it is off unless a run enables it (`Simulation::enable_active_set`).
//!
//! The rules, all functions of the state (so a run is as deterministic as the exact one), in
//! short: a grain touching something, slower than `speed` and accelerated by less than `accel`
//! at [`ActiveSetParams::quiet_checks`] consecutive checks [`SLEEP_EVERY`] steps apart, with
//! every listed neighbour quiet or frozen, freezes; before every step, a frozen grain listed
//! with an awake one at least as fast as `wake_speed` or accelerated by at least `wake_accel`
//! wakes, from rest. With the rotation option a grain's surface speed |w| d/2 and its rate
//! |dw/dt| d/2 count as a speed and an acceleration in both rules, and a frozen grain does not
//! spin. The rules in full, their reasons and their validation: docs/model.md §5.7.
//!
//! [`ActiveSet`] holds the lists (frozen grains, the pairs evaluated, the awake grains) and
//! decides who freezes and wakes; the `impl Simulation` below applies its decisions to the
//! grains (zero velocity, no gravity, force sums cleared on waking).

use super::integrate::Simulation;
use super::neighbors::PairList;

/// Steps between freeze checks.
pub const SLEEP_EVERY: u64 = 100;
/// Consecutive quiet checks before a grain may freeze, by default.
pub const QUIET_CHECKS: u8 = 3;

/// Thresholds of the active set (SI units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ActiveSetParams {
    /// A grain slower than this (m/s) may be quiet.
    pub speed: f64,
    /// ...and its net acceleration below this (m/s^2).
    pub accel: f64,
    /// A frozen grain wakes when a listed awake grain is at least this fast (m/s)...
    pub wake_speed: f64,
    /// ...or accelerated by at least this (m/s^2).
    pub wake_accel: f64,
    /// Consecutive quiet checks ([`SLEEP_EVERY`] steps apart) before a grain may freeze (>= 1).
    pub quiet_checks: u8,
}

/// The state of the active set.
#[derive(Clone, Debug)]
pub struct ActiveSet {
    pub params: ActiveSetParams,
    /// Frozen grains.
    pub frozen: Vec<bool>,
    /// Consecutive quiet checks of each awake grain.
    quiet_checks: Vec<u8>,
    /// Pairs (indices into the pair list) with at least one awake grain, in pair order.
    pub pairs: Vec<u32>,
    /// Pairs with exactly one frozen grain.
    pub boundary: Vec<u32>,
    /// Floor pairs of awake grains.
    pub floor_pairs: Vec<u32>,
    /// Awake grains still in the simulation, in order.
    pub awake: Vec<u32>,
    /// Each boundary pair's frozen grain and awake grain, in the order of `boundary`: the wake
    /// test reads them without going through the pair list.
    boundary_grains: Vec<(u32, u32)>,
    /// Grains awake at some time since the last neighbour-list build (the others have not
    /// moved since, and keep their pairs at the next build).
    pub moved_since_build: Vec<bool>,
    pub n_frozen: usize,
    /// Scratch: quiet grains at this check, grains allowed to freeze (between checks every
    /// grain is quiet and none may freeze: a check sets and resets the awake ones only).
    quiet: Vec<bool>,
    may_freeze: Vec<bool>,
    /// The pairs of each grain (compressed rows: the pairs of grain i are
    /// `adj[adj_start[i]..adj_start[i + 1]]`), made when first needed after a list build.
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    adj_fresh: bool,
    /// Scratch of [`ActiveSet::woken`].
    add: Vec<u32>,
    drop: Vec<u32>,
    merged: Vec<u32>,
}

impl ActiveSet {
    pub fn new(params: ActiveSetParams, n: usize) -> ActiveSet {
        ActiveSet {
            params,
            frozen: vec![false; n],
            quiet_checks: vec![0; n],
            pairs: Vec::new(),
            boundary: Vec::new(),
            floor_pairs: Vec::new(),
            awake: Vec::new(),
            boundary_grains: Vec::new(),
            moved_since_build: vec![true; n],
            n_frozen: 0,
            quiet: vec![true; n],
            may_freeze: vec![false; n],
            adj_start: Vec::new(),
            adj: Vec::new(),
            adj_fresh: false,
            add: Vec::new(),
            drop: Vec::new(),
            merged: Vec::new(),
        }
    }

    /// Recompute the awake, boundary and floor pair lists for the grain pairs and floor pairs.
    pub fn refresh_pairs(&mut self, pairs: &PairList, floor: &PairList) {
        let (a, b) = (&pairs.first, &pairs.second);
        self.pairs.clear();
        self.boundary.clear();
        self.floor_pairs.clear();
        for k in 0..floor.len() {
            if !self.frozen[floor.first[k] as usize] {
                self.floor_pairs.push(k as u32);
            }
        }
        for k in 0..a.len() {
            let fa = self.frozen[a[k] as usize];
            let fb = self.frozen[b[k] as usize];
            if !(fa & fb) {
                self.pairs.push(k as u32);
            }
            if fa != fb {
                self.boundary.push(k as u32);
            }
        }
        self.boundary_grains_from(pairs);
    }

    /// `boundary_grains` from `boundary`.
    fn boundary_grains_from(&mut self, pairs: &PairList) {
        self.boundary_grains.clear();
        for &k in &self.boundary {
            let (i, j) = (pairs.first[k as usize], pairs.second[k as usize]);
            self.boundary_grains.push(if self.frozen[i as usize] {
                (i, j)
            } else {
                (j, i)
            });
        }
    }

    /// Recompute the list of awake grains (`removed`: grains out of the simulation).
    pub fn refresh_awake(&mut self, removed: &[bool]) {
        self.awake.clear();
        for (i, (&f, &r)) in self.frozen.iter().zip(removed).enumerate() {
            if !f && !r {
                self.awake.push(i as u32);
                self.moved_since_build[i] = true;
            }
        }
    }

    /// Note a neighbour-list build: from now on only the awake grains move.
    pub fn list_built(&mut self) {
        for (m, &f) in self.moved_since_build.iter_mut().zip(&self.frozen) {
            *m = !f;
        }
        self.adj_fresh = false;
    }

    /// Update the lists after the grains `woken` (sorted, without repeats, all frozen until
    /// now) were marked awake: the same lists as [`ActiveSet::refresh_pairs`] and
    /// [`ActiveSet::refresh_awake`] make, in time proportional to the lists' lengths and the
    /// woken grains' pairs rather than to the whole bed.
    pub fn woken(&mut self, woken: &[usize], pairs: &PairList, floor: &PairList) {
        let n = self.frozen.len();
        if !self.adj_fresh {
            self.adj_start.clear();
            self.adj_start.resize(n + 1, 0);
            for (&a, &b) in pairs.first.iter().zip(&pairs.second) {
                self.adj_start[a as usize + 1] += 1;
                self.adj_start[b as usize + 1] += 1;
            }
            for i in 0..n {
                self.adj_start[i + 1] += self.adj_start[i];
            }
            self.adj.clear();
            self.adj.resize(2 * pairs.len(), 0);
            let mut next: Vec<u32> = self.adj_start[..n].to_vec();
            for (k, (&a, &b)) in pairs.first.iter().zip(&pairs.second).enumerate() {
                for g in [a as usize, b as usize] {
                    self.adj[next[g] as usize] = k as u32;
                    next[g] += 1;
                }
            }
            self.adj_fresh = true;
        }
        let is_woken = |g: usize| woken.binary_search(&g).is_ok();
        // Pairs of a woken grain: new in `pairs` if the other grain is frozen or woken too
        // (both were frozen); in `boundary` from now on if the other is frozen; out of it if
        // the other was awake already.
        self.add.clear();
        self.drop.clear();
        let mut new_boundary = Vec::new();
        for &w in woken {
            let (s, e) = (self.adj_start[w] as usize, self.adj_start[w + 1] as usize);
            for &k in &self.adj[s..e] {
                let (a, b) = (
                    pairs.first[k as usize] as usize,
                    pairs.second[k as usize] as usize,
                );
                let other = if a == w { b } else { a };
                if self.frozen[other] {
                    self.add.push(k);
                    new_boundary.push(k);
                } else if is_woken(other) {
                    self.add.push(k);
                } else {
                    self.drop.push(k);
                }
            }
        }
        self.add.sort_unstable();
        self.add.dedup();
        merge_into(&mut self.pairs, &self.add, &mut self.merged);
        new_boundary.sort_unstable();
        self.drop.sort_unstable();
        let drop = &self.drop;
        self.boundary.retain(|k| drop.binary_search(k).is_err());
        merge_into(&mut self.boundary, &new_boundary, &mut self.merged);
        self.boundary_grains_from(pairs);
        // Floor pairs come sorted by grain.
        self.add.clear();
        for &w in woken {
            let s = floor.first.partition_point(|&a| (a as usize) < w);
            let e = floor.first.partition_point(|&a| (a as usize) <= w);
            self.add.extend(s as u32..e as u32);
        }
        merge_into(&mut self.floor_pairs, &self.add, &mut self.merged);
        let add: Vec<u32> = woken.iter().map(|&w| w as u32).collect();
        merge_into(&mut self.awake, &add, &mut self.merged);
        for &w in woken {
            self.moved_since_build[w] = true;
        }
    }

    /// The frozen grains listed with an awake grain above the wake thresholds (squared speed
    /// and acceleration of the grains given), sorted and without repeats.
    pub fn to_wake(&self, v2: impl Fn(usize) -> (f64, f64)) -> Vec<usize> {
        let p = self.params;
        let (s2, a2) = (p.wake_speed * p.wake_speed, p.wake_accel * p.wake_accel);
        let mut out = Vec::new();
        for &(f, m) in &self.boundary_grains {
            let (sv, sa) = v2(m as usize);
            if sv >= s2 || sa >= a2 {
                out.push(f as usize);
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Note a freeze check: `quiet(i)` (touching something, speed and acceleration under the
    /// thresholds) for every awake grain, the pair list (a, b); returns the grains to freeze
    /// now (sorted). Grains frozen or out of the simulation count as quiet. In time
    /// proportional to the awake grains and their pairs.
    pub fn to_freeze(&mut self, a: &[u32], b: &[u32], quiet: impl Fn(usize) -> bool) -> Vec<usize> {
        for &i in &self.awake {
            let i = i as usize;
            let q = quiet(i);
            self.quiet[i] = q;
            self.quiet_checks[i] = if q {
                self.quiet_checks[i].saturating_add(1)
            } else {
                0
            };
            self.may_freeze[i] = self.quiet_checks[i] >= self.params.quiet_checks;
        }
        // Pairs of two frozen grains veto nothing (frozen grains count as quiet).
        for &k in &self.pairs {
            let (i, j) = (a[k as usize] as usize, b[k as usize] as usize);
            if !self.quiet[j] {
                self.may_freeze[i] = false;
            }
            if !self.quiet[i] {
                self.may_freeze[j] = false;
            }
        }
        let out = self
            .awake
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| self.may_freeze[i])
            .collect();
        for &i in &self.awake {
            self.quiet[i as usize] = true;
            self.may_freeze[i as usize] = false;
        }
        out
    }

    pub fn mark_frozen(&mut self, i: usize) {
        debug_assert!(!self.frozen[i]);
        self.frozen[i] = true;
        self.n_frozen += 1;
    }

    pub fn mark_awake(&mut self, i: usize) {
        debug_assert!(self.frozen[i]);
        self.frozen[i] = false;
        self.quiet_checks[i] = 0;
        self.n_frozen -= 1;
    }
}

/// The active set's rules applied to a simulation: switching it on, freezing, waking.
impl Simulation {
    /// Switch the active set on (this module): from now on grains at rest far from moving
    /// ones are frozen and woken when a neighbour moves. Not the exact computation.
    pub fn enable_active_set(&mut self, params: ActiveSetParams) {
        let mut act = ActiveSet::new(params, self.grains.len());
        act.refresh_pairs(&self.neighbors.pairs, &self.neighbors.floor);
        act.refresh_awake(&self.removed);
        self.active = Some(act);
        self.scratch.lists_valid = false;
    }

    /// With an active set, run the packed drift and kick loops while more than 1/`k` of the
    /// grains are awake (default 3; 0: never). The results do not depend on it, only the speed.
    pub fn set_packed_above(&mut self, k: usize) {
        self.packed_above = k;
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

    /// The active set's wake rule, before the drift of a step.
    pub(super) fn wake_moving_neighbours(&mut self) {
        let Some(act) = &mut self.active else { return };
        let g = &self.grains;
        let spin = self.spin.is_some();
        // Slices of one length: one bounds check per grain.
        let n = g.x.len();
        let (vx, vz, ax, az) = (&g.vx[..n], &g.vz[..n], &g.ax[..n], &g.az[..n]);
        let wake = act.to_wake(|m| {
            let (v2, a2) = (vx[m] * vx[m] + vz[m] * vz[m], ax[m] * ax[m] + az[m] * az[m]);
            if spin {
                // The surface speed |w| d/2 and its rate, as the speed and acceleration.
                let (s, sa) = (0.5 * g.d[m] * g.w[m], 0.5 * g.d[m] * g.aw[m]);
                (v2.max(s * s), a2.max(sa * sa))
            } else {
                (v2, a2)
            }
        });
        if wake.is_empty() {
            return;
        }
        self.scratch.lists_valid = false;
        for &i in &wake {
            act.mark_awake(i);
            self.inv_m[i] = 1.0 / self.grains.m[i];
            self.grav[i] = self.params.gravity;
            // Forces from awake neighbours were summed into it while frozen.
            (self.fx[i], self.fz[i]) = (0.0, 0.0);
            if let Some(sp) = &mut self.spin {
                sp.inv_i[i] = 1.0 / self.grains.inertia(i);
                sp.torque[i] = 0.0;
            }
        }
        act.woken(&wake, &self.neighbors.pairs, &self.neighbors.floor);
        #[cfg(debug_assertions)]
        {
            let mut full = act.clone();
            full.refresh_pairs(&self.neighbors.pairs, &self.neighbors.floor);
            full.refresh_awake(&self.removed);
            assert_eq!(
                (
                    (&act.pairs, &act.boundary, &act.boundary_grains),
                    (&act.floor_pairs, &act.awake)
                ),
                (
                    (&full.pairs, &full.boundary, &full.boundary_grains),
                    (&full.floor_pairs, &full.awake)
                ),
                "incremental wake lists differ from a full refresh"
            );
        }
    }

    /// The active set's freeze rule, every `SLEEP_EVERY` steps.
    pub(super) fn freeze_quiet(&mut self) {
        // Quiet grains touch something: a grain at the top of a hop is slow but flying.
        let coord = self.coordination();
        let Some(act) = &mut self.active else { return };
        let (s2, a2) = (
            act.params.speed * act.params.speed,
            act.params.accel * act.params.accel,
        );
        let g = &self.grains;
        let spin = self.spin.is_some();
        let freeze = act.to_freeze(
            &self.neighbors.pairs.first,
            &self.neighbors.pairs.second,
            |i| {
                coord[i] > 0
                    && g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i] < s2
                    && g.ax[i] * g.ax[i] + g.az[i] * g.az[i] < a2
                    && (!spin || {
                        // The surface speed |w| d/2 and its rate, as the speed and acceleration.
                        let (s, sa) = (0.5 * g.d[i] * g.w[i], 0.5 * g.d[i] * g.aw[i]);
                        s * s < s2 && sa * sa < a2
                    })
            },
        );
        if freeze.is_empty() {
            return;
        }
        self.scratch.lists_valid = false;
        for &i in &freeze {
            act.mark_frozen(i);
        }
        act.refresh_pairs(&self.neighbors.pairs, &self.neighbors.floor);
        act.refresh_awake(&self.removed);
        for i in freeze {
            self.stop_grain(i);
        }
    }
}

/// Merge the sorted `add` (disjoint from `list`) into the sorted `list`.
fn merge_into(list: &mut Vec<u32>, add: &[u32], scratch: &mut Vec<u32>) {
    if add.is_empty() {
        return;
    }
    merge_sorted(list, add, scratch);
    std::mem::swap(list, scratch);
}

/// `out` = the sorted, disjoint `a` and `b` merged in order.
pub(super) fn merge_sorted(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    out.clear();
    out.reserve(a.len() + b.len());
    if b.len() <= 8 {
        // A few into many (the usual case): copy the runs of `a` between them.
        let mut p = 0;
        for &v in b {
            let e = p + a[p..].partition_point(|&x| x < v);
            out.extend_from_slice(&a[p..e]);
            out.push(v);
            p = e;
        }
        out.extend_from_slice(&a[p..]);
        return;
    }
    let (mut p, mut q) = (0, 0);
    while p < a.len() || q < b.len() {
        if q == b.len() || (p < a.len() && a[p] < b[q]) {
            out.push(a[p]);
            p += 1;
        } else {
            out.push(b[q]);
            q += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::merge_sorted;

    /// Both ways of merging (a few into many, and many into many) give the sorted union.
    #[test]
    fn merge_sorted_is_the_sorted_union() {
        // a: 1, 4, ..., 598; b: multiples of 3 in a scrambled order (so disjoint from a), from
        // before a's first to past its last.
        let a: Vec<u32> = (0..200).map(|k| 3 * k + 1).collect();
        for nb in [0, 1, 2, 5, 8, 9, 40, 250] {
            let mut b: Vec<u32> = (0..nb).map(|k| 3 * ((k * 37) % 250)).collect();
            b.sort_unstable();
            let mut want = [a.clone(), b.clone()].concat();
            want.sort_unstable();
            let mut out = vec![99];
            merge_sorted(&a, &b, &mut out);
            assert_eq!(out, want, "{} into {}", b.len(), a.len());
            merge_sorted(&b, &a, &mut out);
            assert_eq!(out, want, "{} into {}", a.len(), b.len());
        }
    }
}
