//! `splash trajectory`: run one injection into a prepared bed and record snapshots of it, for
//! Fig 1. The snapshots are frames of the injection itself, the one `inject::inject` runs for a
//! sweep (bed in spatial order, active set, free-flight skip, stopping rule), taken through its
//! frame hook ([`inject_observed`]) in one run, so the roles (incident grain, grains ejected
//! from the bed) and the records stored with the frames (`/ejecta`) are those of the same run
//! and of `splash inject` for this launch, bit for bit.
//!
//! The frames are evenly spaced over the window: `--duration`, or 1.25 x the time of the last
//! record (the rebound included), which is known only at the end of the run. So frames are taken
//! as the run goes (`Recorder`): at the times of the window known so far (given, or from the
//! records so far), each at the end of the step nearest to it, and on a grid of candidates, every
//! step at first, whose spacing doubles whenever it holds more than 256 (every other grid frame
//! then goes, but not those nearest to a time of the window known then), so at time t they are at
//! most 2 t / 256 apart. At the end each snapshot is the candidate nearest its time over the final
//! window: exactly the nearest step when no record came after the one that set the window (always
//! with `--duration`), otherwise within half a grid spacing; `/frames/t` holds each snapshot's own
//! time. A frame inside a free-flight skip is the state of the skipped step it falls on: each
//! flying grain on its parabola (the formula the skip moves it by), every other grain at rest
//! where the skip leaves it. In single-impact mode a recorded grain leaves the simulation at its
//! crossing; its x and z are NaN from the frame of that step on (Fig 1 does not draw it).

use crate::config::{Config, SweepMode};
use crate::inject::{
    inject_observed, injection_seed, launch_x, Frame, InjectParams, Launch, Observer, D_MEAN,
};
use crate::io::bed_file::read_bed;
use crate::io::h5::H5File;
use crate::io::trajectory_file::{write_trajectory, Crossing, Trajectory};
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
    // One run: its frames, roles and records.
    let mut rec = Recorder::new(o.frames, params.dt, o.duration);
    let res = inject_observed(
        &ip,
        &bed.state,
        &Launch {
            speed: o.speed,
            angle_deg: o.angle,
            x0,
            mode: ip.mode,
        },
        &mut rec,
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
    let taken = rec.taken;
    let (t, xs, zs) = rec.choose(window);
    // The bed's grains in its own order, the incident grain last (as the frames hold them).
    let n = bed.state.grains.len() + 1;
    let mut d = bed.state.grains.d.clone();
    d.push(ip.incident.diameter);
    let mut role = vec![0u8; n];
    role[n - 1] = 1;
    for e in res.ejecta.iter().filter(|e| !e.is_rebound) {
        if let Some(r) = role.get_mut(e.grain as usize) {
            *r = 2;
        }
    }
    let ejecta = res
        .ejecta
        .iter()
        .map(|e| Crossing {
            grain: e.grain,
            is_rebound: e.is_rebound,
            t: e.t,
            x: e.x,
            vx: e.vx,
            vz: e.vz,
        })
        .collect();
    let tr = Trajectory {
        config_toml: cfg.to_toml(),
        inputs: vec![(super::file_label(bed_path), hash)],
        speed: o.speed,
        angle: o.angle,
        x0,
        z0: bed.state.z_top() + D_MEAN,
        box_length: ip.plan.box_length,
        d,
        role,
        t,
        x: xs,
        z: zs,
        ejecta,
    };
    write_trajectory(out, &tr)?;
    println!(
        "splash trajectory: v_i = {} m/s, theta_i = {} deg, x0 = {:.4} m: {} bed ejecta, \
         {} frames over {:.2} ms (of {taken} taken in {:.2} ms) -> {}",
        o.speed,
        o.angle,
        x0,
        res.n_bed_ejecta(),
        o.frames,
        window * 1e3,
        res.duration * 1e3,
        out.display()
    );
    Ok(())
}

/// Candidate frames on the grid (module doc): at most this many are kept.
const GRID: usize = 256;

/// A frame taken: its time since launch (s), positions in the bed's order, and its index on
/// the grid of candidates if it was taken for the grid.
struct Candidate {
    t: f64,
    x: Vec<f64>,
    z: Vec<f64>,
    grid: Option<u64>,
}

/// The frames of the injection (module doc): at the evenly spaced times of the window known
/// so far and on a grid of candidates that coarsens as the run goes on; [`Recorder::choose`]
/// keeps, for the window fixed at the end, the candidate nearest each of its times.
struct Recorder {
    frames: usize,
    dt: f64,
    /// The window given, if one is.
    given: Option<f64>,
    /// The window known so far (s): the given one, or 1.25 x the last record's time (0 before
    /// the first record).
    window: f64,
    /// The grid's spacing (s) and the index of its next time.
    h: f64,
    next_grid: u64,
    /// In order of time.
    cands: Vec<Candidate>,
    /// Frames taken in all.
    taken: usize,
}

impl Recorder {
    fn new(frames: usize, dt: f64, given: Option<f64>) -> Recorder {
        Recorder {
            frames,
            dt,
            given,
            window: given.unwrap_or(0.0),
            h: dt,
            next_grid: 0,
            cands: Vec::new(),
            taken: 0,
        }
    }

    /// Time f of `frames` evenly spaced times over the window `w`.
    fn target(&self, w: f64, f: usize) -> f64 {
        w * f as f64 / (self.frames - 1) as f64
    }

    /// The candidates nearest each of the evenly spaced times over `w` (the earlier of two
    /// equally near), by index.
    fn picks(&self, w: f64) -> Vec<usize> {
        (0..self.frames)
            .filter_map(|f| {
                let t = self.target(w, f);
                let k = self.cands.partition_point(|c| c.t < t);
                let after = (k < self.cands.len()).then_some(k);
                let before = k.checked_sub(1);
                match (before, after) {
                    (Some(b), Some(a)) => Some(if t - self.cands[b].t <= self.cands[a].t - t {
                        b
                    } else {
                        a
                    }),
                    (b, a) => b.or(a),
                }
            })
            .collect()
    }

    /// Halve the grid: every other grid candidate goes, unless it is the nearest one to a time
    /// of the window known now; so do the candidates taken for that window's times that no
    /// longer are.
    fn thin(&mut self) {
        let mut keep = vec![false; self.cands.len()];
        for k in self.picks(self.window) {
            keep[k] = true;
        }
        let mut i = 0;
        self.cands.retain_mut(|c| {
            let pinned = keep[i];
            i += 1;
            match c.grid {
                Some(g) if g % 2 == 0 => {
                    c.grid = Some(g / 2);
                    true
                }
                _ => {
                    c.grid = None;
                    pinned
                }
            }
        });
        self.h *= 2.0;
        self.next_grid = self.next_grid.div_ceil(2);
    }

    /// The frames chosen for the window `w`: times, and x and z frame-major.
    fn choose(self, w: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut t, mut x, mut z) = (vec![], vec![], vec![]);
        for k in self.picks(w) {
            let c = &self.cands[k];
            t.push(c.t);
            x.extend_from_slice(&c.x);
            z.extend_from_slice(&c.z);
        }
        (t, x, z)
    }
}

impl Observer for Recorder {
    fn next_time(&self) -> f64 {
        let grid = self.next_grid as f64 * self.h;
        let Some(last) = self.cands.last() else {
            return 0.0;
        };
        // The next time of the window known now, after the last frame's step.
        let after = last.t + 0.5 * self.dt;
        let target = (0..self.frames)
            .map(|f| self.target(self.window, f))
            .find(|&t| t > after)
            .unwrap_or(f64::INFINITY);
        grid.min(target)
    }

    fn frame(&mut self, f: &Frame<'_>) {
        if self.given.is_none() {
            let last = f.ejecta.iter().map(|e| e.t).fold(0.0, f64::max);
            self.window = 1.25 * last;
        }
        let half = 0.5 * self.dt;
        let grid = (f.t >= self.next_grid as f64 * self.h - half).then_some(self.next_grid);
        self.cands.push(Candidate {
            t: f.t,
            x: f.x.to_vec(),
            z: f.z.to_vec(),
            grid,
        });
        self.taken += 1;
        // The next grid time after this frame's step.
        let est = ((f.t + half) / self.h).floor();
        if est >= 0.0 && est.is_finite() {
            self.next_grid = self.next_grid.max(est as u64);
        }
        while self.next_grid as f64 * self.h - half <= f.t {
            self.next_grid += 1;
        }
        if self.cands.iter().filter(|c| c.grid.is_some()).count() > GRID {
            self.thin();
        }
    }
}
