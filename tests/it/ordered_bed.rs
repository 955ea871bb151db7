//! `[bed] structure`: the ordered (hexagonal) bed of equal grains and its control, the random bed
//! of the same grains (docs/model.md §4.7). The generation's geometry, the config's refusals, the
//! random default left as it was, and the two shipped prepared beds.

use splash::config::Config;
use splash::dem::{Grains, Simulation};
use splash::io::read_bed;
use splash::prep::{self, GenerateParams};

/// The shipped box (L = 25 mm, floor of 100 µm grains) with one size class of 240 µm grains.
fn hexagonal(counts: usize) -> Config {
    let text =
        format!("[bed]\nstructure = \"hexagonal\"\ndiameters = [240e-6]\ncounts = [{counts}]\n");
    Config::from_toml(&text, "hex.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Periodic centre distance of grains i and j (m).
fn distance(g: &Grains, l: f64, i: usize, j: usize) -> f64 {
    let mut dx = (g.x[i] - g.x[j]).abs();
    if dx > 0.5 * l {
        dx = l - dx;
    }
    dx.hypot(g.z[i] - g.z[j])
}

/// The rows of a generated bed: the grains grouped by height, lowest first, each row sorted
/// in x.
fn rows(g: &Grains) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..g.len()).collect();
    order.sort_by(|&a, &b| g.z[a].total_cmp(&g.z[b]).then(g.x[a].total_cmp(&g.x[b])));
    let mut rows: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match rows.last_mut() {
            Some(r) if (g.z[r[0]] - g.z[i]).abs() < 1e-12 => r.push(i),
            _ => rows.push(vec![i]),
        }
    }
    for r in &mut rows {
        r.sort_by(|&a, &b| g.x[a].total_cmp(&g.x[b]));
    }
    rows
}

#[test]
fn hexagonal_generation_is_the_close_packed_lattice_on_the_floor() {
    let cfg = hexagonal(2600);
    let p = GenerateParams::of(&cfg);
    let bed = prep::generate(&p, 1).unwrap();
    let g = &bed.grains;
    let (l, d, df) = (cfg.box_.length, 240e-6, cfg.box_.floor_diameter);
    assert_eq!(g.len(), 2600);
    assert!(g.d.iter().all(|&x| x == d));
    // n = floor(L/d) = 104 per row, the gap L − n d = 40 µm spread evenly: spacing a = L/n.
    let n = (l / d).floor() as usize;
    assert_eq!(n, 104);
    let a = l / n as f64;
    let rows = rows(g);
    assert_eq!(rows.len(), 25, "rows");
    let h = (d * d - 0.25 * a * a).sqrt();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), n, "row {k}");
        // Evenly spaced, across the wrap x = L -> 0 too.
        for w in 0..n {
            let (i, j) = (r[w], r[(w + 1) % n]);
            let dx = (g.x[j] - g.x[i]).rem_euclid(l);
            assert!((dx - a).abs() < 1e-12 * l, "row {k}, grain {w}: dx = {dx}");
        }
        assert!(g.x[r[0]] >= 0.0 && g.x[r[n - 1]] < l);
        // Alternate rows offset by half a spacing.
        let phase = (g.x[r[0]] / a).rem_euclid(1.0);
        let phase0 = (g.x[rows[0][0]] / a).rem_euclid(1.0);
        let want = if k % 2 == 0 { 0.0 } else { 0.5 };
        let off = (phase - phase0 - want).rem_euclid(1.0);
        assert!(off.min(1.0 - off) < 1e-9, "row {k} offset {off}");
        if k > 0 {
            // Rows at the spacing where the diagonal neighbours just touch: √(d² − a²/4).
            let dz = g.z[r[0]] - g.z[rows[k - 1][0]];
            assert!(
                dz >= h && dz < h * (1.0 + 1e-8),
                "row {k}: dz = {dz}, h = {h}"
            );
        }
    }
    // No two grains overlap; every interior grain has the six neighbours of the lattice: two in
    // its row at a, four in the rows above and below at d (just touching, within round-off).
    let first = &rows[0];
    let last = &rows[rows.len() - 1];
    let mut interior = 0;
    for i in 0..g.len() {
        let mut near = Vec::new();
        for j in 0..g.len() {
            if j == i {
                continue;
            }
            let s = distance(g, l, i, j);
            assert!(s >= d, "grains {i} and {j} overlap: {s}");
            if s < 1.05 * d {
                near.push((j, s));
            }
        }
        if first.contains(&i) || last.contains(&i) {
            continue;
        }
        interior += 1;
        assert_eq!(near.len(), 6, "grain {i}: neighbours {near:?}");
        let same_row: Vec<_> = near.iter().filter(|(j, _)| g.z[*j] == g.z[i]).collect();
        assert_eq!(same_row.len(), 2, "grain {i}");
        for &&(_, s) in &same_row {
            assert!((s - a).abs() < 1e-12 * l, "grain {i}: {s}");
        }
        for &(j, s) in &near {
            if g.z[j] != g.z[i] {
                assert!(s < d * (1.0 + 1e-8), "grain {i}, {j}: {s}");
            }
        }
    }
    assert_eq!(interior, 23 * n);
    // The first row rests on the floor: no grain overlaps a floor grain, and the row touches it
    // (its lowest clearance is round-off).
    let s = 0.5 * (d + df);
    let mut clearance = f64::INFINITY;
    for i in 0..g.len() {
        for &xf in &bed.floor.x {
            let mut dx = (g.x[i] - xf).abs();
            if dx > 0.5 * l {
                dx = l - dx;
            }
            let c = dx.hypot(g.z[i]) - s;
            assert!(c >= 0.0, "grain {i} overlaps the floor grain at {xf}: {c}");
            clearance = clearance.min(c);
        }
    }
    assert!(
        clearance < 1e-6 * d,
        "first row floats {clearance} m above the floor"
    );
    // At rest, no contacts yet.
    assert!(g.vx.iter().chain(&g.vz).all(|&v| v == 0.0));
    assert!(bed.contacts.is_empty());
}

#[test]
fn hexagonal_needs_one_size_class_and_whole_rows() {
    let five = "[bed]\nstructure = \"hexagonal\"\n";
    let e = Config::from_toml(five, "hex.toml").unwrap_err().to_string();
    assert!(
        e.contains("bed.diameters") && e.contains("one size class") && e.contains("hexagonal"),
        "{e}"
    );
    let two =
        "[bed]\nstructure = \"hexagonal\"\ndiameters = [240e-6, 240e-6]\ncounts = [1300, 1300]\n";
    let e = Config::from_toml(two, "hex.toml").unwrap_err().to_string();
    assert!(e.contains("one size class"), "{e}");
    // 2601 grains are not a whole number of rows of 104.
    let odd = "[bed]\nstructure = \"hexagonal\"\ndiameters = [240e-6]\ncounts = [2601]\n";
    let e = Config::from_toml(odd, "hex.toml").unwrap_err().to_string();
    assert!(e.contains("bed.counts") && e.contains("104"), "{e}");
    let bad = "[bed]\nstructure = \"square\"\n";
    assert!(Config::from_toml(bad, "hex.toml").is_err());
}

#[test]
fn random_structure_is_the_default_and_is_not_written() {
    let text = Config::default().to_toml();
    assert!(!text.contains("structure"), "{text}");
    let given = Config::from_toml("[bed]\nstructure = \"random\"\n", "r.toml").unwrap();
    assert_eq!(given.to_toml(), text);
    assert_eq!(given, Config::default());
    let hex = hexagonal(2600).to_toml();
    assert!(hex.contains("structure = \"hexagonal\""), "{hex}");
    // The random generation of equal grains is the published algorithm: the same grains as a
    // recipe without the key.
    let with = Config::from_toml(
        "[bed]\nstructure = \"random\"\ndiameters = [240e-6]\ncounts = [300]\n",
        "r.toml",
    )
    .unwrap();
    let without =
        Config::from_toml("[bed]\ndiameters = [240e-6]\ncounts = [300]\n", "r.toml").unwrap();
    let a = prep::generate(&GenerateParams::of(&with), 3).unwrap();
    let b = prep::generate(&GenerateParams::of(&without), 3).unwrap();
    assert_eq!(a.grains.x, b.grains.x);
    assert_eq!(a.grains.z, b.grains.z);
}

/// The presets: data/hexagonal.toml's bed as deep as the published random bed (within half a
/// row spacing), data/equal-random.toml the same grains at random; both data/paper.toml apart
/// from [bed] and [run].
#[test]
fn presets_change_only_the_bed() {
    let load = |f: &str| Config::load(&splash_repo(f)).unwrap_or_else(|e| panic!("{e}"));
    let paper = load("data/paper.toml");
    let hex = load("data/hexagonal.toml");
    let equal = load("data/equal-random.toml");
    for c in [&hex, &equal] {
        let mut same = c.clone();
        same.bed = paper.bed.clone();
        same.run = paper.run.clone();
        assert_eq!(same, paper);
        assert_eq!(c.bed.diameters, vec![240e-6]);
        assert_eq!(c.bed.counts, hex.bed.counts);
    }
    assert_ne!(hex.bed, equal.bed);
    // The same grains, the same generation seed: only the structure differs.
    assert_eq!(equal.bed.area_fraction, hex.bed.area_fraction);
    assert_eq!(equal.bed.seed, hex.bed.seed);
    assert!(hex.to_toml().contains("structure = \"hexagonal\""));
    assert!(!equal.to_toml().contains("structure"));
    let random = read_bed(&splash_repo("data/beds/paper_seed1.h5")).unwrap();
    let bed = prep::generate(&GenerateParams::of(&hex), 1).unwrap();
    let (z_hex, z_random) = (bed.z_top(), random.state.z_top());
    eprintln!(
        "hexagonal bed of {} grains, z_b = {:.3} mm at generation; the published bed's {:.3} mm",
        bed.grains.len(),
        z_hex * 1e3,
        z_random * 1e3
    );
    assert!((z_hex - z_random).abs() < 0.5 * 0.866 * 240e-6);
}

fn splash_repo(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Bond-orientational order: for each grain with at least two neighbours closer than
/// `cutoff`, ψ6 = |mean over them of exp(6iθ)| (1 in a hexagonal lattice); the mean over the
/// grains, and the fraction of grains with exactly six such neighbours.
fn hexatic(g: &Grains, l: f64, cutoff: f64) -> (f64, f64) {
    let (mut sum, mut counted, mut six) = (0.0, 0usize, 0usize);
    for i in 0..g.len() {
        let (mut re, mut im, mut k) = (0.0, 0.0, 0usize);
        for j in 0..g.len() {
            if j == i || distance(g, l, i, j) >= cutoff {
                continue;
            }
            let mut dx = g.x[j] - g.x[i];
            dx -= l * (dx / l).round();
            let th = (g.z[j] - g.z[i]).atan2(dx);
            re += (6.0 * th).cos();
            im += (6.0 * th).sin();
            k += 1;
        }
        if k == 6 {
            six += 1;
        }
        if k >= 2 {
            sum += re.hypot(im) / k as f64;
            counted += 1;
        }
    }
    (sum / counted as f64, six as f64 / g.len() as f64)
}

/// The two shipped prepared beds: made with their presets, at rest, carried by the floor; the
/// hexagonal one still ordered after settling (ψ6 and six neighbours within 1.05 d̄), the
/// random one of the same grains less so.
#[test]
fn shipped_ordered_and_control_beds_are_at_rest_and_the_hexagonal_one_ordered() {
    let mut order = Vec::new();
    for (file, preset) in [
        ("data/beds/hexagonal_seed1.h5", "data/hexagonal.toml"),
        ("data/beds/equal_random_seed1.h5", "data/equal-random.toml"),
    ] {
        let bed = read_bed(&splash_repo(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let cfg = Config::from_toml(&bed.config_toml, file).unwrap();
        let mut want = Config::load(&splash_repo(preset)).unwrap();
        want.run = cfg.run.clone();
        assert_eq!(cfg, want, "{file} made with {preset}");
        assert!(bed.info.at_rest, "{file}");
        assert_eq!(bed.state.grains.len(), 2600);
        let mut sim = Simulation::new(cfg.sim_params(), bed.state.clone()).unwrap();
        sim.step();
        let s = prep::summarize(&sim);
        assert!(prep::at_rest(&sim, &cfg.relax), "{file} not at rest");
        assert_eq!(s.free_grains, 0, "{file}");
        let (psi6, six) = hexatic(&bed.state.grains, cfg.box_.length, 1.05 * 240e-6);
        eprintln!(
            "{file}: z_b = {:.3} mm, area fraction {:.4}, {} contacts, {} floor contacts, \
             mean psi6 {psi6:.4}, six neighbours within 1.05 d: {:.4} of the grains",
            s.z_b * 1e3,
            s.packing_fraction,
            s.contacts,
            s.floor_contacts,
            six
        );
        order.push((psi6, six));
        if cfg.bed.structure == splash::config::Structure::Hexagonal {
            // Settling moves the grains of the lattice by much less than a diameter.
            let made = prep::generate(&GenerateParams::of(&cfg), 1).unwrap().grains;
            let g = &bed.state.grains;
            let shift = |i: usize| {
                let mut dx = (g.x[i] - made.x[i]).abs();
                dx = dx.min(cfg.box_.length - dx);
                dx.hypot(g.z[i] - made.z[i])
            };
            let max = (0..g.len()).map(shift).fold(0.0, f64::max);
            let drop = (0..104).map(|i| made.z[i] - g.z[i]).fold(0.0, f64::max);
            eprintln!(
                "{file}: grains moved at most {:.3} um from the lattice while settling; the first \
                 row dropped at most {:.3} um",
                max * 1e6,
                drop * 1e6
            );
            assert!(max < 0.05 * 240e-6, "moved {max} m");
        }
    }
    let (hex, random) = (order[0], order[1]);
    assert!(
        hex.0 > 0.95 && hex.1 > 0.9,
        "hexagonal bed lost its order: {hex:?}"
    );
    assert!(
        random.0 < hex.0 && random.1 < hex.1,
        "{random:?} vs {hex:?}"
    );
}
