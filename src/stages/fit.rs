//! `splash fit`: fit the weighted distributions of a weighted file (docs/model.md §8) and write a
//! fits file and the study's Table 1 (CSV and Markdown).
//!
//! Per impact speed and population (all ejecta, rebound only, bed only):
//! - ejection angle: (1/A) exp(−θ/B) on [fit.angle_min, fit.angle_max] by least squares on the
//!   probability-per-degree histogram (the published method; `angle_exp_ls`) and by maximum
//!   likelihood of the truncated exponential (`angle_exp_ml`; its A normalises the curve on the
//!   fit range, so only B compares with the LS fit), and by an unweighted straight line
//!   through the logarithm of the histogram (`angle_exp_loglin`, what a plotting program's
//!   "exponential fit" does: a likely reading of the published method);
//! - v*: alpha × log-normal(mu, sigma) by least squares on the per-unit-v* histogram
//!   (`vstar_lognormal_ls`); log-normal, gamma, Maxwell and Lévy by maximum likelihood, ranked
//!   by AIC, smallest first (`vstar_*_ml`, attribute `aic_rank`, 1 = best);
//! - uncertainties: the fits' standard errors, and bootstrap standard errors and 95% percentile
//!   intervals from `[fit] bootstrap_resamples` resamples of whole injections (an impact's
//!   ejecta are not independent), weights recomputed for the cells drawn, v* renormalised by
//!   each resample's own mean speed.
//!
//! The weighted file carries every ejectum with its injection, so this stage needs no other
//! input. Table 1 has one row per speed (fits to all ejecta, the rebound included, as the
//! study did; B and sigma of the bed-only and rebound-only fits beside them) and a last row
//! with the wind-tunnel reference fits of `data/reference.toml` (the built-in copy or
//! `--reference`), whose hash the fits file records as its input "reference".
//!
//! With `[weighting] time_windows`, each ejection-time window's bed ejecta are fitted too
//! (`analysis::time_windows`).
//!
//! The fits, their bootstrap and Table 1 are `analysis`'s; this stage reads the weighted file,
//! calls them and writes the fits file and the tables.
//!
//! The `[fit]` section is the given config's (`--config`), else the one stored in the weighted
//! file; everything else (the weighting the bootstrap recomputes) is the weighted file's.

use crate::analysis::{bootstraps, population_fits, table1, table_text, SpeedRow};
use crate::config::Config;
use crate::io::analysis_file::{read_weighted, write_fits, FitsFile, WeightedFile};
use crate::io::h5::H5File;
use crate::params::{FitParams, WeightParams};
use crate::reference::Reference;
use crate::weighting::Population;
use anyhow::Result;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::analysis::angle_ls_options;

/// The Table 1 path's Markdown sibling: `table1.csv` -> `table1.md`.
pub fn markdown_path(csv: &Path) -> PathBuf {
    csv.with_extension("md")
}

/// Fit the weighted distributions (exponential, log-normal, others ranked by AIC) with
/// bootstrap intervals over whole injections; write fits.h5 and Table 1.
#[derive(clap::Args)]
pub struct FitArgs {
    /// The weighted file (from `splash weight`).
    #[arg(long)]
    pub weighted: PathBuf,
    /// Output fits file, e.g. fits.h5.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write Table 1 as CSV here, and as Markdown beside it (same name, .md).
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// Take the [fit] section from this config instead of the weighted file's (the
    /// weighting stays the weighted file's).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Reference values to set beside the results (default: the copy of
    /// data/reference.toml built into splash); their hash is recorded in the output.
    #[arg(long)]
    pub reference: Option<PathBuf>,
}

pub fn run(opt: &FitArgs) -> Result<()> {
    run_with(opt, &Reference::load(opt.reference.as_deref())?)
}

/// [`run`] with the reference values already loaded (`opt.reference` is not read again).
pub fn run_with(opt: &FitArgs, reference: &Reference) -> Result<()> {
    let (weighted, out) = (opt.weighted.as_path(), opt.out.as_path());
    super::check_distinct(weighted, out)?;
    let (wf, hash, cfg) = read_inputs(weighted, opt.config.as_deref())?;
    // What fit reads: its own [fit] section, and the weighting the weighted file was made with.
    let fp: FitParams = cfg.fit.clone();
    let wp = WeightParams::of(&cfg);
    let pb = super::progress_bar(
        Some((wf.speeds.len() * 3) as u64),
        "fit {bar:30} {pos}/{len} speed x population, ETA {eta}",
    );
    let boots = bootstraps(&fp, &wp, &wf.speeds, &|| pb.inc(1));
    let mut warn = |w: String| eprintln!("splash fit: {w}");
    let mut fits = Vec::new();
    // Table 1 rows: per speed, population -> BOOT name -> (value, se, ci low, ci high).
    let mut rows: Vec<SpeedRow> = vec![];
    for (k, s) in wf.speeds.iter().enumerate() {
        let mut populations = BTreeMap::new();
        for pop in Population::ALL {
            let b = &boots[k * Population::ALL.len() + pop as usize];
            let p = population_fits(&fp, &wp, (k, s), pop, b, &mut warn);
            fits.extend(p.fits);
            populations.insert(pop.as_str(), p.cells);
        }
        rows.push(SpeedRow {
            speed: s.speed,
            populations,
        });
    }
    pb.finish_and_clear();
    let speed_of = |k: usize| wf.speeds.get(k).map_or(f64::NAN, |s| s.speed);
    fits.extend(crate::analysis::time_windows::fits(
        &wf.time_windows,
        speed_of,
        &mut warn,
    ));
    let a_per_bin = fp.angle_normalisation == crate::config::AngleNormalisation::FractionPerBin;
    let f = FitsFile {
        config_toml: cfg.to_toml(),
        inputs: vec![
            (super::file_label(weighted), hash),
            ("reference".to_string(), reference.sha256().to_string()),
        ],
        fits,
        table1: table1(&rows, reference, a_per_bin),
    };
    write_fits(out, &f)?;
    println!(
        "splash fit: {} fits of {} speeds -> {}",
        f.fits.len(),
        wf.speeds.len(),
        out.display()
    );
    write_tables(&f, opt.table.as_deref())
}

/// The weighted file, its content hash, and the config: the weighted file's, with the `[fit]`
/// section of `config` if given.
fn read_inputs(weighted: &Path, config: Option<&Path>) -> Result<(WeightedFile, String, Config)> {
    let wf = read_weighted(weighted)?;
    let hash = H5File::open(weighted)?.attr_str("/", "content_sha256")?;
    let mut cfg = Config::from_toml(
        &wf.config_toml,
        &format!("{} (stored config)", weighted.display()),
    )?;
    if let Some(p) = config {
        cfg.fit = Config::load(p)?.fit;
    }
    Ok((wf, hash, cfg))
}

/// Print Table 1 (Markdown) and write it as CSV to `table` and as Markdown beside it.
fn write_tables(f: &FitsFile, table: Option<&Path>) -> Result<()> {
    let (csv, md) = table_text(&f.table1);
    print!("{md}");
    if let Some(p) = table {
        crate::io::h5::write_atomic(p, csv.as_bytes())?;
        let mp = markdown_path(p);
        crate::io::h5::write_atomic(&mp, md.as_bytes())?;
        println!(
            "splash fit: Table 1 -> {} and {}",
            p.display(),
            mp.display()
        );
    }
    Ok(())
}
