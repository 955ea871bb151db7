//! The sweep before it runs: the canonical order of its injections, their value-derived seeds
//! and launch positions, and the bed renumbered as injections simulate it.

use super::*;

/// One injection of the sweep, before it runs: where it sits in the canonical order
/// (speed, angle, k ascending by value) and its launch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedInjection {
    /// Position in the canonical order, 0..total.
    pub index: u64,
    /// Cell index: speed position x number of angles + angle position (sorted values).
    pub cell: u64,
    pub k: u64,
    pub speed: f64,
    pub angle: f64,
    pub seed: u64,
    pub x0: f64,
}

impl PlannedInjection {
    /// Its launch, counted in `mode`.
    pub fn launch(&self, mode: SweepMode) -> Launch {
        Launch {
            speed: self.speed,
            angle_deg: self.angle,
            x0: self.x0,
            mode,
        }
    }
}

/// Every injection of `sweep` in canonical order (speeds and angles sorted by value).
pub fn plan(sweep: &SweepPlan) -> Vec<PlannedInjection> {
    let box_l = sweep.box_length;
    let mut speeds = sweep.speeds.clone();
    speeds.sort_by(f64::total_cmp);
    let mut angles = sweep.angles.clone();
    angles.sort_by(f64::total_cmp);
    let mut out = Vec::new();
    for (si, &speed) in speeds.iter().enumerate() {
        for (ai, &angle) in angles.iter().enumerate() {
            for k in 0..sweep.injections_per_cell {
                let seed = injection_seed(sweep.seed, speed, angle, k);
                out.push(PlannedInjection {
                    index: out.len() as u64,
                    cell: (si * angles.len() + ai) as u64,
                    k,
                    speed,
                    angle,
                    seed,
                    x0: launch_x(seed, box_l),
                });
            }
        }
    }
    out
}

/// The seed of injection k of cell (speed, angle) under `master`: the first 8 bytes
/// (little-endian) of SHA-256(master, speed bits, angle bits, k), all little-endian u64.
pub fn injection_seed(master: u64, speed: f64, angle_deg: f64, k: u64) -> u64 {
    let mut h = Sha256::new();
    h.update(master.to_le_bytes());
    h.update(speed.to_bits().to_le_bytes());
    h.update(angle_deg.to_bits().to_le_bytes());
    h.update(k.to_le_bytes());
    let d = h.finalize();
    u64::from_le_bytes(d[..8].try_into().expect("8 bytes"))
}

/// The launch position x0 = R, R uniform on [0, L), of the injection with `seed`.
pub fn launch_x(seed: u64, box_l: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.random::<f64>() * box_l
}

/// The bed as injections simulate it: its grains renumbered in spatial order (columns one
/// mean diameter d̄ wide, by height within a column), so that neighbours in space are
/// neighbours in memory; with the bed index of each simulated grain.
pub fn in_spatial_order(bed: &BedState) -> (BedState, Vec<u32>) {
    let order = bed.spatial_order(D_MEAN);
    (bed.permuted(&order), order)
}
