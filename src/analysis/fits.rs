//! The fits of `splash fit` on one population of one impact speed (docs/model.md §8): the core
//! fits (ejection angle by least squares, log-linear and maximum likelihood; v* by least squares
//! and maximum likelihood), their bootstrap over whole injections, and the stored fits and
//! Table 1 cells made of them with the speed families ranked by AIC.

use super::stored::{stored_figures, stored_fit};
use super::table1::Cell;
use crate::config::{AngleErrors, AngleNormalisation, FitSection};
use crate::io::analysis_file::{StoredFit, WeightedSpeed};
use crate::params::{FitParams, WeightParams};
use crate::stats::bootstrap_groups;
use crate::stats::lsq::{fit_loglin_exponential, fit_ls_exponential, fit_ls_lognormal};
use crate::stats::mle::{fit_lognormal, fit_truncated_exponential};
use crate::stats::{rank_speed_fits, FitResult, LsOptions, LsWeighting, Normalisation};
use crate::weighting::{
    distributions, figures, weigh, Distributions, Impact, Population, WeightedEject,
};
use std::cell::RefCell;
use std::collections::BTreeMap;

/// The parameters tracked by the bootstrap, in order: the core fits' (`core_values`), then the
/// figures of `figure_values`.
pub const BOOT: [&str; 13] = [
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
pub fn figure_values(
    draw: &[&Impact],
    cw: &[f64],
    pop: Population,
    s: &[WeightedEject],
    d: &Distributions,
) -> [f64; 3] {
    let f = figures(draw, cw, pop, s, d.mean_speed);
    [f.per_impact, f.mean_speed, f.backward_fraction]
}

/// The core fits of one population's distributions (`None`: the fit failed).
pub struct Core {
    /// Ejection angle, exponential by least squares on the histogram (`angle_exp_ls`).
    pub angle_ls: Option<FitResult>,
    /// Ejection angle, a straight line through the histogram's logarithm (`angle_exp_loglin`).
    pub angle_loglin: Option<FitResult>,
    /// Ejection angle, truncated exponential by maximum likelihood (`angle_exp_ml`).
    pub angle_ml: Option<FitResult>,
    /// v*, alpha × log-normal by least squares on the histogram (`vstar_lognormal_ls`).
    pub vstar_ls: Option<FitResult>,
    /// v*, log-normal by maximum likelihood (`vstar_lognormal_ml`).
    pub vstar_ml: Option<FitResult>,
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

/// The core fits with the default ejection-angle least squares on [amin, amax].
pub fn core_fits(d: &Distributions, amin: f64, amax: f64) -> Core {
    core_fits_with(d, &LsOptions::with_range(amin, amax), amin, amax)
}

/// [`core_fits`] with the ejection-angle least squares of `angle` ([`angle_ls_options`]).
pub fn core_fits_with(d: &Distributions, angle: &LsOptions, amin: f64, amax: f64) -> Core {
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

/// The core fits' parameters in `BOOT` order (NaN for a failed fit).
pub fn core_values(c: &Core) -> Vec<f64> {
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

/// The bootstrap summary of one parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BootSummary {
    /// Standard deviation of the finite replicates.
    pub std_error: f64,
    /// Lower end of the 95 % percentile interval.
    pub ci_low: f64,
    /// Upper end of the 95 % percentile interval.
    pub ci_high: f64,
}

impl BootSummary {
    /// No summary (fewer than 2 finite replicates, or a parameter not bootstrapped).
    pub const NAN: BootSummary = BootSummary {
        std_error: f64::NAN,
        ci_low: f64::NAN,
        ci_high: f64::NAN,
    };
}

/// Resample whole injections; every replicate refits the core fits. Returns one summary per
/// entry of `BOOT` (NaN where fewer than 2 replicates were finite).
pub fn bootstrap(
    fp: &FitParams,
    wp: &WeightParams,
    impacts: &[Impact],
    cw: &[f64],
    pop: Population,
    speed_index: usize,
) -> Vec<BootSummary> {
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
                return BootSummary::NAN;
            }
            v.sort_by(f64::total_cmp);
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            BootSummary {
                std_error: var.sqrt(),
                ci_low: crate::stats::bootstrap::quantile(&v, 0.025),
                ci_high: crate::stats::bootstrap::quantile(&v, 0.975),
            }
        })
        .collect()
}

/// On small samples the least-squares log-normal can collapse onto one histogram bin: sigma far
/// narrower than a bin (in ln v*, a bin near v* = 1 is about its width wide) or not determined
/// at all (standard error above the value). Such a fit is kept but flagged; read the
/// maximum-likelihood fit beside it.
pub fn ls_lognormal_warning(sigma: f64, se: f64, bin_width: f64) -> Option<String> {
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

/// The bootstraps of every (speed, population) of `speeds`, the costly part, one job per
/// (speed, population) in parallel, in the order speed by speed, population by population
/// (`Population::ALL`): each has its own seed, so the result does not depend on the thread
/// count. `done` is called as each job finishes.
pub fn bootstraps(
    fp: &FitParams,
    wp: &WeightParams,
    speeds: &[WeightedSpeed],
    done: &(dyn Fn() + Sync),
) -> Vec<Vec<BootSummary>> {
    use rayon::prelude::*;
    let jobs: Vec<(usize, Population)> = (0..speeds.len())
        .flat_map(|k| Population::ALL.map(|pop| (k, pop)))
        .collect();
    jobs.par_iter()
        .map(|&(k, pop)| {
            let s = &speeds[k];
            let b = bootstrap(fp, wp, &s.impacts, &s.cell_weights, pop, k);
            done();
            b
        })
        .collect()
}

/// The fits of one population of one speed: the stored fits (the core fits, the speed families
/// ranked by AIC, the weighted figures) and the population's Table 1 cells by `BOOT` name.
pub struct PopulationFits {
    pub fits: Vec<StoredFit>,
    pub cells: BTreeMap<&'static str, Cell>,
}

/// Where a fit belongs: (speed index, impact speed, population).
pub type FitKey = (usize, f64, Population);

/// The fits of population `pop` of speed `s` (index `k`) with its bootstrap summaries `boot`
/// (in `BOOT` order, from [`bootstraps`]). A fit that fails or is degenerate is reported
/// through `warn` ("v_i = ... m/s, POP: what").
pub fn population_fits(
    fp: &FitParams,
    wp: &WeightParams,
    (k, s): (usize, &WeightedSpeed),
    pop: Population,
    boot: &[BootSummary],
    warn: &mut dyn FnMut(String),
) -> PopulationFits {
    let refs: Vec<&Impact> = s.impacts.iter().collect();
    let smp = weigh(&refs, &s.cell_weights, wp.per_injection, pop);
    let d = distributions(&wp.bins, &smp);
    let core = core_fits_with(&d, &angle_ls_options(fp), fp.angle_min, fp.angle_max);
    let boot: BTreeMap<&str, BootSummary> =
        BOOT.iter().copied().zip(boot.iter().copied()).collect();
    let key = (k, s.speed, pop);
    let n_boot = fp.bootstrap_resamples;
    let mut out = PopulationFits {
        fits: Vec::new(),
        cells: BTreeMap::new(),
    };
    let mut warn = |w: String| warn(format!("v_i = {} m/s, {}: {w}", s.speed, pop.as_str()));
    core_stored_fits(&core, key, &boot, n_boot, wp, &mut out, &mut warn);
    match rank_speed_fits(&d.vstars, Some(&d.weights)) {
        Ok(ranked) => out
            .fits
            .extend(ranked_stored_fits(&ranked, key, &boot, n_boot)),
        Err(e) => warn(format!("speed families: {e}")),
    }
    out.fits.push(stored_figures(
        figure_values(&refs, &s.cell_weights, pop, &smp, &d),
        key,
        &boot,
        n_boot,
    ));
    if pop == Population::All {
        // A as the fraction of all ejecta per angle bin (the paper's normalisation): the
        // density fit's A divided by the bin width (exact for the bin-averaged curve), or A
        // itself when the fit was made per bin.
        if let Some(&c) = out.cells.get("ls:A") {
            let k = if fp.angle_normalisation == AngleNormalisation::FractionPerBin {
                1.0
            } else {
                1.0 / wp.bins.angle_bin_width
            };
            out.cells.insert("ls:A_per_bin", c.scaled(k));
        }
    }
    out
}

/// The stored core fits of one population and their Table 1 cells (into `out`); a failed or
/// degenerate fit goes to `warn`.
fn core_stored_fits(
    core: &Core,
    key: FitKey,
    boot: &BTreeMap<&str, BootSummary>,
    n_boot: usize,
    wp: &WeightParams,
    out: &mut PopulationFits,
    warn: &mut dyn FnMut(String),
) {
    for (name, var, prefix, r) in [
        ("angle_exp_ls", "angle", "ls", &core.angle_ls),
        ("angle_exp_ml", "angle", "ml", &core.angle_ml),
        ("angle_exp_loglin", "angle", "loglin", &core.angle_loglin),
        ("vstar_lognormal_ls", "vstar", "ls", &core.vstar_ls),
    ] {
        let Some(r) = r else {
            warn(format!("the {name} fit failed (too few ejecta?)"));
            continue;
        };
        for p in &r.params {
            let bk = format!("{prefix}:{}", p.name);
            if let Some(b) = boot.get(bk.as_str()) {
                let nm: &'static str = BOOT.iter().find(|x| **x == bk).copied().unwrap();
                out.cells.insert(nm, Cell::of(p.value, p.std_error, b));
            }
        }
        let mut f = stored_fit(r, name, var, key, boot, prefix, n_boot);
        let sigma = r.params.iter().find(|p| p.name == "sigma");
        let warning = sigma
            .filter(|_| name == "vstar_lognormal_ls")
            .and_then(|p| ls_lognormal_warning(p.value, p.std_error, wp.bins.vstar_bin_width));
        if let Some(w) = warning {
            warn(w.clone());
            f.attrs.insert("warning".into(), w.as_str().into());
        }
        out.fits.push(f);
    }
}

/// The stored maximum-likelihood fits of the speed families, ranked by AIC (`aic_rank`, 1 =
/// best); only the log-normal's parameters carry the bootstrap's intervals.
fn ranked_stored_fits(
    ranked: &[FitResult],
    key: FitKey,
    boot: &BTreeMap<&str, BootSummary>,
    n_boot: usize,
) -> Vec<StoredFit> {
    ranked
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let name = format!("vstar_{}_ml", r.family.to_lowercase().replace('-', ""));
            let mut f = stored_fit(r, &name, "vstar", key, boot, "ml", n_boot);
            if r.family != "log-normal" {
                for p in &mut f.params {
                    (p.bootstrap_std_error, p.ci_low, p.ci_high) = (f64::NAN, f64::NAN, f64::NAN);
                }
            }
            f.attrs.insert("aic_rank".into(), ((i + 1) as u64).into());
            f.attrs.insert(
                "ranking".into(),
                "AIC = 2k - 2 ln L of the weighted ML fits, 1 = best".into(),
            );
            f
        })
        .collect()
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
