//! `splash splash-function`: the splash function of one or more ejecta files (pooled as by
//! `splash weight`) in the form saltation models take it — per-cell rebound and ejecta figures
//! with bootstrap errors, the fitted laws, the ejection distributions per speed
//! (`splash_function::*`) — written to an HDF5 file and, beside it, a CSV and a JSON of the
//! same name (`io::splash_function_file`). The figures draw the measured laws of
//! `data/reference.toml` (`[[literature.restitution]]`) beside the fitted ones; the file records
//! the reference values' hash as its input "reference", so that `splash run` redraws them when
//! the values change.

use crate::config::Config;
use crate::io::h5::write_atomic;
use crate::io::splash_function_file::{
    splash_function_csv, splash_function_json, write_splash_function, SplashFunctionFile,
};
use crate::params::{SplashFunctionParams, D_MEAN};
use crate::plot::figures::{law_panel, Curve, LawGroup};
use crate::plot::{write_figure, Axis, Figure};
use crate::reference::Reference;
use crate::splash_function::{
    angle_weights, cell_figures, ejection_histograms, fit_laws, weighted_over_angles, CellFigures,
    Group, LawRecord, DEFAULT_RESTITUTION,
};
use anyhow::{anyhow, Context, Result};
use std::path::{Path, PathBuf};

/// The splash function for saltation models: per cell (impact speed, angle) the rebound's
/// probability, restitution and angle, the bed ejecta's number, mass, energy, speed and
/// angle, each with a bootstrap error over injections; the fitted laws (restitution
/// against angle, rebound probability, ejecta and ejection speed against impact speed)
/// with 95 % intervals; the ejection distributions per speed. Writes OUT (HDF5) and,
/// beside it, OUT with .csv (the cells) and .json (everything but the histograms).
#[derive(clap::Args)]
pub struct SplashFunctionArgs {
    /// The ejecta file (from `splash inject` or `splash merge`), in either counting mode.
    /// Repeat it to pool sweeps of the same bed and mode run with different master seeds.
    #[arg(long, required = true)]
    pub ejecta: Vec<PathBuf>,
    /// Take [weighting] (the impact-angle weights) and [fit] (bootstrap resamples and
    /// seed) from this config instead of the one stored in the ejecta file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output file, e.g. splash_function.h5.
    #[arg(long)]
    pub out: PathBuf,
    /// Also draw the splash function's figures (PNG + SVG, sf_*) into this folder.
    #[arg(long)]
    pub figures: Option<PathBuf>,
    /// Reference values whose measured laws the figures draw (default: the copy of
    /// data/reference.toml built into splash); their hash is recorded in the output.
    #[arg(long)]
    pub reference: Option<PathBuf>,
}

/// Bins of the ejection-speed histograms (m/s) and their upper end.
const SPEED_BIN: f64 = 0.05;
const SPEED_MAX: f64 = 3.0;

/// The CSV and JSON written beside `out` (same name, other extension).
pub fn companions(out: &Path) -> (PathBuf, PathBuf) {
    (out.with_extension("csv"), out.with_extension("json"))
}

pub fn run(a: &SplashFunctionArgs) -> Result<()> {
    run_with(a, &Reference::load(a.reference.as_deref())?)
}

/// [`run`] with the reference values already loaded (`a.reference` is not read again).
pub fn run_with(a: &SplashFunctionArgs, reference: &Reference) -> Result<()> {
    let (files, out) = (a.ejecta.as_slice(), a.out.as_path());
    for f in files {
        super::check_distinct(f, out)?;
    }
    let (csv_path, json_path) = companions(out);
    for p in [&csv_path, &json_path] {
        if files.iter().any(|f| f == p) {
            return Err(anyhow!(
                "{}: an input would be overwritten by the output's companion; name the output \
                 otherwise",
                p.display()
            ));
        }
    }
    let (e, mut inputs) = super::read_pooled_ejecta(files)?;
    inputs.push(("reference".into(), reference.sha256().to_string()));
    let cfg = match &a.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &e.config_toml,
            &format!("{} (stored config)", files[0].display()),
        )?,
    };
    let p = SplashFunctionParams::of(&cfg);
    let cells = cell_figures(&e.records, p.gravity, p.bootstrap_resamples, p.seed);
    let weighted = weighted_over_angles(&p.weights, &cells)
        .map_err(|m| anyhow!("[weighting] of the config: {m}"))?;
    let angle_w =
        angle_weights(&p.weights, &cells).map_err(|m| anyhow!("[weighting] of the config: {m}"))?;
    let laws = fit_laws(&cells, &weighted, &angle_w, (p.gravity * D_MEAN).sqrt());
    let mut histograms = Vec::new();
    for c in &weighted {
        let (hv, ha) = ejection_histograms(&p.weights, &e.records, c.speed, SPEED_BIN, SPEED_MAX)
            .map_err(|m| anyhow!("[weighting] of the config: {m}"))?;
        histograms.push((c.speed, hv, ha));
    }
    let f = SplashFunctionFile {
        config_toml: cfg.to_toml(),
        inputs,
        mode: e.mode.clone(),
        cells,
        weighted,
        laws,
        histograms,
    };
    let hash = write_splash_function(out, &f)?;
    write_atomic(&csv_path, splash_function_csv(&f).as_bytes())
        .with_context(|| format!("writing {}", csv_path.display()))?;
    write_atomic(&json_path, splash_function_json(&f, &hash).as_bytes())
        .with_context(|| format!("writing {}", json_path.display()))?;
    if let Some(dir) = &a.figures {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
        for (stem, fig) in draw(&f, reference) {
            let p = dir.join(stem);
            write_figure(&p, &fig).with_context(|| format!("writing {}", p.display()))?;
        }
    }
    let failed = f.laws.iter().filter(|l| l.fit.is_err()).count();
    eprintln!(
        "splash splash-function: {} cells, {} laws fitted ({failed} could not be) -> {}, {}, {}",
        f.cells.len(),
        f.laws.len() - failed,
        out.display(),
        csv_path.display(),
        json_path.display()
    );
    Ok(())
}

/// The fit of `law` (by name) on `group`, if it succeeded.
fn law_of<'a>(laws: &'a [LawRecord], group: &Group, law: &str) -> Option<&'a LawRecord> {
    laws.iter()
        .find(|l| &l.group == group && l.law.name() == law && l.fit.is_ok())
}

/// The fitted curve of a law record over [lo, hi] (aux = 0: laws of one covariate), with its
/// formula and coefficients as label if `labelled` (else no legend entry).
fn curve_of(l: &LawRecord, lo: f64, hi: f64, labelled: bool) -> Option<Curve> {
    let fit = l.fit.as_ref().ok()?;
    let coef: Vec<String> = fit
        .params
        .iter()
        .map(|p| format!("{} = {:.3}", p.name, p.value))
        .collect();
    Some(Curve {
        label: if labelled {
            format!("{}: {}", l.law.formula(), coef.join(", "))
        } else {
            String::new()
        },
        points: (0..=60)
            .map(|i| {
                let x = lo + (hi - lo) * i as f64 / 60.0;
                (x, fit.eval(x, 0.0))
            })
            .collect(),
    })
}

/// Points (x, figure) with errors of `cells`, x the angle or the speed.
fn group_points(cells: &[&CellFigures], fig: &str, of_angle: bool) -> (Vec<(f64, f64)>, Vec<f64>) {
    cells
        .iter()
        .filter(|c| c.value(fig).is_finite())
        .map(|c| {
            let x = if of_angle { c.angle } else { c.speed };
            ((x, c.value(fig)), c.se(fig).max(0.0))
        })
        .unzip()
}

/// The measured restitution laws of the reference values as dashed curves over θ = 3–90°.
fn literature_restitution(reference: &Reference) -> Vec<Curve> {
    reference
        .literature
        .restitution
        .iter()
        .map(|l| Curve {
            label: format!("{}: e = {} − {} sin θ", l.label, l.a.value, l.b.value),
            points: (0..=60)
                .map(|i| {
                    let t = 3.0 + 87.0 * i as f64 / 60.0;
                    (t, l.eval(t))
                })
                .collect(),
        })
        .collect()
}

/// The splash function's figures: (file stem, figure).
fn draw(f: &SplashFunctionFile, reference: &Reference) -> Vec<(&'static str, Figure)> {
    let mut speeds: Vec<f64> = f.cells.iter().map(|c| c.speed).collect();
    speeds.dedup();
    let mut angles: Vec<f64> = f.cells.iter().map(|c| c.angle).collect();
    angles.sort_by(f64::total_cmp);
    angles.dedup();
    // Every fourth impact angle, so that the lines stay readable.
    let some_angles: Vec<f64> = angles.iter().copied().step_by(4).collect();
    let angle_axis = || Axis::linear("impact angle θᵢ (deg)").range(0.0, 92.0);
    let vmax = speeds.last().copied().unwrap_or(4.0) * 1.05;
    let speed_axis = || Axis::linear("impact speed vᵢ (m/s)").range(0.0, vmax);
    let by_speed = |fig: &str, law: Option<&str>| -> Vec<LawGroup> {
        speeds
            .iter()
            .map(|&v| {
                let cs: Vec<&CellFigures> = f.cells.iter().filter(|c| c.speed == v).collect();
                let (points, err) = group_points(&cs, fig, true);
                LawGroup {
                    label: Group::Speed(v).label().replace("v_i", "vᵢ"),
                    points,
                    err,
                    fit: law
                        .and_then(|l| law_of(&f.laws, &Group::Speed(v), l))
                        .and_then(|l| curve_of(l, 3.0, 90.0, false)),
                }
            })
            .collect()
    };
    let by_angle = |fig: &str, law: &str| -> Vec<LawGroup> {
        let mut g: Vec<LawGroup> = some_angles
            .iter()
            .map(|&a| {
                let cs: Vec<&CellFigures> = f.cells.iter().filter(|c| c.angle == a).collect();
                let (points, err) = group_points(&cs, fig, false);
                LawGroup {
                    label: Group::Angle(a).label().replace("theta_i", "θᵢ"),
                    points,
                    err,
                    fit: law_of(&f.laws, &Group::Angle(a), law)
                        .and_then(|l| curve_of(l, 0.5, vmax, false)),
                }
            })
            .collect();
        let ws: Vec<&CellFigures> = f.weighted.iter().collect();
        let (points, err) = group_points(&ws, fig, false);
        g.push(LawGroup {
            label: "weighted over θᵢ".into(),
            points,
            err,
            fit: law_of(&f.laws, &Group::WeightedOverAngles, law)
                .and_then(|l| curve_of(l, 0.5, vmax, true)),
        });
        g
    };
    let mut out = Vec::new();
    out.push((
        "sf_restitution",
        Figure::panels(
            None,
            2,
            vec![
                law_panel(
                    "(a) restitution at lift-off e = |v_out| / |v_in|",
                    angle_axis(),
                    Axis::linear("e at lift-off (dimensionless)").range(0.0, 1.4),
                    &by_speed(DEFAULT_RESTITUTION, Some("restitution_sine")),
                    &literature_restitution(reference),
                ),
                law_panel(
                    "(b) vertical restitution at lift-off e_z = v_z,out / |v_z,in|",
                    angle_axis(),
                    Axis::log("e_z at lift-off (dimensionless)"),
                    &by_speed("restitution_z_liftoff", Some("vertical_restitution")),
                    &[],
                ),
            ],
        ),
    ));
    out.push((
        "sf_rebound_angle",
        Figure::panels(
            None,
            1,
            vec![law_panel(
                "Rebound angle at lift-off",
                angle_axis(),
                Axis::linear("rebound angle (deg)"),
                &by_speed("rebound_angle_liftoff", None),
                &[],
            )],
        ),
    ));
    // The energy form is drawn at the weighted cells (its restitution is theirs).
    let energy: Vec<Curve> = law_of(&f.laws, &Group::WeightedOverAngles, "ejecta_energy")
        .and_then(|l| l.fit.as_ref().ok())
        .map(|fit| Curve {
            label: format!(
                "weighted, N = a (1 − e²)(v/√(g d̄) − c), e at lift-off: a = {:.4}, c = {:.1}",
                fit.value("a"),
                fit.value("c")
            ),
            points: f
                .weighted
                .iter()
                .map(|c| (c.speed, fit.eval(c.speed, c.value(DEFAULT_RESTITUTION))))
                .collect(),
        })
        .into_iter()
        .collect();
    for (stem, title, fig, law, y, extra) in [
        (
            "sf_bed_ejecta",
            "Bed ejecta per impact",
            "bed_ejecta",
            "ejecta_threshold",
            "bed ejecta per impact (grains)",
            energy,
        ),
        (
            "sf_rebound_probability",
            "Rebound probability",
            "rebound_probability",
            "rebound_probability",
            "P(rebound) (dimensionless)",
            vec![],
        ),
        (
            "sf_ejection_speed",
            "Mean ejection speed of bed ejecta (power law solid)",
            "ejection_speed",
            "speed_power",
            "mean ejection speed (m/s)",
            law_of(&f.laws, &Group::WeightedOverAngles, "speed_constant")
                .and_then(|l| curve_of(l, 0.5, vmax, true))
                .map(|mut c| {
                    c.label = format!("weighted, {}", c.label);
                    c
                })
                .into_iter()
                .collect(),
        ),
    ] {
        out.push((
            stem,
            Figure {
                panel_size: (820, 560),
                ..Figure::panels(
                    None,
                    1,
                    vec![law_panel(
                        title,
                        speed_axis(),
                        Axis::linear(y),
                        &by_angle(fig, law),
                        &extra,
                    )],
                )
            },
        ));
    }
    out
}
