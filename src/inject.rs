//! One injection (docs/model.md §5), engine-side and without files: a grain of diameter d_bar is
//! shot into a clone of a prepared bed, and every grain that comes up through the height
//! z0 = z_b + d_bar is recorded once, at its crossing. Also the seed derivation of the sweep
//! (docs/model.md §6): each injection's x0 comes from a generator seeded by its *values*
//! (master seed, speed, angle, k), never by its position in a list, a thread or a shard.
//!
//! # Crossing rule
//! After every step, a grain i not yet recorded is recorded when z_prev < z0 <= z_now and
//! v_z > 0. The incident grain counts (as the rebound) only after its first contact, detected
//! as an acceleration other than free fall (0, -g) after a step. In single-impact mode a
//! recorded grain leaves the simulation at once ([`Simulation::remove`]).
//!
//! With several ejection heights (`sweep.heights`, units of d_bar above z_b), each height has
//! its own z0 and its own record of every grain; the first listed height is the primary one
//! ([`InjectionResult::ejecta`]; the others in [`InjectionResult::other_heights`]), the one a
//! grain leaves at in single-impact mode. The stopping rule, the freeze and the free-flight skip
//! use the lowest z0. The launch is at z_b + d_bar whatever the heights.
//!
//! # Lift-off
//! A grain is in contact after a step when its acceleration is not free fall (the test above).
//! Its lift-off is the end of the last step in which it went from contact to no contact before
//! its crossing: [`Ejectum::lift_t`], [`Ejectum::lift_vx`], [`Ejectum::lift_vz`] (from there on
//! it flies a parabola to z0). A grain still in contact as it crosses lifts off at the crossing
//! (the lift-off values equal the crossing's); a grain never in contact since the launch lifts
//! off at the launch. Each record also carries the time since the incident grain's first
//! contact ([`Ejectum::t_contact`]).
//!
//! # Stopping rule
//! Checked every [`CHECK_EVERY`] steps; the injection ends ("settled") when all of these hold
//! for the grains still in the simulation:
//! 1. no grain can still reach z0 ballistically: z + max(v_z, 0)^2 / (2 g) < z0;
//! 2. with `airborne = "below-z0"` (the default), every grain that has been at or above z0
//!    since the launch touches another grain or the floor: the incident grain and, in study
//!    mode, every recorded grain must have landed, while hops inside the bed's surface (grains
//!    that never reached z0, carrying energy they got from the bed) may still be in the air;
//!    with `airborne = "none"`, every grain touches another grain or the floor;
//! 3. the grains' kinetic energy is below `energy_fraction` x the incident kinetic energy.
//!
//! A grain that cannot reach z0 in free flight (1) could only be lifted by a collision, and (3)
//! bounds the energy left for one; a grain coming down from above z0 (2) is a new impact and is
//! waited for. Otherwise the injection stops at the hard cap `max_time` of physical time
//! ("time cap", counted separately). `splash check-stop` validates the rule: it runs injections
//! far past the stop and counts what came up to z0 after it, for this rule and its variants.

use crate::config::{Airborne, Config, Sweep, SweepMode};
use crate::dem::{BedState, SimParams, Simulation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Diameter of the incident grain (m): the recipe's mean, 240 um.
pub const D_INCIDENT: f64 = 240e-6;

/// Steps between two checks of the stopping rule.
pub const CHECK_EVERY: u64 = 100;

/// Why an injection stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The stopping rule of the module doc held.
    Settled,
    /// The hard cap `sweep.max_time` was reached first.
    TimeCap,
}

impl StopReason {
    /// Stored code: 0 settled, 1 time cap.
    pub fn code(self) -> u8 {
        match self {
            StopReason::Settled => 0,
            StopReason::TimeCap => 1,
        }
    }

    pub fn from_code(c: u8) -> Option<StopReason> {
        match c {
            0 => Some(StopReason::Settled),
            1 => Some(StopReason::TimeCap),
            _ => None,
        }
    }
}

/// One grain recorded at its upward crossing of z0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ejectum {
    /// Index of the grain in the injection's simulation (the incident grain is the last one).
    pub grain: u32,
    /// Diameter (m) and mass (kg).
    pub d: f64,
    pub m: f64,
    /// The incident grain coming back up.
    pub is_rebound: bool,
    /// Velocity at the crossing (m/s), speed (m/s), angle atan2(v_z, v_x) (degrees, 0..180).
    pub vx: f64,
    pub vz: f64,
    pub speed: f64,
    pub angle: f64,
    /// Time since launch (s) and horizontal position (m) at the crossing.
    pub t: f64,
    pub x: f64,
    /// Recorded after the incident grain's rebound crossing (always false for the rebound).
    pub after_rebound: bool,
    /// Which of `sweep.heights` this is the crossing of (0: the primary height).
    pub height_index: u32,
    /// Time since launch (s) and velocity (m/s) at lift-off (module doc).
    pub lift_t: f64,
    pub lift_vx: f64,
    pub lift_vz: f64,
    /// Time of the crossing since the incident grain's first contact (s; NaN if it never
    /// touched).
    pub t_contact: f64,
}

/// What one injection produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InjectionResult {
    /// Impact speed (m/s), angle (degrees below horizontal), launch position (m).
    pub speed: f64,
    pub angle: f64,
    pub x0: f64,
    /// Grains recorded at the primary height, in order of recording (the rebound among them if
    /// it happened).
    pub ejecta: Vec<Ejectum>,
    /// The records at the other listed heights, in order of recording (empty with one height).
    pub other_heights: Vec<Ejectum>,
    /// Time since launch of the incident grain's first contact (s; NaN if it never touched).
    pub first_contact: f64,
    /// Physical time (s) and steps from launch to the stop.
    pub duration: f64,
    pub steps: u64,
    pub stop: StopReason,
}

impl InjectionResult {
    /// Number of bed grains recorded (the rebound excluded).
    pub fn n_bed_ejecta(&self) -> u64 {
        self.ejecta.iter().filter(|e| !e.is_rebound).count() as u64
    }

    pub fn rebound(&self) -> Option<&Ejectum> {
        self.ejecta.iter().find(|e| e.is_rebound)
    }

    /// The records at height `k` of the sweep's list (0: the primary height, `ejecta`).
    pub fn at_height(&self, k: u32) -> Vec<&Ejectum> {
        if k == 0 {
            self.ejecta.iter().collect()
        } else {
            self.other_heights
                .iter()
                .filter(|e| e.height_index == k)
                .collect()
        }
    }

    /// Total kinetic energy of the bed ejecta at their crossings (J; the rebound excluded).
    pub fn ejecta_energy(&self) -> f64 {
        self.ejecta
            .iter()
            .filter(|e| !e.is_rebound)
            .map(|e| 0.5 * e.m * e.speed * e.speed)
            // A fold from +0: `sum` of no ejecta gives -0.0.
            .fold(0.0, |a, b| a + b)
    }
}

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

/// Every injection of `sweep` in canonical order (speeds and angles sorted by value).
pub fn plan(sweep: &Sweep, box_l: f64) -> Vec<PlannedInjection> {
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

/// A finished injection with its place in the sweep: the unit of the resume journal and of
/// the rows of an ejecta file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InjectionRecord {
    pub index: u64,
    pub cell: u64,
    pub k: u64,
    pub seed: u64,
    pub result: InjectionResult,
}

/// A value and its standard error.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    pub mean: f64,
    pub se: f64,
}

/// Bit for bit: an estimate read back from a file equals the one written, NaN included.
impl PartialEq for Estimate {
    fn eq(&self, o: &Estimate) -> bool {
        self.mean.to_bits() == o.mean.to_bits() && self.se.to_bits() == o.se.to_bits()
    }
}

impl Estimate {
    /// Mean and standard error of the mean of independent values (NaN when empty; the error is
    /// NaN for a single value).
    pub fn of(values: &[f64]) -> Estimate {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        Estimate {
            mean,
            se: (var / n).sqrt(),
        }
    }

    /// A ratio of sums over clusters, sum(y_k) / sum(n_k), with the standard error of the
    /// ratio estimator: the ejecta of one injection are not independent of each other.
    pub fn ratio(y: &[f64], n: &[f64]) -> Estimate {
        let k = y.len() as f64;
        let (sy, sn) = (y.iter().sum::<f64>(), n.iter().sum::<f64>());
        let mean = sy / sn;
        let nbar = sn / k;
        let var = y
            .iter()
            .zip(n)
            .map(|(yk, nk)| ((yk - mean * nk) / nbar).powi(2))
            .sum::<f64>()
            / (k * (k - 1.0));
        Estimate {
            mean,
            se: var.sqrt(),
        }
    }
}

/// The splash function of one (speed, angle) cell, each figure with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellSummary {
    pub speed: f64,
    pub angle: f64,
    pub injections: u64,
    /// Bed ejecta per injection.
    pub bed_ejecta: Estimate,
    /// Fraction of injections with a rebound.
    pub rebound_probability: Estimate,
    /// Rebound speed over impact speed, over the injections with a rebound (m/s per m/s).
    pub restitution: Estimate,
    /// Mean speed of the bed ejecta (m/s), a ratio over injections.
    pub ejecta_speed: Estimate,
    /// Mass of the bed ejecta per injection (kg).
    pub ejected_mass: Estimate,
}

/// Per-cell splash-function summary of finished injections, in canonical order.
pub fn cell_summary(records: &[InjectionRecord]) -> Vec<CellSummary> {
    let mut cells: Vec<CellSummary> = Vec::new();
    let mut start = 0;
    while start < records.len() {
        let cell = records[start].cell;
        let end = start
            + records[start..]
                .iter()
                .take_while(|r| r.cell == cell)
                .count();
        let rs = &records[start..end];
        let r0 = &rs[0].result;
        let bed: Vec<f64> = rs.iter().map(|r| r.result.n_bed_ejecta() as f64).collect();
        let reb: Vec<f64> = rs
            .iter()
            .map(|r| r.result.rebound().is_some() as u8 as f64)
            .collect();
        let rest: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.result.rebound().map(|e| e.speed / r.result.speed))
            .collect();
        // Per injection, the sum of a quantity over its bed ejecta.
        let bed_sum = |q: fn(&Ejectum) -> f64| -> Vec<f64> {
            rs.iter()
                .map(|r| {
                    r.result
                        .ejecta
                        .iter()
                        .filter(|e| !e.is_rebound)
                        .map(q)
                        // A fold from +0: `sum` of no ejecta gives -0.0.
                        .fold(0.0, |a, b| a + b)
                })
                .collect()
        };
        let speed_sums = bed_sum(|e| e.speed);
        let mass = bed_sum(|e| e.m);
        let p = Estimate::of(&reb);
        cells.push(CellSummary {
            speed: r0.speed,
            angle: r0.angle,
            injections: rs.len() as u64,
            bed_ejecta: Estimate::of(&bed),
            // Binomial error of a proportion.
            rebound_probability: Estimate {
                mean: p.mean,
                se: (p.mean * (1.0 - p.mean) / rs.len() as f64).sqrt(),
            },
            restitution: Estimate::of(&rest),
            ejecta_speed: Estimate::ratio(&speed_sums, &bed),
            ejected_mass: Estimate::of(&mass),
        });
        start = end;
    }
    cells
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
/// incident-grain diameter wide, by height within a column), so that neighbours in space are
/// neighbours in memory; with the bed index of each simulated grain.
pub fn in_spatial_order(bed: &BedState) -> (BedState, Vec<u32>) {
    let order = bed.spatial_order(D_INCIDENT);
    (bed.permuted(&order), order)
}

/// An injection in progress: the simulation of bed + incident grain and the crossing
/// bookkeeping of the module doc. [`inject`] steps it under the stopping rule; [`probe_stop`]
/// steps it past the rule's stop to check what the rule would have missed.
struct Injection {
    sim: Simulation,
    mode: SweepMode,
    inc: usize,
    /// The lowest of the heights' z0 (m): the stopping rule's, the freeze's, the skip's.
    z0: f64,
    /// z0 of each listed height (m), the primary first.
    z0s: Vec<f64>,
    e_inc: f64,
    t_start: f64,
    s_start: u64,
    /// Per height, grain at or above its z0 after the last step: a grain crossed z0 upward in a
    /// step when this changes from false to true (z_prev < z0 <= z_now).
    up: Vec<Vec<bool>>,
    /// Per height, grain recorded there.
    recorded: Vec<Vec<bool>>,
    /// Grain has been at or above the lowest z0 since the launch (the incident grain from the
    /// start).
    above: Vec<bool>,
    /// Grain in contact after the last step (acceleration other than free fall).
    contact: Vec<bool>,
    /// Time since launch and velocity at each grain's last lift-off (module doc).
    lift: Vec<(f64, f64, f64)>,
    touched: bool,
    first_contact: f64,
    rebound_done: bool,
    ejecta: Vec<Ejectum>,
    other: Vec<Ejectum>,
    /// 0, 1, ..., n - 1.
    all_grains: Vec<u32>,
    /// The bed's index of each simulated grain (the bed is simulated in spatial order).
    bed_index: Vec<u32>,
}

impl Injection {
    fn new(
        params: &SimParams,
        bed: &BedState,
        cfg: &Config,
        speed: f64,
        angle_deg: f64,
        x0: f64,
        mode: SweepMode,
    ) -> Result<Injection, String> {
        let g = params.gravity;
        let z_top = bed.z_top();
        let z_launch = z_top + D_INCIDENT;
        let z0s: Vec<f64> = cfg
            .sweep
            .heights
            .iter()
            .map(|&h| z_top + h * D_INCIDENT)
            .collect();
        let z0 = z0s.iter().copied().fold(f64::INFINITY, f64::min);
        let th = angle_deg.to_radians();
        let (vx, vz) = (speed * libm::cos(th), -speed * libm::sin(th));
        let m_inc = cfg.mass(D_INCIDENT);
        // Simulated in spatial order (faster); records name the grains by their bed index.
        let (mut state, mut bed_index) = in_spatial_order(bed);
        state
            .grains
            .push(x0, z_launch, vx, vz, g, D_INCIDENT, m_inc);
        let inc = state.grains.len() - 1;
        bed_index.push(inc as u32);
        let mut sim = Simulation::new(*params, state)?;
        if cfg.sweep.active_set {
            sim.enable_active_set(cfg.active_set_params());
        }
        let n = sim.g.len();
        let up: Vec<Vec<bool>> = z0s
            .iter()
            .map(|&z0| sim.g.z.iter().map(|&z| z >= z0).collect())
            .collect();
        let grav = sim.p.gravity;
        let contact: Vec<bool> = (0..n)
            .map(|i| sim.g.ax[i] != 0.0 || sim.g.az[i] != -grav)
            .collect();
        let lift: Vec<(f64, f64, f64)> = (0..n).map(|i| (0.0, sim.g.vx[i], sim.g.vz[i])).collect();
        Ok(Injection {
            mode,
            inc,
            z0,
            e_inc: 0.5 * m_inc * speed * speed,
            t_start: sim.t,
            s_start: sim.steps,
            recorded: vec![vec![false; n]; z0s.len()],
            above: sim.g.z.iter().map(|&z| z >= z0).collect(),
            up,
            z0s,
            contact,
            lift,
            touched: false,
            first_contact: f64::NAN,
            rebound_done: false,
            ejecta: Vec::new(),
            other: Vec::new(),
            all_grains: (0..n as u32).collect(),
            bed_index,
            sim,
        })
    }

    /// Physical time (s) and steps since launch.
    fn elapsed(&self) -> f64 {
        self.sim.t - self.t_start
    }

    fn steps(&self) -> u64 {
        self.sim.steps - self.s_start
    }

    /// One time step, the lift-offs and the crossings it made.
    fn step(&mut self) {
        let sim = &mut self.sim;
        let inc = self.inc;
        sim.step();
        let grav = sim.p.gravity;
        if !self.touched && (sim.g.ax[inc] != 0.0 || sim.g.az[inc] != -grav) {
            self.touched = true;
            self.first_contact = sim.t - self.t_start;
        }
        // Lift-offs: grains whose contact state changed in this step (few in any step).
        let t_now = sim.t - self.t_start;
        let update = |i: usize, contact: &mut [bool], lift: &mut [(f64, f64, f64)]| {
            let now = sim.g.ax[i] != 0.0 || sim.g.az[i] != -grav;
            if contact[i] && !now {
                lift[i] = (t_now, sim.g.vx[i], sim.g.vz[i]);
            }
            contact[i] = now;
        };
        match sim.awake() {
            Some(awake) => {
                for &i in awake {
                    update(i as usize, &mut self.contact, &mut self.lift);
                }
            }
            None => {
                // Every grain moved: packed passes over blocks of grains find the few blocks
                // where a grain's contact state changed.
                const BLOCK: usize = 32;
                let n = sim.g.len();
                let (ax, az) = (&sim.g.ax[..n], &sim.g.az[..n]);
                for start in (0..n).step_by(BLOCK) {
                    let end = (start + BLOCK).min(n);
                    let changed = ax[start..end]
                        .iter()
                        .zip(&az[start..end])
                        .zip(&self.contact[start..end])
                        .fold(false, |ch, ((&ax, &az), &c)| {
                            ch | (((ax != 0.0) | (az != -grav)) != c)
                        });
                    if changed {
                        for i in start..end {
                            update(i, &mut self.contact, &mut self.lift);
                        }
                    }
                }
            }
        }
        let moved: &[u32] = sim.awake().unwrap_or(&self.all_grains);
        let mut leaving = Vec::new();
        for h in 0..self.z0s.len() {
            let z0 = self.z0s[h];
            // Only a grain that went to the other side of z0 in this step can have crossed it
            // upward; in most steps none did. Every grain moved: a packed pass finds whether
            // any did.
            if sim.awake().is_none() {
                let n = sim.g.z.len();
                let (z, up) = (&sim.g.z[..n], &self.up[h][..n]);
                let changed = z
                    .iter()
                    .zip(up)
                    .fold(false, |c, (&z, &u)| c | ((z >= z0) != u));
                if !changed {
                    continue;
                }
            }
            // Only the grains that moved in this step can have crossed z0.
            for &i in moved {
                let i = i as usize;
                let up = sim.g.z[i] >= z0;
                if up == self.up[h][i] {
                    continue;
                }
                self.up[h][i] = up;
                if !up {
                    continue;
                }
                if z0 == self.z0 {
                    self.above[i] = true;
                }
                if self.recorded[h][i] || sim.removed[i] || sim.g.vz[i] <= 0.0 {
                    continue;
                }
                let is_rebound = i == inc;
                if is_rebound && !self.touched {
                    continue;
                }
                self.recorded[h][i] = true;
                let (vx, vz) = (sim.g.vx[i], sim.g.vz[i]);
                let t = sim.t - self.t_start;
                let (lift_t, lift_vx, lift_vz) = if self.contact[i] {
                    (t, vx, vz)
                } else {
                    self.lift[i]
                };
                let e = Ejectum {
                    grain: self.bed_index[i],
                    d: sim.g.d[i],
                    m: sim.g.m[i],
                    is_rebound,
                    vx,
                    vz,
                    speed: (vx * vx + vz * vz).sqrt(),
                    angle: libm::atan2(vz, vx).to_degrees(),
                    t,
                    x: sim.g.x[i],
                    after_rebound: self.rebound_done,
                    height_index: h as u32,
                    lift_t,
                    lift_vx,
                    lift_vz,
                    t_contact: t - self.first_contact,
                };
                if h > 0 {
                    self.other.push(e);
                    continue;
                }
                self.ejecta.push(e);
                if is_rebound {
                    self.rebound_done = true;
                }
                if self.mode == SweepMode::SingleImpact {
                    leaving.push(i);
                }
            }
        }
        for i in leaving {
            sim.remove(i);
        }
    }

    fn finish(self, speed: f64, angle: f64, x0: f64, stop: StopReason) -> InjectionResult {
        InjectionResult {
            speed,
            angle,
            x0,
            duration: self.elapsed(),
            steps: self.steps(),
            ejecta: self.ejecta,
            other_heights: self.other,
            first_contact: self.first_contact,
            stop,
        }
    }
}

/// Run one injection into a clone of `bed` (see the module doc for the rules).
pub fn inject(
    params: &SimParams,
    bed: &BedState,
    cfg: &Config,
    speed: f64,
    angle_deg: f64,
    x0: f64,
    mode: SweepMode,
) -> Result<InjectionResult, String> {
    let mut run = Injection::new(params, bed, cfg, speed, angle_deg, x0, mode)?;
    let ke_max = run.e_inc * cfg.sweep.energy_fraction;
    let stop = loop {
        run.step();
        if run.steps() % CHECK_EVERY == 0 {
            if run.elapsed() >= cfg.sweep.max_time {
                break StopReason::TimeCap;
            }
            if run.stop_holds(ke_max, cfg.sweep.airborne) {
                break StopReason::Settled;
            }
            if cfg.sweep.free_flight {
                let left = cfg.sweep.max_time - run.elapsed();
                if let Some((flying, n)) =
                    free_flight_plan(&run.sim, cfg, &run.z0s, &run.recorded, left)
                {
                    run.sim.skip_free_flight(&flying, n);
                    // Nothing unrecorded reached its z0 meanwhile (see `free_flight_plan`).
                    for &i in &flying {
                        for (h, &z0) in run.z0s.iter().enumerate() {
                            run.up[h][i] = run.sim.g.z[i] >= z0;
                        }
                        run.above[i] |= run.sim.g.z[i] >= run.z0;
                    }
                }
            }
        }
    };
    Ok(run.finish(speed, angle_deg, x0, stop))
}

/// A variant of the stopping rule checked by [`probe_stop`]: condition 1 of the module doc,
/// kinetic energy below `energy_fraction` x the incident energy, and condition 2 with
/// `airborne` (`None` for no condition 2 at all: any grain may fly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopVariant {
    pub energy_fraction: f64,
    pub airborne: Option<Airborne>,
}

/// When a variant of the rule would have stopped an injection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VariantStop {
    pub variant: StopVariant,
    /// Time (s) and steps since launch of the first check at which the variant held; None if
    /// it never held within the probe.
    pub t: Option<f64>,
    pub steps: Option<u64>,
}

/// The result of [`probe_stop`]: the injection run past the stop of the config's rule, and
/// when each variant would have stopped it.
#[derive(Clone, Debug, PartialEq)]
pub struct StopProbe {
    /// Everything recorded up to the end of the probe (the rule's own stop ignored).
    pub extended: InjectionResult,
    /// The config's rule (its energy fraction, grounded): when it held (None: time cap).
    pub rule: VariantStop,
    pub variants: Vec<VariantStop>,
}

impl StopProbe {
    /// Grains the rule's variant `v` would have missed: recorded after its stop (all of them
    /// past the probe's end when it never held are not counted).
    pub fn missed(&self, v: &VariantStop) -> usize {
        match v.t {
            Some(t) => self.extended.ejecta.iter().filter(|e| e.t > t).count(),
            None => 0,
        }
    }
}

/// Run one injection as [`inject`] does, free-flight skip off, but do not stop where the
/// stopping rule holds: go on to max(`factor` x that time, that time + `extra`) (or to the time
/// cap), noting the first check at which each of `variants` held. The stepping is that of
/// [`inject`], so everything recorded up to the rule's stop is what `inject` records.
#[allow(clippy::too_many_arguments)]
pub fn probe_stop(
    params: &SimParams,
    bed: &BedState,
    cfg: &Config,
    speed: f64,
    angle_deg: f64,
    x0: f64,
    mode: SweepMode,
    variants: &[StopVariant],
    factor: f64,
    extra: f64,
) -> Result<StopProbe, String> {
    let mut run = Injection::new(params, bed, cfg, speed, angle_deg, x0, mode)?;
    let rule_v = StopVariant {
        energy_fraction: cfg.sweep.energy_fraction,
        airborne: Some(cfg.sweep.airborne),
    };
    let blank = |variant| VariantStop {
        variant,
        t: None,
        steps: None,
    };
    let mut rule = blank(rule_v);
    let mut found: Vec<VariantStop> = variants.iter().map(|&v| blank(v)).collect();
    let mut end = cfg.sweep.max_time;
    let stop = loop {
        run.step();
        if run.steps() % CHECK_EVERY == 0 {
            let (t, s) = (run.elapsed(), run.steps());
            if t >= end {
                break if rule.t.is_some() {
                    StopReason::Settled
                } else {
                    StopReason::TimeCap
                };
            }
            let state = run.stop_state();
            for f in found.iter_mut().chain(std::iter::once(&mut rule)) {
                let v = f.variant;
                let ke_max = run.e_inc * v.energy_fraction;
                let held = match v.airborne {
                    Some(a) => state.holds(ke_max, a),
                    None => state.out_of_reach && state.ke < ke_max,
                };
                if f.t.is_none() && held {
                    f.t = Some(t);
                    f.steps = Some(s);
                }
            }
            if let (Some(tr), true) = (rule.t, end == cfg.sweep.max_time) {
                end = (factor * tr).max(tr + extra).min(cfg.sweep.max_time);
            }
        }
    };
    Ok(StopProbe {
        extended: run.finish(speed, angle_deg, x0, stop),
        rule,
        variants: found,
    })
}

/// The conditions of the stopping rule at one instant.
struct StopState {
    /// Condition 1: no grain can reach z0 ballistically.
    out_of_reach: bool,
    /// Condition 2, `airborne = "none"`: every grain touches a grain or the floor.
    all_grounded: bool,
    /// Condition 2, `airborne = "below-z0"`: so does every grain that has been at or above z0.
    above_grounded: bool,
    /// Kinetic energy of the grains still in the simulation (J).
    ke: f64,
}

impl StopState {
    fn holds(&self, ke_max: f64, airborne: Airborne) -> bool {
        let grounded = match airborne {
            Airborne::Nothing => self.all_grounded,
            Airborne::BelowZ0 => self.above_grounded,
        };
        self.out_of_reach && self.ke < ke_max && grounded
    }
}

/// The free-flight skip (`sweep.free_flight`, off by default): when the grains in contact are
/// at rest (frozen by the active set, or slower than the `[relax]` speed criterion) and some
/// grains fly touching nothing, the flying grains' parabolas are followed exactly up to a margin before the first event that stepping
/// would have to resolve: a flying grain's bottom coming within d_max + skin of the bed's top, two
/// flying grains coming within their contact distance plus the skin, an unrecorded grain
/// reaching z0 on its way up, or the time cap. Returns the flying grains and the number of steps
/// to skip, or None when nothing is worth skipping.
fn free_flight_plan(
    sim: &Simulation,
    cfg: &Config,
    z0s: &[f64],
    recorded: &[Vec<bool>],
    time_left: f64,
) -> Option<(Vec<usize>, u64)> {
    let g = &sim.g;
    let grav = sim.p.gravity;
    let dt = sim.p.dt;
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
    let moving = |i: usize| {
        let speed = (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]).sqrt();
        coord[i] > 0 && !sim.is_frozen(i) && speed >= cfg.relax.max_speed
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
    let margin = d_max + sim.p.skin;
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
    let l = sim.p.box_l;
    for (a, &i) in flying.iter().enumerate() {
        for &j in &flying[a + 1..] {
            let reach = 0.5 * (g.d[i] + g.d[j]) + sim.p.skin;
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
    fn ballistic_top(&self, i: usize) -> f64 {
        let (g, grav) = (&self.sim.g, self.sim.p.gravity);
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
    fn stop_holds(&self, ke_max: f64, airborne: Airborne) -> bool {
        let sim = &self.sim;
        let Some(awake) = sim.awake() else {
            return self.stop_state().holds(ke_max, airborne);
        };
        let g = &sim.g;
        let c = sim.coordination();
        let moving_ok = awake.iter().all(|&i| {
            let i = i as usize;
            let reach = self.ballistic_top(i);
            let grounded = c[i] > 0
                || match airborne {
                    Airborne::Nothing => false,
                    Airborne::BelowZ0 => !self.above[i],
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
                ke < ke_max
            }
            && (0..g.len()).all(|i| !sim.is_frozen(i) || g.z[i] < self.z0);
        debug_assert_eq!(holds, self.stop_state().holds(ke_max, airborne));
        holds
    }

    /// The conditions of the stopping rule of the module doc, now.
    fn stop_state(&self) -> StopState {
        let sim = &self.sim;
        let g = &sim.g;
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
                .all(|i| grounded(i) || !self.above[i]),
            ke: sim.kinetic_and_max_speed().0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_and_cell_summary() {
        let e = Estimate::of(&[1.0, 2.0, 3.0]);
        assert_eq!(e.mean, 2.0);
        assert!((e.se - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        // With one ejectum per injection the ratio estimator is the plain mean and its error.
        let r = Estimate::ratio(&[1.0, 2.0, 3.0], &[1.0, 1.0, 1.0]);
        assert!((r.mean - 2.0).abs() < 1e-15 && (r.se - e.se).abs() < 1e-15);
        let ej = |speed: f64, is_rebound: bool| Ejectum {
            grain: 0,
            d: 2e-4,
            m: 1e-8,
            is_rebound,
            vx: speed,
            vz: 0.0,
            speed,
            angle: 0.0,
            t: 0.0,
            x: 0.0,
            after_rebound: false,
            height_index: 0,
            lift_t: 0.0,
            lift_vx: 0.0,
            lift_vz: 0.0,
            t_contact: 0.0,
        };
        let rec = |k: u64, ejecta: Vec<Ejectum>| InjectionRecord {
            index: k,
            cell: 0,
            k,
            seed: k,
            result: InjectionResult {
                speed: 2.0,
                angle: 30.0,
                x0: 0.0,
                ejecta,
                other_heights: vec![],
                first_contact: 0.0,
                duration: 0.01,
                steps: 100,
                stop: StopReason::Settled,
            },
        };
        let recs = vec![
            rec(0, vec![ej(1.0, true), ej(0.2, false), ej(0.4, false)]),
            rec(1, vec![ej(0.6, false)]),
        ];
        let c = cell_summary(&recs);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].injections, 2);
        assert_eq!(c[0].bed_ejecta.mean, 1.5);
        assert_eq!(c[0].rebound_probability.mean, 0.5);
        assert_eq!(c[0].restitution.mean, 0.5);
        assert!((c[0].ejecta_speed.mean - 0.4).abs() < 1e-12);
        assert!((c[0].ejected_mass.mean - 1.5e-8).abs() < 1e-20);
        // No bed ejecta: zero mass and energy, +0 (not the -0.0 of an empty `sum`).
        let none = cell_summary(&[rec(0, vec![ej(1.0, true)]), rec(1, vec![])]);
        assert_eq!(none[0].ejected_mass.mean.to_bits(), 0.0f64.to_bits());
        assert!(recs[1].result.ejecta_energy() > 0.0);
        assert_eq!(none[0].bed_ejecta.mean.to_bits(), 0.0f64.to_bits());
        let empty = rec(2, vec![]).result;
        assert_eq!(empty.ejecta_energy().to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn seeds_depend_on_values_only() {
        let a = injection_seed(1, 3.0, 30.0, 7);
        assert_eq!(a, injection_seed(1, 3.0, 30.0, 7));
        assert_ne!(a, injection_seed(2, 3.0, 30.0, 7));
        assert_ne!(a, injection_seed(1, 3.0, 35.0, 7));
        assert_ne!(a, injection_seed(1, 3.0, 30.0, 8));
        let x = launch_x(a, 0.025);
        assert!((0.0..0.025).contains(&x));
    }
}
