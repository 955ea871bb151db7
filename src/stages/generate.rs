//! `splash generate`: a loose random column of the config's bed recipe, at rest above the floor,
//! written as an unrelaxed bed file.

use crate::config::Config;
use crate::io::bed_file::{write_bed, BedFile, BedInfo};
use crate::prep;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Place the bed's grains at random, at rest, in a loose column above the floor.
#[derive(clap::Args)]
pub struct GenerateArgs {
    /// Config file (TOML); defaults to the published study's values.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output bed file (HDF5), e.g. bed_raw.h5.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the random placement (overrides bed.seed of the config).
    #[arg(long)]
    pub seed: Option<u64>,
}

pub fn run(a: &GenerateArgs) -> Result<()> {
    let mut cfg = super::load_config(a.config.as_deref())?;
    if let Some(s) = a.seed {
        cfg.bed.seed = s;
    }
    write_generated(&cfg, &a.out)
}

/// Generate the bed of `cfg` (its `[bed] seed`) and write it to `out`.
pub fn write_generated(cfg: &Config, out: &Path) -> Result<()> {
    let p = prep::GenerateParams::of(cfg);
    let state = prep::generate(&p, p.recipe.seed).map_err(anyhow::Error::msg)?;
    let dt = p.dt;
    let bed = BedFile {
        info: BedInfo::from_state(&state, dt, false),
        state,
        config_toml: cfg.to_toml(),
        inputs: vec![],
    };
    let hash = write_bed(out, &bed).with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "generate: {} grains in a {:.2} mm wide column up to z = {:.2} mm (seed {}) -> {} (content {})",
        bed.state.grains.len(),
        cfg.box_.length * 1e3,
        bed.info.z_b * 1e3,
        cfg.bed.seed,
        out.display(),
        &hash[..12.min(hash.len())]
    );
    Ok(())
}
