//! `splash plot`: the study's figures as PNG and SVG (`plot::study`) from a fits file, its
//! weighted file and the ejecta file: Fig 2–4, the splash-function overview and, with
//! ejection-time windows in the weighted file, `vstar_time_windows`; with `--trajectory` also
//! Fig 1. The overview's cells are computed from the ejecta file as `splash splash-function`
//! computes them, with the splash-function parameters of the config the fits file stored (its
//! [fit] bootstrap resamples and seed: `splash run` gives fit and splash-function the same
//! config). This stage reads the files, has `plot` build the figures and writes them.

use crate::config::Config;
use crate::io::analysis_file::{read_fits, read_weighted};
use crate::io::read_ejecta;
use crate::io::trajectory_file::read_trajectory;
use crate::params::SplashFunctionParams;
use crate::plot::study::{fig1, study_figures, StudyResults};
use crate::plot::write_figure;
use crate::reference::Reference;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Draw the study's figures (PNG and SVG).
#[derive(clap::Args)]
pub struct PlotArgs {
    /// The fits file (from `splash fit`).
    #[arg(long)]
    pub fits: PathBuf,
    /// The weighted file (from `splash weight`).
    #[arg(long)]
    pub weighted: PathBuf,
    /// The ejecta file (from `splash inject`).
    #[arg(long)]
    pub ejecta: PathBuf,
    /// Folder for the figures.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Also draw Fig 1 from this trajectory file (from `splash trajectory`).
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Reference values to set beside the results (default: the copy of
    /// data/reference.toml built into splash); their hash is recorded in the output.
    #[arg(long)]
    pub reference: Option<PathBuf>,
}

pub fn run(a: &PlotArgs) -> Result<()> {
    run_with(a, &Reference::load(a.reference.as_deref())?)
}

/// [`run`] with the reference values already loaded (`a.reference` is not read again).
pub fn run_with(a: &PlotArgs, reference: &Reference) -> Result<()> {
    let out_dir = a.out_dir.as_path();
    let ff = read_fits(&a.fits)?;
    let wf = read_weighted(&a.weighted)?;
    let ej = read_ejecta(&a.ejecta)?;
    let cfg = Config::from_toml(
        &ff.config_toml,
        &format!("{} (stored config)", a.fits.display()),
    )?;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create the folder {}", out_dir.display()))?;
    let mut figs = Vec::new();
    if let Some(p) = &a.trajectory {
        figs.push(("fig1_collision".to_string(), fig1(&read_trajectory(p)?)));
    }
    figs.extend(study_figures(&StudyResults {
        fits: &ff.fits,
        weighted: &wf,
        records: &ej.records,
        splash_function: &SplashFunctionParams::of(&cfg),
        reference,
    }));
    for (stem, fig) in &figs {
        let p = out_dir.join(stem);
        write_figure(&p, fig).with_context(|| format!("writing {}", p.display()))?;
    }
    println!(
        "splash plot: {} figures (PNG + SVG) -> {}",
        figs.len(),
        out_dir.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::figures;
    use crate::plot::study::overview_lines;

    /// The overview draws the splash function computed with the [fit] bootstrap the fits file
    /// was made with (`splash run` gives fit and splash-function the same config), not with the
    /// [fit] stored in the ejecta file.
    #[test]
    fn the_overview_uses_the_bootstrap_of_the_fits_file() {
        let paper = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper");
        let dir = tempfile::tempdir().unwrap();
        let ej = read_ejecta(&paper.join("ejecta.h5")).unwrap();
        let mut cfg = Config::from_toml(&ej.config_toml, "ejecta").unwrap();
        cfg.fit.seed += 1;
        cfg.fit.bootstrap_resamples = 20;
        let other = dir.path().join("other_fit.toml");
        std::fs::write(&other, cfg.to_toml()).unwrap();
        let fits = dir.path().join("fits.h5");
        crate::stages::fit::run(&crate::stages::fit::FitArgs {
            weighted: paper.join("weighted.h5"),
            out: fits.clone(),
            table: None,
            config: Some(other),
            reference: None,
        })
        .unwrap();
        let figs = dir.path().join("figures");
        run(&PlotArgs {
            fits,
            weighted: paper.join("weighted.h5"),
            ejecta: paper.join("ejecta.h5"),
            out_dir: figs.clone(),
            trajectory: None,
            reference: None,
        })
        .unwrap();
        let (e, r) = overview_lines(&ej.records, &SplashFunctionParams::of(&cfg));
        let want = crate::plot::render_svg(&figures::splash_function(&e, &r)).unwrap();
        let got = std::fs::read_to_string(figs.join("splash_function.svg")).unwrap();
        assert!(
            got == want,
            "the overview is not drawn with the fits file's bootstrap (seed {}, {} resamples)",
            cfg.fit.seed,
            cfg.fit.bootstrap_resamples
        );
    }
}
