//! The splash function's figures (`sf_*`) from a splash-function file: the restitution and the
//! rebound angle at lift-off against the impact angle, per impact speed; the bed ejecta, the
//! rebound probability and the ejection speed against the impact speed, per impact angle and
//! weighted over the angles; each with the fitted laws, and the measured restitution laws of
//! the reference values (`[[literature.restitution]]`) beside the fitted ones.

use super::figures::{law_panel, Curve, LawGroup};
use super::{Axis, Figure};
use crate::io::splash_function_file::SplashFunctionFile;
use crate::reference::Reference;
use crate::splash_function::{CellFigures, Group, LawRecord, DEFAULT_RESTITUTION};

/// The splash function's figures: (file stem, figure).
pub fn splash_function_figures(
    f: &SplashFunctionFile,
    reference: &Reference,
) -> Vec<(&'static str, Figure)> {
    let g = Groups::of(f);
    let mut out = vec![
        ("sf_restitution", restitution_figure(&g, reference)),
        ("sf_rebound_angle", rebound_angle_figure(&g)),
    ];
    out.extend(speed_figures(&g));
    out
}

/// The cells of a splash-function file grouped as the figures draw them.
struct Groups<'a> {
    f: &'a SplashFunctionFile,
    speeds: Vec<f64>,
    /// Every fourth impact angle, so that the lines stay readable.
    some_angles: Vec<f64>,
    /// The upper end of the impact-speed axis (m/s).
    vmax: f64,
}

impl<'a> Groups<'a> {
    fn of(f: &'a SplashFunctionFile) -> Groups<'a> {
        let mut speeds: Vec<f64> = f.cells.iter().map(|c| c.speed).collect();
        speeds.dedup();
        let mut angles: Vec<f64> = f.cells.iter().map(|c| c.angle).collect();
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        let some_angles: Vec<f64> = angles.iter().copied().step_by(4).collect();
        let vmax = speeds.last().copied().unwrap_or(4.0) * 1.05;
        Groups {
            f,
            speeds,
            some_angles,
            vmax,
        }
    }

    fn angle_axis() -> Axis {
        Axis::linear("impact angle θᵢ (deg)").range(0.0, 92.0)
    }

    fn speed_axis(&self) -> Axis {
        Axis::linear("impact speed vᵢ (m/s)").range(0.0, self.vmax)
    }

    /// `fig` against the impact angle, one group per impact speed, with the fit of `law`.
    fn by_speed(&self, fig: &str, law: Option<&str>) -> Vec<LawGroup> {
        self.speeds
            .iter()
            .map(|&v| {
                let cs: Vec<&CellFigures> = self.f.cells.iter().filter(|c| c.speed == v).collect();
                let (points, err) = group_points(&cs, fig, true);
                LawGroup {
                    label: Group::Speed(v).label().replace("v_i", "vᵢ"),
                    points,
                    err,
                    fit: law
                        .and_then(|l| law_of(&self.f.laws, &Group::Speed(v), l))
                        .and_then(|l| curve_of(l, 3.0, 90.0, false)),
                }
            })
            .collect()
    }

    /// `fig` against the impact speed, one group per drawn impact angle and one weighted over
    /// the angles, with the fits of `law`.
    fn by_angle(&self, fig: &str, law: &str) -> Vec<LawGroup> {
        let (f, vmax) = (self.f, self.vmax);
        let mut g: Vec<LawGroup> = self
            .some_angles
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
    }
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

/// `sf_restitution`: (a) the restitution and (b) the vertical restitution at lift-off against
/// the impact angle, with the fitted and the measured laws.
fn restitution_figure(g: &Groups, reference: &Reference) -> Figure {
    Figure::panels(
        None,
        2,
        vec![
            law_panel(
                "(a) restitution at lift-off e = |v_out| / |v_in|",
                Groups::angle_axis(),
                Axis::linear("e at lift-off (dimensionless)").range(0.0, 1.4),
                &g.by_speed(DEFAULT_RESTITUTION, Some("restitution_sine")),
                &literature_restitution(reference),
            ),
            law_panel(
                "(b) vertical restitution at lift-off e_z = v_z,out / |v_z,in|",
                Groups::angle_axis(),
                Axis::log("e_z at lift-off (dimensionless)"),
                &g.by_speed("restitution_z_liftoff", Some("vertical_restitution")),
                &[],
            ),
        ],
    )
}

/// `sf_rebound_angle`: the rebound angle at lift-off against the impact angle.
fn rebound_angle_figure(g: &Groups) -> Figure {
    Figure::panels(
        None,
        1,
        vec![law_panel(
            "Rebound angle at lift-off",
            Groups::angle_axis(),
            Axis::linear("rebound angle (deg)"),
            &g.by_speed("rebound_angle_liftoff", None),
            &[],
        )],
    )
}

/// `sf_bed_ejecta`, `sf_rebound_probability`, `sf_ejection_speed`: figures against the impact
/// speed, with the laws fitted to them.
fn speed_figures(g: &Groups) -> Vec<(&'static str, Figure)> {
    let f = g.f;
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
    let constant_speed: Vec<Curve> = law_of(&f.laws, &Group::WeightedOverAngles, "speed_constant")
        .and_then(|l| curve_of(l, 0.5, g.vmax, true))
        .map(|mut c| {
            c.label = format!("weighted, {}", c.label);
            c
        })
        .into_iter()
        .collect();
    [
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
            constant_speed,
        ),
    ]
    .into_iter()
    .map(|(stem, title, fig, law, y, extra)| {
        let panel = law_panel(
            title,
            g.speed_axis(),
            Axis::linear(y),
            &g.by_angle(fig, law),
            &extra,
        );
        (
            stem,
            Figure {
                panel_size: (820, 560),
                ..Figure::panels(None, 1, vec![panel])
            },
        )
    })
    .collect()
}
