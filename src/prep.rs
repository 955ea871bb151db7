//! Bed preparation without files: the random loose column of docs/model.md §4 (generation) and the
//! relaxation loop with its rest criterion. The `generate` and `relax` stages wrap these with
//! file input and output.

use crate::config::Config;
use crate::dem::{BedState, Floor, Grains, Simulation};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random non-overlapping positions, at rest, above the floor: the grains of the recipe in a
/// random order, placed uniformly in a column of the box's width whose height gives the
/// configured area fraction, starting one floor radius above the floor centres.
pub fn generate(cfg: &Config, seed: u64) -> Result<BedState, String> {
    let bed = &cfg.bed;
    let l = cfg.box_.length;
    let g = cfg.material.gravity;
    let floor = Floor::uniform(cfg.box_.floor_count(), cfg.box_.floor_diameter, l);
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
                grains.push(x, z, 0.0, 0.0, g, d, cfg.mass(d));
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

/// Summarise a running simulation's state at its last evaluation.
pub fn summarize(sim: &Simulation) -> BedSummary {
    let (ke, vmax) = sim.kinetic_and_max_speed();
    let weight: f64 = sim.g.m.iter().sum::<f64>() * sim.p.gravity;
    let coord = sim.coordination();
    let z_b = (0..sim.g.len())
        .map(|i| sim.g.z[i] + 0.5 * sim.g.d[i])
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
        packing_fraction: area_fraction(&sim.g, sim.p.box_l, 0.0, z_b),
        bulk_packing_fraction: area_fraction(&sim.g, sim.p.box_l, 1e-3, z_b - 1e-3),
    }
}

/// The rest criterion of a relaxed bed (config section `relax`): every grain slower than
/// `max_speed`, the floor carrying the weight to within `max_force_imbalance` (a bed still
/// ringing after the fall fails this long after its grains are slow), and, if required, every
/// grain touching another grain or the floor (none still in flight).
pub fn at_rest(sim: &Simulation, r: &crate::config::Relax) -> bool {
    let (_, vmax) = sim.kinetic_and_max_speed();
    let weight: f64 = sim.g.m.iter().sum::<f64>() * sim.p.gravity;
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

/// Relax until at rest by the config's criterion (checked every `check_every` steps), the time
/// cap, or `step_limit` steps from now. `progress(sim)` is called at each check.
pub fn relax(
    sim: &mut Simulation,
    cfg: &Config,
    step_limit: Option<u64>,
    mut progress: impl FnMut(&Simulation),
) -> RelaxStop {
    let r = &cfg.relax;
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
