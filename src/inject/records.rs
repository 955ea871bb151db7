//! What an injection produces: its ejecta, its result, its record in the sweep, and the
//! per-cell summary of finished records.

use super::*;

/// Why an injection stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The stopping rule (docs/model.md §5.6) held.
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
    /// With the rotation option: the spin at the crossing and at lift-off (rad/s,
    /// counter-clockwise positive with x to the right); 0 without.
    pub w: f64,
    pub lift_w: f64,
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

/// The totals of a set of finished injections that a stage reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    pub injections: usize,
    pub bed_ejecta: u64,
    pub rebounds: usize,
    /// Injections stopped at `[sweep] max_time`.
    pub time_caps: usize,
    /// Time steps integrated, and physical time simulated (s), summed.
    pub steps: u64,
    pub duration: f64,
}

impl Tally {
    pub fn of(records: &[InjectionRecord]) -> Tally {
        let mut t = Tally {
            injections: records.len(),
            ..Tally::default()
        };
        for r in records {
            t.bed_ejecta += r.result.n_bed_ejecta();
            t.rebounds += r.result.rebound().is_some() as usize;
            t.time_caps += (r.result.stop == StopReason::TimeCap) as usize;
            t.steps += r.result.steps;
            t.duration += r.result.duration;
        }
        t
    }

    /// Bed ejecta per injection (0 for none).
    pub fn ejecta_per_injection(&self) -> f64 {
        self.bed_ejecta as f64 / self.injections.max(1) as f64
    }
}

/// The impact speeds of `records`, each once, in increasing order (m/s).
pub fn speeds(records: &[InjectionRecord]) -> Vec<f64> {
    let mut speeds: Vec<f64> = Vec::new();
    for r in records {
        if !speeds.contains(&r.result.speed) {
            speeds.push(r.result.speed);
        }
    }
    speeds.sort_by(f64::total_cmp);
    speeds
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
