//! The trajectory file (`kind = "trajectory"`, written by `splash trajectory`): snapshots of
//! one injection, for Fig 1.
//!
//! Layout (every dataset 1-D with `units`): `/grains/d` (m) and `/grains/role` (0 bed grain,
//! 1 incident grain, 2 grain ejected from the bed, i.e. recorded at z0), one row per grain;
//! `/frames/t` (s since launch), one row per frame; `/frames/x` and `/frames/z` (m), frame-major
//! (row f × n_grains + i is grain i in frame f). Root attributes `speed` (m/s), `angle` (deg),
//! `x0` (m), `z0` (m, the recording height), `box_length` (m), `n_grains`.

use super::h5::{FileKind, H5File, H5Writer};
use super::IoError;
use std::path::Path;

/// Version of the trajectory layout.
pub const TRAJECTORY_FORMAT_VERSION: u64 = 1;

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
    w.write(path)
}

/// Read and check a trajectory file.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, IoError> {
    let (f, prov) =
        H5File::open_checked(path, FileKind::Trajectory, TRAJECTORY_FORMAT_VERSION, None)?;
    let tr = Trajectory {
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
    };
    if tr.x.len() != tr.t.len() * tr.d.len()
        || tr.z.len() != tr.x.len()
        || tr.role.len() != tr.d.len()
    {
        return Err(f.invalid("/frames/x, /frames/z or /grains/role has the wrong length"));
    }
    Ok(tr)
}
