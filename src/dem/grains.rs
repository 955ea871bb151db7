//! The mechanical state of a bed as plain structure-of-arrays data: moving grains, the fixed
//! floor row and the contact history. This is what a bed file stores and what an injection starts
//! from; it holds everything needed to continue a run bit for bit.

/// Moving grains, one entry per grain in every vector (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Grains {
    /// Horizontal centre position in [0, L) (m).
    pub x: Vec<f64>,
    /// Vertical centre position, z upward, floor centres at z = 0 (m).
    pub z: Vec<f64>,
    /// Velocity (m/s).
    pub vx: Vec<f64>,
    pub vz: Vec<f64>,
    /// Acceleration at the current time, gravity included (m/s^2). Part of the state because
    /// the next step's position update and dashpot velocity estimate use it.
    pub ax: Vec<f64>,
    pub az: Vec<f64>,
    /// Acceleration one step earlier (m/s^2), for the dashpots' velocity predictor.
    pub ax_prev: Vec<f64>,
    pub az_prev: Vec<f64>,
    /// Diameter (m).
    pub d: Vec<f64>,
    /// Mass (kg).
    pub m: Vec<f64>,
}

impl Grains {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append one grain of diameter `d` and mass `m` with acceleration (0, -g) now and before.
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, x: f64, z: f64, vx: f64, vz: f64, g: f64, d: f64, m: f64) {
        self.x.push(x);
        self.z.push(z);
        self.vx.push(vx);
        self.vz.push(vz);
        self.ax.push(0.0);
        self.az.push(-g);
        self.ax_prev.push(0.0);
        self.az_prev.push(-g);
        self.d.push(d);
        self.m.push(m);
    }
}

/// The fixed floor: a row of touching grains with centres on z = 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Floor {
    /// Centre positions (m), evenly spaced: x_k = (k + 1/2) L / n.
    pub x: Vec<f64>,
    /// Diameter of every floor grain (m).
    pub d: f64,
}

impl Floor {
    /// `n` touching grains of diameter `d` across a period `box_l`.
    pub fn uniform(n: usize, d: f64, box_l: f64) -> Floor {
        let s = box_l / n as f64;
        Floor {
            x: (0..n).map(|k| (k as f64 + 0.5) * s).collect(),
            d,
        }
    }
}

/// One grain–grain contact's history: the tangential spring elongation delta_t (m) of the
/// pair (i, j), i < j, measured along t = (-n_z, n_x) with n from i to j, and the normal
/// dashpot force of the last evaluation (N), which the step that sees the contact open needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub i: u32,
    pub j: u32,
    pub delta_t: f64,
    pub f_damp: f64,
    /// Tangential force of the last evaluation (N), for the same reason.
    pub f_t: f64,
}

/// One contact of grain i with floor grain k: the normal dashpot force of the last evaluation (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorContact {
    pub i: u32,
    pub k: u32,
    pub f_damp: f64,
}

/// Everything a run needs to continue exactly where it stopped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BedState {
    pub grains: Grains,
    pub floor: Floor,
    /// Grain–grain contacts with their tangential history, sorted by (i, j). Floor contacts have
    /// no tangential force and so no history.
    pub contacts: Vec<Contact>,
    /// Grain–floor contacts, sorted by (i, k).
    pub floor_contacts: Vec<FloorContact>,
    /// Physical time since the start of the generation (s).
    pub t: f64,
    /// Steps taken since the start of the generation.
    pub steps: u64,
}

impl BedState {
    /// z_b: the highest point of the bed, max_i (z_i + d_i / 2) (m).
    pub fn z_top(&self) -> f64 {
        let g = &self.grains;
        (0..g.len())
            .map(|i| g.z[i] + 0.5 * g.d[i])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Total kinetic energy of the moving grains (J).
    pub fn kinetic_energy(&self) -> f64 {
        let g = &self.grains;
        (0..g.len())
            .map(|i| 0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]))
            .sum()
    }

    /// The largest grain speed (m/s).
    pub fn max_speed(&self) -> f64 {
        let g = &self.grains;
        (0..g.len())
            .map(|i| (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]).sqrt())
            .fold(0.0, f64::max)
    }
}
