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
//!
//! The stages are the rows of [`STAGES`]: each names its output, how that output records what
//! it was made from, its inputs, its parameter struct and the stage's entry point; [`run`]
//! walks the table.

mod stages;

use crate::config::Config;
use crate::io::h5::{FileKind, H5File};
use crate::io::{BED_FORMAT_VERSION, BED_FORMAT_VERSION_SPIN};
use crate::reference::Reference;
use anyhow::{bail, Context, Result};
use stages::{Input, Listed, Record, StageDef, STAGES};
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

    /// The stage's row of [`STAGES`].
    fn def(self) -> &'static StageDef {
        STAGES
            .iter()
            .find(|d| d.stage == self)
            .expect("every stage has a row")
    }
}

/// Whether a stage's output is current.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Freshness {
    /// The output exists and was made from what the stage would read now.
    UpToDate,
    /// The stage must run, for this reason ("no output yet", "an input changed", ...).
    Stale(String),
}

/// The fields of a stage's parameter struct that differ between the config an output stored
/// and the current one (`crate::params`), for each stage; empty when none does.
pub fn changed_params(stage: Stage, stored: &Config, now: &Config) -> Vec<String> {
    match stage.def().params {
        Some(of) => crate::params::changed_fields(&of(stored), &of(now)),
        None => Vec::new(),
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

/// What the stages of one `splash run` share.
struct Ctx<'a> {
    opt: &'a RunArgs,
    config_path: &'a Path,
    cfg: Config,
    reference: Reference,
    out_dir: PathBuf,
    /// The prepared beds `[run]` names, if any (checked against the config).
    prepared: Option<Vec<PathBuf>>,
}

impl Ctx<'_> {
    /// The output of `stage`.
    fn output(&self, stage: Stage) -> PathBuf {
        self.out_dir.join(stage.def().output)
    }

    /// The beds of the sweep: the prepared ones, or the relaxed bed.
    fn beds(&self) -> Vec<PathBuf> {
        match &self.prepared {
            Some(beds) => beds.clone(),
            None => vec![self.output(Stage::Relax)],
        }
    }

    /// The config, as the stages that take a config file are given it.
    fn config(&self) -> Option<PathBuf> {
        Some(self.config_path.to_path_buf())
    }

    /// The name and current content hash of an input (the name is the stamp's).
    fn input(&self, input: Input) -> Result<(String, String)> {
        let hash = match input {
            Input::Output(stage) => content_hash(&self.output(stage))?,
            Input::Beds => {
                let beds = self.beds();
                let hashes = beds.iter().map(|b| content_hash(b));
                super::inject::beds_key(&hashes.collect::<Result<Vec<_>>>()?)
            }
            Input::Reference => self.reference.sha256().into(),
        };
        Ok((input.name(), hash))
    }

    /// Whether the output of `def`, made from `inputs`, is current.
    fn freshness(&self, def: &StageDef, inputs: &[(String, String)]) -> Freshness {
        let out = self.out_dir.join(def.output);
        match def.record {
            Record::Provenance {
                kind,
                version,
                companions,
                missing,
            } => {
                let hashes: Vec<&str> = inputs.iter().map(|(_, h)| h.as_str()).collect();
                let f = provenance(&out, kind, version, &self.cfg, def.params, &hashes);
                let all_there = companions.iter().all(|c| self.out_dir.join(c).exists());
                if f == Freshness::UpToDate && !all_there {
                    Freshness::Stale(missing.into())
                } else {
                    f
                }
            }
            Record::Stamp { file, missing } => match std::fs::read_to_string(out.join(file)) {
                Ok(s) if s == stamp(inputs) => Freshness::UpToDate,
                Ok(_) => Freshness::Stale("an input changed".into()),
                Err(_) => Freshness::Stale(missing.into()),
            },
        }
    }
}

/// The text of a stamp file: one `name=hash` line per input.
fn stamp(inputs: &[(String, String)]) -> String {
    inputs.iter().map(|(n, h)| format!("{n}={h}\n")).collect()
}

/// The stored content hash of a splash file.
fn content_hash(path: &Path) -> Result<String> {
    Ok(H5File::open(path)?.attr_str("/", "content_sha256")?)
}

/// Compare an output's provenance with what it would be now.
fn provenance(
    path: &Path,
    kind: FileKind,
    format_version: Option<u64>,
    cfg: &Config,
    params: Option<fn(&Config) -> toml::Value>,
    inputs: &[&str],
) -> Freshness {
    use Freshness::Stale;
    if !path.exists() {
        return Stale("no output yet".into());
    }
    let f = match H5File::open(path) {
        Ok(f) => f,
        Err(e) => return Stale(format!("output unreadable ({e})")),
    };
    let p = match f.provenance() {
        Ok(p) => p,
        Err(e) => return Stale(format!("output has no provenance ({e})")),
    };
    if p.kind != kind.as_str() {
        return Stale(format!(
            "output is a {} file, not {}",
            p.kind,
            kind.as_str()
        ));
    }
    if let Some(v) = format_version {
        if p.format_version != v {
            return Stale(format!("format version {} -> {v}", p.format_version));
        }
    }
    let stored = match Config::from_toml(&p.config, "stored config") {
        Ok(c) => c,
        Err(e) => return Stale(format!("stored config unusable ({e})")),
    };
    if let Some(of) = params {
        let changed = crate::params::changed_fields(&of(&stored), &of(cfg));
        if !changed.is_empty() {
            return Stale(format!("its parameters changed: {}", changed.join(", ")));
        }
    }
    let mut have: Vec<&str> = p.inputs.iter().map(|(_, h)| h.as_str()).collect();
    let mut want: Vec<&str> = inputs.to_vec();
    have.sort_unstable();
    want.sort_unstable();
    if have != want {
        return Stale("an input changed".into());
    }
    Freshness::UpToDate
}

/// Print the stage's verdict; true when it must run.
fn announce(stage: Stage, why: &Freshness) -> bool {
    match why {
        Freshness::UpToDate => {
            eprintln!("run: {:<8} up to date", stage.name());
            false
        }
        Freshness::Stale(w) => {
            eprintln!("run: {:<8} running ({w})", stage.name());
            true
        }
    }
}

/// `splash run`.
pub fn run(opt: &RunArgs) -> Result<()> {
    let start = Instant::now();
    let ctx = Ctx::new(opt)?;
    let mut timings: Vec<(Stage, f64)> = Vec::new();
    let mut listed: Vec<(&str, PathBuf)> = Vec::new();
    for def in STAGES.iter().take_while(|d| d.stage <= opt.until) {
        let skipped = def.makes_bed && ctx.prepared.is_some();
        if !skipped {
            let out = ctx.output(def.stage);
            let inputs = def
                .inputs
                .iter()
                .map(|&i| ctx.input(i))
                .collect::<Result<Vec<_>>>()?;
            if announce(def.stage, &ctx.freshness(def, &inputs)) {
                let t = Instant::now();
                (def.run)(&ctx, &out)?;
                if let Record::Stamp { file, .. } = def.record {
                    crate::io::h5::write_atomic(&out.join(file), stamp(&inputs).as_bytes())?;
                }
                timings.push((def.stage, t.elapsed().as_secs_f64()));
            }
        }
        for l in def.listed {
            match *l {
                Listed::File(label, name) if !skipped => {
                    listed.push((label, ctx.out_dir.join(name)))
                }
                Listed::File(..) => {}
                Listed::Beds => listed.extend(ctx.beds().into_iter().map(|b| ("bed", b))),
            }
        }
        if let Some(t) = def
            .shows
            .and_then(|f| std::fs::read_to_string(ctx.out_dir.join(f)).ok())
        {
            println!("{t}");
        }
    }
    if let Some(n) = opt.until.def().stop_note {
        eprintln!("run: {n}");
    }
    println!("outputs:");
    for (what, p) in &listed {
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
    Ok(())
}

impl<'a> Ctx<'a> {
    /// Load the config and the reference values, make the output folder and check the
    /// prepared beds `[run]` names, if any, before any stage runs.
    fn new(opt: &'a RunArgs) -> Result<Ctx<'a>> {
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
        let prepared = prepared_beds(config_path, &cfg)?;
        Ok(Ctx {
            opt,
            config_path,
            cfg,
            reference,
            out_dir,
            prepared,
        })
    }
}

/// The prepared beds the config's `[run]` names (relative to the config's folder), each
/// checked to be a bed made with the config's physics; `None` when it names none.
fn prepared_beds(config_path: &Path, cfg: &Config) -> Result<Option<Vec<PathBuf>>> {
    if cfg.run.bed.is_some() && !cfg.run.beds.is_empty() {
        bail!(
            "{}: [run] names both `bed` and `beds`; keep one of them",
            config_path.display()
        );
    }
    let beds: Vec<PathBuf> = cfg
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
    if beds.is_empty() {
        return Ok(None);
    }
    // Check every bed before saying anything.
    let mut hashes = Vec::with_capacity(beds.len());
    for b in &beds {
        let f = H5File::open(b).map_err(|e| {
            anyhow::anyhow!("{e} (a bed named by [run] in {})", config_path.display())
        })?;
        f.expect_kind_versions(FileKind::Bed, BED_FORMAT_VERSION, BED_FORMAT_VERSION_SPIN)?;
        let stored = Config::from_toml(&f.attr_str("/", "config")?, &b.display().to_string())?;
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
        hashes.push(f.attr_str("/", "content_sha256")?);
    }
    for (b, hash) in beds.iter().zip(&hashes) {
        eprintln!(
            "run: generate, relax: skipped, using the prepared bed {} (content {})",
            b.display(),
            &hash[..12.min(hash.len())]
        );
    }
    Ok(Some(beds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_every_stage_once_in_order() {
        let stages: Vec<Stage> = STAGES.iter().map(|d| d.stage).collect();
        let all = <Stage as clap::ValueEnum>::value_variants();
        assert_eq!(stages, all);
    }

    /// An input is the output of a stage before the one that reads it.
    #[test]
    fn every_stage_reads_only_earlier_outputs() {
        for d in &STAGES {
            for i in d.inputs {
                if let Input::Output(s) = i {
                    assert!(
                        *s < d.stage,
                        "{} reads the output of {}",
                        d.stage.name(),
                        s.name()
                    );
                }
            }
        }
    }

    /// The figures' stamp keeps the lines and order of the stamps already written.
    #[test]
    fn the_figures_stamp_names_its_inputs_in_order() {
        let names: Vec<String> = Stage::Plot.def().inputs.iter().map(|i| i.name()).collect();
        assert_eq!(names, ["fits", "weighted", "ejecta", "reference"]);
    }
}
