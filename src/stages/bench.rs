//! `splash bench`: the engine's speed on a bed, one thread, the exact computation (every grain
//! integrated every step) at the bed config's time step.

use crate::config::Config;
use crate::dem::Simulation;
use crate::io::bed_file::read_bed;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

pub fn run(bed_path: &Path, steps: u64, repeats: u32) -> Result<()> {
    let bed = read_bed(bed_path)?;
    let cfg = Config::from_toml(&bed.config_toml, &bed_path.display().to_string())?;
    let params = cfg.sim_params();
    let n = bed.state.grains.len();
    println!(
        "bed {}: {} grains, {} floor grains, {} contacts",
        bed_path.display(),
        n,
        bed.state.floor.x.len(),
        bed.state.contacts.len()
    );
    println!(
        "dt = {:.4e} s (t_c,min / {}), skin = {:.1} um, {} steps per run, {} runs",
        params.dt,
        cfg.integration.steps_per_contact,
        params.skin * 1e6,
        steps,
        repeats
    );
    let mut per = Vec::new();
    for r in 0..repeats.max(1) {
        let mut sim = Simulation::new(params, bed.state.clone()).map_err(anyhow::Error::msg)?;
        let t0 = Instant::now();
        sim.run(steps);
        let secs = t0.elapsed().as_secs_f64();
        let ns = secs * 1e9 / (steps as f64 * n as f64);
        println!(
            "run {}: {:.3} s, {:.2} ns per grain-step, {} list builds, {} listed pairs ({} in contact), {} floor pairs",
            r + 1,
            secs,
            ns,
            sim.list_builds(),
            sim.listed_pairs().0,
            sim.counts.contacts,
            sim.listed_pairs().1
        );
        per.push(ns);
    }
    per.sort_by(f64::total_cmp);
    println!("ns per grain-step: {:.2}", per[per.len() / 2]);
    Ok(())
}
