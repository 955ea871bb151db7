//! `splash weight`: superpose the impact-angle cells of every impact speed of an ejecta file
//! with the weights of config section `[weighting]` (docs/model.md §7) and write the weighted
//! distributions — ejection angle and v* = vₑ/⟨vₑ⟩ for all ejecta, the rebound only and bed
//! ejecta only — with the per-ejectum samples and their injections (for the bootstrap of
//! `splash fit`) to a weighted file. The config is the one given or the one stored in the
//! (first) ejecta file. Several ejecta files of the same bed and mode (sweeps with different
//! master seeds, say) are pooled: their injections together, in the order the files are given.
//! `[weighting] height` picks the ejection height whose records are analysed, `[weighting]
//! velocity` the velocity (at the z0 crossing, or at lift-off), `[weighting] bed` one bed of a
//! several-bed sweep. With `[weighting] time_windows`, each window's bed ejecta (by the time of
//! their z0 crossing since the incident grain's first contact) are stored per speed too, with
//! their v* and v_z* and weights, for `splash fit` to fit. The selection and the weighting are
//! `weighting::select`'s.

use crate::config::Config;
use crate::io::analysis_file::{write_weighted, WeightedFile};
use crate::params::WeightParams;
use crate::weighting::{speed_groups, weigh_speeds, weight_kind};
use anyhow::Result;
use std::path::PathBuf;

/// Superpose the impact-angle cells of each speed with the weights of [weighting].
#[derive(clap::Args)]
pub struct WeightArgs {
    /// The ejecta file (from `splash inject` or `splash merge`). Repeat it to pool sweeps of
    /// the same bed and mode run with different master seeds.
    #[arg(long, required = true)]
    pub ejecta: Vec<PathBuf>,
    /// Use this config instead of the one stored in the ejecta file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output weighted file, e.g. weighted.h5.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: &WeightArgs) -> Result<()> {
    let (files, out) = (a.ejecta.as_slice(), a.out.as_path());
    for f in files {
        super::check_distinct(f, out)?;
    }
    let (e, inputs) = super::read_pooled_ejecta(files)?;
    let ejecta = &files[0];
    let cfg = match &a.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &e.config_toml,
            &format!("{} (stored config)", ejecta.display()),
        )?,
    };
    if e.shard.is_some() {
        eprintln!(
            "splash weight: warning: {} is one shard of a sweep; merge the shards first for \
             the whole study",
            ejecta.display()
        );
    }
    let wp = WeightParams::of(&cfg);
    let (speeds, time_windows) = weigh_speeds(&wp, speed_groups(&wp, &e, ejecta)?);
    let f = WeightedFile {
        config_toml: cfg.to_toml(),
        inputs,
        weight_kind: weight_kind(&wp.weights),
        per_injection: wp.per_injection,
        speeds,
        time_windows,
    };
    write_weighted(out, &f)?;
    let n: usize = f.speeds.iter().map(|s| s.impacts.len()).sum();
    println!(
        "splash weight: {} speeds, {n} injections -> {}",
        f.speeds.len(),
        out.display()
    );
    for s in &f.speeds {
        let all = &s.populations[0];
        println!(
            "  v_i = {} m/s: {} ejecta, <v_e> = {:.4} m/s",
            s.speed, all.n_ejecta, all.mean_speed
        );
    }
    Ok(())
}
