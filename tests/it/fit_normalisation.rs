//! The `[fit]` options of the ejection-angle least-squares fit: the paper's normalisation
//! (fraction of all ejecta per bin, the curve compared at the bin centres) and a plotting
//! program's default fit (unweighted least squares on the linear histogram). Defaults keep
//! today's fit (probability per degree, Poisson errors) and are not written to files.

use splash::config::{AngleErrors, AngleNormalisation, Config};
use splash::stages::fit::angle_ls_options;
use splash::stats::lsq::fit_ls_exponential;
use splash::stats::{Histogram, LsWeighting, Normalisation};

/// A 5° histogram on [0, 180] whose bins hold exp(-centre / B) exactly.
fn exact(b: f64) -> Histogram {
    let mut h = Histogram::uniform(0.0, 180.0, 36).unwrap();
    for c in h.centres() {
        h.fill_weighted(c, (-c / b).exp());
    }
    h
}

#[test]
fn defaults_are_todays_fit_and_are_not_written() {
    let cfg = Config::default();
    assert_eq!(cfg.fit.angle_normalisation, AngleNormalisation::Density);
    assert_eq!(cfg.fit.angle_errors, AngleErrors::Poisson);
    let toml = cfg.to_toml();
    assert!(!toml.contains("angle_normalisation") && !toml.contains("angle_errors"));
    let o = angle_ls_options(&cfg.fit);
    assert_eq!(o.normalisation, Normalisation::Density);
    assert_eq!(o.weighting, LsWeighting::PoissonModel);
    assert!(o.bin_average);
    assert_eq!(o.range, (35.0, 180.0));
}

#[test]
fn the_papers_normalisation_gives_a_as_a_fraction_per_bin() {
    let b: f64 = 20.0;
    let cfg = Config::from_toml(
        "[fit]\nangle_normalisation = \"fraction-per-bin\"\nangle_errors = \"unweighted\"\n",
        "test",
    )
    .unwrap();
    let o = angle_ls_options(&cfg.fit);
    assert_eq!(o.normalisation, Normalisation::Fraction);
    assert_eq!(o.weighting, LsWeighting::Unweighted);
    assert!(
        !o.bin_average,
        "the paper's curve is compared at the bin centres"
    );
    // Written when not the default, and read back.
    let again = Config::from_toml(&cfg.to_toml(), "again").unwrap();
    assert_eq!(again.fit, cfg.fit);
    // Every bin holds (1/A) exp(-centre/B) of the whole: A = sum over all bins of
    // exp(-centre/B) = exp(-2.5/B) (1 - exp(-180/B)) / (1 - exp(-5/B)).
    let want_a = (-2.5 / b).exp() * (1.0 - (-180.0 / b).exp()) / (1.0 - (-5.0 / b).exp());
    let r = fit_ls_exponential(&exact(b), &o).unwrap().result;
    assert!((r.value("B") - b).abs() < 1e-6 * b, "B = {}", r.value("B"));
    assert!(
        (r.value("A") - want_a).abs() < 1e-6 * want_a,
        "A = {}, want {want_a}",
        r.value("A")
    );
    assert_eq!(r.weighting, "unweighted");
    // Density: A per degree is about 5 deg x A per bin.
    let d = fit_ls_exponential(&exact(b), &angle_ls_options(&Config::default().fit))
        .unwrap()
        .result;
    assert!(
        (d.value("A") / (5.0 * want_a) - 1.0).abs() < 0.01,
        "{}",
        d.value("A")
    );
}

#[test]
fn unknown_values_are_refused_with_the_key_named() {
    let e = Config::from_toml("[fit]\nangle_normalisation = \"percent\"\n", "test.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("angle_normalisation") || e.contains("percent"),
        "{e}"
    );
}
