//! Neighbour search: a cell grid builds a Verlet half list of grain pairs (i < j) within their
//! contact distance plus a skin, and a list of (grain, floor grain) pairs; the simulation
//! rebuilds both only when some grain may have moved more than half the skin since the last build. Each pair slot carries
//! that contact's history (tangential elongation, last overlap, last dashpot and tangential forces), so
//! the hot loop touches no map, and the pair's gap at the build, so that the force loop tests a pair
//! apart only once its grains may have closed that gap. Pairs are kept sorted: the order in which forces are summed is
//! then a function of the state alone, never of when the list was last rebuilt, which is what
//! makes a run resumed from a saved bed bit-identical to an uninterrupted one. With an active set
//! a build searches only around the grains that moved and edits the kept list in place
//! ([`PairList::merge_in_place`]).

/// Minimum-image horizontal separation in a periodic box of period `l` (half period `hl`).
#[inline(always)]
pub fn min_image(dx: f64, l: f64, hl: f64) -> f64 {
    if dx > hl {
        dx - l
    } else if dx < -hl {
        dx + l
    } else {
        dx
    }
}

/// Pairs (first, second) sorted by (first, second) with their per-contact history.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// Index of each pair's first grain: i of a grain pair (i < j), the moving grain of a floor
    /// pair.
    pub first: Vec<u32>,
    /// Index of each pair's second grain: j of a grain pair, the floor grain k of a floor pair.
    pub second: Vec<u32>,
    /// Contact distance (d_a + d_b) / 2 (m).
    pub rsum: Vec<f64>,
    /// Tangential spring elongation delta_t (m); zero when not in contact.
    pub hist: Vec<f64>,
    /// Overlap at the last force evaluation (m) if the pair was in contact then, else -1.
    pub overlap: Vec<f64>,
    /// Normal dashpot force at the last evaluation, unweighted (N); zero when not in contact.
    pub dashpot_force: Vec<f64>,
    /// Tangential force at the last evaluation (N); zero when not in contact.
    pub tangential_force: Vec<f64>,
    /// Rolling-resistance spring torque on the first grain (N m); zero when not in contact or
    /// without rolling friction.
    pub roll: Vec<f64>,
    /// Separation minus contact distance when the list was built (m): a pair cannot touch
    /// before its grains have moved this much closer.
    pub gap: Vec<f64>,
}

#[inline]
fn key(a: u32, b: u32) -> u64 {
    ((a as u64) << 32) | b as u64
}

impl PairList {
    pub fn len(&self) -> usize {
        self.first.len()
    }

    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    fn clear(&mut self) {
        self.first.clear();
        self.second.clear();
        self.rsum.clear();
        self.hist.clear();
        self.overlap.clear();
        self.dashpot_force.clear();
        self.tangential_force.clear();
        self.roll.clear();
        self.gap.clear();
    }

    fn push(&mut self, a: u32, b: u32, rsum: f64, gap: f64) {
        let k = self.len();
        self.resize(k + 1);
        self.set_new(k, a, b, rsum, gap);
    }

    /// Append the pairs `old[range]`, history and gaps included.
    fn extend_from(&mut self, old: &PairList, range: std::ops::Range<usize>) {
        self.first.extend_from_slice(&old.first[range.clone()]);
        self.second.extend_from_slice(&old.second[range.clone()]);
        self.rsum.extend_from_slice(&old.rsum[range.clone()]);
        self.hist.extend_from_slice(&old.hist[range.clone()]);
        self.overlap.extend_from_slice(&old.overlap[range.clone()]);
        self.dashpot_force
            .extend_from_slice(&old.dashpot_force[range.clone()]);
        self.tangential_force
            .extend_from_slice(&old.tangential_force[range.clone()]);
        self.roll.extend_from_slice(&old.roll[range.clone()]);
        self.gap.extend_from_slice(&old.gap[range]);
    }

    /// Append pair (a, b) with the history of `old`'s pair `k` (the same pair).
    fn push_carried(&mut self, a: u32, b: u32, rsum: f64, gap: f64, old: &PairList, k: usize) {
        self.push(a, b, rsum, gap);
        let last = self.len() - 1;
        self.hist[last] = old.hist[k];
        self.overlap[last] = old.overlap[k];
        self.dashpot_force[last] = old.dashpot_force[k];
        self.tangential_force[last] = old.tangential_force[k];
        self.roll[last] = old.roll[k];
    }

    /// Copy the history of the pairs that `old` also lists.
    fn carry_from(&mut self, old: &PairList) {
        let mut k_old = 0;
        for k in 0..self.len() {
            let kk = key(self.first[k], self.second[k]);
            while k_old < old.len() && key(old.first[k_old], old.second[k_old]) < kk {
                k_old += 1;
            }
            if k_old < old.len() && key(old.first[k_old], old.second[k_old]) == kk {
                self.hist[k] = old.hist[k_old];
                self.overlap[k] = old.overlap[k_old];
                self.dashpot_force[k] = old.dashpot_force[k_old];
                self.tangential_force[k] = old.tangential_force[k_old];
                self.roll[k] = old.roll[k_old];
            }
        }
    }

    /// The list after a build around moved grains, edited in place: the pairs of `gone`
    /// grains dropped, the `found` pairs (key, contact distance, gap; sorted, each with a grain
    /// that is gone) put in key order, a found pair already listed keeping its history. Most
    /// found pairs are listed already (a grain that moved a little keeps its neighbours): they
    /// are updated where they stand, and only the pairs after the first real change (a pair
    /// dropped or new) move, so a build that changes no neighbourhood copies nothing. One
    /// forward pass updates and drops (the write position never passes the read position);
    /// the new pairs (gathered in the scratch `inserts`) go in by one backward pass.
    fn merge_in_place(
        &mut self,
        found: &[(u64, f64, f64)],
        gone: &[bool],
        inserts: &mut Vec<(u64, f64, f64)>,
    ) {
        inserts.clear();
        let n_old = self.len();
        let (mut w, mut q) = (0, 0);
        for p in 0..n_old {
            let kp = key(self.first[p], self.second[p]);
            while q < found.len() && found[q].0 < kp {
                inserts.push(found[q]);
                q += 1;
            }
            let refound = q < found.len() && found[q].0 == kp;
            let kept = refound || !(gone[self.first[p] as usize] | gone[self.second[p] as usize]);
            if !kept {
                continue;
            }
            if w != p {
                self.move_pair(p, w);
            }
            if refound {
                self.rsum[w] = found[q].1;
                self.gap[w] = found[q].2;
                q += 1;
            }
            w += 1;
        }
        inserts.extend_from_slice(&found[q..]);
        // Backward over the kept pairs [0, w): the write position w + (inserts left) never
        // falls below the read one.
        let n_new = w + inserts.len();
        self.resize(n_new);
        let (mut p, mut out) = (w, n_new);
        for &(kk, s, gap) in inserts.iter().rev() {
            while p > 0 && key(self.first[p - 1], self.second[p - 1]) > kk {
                p -= 1;
                out -= 1;
                self.move_pair(p, out);
            }
            out -= 1;
            self.set_new(out, (kk >> 32) as u32, kk as u32, s, gap);
        }
    }

    /// Pair `from` copied to slot `to`, history and gap included.
    #[inline(always)]
    fn move_pair(&mut self, from: usize, to: usize) {
        self.first[to] = self.first[from];
        self.second[to] = self.second[from];
        self.rsum[to] = self.rsum[from];
        self.hist[to] = self.hist[from];
        self.overlap[to] = self.overlap[from];
        self.dashpot_force[to] = self.dashpot_force[from];
        self.tangential_force[to] = self.tangential_force[from];
        self.roll[to] = self.roll[from];
        self.gap[to] = self.gap[from];
    }

    /// Slot `k` set to the new pair (a, b), with no history.
    fn set_new(&mut self, k: usize, a: u32, b: u32, rsum: f64, gap: f64) {
        self.first[k] = a;
        self.second[k] = b;
        self.rsum[k] = rsum;
        self.hist[k] = 0.0;
        self.overlap[k] = -1.0;
        self.dashpot_force[k] = 0.0;
        self.tangential_force[k] = 0.0;
        self.roll[k] = 0.0;
        self.gap[k] = gap;
    }

    /// Every array to length `n` (new slots zero, filled by the caller).
    fn resize(&mut self, n: usize) {
        self.first.resize(n, 0);
        self.second.resize(n, 0);
        self.rsum.resize(n, 0.0);
        self.hist.resize(n, 0.0);
        self.overlap.resize(n, 0.0);
        self.dashpot_force.resize(n, 0.0);
        self.tangential_force.resize(n, 0.0);
        self.roll.resize(n, 0.0);
        self.gap.resize(n, 0.0);
    }

    /// The same pairs, history and gaps, bit for bit.
    #[cfg(any(test, debug_assertions))]
    fn same_as(&self, o: &PairList) -> bool {
        let bits = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        self.first == o.first
            && self.second == o.second
            && bits(&self.rsum, &o.rsum)
            && bits(&self.hist, &o.hist)
            && bits(&self.overlap, &o.overlap)
            && bits(&self.dashpot_force, &o.dashpot_force)
            && bits(&self.tangential_force, &o.tangential_force)
            && bits(&self.roll, &o.roll)
            && bits(&self.gap, &o.gap)
    }

    /// Index of pair (a, b), if listed.
    pub fn find(&self, a: u32, b: u32) -> Option<usize> {
        let kk = key(a, b);
        let mut lo = 0;
        let mut hi = self.len();
        while lo < hi {
            let mid = (lo + hi) / 2;
            match key(self.first[mid], self.second[mid]).cmp(&kk) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => return Some(mid),
            }
        }
        None
    }
}

/// The merge [`PairList::merge_in_place`] makes, as a copy: the old pairs without a `gone`
/// grain and the `found` ones in key order, a found pair of the old list with its history.
/// The reference the edit in place is checked against in debug builds and tests.
#[cfg(any(test, debug_assertions))]
fn copy_merged(old: &PairList, found: &[(u64, f64, f64)], gone: &[bool]) -> PairList {
    let mut new = PairList::default();
    let keep = |k: usize| !(gone[old.first[k] as usize] | gone[old.second[k] as usize]);
    let okey = |k: usize| key(old.first[k], old.second[k]);
    let (mut p, mut q) = (0, 0);
    loop {
        // The run of kept old pairs before the next found pair.
        let kf = found.get(q).map_or(u64::MAX, |f| f.0);
        let start = p;
        while p < old.len() && okey(p) < kf && keep(p) {
            p += 1;
        }
        new.extend_from(old, start..p);
        if p < old.len() && okey(p) < kf {
            // A pair of a fresh or removed grain: dropped (or found again below).
            p += 1;
            continue;
        }
        let Some(&(kk, s, gap)) = found.get(q) else {
            break;
        };
        // A found pair has a fresh grain, so an old pair of the same key was not kept.
        let (a, b) = ((kk >> 32) as u32, kk as u32);
        if p < old.len() && okey(p) == kk {
            new.push_carried(a, b, s, gap, old, p);
            p += 1;
        } else {
            new.push(a, b, s, gap);
        }
        q += 1;
    }
    new
}

/// The 3 x 3 cells around cell `cell` of a grid of `ncols` (periodic) by `nrows` cells (with
/// fewer than 3 columns a cell comes more than once): the first `.1` of `.0`.
#[inline]
fn cells_around(cell: u32, ncols: usize, nrows: usize) -> ([usize; 9], usize) {
    let mut out = [0; 9];
    let mut m = 0;
    let (r0, c0) = ((cell as usize) / ncols, (cell as usize) % ncols);
    for dr in -1isize..=1 {
        let r = r0 as isize + dr;
        if r < 0 || r >= nrows as isize {
            continue;
        }
        for dc in -1isize..=1 {
            // (c0 + dc) mod ncols, without a division.
            let c = c0 as isize + dc;
            let c = if c < 0 {
                c + ncols as isize
            } else if c >= ncols as isize {
                c - ncols as isize
            } else {
                c
            };
            out[m] = r as usize * ncols + c as usize;
            m += 1;
        }
    }
    (out, m)
}

/// Call `f(j)` for every grain j of the 3 x 3 cells around cell `cell` of a grid of `ncols`
/// (periodic) by `nrows` cells, listed by `cell_start` / `cell_items`.
#[inline]
fn around(
    cell_start: &[u32],
    cell_items: &[u32],
    cell: u32,
    ncols: usize,
    nrows: usize,
    mut f: impl FnMut(u32),
) {
    let (cells, m) = cells_around(cell, ncols, nrows);
    for &cc in &cells[..m] {
        let (a, b) = (cell_start[cc] as usize, cell_start[cc + 1] as usize);
        for &j in &cell_items[a..b] {
            f(j);
        }
    }
}

/// The cell grid of the builds around moved grains, kept from one such build to the next: a
/// grain's cell is a function of its position alone (the origin and the rows are fixed when
/// the grid is made), so only the grains that moved can change cells. The order of the grains
/// within a cell is of no consequence: the pairs found are sorted.
#[derive(Clone, Debug, Default)]
struct KeptGrid {
    ncols: usize,
    nrows: usize,
    cw: f64,
    zmin: f64,
    /// Cell of each grain (u32::MAX: removed).
    cell: Vec<u32>,
    items: Vec<Vec<u32>>,
}

impl KeptGrid {
    /// `nrows_max` caps the rows as in a full build: the grains above share the top row.
    fn new(z: &[f64], removed: &[bool], ncols: usize, cw: f64, nrows_max: usize) -> KeptGrid {
        let zmin = (0..z.len())
            .filter(|&i| !removed[i])
            .map(|i| z[i])
            .fold(f64::INFINITY, f64::min);
        KeptGrid {
            ncols,
            nrows: nrows_max,
            cw,
            zmin: if zmin.is_finite() { zmin } else { 0.0 },
            cell: vec![u32::MAX; z.len()],
            items: vec![Vec::new(); ncols * nrows_max],
        }
    }

    /// Put grain `i` in the cell of its position (none if removed). The quotients are clamped
    /// into the grid (grains that sank below the first row's floor share it).
    fn place(&mut self, i: usize, x: f64, z: f64, removed: bool) {
        let new = if removed {
            u32::MAX
        } else {
            let c = ((x / self.cw) as isize).clamp(0, self.ncols as isize - 1) as usize;
            let r = (((z - self.zmin) / self.cw) as usize).min(self.nrows - 1);
            (r * self.ncols + c) as u32
        };
        let old = self.cell[i];
        if new == old {
            return;
        }
        if old != u32::MAX {
            let v = &mut self.items[old as usize];
            if let Some(p) = v.iter().position(|&g| g as usize == i) {
                v.swap_remove(p);
            }
        }
        if new != u32::MAX {
            self.items[new as usize].push(i as u32);
        }
        self.cell[i] = new;
    }
}

/// The Verlet lists: grain pairs and floor pairs.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Extra distance beyond contact (m) within which a pair is listed.
    pub skin: f64,
    /// Grain–grain pairs (i < j).
    pub pairs: PairList,
    /// Grain–floor pairs (grain i, floor grain k).
    pub floor: PairList,
    /// Number of builds so far.
    pub builds: u64,
    // Scratch.
    spare: PairList,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    grain_cell: Vec<u32>,
    fill: Vec<u32>,
    row_buf: Vec<u32>,
    found: Vec<(u64, f64, f64)>,
    gone: Vec<bool>,
    gone_list: Vec<u32>,
    /// Scratch of [`PairList::merge_in_place`]: the found pairs that are new to the list.
    inserts: Vec<(u64, f64, f64)>,
    /// The grid of the builds around moved grains (None until the first, and after a full build).
    kept: Option<KeptGrid>,
}

impl NeighborList {
    pub fn new(skin: f64) -> Self {
        NeighborList {
            skin,
            ..Default::default()
        }
    }

    /// Rebuild both lists from the positions; grains with `removed[i]` are left out. The
    /// history of pairs present before and after is carried over. With `fresh`, only the grain
    /// pairs with a grain marked fresh are searched anew: the caller guarantees that every other
    /// grain has not moved since the last build, so its pairs with other such grains (and their
    /// gaps) are still those of the old list, which are kept. The result is the same list.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        x: &[f64],
        z: &[f64],
        d: &[f64],
        removed: &[bool],
        fresh: Option<&[bool]>,
        floor_x: &[f64],
        floor_d: f64,
        box_l: f64,
    ) {
        let n = x.len();
        let hl = 0.5 * box_l;
        let d_max = d.iter().cloned().fold(0.0, f64::max);
        let reach = d_max + self.skin;
        let ncols = ((box_l / reach).floor() as usize).max(1);
        let cw = box_l / ncols as f64;
        // Grains far above the others (in flight) share the top row, at most about two cells
        // per grain: a pair within reach is at most one row apart after the clamp as before it,
        // so the 3 x 3 search still finds it.
        let nrows_max = (2 * n / ncols).max(1);
        if let Some(fresh) = fresh {
            // Grain pairs, in (i, j) order, edited in place.
            let kept_fits = self
                .kept
                .as_ref()
                .is_some_and(|k| k.cell.len() == n && k.ncols == ncols && k.cw == cw);
            if !kept_fits {
                let mut k = KeptGrid::new(z, removed, ncols, cw, nrows_max);
                for i in 0..n {
                    k.place(i, x[i], z[i], removed[i]);
                }
                self.kept = Some(k);
            }
            self.build_fresh(x, z, d, removed, fresh, box_l);
            let redo = std::mem::take(&mut self.gone_list);
            self.floor_pairs(x, z, d, removed, Some(&redo), floor_x, floor_d, box_l);
            self.gone_list = redo;
            self.builds += 1;
            return;
        }
        self.kept = None;
        let nrows = self.sort_into_cells(x, z, removed, ncols, cw, nrows_max);
        // Grain pairs, in (i, j) order.
        let mut new = std::mem::take(&mut self.spare);
        new.clear();
        // The full search (no grain is known not to have moved).
        for i in 0..n {
            let cell = self.grain_cell[i];
            if cell == u32::MAX {
                continue;
            }
            self.row_buf.clear();
            let row = &mut self.row_buf;
            around(
                &self.cell_start,
                &self.cell_items,
                cell,
                ncols,
                nrows,
                |j| {
                    let ju = j as usize;
                    if ju > i {
                        let dx = min_image(x[ju] - x[i], box_l, hl);
                        let dz = z[ju] - z[i];
                        let cut = 0.5 * (d[i] + d[ju]) + self.skin;
                        if dx * dx + dz * dz < cut * cut {
                            row.push(j);
                        }
                    }
                },
            );
            self.row_buf.sort_unstable();
            self.row_buf.dedup();
            for &j in &self.row_buf {
                let ju = j as usize;
                let dx = min_image(x[ju] - x[i], box_l, hl);
                let dz = z[ju] - z[i];
                let s = 0.5 * (d[i] + d[ju]);
                new.push(i as u32, j, s, (dx * dx + dz * dz).sqrt() - s);
            }
        }
        new.carry_from(&self.pairs);
        self.spare = std::mem::replace(&mut self.pairs, new);
        self.floor_pairs(x, z, d, removed, None, floor_x, floor_d, box_l);
        self.builds += 1;
    }

    /// The counting sort of a full build: every grain not removed into its cell of a grid of
    /// `ncols` columns of width `cw` (m) and rows from the lowest grain up, at most `nrows_max`
    /// (the grains above share the top row), listed by `cell_start` / `cell_items` and
    /// `grain_cell`; returns the number of rows.
    fn sort_into_cells(
        &mut self,
        x: &[f64],
        z: &[f64],
        removed: &[bool],
        ncols: usize,
        cw: f64,
        nrows_max: usize,
    ) -> usize {
        let n = x.len();
        let mut zmin = f64::INFINITY;
        let mut zmax = f64::NEG_INFINITY;
        for i in 0..n {
            if !removed[i] {
                zmin = zmin.min(z[i]);
                zmax = zmax.max(z[i]);
            }
        }
        if !zmin.is_finite() {
            zmin = 0.0;
            zmax = 0.0;
        }
        let nrows = ((((zmax - zmin) / cw).floor() as usize) + 1).min(nrows_max);
        let ncell = ncols * nrows;
        // Counting sort of grains into cells.
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.grain_cell.clear();
        self.grain_cell.resize(n, u32::MAX);
        for i in 0..n {
            if removed[i] {
                continue;
            }
            // Truncation is the floor here: a negative quotient ends in cell 0 either way.
            let c = ((x[i] / cw) as isize).clamp(0, ncols as isize - 1) as usize;
            let r = (((z[i] - zmin) / cw) as usize).min(nrows - 1);
            let cell = r * ncols + c;
            self.grain_cell[i] = cell as u32;
            self.cell_start[cell + 1] += 1;
        }
        let mut sum = 0;
        for c in &mut self.cell_start {
            sum += *c;
            *c = sum;
        }
        self.cell_items.clear();
        self.cell_items.resize(self.cell_start[ncell] as usize, 0);
        let fill = &mut self.fill;
        fill.clear();
        fill.extend_from_slice(&self.cell_start[..ncell]);
        for i in 0..n {
            let cell = self.grain_cell[i];
            if cell != u32::MAX {
                self.cell_items[fill[cell as usize] as usize] = i as u32;
                fill[cell as usize] += 1;
            }
        }
        nrows
    }

    /// The grain pairs of a build with `fresh` grains (see `build`): the old pairs of two grains
    /// not fresh (copied in runs, history included), merged with the pairs of the fresh grains
    /// found in the kept grid (with the history of the same pair in the old list, if any);
    /// into `new`.
    #[allow(clippy::too_many_arguments)]
    fn build_fresh(
        &mut self,
        x: &[f64],
        z: &[f64],
        d: &[f64],
        removed: &[bool],
        fresh: &[bool],
        box_l: f64,
    ) {
        let n = x.len();
        let hl = 0.5 * box_l;
        // Grains whose old pairs go: fresh or removed; they take their new cells.
        let gone = &mut self.gone;
        gone.clear();
        gone.extend(fresh.iter().zip(removed).map(|(&f, &r)| f | r));
        self.gone_list.clear();
        self.gone_list
            .extend((0..n as u32).filter(|&i| gone[i as usize]));
        let grid = self.kept.as_mut().expect("the kept grid is made first");
        for &i in &self.gone_list {
            let i = i as usize;
            grid.place(i, x[i], z[i], removed[i]);
        }
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        for &i in &self.gone_list {
            let i = i as usize;
            let cell = grid.cell[i];
            if !fresh[i] || cell == u32::MAX {
                continue;
            }
            let (cells, m) = cells_around(cell, grid.ncols, grid.nrows);
            for &cc in &cells[..m] {
                for &j in &grid.items[cc] {
                    let ju = j as usize;
                    // A pair of two fresh grains is taken from its first grain only.
                    if ju == i || (fresh[ju] && ju < i) {
                        continue;
                    }
                    let (p, q) = if i < ju { (i, ju) } else { (ju, i) };
                    let dx = min_image(x[q] - x[p], box_l, hl);
                    let dz = z[q] - z[p];
                    let s = 0.5 * (d[p] + d[q]);
                    let cut = s + self.skin;
                    let r2 = dx * dx + dz * dz;
                    if r2 < cut * cut {
                        found.push((key(p as u32, q as u32), s, r2.sqrt() - s));
                    }
                }
            }
        }
        found.sort_unstable_by_key(|f| f.0);
        found.dedup_by_key(|f| f.0);
        #[cfg(debug_assertions)]
        let want = copy_merged(&self.pairs, &found, &self.gone);
        self.pairs
            .merge_in_place(&found, &self.gone, &mut self.inserts);
        #[cfg(debug_assertions)]
        assert!(
            self.pairs.same_as(&want),
            "the pair list edited in place differs from the merged copy"
        );
        self.found = found;
    }

    /// Rebuild the floor pairs, in (i, k) order, carrying the history over. With `redo` (the
    /// grains fresh or removed at a build with `fresh`, in order; see `build`) only those
    /// grains' floor pairs are searched anew: the floor does not move, so a grain that did not
    /// move keeps its floor pairs.
    #[allow(clippy::too_many_arguments)]
    fn floor_pairs(
        &mut self,
        x: &[f64],
        z: &[f64],
        d: &[f64],
        removed: &[bool],
        redo: Option<&[u32]>,
        floor_x: &[f64],
        floor_d: f64,
        box_l: f64,
    ) {
        let n = x.len();
        let hl = 0.5 * box_l;
        let mut new = std::mem::take(&mut self.spare);
        new.clear();
        let nf = floor_x.len();
        let old = &self.floor;
        let skin = self.skin;
        let row_buf = &mut self.row_buf;
        // The floor pairs of grain i, with the history of its old pairs `old[range]`.
        let mut search = |new: &mut PairList, i: usize, range: std::ops::Range<usize>| {
            let cut = 0.5 * (d[i] + floor_d) + skin;
            if nf == 0 || removed[i] || z[i] >= cut {
                return;
            }
            let spacing = box_l / nf as f64;
            let k_lo = ((x[i] - cut) / spacing - 0.5).floor() as isize;
            let k_hi = (((x[i] + cut) / spacing - 0.5).ceil() as isize).min(k_lo + nf as isize - 1);
            row_buf.clear();
            for k in k_lo..=k_hi {
                let kk = k.rem_euclid(nf as isize) as usize;
                let dx = min_image(floor_x[kk] - x[i], box_l, hl);
                if dx * dx + z[i] * z[i] < cut * cut {
                    row_buf.push(kk as u32);
                }
            }
            row_buf.sort_unstable();
            row_buf.dedup();
            for &k in row_buf.iter() {
                let dx = min_image(floor_x[k as usize] - x[i], box_l, hl);
                let s = 0.5 * (d[i] + floor_d);
                let gap = (dx * dx + z[i] * z[i]).sqrt() - s;
                match range.clone().find(|&q| old.second[q] == k) {
                    Some(q) => new.push_carried(i as u32, k, s, gap, old, q),
                    None => new.push(i as u32, k, s, gap),
                }
            }
        };
        let mut p = 0;
        match redo {
            None => {
                for i in 0..n {
                    let start = p;
                    while p < old.len() && old.first[p] as usize == i {
                        p += 1;
                    }
                    search(&mut new, i, start..p);
                }
            }
            Some(redo) => {
                // The old pairs of the other grains are copied in runs.
                for &i in redo {
                    let i = i as usize;
                    let s = p + old.first[p..].partition_point(|&a| (a as usize) < i);
                    new.extend_from(old, p..s);
                    p = s + old.first[s..].partition_point(|&a| a as usize == i);
                    search(&mut new, i, s..p);
                }
                new.extend_from(old, p..old.len());
            }
        }
        self.spare = std::mem::replace(&mut self.floor, new);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The edit in place gives the merged copy, bit for bit, whatever the pairs dropped, found
    /// again and new: none, at the ends, all, into an empty list, more new than dropped before
    /// any point and the reverse.
    #[test]
    fn the_edit_in_place_is_the_merged_copy() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 40u32;
        for case in 0..400 {
            // An old list of random pairs (i < j) with random history.
            let mut old = PairList::default();
            let density = [0.0, 0.05, 0.3, 1.0][case % 4];
            for i in 0..n {
                for j in i + 1..n {
                    if rng.random_bool(density) {
                        let k = old.len();
                        old.push(i, j, rng.random(), rng.random());
                        (old.hist[k], old.overlap[k]) = (rng.random(), rng.random());
                        (old.dashpot_force[k], old.tangential_force[k]) =
                            (rng.random(), rng.random());
                        old.roll[k] = rng.random();
                    }
                }
            }
            // Gone grains: none, one, a few, or all.
            let p_gone = [0.0, 0.03, 0.2, 1.0][(case / 4) % 4];
            let gone: Vec<bool> = (0..n).map(|_| rng.random_bool(p_gone)).collect();
            // Found: pairs with a gone grain, some listed before, some new.
            let mut found = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if (gone[i as usize] || gone[j as usize]) && rng.random_bool(0.3) {
                        found.push((key(i, j), rng.random::<f64>(), rng.random::<f64>()));
                    }
                }
            }
            let want = copy_merged(&old, &found, &gone);
            let mut got = old.clone();
            // A scratch left over from an earlier build, as in use.
            got.merge_in_place(&found, &gone, &mut vec![(1, 2.0, 3.0)]);
            assert!(got.same_as(&want), "case {case}");
        }
    }

    type Listed = (Vec<(u32, u32)>, Vec<f64>, Vec<f64>);

    fn listed(p: &PairList) -> Listed {
        (
            p.first
                .iter()
                .zip(&p.second)
                .map(|(&a, &b)| (a, b))
                .collect(),
            p.gap.clone(),
            p.hist.clone(),
        )
    }

    fn lists(nl: &NeighborList) -> (Listed, Listed) {
        (listed(&nl.pairs), listed(&nl.floor))
    }

    /// Every pair within reach, by brute force (no cell grid).
    fn brute_force(x: &[f64], z: &[f64], d: &[f64], skin: f64, l: f64) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let dx = min_image(x[j] - x[i], l, 0.5 * l);
                let dz = z[j] - z[i];
                let cut = 0.5 * (d[i] + d[j]) + skin;
                if dx * dx + dz * dz < cut * cut {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    /// A build that searches only around the grains that moved gives the lists (grain and
    /// floor pairs, gaps, history) of a full build, and both list every pair within reach,
    /// grains far above the others (sharing the grid's top row) included.
    #[test]
    fn a_build_around_moved_grains_equals_a_full_build() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (n, l) = (400, 0.01);
        let mut x: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * l).collect();
        let mut z: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 0.004).collect();
        // Grains in flight, some close to each other, high above the top row's floor.
        for (k, i) in (0..n).step_by(40).enumerate() {
            z[i] = 0.03 + 0.01 * (k / 2) as f64 + 1e-4 * (k % 2) as f64;
            x[i] = (x[i - i % 80] + 1e-4 * (k % 2) as f64).rem_euclid(l);
        }
        let d: Vec<f64> = (0..n)
            .map(|_| 160e-6 + rng.random::<f64>() * 160e-6)
            .collect();
        let removed = vec![false; n];
        let floor_x: Vec<f64> = (0..100).map(|k| (k as f64 + 0.5) * l / 100.0).collect();
        let build = |nl: &mut NeighborList, x: &[f64], z: &[f64], fresh: Option<&[bool]>| {
            nl.build(x, z, &d, &removed, fresh, &floor_x, 1e-4, l);
        };
        let mut full = NeighborList::new(40e-6);
        build(&mut full, &x, &z, None);
        // Some history to carry.
        for k in 0..full.pairs.len() {
            full.pairs.hist[k] = k as f64;
        }
        for k in 0..full.floor.len() {
            full.floor.hist[k] = -(k as f64);
        }
        assert!(!full.floor.is_empty());
        let mut inc = full.clone();
        for round in 0..5 {
            let fresh: Vec<bool> = (0..n).map(|_| rng.random::<f64>() < 0.2).collect();
            for i in (0..n).filter(|&i| fresh[i]) {
                x[i] = (x[i] + (rng.random::<f64>() - 0.5) * 4e-5).rem_euclid(l);
                z[i] += (rng.random::<f64>() - 0.5) * 4e-5;
            }
            build(&mut full, &x, &z, None);
            build(&mut inc, &x, &z, Some(&fresh));
            assert_eq!(lists(&inc), lists(&full), "round {round}");
            assert_eq!(lists(&full).0 .0, brute_force(&x, &z, &d, 40e-6, l));
            assert!(!full.pairs.is_empty());
            let high = full
                .pairs
                .first
                .iter()
                .filter(|&&a| z[a as usize] > 0.02)
                .count();
            assert!(high > 0, "a pair of grains in flight");
        }
    }
}
