//! `splash compare`: are two sweeps statistically the same? Compares a candidate ejecta file
//! (a changed computation: another time step, the free-flight skip, the active set, another
//! build; several files of different master seeds are pooled) with a reference one: per impact
//! speed and over all injections, the mean number of bed ejecta per impact, the rebound
//! restitution (v_out / v_in) and the mean ejection speed of the bed ejecta; with two weighted
//! (or two fits) files also the fitted B (ejection-angle exponential), mu and sigma (log-normal
//! in v*), maximum likelihood, all ejecta.
//!
//! For each figure: the difference candidate - reference and its standard error. Both sweeps
//! run the same plan (same seeds, same launch positions), so the error of a splash figure is
//! that of the paired per-injection differences (for the mean ejection speed, a ratio, of the
//! paired linearised contributions); for fitted parameters it is that of a paired bootstrap
//! (the same resampled injections refitted in both, from the weighted files), or, from two fits
//! files, that of independent samples, sqrt(se_ref^2 + se_cand^2), far larger. Then the
//! difference in units of that error
//! and the 90% interval of the relative difference. The equivalence test (two one-sided
//! tests at 5%) passes when that 90% interval lies inside +-margin of the reference value; mu,
//! a logarithm, is compared through exp(mu), the median of v*. A figure that is merely not
//! significantly different does not pass: its interval must be narrow enough.
//!
//! The statistics are `analysis::comparison`'s and `stats::paired`'s; this stage reads the
//! files, checks that they pair and prints the table.

use crate::analysis::comparison::{
    compare_fits, compare_records, keep_common, paired_fits, same_injections,
};
use crate::config::Config;
use crate::io::analysis_file::{read_fits, read_weighted};
pub use crate::stats::paired::Compared;
use crate::stats::Estimate;
use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// Compare two sweeps of the same plan statistically (e.g. dt against dt/2, or the
/// free-flight skip against the exact computation): bed ejecta per impact, rebound
/// restitution and mean ejection speed per impact speed, and with --fits the fitted B,
/// exp(mu), sigma; each with the 90% interval of the relative difference and an
/// equivalence verdict (the interval inside +-margin).
#[derive(clap::Args)]
pub struct CompareArgs {
    /// The reference ejecta file (the exact computation). Repeat it (and --candidate, in the
    /// same order) to pool sweeps run with different master seeds.
    #[arg(long, required = true)]
    pub reference: Vec<PathBuf>,
    /// The candidate ejecta file.
    #[arg(long, required = true)]
    pub candidate: Vec<PathBuf>,
    /// Fits files of the reference and of the candidate (from `splash fit`): fitted
    /// parameters compared with their independent bootstrap errors.
    #[arg(long, num_args = 2, value_names = ["REFERENCE_FITS", "CANDIDATE_FITS"])]
    pub fits: Option<Vec<PathBuf>>,
    /// Weighted files of the reference and of the candidate (from `splash weight`): the
    /// fitted B, exp(mu), sigma refitted on the same bootstrap resamples of both, so the
    /// error is that of the paired difference (far smaller than with --fits).
    #[arg(long, num_args = 2, value_names = ["REFERENCE_WEIGHTED", "CANDIDATE_WEIGHTED"])]
    pub weighted: Option<Vec<PathBuf>>,
    /// Equivalence margin, a fraction of the reference value.
    #[arg(long, default_value_t = 0.05)]
    pub margin: f64,
    /// Compare only the injections (seed, speed, angle, k) both sides hold, e.g. a sweep
    /// of 25 injections per cell against the first 25 of each cell of a larger one.
    /// Without it, the two must hold the same injections.
    #[arg(long)]
    pub common: bool,
}

/// The two files of `--fits` or `--weighted` (reference, candidate).
fn pair<'a>(flag: &str, files: &'a Option<Vec<PathBuf>>) -> Result<Option<(&'a Path, &'a Path)>> {
    match files.as_deref() {
        None => Ok(None),
        Some([a, b]) => Ok(Some((a.as_path(), b.as_path()))),
        Some(f) => bail!(
            "--{flag}: give two files, the reference's and the candidate's, not {}",
            f.len()
        ),
    }
}

pub fn run(opt: &CompareArgs) -> Result<()> {
    let fits = pair("fits", &opt.fits)?;
    let weighted = pair("weighted", &opt.weighted)?;
    let names = |f: &[PathBuf]| {
        f.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" + ")
    };
    let (mut a, _) = super::read_pooled_ejecta(&opt.reference)?;
    let (mut b, _) = super::read_pooled_ejecta(&opt.candidate)?;
    if opt.common && weighted.is_some() {
        bail!(
            "--common with --weighted: the weighted files hold every injection of their sweeps, \
             so their bootstrap cannot be paired on the common ones; use --fits"
        );
    }
    if opt.common {
        keep_common(&mut a, &mut b);
        if a.records.is_empty() {
            bail!(
                "{} and {} have no injection (seed, speed, angle, k) in common",
                names(&opt.reference),
                names(&opt.candidate)
            );
        }
    }
    if !same_injections(&a, &b) {
        bail!(
            "{} and {} do not hold the same injections (seed, speed, angle, k); compare sweeps of one plan",
            names(&opt.reference),
            names(&opt.candidate)
        );
    }
    let mut rows = compare_records(&a.records, &b.records);
    if let Some((wa, wb)) = weighted {
        let (wa_f, wb_f) = (read_weighted(wa)?, read_weighted(wb)?);
        let cfg = Config::from_toml(
            &wa_f.config_toml,
            &format!("{} (stored config)", wa.display()),
        )?;
        rows.extend(paired_fits(&cfg, &wa_f, &wb_f)?);
    } else if let Some((fa, fb)) = fits {
        rows.extend(compare_fits(&read_fits(fa)?, &read_fits(fb)?));
    }
    println!(
        "reference {} ({} injections, mode {}), candidate {} (mode {})",
        names(&opt.reference),
        a.records.len(),
        a.mode,
        names(&opt.candidate),
        b.mode
    );
    print!("{}", table(&rows, opt.margin));
    Ok(())
}

/// The comparison as a Markdown table. A figure that cannot be computed says why instead of
/// showing NaN (see [`in_se`], [`estimate_cell`], [`interval_cell`]).
pub fn table(rows: &[Compared], margin: f64) -> String {
    let mut s = format!(
        "| quantity | impact speed (m/s) | reference | candidate | difference / se (paired where possible) | 90% interval of the relative difference | equivalent within +-{:.0}% |\n|---|---|---|---|---|---|---|\n",
        margin * 100.0
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.quantity,
            r.speed.map_or("all".to_string(), |v| format!("{v}")),
            estimate_cell(r.reference),
            estimate_cell(r.candidate),
            in_se(r.difference()),
            interval_cell(r),
            if r.equivalent(margin) { "yes" } else { "no" }
        ));
    }
    s
}

/// The difference in units of its standard error. A zero error is not divided by: with every
/// paired difference zero (a sweep compared with itself) the difference is "no difference"
/// rather than 0 / 0 = NaN, and a nonzero difference with zero error (every pair differs by
/// the same amount) is given as that amount. Without values, or with too few for an error,
/// the cell says so.
fn in_se(d: Estimate) -> String {
    if d.mean.is_nan() {
        "n/a (no values)".to_string()
    } else if d.se.is_nan() {
        "n/a (too few values for an error)".to_string()
    } else if d.se > 0.0 {
        format!("{:+.2}", d.mean / d.se)
    } else if d.mean == 0.0 {
        "no difference (se 0)".to_string()
    } else {
        format!("every pair differs by {:+.4} (se 0)", d.mean)
    }
}

/// A value and its standard error, or why either is missing.
fn estimate_cell(e: Estimate) -> String {
    if e.mean.is_nan() {
        "n/a (no values)".to_string()
    } else if e.se.is_nan() {
        format!("{:.4} +- n/a (too few values)", e.mean)
    } else {
        format!("{:.4} +- {:.4}", e.mean, e.se)
    }
}

/// The 90% interval of the relative difference, or why there is none.
fn interval_cell(r: &Compared) -> String {
    let (lo, hi) = r.interval90();
    if lo.is_finite() && hi.is_finite() {
        format!("[{:+.1}%, {:+.1}%]", 100.0 * lo, 100.0 * hi)
    } else if r.reference.mean == 0.0 {
        "n/a (reference value 0)".to_string()
    } else {
        "n/a (no difference or error)".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No cell of the table is NaN: identical sweeps, a constant difference, a group of one
    /// injection, no values at all and a zero reference each say what they are.
    #[test]
    fn the_table_says_why_a_figure_is_missing() {
        let e = |mean: f64, se: f64| Estimate { mean, se };
        let row = |reference: Estimate, candidate: Estimate, paired_se: f64| Compared {
            quantity: "q".into(),
            speed: Some(2.0),
            reference,
            candidate,
            paired_se: Some(paired_se),
        };
        let one = Estimate::of(&[0.3]);
        let none = Estimate::of(&[]);
        assert!(one.se.is_nan() && none.mean.is_nan());
        let cases = [
            (
                row(e(2.5, 0.6), e(2.5, 0.6), 0.0),
                "| no difference (se 0) |",
            ),
            (
                row(e(2.5, 0.6), e(2.6, 0.6), 0.0),
                "| every pair differs by +0.1000 (se 0) |",
            ),
            (row(e(2.5, 0.6), e(2.6, 0.6), 0.05), "| +2.00 |"),
            (
                row(one, one, one.se),
                "| n/a (too few values for an error) |",
            ),
            (row(none, e(0.2, 0.1), 0.1), "| n/a (no values) |"),
            (
                row(e(0.0, 0.0), e(0.0, 0.0), 0.0),
                "| n/a (reference value 0) |",
            ),
        ];
        let rows: Vec<Compared> = cases.iter().map(|c| c.0.clone()).collect();
        let text = table(&rows, 0.05);
        let lines: Vec<&str> = text.lines().skip(2).collect();
        assert_eq!(lines.len(), cases.len());
        for (line, (_, want)) in lines.iter().zip(&cases) {
            assert!(!line.contains("NaN") && !line.contains("inf"), "{line}");
            assert!(line.contains(want), "{line} lacks {want}");
        }
        assert!(
            lines[0].ends_with("| [+0.0%, +0.0%] | yes |"),
            "{}",
            lines[0]
        );
        assert!(lines[3].contains("| 0.3000 +- n/a (too few values) |"));
        assert!(lines[4].contains("| n/a (no values) | 0.2000 +- 0.1000 |"));
    }
}
