//! `splash inspect FILE`: a human summary of any stage file: its kind and provenance, then the
//! figures of that kind (for a bed: grains, z_b, energy, contacts, floor force over weight; for
//! an ejecta file: injections, ejecta per injection, rebounds, stop reasons; for a weighted file:
//! the weighting and, per speed, injections, ejecta per population and mean ejection speed; for
//! a fits file: per speed the main fits with uncertainties, the AIC ranking, and Table 1; for a
//! splash function: its counting mode and laws with intervals and, from format 3 on, the
//! scales, the joint laws AIC ranks first, the replacement capacity's speed of 1 and the
//! recorded impacts).

use crate::io::bed_file::read_bed;
use crate::io::h5::H5File;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Summarise any splash file: kind, provenance, and its key figures.
#[derive(clap::Args)]
pub struct InspectArgs {
    /// The file to summarise.
    pub file: PathBuf,
}

pub fn run(a: &InspectArgs) -> Result<()> {
    let path = a.file.as_path();
    let f = H5File::open(path)?;
    let prov = f.provenance()?;
    let stored = f.attr_str("/", "content_sha256").unwrap_or_default();
    println!("{}: splash {} file", path.display(), prov.kind);
    println!("  format version  {}", prov.format_version);
    println!("  written by      splash {}", prov.splash_version);
    println!("  created         {}", prov.created);
    println!("  content sha256  {stored}");
    if prov.inputs.is_empty() {
        println!("  inputs          none");
    }
    for (name, hash) in &prov.inputs {
        println!("  input           {name} (content {hash})");
    }
    match prov.kind.as_str() {
        "bed" => inspect_bed(path)?,
        "ejecta" => inspect_ejecta(path)?,
        "weighted" => inspect_weighted(path)?,
        "fits" => inspect_fits(path)?,
        "splash-function" => inspect_splash_function(&f)?,
        _ => {
            for g in f.group_names("/")? {
                let names = f.dataset_names(&format!("/{g}"))?;
                println!("  /{g}: {}", names.join(", "));
            }
        }
    }
    Ok(())
}

fn inspect_bed(path: &Path) -> Result<()> {
    let bed = read_bed(path)?;
    let s = &bed.state;
    let i = &bed.info;
    let n = s.grains.len();
    let mut sizes: Vec<(u64, usize)> = Vec::new();
    for &d in &s.grains.d {
        let um = (d * 1e6).round() as u64;
        match sizes.iter_mut().find(|(k, _)| *k == um) {
            Some(e) => e.1 += 1,
            None => sizes.push((um, 1)),
        }
    }
    sizes.sort();
    let sizes: Vec<String> = sizes.iter().map(|(d, c)| format!("{c} x {d} um")).collect();
    println!("  grains          {n} ({})", sizes.join(", "));
    println!(
        "  floor           {} fixed grains of {:.0} um",
        s.floor.x.len(),
        s.floor.d * 1e6
    );
    println!(
        "  time            t = {:.3} ms after {} steps of dt = {:.4e} s",
        i.t * 1e3,
        i.steps,
        i.dt
    );
    println!("  at rest         {}", if i.at_rest { "yes" } else { "no" });
    println!(
        "  z_b             {:.4} mm (highest grain top)",
        i.z_b * 1e3
    );
    println!("  kinetic energy  {:.3e} J", i.kinetic_energy);
    println!("  max speed       {:.3e} m/s", i.max_speed);
    println!(
        "  contacts        {} grain-grain ({} with tangential history), {} floor",
        s.contacts.len(),
        s.contacts.iter().filter(|c| c.delta_t != 0.0).count(),
        s.floor_contacts.len()
    );
    if let Some(c) = i.coordination_number {
        println!("  coordination    {c:.3} contacts per grain");
    }
    if let Some(p) = i.packing_fraction {
        println!("  packing         area fraction {p:.4} between the floor and z_b");
    }
    if let Some(f) = i.floor_force_over_weight {
        println!("  floor / weight  {f:.6}");
    }
    let cfg = crate::config::Config::from_toml(
        &bed.config_toml,
        &format!("{} (stored config)", path.display()),
    )?;
    let sf = crate::prep::surface(&s.grains, cfg.box_.length);
    println!(
        "  surface         median {:.4} mm, roughness (rms) {:.1} um, z_b - median {:.1} um, \
         z0 = z_b + d_mean above it {:.1} um on average, slope over d_mean {:.1} deg rms, \
         area fraction {:.3} in the 3 d_mean below the median",
        sf.median * 1e3,
        sf.roughness * 1e6,
        sf.z_b_above_median * 1e6,
        sf.z0_above_surface * 1e6,
        sf.slope_rms,
        sf.top_packing
    );
    Ok(())
}

fn inspect_ejecta(path: &Path) -> Result<()> {
    let e = crate::io::read_ejecta(path)?;
    let t = crate::inject::Tally::of(&e.records);
    let n = t.injections;
    let shard = e.shard.map_or("complete sweep".to_string(), |(i, k)| {
        format!("shard {i}/{k}")
    });
    println!("  mode            {}", e.mode);
    println!("  injections      {n} of {} ({shard})", e.total);
    println!(
        "  bed ejecta      {} ({:.3} per injection)",
        t.bed_ejecta,
        t.ejecta_per_injection()
    );
    println!("  rebounds        {} of {n}", t.rebounds);
    println!(
        "  time caps       {} of {n} injections stopped at sweep.max_time",
        t.time_caps
    );
    println!(
        "  simulated       {:.3} s in {} steps ({:.1} ms per injection)",
        t.duration,
        t.steps,
        1e3 * t.duration / n.max(1) as f64
    );
    let cells = crate::inject::cell_summary(&e.records);
    if !cells.is_empty() {
        println!("  splash function per cell (mean ± standard error):");
        println!(
            "    {:>6} {:>6} {:>5}  {:>17}  {:>15}  {:>15}  {:>17}  {:>21}",
            "v (m/s)",
            "theta",
            "n",
            "bed ejecta",
            "P(rebound)",
            "restitution",
            "ejecta speed (m/s)",
            "ejected mass (kg)"
        );
        for c in &cells {
            println!(
                "    {:>6.2} {:>6.1} {:>5}  {:>7.3} ± {:<7.3}  {:>6.3} ± {:<6.3}  {:>6.3} ± {:<6.3}  {:>7.3} ± {:<7.3}  {:>9.3e} ± {:<9.3e}",
                c.speed,
                c.angle,
                c.injections,
                c.bed_ejecta.mean,
                c.bed_ejecta.se,
                c.rebound_probability.mean,
                c.rebound_probability.se,
                c.restitution.mean,
                c.restitution.se,
                c.ejecta_speed.mean,
                c.ejecta_speed.se,
                c.ejected_mass.mean,
                c.ejected_mass.se
            );
        }
    }
    Ok(())
}

fn inspect_weighted(path: &Path) -> Result<()> {
    let w = crate::io::analysis_file::read_weighted(path)?;
    println!("  weighting       {}", w.weight_kind);
    println!(
        "  normalisation   {}",
        if w.per_injection {
            "per injection (cells with more ejecta per impact count more)"
        } else {
            "each cell's distribution normalised before weighting"
        }
    );
    for s in &w.speeds {
        println!(
            "  v_i = {} m/s    {} injections in {} angle cells",
            s.speed,
            s.impacts.len(),
            s.angles.len()
        );
        for p in &s.populations {
            println!(
                "    {:<8} {:>7} ejecta, effective {:>9.1}, <v_e> = {:.4} m/s",
                p.population, p.n_ejecta, p.effective_entries, p.mean_speed
            );
        }
    }
    Ok(())
}

fn inspect_fits(path: &Path) -> Result<()> {
    let f = crate::io::analysis_file::read_fits(path)?;
    let mut speeds: Vec<(usize, f64)> = f.fits.iter().map(|x| (x.speed_index, x.speed)).collect();
    speeds.dedup();
    let show = |x: &crate::io::analysis_file::StoredParam| {
        format!(
            "{} = {:.4} ± {:.4} [{:.4}, {:.4}]",
            x.name,
            x.value,
            if x.std_error.is_nan() {
                x.bootstrap_std_error
            } else {
                x.std_error
            },
            x.ci_low,
            x.ci_high
        )
    };
    for (k, v) in speeds {
        println!("  v_i = {v} m/s");
        for pop in ["all", "bed", "rebound"] {
            let here: Vec<_> = f
                .fits
                .iter()
                .filter(|x| x.speed_index == k && x.population == pop)
                .collect();
            for name in [
                "angle_exp_ls",
                "angle_exp_ml",
                "angle_exp_loglin",
                "vstar_lognormal_ls",
                "figures",
            ] {
                if let Some(x) = here.iter().find(|x| x.name == name) {
                    let ps: Vec<String> =
                        x.params.iter().filter(|p| !p.derived).map(show).collect();
                    println!("    {pop:<8} {name:<20} {}", ps.join(", "));
                }
            }
            let mut ranked: Vec<_> = here
                .iter()
                .filter(|x| x.attrs.contains_key("aic_rank"))
                .collect();
            ranked.sort_by(|a, b| a.attr_f64("aic_rank").total_cmp(&b.attr_f64("aic_rank")));
            let r: Vec<String> = ranked
                .iter()
                .map(|x| format!("{} (AIC {:.1})", x.attr_str("family"), x.attr_f64("aic")))
                .collect();
            if !r.is_empty() {
                println!("    {pop:<8} v* families by AIC: {}", r.join(" < "));
            }
        }
        time_window_lines(&f.fits, k);
    }
    let (_, md) = crate::analysis::table_text(&f.table1);
    println!();
    print!("{md}");
    Ok(())
}

/// The ejection-time windows' tail fits of speed index `k`, one line per window and variable:
/// the cut-off, the tail's share and the families by AIC (difference to the best).
fn time_window_lines(fits: &[crate::io::analysis_file::StoredFit], k: usize) {
    let mut pops: Vec<&str> = fits
        .iter()
        .filter(|x| x.speed_index == k && x.population.starts_with("time_window_"))
        .map(|x| x.population.as_str())
        .collect();
    pops.sort_by_key(|p| {
        p.trim_start_matches("time_window_")
            .parse::<usize>()
            .unwrap_or(0)
    });
    pops.dedup();
    for pop in pops {
        for var in ["vstar", "vzstar"] {
            let mut here = crate::io::analysis_file::fits_of(fits, k, pop, var);
            here.sort_by(|a, b| a.attr_f64("aic_rank").total_cmp(&b.attr_f64("aic_rank")));
            let Some(best) = here.first() else { continue };
            let ms = |t: f64| (t * 1e4).round() / 10.0;
            let ranked: Vec<String> = here
                .iter()
                .map(|x| {
                    let ps: Vec<String> = x
                        .params
                        .iter()
                        .map(|p| format!("{} = {:.3}", p.name, p.value))
                        .collect();
                    format!(
                        "{} {:+.1} ({})",
                        x.attr_str("family"),
                        x.attr_f64("aic") - best.attr_f64("aic"),
                        ps.join(", ")
                    )
                })
                .collect();
            println!(
                "    t {:>4}–{:<4} ms {var:<6} cut-off {:.3} ({:.0} % of {} ejecta above): {}",
                ms(best.attr_f64("t_lo")),
                ms(best.attr_f64("t_hi")),
                best.attr_f64("x_min"),
                100.0 * best.attr_f64("tail_fraction"),
                best.attr_f64("n_window"),
                ranked.join(" < ")
            );
        }
    }
}

/// The laws of a splash-function file fitted to the cells weighted over angles and to all
/// cells, with their 95 % intervals; the per-speed and per-angle fits are counted.
fn inspect_splash_function(f: &crate::io::H5File) -> Result<()> {
    let cells = f.read::<f64>("/cells/speed")?.len();
    if let Ok(mode) = f.attr_str("/", "mode") {
        println!("  mode            {mode}");
    }
    println!("  cells           {cells}");
    let (mut other, mut failed) = (0usize, 0usize);
    for law in f.group_names("/laws")? {
        for group in f.group_names(&format!("/laws/{law}"))? {
            let g = format!("/laws/{law}/{group}");
            if f.attr_str(&g, "error").is_ok() {
                failed += 1;
                continue;
            }
            if group != "weighted" && group != "all" {
                other += 1;
                continue;
            }
            println!(
                "  {:<22} {} ({}): {}; chi2/dof = {:.1}/{}",
                law,
                f.attr_str(&g, "formula")?,
                f.attr_str(&g, "group")?,
                coefficients(f, &g)?,
                f.attr_f64(&g, "chi2")?,
                f.attr_u64(&g, "dof")?
            );
        }
    }
    println!("  and {other} fits per speed or per angle; {failed} could not be fitted");
    if f.has_group("/capacity") {
        inspect_splash_function_extras(f)?;
    }
    Ok(())
}

/// The coefficients of the fit in group `g`: "name = value [95 % low, high] units, ...".
fn coefficients(f: &crate::io::H5File, g: &str) -> Result<String> {
    let mut coef = Vec::new();
    for p in f.dataset_names(g)? {
        if p == "covariance" {
            continue;
        }
        let d = format!("{g}/{p}");
        let v = f.read::<f64>(&d)?.first().copied().unwrap_or(f64::NAN);
        coef.push(format!(
            "{p} = {v:.4} [{:.4}, {:.4}] {}",
            f.attr_f64(&d, "ci_low")?,
            f.attr_f64(&d, "ci_high")?,
            f.units(&d)?
        ));
    }
    Ok(coef.join(", "))
}

/// What a splash function of format 3 adds: the sweep's scales, the per-cell distributions'
/// reach, the joint laws chosen by AIC, the replacement capacity and the recorded impacts.
fn inspect_splash_function_extras(f: &crate::io::H5File) -> Result<()> {
    println!(
        "  model           {}; d_mean = {:.0} um, sqrt(g d_mean) = {:.4} m/s, rho = {} kg/m^3",
        f.attr_str("/", "model")?,
        f.attr_f64("/", "d_mean")? * 1e6,
        f.attr_f64("/", "sqrt_g_d_mean")?,
        f.attr_f64("/", "density")?
    );
    println!(
        "  ejection height {}",
        f.attr_str("/", "ejection_height_definition")?
    );
    println!(
        "  per cell        P(N = k) for k = 0..{}, with bootstrap SEs (/cells)",
        f.attr_u64("/", "p_ejecta_k_max")?
    );
    for figure in f.group_names("/joint_laws")? {
        for law in f.group_names(&format!("/joint_laws/{figure}"))? {
            let g = format!("/joint_laws/{figure}/{law}");
            // The law AIC ranks first for each figure.
            if f.attr_u64(&g, "aic_rank").ok() != Some(1) {
                continue;
            }
            println!(
                "  joint law       {figure}: {}: {}; chi2/dof = {:.1}/{}",
                f.attr_str(&g, "formula")?,
                coefficients(f, &g)?,
                f.attr_f64(&g, "chi2")?,
                f.attr_u64(&g, "dof")?
            );
        }
    }
    let (lo, hi) = (
        f.attr_f64("/capacity", "data_speed_low")?,
        f.attr_f64("/capacity", "data_speed_high")?,
    );
    let where_ = if f.attr_u64("/capacity", "extrapolated")? == 1 {
        "extrapolated beyond"
    } else {
        "inside"
    };
    match f.attr_str("/capacity/line", "error") {
        Ok(e) => println!("  capacity = 1    not found: {e}"),
        Err(_) => {
            let d = "/capacity/line/v_1";
            println!(
                "  capacity = 1    at v_1 = {:.3} m/s [{:.3}, {:.3}] (95 %), {where_} the data \
                 ({lo}-{hi} m/s)",
                f.read::<f64>(d)?.first().copied().unwrap_or(f64::NAN),
                f.attr_f64(d, "ci_low")?,
                f.attr_f64(d, "ci_high")?
            );
        }
    }
    if f.has_group("/impacts") {
        println!(
            "  impacts         {} recorded, with {} ejecta (/impacts, for `splash sample`)",
            f.read::<u64>("/impacts/records/speed_index")?.len(),
            f.read::<f64>("/impacts/ejecta/d")?.len()
        );
    }
    Ok(())
}
