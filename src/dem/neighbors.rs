//! Neighbour search: a cell grid builds a Verlet half list of grain pairs (i < j) within their
//! contact distance plus a skin; the list is rebuilt only when some grain has moved more than
//! half the skin since the last build. Each pair slot carries that contact's tangential history,
//! so the hot loop touches no map. Pairs are kept sorted by (i, j): the order in which forces are
//! summed is then a function of the state alone, never of when the list was last rebuilt, which
//! is what makes a run resumed from a saved bed bit-identical to an uninterrupted one.

use super::grains::Contact;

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

/// The Verlet half list with per-pair tangential history.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Extra distance beyond contact (m) within which a pair is listed.
    pub skin: f64,
    /// First grain of each pair.
    pub pi: Vec<u32>,
    /// Second grain of each pair (pi < pj).
    pub pj: Vec<u32>,
    /// Contact distance (d_i + d_j) / 2 of each pair (m).
    pub rsum: Vec<f64>,
    /// Tangential spring elongation delta_t of each pair (m); zero for pairs not in contact.
    pub hist: Vec<f64>,
    /// Positions at the last build.
    x_ref: Vec<f64>,
    z_ref: Vec<f64>,
    /// Number of builds so far.
    pub builds: u64,
    // Scratch for the cell sort.
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    grain_cell: Vec<u32>,
    row_buf: Vec<u32>,
}

impl NeighborList {
    pub fn new(skin: f64) -> Self {
        NeighborList {
            skin,
            ..Default::default()
        }
    }

    /// True when some listed grain has moved more than half the skin since the last build (or
    /// the list was never built).
    pub fn needs_rebuild(&self, x: &[f64], z: &[f64], box_l: f64) -> bool {
        if self.x_ref.len() != x.len() {
            return true;
        }
        let lim2 = 0.25 * self.skin * self.skin;
        let hl = 0.5 * box_l;
        x.iter()
            .zip(z)
            .zip(self.x_ref.iter().zip(&self.z_ref))
            .any(|((&x, &z), (&x0, &z0))| {
                let dx = min_image(x - x0, box_l, hl);
                let dz = z - z0;
                dx * dx + dz * dz > lim2
            })
    }

    /// Rebuild the list from the positions; grains with `removed[i]` are left out. The history
    /// of pairs present before and after is carried over.
    pub fn build(&mut self, x: &[f64], z: &[f64], d: &[f64], removed: &[bool], box_l: f64) {
        let n = x.len();
        let hl = 0.5 * box_l;
        let d_max = d.iter().cloned().fold(0.0, f64::max);
        let reach = d_max + self.skin;
        let ncols = ((box_l / reach).floor() as usize).max(1);
        let cw = box_l / ncols as f64;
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
        let nrows = (((zmax - zmin) / cw).floor() as usize) + 1;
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
            let c = ((x[i] / cw).floor() as isize).clamp(0, ncols as isize - 1) as usize;
            let r = (((z[i] - zmin) / cw).floor() as usize).min(nrows - 1);
            let cell = r * ncols + c;
            self.grain_cell[i] = cell as u32;
            self.cell_start[cell + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(self.cell_start[ncell] as usize, 0);
        let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
        for i in 0..n {
            let cell = self.grain_cell[i];
            if cell != u32::MAX {
                self.cell_items[fill[cell as usize] as usize] = i as u32;
                fill[cell as usize] += 1;
            }
        }
        // Pairs, in (i, j) order.
        let mut pi = Vec::with_capacity(self.pi.len() + 64);
        let mut pj = Vec::with_capacity(self.pj.len() + 64);
        let mut rsum = Vec::with_capacity(self.rsum.len() + 64);
        for i in 0..n {
            let cell = self.grain_cell[i];
            if cell == u32::MAX {
                continue;
            }
            let (r0, c0) = ((cell as usize) / ncols, (cell as usize) % ncols);
            self.row_buf.clear();
            for dr in -1isize..=1 {
                let r = r0 as isize + dr;
                if r < 0 || r >= nrows as isize {
                    continue;
                }
                for dc in -1isize..=1 {
                    let c = (c0 as isize + dc).rem_euclid(ncols as isize) as usize;
                    let cc = r as usize * ncols + c;
                    let (a, b) = (
                        self.cell_start[cc] as usize,
                        self.cell_start[cc + 1] as usize,
                    );
                    for &j in &self.cell_items[a..b] {
                        let ju = j as usize;
                        if ju <= i {
                            continue;
                        }
                        let dx = min_image(x[ju] - x[i], box_l, hl);
                        let dz = z[ju] - z[i];
                        let cut = 0.5 * (d[i] + d[ju]) + self.skin;
                        if dx * dx + dz * dz < cut * cut {
                            self.row_buf.push(j);
                        }
                    }
                }
            }
            self.row_buf.sort_unstable();
            self.row_buf.dedup();
            for &j in &self.row_buf {
                pi.push(i as u32);
                pj.push(j);
                rsum.push(0.5 * (d[i] + d[j as usize]));
            }
        }
        // Carry the history over by a merge of the two sorted lists.
        let mut hist = vec![0.0; pi.len()];
        let mut k_old = 0;
        for k in 0..pi.len() {
            let key = ((pi[k] as u64) << 32) | pj[k] as u64;
            while k_old < self.pi.len()
                && (((self.pi[k_old] as u64) << 32) | self.pj[k_old] as u64) < key
            {
                k_old += 1;
            }
            if k_old < self.pi.len() && self.pi[k_old] == pi[k] && self.pj[k_old] == pj[k] {
                hist[k] = self.hist[k_old];
            }
        }
        self.pi = pi;
        self.pj = pj;
        self.rsum = rsum;
        self.hist = hist;
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.z_ref.clear();
        self.z_ref.extend_from_slice(z);
        self.builds += 1;
    }

    /// Load a contact history (sorted by (i, j)) into the listed pairs. Returns the contacts
    /// that are not in the list (an inconsistent history).
    pub fn load_history(&mut self, contacts: &[Contact]) -> Vec<Contact> {
        let mut missing = Vec::new();
        let mut k = 0;
        for c in contacts {
            let key = ((c.i as u64) << 32) | c.j as u64;
            while k < self.pi.len() && (((self.pi[k] as u64) << 32) | self.pj[k] as u64) < key {
                k += 1;
            }
            if k < self.pi.len() && self.pi[k] == c.i && self.pj[k] == c.j {
                self.hist[k] = c.delta_t;
            } else {
                missing.push(*c);
            }
        }
        missing
    }

    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.pi.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pi.is_empty()
    }
}
