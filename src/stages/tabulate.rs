//! `splash tabulate` and `splash bed-variation`: the results of several fits files side by side,
//! as Markdown, for the sensitivity study (`scripts/sensitivity.sh`) and the bed-to-bed
//! variation.
//!
//! `tabulate` gives, per impact speed and row (a fits file, optionally with another ejection-
//! angle fit than the least-squares one): B, A per bin (A with the angle histogram as the
//! fraction of all ejecta per bin, the published A's normalisation: Table 1's `A_per_bin`),
//! exp(μ) and σ of all ejecta, bed ejecta per impact, the backward fraction and the mean
//! ejection speed of all ejecta, the rebound and bed ejecta, each with its bootstrap 95 %
//! interval (from the fits file's `figures` groups, fits and Table 1; nothing is recomputed).
//!
//! `bed-variation` takes one fits file per bed with its bed file and gives the bed's surface
//! figures (`prep::surface`), the same per-speed figures per bed, the spread between beds
//! against the spread within a bed (the beds' standard deviation against their mean bootstrap
//! standard error, and χ²/dof of the beds about their weighted mean), and the correlation over
//! beds of each surface figure with B and with the backward fraction.

use crate::io::analysis_file::{read_fits, FitsFile, StoredFit, StoredParam};
use crate::io::bed_file::read_bed;
use crate::prep::{surface, Surface};
use crate::stats::correlation::{pearson, r_critical, spread, Spread};
use crate::stats::Estimate;
use anyhow::{anyhow, bail, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Set fits files side by side (Markdown): per impact speed, B, A per bin, exp(mu), sigma, bed ejecta
/// per impact, backward fraction and mean ejection speeds, each with its bootstrap 95%
/// interval
#[derive(clap::Args)]
pub struct TabulateArgs {
    /// One row source: LABEL=FITS.h5, or LABEL=FITS.h5#FIT to take B from another angle
    /// fit (angle_exp_ml, angle_exp_loglin; default angle_exp_ls); the path follows the
    /// last `=`. Repeat it.
    #[arg(long = "row", required = true)]
    pub rows: Vec<String>,
    /// Write the table here instead of printing it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The bed-to-bed variation: each bed's surface figures, its fitted figures per speed,
/// the spread between beds against the spread within one, and which surface figure
/// correlates with B and the backward fraction (Markdown)
#[derive(clap::Args)]
pub struct BedVariationArgs {
    /// A bed file. Repeat it, one per --fits, in the same order.
    #[arg(long = "bed", required = true)]
    pub beds: Vec<PathBuf>,
    /// The fits file of that bed's injections alone (`[weighting] bed`).
    #[arg(long = "fits", required = true)]
    pub fits: Vec<PathBuf>,
    /// The fits file of all beds pooled.
    #[arg(long)]
    pub pooled: Option<PathBuf>,
    /// The fits file of the one-bed study, for comparison.
    #[arg(long)]
    pub single: Option<PathBuf>,
    /// Write the report here instead of printing it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One row source: a label, a fits file, and the ejection-angle fit that gives B.
pub struct RowSpec {
    pub label: String,
    pub fits: PathBuf,
    pub angle_fit: String,
}

impl RowSpec {
    /// Parse `LABEL=PATH` or `LABEL=PATH#FIT` (FIT one of angle_exp_ls, angle_exp_ml,
    /// angle_exp_loglin; default angle_exp_ls). The path is what follows the last `=`, so a
    /// label may hold `=` ("h = 1") and a path may not.
    pub fn parse(s: &str) -> Result<RowSpec> {
        let (label, rest) = s
            .rsplit_once('=')
            .ok_or_else(|| anyhow!("--row {s:?}: expected LABEL=FITS.h5 or LABEL=FITS.h5#FIT"))?;
        let (path, fit) = match rest.rsplit_once('#') {
            Some((p, f)) => (p, f),
            None => (rest, "angle_exp_ls"),
        };
        if !["angle_exp_ls", "angle_exp_ml", "angle_exp_loglin"].contains(&fit) {
            bail!(
                "--row {s:?}: the angle fit {fit:?} is not one of angle_exp_ls, angle_exp_ml, \
                 angle_exp_loglin"
            );
        }
        Ok(RowSpec {
            label: label.to_string(),
            fits: PathBuf::from(path),
            angle_fit: fit.to_string(),
        })
    }
}

/// The figures of one speed of one fits file, each (value, ci low, ci high).
#[derive(Clone, Copy, Debug)]
struct SpeedFigures {
    speed: f64,
    b: Val,
    a_per_bin: Val,
    exp_mu: Val,
    sigma: Val,
    per_impact: Val,
    backward: Val,
    v_all: Val,
    v_rebound: Val,
    v_bed: Val,
}

/// A value with its bootstrap standard error and 95 % interval.
#[derive(Clone, Copy, Debug)]
struct Val {
    value: f64,
    se: f64,
    lo: f64,
    hi: f64,
}

const NO_VAL: Val = Val {
    value: f64::NAN,
    se: f64::NAN,
    lo: f64::NAN,
    hi: f64::NAN,
};

impl Val {
    fn of(p: Option<&StoredParam>) -> Val {
        p.map_or(NO_VAL, |p| Val {
            value: p.value,
            se: p.bootstrap_std_error,
            lo: p.ci_low,
            hi: p.ci_high,
        })
    }
    fn exp(self) -> Val {
        Val {
            value: self.value.exp(),
            se: self.value.exp() * self.se,
            lo: self.lo.exp(),
            hi: self.hi.exp(),
        }
    }
    /// The value with its bootstrap standard error.
    fn estimate(self) -> Estimate {
        Estimate {
            mean: self.value,
            se: self.se,
        }
    }
    fn cell(self, digits: usize) -> String {
        if self.value.is_nan() {
            return "–".into();
        }
        if self.lo.is_nan() {
            return format!("{:.*}", digits, self.value);
        }
        format!(
            "{:.*} [{:.*}, {:.*}]",
            digits, self.value, digits, self.lo, digits, self.hi
        )
    }
}

fn find<'a>(f: &'a FitsFile, k: usize, pop: &str, name: &str) -> Option<&'a StoredFit> {
    f.fits
        .iter()
        .find(|x| x.speed_index == k && x.population == pop && x.name == name)
}

/// A as the fraction of all ejecta per angle bin at speed `speed`, of the angle fit
/// `angle_fit`: the least-squares fit's from the stored Table 1 (`A_per_bin`, made by `splash
/// fit`; missing from a fits file made before it), the log-linear fit's as its A (per degree)
/// over the stored config's bin width; none for the maximum-likelihood fit, whose A normalises
/// the curve on the fit range only.
fn a_per_bin(f: &FitsFile, path: &Path, k: usize, speed: f64, angle_fit: &str) -> Result<Val> {
    match angle_fit {
        "angle_exp_ls" => {
            let t = &f.table1;
            let row = t
                .f64("speed")
                .and_then(|s| s.iter().position(|&x| x == speed));
            let at = |c: &str| {
                t.f64(c)
                    .and_then(|v| row.and_then(|i| v.get(i)))
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            Ok(Val {
                value: at("A_per_bin"),
                se: at("A_per_bin_boot_se"),
                lo: at("A_per_bin_ci_low"),
                hi: at("A_per_bin_ci_high"),
            })
        }
        "angle_exp_loglin" => {
            let cfg = crate::config::Config::from_toml(
                &f.config_toml,
                &format!("{} (stored config)", path.display()),
            )?;
            let w = cfg.weighting.angle_bin_width;
            let a = Val::of(find(f, k, "all", angle_fit).and_then(|x| x.param("A")));
            Ok(Val {
                value: a.value / w,
                se: a.se / w,
                lo: a.lo / w,
                hi: a.hi / w,
            })
        }
        _ => Ok(NO_VAL),
    }
}

fn speed_figures(f: &FitsFile, path: &Path, angle_fit: &str) -> Result<Vec<SpeedFigures>> {
    let mut speeds: Vec<(usize, f64)> = f.fits.iter().map(|x| (x.speed_index, x.speed)).collect();
    speeds.dedup();
    if speeds.is_empty() {
        bail!("{}: the fits file holds no fits", path.display());
    }
    if find(f, speeds[0].0, "all", "figures").is_none() {
        bail!(
            "{}: no weighted figures (group speed_K/POP/figures): made by an older splash; \
             rerun `splash fit` on its weighted file",
            path.display()
        );
    }
    speeds
        .iter()
        .map(|&(k, speed)| {
            let p = |pop: &str, fit: &str, name: &str| {
                Val::of(find(f, k, pop, fit).and_then(|x| x.param(name)))
            };
            Ok(SpeedFigures {
                speed,
                b: p("all", angle_fit, "B"),
                a_per_bin: a_per_bin(f, path, k, speed, angle_fit)?,
                exp_mu: p("all", "vstar_lognormal_ls", "mu").exp(),
                sigma: p("all", "vstar_lognormal_ls", "sigma"),
                per_impact: p("bed", "figures", "per_impact"),
                backward: p("all", "figures", "backward_fraction"),
                v_all: p("all", "figures", "mean_speed"),
                v_rebound: p("rebound", "figures", "mean_speed"),
                v_bed: p("bed", "figures", "mean_speed"),
            })
        })
        .collect()
}

const HEADER: &str = "| B (deg) | A per bin | exp(mu) | sigma | bed ejecta per impact | backward fraction | mean v_e all (m/s) | rebound (m/s) | bed (m/s) |";

fn figure_cells(s: &SpeedFigures) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        s.b.cell(1),
        s.a_per_bin.cell(2),
        s.exp_mu.cell(3),
        s.sigma.cell(3),
        s.per_impact.cell(2),
        s.backward.cell(3),
        s.v_all.cell(3),
        s.v_rebound.cell(3),
        s.v_bed.cell(3)
    )
}

/// The Markdown table of `rows`: per speed (in order), one line per row.
pub fn tabulate(rows: &[RowSpec]) -> Result<String> {
    let mut data = Vec::new();
    for r in rows {
        let f = read_fits(&r.fits)?;
        data.push((r, speed_figures(&f, &r.fits, &r.angle_fit)?));
    }
    let mut speeds: Vec<f64> = data
        .iter()
        .flat_map(|(_, v)| v.iter().map(|s| s.speed))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let mut out =
        format!("| v_i (m/s) | choice {HEADER}\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for v in speeds {
        for (r, figs) in &data {
            if let Some(s) = figs.iter().find(|s| s.speed == v) {
                writeln!(out, "| {v} | {} {}", r.label, figure_cells(s))?;
            }
        }
    }
    Ok(out)
}

/// The bed-to-bed variation report: `beds[i]` is the bed of `fits[i]`; `pooled` (optional) a
/// fits file of all beds together, `single` (optional) the one-bed study.
pub fn bed_variation(
    beds: &[PathBuf],
    fits: &[PathBuf],
    pooled: Option<&Path>,
    single: Option<&Path>,
) -> Result<String> {
    if beds.len() != fits.len() || beds.is_empty() {
        bail!(
            "bed-variation: give one --fits per --bed, in the same order ({} beds, {} fits files)",
            beds.len(),
            fits.len()
        );
    }
    let mut surf: Vec<Surface> = Vec::new();
    let mut figs: Vec<Vec<SpeedFigures>> = Vec::new();
    for (b, f) in beds.iter().zip(fits) {
        let bed = read_bed(b)?;
        let cfg = crate::config::Config::from_toml(
            &bed.config_toml,
            &format!("{} (stored config)", b.display()),
        )?;
        surf.push(surface(&bed.state.grains, cfg.box_.length));
        figs.push(speed_figures(&read_fits(f)?, f, "angle_exp_ls")?);
    }
    let labels: Vec<String> = beds.iter().map(|b| super::file_label(b)).collect();
    let extra: Vec<(String, Vec<SpeedFigures>)> =
        [("all beds pooled", pooled), ("one-bed study", single)]
            .iter()
            .filter_map(|(n, p)| p.map(|p| (n, p)))
            .map(|(n, p)| {
                Ok((
                    n.to_string(),
                    speed_figures(&read_fits(p)?, p, "angle_exp_ls")?,
                ))
            })
            .collect::<Result<_>>()?;
    let speeds: Vec<f64> = figs[0].iter().map(|s| s.speed).collect();
    let mut out = surface_section(&labels, &surf)?;
    out.push_str(&per_bed_section(&labels, &figs, &extra, &speeds)?);
    out.push_str(&spread_section(&figs, &speeds)?);
    out.push_str(&correlation_section(&surf, &figs, &speeds)?);
    Ok(out)
}

/// A figure of one speed of one fits file.
type Pick = fn(&SpeedFigures) -> Val;

/// Figure `p` at speed `v` of bed `i` (none if the bed's fits lack the speed).
fn at(figs: &[Vec<SpeedFigures>], i: usize, v: f64, p: Pick) -> Val {
    figs[i].iter().find(|s| s.speed == v).map_or(NO_VAL, p)
}

/// The report's first section: each bed's surface figures.
fn surface_section(labels: &[String], surf: &[Surface]) -> Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "### Surface of each bed\n\nThe surface h(x) is the upper envelope of the grain discs \
         ({} samples across the box); z0 = z_b + d̄.\n",
        crate::prep::SURFACE_SAMPLES
    )?;
    writeln!(out, "| bed | z_b (mm) | median surface (mm) | roughness, rms (µm) | z_b − median (µm) | z0 above the surface, mean (µm) | slope over d̄, rms (deg) | area fraction, 3 d̄ below the median |\n|---|---|---|---|---|---|---|---|")?;
    for (i, s) in surf.iter().enumerate() {
        writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.1} | {:.1} | {:.1} | {:.1} | {:.3} |",
            labels[i],
            s.z_b * 1e3,
            s.median * 1e3,
            s.roughness * 1e6,
            s.z_b_above_median * 1e6,
            s.z0_above_surface * 1e6,
            s.slope_rms,
            s.top_packing
        )?;
    }
    Ok(out)
}

/// The per-speed figures of every bed, then of the pooled and one-bed fits (`extra`).
fn per_bed_section(
    labels: &[String],
    figs: &[Vec<SpeedFigures>],
    extra: &[(String, Vec<SpeedFigures>)],
    speeds: &[f64],
) -> Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "\n### Per bed, per impact speed\n\nValue [bootstrap 95 % interval over injections].\n"
    )?;
    writeln!(
        out,
        "| v_i (m/s) | bed {HEADER}\n|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for &v in speeds {
        for (i, f) in figs.iter().enumerate() {
            if let Some(s) = f.iter().find(|s| s.speed == v) {
                writeln!(out, "| {v} | {} {}", labels[i], figure_cells(s))?;
            }
        }
        for (n, f) in extra {
            if let Some(s) = f.iter().find(|s| s.speed == v) {
                writeln!(out, "| {v} | **{n}** {}", figure_cells(s))?;
            }
        }
    }
    Ok(out)
}

/// The spread between beds against the spread within a bed, per figure and speed
/// (`stats::correlation::spread`).
fn spread_section(figs: &[Vec<SpeedFigures>], speeds: &[f64]) -> Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "\n### Between beds against within a bed\n\nPer figure and speed: the mean over beds, \
         the standard deviation of the beds' values, the beds' mean bootstrap standard error \
         (the spread within a bed), their ratio, and χ²/dof of the beds' values about their \
         inverse-variance weighted mean (about 1 if the beds differed only by sampling).\n"
    )?;
    writeln!(out, "| figure | v_i (m/s) | mean over beds | SD between beds | SE within a bed | ratio | χ²/dof |\n|---|---|---|---|---|---|---|")?;
    let picks: [(&str, Pick); 5] = [
        ("B (deg)", |s| s.b),
        ("exp(mu)", |s| s.exp_mu),
        ("sigma", |s| s.sigma),
        ("bed ejecta per impact", |s| s.per_impact),
        ("backward fraction", |s| s.backward),
    ];
    for (name, p) in picks {
        for &v in speeds {
            let vals: Vec<Estimate> = (0..figs.len())
                .map(|i| at(figs, i, v, p).estimate())
                .collect();
            let Spread {
                mean: m,
                sd,
                se,
                chi2_per_dof: chi2,
            } = spread(&vals);
            writeln!(
                out,
                "| {name} | {v} | {m:.3} | {sd:.3} | {se:.3} | {:.2} | {chi2:.2} |",
                sd / se
            )?;
        }
    }
    Ok(out)
}

/// Pearson's r over beds of each surface figure with each speed's B and backward fraction.
fn correlation_section(
    surf: &[Surface],
    figs: &[Vec<SpeedFigures>],
    speeds: &[f64],
) -> Result<String> {
    let n = surf.len();
    let mut out = String::new();
    writeln!(
        out,
        "\n### What goes with B and the backward fraction\n\nPearson's r over the {n} beds of \
         each surface figure with each speed's B and backward fraction; |r| > {:.2} is \
         significant at 5 % (two-sided) for {n} beds.\n",
        r_critical(n)
    )?;
    type SurfPick = fn(&Surface) -> f64;
    let sp: [(&str, SurfPick); 6] = [
        ("z_b", |s| s.z_b),
        ("roughness", |s| s.roughness),
        ("z_b − median", |s| s.z_b_above_median),
        ("z0 above the surface", |s| s.z0_above_surface),
        ("slope rms", |s| s.slope_rms),
        ("packing near the top", |s| s.top_packing),
    ];
    let mut head = String::from("| surface figure |");
    let mut rule = String::from("|---|");
    for &v in speeds {
        write!(head, " r with B at {v} m/s |")?;
        rule.push_str("---|");
    }
    for &v in speeds {
        write!(head, " r with backward fraction at {v} m/s |")?;
        rule.push_str("---|");
    }
    writeln!(out, "{head}\n{rule}")?;
    for (name, f) in sp {
        let x: Vec<f64> = surf.iter().map(f).collect();
        let mut line = format!("| {name} |");
        for p in [(|s: &SpeedFigures| s.b) as Pick, |s| s.backward] {
            for &v in speeds {
                let y: Vec<f64> = (0..n).map(|i| at(figs, i, v, p).value).collect();
                write!(line, " {:+.2} |", pearson(&x, &y))?;
            }
        }
        writeln!(out, "{line}")?;
    }
    Ok(out)
}

/// `splash tabulate`: parse the `--row` sources, tabulate them, write or print the table.
pub fn run(a: &TabulateArgs) -> Result<()> {
    let specs = a
        .rows
        .iter()
        .map(|r| RowSpec::parse(r))
        .collect::<Result<Vec<_>>>()?;
    emit(&tabulate(&specs)?, a.out.as_deref())
}

/// `splash bed-variation`: the report of [`bed_variation`], written or printed.
pub fn run_bed_variation(a: &BedVariationArgs) -> Result<()> {
    let report = bed_variation(&a.beds, &a.fits, a.pooled.as_deref(), a.single.as_deref())?;
    emit(&report, a.out.as_deref())
}

/// Write `text` to `out` (atomically) or print it.
pub fn emit(text: &str, out: Option<&Path>) -> Result<()> {
    match out {
        Some(p) => {
            crate::io::h5::write_atomic(p, text.as_bytes())?;
            println!("wrote {}", p.display());
        }
        None => print!("{text}"),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_specs_parse_and_refuse() {
        let r = RowSpec::parse("loglin=a/fits.h5#angle_exp_loglin").unwrap();
        assert_eq!(
            (r.label.as_str(), r.angle_fit.as_str()),
            ("loglin", "angle_exp_loglin")
        );
        assert_eq!(r.fits, PathBuf::from("a/fits.h5"));
        assert_eq!(RowSpec::parse("x=f.h5").unwrap().angle_fit, "angle_exp_ls");
        let h = RowSpec::parse("h = 1 (sweep)=d/f.h5").unwrap();
        assert_eq!(
            (h.label.as_str(), h.fits.to_str()),
            ("h = 1 (sweep)", Some("d/f.h5"))
        );
        assert!(RowSpec::parse("f.h5").is_err());
        assert!(RowSpec::parse("x=f.h5#gamma").is_err());
    }
}
