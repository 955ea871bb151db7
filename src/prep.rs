//! Bed preparation without files: the random loose column of docs/model.md §4 (generation), the
//! ordered rows of §4.7, and the relaxation loop with its rest criterion. The `generate` and `relax` stages wrap these with
//! file input and output.

use crate::config::{Relax, Structure};
use crate::dem::{BedState, Floor, Grains, Simulation};
pub use crate::params::{GenerateParams, RelaxParams};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The grains of the recipe at rest above the floor, placed as `[bed] structure` says: at
/// random ([`generate_random`], the published generation) or in hexagonal rows
/// ([`generate_hexagonal`], which uses no seed).
pub fn generate(p: &GenerateParams, seed: u64) -> Result<BedState, String> {
    match p.recipe.structure {
        Structure::Random => generate_random(p, seed),
        Structure::Hexagonal => generate_hexagonal(p),
    }
}

/// Relative clearance left between grains that the hexagonal placement makes touch (the
/// diagonal neighbours, and the first row and the floor grain it rests on): far above the
/// round-off of the positions (about 1e-16), far below anything the contact law feels.
const HEXAGONAL_CLEARANCE: f64 = 1e-9;

/// The 2-D close packing of equal grains of diameter d (docs/model.md §4.7): rows of
/// n = floor(L / d) grains at the spacing a = L / n (the gap L − n d spread evenly), grain k of
/// row r at x = (k + 1/4) a in even rows and (k + 3/4) a in odd ones, so that alternate rows are
/// offset by a / 2 and each row, n grains around the period, wraps onto itself. The rows are
/// √(d² − a²/4) apart, the height at which a grain touches its two neighbours in the row below
/// (less than d √3/2 when a > d; horizontal neighbours keep the gap a − d). The first row rests
/// on the floor: at the lowest height where none of its grains overlaps a floor grain. Every
/// contact the placement makes is left open by `HEXAGONAL_CLEARANCE`. The recipe has one size
/// class whose count fills whole rows (`Config::validate`); otherwise this is an error.
pub fn generate_hexagonal(p: &GenerateParams) -> Result<BedState, String> {
    let bed = &p.recipe;
    let l = p.box_.length;
    let floor = Floor::uniform(p.box_.floor_count(), p.box_.floor_diameter, l);
    let n = bed.hexagonal_row(l);
    let total = bed.total();
    if n == 0 || total % n != 0 {
        return Err(format!(
            "bed.structure = \"hexagonal\" needs one size class whose count is a multiple of \
             floor(box.length / d) = {n}; bed.diameters = {:?}, bed.counts = {:?}",
            bed.diameters, bed.counts
        ));
    }
    let d = bed.diameters[0];
    let a = l / n as f64;
    let h = (d * d - 0.25 * a * a).sqrt() * (1.0 + HEXAGONAL_CLEARANCE);
    let x_of = |row: usize, k: usize| (k as f64 + if row % 2 == 0 { 0.25 } else { 0.75 }) * a;
    // The first row's height: the highest any of its grains must sit to clear the floor grains.
    let s = 0.5 * (d + floor.d);
    let mut z1 = 0.5 * d; // (with no floor grain in reach, the grain's bottom at z = 0)
    for k in 0..n {
        let x = x_of(0, k);
        for &xf in &floor.x {
            let mut dx = (x - xf).abs();
            if dx > 0.5 * l {
                dx = l - dx;
            }
            if dx < s {
                z1 = z1.max((s * s - dx * dx).sqrt());
            }
        }
    }
    let z1 = z1 * (1.0 + HEXAGONAL_CLEARANCE);
    let mut grains = Grains::default();
    for row in 0..total / n {
        let z = z1 + row as f64 * h;
        for k in 0..n {
            grains.push(x_of(row, k), z, 0.0, 0.0, p.gravity, d, p.mass(d));
        }
    }
    Ok(BedState {
        grains,
        floor,
        contacts: vec![],
        floor_contacts: vec![],
        t: 0.0,
        steps: 0,
    })
}

/// Random non-overlapping positions, at rest, above the floor: the grains of the recipe in a
/// random order, placed uniformly in a column of the box's width whose height gives the
/// configured area fraction, starting one floor radius above the floor centres.
pub fn generate_random(p: &GenerateParams, seed: u64) -> Result<BedState, String> {
    let bed = &p.recipe;
    let l = p.box_.length;
    let g = p.gravity;
    let floor = Floor::uniform(p.box_.floor_count(), p.box_.floor_diameter, l);
    let mut sizes: Vec<f64> = bed
        .diameters
        .iter()
        .zip(&bed.counts)
        .flat_map(|(&d, &c)| std::iter::repeat_n(d, c))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sizes.shuffle(&mut rng);
    let area: f64 = sizes
        .iter()
        .map(|d| 0.25 * std::f64::consts::PI * d * d)
        .sum();
    let z0 = 0.5 * floor.d;
    let height = area / (bed.area_fraction * l);
    let d_max = sizes.iter().cloned().fold(0.0, f64::max);
    // A grid of cells at least d_max wide for the overlap checks.
    let ncols = ((l / d_max).floor() as usize).max(1);
    let cw = l / ncols as f64;
    let nrows = ((height + d_max) / cw).ceil() as usize + 1;
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); ncols * nrows];
    let mut grains = Grains::default();
    for (n, &d) in sizes.iter().enumerate() {
        let mut placed = false;
        for _attempt in 0..100_000 {
            let x = rng.random::<f64>() * l;
            let z = z0 + 0.5 * d + rng.random::<f64>() * (height - d).max(0.0);
            let c = ((x / cw) as usize).min(ncols - 1);
            let r = (((z - z0) / cw) as usize).min(nrows - 1);
            let mut free = true;
            'search: for dr in -1isize..=1 {
                let rr = r as isize + dr;
                if rr < 0 || rr >= nrows as isize {
                    continue;
                }
                for dc in -1isize..=1 {
                    let cc = (c as isize + dc).rem_euclid(ncols as isize) as usize;
                    for &j in &cells[rr as usize * ncols + cc] {
                        let j = j as usize;
                        let mut dx = (grains.x[j] - x).abs();
                        if dx > 0.5 * l {
                            dx = l - dx;
                        }
                        let dz = grains.z[j] - z;
                        let s = 0.5 * (grains.d[j] + d);
                        if dx * dx + dz * dz < s * s {
                            free = false;
                            break 'search;
                        }
                    }
                }
            }
            // Clear of the floor grains too.
            if z < 0.5 * (d + floor.d) {
                free = false;
            }
            if free {
                cells[r * ncols + c].push(n as u32);
                grains.push(x, z, 0.0, 0.0, g, d, p.mass(d));
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(format!(
                "could not place grain {n} of {} without overlap: lower bed.area_fraction ({})",
                sizes.len(),
                bed.area_fraction
            ));
        }
    }
    Ok(BedState {
        grains,
        floor,
        contacts: vec![],
        floor_contacts: vec![],
        t: 0.0,
        steps: 0,
    })
}

/// Figures of a bed state that a person (and `inspect`) wants to see.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BedSummary {
    /// Highest point of the bed z_b (m).
    pub z_b: f64,
    pub kinetic_energy: f64,
    pub max_speed: f64,
    pub contacts: usize,
    pub floor_contacts: usize,
    pub sliding: usize,
    /// Grains touching nothing.
    pub free_grains: usize,
    /// Vertical floor force over the total weight of the grains.
    pub floor_force_over_weight: f64,
    /// Area fraction of grains between z = 0 and z_b.
    pub packing_fraction: f64,
    /// Area fraction in the bulk: between 1 mm and z_b - 1 mm.
    pub bulk_packing_fraction: f64,
}

/// Area fraction of the grain discs within the horizontal band [z_lo, z_hi] of the box.
pub fn area_fraction(g: &Grains, box_l: f64, z_lo: f64, z_hi: f64) -> f64 {
    if z_hi <= z_lo {
        return 0.0;
    }
    let mut a = 0.0;
    for i in 0..g.len() {
        let r = 0.5 * g.d[i];
        // Area of the disc between the band's lines: integrate the chord analytically.
        let seg = |h: f64| -> f64 {
            // Area of the part of the disc below height h relative to its centre.
            let h = h.clamp(-r, r);
            r * r * (h / r).asin() + h * (r * r - h * h).sqrt() + 0.5 * std::f64::consts::PI * r * r
        };
        a += seg(z_hi - g.z[i]) - seg(z_lo - g.z[i]);
    }
    a / (box_l * (z_hi - z_lo))
}

/// The shape of a bed's surface, the figures that may make two beds of one recipe splash
/// differently. The surface is the upper envelope of the grain discs, h(x) = max over grains
/// of z_i + sqrt(r_i² − (x − x_i)²), sampled at `SURFACE_SAMPLES` points across the periodic
/// box. The launch positions x0 are uniform over the box, so averages over x are averages over
/// the launches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Mean grain diameter d̄ (m).
    pub d_mean: f64,
    /// z_b, the highest grain top (m).
    pub z_b: f64,
    /// Median of h(x) (m).
    pub median: f64,
    /// Root-mean-square deviation of h(x) from its mean (m): the roughness.
    pub roughness: f64,
    /// z_b − median (m): how far the one highest grain stands above the typical surface.
    pub z_b_above_median: f64,
    /// Mean of z0 − h(x) with z0 = z_b + d̄ (m): the height a grain rises above the local
    /// surface before it is counted, on average over the launches.
    pub z0_above_surface: f64,
    /// Root-mean-square surface slope over one d̄, (h(x + d̄/2) − h(x − d̄/2)) / d̄, as an
    /// angle (deg).
    pub slope_rms: f64,
    /// Area fraction of the grains in the band [median − 3 d̄, median]: packing near the top.
    pub top_packing: f64,
}

/// Points at which [`surface`] samples h(x).
pub const SURFACE_SAMPLES: usize = 4096;

/// The surface figures of grains `g` in a periodic box of length `box_l` (m).
pub fn surface(g: &Grains, box_l: f64) -> Surface {
    let n = SURFACE_SAMPLES;
    let dx = box_l / n as f64;
    let mut h = vec![f64::NEG_INFINITY; n];
    for i in 0..g.len() {
        let r = 0.5 * g.d[i];
        let lo = ((g.x[i] - r) / dx).floor() as i64;
        let hi = ((g.x[i] + r) / dx).ceil() as i64;
        for s in lo..=hi {
            let xs = (s as f64 + 0.5) * dx;
            let u = xs - g.x[i];
            if u.abs() <= r {
                let k = s.rem_euclid(n as i64) as usize;
                h[k] = h[k].max(g.z[i] + (r * r - u * u).sqrt());
            }
        }
    }
    let d_mean = g.d.iter().sum::<f64>() / g.len().max(1) as f64;
    let z_b = (0..g.len())
        .map(|i| g.z[i] + 0.5 * g.d[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let mean = h.iter().sum::<f64>() / n as f64;
    let roughness = (h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let mut sorted = h.clone();
    sorted.sort_by(f64::total_cmp);
    let median = 0.5 * (sorted[(n - 1) / 2] + sorted[n / 2]);
    let half = ((0.5 * d_mean / dx).round() as usize).max(1);
    let slope_ms = (0..n)
        .map(|k| {
            let a = h[(k + n - half % n) % n];
            let b = h[(k + half) % n];
            (((b - a) / (2 * half) as f64 / dx).atan().to_degrees()).powi(2)
        })
        .sum::<f64>()
        / n as f64;
    Surface {
        d_mean,
        z_b,
        median,
        roughness,
        z_b_above_median: z_b - median,
        z0_above_surface: z_b + d_mean - mean,
        slope_rms: slope_ms.sqrt(),
        top_packing: area_fraction(g, box_l, median - 3.0 * d_mean, median),
    }
}

/// Summarise a running simulation's state at its last evaluation.
pub fn summarize(sim: &Simulation) -> BedSummary {
    let (ke, vmax) = sim.kinetic_and_max_speed();
    let weight: f64 = sim.grains.m.iter().sum::<f64>() * sim.params.gravity;
    let coord = sim.coordination();
    let z_b = (0..sim.grains.len())
        .map(|i| sim.grains.z[i] + 0.5 * sim.grains.d[i])
        .fold(f64::NEG_INFINITY, f64::max);
    BedSummary {
        z_b,
        kinetic_energy: ke,
        max_speed: vmax,
        contacts: sim.counts.contacts,
        floor_contacts: sim.counts.floor_contacts,
        sliding: sim.counts.sliding,
        free_grains: coord.iter().filter(|&&c| c == 0).count(),
        floor_force_over_weight: if weight > 0.0 {
            sim.floor_force / weight
        } else {
            f64::NAN
        },
        packing_fraction: area_fraction(&sim.grains, sim.params.box_l, 0.0, z_b),
        bulk_packing_fraction: area_fraction(&sim.grains, sim.params.box_l, 1e-3, z_b - 1e-3),
    }
}

/// The rest criterion of a relaxed bed (config section `relax`): every grain slower than
/// `max_speed`, the floor carrying the weight to within `max_force_imbalance` (a bed still
/// ringing after the fall fails this long after its grains are slow), and, if required, every
/// grain touching another grain or the floor (none still in flight).
pub fn at_rest(sim: &Simulation, r: &crate::config::Relax) -> bool {
    let (_, vmax) = sim.kinetic_and_max_speed();
    let weight: f64 = sim.grains.m.iter().sum::<f64>() * sim.params.gravity;
    vmax < r.max_speed
        && (sim.floor_force / weight - 1.0).abs() < r.max_force_imbalance
        && (!r.require_contact || sim.coordination().iter().all(|&c| c > 0))
}

/// Why a relaxation loop stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelaxStop {
    AtRest,
    TimeCap,
    StepLimit,
}

/// Relax until at rest by the criterion `r` (checked every `check_every` steps), the time cap,
/// or `step_limit` steps from now. `progress(sim)` is called at each check.
pub fn relax(
    sim: &mut Simulation,
    r: &Relax,
    step_limit: Option<u64>,
    mut progress: impl FnMut(&Simulation),
) -> RelaxStop {
    let start = sim.steps;
    loop {
        if sim.steps > 0 && at_rest(sim, r) {
            return RelaxStop::AtRest;
        }
        if sim.t >= r.max_time {
            return RelaxStop::TimeCap;
        }
        let mut n = r.check_every;
        if let Some(lim) = step_limit {
            let left = (start + lim).saturating_sub(sim.steps);
            if left == 0 {
                return RelaxStop::StepLimit;
            }
            n = n.min(left);
        }
        sim.run(n);
        progress(sim);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One row of touching discs of radius r on z = r: h(x) = r + sqrt(r² − u²) over each
    /// disc, u uniform on [−r, r], so mean r (1 + π/4), median r (1 + √3/2), variance
    /// r² (2/3 − π²/16); the slope over one diameter compares two points one period apart: 0.
    #[test]
    fn surface_of_one_row_of_touching_discs_is_the_analytic_one() {
        // 64 discs: one diameter is exactly 64 samples, so the slope window is one period.
        let (n, d) = (64usize, 256e-6);
        let r = 0.5 * d;
        let box_l = n as f64 * d;
        let mut g = Grains::default();
        for i in 0..n {
            g.push((i as f64 + 0.5) * d, r, 0.0, 0.0, 9.81, d, 1e-9);
        }
        let s = surface(&g, box_l);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let mean = r * (1.0 + std::f64::consts::FRAC_PI_4);
        assert_eq!(s.z_b, d);
        assert!(rel(s.median, r * (1.0 + 0.75f64.sqrt())) < 1e-3, "{s:?}");
        let var = r * r * (2.0 / 3.0 - std::f64::consts::PI.powi(2) / 16.0);
        assert!(rel(s.roughness, var.sqrt()) < 1e-2, "{s:?}");
        assert!(rel(s.z0_above_surface, 2.0 * d - mean) < 1e-3, "{s:?}");
        assert!(rel(s.z_b_above_median, d - s.median) < 1e-12);
        assert!(s.slope_rms < 1e-9, "{s:?}");
        // The band [median − 3 d, median] holds the row's discs below the median line: the
        // row's area fraction over the band's own height.
        let expect = area_fraction(&g, box_l, s.median - 3.0 * s.d_mean, s.median);
        assert_eq!(s.top_packing, expect);
        assert!(s.top_packing > 0.2 && s.top_packing < 0.3, "{s:?}");
    }
}
