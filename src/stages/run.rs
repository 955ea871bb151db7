//! `splash run`: every stage in order — generate → relax (or the prepared bed named by
//! `[run] bed`) → inject → weight → fit → splash-function → plot — each skipped when its
//! output exists and its recorded provenance still matches.
//!
//! "Up to date" means: the output file is there, of the right kind and format version; the
//! stage's parameter struct (`crate::params`: exactly what the stage reads of the config),
//! rebuilt from the file's stored `config` text, equals the one built from the current config;
//! and the content hashes of its inputs, read from its `inputs` attribute, equal the inputs'
//! current content hashes. A stage whose inputs changed is redone; its new output changes the
//! inputs of the next stage, which is then redone too. An interrupted inject resumes from its
//! journal. Every stage runs in this process.
//!
//! So a change of the config reruns the stages that read the changed value and, downstream,
//! those whose inputs it changed; a value no stage reads (a relaxation setting with a prepared
//! bed, the weight table with the exponential weights) reruns nothing. Fit, the splash function
//! and plot also depend on the reference values (`data/reference.toml`, the built-in copy or
//! `--reference`): fits.h5 and splash_function.h5 record their hash as an input, the figures'
//! stamp too.

use crate::config::Config;
use crate::io::h5::{FileKind, H5File};
use crate::io::journal::Journal;
use crate::io::{BED_FORMAT_VERSION, EJECTA_FORMAT_VERSION};
use crate::reference::Reference;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The stages of `splash run`, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Stage {
    Generate,
    Relax,
    Inject,
    Weight,
    Fit,
    SplashFunction,
    Plot,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Generate => "generate",
            Stage::Relax => "relax",
            Stage::Inject => "inject",
            Stage::Weight => "weight",
            Stage::Fit => "fit",
            Stage::SplashFunction => "splash-function",
            Stage::Plot => "plot",
        }
    }
}

/// The fields of a stage's parameter struct that differ between the config an output stored
/// and the current one (`crate::params`), for each stage; empty when none does.
pub fn changed_params(stage: Stage, stored: &Config, now: &Config) -> Vec<String> {
    use crate::params::*;
    match stage {
        Stage::Generate => changed_fields(&GenerateParams::of(stored), &GenerateParams::of(now)),
        Stage::Relax => changed_fields(&RelaxParams::of(stored), &RelaxParams::of(now)),
        Stage::Inject => changed_fields(&InjectParams::of(stored), &InjectParams::of(now)),
        Stage::Weight => changed_fields(&WeightParams::of(stored), &WeightParams::of(now)),
        Stage::Fit => changed_fields(&stored.fit, &now.fit),
        Stage::SplashFunction => changed_fields(
            &SplashFunctionParams::of(stored),
            &SplashFunctionParams::of(now),
        ),
        Stage::Plot => Vec::new(),
    }
}

/// Every stage in order (generate -> relax, or the config's prepared bed -> inject -> weight
/// -> fit -> plot), skipping each stage whose output is up to date.
///
/// A stage is up to date when its output exists and records a config that gives the same
/// stage parameters, the same input content hashes and the current format version; otherwise
/// it is redone, and so is everything downstream. An interrupted run resumes where it stopped (inject's journal).
/// With no arguments: data/paper.toml and its prepared bed data/beds/paper_seed1.h5.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Config file (TOML). Its [run] bed names a prepared bed to use instead of generating one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Folder of all outputs (default: results/<the config file's name without .toml>,
    /// e.g. results/paper for data/paper.toml).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Stop after this stage.
    #[arg(long, value_enum, default_value = "plot")]
    pub until: Stage,
    /// Worker threads of inject (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Reference values to set beside the results (default: the copy of
    /// data/reference.toml built into splash); their hash is recorded in the output.
    #[arg(long)]
    pub reference: Option<PathBuf>,
}

/// Where `splash run` puts each output inside the output folder.
pub struct Outputs {
    pub bed_raw: PathBuf,
    pub bed: PathBuf,
    pub ejecta: PathBuf,
    pub weighted: PathBuf,
    pub fits: PathBuf,
    pub table: PathBuf,
    pub splash_function: PathBuf,
    pub figures: PathBuf,
}

impl Outputs {
    pub fn new(dir: &Path) -> Outputs {
        Outputs {
            bed_raw: dir.join("bed_raw.h5"),
            bed: dir.join("bed.h5"),
            ejecta: dir.join("ejecta.h5"),
            weighted: dir.join("weighted.h5"),
            fits: dir.join("fits.h5"),
            table: dir.join("table1.csv"),
            splash_function: dir.join("splash_function.h5"),
            figures: dir.join("figures"),
        }
    }
}

/// Why a stage must run, or `None` when its output is up to date.
type Stale = Option<String>;

/// The stored content hash of a splash file.
fn content_hash(path: &Path) -> Result<String> {
    Ok(H5File::open(path)?.attr_str("/", "content_sha256")?)
}

/// Compare an output's provenance with what it would be now.
fn stale(
    path: &Path,
    kind: FileKind,
    format_version: Option<u64>,
    cfg: &Config,
    stage: Stage,
    inputs: &[&str],
) -> Stale {
    if !path.exists() {
        return Some("no output yet".into());
    }
    let f = match H5File::open(path) {
        Ok(f) => f,
        Err(e) => return Some(format!("output unreadable ({e})")),
    };
    let p = match f.provenance() {
        Ok(p) => p,
        Err(e) => return Some(format!("output has no provenance ({e})")),
    };
    if p.kind != kind.as_str() {
        return Some(format!(
            "output is a {} file, not {}",
            p.kind,
            kind.as_str()
        ));
    }
    if let Some(v) = format_version {
        if p.format_version != v {
            return Some(format!("format version {} -> {v}", p.format_version));
        }
    }
    let stored = match Config::from_toml(&p.config, "stored config") {
        Ok(c) => c,
        Err(e) => return Some(format!("stored config unusable ({e})")),
    };
    let changed = changed_params(stage, &stored, cfg);
    if !changed.is_empty() {
        return Some(format!("its parameters changed: {}", changed.join(", ")));
    }
    let mut have: Vec<&str> = p.inputs.iter().map(|(_, h)| h.as_str()).collect();
    let mut want: Vec<&str> = inputs.to_vec();
    have.sort_unstable();
    want.sort_unstable();
    if have != want {
        return Some("an input changed".into());
    }
    None
}

/// Print the stage's verdict; true when it must run.
fn announce(stage: Stage, why: &Stale) -> bool {
    match why {
        None => {
            eprintln!("run: {:<8} up to date", stage.name());
            false
        }
        Some(w) => {
            eprintln!("run: {:<8} running ({w})", stage.name());
            true
        }
    }
}

/// `splash run`.
pub fn run(opt: &RunArgs) -> Result<()> {
    let start = Instant::now();
    let default_config = Path::new("data/paper.toml");
    let config_path = opt.config.as_deref().unwrap_or(default_config);
    if opt.config.is_none() && !config_path.exists() {
        bail!(
            "no --config given and data/paper.toml is not in this folder; run from the \
             repository's folder or pass --config"
        );
    }
    let cfg = Config::load(config_path)?;
    let reference = Reference::load(opt.reference.as_deref())?;
    let out_dir = match &opt.out_dir {
        Some(d) => d.clone(),
        None => Path::new("results").join(config_path.file_stem().unwrap_or("run".as_ref())),
    };
    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("creating the output folder {}", out_dir.display()))?;
    let out = Outputs::new(&out_dir);
    let mut timings: Vec<(Stage, f64)> = Vec::new();
    let timed = |stage: Stage, t: Instant, timings: &mut Vec<(Stage, f64)>| {
        timings.push((stage, t.elapsed().as_secs_f64()));
    };

    // The beds: the prepared ones the config names, or generate + relax one.
    if cfg.run.bed.is_some() && !cfg.run.beds.is_empty() {
        bail!(
            "{}: [run] names both `bed` and `beds`; keep one of them",
            config_path.display()
        );
    }
    let named: Vec<PathBuf> = cfg
        .run
        .bed
        .iter()
        .chain(&cfg.run.beds)
        .map(|b| {
            let b = Path::new(b);
            if b.is_absolute() {
                b.to_path_buf()
            } else {
                config_path.parent().unwrap_or(Path::new(".")).join(b)
            }
        })
        .collect();
    let shipped = (!named.is_empty()).then_some(named);
    let bed_paths: Vec<PathBuf> = match &shipped {
        Some(beds) => {
            // Check every bed before saying anything.
            let mut ok = Vec::with_capacity(beds.len());
            for b in beds {
                let f = H5File::open(b).map_err(|e| {
                    anyhow::anyhow!("{e} (a bed named by [run] in {})", config_path.display())
                })?;
                f.expect_kind(FileKind::Bed, BED_FORMAT_VERSION)?;
                let stored =
                    Config::from_toml(&f.attr_str("/", "config")?, &b.display().to_string())?;
                for s in super::inject::BED_PHYSICS {
                    if stored.section_toml(s) != cfg.section_toml(s) {
                        bail!(
                            "the prepared bed {} was made with another [{s}] section than {}; \
                             remove it from the [run] section to generate and relax a bed",
                            b.display(),
                            config_path.display()
                        );
                    }
                }
                ok.push(f.attr_str("/", "content_sha256")?);
            }
            for (b, hash) in beds.iter().zip(&ok) {
                eprintln!(
                    "run: generate, relax: skipped, using the prepared bed {} (content {})",
                    b.display(),
                    &hash[..12.min(hash.len())]
                );
            }
            beds.clone()
        }
        None => {
            let why = stale(
                &out.bed_raw,
                FileKind::Bed,
                Some(BED_FORMAT_VERSION),
                &cfg,
                Stage::Generate,
                &[],
            );
            if announce(Stage::Generate, &why) {
                let t = Instant::now();
                super::generate::write_generated(&cfg, &out.bed_raw)?;
                timed(Stage::Generate, t, &mut timings);
            }
            if opt.until >= Stage::Relax {
                let raw_hash = content_hash(&out.bed_raw)?;
                let why = stale(
                    &out.bed,
                    FileKind::Bed,
                    Some(BED_FORMAT_VERSION),
                    &cfg,
                    Stage::Relax,
                    &[&raw_hash],
                );
                if announce(Stage::Relax, &why) {
                    let t = Instant::now();
                    super::relax::run(&super::relax::RelaxArgs {
                        bed: out.bed_raw.clone(),
                        out: out.bed.clone(),
                        config: Some(config_path.to_path_buf()),
                        checkpoint: None,
                        checkpoint_every: u64::MAX,
                        max_steps: None,
                    })?;
                    timed(Stage::Relax, t, &mut timings);
                }
            }
            vec![out.bed.clone()]
        }
    };

    let mut produced: Vec<(&str, PathBuf)> = Vec::new();
    if shipped.is_none() {
        produced.push(("unrelaxed bed", out.bed_raw.clone()));
    }
    let finish = |produced: &[(&str, PathBuf)], timings: &[(Stage, f64)], note: Option<&str>| {
        if let Some(n) = note {
            eprintln!("run: {n}");
        }
        println!("outputs:");
        for (what, p) in produced {
            println!("  {what:<14} {}", p.display());
        }
        let ran: Vec<String> = timings
            .iter()
            .map(|(s, t)| format!("{} {t:.1} s", s.name()))
            .collect();
        eprintln!(
            "run: done in {:.1} s ({})",
            start.elapsed().as_secs_f64(),
            if ran.is_empty() {
                "everything was up to date".to_string()
            } else {
                ran.join(", ")
            }
        );
    };
    let beds_produced = |produced: &mut Vec<(&str, PathBuf)>| {
        for b in &bed_paths {
            produced.push(("bed", b.clone()));
        }
    };
    if opt.until < Stage::Inject {
        if opt.until >= Stage::Relax {
            beds_produced(&mut produced);
        }
        finish(
            &produced,
            &timings,
            Some(&format!("stopped after {}", opt.until.name())),
        );
        return Ok(());
    }
    beds_produced(&mut produced);

    // Inject, resuming from its journal.
    let hashes = bed_paths
        .iter()
        .map(|b| content_hash(b))
        .collect::<Result<Vec<_>>>()?;
    let bed_hash = super::inject::beds_key(&hashes);
    let why = stale(
        &out.ejecta,
        FileKind::Ejecta,
        Some(EJECTA_FORMAT_VERSION),
        &cfg,
        Stage::Inject,
        &[&bed_hash],
    );
    if announce(Stage::Inject, &why) {
        let t = Instant::now();
        let lock = crate::io::lock::OutputLock::acquire(&out.ejecta)?;
        let jpath = super::inject::journal_path(&out.ejecta);
        if jpath.exists() {
            let params = crate::params::InjectParams::of(&cfg);
            let key = super::inject::journal_key(&params, &bed_hash, None);
            if Journal::open(&jpath, &key).is_err() {
                eprintln!(
                    "run: inject: removing {}, the journal of another sweep or bed",
                    jpath.display()
                );
                std::fs::remove_file(&jpath)
                    .with_context(|| format!("removing {}", jpath.display()))?;
            }
        }
        super::inject::run_locked(
            &lock,
            &super::inject::InjectArgs {
                bed: bed_paths.clone(),
                config: Some(config_path.to_path_buf()),
                out: out.ejecta.clone(),
                shard: None,
                threads: opt.threads,
                keep_journal: false,
                allow_bed_mismatch: false,
            },
        )?;
        timed(Stage::Inject, t, &mut timings);
    }
    produced.push(("ejecta", out.ejecta.clone()));
    if opt.until < Stage::Weight {
        finish(
            &produced,
            &timings,
            Some("stopped after inject (--until inject)"),
        );
        return Ok(());
    }

    // The analysis stages.
    let ejecta_hash = content_hash(&out.ejecta)?;
    let why = stale(
        &out.weighted,
        FileKind::Weighted,
        None,
        &cfg,
        Stage::Weight,
        &[&ejecta_hash],
    );
    if announce(Stage::Weight, &why) {
        let t = Instant::now();
        super::weight::run(&super::weight::WeightArgs {
            ejecta: vec![out.ejecta.clone()],
            config: Some(config_path.to_path_buf()),
            out: out.weighted.clone(),
        })?;
        timed(Stage::Weight, t, &mut timings);
    }
    produced.push(("weighted", out.weighted.clone()));
    if opt.until >= Stage::Fit {
        let weighted_hash = content_hash(&out.weighted)?;
        let mut why = stale(
            &out.fits,
            FileKind::Fits,
            None,
            &cfg,
            Stage::Fit,
            &[&weighted_hash, reference.sha256()],
        );
        if why.is_none() && !out.table.exists() {
            why = Some("no table yet".into());
        }
        if announce(Stage::Fit, &why) {
            let t = Instant::now();
            let args = super::fit::FitArgs {
                weighted: out.weighted.clone(),
                out: out.fits.clone(),
                table: Some(out.table.clone()),
                config: Some(config_path.to_path_buf()),
                reference: opt.reference.clone(),
            };
            super::fit::run_with(&args, &reference)?;
            timed(Stage::Fit, t, &mut timings);
        }
        produced.push(("fits", out.fits.clone()));
        produced.push(("table 1", out.table.clone()));
        produced.push(("table 1 (md)", out.table.with_extension("md")));
    }
    if opt.until >= Stage::SplashFunction {
        let (csv, json) = super::splash_function::companions(&out.splash_function);
        let mut why = stale(
            &out.splash_function,
            FileKind::SplashFunction,
            Some(crate::io::splash_function_file::SPLASH_FUNCTION_FORMAT_VERSION),
            &cfg,
            Stage::SplashFunction,
            &[&ejecta_hash, reference.sha256()],
        );
        if why.is_none() && !(csv.exists() && json.exists()) {
            why = Some("no CSV or JSON yet".into());
        }
        if announce(Stage::SplashFunction, &why) {
            let t = Instant::now();
            let args = super::splash_function::SplashFunctionArgs {
                ejecta: vec![out.ejecta.clone()],
                config: Some(config_path.to_path_buf()),
                out: out.splash_function.clone(),
                figures: Some(out.figures.clone()),
                reference: opt.reference.clone(),
            };
            super::splash_function::run_with(&args, &reference)?;
            timed(Stage::SplashFunction, t, &mut timings);
        }
        produced.push(("splash function", out.splash_function.clone()));
        produced.push(("  its CSV", csv));
        produced.push(("  its JSON", json));
    }
    if opt.until >= Stage::Plot {
        // Figures carry no provenance: a stamp file records the hashes they were drawn from.
        let stamp = out.figures.join(".splash-run-stamp");
        let want = format!(
            "fits={}\nweighted={}\nejecta={}\nreference={}\n",
            content_hash(&out.fits)?,
            content_hash(&out.weighted)?,
            ejecta_hash,
            reference.sha256()
        );
        let why = match std::fs::read_to_string(&stamp) {
            Ok(s) if s == want => None,
            Ok(_) => Some("an input changed".to_string()),
            Err(_) => Some("no figures yet".to_string()),
        };
        if announce(Stage::Plot, &why) {
            let t = Instant::now();
            let args = super::plot::PlotArgs {
                fits: out.fits.clone(),
                weighted: out.weighted.clone(),
                ejecta: out.ejecta.clone(),
                out_dir: out.figures.clone(),
                trajectory: None,
                reference: opt.reference.clone(),
            };
            super::plot::run_with(&args, &reference)?;
            crate::io::h5::write_atomic(&stamp, want.as_bytes())?;
            timed(Stage::Plot, t, &mut timings);
        }
        produced.push(("figures", out.figures.clone()));
        if let Ok(t) = std::fs::read_to_string(out.table.with_extension("md")) {
            println!("{t}");
        }
    }
    finish(&produced, &timings, None);
    Ok(())
}
