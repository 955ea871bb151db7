//! The trajectory file (`kind = "trajectory"`, written by `splash trajectory`): snapshots of
//! one injection, for Fig 1.
//!
//! Layout (every dataset 1-D with `units`): `/grains/d` (m) and `/grains/role` (0 bed grain,
//! 1 incident grain, 2 grain ejected from the bed, i.e. recorded at z0), one row per grain;
//! `/frames/t` (s since launch), one row per frame; `/frames/x` and `/frames/z` (m), frame-major
//! (row f × n_grains + i is grain i in frame f). Root attributes `speed` (m/s), `angle` (deg),
//! `x0` (m), `z0` (m, the recording height), `box_length` (m), `n_grains`. A grain taken out
//! of the simulation (single-impact mode) is NaN in x and z from the frame of the step of its
//! crossing on. `/ejecta/{grain,is_rebound,t,x,vx,vz}`, one row per grain the injection recorded
//! at z0 (the primary height), in the order of the records: its row in `/grains`, whether it is
//! the incident grain's rebound (0/1), and time since launch (s), x (m) and velocity (m/s) at
//! its upward crossing of z0 — the same values as the ejecta file of a sweep with this launch.

use super::h5::{Column, FileKind, H5File, H5Writer};
use super::IoError;
use std::path::Path;

/// Version of the trajectory layout.
/// 2: `/ejecta` added; the frames are those of the injection that recorded the ejecta.
pub const TRAJECTORY_FORMAT_VERSION: u64 = 2;

/// A grain the trajectory's injection recorded at z0 (`/ejecta`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Its row in `/grains` (the bed's index; the incident grain is the last row).
    pub grain: u32,
    pub is_rebound: bool,
    /// Time since launch (s), x (m) and velocity (m/s) at the crossing.
    pub t: f64,
    pub x: f64,
    pub vx: f64,
    pub vz: f64,
}

/// Snapshots of one injection.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub config_toml: String,
    pub inputs: Vec<(String, String)>,
    pub speed: f64,
    pub angle: f64,
    pub x0: f64,
    pub z0: f64,
    pub box_length: f64,
    pub d: Vec<f64>,
    pub role: Vec<u8>,
    pub t: Vec<f64>,
    /// Frame-major positions.
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    /// The grains recorded at z0, in the order of the records.
    pub ejecta: Vec<Crossing>,
}

/// Write atomically; returns the content hash.
pub fn write_trajectory(path: &Path, tr: &Trajectory) -> Result<String, IoError> {
    let mut w = H5Writer::new(
        FileKind::Trajectory,
        TRAJECTORY_FORMAT_VERSION,
        &tr.config_toml,
        &tr.inputs,
    );
    w.root_attr("speed", tr.speed)
        .root_attr("angle", tr.angle)
        .root_attr("x0", tr.x0)
        .root_attr("z0", tr.z0)
        .root_attr("box_length", tr.box_length)
        .root_attr("n_grains", tr.d.len() as u64);
    if tr.x.len() != tr.t.len() * tr.d.len() || tr.z.len() != tr.x.len() {
        w.refuse("frames/x, frames/z must hold n_frames x n_grains values");
    }
    w.dataset("/grains/d", "m", tr.d.clone())
        .dataset("/grains/role", "1", tr.role.clone())
        .dataset_attr("/grains/role", "codes", "0 bed, 1 incident, 2 ejected")
        .dataset("/frames/t", "s", tr.t.clone())
        .dataset("/frames/x", "m", tr.x.clone())
        .dataset("/frames/z", "m", tr.z.clone());
    let e = &tr.ejecta;
    if e.iter().any(|c| c.grain as usize >= tr.d.len()) {
        w.refuse("ejecta/grain must index /grains");
    }
    let col = |f: fn(&Crossing) -> f64| e.iter().map(f).collect::<Vec<f64>>();
    w.dataset(
        "/ejecta/grain",
        "1",
        Column::U32(e.iter().map(|c| c.grain).collect()),
    )
    .dataset(
        "/ejecta/is_rebound",
        "1",
        Column::from_bools(&e.iter().map(|c| c.is_rebound).collect::<Vec<_>>()),
    )
    .dataset("/ejecta/t", "s", col(|c| c.t))
    .dataset("/ejecta/x", "m", col(|c| c.x))
    .dataset("/ejecta/vx", "m/s", col(|c| c.vx))
    .dataset("/ejecta/vz", "m/s", col(|c| c.vz));
    w.write(path)
}

/// Read and check a trajectory file.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, IoError> {
    let (f, prov) =
        H5File::open_checked(path, FileKind::Trajectory, TRAJECTORY_FORMAT_VERSION, None)?;
    let mut tr = Trajectory {
        config_toml: prov.config,
        inputs: prov.inputs,
        speed: f.attr_f64("/", "speed")?,
        angle: f.attr_f64("/", "angle")?,
        x0: f.attr_f64("/", "x0")?,
        z0: f.attr_f64("/", "z0")?,
        box_length: f.attr_f64("/", "box_length")?,
        d: f.read::<f64>("/grains/d")?,
        role: f.read::<u8>("/grains/role")?,
        t: f.read::<f64>("/frames/t")?,
        x: f.read::<f64>("/frames/x")?,
        z: f.read::<f64>("/frames/z")?,
        ejecta: Vec::new(),
    };
    let grain = f.read::<u32>("/ejecta/grain")?;
    let is_rebound = f.read::<u8>("/ejecta/is_rebound")?;
    let cols: Vec<Vec<f64>> = ["t", "x", "vx", "vz"]
        .iter()
        .map(|c| f.read::<f64>(&format!("/ejecta/{c}")))
        .collect::<Result<_, _>>()?;
    let rows = grain.len();
    if is_rebound.len() != rows || cols.iter().any(|c| c.len() != rows) {
        return Err(f.invalid("the /ejecta datasets differ in length"));
    }
    if grain.iter().any(|&g| g as usize >= tr.d.len()) {
        return Err(f.invalid("/ejecta/grain holds a row beyond /grains"));
    }
    tr.ejecta = (0..rows)
        .map(|k| Crossing {
            grain: grain[k],
            is_rebound: is_rebound[k] != 0,
            t: cols[0][k],
            x: cols[1][k],
            vx: cols[2][k],
            vz: cols[3][k],
        })
        .collect();
    if tr.x.len() != tr.t.len() * tr.d.len()
        || tr.z.len() != tr.x.len()
        || tr.role.len() != tr.d.len()
    {
        return Err(f.invalid("/frames/x, /frames/z or /grains/role has the wrong length"));
    }
    Ok(tr)
}
