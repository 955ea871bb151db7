//! `splash check-stop`: validation of the stopping rule. A sample of the sweep is run, each
//! injection past the rule's stop (to max(2 x its stop time, its stop time + 50 ms) by default),
//! and every grain recorded after the stop is one the rule would have missed. Looser and
//! tighter variants of the rule (other energy fractions, with and without the "nothing
//! airborne" condition) are checked on the same runs. Writes one CSV row per injection and
//! prints the table of misses per variant.

use crate::config::Airborne;
use crate::inject::{plan, probe_stop, StopProbe, StopVariant};
use crate::io::bed_file::read_bed;
use crate::params::InjectParams;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;

/// Validate the stopping rule: run a sample of the sweep past each injection's stop and
/// count the grains that came up to z0 after it, for the config's rule and for looser and
/// tighter variants (energy fractions 1e-1 .. 3e-4, with and without "nothing airborne").
#[derive(clap::Args)]
pub struct CheckStopArgs {
    /// The prepared bed.
    #[arg(long)]
    pub bed: PathBuf,
    /// Sweep and rule from this config (default: the bed's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Counting mode, overriding the config (study | single-impact).
    #[arg(long)]
    pub mode: Option<String>,
    /// Injections per cell of the planned sample.
    #[arg(long, default_value_t = 1)]
    pub per_cell: u64,
    /// Keep only this many injections, spread evenly over the planned ones.
    #[arg(long)]
    pub sample: Option<usize>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run each injection to at least this multiple of its stop time...
    #[arg(long, default_value_t = 2.0)]
    pub factor: f64,
    /// ...and at least this long past it (s).
    #[arg(long, default_value_t = 0.05)]
    pub extra: f64,
    /// CSV table, one row per injection (rows are also appended to OUT.partial.csv as
    /// injections finish).
    #[arg(long)]
    pub out: PathBuf,
}

/// How a variant treats airborne grains: "none" (none may fly), "below-z0", "any".
fn airborne_name(airborne: Option<Airborne>) -> &'static str {
    match airborne {
        Some(Airborne::Nothing) => "none",
        Some(Airborne::BelowZ0) => "below-z0",
        None => "any",
    }
}

/// The variants checked beside the config's own rule.
pub fn variants() -> Vec<StopVariant> {
    let mut v = Vec::new();
    for airborne in [Some(Airborne::Nothing), Some(Airborne::BelowZ0), None] {
        for energy_fraction in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4] {
            v.push(StopVariant {
                energy_fraction,
                airborne,
            });
        }
    }
    v
}

fn header(variants: &[StopVariant]) -> String {
    let mut h = String::from(
        "index,speed_m_s,angle_deg,k,x0_m,rule_stop_s,rule_steps,end_s,end_steps,recorded_by_rule,recorded_in_all",
    );
    for v in variants {
        let tag = format!(
            "f{:e}_airborne_{}",
            v.energy_fraction,
            airborne_name(v.airborne)
        );
        h.push_str(&format!(",{tag}_stop_s,{tag}_steps,{tag}_missed"));
    }
    h
}

fn row(index: u64, k: u64, p: &StopProbe) -> String {
    let e = &p.extended;
    let opt = |x: Option<f64>| x.map_or(String::new(), |t| format!("{t:.6e}"));
    let opts = |x: Option<u64>| x.map_or(String::new(), |s| s.to_string());
    let by_rule = e.ejecta.len() - p.missed(&p.rule);
    let mut r = format!(
        "{index},{},{},{k},{:.9e},{},{},{:.6e},{},{by_rule},{}",
        e.speed,
        e.angle,
        e.x0,
        opt(p.rule.t),
        opts(p.rule.steps),
        e.duration,
        e.steps,
        e.ejecta.len()
    );
    for v in &p.variants {
        r.push_str(&format!(",{},{},{}", opt(v.t), opts(v.steps), p.missed(v)));
    }
    r
}

pub fn run(opt: &CheckStopArgs) -> Result<()> {
    let _lock = crate::io::lock::OutputLock::acquire(&opt.out)?;
    let bed = read_bed(&opt.bed)?;
    let cfg = super::config_for_bed(
        opt.config.as_deref(),
        &bed.config_toml,
        &opt.bed.display().to_string(),
        opt.mode.as_deref(),
    )?;
    let mut params = InjectParams::of(&cfg);
    params.plan.injections_per_cell = opt.per_cell.max(1);
    let all = plan(&params.plan);
    let chosen: Vec<_> = match opt.sample {
        Some(n) if n < all.len() => (0..n).map(|i| all[i * all.len() / n]).collect(),
        _ => all,
    };
    let vars = variants();
    let pool = super::thread_pool(opt.threads)?;
    println!(
        "stopping-rule check: {} injections, mode {}, rule: KE < {:e} E_inc, nothing can reach z0, airborne allowed: {}; each run to max({} x stop, stop + {} ms)",
        chosen.len(),
        cfg.sweep.mode.as_str(),
        cfg.sweep.energy_fraction,
        airborne_name(Some(cfg.sweep.airborne)),
        opt.factor,
        opt.extra * 1e3
    );
    // Rows are appended as injections finish (a partial table survives an interruption);
    // the final table is written in canonical order.
    let partial = opt.out.with_extension("partial.csv");
    let log = Mutex::new({
        let mut f = std::fs::File::create(&partial)
            .with_context(|| format!("cannot write {}", partial.display()))?;
        writeln!(f, "{}", header(&vars))?;
        f
    });
    let pb = super::progress_bar(
        Some(chosen.len() as u64),
        "check-stop [{elapsed_precise}] {bar:30} {pos}/{len} ({per_sec}, ETA {eta})",
    );
    let mut probes: Vec<(u64, u64, StopProbe)> = pool.install(|| {
        chosen
            .par_iter()
            .map(|p| -> Result<(u64, u64, StopProbe)> {
                let probe = probe_stop(
                    &params,
                    &bed.state,
                    &p.launch(params.mode),
                    &vars,
                    opt.factor,
                    opt.extra,
                )
                .map_err(anyhow::Error::msg)?;
                let mut f = log.lock().expect("log lock");
                writeln!(f, "{}", row(p.index, p.k, &probe))?;
                f.flush()?;
                pb.inc(1);
                Ok((p.index, p.k, probe))
            })
            .collect::<Result<Vec<_>>>()
    })?;
    pb.finish_and_clear();
    probes.sort_by_key(|p| p.0);
    let mut text = header(&vars);
    text.push('\n');
    for (i, k, p) in &probes {
        text.push_str(&row(*i, *k, p));
        text.push('\n');
    }
    crate::io::h5::write_atomic(&opt.out, text.as_bytes())?;
    std::fs::remove_file(&partial).ok();
    print!(
        "{}",
        summary(&probes.iter().map(|p| &p.2).collect::<Vec<_>>())
    );
    println!("table: {}", opt.out.display());
    Ok(())
}

/// The table of the note: per variant, how often it held, what it missed, what it cost.
pub fn summary(probes: &[&StopProbe]) -> String {
    let n = probes.len();
    let capped = probes.iter().filter(|p| p.rule.t.is_none()).count();
    let total: usize = probes.iter().map(|p| p.extended.ejecta.len()).sum();
    let rule_missed: usize = probes.iter().map(|p| p.missed(&p.rule)).sum();
    let rule_inj = probes.iter().filter(|p| p.missed(&p.rule) > 0).count();
    let mean_steps = |f: &dyn Fn(&StopProbe) -> Option<u64>| {
        let v: Vec<f64> = probes
            .iter()
            .filter_map(|p| f(p))
            .map(|s| s as f64)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let mut s = format!(
        "{n} injections, {total} grains recorded in the extended runs; rule never held before the cap: {capped}\n\
         rule (config): missed {rule_missed} grains in {rule_inj} injections, mean {:.0} steps to stop\n",
        mean_steps(&|p| p.rule.steps)
    );
    s.push_str("| KE fraction | airborne grains allowed | held in | injections with misses | grains missed | mean steps to stop |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for (vi, v) in probes
        .first()
        .map(|p| p.variants.clone())
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let held = probes.iter().filter(|p| p.variants[vi].t.is_some()).count();
        let inj = probes
            .iter()
            .filter(|p| p.missed(&p.variants[vi]) > 0)
            .count();
        let missed: usize = probes.iter().map(|p| p.missed(&p.variants[vi])).sum();
        s.push_str(&format!(
            "| {:e} | {} | {held}/{n} | {inj} | {missed} | {:.0} |\n",
            v.variant.energy_fraction,
            airborne_name(v.variant.airborne),
            mean_steps(&|p| p.variants[vi].steps)
        ));
    }
    s
}
