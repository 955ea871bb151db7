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
//! (`super::time_windows`).
//!
//! The `[fit]` section is the given config's (`--config`), else the one stored in the weighted
//! file; everything else (the weighting the bootstrap recomputes) is the weighted file's.

use crate::config::{AngleErrors, AngleNormalisation, Config, FitSection};
use crate::io::analysis_file::{read_weighted, write_fits, FitsFile, StoredFit, StoredParam};
use crate::io::h5::{Attr, H5File};
use crate::io::table::Table;
use crate::params::{FitParams, WeightParams};
use crate::reference::{Reference, Table1Row};
use crate::stats::bootstrap_groups;
use crate::stats::lsq::{fit_loglin_exponential, fit_ls_exponential, fit_ls_lognormal};
use crate::stats::mle::{fit_lognormal, fit_truncated_exponential};
use crate::stats::{rank_speed_fits, FitResult, LsOptions, LsWeighting, Normalisation};
use crate::weighting::{distributions, figures, weigh, Distributions, Impact, Population};
use anyhow::Result;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The parameters tracked by the bootstrap, in order: the core fits' (`core_values`), then the
/// figures of `figure_values`.
pub(crate) const BOOT: [&str; 13] = [
    "ls:A",
    "ls:B",
    "ml:B",
    "ls:alpha",
    "ls:mu",
    "ls:sigma",
    "ml:mu",
    "ml:sigma",
    "loglin:A",
    "loglin:B",
    "figures:per_impact",
    "figures:mean_speed",
    "figures:backward_fraction",
];

/// The figures of one population that are not fits (`weighting::figures`), in `BOOT` order,
/// from its weighted sample `s` and distributions `d`.
fn figure_values(
    draw: &[&Impact],
    cw: &[f64],
    pop: Population,
    s: &[(f64, f64, f64)],
    d: &Distributions,
) -> [f64; 3] {
    let f = figures(draw, cw, pop, s, d.mean_speed);
    [f.per_impact, f.mean_speed, f.backward_fraction]
}

pub(crate) struct Core {
    angle_ls: Option<FitResult>,
    angle_loglin: Option<FitResult>,
    angle_ml: Option<FitResult>,
    vstar_ls: Option<FitResult>,
    vstar_ml: Option<FitResult>,
}

/// The options of the ejection-angle least squares that `[fit]` sets: the range, the
/// normalisation (`angle_normalisation`: per degree with bin averages, or fraction of all ejecta
/// per bin at the bin centres) and the errors (`angle_errors`).
pub fn angle_ls_options(f: &FitSection) -> LsOptions {
    let fraction = f.angle_normalisation == AngleNormalisation::FractionPerBin;
    LsOptions {
        normalisation: if fraction {
            Normalisation::Fraction
        } else {
            Normalisation::Density
        },
        bin_average: !fraction,
        weighting: match f.angle_errors {
            AngleErrors::Poisson => LsWeighting::PoissonModel,
            AngleErrors::Unweighted => LsWeighting::Unweighted,
        },
        ..LsOptions::with_range(f.angle_min, f.angle_max)
    }
}

pub(crate) fn core_fits(d: &Distributions, amin: f64, amax: f64) -> Core {
    core_fits_with(d, &LsOptions::with_range(amin, amax), amin, amax)
}

/// [`core_fits`] with the ejection-angle least squares of `angle` ([`angle_ls_options`]).
pub(crate) fn core_fits_with(d: &Distributions, angle: &LsOptions, amin: f64, amax: f64) -> Core {
    let angle_ls = fit_ls_exponential(&d.angle, angle).ok().map(|f| f.result);
    let angle_ml = fit_truncated_exponential(&d.angles, Some(&d.weights), amin, amax)
        .ok()
        .map(|f| f.result);
    let angle_loglin = fit_loglin_exponential(&d.angle, &LsOptions::with_range(amin, amax)).ok();
    let vstar_ls = fit_ls_lognormal(&d.vstar, &LsOptions::default())
        .ok()
        .map(|f| f.result);
    let vstar_ml = fit_lognormal(&d.vstars, Some(&d.weights))
        .ok()
        .map(|f| f.result);
    Core {
        angle_ls,
        angle_loglin,
        angle_ml,
        vstar_ls,
        vstar_ml,
    }
}

pub(crate) fn core_values(c: &Core) -> Vec<f64> {
    let v = |r: &Option<FitResult>, n: &str| r.as_ref().map_or(f64::NAN, |r| r.value(n));
    vec![
        v(&c.angle_ls, "A"),
        v(&c.angle_ls, "B"),
        v(&c.angle_ml, "B"),
        v(&c.vstar_ls, "alpha"),
        v(&c.vstar_ls, "mu"),
        v(&c.vstar_ls, "sigma"),
        v(&c.vstar_ml, "mu"),
        v(&c.vstar_ml, "sigma"),
        v(&c.angle_loglin, "A"),
        v(&c.angle_loglin, "B"),
    ]
}

/// Bootstrap summary of one parameter: (std error, ci low, ci high).
type Boot = (f64, f64, f64);

/// Resample whole injections; every replicate refits the core fits. Returns one summary per
/// entry of `BOOT` (NaN where fewer than 2 replicates were finite).
fn bootstrap(
    fp: &FitParams,
    wp: &WeightParams,
    impacts: &[Impact],
    cw: &[f64],
    pop: Population,
    speed_index: usize,
) -> Vec<Boot> {
    let reps: RefCell<Vec<Vec<f64>>> = RefCell::new(Vec::new());
    let (amin, amax) = (fp.angle_min, fp.angle_max);
    let seed = fp.seed ^ ((speed_index as u64) << 8) ^ (pop as u64);
    let angle_opts = angle_ls_options(fp);
    let _ = bootstrap_groups(
        impacts,
        |draw: &[&Impact]| {
            let s = weigh(draw, cw, wp.per_injection, pop);
            let d = distributions(&wp.bins, &s);
            let mut v = core_values(&core_fits_with(&d, &angle_opts, amin, amax));
            v.extend(figure_values(draw, cw, pop, &s, &d));
            let first = v[0];
            reps.borrow_mut().push(v);
            if first.is_finite() {
                first
            } else {
                0.0
            }
        },
        fp.bootstrap_resamples,
        seed,
    );
    let reps = reps.into_inner();
    // The first call of the statistic is the estimate on the original groups.
    let reps = &reps[1.min(reps.len())..];
    (0..BOOT.len())
        .map(|k| {
            let mut v: Vec<f64> = reps
                .iter()
                .map(|r| r[k])
                .filter(|x| x.is_finite())
                .collect();
            if v.len() < 2 {
                return (f64::NAN, f64::NAN, f64::NAN);
            }
            v.sort_by(f64::total_cmp);
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (
                var.sqrt(),
                crate::stats::bootstrap::quantile(&v, 0.025),
                crate::stats::bootstrap::quantile(&v, 0.975),
            )
        })
        .collect()
}

fn units_of(variable: &str, param: &str) -> &'static str {
    match (variable, param) {
        ("angle", "A") | ("angle", "B") => "deg",
        _ => "1",
    }
}

fn stored_fit(
    r: &FitResult,
    name: &str,
    variable: &str,
    (k, speed, pop): (usize, f64, Population),
    boot: &BTreeMap<&str, Boot>,
    boot_prefix: &str,
    n_boot: usize,
) -> StoredFit {
    let mut attrs: BTreeMap<String, Attr> = BTreeMap::new();
    let mut put = |n: &str, v: Attr| {
        attrs.insert(n.to_string(), v);
    };
    put("family", r.family.as_str().into());
    put("method", r.method.as_str().into());
    put(
        "variable",
        if variable == "angle" {
            "ejection angle theta_e (deg)"
        } else {
            "v* = v_e / <v_e> (dimensionless)"
        }
        .into(),
    );
    put("range_lo", r.range.0.into());
    put("range_hi", r.range.1.into());
    put(
        "normalisation",
        r.normalisation
            .clone()
            .map(|n| {
                if variable == "angle" && n.contains("fraction") {
                    format!("{n}: fraction of all ejecta per bin, the curve at the bin centres")
                } else if variable == "angle" {
                    format!("{n}: probability per degree")
                } else {
                    format!("{n}: probability per unit v*")
                }
            })
            .unwrap_or_else(|| "none (maximum likelihood on the weighted sample)".into())
            .into(),
    );
    put("weighting", r.weighting.as_str().into());
    put("n_used", (r.n_used as u64).into());
    put("n_effective", r.n_effective.into());
    let g = &r.gof;
    for (n, v) in [
        ("chi2", g.chi2),
        ("chi2_per_dof", g.chi2_per_dof),
        ("log_likelihood", g.log_likelihood),
        ("aic", g.aic),
        ("ks_distance", g.ks_distance),
    ] {
        if let Some(v) = v {
            put(n, v.into());
        }
    }
    if let Some(d) = g.dof {
        put("dof", (d as u64).into());
    }
    put("bootstrap_resamples", (n_boot as u64).into());
    put(
        "bootstrap",
        "whole injections resampled with replacement; 95% percentile interval".into(),
    );
    let per_bin = r
        .normalisation
        .as_deref()
        .is_some_and(|n| n.contains("fraction"));
    let params = r
        .params
        .iter()
        .map(|p| {
            let b = boot
                .get(format!("{boot_prefix}:{}", p.name).as_str())
                .copied()
                .unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            StoredParam {
                name: p.name.clone(),
                units: if per_bin && p.name == "A" {
                    "1"
                } else {
                    units_of(variable, &p.name)
                }
                .into(),
                value: p.value,
                std_error: p.std_error,
                bootstrap_std_error: b.0,
                ci_low: b.1,
                ci_high: b.2,
                derived: p.derived,
            }
        })
        .collect();
    StoredFit {
        speed_index: k,
        speed,
        population: pop.as_str().into(),
        name: name.into(),
        attrs,
        params,
    }
}

/// The group `figures` of one speed and population: ejecta per impact, mean ejection speed and
/// backward fraction (`weighting::figures`), each with its bootstrap interval.
fn stored_figures(
    values: [f64; 3],
    (k, speed, pop): (usize, f64, Population),
    boot: &BTreeMap<&str, Boot>,
    n_boot: usize,
) -> StoredFit {
    let mut attrs: BTreeMap<String, Attr> = BTreeMap::new();
    attrs.insert(
        "description".into(),
        "weighted figures, not fits: per_impact = sum over angle cells of the cell weight x the \
         cell's mean number of ejecta of the population per impact; mean_speed and \
         backward_fraction (theta_e > 90 deg) weighted as the histograms are"
            .into(),
    );
    attrs.insert("bootstrap_resamples".into(), (n_boot as u64).into());
    attrs.insert(
        "bootstrap".into(),
        "whole injections resampled with replacement; 95% percentile interval".into(),
    );
    let params = [
        ("per_impact", "1"),
        ("mean_speed", "m/s"),
        ("backward_fraction", "1"),
    ]
    .iter()
    .zip(values)
    .map(|(&(name, units), value)| {
        let b = boot
            .get(format!("figures:{name}").as_str())
            .copied()
            .unwrap_or((f64::NAN, f64::NAN, f64::NAN));
        StoredParam {
            name: name.into(),
            units: units.into(),
            value,
            std_error: f64::NAN,
            bootstrap_std_error: b.0,
            ci_low: b.1,
            ci_high: b.2,
            derived: false,
        }
    })
    .collect();
    StoredFit {
        speed_index: k,
        speed,
        population: pop.as_str().into(),
        name: "figures".into(),
        attrs,
        params,
    }
}

/// On small samples the least-squares log-normal can collapse onto one histogram bin: sigma far
/// narrower than a bin (in ln v*, a bin near v* = 1 is about its width wide) or not determined
/// at all (standard error above the value). Such a fit is kept but flagged; read the
/// maximum-likelihood fit beside it.
fn ls_lognormal_warning(sigma: f64, se: f64, bin_width: f64) -> Option<String> {
    let collapsed = sigma.abs() < 0.5 * bin_width;
    let undetermined = se.is_nan() || se > sigma.abs();
    (collapsed || undetermined).then(|| {
        format!(
            "the least-squares log-normal is degenerate (sigma = {sigma:.3e} +- {se:.3e}, a v* bin is \
             {bin_width}): too few ejecta for a histogram fit; use the maximum-likelihood fit \
             (vstar_lognormal_ml)"
        )
    })
}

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
    let table = opt.table.as_deref();
    let wf = read_weighted(weighted)?;
    let hash = H5File::open(weighted)?.attr_str("/", "content_sha256")?;
    let mut cfg = Config::from_toml(
        &wf.config_toml,
        &format!("{} (stored config)", weighted.display()),
    )?;
    if let Some(p) = &opt.config {
        cfg.fit = Config::load(p)?.fit;
    }
    // What fit reads: its own [fit] section, and the weighting the weighted file was made with.
    let fp: FitParams = cfg.fit.clone();
    let wp = WeightParams::of(&cfg);
    let (amin, amax) = (fp.angle_min, fp.angle_max);
    let n_boot = fp.bootstrap_resamples;
    let a_per_bin = fp.angle_normalisation == AngleNormalisation::FractionPerBin;
    let pb = super::progress_bar(
        Some((wf.speeds.len() * 3) as u64),
        "fit {bar:30} {pos}/{len} speed x population, ETA {eta}",
    );
    // The bootstraps, the costly part, one job per (speed, population), in parallel: each
    // has its own seed, so the result does not depend on the thread count.
    let jobs: Vec<(usize, Population)> = (0..wf.speeds.len())
        .flat_map(|k| Population::ALL.map(|pop| (k, pop)))
        .collect();
    let boots: Vec<Vec<Boot>> = {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|&(k, pop)| {
                let s = &wf.speeds[k];
                let b = bootstrap(&fp, &wp, &s.impacts, &s.cell_weights, pop, k);
                pb.inc(1);
                b
            })
            .collect()
    };
    let mut fits = Vec::new();
    // Table 1 rows: per speed, population -> BOOT name -> (value, se, ci low, ci high).
    let mut rows: Vec<Row> = vec![];
    for (k, s) in wf.speeds.iter().enumerate() {
        let refs: Vec<&Impact> = s.impacts.iter().collect();
        let mut row = BTreeMap::new();
        for pop in Population::ALL {
            let smp = weigh(&refs, &s.cell_weights, wp.per_injection, pop);
            let d = distributions(&wp.bins, &smp);
            let core = core_fits_with(&d, &angle_ls_options(&fp), amin, amax);
            let b = &boots[k * Population::ALL.len() + pop as usize];
            let boot: BTreeMap<&str, Boot> = BOOT.iter().copied().zip(b.iter().copied()).collect();
            let key = (k, s.speed, pop);
            let mut prow = BTreeMap::new();
            for (name, var, prefix, r) in [
                ("angle_exp_ls", "angle", "ls", &core.angle_ls),
                ("angle_exp_ml", "angle", "ml", &core.angle_ml),
                ("angle_exp_loglin", "angle", "loglin", &core.angle_loglin),
                ("vstar_lognormal_ls", "vstar", "ls", &core.vstar_ls),
            ] {
                match r {
                    Some(r) => {
                        for p in &r.params {
                            let bk = format!("{prefix}:{}", p.name);
                            if let Some(&(boot_se, lo, hi)) = boot.get(bk.as_str()) {
                                let nm: &str = BOOT.iter().find(|x| **x == bk).copied().unwrap();
                                prow.insert(
                                    nm,
                                    Cell {
                                        value: p.value,
                                        se: p.std_error,
                                        boot_se,
                                        lo,
                                        hi,
                                    },
                                );
                            }
                        }
                        let mut f = stored_fit(r, name, var, key, &boot, prefix, n_boot);
                        let sigma = r.params.iter().find(|p| p.name == "sigma");
                        let warn = sigma
                            .filter(|_| name == "vstar_lognormal_ls")
                            .and_then(|p| {
                                ls_lognormal_warning(p.value, p.std_error, wp.bins.vstar_bin_width)
                            });
                        if let Some(w) = warn {
                            eprintln!("splash fit: v_i = {} m/s, {}: {w}", s.speed, pop.as_str());
                            f.attrs.insert("warning".into(), w.as_str().into());
                        }
                        fits.push(f);
                    }
                    None => eprintln!(
                        "splash fit: v_i = {} m/s, {}: the {name} fit failed (too few ejecta?)",
                        s.speed,
                        pop.as_str()
                    ),
                }
            }
            match rank_speed_fits(&d.vstars, Some(&d.weights)) {
                Ok(ranked) => {
                    for (i, r) in ranked.iter().enumerate() {
                        let name = format!("vstar_{}_ml", r.family.to_lowercase().replace('-', ""));
                        let mut f = stored_fit(r, &name, "vstar", key, &boot, "ml", n_boot);
                        if r.family != "log-normal" {
                            for p in &mut f.params {
                                (p.bootstrap_std_error, p.ci_low, p.ci_high) =
                                    (f64::NAN, f64::NAN, f64::NAN);
                            }
                        }
                        f.attrs.insert("aic_rank".into(), ((i + 1) as u64).into());
                        f.attrs.insert(
                            "ranking".into(),
                            "AIC = 2k - 2 ln L of the weighted ML fits, 1 = best".into(),
                        );
                        fits.push(f);
                    }
                }
                Err(e) => eprintln!(
                    "splash fit: v_i = {} m/s, {}: speed families: {e}",
                    s.speed,
                    pop.as_str()
                ),
            }
            fits.push(stored_figures(
                figure_values(&refs, &s.cell_weights, pop, &smp, &d),
                key,
                &boot,
                n_boot,
            ));
            if pop == Population::All {
                // A as the fraction of all ejecta per angle bin (the paper's normalisation):
                // the density fit's A divided by the bin width (exact for the bin-averaged
                // curve), or A itself when the fit was made per bin.
                if let Some(&c) = prow.get("ls:A") {
                    let k = if a_per_bin {
                        1.0
                    } else {
                        1.0 / cfg.weighting.angle_bin_width
                    };
                    prow.insert(
                        "ls:A_per_bin",
                        Cell {
                            value: c.value * k,
                            se: c.se * k,
                            boot_se: c.boot_se * k,
                            lo: c.lo * k,
                            hi: c.hi * k,
                        },
                    );
                }
            }
            row.insert(pop.as_str(), prow);
        }
        rows.push((s.speed, row));
    }
    pb.finish_and_clear();
    fits.extend(super::time_windows::fits(&wf.time_windows, |k| {
        wf.speeds.get(k).map_or(f64::NAN, |s| s.speed)
    }));
    let table1 = table1(&rows, reference, a_per_bin);
    let f = FitsFile {
        config_toml: cfg.to_toml(),
        inputs: vec![
            (super::file_label(weighted), hash),
            ("reference".to_string(), reference.sha256().to_string()),
        ],
        fits,
        table1: table1.clone(),
    };
    write_fits(out, &f)?;
    println!(
        "splash fit: {} fits of {} speeds -> {}",
        f.fits.len(),
        wf.speeds.len(),
        out.display()
    );
    let (csv, md) = table_text(&table1);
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

/// One figure of Table 1: the fitted value, its standard error from the fit and from the
/// bootstrap, and the bootstrap 95 % interval.
#[derive(Clone, Copy)]
struct Cell {
    value: f64,
    se: f64,
    boot_se: f64,
    lo: f64,
    hi: f64,
}

const NO_CELL: Cell = Cell {
    value: f64::NAN,
    se: f64::NAN,
    boot_se: f64::NAN,
    lo: f64::NAN,
    hi: f64::NAN,
};

type Row<'a> = (f64, BTreeMap<&'a str, BTreeMap<&'a str, Cell>>);

/// Column (population, parameter) of Table 1, in order.
const COLUMNS: [(&str, &str, &str); 10] = [
    ("all", "ls:A", "A"),
    ("all", "ls:A_per_bin", "A_per_bin"),
    ("all", "ls:B", "B"),
    ("all", "ls:alpha", "alpha"),
    ("all", "ls:mu", "mu"),
    ("all", "ls:sigma", "sigma"),
    ("bed", "ls:B", "B_bed"),
    ("bed", "ls:sigma", "sigma_bed"),
    ("rebound", "ls:B", "B_rebound"),
    ("rebound", "ls:sigma", "sigma_rebound"),
];

/// The columns with a published value beside them (the study's Table 1).
const PUBLISHED: [&str; 6] = ["A", "A_per_bin", "B", "alpha", "mu", "sigma"];
/// The shape parameters compared with the published ones as numbers: (ours − published) / our
/// bootstrap standard error. A and alpha depend on the histogram normalisation and are not.
const COMPARED: [&str; 3] = ["B", "mu", "sigma"];

/// The published value of column `name` in `row`.
fn published_value(row: &Table1Row, name: &str) -> f64 {
    match name {
        "A" | "A_per_bin" => row.a,
        "B" => row.b,
        "alpha" => row.alpha,
        "mu" => row.mu,
        "sigma" => row.sigma,
        _ => f64::NAN,
    }
}

/// Table 1: one row per impact speed (this project's fits, the study's published values and,
/// for B, mu and sigma, the deviation in bootstrap standard errors), then the wind-tunnel row.
/// `a_per_bin`: the angle fit's A is already a fraction per bin (dimensionless).
fn table1(rows: &[Row], r: &Reference, a_per_bin: bool) -> Table {
    let wt = &r.wind_tunnel;
    let mut t = Table::new();
    let mut speed: Vec<f64> = rows.iter().map(|r| r.0).collect();
    speed.push(f64::NAN);
    t.push("speed", "m/s", speed);
    for (pop, key, name) in COLUMNS {
        let units = match name {
            "A_per_bin" => "1",
            "A" if a_per_bin => "1",
            _ if name.starts_with('A') || name.starts_with('B') => "deg",
            _ => "1",
        };
        let cells: Vec<Cell> = rows
            .iter()
            .map(|r| {
                r.1.get(pop)
                    .and_then(|m| m.get(key))
                    .copied()
                    .unwrap_or(NO_CELL)
            })
            .collect();
        let col = |g: fn(&Cell) -> f64, last: f64| -> Vec<f64> {
            cells.iter().map(g).chain(std::iter::once(last)).collect()
        };
        let refv = match name {
            "A" | "A_per_bin" => wt.a.value,
            "B" => wt.b.value,
            "alpha" => wt.alpha.value,
            "mu" => wt.mu(),
            "sigma" => wt.sigma.value,
            _ => f64::NAN,
        };
        t.push(name, units, col(|c| c.value, refv))
            .push(&format!("{name}_se"), units, col(|c| c.se, f64::NAN))
            .push(
                &format!("{name}_boot_se"),
                units,
                col(|c| c.boot_se, f64::NAN),
            )
            .push(&format!("{name}_ci_low"), units, col(|c| c.lo, f64::NAN))
            .push(&format!("{name}_ci_high"), units, col(|c| c.hi, f64::NAN));
        if PUBLISHED.contains(&name) {
            let published: Vec<f64> = rows
                .iter()
                .map(|row| {
                    r.study
                        .table1
                        .row(row.0)
                        .map_or(f64::NAN, |p| published_value(&p, name))
                })
                .collect();
            let mut pc = published.clone();
            pc.push(f64::NAN);
            t.push(&format!("{name}_published"), units, pc);
            if COMPARED.contains(&name) {
                let dev: Vec<f64> = cells
                    .iter()
                    .zip(&published)
                    .map(|(c, p)| (c.value - p) / c.boot_se)
                    .chain(std::iter::once(f64::NAN))
                    .collect();
                t.push(&format!("{name}_dev"), "bootstrap se", dev);
            }
        }
    }
    t
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        String::new()
    }
}

/// (CSV, Markdown) of Table 1.
pub fn table_text(t: &Table) -> (String, String) {
    let mut csv = String::new();
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    csv.push_str("source,");
    csv.push_str(&names.join(","));
    csv.push('\n');
    let col = |n: &str| t.f64(n).unwrap_or(&[]).to_vec();
    let n = t.rows();
    for i in 0..n {
        let src = if i + 1 == n {
            "wind tunnel (Kang et al. 2008)"
        } else {
            "simulation"
        };
        let cells: Vec<String> = names.iter().map(|c| num(col(c)[i])).collect();
        let _ = writeln!(csv, "{src},{}", cells.join(","));
    }
    let mut md = String::new();
    md.push_str(
        "Table 1: fits to the weighted distributions, all ejecta (rebound included) by least \
         squares on the histograms (angle: probability per degree on theta_e in the fit range; \
         v*: probability per unit v*). Value ± the fit's own standard error (its covariance \
         matrix) [bootstrap 95% interval over whole injections; the bootstrap standard errors \
         are in table1.csv]. Rows \"published\": the study's Table 1 (data/reference.toml); for B, \
         mu and sigma, Δ = (this value − published) / this value's bootstrap standard error. A \
         and alpha depend on how a histogram is normalised: both are stated, not compared. A \
         per bin: A with the histogram as the fraction of all ejecta per angle bin (A / bin \
         width), the normalisation under which the published A and B give the published \
         fraction of ejecta above 35 deg (docs/reproduction.md §1); the wind tunnel's A reads \
         the same way.\n\n",
    );
    let heads = [
        "v_i (m/s)",
        "A (deg)",
        "A per bin",
        "B (deg)",
        "alpha",
        "mu",
        "sigma",
        "B bed (deg)",
        "sigma bed",
        "B rebound (deg)",
        "sigma rebound",
    ];
    let _ = writeln!(md, "| {} |", heads.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(heads.len()));
    let get = |name: &str, i: usize| t.f64(name).map_or(f64::NAN, |c| c[i]);
    for i in 0..n {
        let mut cells = vec![if i + 1 == n {
            "wind tunnel".to_string()
        } else {
            format!("{}", col("speed")[i])
        }];
        for (_, _, name) in COLUMNS {
            let v = col(name)[i];
            let se = col(&format!("{name}_se"))[i];
            let lo = col(&format!("{name}_ci_low"))[i];
            let hi = col(&format!("{name}_ci_high"))[i];
            let mut c = if v.is_finite() {
                format!("{v:.3}")
            } else {
                "–".into()
            };
            if se.is_finite() {
                let _ = write!(c, " ± {se:.3}");
            }
            if lo.is_finite() && hi.is_finite() {
                let _ = write!(c, " [{lo:.3}, {hi:.3}]");
            }
            cells.push(c);
        }
        let _ = writeln!(md, "| {} |", cells.join(" | "));
        let published: Vec<String> = COLUMNS
            .iter()
            .map(|(_, _, name)| {
                let p = get(&format!("{name}_published"), i);
                let d = get(&format!("{name}_dev"), i);
                match (p.is_finite(), d.is_finite()) {
                    (false, _) => "–".to_string(),
                    (true, false) => format!("{p:.3}"),
                    (true, true) => format!("{p:.3} (Δ = {d:+.1})"),
                }
            })
            .collect();
        if i + 1 < n && published.iter().any(|c| c != "–") {
            let _ = writeln!(
                md,
                "| {} published | {} |",
                col("speed")[i],
                published.join(" | ")
            );
        }
    }
    (csv, md)
}

#[cfg(test)]
mod tests {
    use super::ls_lognormal_warning;

    #[test]
    fn degenerate_ls_lognormal_is_flagged() {
        // A sensible fit (the wind tunnel's sigma, a tenth of it as error) passes.
        assert!(ls_lognormal_warning(0.668, 0.07, 0.1).is_none());
        // Collapsed onto one bin, or undetermined, or no error at all: flagged.
        assert!(ls_lognormal_warning(0.01, 0.001, 0.1).is_some());
        assert!(ls_lognormal_warning(0.4, 3.0, 0.1).is_some());
        assert!(ls_lognormal_warning(0.4, f64::NAN, 0.1).is_some());
    }
}
