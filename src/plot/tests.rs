//! Renders every figure kind from synthetic data and checks the files.
//!
//! Set `SPLASH_KEEP_FIGURES` to a folder to keep the figures there for a look.

use std::path::{Path, PathBuf};

use resvg::tiny_skia::Pixmap;

use super::figures::*;
use super::*;

/// A small deterministic generator (tests only).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Exponential variate of mean `m`.
    fn exp(&mut self, m: f64) -> f64 {
        -m * (1.0 - self.next()).ln()
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let (a, b) = (1.0 - self.next(), self.next());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn out_dir() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("SPLASH_KEEP_FIGURES") {
        Some(d) => {
            std::fs::create_dir_all(&d).unwrap();
            (None, PathBuf::from(d))
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_owned();
            (Some(t), p)
        }
    }
}

/// Writes the figure and checks both files; returns the SVG text.
fn write_and_check(fig: &Figure, name: &str) -> String {
    let (_keep, dir) = out_dir();
    let stem = dir.join(name);
    write_figure(&stem, fig).unwrap();
    let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
    png::parse_svg(&svg).expect("SVG parses");
    assert!(svg.contains(&format!("font-family=\"{FONT_FAMILY}\"")));
    check_png(&dir.join(format!("{name}.png")), fig.png_size().unwrap());
    // No temporary files left behind: the files named after the figure (hidden or not, any
    // suffix) are its SVG and PNG, whatever a temporary file would be called.
    let mut mine: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.trim_start_matches('.').starts_with(&format!("{name}.")))
        .collect();
    mine.sort();
    assert_eq!(mine, [format!("{name}.png"), format!("{name}.svg")]);
    svg
}

fn check_png(path: &Path, size: (u32, u32)) {
    let bytes = std::fs::read(path).unwrap();
    let pix = Pixmap::decode_png(&bytes).expect("PNG decodes");
    assert_eq!((pix.width(), pix.height()), size);
    let px = pix.pixels();
    let dark = px
        .iter()
        .filter(|p| p.red() < 80 && p.green() < 80 && p.blue() < 80)
        .count();
    let white = px
        .iter()
        .filter(|p| p.red() > 250 && p.green() > 250 && p.blue() > 250)
        .count();
    let n = px.len();
    assert!(dark > n / 1000, "too few dark pixels: {dark} of {n}");
    assert!(white > n / 3, "too few white pixels: {white} of {n}");
}

fn synthetic_frames() -> Vec<Frame> {
    let mut rng = Lcg(7);
    let sizes = [160e-6, 200e-6, 240e-6, 280e-6, 320e-6];
    let mut bed: Vec<(f64, f64)> = Vec::new();
    let mut row = 0;
    let mut z = 0.2e-3;
    while z < 5.0e-3 {
        let mut x = if row % 2 == 0 { 0.0 } else { 0.12e-3 };
        while x < 12e-3 {
            let d = sizes[(rng.next() * 5.0) as usize % 5];
            bed.push((x + 0.5 * d, z + 0.02e-3 * rng.normal()));
            x += d + 0.01e-3;
        }
        z += 0.23e-3;
        row += 1;
    }
    let z_b = 5.0e-3;
    let z0 = z_b + 240e-6;
    let times = [0.0, 0.5e-3, 2.0e-3, 6.0e-3];
    times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let mut grains: Vec<Disk> = bed
                .iter()
                .enumerate()
                .map(|(i, &(x, z))| {
                    let d = sizes[i % 5];
                    // A few surface grains near x = 6 mm fly off in later frames.
                    let ejected = k > 0 && z > 4.4e-3 && (x - 6.3e-3).abs() < 0.8e-3;
                    let (x, z) = if ejected {
                        let s = t * 1e3 * 0.3e-3 * (1.0 + (i % 3) as f64);
                        (x + s * 0.6, z + s * 1.2)
                    } else {
                        (x, z)
                    };
                    Disk {
                        x,
                        z,
                        d,
                        role: if ejected {
                            GrainRole::Ejected
                        } else {
                            GrainRole::Bed
                        },
                    }
                })
                .collect();
            let (xi, zi) = match k {
                0 => (3.0e-3, z0),
                1 => (5.9e-3, z_b - 0.1e-3),
                2 => (7.0e-3, 5.8e-3),
                _ => (9.0e-3, 7.0e-3),
            };
            grains.push(Disk {
                x: xi,
                z: zi,
                d: 240e-6,
                role: GrainRole::Incident,
            });
            frame_at(t, grains, Some(z0))
        })
        .collect()
}

#[test]
fn snapshots_figure() {
    let fig = collision_snapshots(synthetic_frames(), (2e-3, 11e-3), (2.5e-3, 8e-3), 2);
    let svg = write_and_check(&fig, "fig1_snapshots");
    assert!(svg.contains("t = 0.5 ms"));
    assert!(svg.contains("x (mm)"));
    // Equal aspect ratio: the panel height follows the window.
    let (w, h) = fig.size().unwrap();
    assert_eq!(w, 2 * 520);
    assert!(h > 2 * 300 && h < 2 * 500, "height {h}");
}

fn angle_hists() -> Vec<AngleHistogram> {
    let mut rng = Lcg(11);
    [1.5, 2.0, 3.0, 4.0]
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let b = 30.0 + 6.0 * i as f64;
            let n = 4000;
            let edges: Vec<f64> = (0..=36).map(|k| 5.0 * k as f64).collect();
            let mut counts = vec![0.0; 36];
            for _ in 0..n {
                let t = rng.exp(b) + 10.0 * rng.next();
                if t < 180.0 {
                    counts[(t / 5.0) as usize] += 1.0;
                }
            }
            let density: Vec<f64> = counts.iter().map(|c| c / (n as f64 * 5.0)).collect();
            AngleHistogram {
                speed: v,
                edges,
                density,
                fit: Some(ExpFit {
                    a: b * (10f64 / b).exp(),
                    b,
                    range: (35.0, 180.0),
                }),
                published: None,
            }
        })
        .collect()
}

fn wind_tunnel() -> Curve {
    let f = ExpFit {
        a: 40.6,
        b: 40.6,
        range: (35.0, 180.0),
    };
    Curve {
        label: "wind tunnel: B = 40.6 deg".into(),
        points: f.points(40),
    }
}

#[test]
fn ejection_angle_figures() {
    let svg = write_and_check(
        &ejection_angle_distribution(&angle_hists(), Some(&wind_tunnel())),
        "fig2_angle",
    );
    assert!(svg.contains("probability per degree"));
    assert!(svg.contains("vᵢ = 1.5 m/s"));
    write_and_check(
        &ejection_angle_panels(&angle_hists(), Some(&wind_tunnel())),
        "fig2_angle_panels",
    );
}

#[test]
fn speed_distribution_figure() {
    let mut rng = Lcg(3);
    let (mu, sigma) = (-0.1, 0.6);
    let n = 5000;
    let edges: Vec<f64> = (0..=40).map(|k| 0.1 * k as f64).collect();
    let mut counts = vec![0.0; 40];
    for _ in 0..n {
        let v = (mu + sigma * rng.normal()).exp();
        if v < 4.0 {
            counts[(v / 0.1) as usize] += 1.0;
        }
    }
    let density: Vec<f64> = counts.iter().map(|c| c / (n as f64 * 0.1)).collect();
    let xs: Vec<f64> = (1..200).map(|k| 0.02 * k as f64).collect();
    let pi = std::f64::consts::PI;
    let lognormal = |v: f64| {
        (-(v.ln() - mu).powi(2) / (2.0 * sigma * sigma)).exp() / ((2.0 * pi).sqrt() * sigma * v)
    };
    let a: f64 = 0.7;
    let maxwell = |v: f64| (2.0 / pi).sqrt() * v * v / a.powi(3) * (-v * v / (2.0 * a * a)).exp();
    let gamma = |v: f64| 4.0 * v * (-2.0 * v).exp();
    let levy = |v: f64| (0.3 / (2.0 * pi)).sqrt() * (-0.3 / (2.0 * v)).exp() / v.powf(1.5);
    let curve = |label: &str, f: &dyn Fn(f64) -> f64| Curve {
        label: label.into(),
        points: xs.iter().map(|&x| (x, f(x))).collect(),
    };
    let curves = vec![
        curve("log-normal: μ = −0.10, σ = 0.60", &lognormal),
        curve("Maxwell", &maxwell),
        curve("gamma", &gamma),
        curve("Lévy", &levy),
    ];
    let fig = speed_distribution("vᵢ = 3 m/s", &edges, &density, &curves, false);
    let svg = write_and_check(&fig, "fig3_speed");
    assert!(svg.contains("Lévy"));
    let fig = speed_distribution("vᵢ = 3 m/s", &edges, &density, &curves, true);
    write_and_check(&fig, "fig3_speed_log");
}

#[test]
fn scatter_figure() {
    let mut rng = Lcg(5);
    let rebound: Vec<(f64, f64)> = (0..300)
        .map(|_| (0.3 + 1.2 * rng.next(), 10.0 + rng.exp(25.0).min(160.0)))
        .collect();
    let bed: Vec<(f64, f64)> = (0..3000)
        .map(|_| (rng.exp(0.15), (20.0 + rng.exp(40.0)).min(178.0)))
        .collect();
    let svg = write_and_check(&angle_speed_scatter(&rebound, &bed), "fig4_scatter");
    assert!(svg.contains("(a) rebound"));
    assert!(svg.contains("ejection speed vₑ (m/s)"));
}

#[test]
fn splash_function_figure() {
    let angles: Vec<f64> = (1..=18).map(|k| 5.0 * k as f64).collect();
    let lines = |f: &dyn Fn(f64, f64) -> f64, e: f64| -> Vec<ErrorLine> {
        [1.5, 2.0, 3.0, 4.0]
            .iter()
            .map(|&v| ErrorLine {
                label: format!("vᵢ = {v} m/s"),
                x: angles.clone(),
                y: angles.iter().map(|&a| f(v, a)).collect(),
                err: angles.iter().map(|&a| e * f(v, a).abs().sqrt()).collect(),
            })
            .collect()
    };
    let ejecta = lines(&|v, a| v * v * (a.to_radians().sin() + 0.2), 0.15);
    let rest = lines(&|v, a| 0.6 - 0.4 * a.to_radians().sin() - 0.02 * v, 0.03);
    let svg = write_and_check(&splash_function(&ejecta, &rest), "fig5_splash");
    assert!(svg.contains("impact angle θᵢ (deg)"));
    // The restitution is the splash function's default, and says so: at lift-off.
    assert!(
        svg.contains("restitution at lift-off"),
        "the restitution panel does not say where the rebound's velocity is taken"
    );
    assert!(!svg.contains("vᵣ/vᵢ"), "vᵣ/vᵢ: at lift-off or at z0?");
}

#[test]
fn invalid_data_is_an_error() {
    let bad = Series::histogram(Some("bad"), &[0.0, 1.0], &[1.0, 2.0], Style::Bars);
    let fig = Figure::panels(
        None,
        1,
        vec![Panel {
            title: String::new(),
            x: Axis::linear("x (m)"),
            y: Axis::linear("y (m)"),
            series: vec![bad],
            legend: LegendPos::None,
        }],
    );
    assert!(matches!(render_svg(&fig), Err(PlotError::InvalidData(_))));
    assert!(matches!(
        render_svg(&Figure::panels(None, 1, vec![])),
        Err(PlotError::InvalidData(_))
    ));
}

#[test]
fn tick_labels() {
    assert_eq!(render::fmt_tick_for_test(0.001, true), "10⁻³");
    assert_eq!(render::fmt_tick_for_test(100.0, true), "10²");
    assert_eq!(render::fmt_tick_for_test(0.30000000000000004, false), "0.3");
    assert_eq!(render::fmt_tick_for_test(45.0, false), "45");
}
