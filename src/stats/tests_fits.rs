//! Fits on synthetic samples with known parameters: recovery within 3 reported standard errors,
//! and coverage of the nominal 95% interval (±1.96 SE) over repeated seeded trials.

use crate::stats::distributions::{
    ContinuousDistribution, Exponential, Gamma, Levy, LogNormal, Maxwell, TruncatedExponential,
};
use crate::stats::lsq::{
    fit_loglin_exponential, fit_ls_exponential, fit_ls_gamma, fit_ls_lognormal, fit_ls_maxwell,
};
use crate::stats::mle::{
    fit_gamma, fit_levy, fit_lognormal, fit_maxwell, fit_truncated_exponential,
};
use crate::stats::{FitMethod, FitResult, Histogram, LsOptions, LsWeighting, Normalisation};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn within(r: &FitResult, name: &str, truth: f64, k: f64) {
    let (v, se) = (r.value(name), r.std_error(name));
    assert!(se.is_finite() && se > 0.0, "{} {name}: SE {se}", r.family);
    assert!(
        (v - truth).abs() < k * se,
        "{} ({}) {name} = {v} ± {se}, truth {truth}",
        r.family,
        r.method.as_str()
    );
}

fn hist_of(xs: &[f64], lo: f64, hi: f64, n: usize) -> Histogram {
    let mut h = Histogram::uniform(lo, hi, n).unwrap();
    h.fill_all(xs, None).unwrap();
    h
}

#[test]
fn mle_truncated_exponential_recovers_b() {
    for (hi, seed) in [(f64::INFINITY, 1), (180.0, 2), (90.0, 3)] {
        let d = TruncatedExponential::new(40.0, 35.0, hi).unwrap();
        let xs = d.sample_n(&mut rng(seed), 3000);
        let f = fit_truncated_exponential(&xs, None, 35.0, hi).unwrap();
        let r = &f.result;
        assert_eq!(r.method, FitMethod::MaximumLikelihood);
        assert_eq!(r.n_used, 3000);
        assert_eq!(r.range, (35.0, hi));
        within(r, "B", 40.0, 3.0);
        within(r, "A", d.a(), 3.0);
        assert!(r.param("A").unwrap().derived);
        assert!(r.gof.aic.is_some() && r.gof.ks_distance.unwrap() < 0.05);
    }
    // Values outside the range are left out.
    let d = Exponential::density(40.0).unwrap();
    let xs = d.sample_n(&mut rng(4), 6000);
    let f = fit_truncated_exponential(&xs, None, 35.0, 180.0).unwrap();
    assert_eq!(
        f.result.n_used,
        xs.iter().filter(|&&x| (35.0..=180.0).contains(&x)).count()
    );
    within(&f.result, "B", 40.0, 3.0);
}

#[test]
fn mle_speed_families_recover_parameters() {
    let l = LogNormal::density(0.919f64.ln(), 0.668).unwrap();
    let r = fit_lognormal(&l.sample_n(&mut rng(10), 2000), None)
        .unwrap()
        .result;
    within(&r, "mu", l.mu, 3.0);
    within(&r, "sigma", l.sigma, 3.0);
    let se = r.std_error("sigma");
    assert!((se - 0.668 / (2.0f64 * 2000.0).sqrt()).abs() < 0.05 * se);

    let g = Gamma::new(2.0, 0.5).unwrap();
    let r = fit_gamma(&g.sample_n(&mut rng(11), 2000), None)
        .unwrap()
        .result;
    within(&r, "k", 2.0, 3.0);
    within(&r, "theta", 0.5, 3.0);

    let m = Maxwell::new(0.6).unwrap();
    let r = fit_maxwell(&m.sample_n(&mut rng(12), 2000), None)
        .unwrap()
        .result;
    within(&r, "a", 0.6, 3.0);

    let v = Levy::new(0.0, 0.5).unwrap();
    let xs = v.sample_n(&mut rng(13), 2000);
    let r = fit_levy(&xs, None, Some(0.0)).unwrap().result;
    within(&r, "c", 0.5, 3.0);
    let v2 = Levy::new(0.2, 0.5).unwrap();
    let xs = v2.sample_n(&mut rng(14), 2000);
    let r = fit_levy(&xs, None, None).unwrap().result;
    within(&r, "mu", 0.2, 3.0);
    within(&r, "c", 0.5, 3.0);
}

#[test]
fn weights_rescale_to_effective_size() {
    let l = LogNormal::density(0.0, 0.5).unwrap();
    let xs = l.sample_n(&mut rng(20), 500);
    let a = fit_lognormal(&xs, None).unwrap().result;
    let w = vec![3.0; xs.len()];
    let b = fit_lognormal(&xs, Some(&w)).unwrap().result;
    assert!((a.value("mu") - b.value("mu")).abs() < 1e-12);
    assert!((a.std_error("sigma") - b.std_error("sigma")).abs() < 1e-9);
    assert!((b.n_effective - 500.0).abs() < 1e-9);
}

#[test]
fn ls_exponential_tail_fit() {
    let b = 40.6;
    let d = Exponential::density(b).unwrap();
    let xs = d.sample_n(&mut rng(30), 20000);
    let h = hist_of(&xs, 0.0, 180.0, 36);
    for weighting in [
        LsWeighting::PoissonModel,
        LsWeighting::PoissonData,
        LsWeighting::Unweighted,
    ] {
        let opts = LsOptions {
            range: (35.0, 180.0),
            weighting,
            ..LsOptions::default()
        };
        let f = fit_ls_exponential(&h, &opts).unwrap();
        let r = &f.result;
        assert_eq!(r.method, FitMethod::LeastSquaresHistogram);
        assert_eq!(r.normalisation.as_deref(), Some("probability density"));
        assert_eq!(r.range.0, 35.0);
        // In-range density: (1/B) e^{−θ/B} / (1 − e^{−180/B}), so A = B (1 − e^{−180/B}).
        within(r, "B", b, 3.0);
        within(r, "A", b * (1.0 - (-180.0 / b).exp()), 3.0);
        assert!(r.gof.chi2_per_dof.unwrap() < 3.0 || weighting == LsWeighting::Unweighted);
    }
    // Percent normalisation changes A only.
    let opts = LsOptions {
        normalisation: Normalisation::Percent,
        range: (35.0, 180.0),
        ..LsOptions::default()
    };
    let r = fit_ls_exponential(&h, &opts).unwrap().result;
    within(&r, "B", b, 3.0);
    assert_eq!(r.normalisation.as_deref(), Some("percent per bin"));
}

/// The unweighted line through ln(histogram): exact on the bin averages of an exponential (ln y
/// is then exactly linear in the bin centre), and within its errors on a sample.
#[test]
fn loglin_exponential_fit() {
    let b = 30.0;
    let mut exact = Histogram::uniform(0.0, 180.0, 36).unwrap();
    for k in 0..36 {
        let (lo, hi) = (5.0 * k as f64, 5.0 * (k + 1) as f64);
        exact.fill_weighted(0.5 * (lo + hi), (-lo / b).exp() - (-hi / b).exp());
    }
    let opts = LsOptions {
        range: (35.0, 180.0),
        ..LsOptions::default()
    };
    let r = fit_loglin_exponential(&exact, &opts).unwrap();
    assert_eq!(r.method, FitMethod::LogLinear);
    assert!((r.value("B") - b).abs() < 1e-9 * b, "{r:?}");
    assert_eq!(r.n_used, 29);
    let d = Exponential::density(40.6).unwrap();
    let h = hist_of(&d.sample_n(&mut rng(31), 20000), 0.0, 180.0, 36);
    let r = fit_loglin_exponential(&h, &opts).unwrap();
    within(&r, "B", 40.6, 3.0);
    // Too few bins, or no decay: an error, not a number.
    let flat = hist_of(&[50.0, 60.0, 70.0, 80.0], 0.0, 180.0, 36);
    assert!(fit_loglin_exponential(&flat, &opts).is_err());
}

#[test]
fn ls_speed_fits() {
    let (mu, sigma) = (0.919f64.ln(), 0.668);
    let l = LogNormal::density(mu, sigma).unwrap();
    let xs = l.sample_n(&mut rng(40), 20000);
    let h = hist_of(&xs, 0.0, 6.0, 60);
    let r = fit_ls_lognormal(&h, &LsOptions::default()).unwrap().result;
    within(&r, "mu", mu, 3.0);
    within(&r, "sigma", sigma, 3.0);
    // Density over the in-range total: alpha = 1 / P(v ≤ 6).
    within(&r, "alpha", 1.0 / l.cdf(6.0), 3.0);
    let opts = LsOptions {
        bin_average: false,
        weighting: LsWeighting::Unweighted,
        ..LsOptions::default()
    };
    let r = fit_ls_lognormal(&h, &opts).unwrap().result;
    within(&r, "sigma", sigma, 3.0);

    let g = Gamma::new(2.0, 0.5).unwrap();
    let h = hist_of(&g.sample_n(&mut rng(41), 20000), 0.0, 8.0, 80);
    let r = fit_ls_gamma(&h, &LsOptions::default()).unwrap().result;
    within(&r, "k", 2.0, 3.0);
    within(&r, "theta", 0.5, 3.0);

    let m = Maxwell::new(0.6).unwrap();
    let h = hist_of(&m.sample_n(&mut rng(42), 20000), 0.0, 4.0, 80);
    let r = fit_ls_maxwell(&h, &LsOptions::default()).unwrap().result;
    within(&r, "a", 0.6, 3.0);
}

/// Fraction of trials whose ±1.96 SE interval covers the truth.
fn coverage<F: FnMut(u64) -> (f64, f64)>(trials: u64, truth: f64, mut f: F) -> f64 {
    let hits = (0..trials)
        .filter(|&t| {
            let (v, se) = f(t);
            (v - truth).abs() <= 1.96 * se
        })
        .count();
    hits as f64 / trials as f64
}

const TRIALS: u64 = 400;

fn assert_coverage(name: &str, c: f64) {
    eprintln!("coverage of ±1.96 SE for {name}: {c:.3} over {TRIALS} trials");
    assert!((0.90..=0.98).contains(&c), "{name}: coverage {c}");
}

#[test]
fn coverage_mle_truncated_exponential_and_lognormal() {
    let d = TruncatedExponential::new(40.0, 35.0, 180.0).unwrap();
    let c = coverage(TRIALS, 40.0, |t| {
        let xs = d.sample_n(&mut rng(1000 + t), 200);
        let r = fit_truncated_exponential(&xs, None, 35.0, 180.0)
            .unwrap()
            .result;
        (r.value("B"), r.std_error("B"))
    });
    assert_coverage("MLE B", c);

    let l = LogNormal::density(0.919f64.ln(), 0.668).unwrap();
    let fits: Vec<FitResult> = (0..TRIALS)
        .map(|t| {
            fit_lognormal(&l.sample_n(&mut rng(5000 + t), 200), None)
                .unwrap()
                .result
        })
        .collect();
    for (name, truth) in [("mu", l.mu), ("sigma", l.sigma)] {
        let mut it = fits.iter();
        let c = coverage(TRIALS, truth, |_| {
            let r = it.next().unwrap();
            (r.value(name), r.std_error(name))
        });
        assert_coverage(name, c);
    }
}

#[test]
fn coverage_ls_exponential_b_and_lognormal_sigma() {
    let d = Exponential::density(40.0).unwrap();
    let opts = LsOptions::with_range(35.0, 180.0);
    let c = coverage(TRIALS, 40.0, |t| {
        let h = hist_of(&d.sample_n(&mut rng(9000 + t), 2000), 0.0, 180.0, 90);
        let r = fit_ls_exponential(&h, &opts).unwrap().result;
        (r.value("B"), r.std_error("B"))
    });
    assert_coverage("LS B", c);

    let l = LogNormal::density(0.919f64.ln(), 0.668).unwrap();
    let c = coverage(TRIALS, l.sigma, |t| {
        let h = hist_of(&l.sample_n(&mut rng(13000 + t), 2000), 0.0, 5.0, 50);
        let r = fit_ls_lognormal(&h, &LsOptions::default()).unwrap().result;
        (r.value("sigma"), r.std_error("sigma"))
    });
    assert_coverage("LS sigma", c);
}

#[test]
fn ls_levy_and_weighted_pooled_histogram() {
    let v = Levy::new(0.0, 0.5).unwrap();
    let h = hist_of(&v.sample_n(&mut rng(50), 20000), 0.0, 10.0, 100);
    let r = crate::stats::lsq::fit_ls_levy(&h, &LsOptions::default(), 0.0)
        .unwrap()
        .result;
    within(&r, "c", 0.5, 3.0);

    // Pool angle histograms of several cells with weights (as in docs/model.md §7): each cell has
    // the same underlying B, so the pooled, weighted histogram has that B too.
    let d = Exponential::density(40.0).unwrap();
    let cells: Vec<Histogram> = (0..6)
        .map(|c| hist_of(&d.sample_n(&mut rng(60 + c), 4000), 0.0, 180.0, 36))
        .collect();
    let weights = [0.3, 0.25, 0.2, 0.12, 0.08, 0.05];
    let pooled = Histogram::pool(cells.iter().zip(weights)).unwrap();
    let r = fit_ls_exponential(&pooled, &LsOptions::with_range(35.0, 180.0))
        .unwrap()
        .result;
    within(&r, "B", 40.0, 3.0);
    assert!(r.n_effective < 24000.0);
    assert_eq!(r.n_used, 29);
}
