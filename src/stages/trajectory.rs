//! `splash trajectory`: run one injection into a prepared bed and record snapshots of it, for
//! Fig 1. The injection is first run by `inject::inject` (the sweep's own rules) to learn which
//! grains are ejected and when it ends; then the same start is integrated again by the engine,
//! step for step identical, and positions are stored at evenly spaced times.

use crate::config::{Config, SweepMode};
use crate::dem::Simulation;
use crate::inject::{inject, injection_seed, launch_x, InjectParams, Launch, D_MEAN};
use crate::io::bed_file::read_bed;
use crate::io::h5::H5File;
use crate::io::trajectory_file::{write_trajectory, Trajectory};
use anyhow::{anyhow, bail, Result};
use std::path::PathBuf;

/// Run one injection and record snapshots of it (for Fig 1 of `splash plot`).
#[derive(clap::Args)]
pub struct TrajectoryArgs {
    /// The prepared bed.
    #[arg(long)]
    pub bed: PathBuf,
    /// Impact speed (m/s).
    #[arg(long)]
    pub speed: f64,
    /// Impact angle below the horizontal (deg).
    #[arg(long)]
    pub angle: f64,
    /// Launch position x0 (m); default: that of the sweep's injection k = 0 of this cell.
    #[arg(long)]
    pub x0: Option<f64>,
    /// Number of snapshots.
    #[arg(long, default_value_t = 6)]
    pub frames: usize,
    /// Time window from launch (s); default: 1.25 x the time of the last ejectum. Given, the
    /// injection is run only this long (fast even in study mode).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sweep rules (mode, stopping rule, seed) from this config instead of the bed's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Counting mode, overriding the config (study | single-impact).
    #[arg(long, value_parser = parse_mode)]
    pub mode: Option<SweepMode>,
    /// Output trajectory file, e.g. traj.h5.
    #[arg(long)]
    pub out: PathBuf,
}

/// `--mode`: a counting mode by its name.
fn parse_mode(s: &str) -> Result<SweepMode, String> {
    SweepMode::parse(s).ok_or_else(|| format!("{s:?}: use `study` or `single-impact`"))
}

pub fn run(o: &TrajectoryArgs) -> Result<()> {
    let (bed_path, out) = (o.bed.as_path(), o.out.as_path());
    super::check_distinct(bed_path, out)?;
    if o.frames < 2 {
        bail!("--frames {}: need at least 2", o.frames);
    }
    let ok = o.speed > 0.0 && o.angle > 0.0 && o.angle <= 90.0;
    if !ok {
        bail!(
            "--speed {} / --angle {}: need speed > 0 and 0 < angle <= 90 deg",
            o.speed,
            o.angle
        );
    }
    let bed = read_bed(bed_path)?;
    let hash = H5File::open(bed_path)?.attr_str("/", "content_sha256")?;
    let mut cfg = match &o.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &bed.config_toml,
            &format!("{} (stored config)", bed_path.display()),
        )?,
    };
    if let Some(m) = o.mode {
        cfg.sweep.mode = m;
    }
    // With a window given, the first pass need not go beyond it.
    if let Some(d) = o.duration {
        cfg.sweep.max_time = cfg.sweep.max_time.min(d);
    }
    let ip = InjectParams::of(&cfg);
    let params = ip.sim;
    let x0 = o.x0.unwrap_or_else(|| {
        launch_x(
            injection_seed(ip.plan.seed, o.speed, o.angle, 0),
            ip.plan.box_length,
        )
    });
    let res = inject(
        &ip,
        &bed.state,
        &Launch {
            speed: o.speed,
            angle_deg: o.angle,
            x0,
            mode: ip.mode,
        },
    )
    .map_err(|e| anyhow!("{}: {e}", bed_path.display()))?;
    let last = res.ejecta.iter().map(|e| e.t).fold(0.0, f64::max);
    let window = o
        .duration
        .unwrap_or(if last > 0.0 {
            1.25 * last
        } else {
            res.duration
        })
        .min(res.duration)
        .max(params.dt * o.frames as f64);
    // The same start as `inject`.
    let g = params.gravity;
    let z0 = bed.state.z_top() + D_MEAN;
    let th = o.angle.to_radians();
    let (vx, vz) = (o.speed * libm::cos(th), -o.speed * libm::sin(th));
    let mut state = bed.state.clone();
    state
        .grains
        .push(x0, z0, vx, vz, g, ip.incident.diameter, ip.incident.mass);
    let n = state.grains.len();
    let mut sim = Simulation::new(params, state).map_err(|e| anyhow!("{e}"))?;
    let t_start = sim.t;
    let mut role = vec![0u8; n];
    role[n - 1] = 1;
    for e in res.ejecta.iter().filter(|e| !e.is_rebound) {
        if let Some(r) = role.get_mut(e.grain as usize) {
            *r = 2;
        }
    }
    let (mut t, mut xs, mut zs) = (vec![], vec![], vec![]);
    for f in 0..o.frames {
        let target = window * f as f64 / (o.frames - 1) as f64;
        while sim.t - t_start < target - 0.5 * params.dt {
            sim.step();
        }
        t.push(sim.t - t_start);
        xs.extend_from_slice(&sim.g.x);
        zs.extend_from_slice(&sim.g.z);
    }
    let tr = Trajectory {
        config_toml: cfg.to_toml(),
        inputs: vec![(super::file_label(bed_path), hash)],
        speed: o.speed,
        angle: o.angle,
        x0,
        z0,
        box_length: cfg.box_.length,
        d: sim.g.d.clone(),
        role,
        t,
        x: xs,
        z: zs,
    };
    write_trajectory(out, &tr)?;
    println!(
        "splash trajectory: v_i = {} m/s, theta_i = {} deg, x0 = {:.4} m: {} bed ejecta, \
         {} frames over {:.2} ms -> {}",
        o.speed,
        o.angle,
        x0,
        res.n_bed_ejecta(),
        o.frames,
        window * 1e3,
        out.display()
    );
    Ok(())
}
