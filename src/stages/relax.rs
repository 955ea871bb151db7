//! `splash relax`: integrate a bed file's state until the bed is at rest (config section
//! `relax`), optionally writing checkpoints on the way, and write the relaxed bed. A checkpoint,
//! or any bed file in mid-fall, is a valid input: relaxation continues exactly where it stopped.

use crate::config::Config;
use crate::dem::Simulation;
use crate::io::bed_file::{read_bed, write_bed, BedFile, BedInfo};
use crate::prep::{self, RelaxParams, RelaxStop};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Let a generated bed fall and settle until it is at rest (config section [relax]).
///
/// The input may also be a checkpoint or any bed in mid-fall: relaxation continues exactly
/// where it stopped, bit for bit.
#[derive(clap::Args)]
pub struct RelaxArgs {
    /// Input bed file (from `generate`, or a checkpoint).
    #[arg(long)]
    pub bed: PathBuf,
    /// Output bed file, e.g. bed.h5.
    #[arg(long)]
    pub out: PathBuf,
    /// Use this config instead of the one stored in the input bed.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the current state to this bed file every --checkpoint-every steps.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Steps between checkpoints.
    #[arg(long, default_value_t = 100_000)]
    pub checkpoint_every: u64,
    /// Stop after this many steps even if the bed is not at rest (output marked not at rest).
    #[arg(long)]
    pub max_steps: Option<u64>,
}

/// Bed info with the summary figures of a running simulation.
pub fn info_of(sim: &Simulation, at_rest: bool) -> BedInfo {
    let s = prep::summarize(sim);
    let n = sim.grains.len() as f64;
    BedInfo {
        t: sim.t,
        steps: sim.steps,
        dt: sim.params.dt,
        z_b: s.z_b,
        kinetic_energy: s.kinetic_energy,
        max_speed: s.max_speed,
        at_rest,
        packing_fraction: Some(s.packing_fraction),
        coordination_number: Some((2 * s.contacts + s.floor_contacts) as f64 / n),
        floor_force_over_weight: Some(s.floor_force_over_weight),
    }
}

pub fn run(opt: &RelaxArgs) -> Result<()> {
    let (input, out) = (opt.bed.as_path(), opt.out.as_path());
    super::check_distinct(input, out)?;
    let _lock = crate::io::lock::OutputLock::acquire(out)?;
    let bed = read_bed(input).map_err(|e| e.with_hint("regenerate it with `splash generate`"))?;
    let cfg = match &opt.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &bed.config_toml,
            &format!("{} (stored config)", input.display()),
        )?,
    };
    let RelaxParams { sim: params, rest } = RelaxParams::of(&cfg);
    if bed.state.steps > 0 && bed.info.dt.to_bits() != params.dt.to_bits() {
        bail!(
            "{} was integrated with dt = {:e} s but the config gives dt = {:e} s; \
             continuing with another step would not be the same run (use the stored config)",
            input.display(),
            bed.info.dt,
            params.dt
        );
    }
    let input_hash = crate::io::h5::H5File::open(input)?.recompute_content_sha256()?;
    let mut sim = Simulation::new(params, bed.state)
        .map_err(|e| anyhow::anyhow!("{}: {e}; regenerate it", input.display()))?;
    let pb = super::progress_bar(None, "{spinner} relax [{elapsed_precise}] {msg}");
    let log = super::BatchLog::start(&pb, "relax", "");
    let start = Instant::now();
    let steps0 = sim.steps;
    let mut last_checkpoint = sim.steps;
    let write = |sim: &Simulation, path: &Path, at_rest: bool| -> Result<String> {
        let bf = BedFile {
            state: sim.state(),
            config_toml: cfg.to_toml(),
            inputs: vec![(super::file_label(input), input_hash.clone())],
            info: info_of(sim, at_rest),
        };
        write_bed(path, &bf).with_context(|| format!("writing {}", path.display()))
    };
    let mut checkpoint_error = None;
    let stop = prep::relax(&mut sim, &rest, opt.max_steps, |s| {
        let (ke, vmax) = s.kinetic_and_max_speed();
        let rate = (s.steps - steps0) as f64 / start.elapsed().as_secs_f64().max(1e-9);
        pb.set_message(format!(
            "t = {:.2} ms, {} steps ({:.2} Msteps/s), max speed {:.2e} m/s (rest < {:.0e}), KE {:.2e} J, {} contacts",
            s.t * 1e3,
            s.steps,
            rate * 1e-6,
            vmax,
            rest.max_speed,
            ke,
            s.counts.contacts
        ));
        if let Some(cp) = &opt.checkpoint {
            if s.steps - last_checkpoint >= opt.checkpoint_every && checkpoint_error.is_none() {
                last_checkpoint = s.steps;
                if let Err(e) = write(s, cp, false) {
                    checkpoint_error = Some(e);
                }
            }
        }
    });
    pb.finish_and_clear();
    drop(log);
    if let Some(e) = checkpoint_error {
        return Err(e);
    }
    if stop == RelaxStop::TimeCap {
        bail!(
            "the bed was not at rest after {:.3} s of physical time (relax.max_time); \
             max speed {:.2e} m/s. Raise relax.max_time or loosen relax.max_speed",
            sim.t,
            sim.kinetic_and_max_speed().1
        );
    }
    let at_rest = stop == RelaxStop::AtRest;
    write(&sim, out, at_rest)?;
    let info = info_of(&sim, at_rest);
    eprintln!(
        "relax: {} after {} steps ({:.2} ms of physical time, dt = {:.4e} s) in {:.1} s: z_b = {:.3} mm, \
         packing fraction {:.3}, {} contacts, floor force / weight = {:.6} -> {}",
        if at_rest { "at rest" } else { "stopped (step limit), not at rest" },
        sim.steps - steps0,
        sim.t * 1e3,
        sim.params.dt,
        start.elapsed().as_secs_f64(),
        info.z_b * 1e3,
        info.packing_fraction.unwrap_or(f64::NAN),
        sim.counts.contacts,
        info.floor_force_over_weight.unwrap_or(f64::NAN),
        out.display()
    );
    Ok(())
}
