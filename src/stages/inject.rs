//! `splash inject`: run the sweep of config section `[sweep]` (or shard I/N of it) on a prepared
//! bed, one injection per rayon task, and write an ejecta file. Every finished injection is
//! appended to the resume journal `<out>.journal`; a rerun skips what the journal holds, so a
//! killed run continues where it stopped. Results are sorted canonically before writing, so the
//! output is bit-identical for any thread count, shard split or number of resumes.
//! With several beds, injection k of every cell runs on bed k mod the number of beds.
//! `splash merge` (also here) joins the shards of one sweep into the file an unsharded run writes.

use crate::config::Config;
use crate::dem::BedState;
use crate::inject::{inject, plan, InjectParams, InjectionRecord, PlannedInjection};
use crate::io::bed_file::read_bed;
use crate::io::ejecta_file::{read_ejecta, write_ejecta, EjectaFile};
use crate::io::h5::{sha256_hex, H5File};
use crate::io::journal::Journal;
use crate::io::lock::OutputLock;
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Run the injection sweep of config section [sweep] (or one shard of it) on a prepared bed.
///
/// Finished injections go to the journal <out>.journal as they finish; rerunning the same
/// command after a kill continues where it stopped. The output is bit-identical for any
/// --threads, any shard split (after `splash merge`) and any number of resumes.
/// While it runs it holds the lock <out>.lock: a second inject (or merge) on the same --out
/// is refused at once, naming the process that holds it.
#[derive(clap::Args)]
pub struct InjectArgs {
    /// The prepared bed (from `splash relax`). Repeat it to use several beds (e.g. relaxed
    /// from different generation seeds): injection k of every cell then runs on bed
    /// k mod the number of beds, so the statistics include bed-to-bed variation.
    #[arg(long, required = true)]
    pub bed: Vec<PathBuf>,
    /// Use this config instead of the one stored in the bed.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output ejecta file, e.g. ejecta.h5.
    #[arg(long)]
    pub out: PathBuf,
    /// Run only shard I of N: the injections whose canonical index % N == I.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Keep the journal after the output is written.
    #[arg(long)]
    pub keep_journal: bool,
    /// Inject even if the bed was made with other [material], [contact], [box] or
    /// [integration] values than --config.
    #[arg(long)]
    pub allow_bed_mismatch: bool,
}

/// The config sections that make a bed what it is: an injection into a bed made with other
/// values would mix two models.
pub const BED_PHYSICS: [&str; 4] = ["material", "contact", "box", "integration"];

/// Parse "I/N" with 0 <= I < N.
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (a, b) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard {s:?}: expected I/N, e.g. 0/4"))?;
    let (i, n): (u64, u64) = (
        a.trim()
            .parse()
            .map_err(|_| format!("--shard {s:?}: I is not a number"))?,
        b.trim()
            .parse()
            .map_err(|_| format!("--shard {s:?}: N is not a number"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("--shard {s:?}: need 0 <= I < N"));
    }
    Ok((i, n))
}

/// The journal next to `out`.
pub fn journal_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".journal");
    PathBuf::from(s)
}

/// The journal key of a sweep: what its injections read ([`InjectParams`]), the beds' content
/// hashes, the shard. A journal with another key belongs to another sweep; a change of the
/// config that inject does not read (the analysis sections, say) keeps the journal.
pub fn journal_key(params: &InjectParams, bed_hash: &str, shard: Option<(u64, u64)>) -> String {
    let config_toml = toml::to_string(params).expect("parameters serialise");
    let shard_text = shard.map_or("all".to_string(), |(i, n)| format!("{i}/{n}"));
    // The record layout's version: a journal of records of another layout is another sweep's.
    let v = crate::io::EJECTA_FORMAT_VERSION;
    sha256_hex(format!("{config_toml}\n{bed_hash}\n{shard_text}\nrecords {v}").as_bytes())
}

/// The content hashes of a sweep's beds as one string: the hash of the bed, or the hashes of
/// several beds in order, separated by commas.
pub fn beds_key(hashes: &[String]) -> String {
    hashes.join(",")
}

/// Run the sweep on `--bed` (injection k of every cell uses bed k mod the number of beds),
/// holding the lock of `--out` (`<out>.lock`) throughout: a second run on it is refused.
pub fn run(opt: &InjectArgs) -> Result<()> {
    let lock = OutputLock::acquire(&opt.out)?;
    run_locked(&lock, opt)
}

/// [`run`] for a caller that already holds the lock of `--out` (`splash run`, which first
/// removes a journal of another sweep under it).
pub fn run_locked(lock: &OutputLock, opt: &InjectArgs) -> Result<()> {
    let (beds, out) = (opt.bed.as_slice(), opt.out.as_path());
    if !lock.covers(out) {
        bail!(
            "inject: {} is not the lock of {}",
            lock.path().display(),
            out.display()
        );
    }
    if beds.is_empty() {
        bail!("inject: give a prepared bed with --bed");
    }
    let loaded = read_beds(beds, out)?;
    let bed_hash = beds_key(&loaded.hashes);
    let cfg = match &opt.config {
        Some(p) => Config::load(p)?,
        None => loaded.made_with[0].clone(),
    };
    check_bed_rotation(opt, &loaded.made_with, &cfg)?;
    if !opt.allow_bed_mismatch {
        check_bed_physics(opt, &loaded.made_with, &cfg)?;
    }
    let params = InjectParams::of(&cfg);
    let config_toml = cfg.to_toml();
    let all = plan(&params.plan);
    let total = all.len() as u64;
    let mine: Vec<PlannedInjection> = match opt.shard {
        Some((i, n)) => all.into_iter().filter(|p| p.index % n == i).collect(),
        None => all,
    };
    let key = journal_key(&params, &bed_hash, opt.shard);
    let jpath = journal_path(out);
    let (journal, mut done) = resume(&jpath, &key, &mine)?;
    let resumed = done.len() as u64;
    let todo: Vec<&PlannedInjection> = mine
        .iter()
        .filter(|p| !done.contains_key(&p.index))
        .collect();
    let pool = super::thread_pool(opt.threads).context("starting the worker threads")?;
    let pb = super::progress_bar(
        Some(mine.len() as u64),
        "inject [{elapsed_precise}] {bar:30} {pos}/{len} ({per_sec}, ETA {eta}) {msg}",
    );
    pb.set_position(resumed);
    let _log = super::BatchLog::start(&pb, "inject", "injections");
    let start = Instant::now();
    let new =
        pool.install(|| run_injections(&params, (beds, &loaded.states), &todo, journal, &pb))?;
    pb.finish_and_clear();
    for r in new {
        done.insert(r.index, r);
    }
    let records: Vec<InjectionRecord> = done.into_values().collect();
    let file = EjectaFile {
        config_toml,
        bed_hash,
        mode: params.mode.as_str().to_string(),
        total,
        shard: opt.shard,
        heights: params.heights.clone(),
        cells: crate::inject::cell_summary(&records),
        records,
    };
    write_ejecta(out, &file)?;
    if !opt.keep_journal {
        std::fs::remove_file(&jpath)
            .with_context(|| format!("removing the journal {}", jpath.display()))?;
    }
    summary("inject", &file, resumed, start.elapsed().as_secs_f64(), out);
    Ok(())
}

/// The beds of a sweep as read: each bed's state, content hash and stored config.
struct Beds {
    states: Vec<BedState>,
    hashes: Vec<String>,
    made_with: Vec<Config>,
}

/// Read every bed of `beds` (none of them the output `out`).
fn read_beds(beds: &[PathBuf], out: &Path) -> Result<Beds> {
    let mut loaded = Beds {
        states: Vec::with_capacity(beds.len()),
        hashes: Vec::with_capacity(beds.len()),
        made_with: Vec::with_capacity(beds.len()),
    };
    for b in beds {
        super::check_distinct(b, out)?;
        let bed = read_bed(b)?;
        loaded
            .hashes
            .push(H5File::open(b)?.attr_str("/", "content_sha256")?);
        loaded.made_with.push(Config::from_toml(
            &bed.config_toml,
            &format!("{} (stored config)", b.display()),
        )?);
        loaded.states.push(bed.state);
    }
    Ok(loaded)
}

/// Refuse a bed relaxed with another `[contact] rotation` than `cfg`'s, even with
/// `--allow-bed-mismatch`: a bed at rest without spin is not at rest with it, and a spinning bed
/// cannot be stepped without rotation.
fn check_bed_rotation(opt: &InjectArgs, made_with: &[Config], cfg: &Config) -> Result<()> {
    let want = cfg.contact.rotation;
    for (b, made) in opt.bed.iter().zip(made_with) {
        if made.contact.rotation != want {
            bail!(
                "{}: the bed was relaxed with [contact] rotation = {}, the sweep has rotation = \
                 {want}; relax the bed with the sweep's setting (`splash generate` and `splash \
                 relax` with a config whose [contact] has rotation = {want})",
                b.display(),
                made.contact.rotation
            );
        }
    }
    Ok(())
}

/// Refuse a bed made with other [`BED_PHYSICS`] sections than `cfg`.
fn check_bed_physics(opt: &InjectArgs, made_with: &[Config], cfg: &Config) -> Result<()> {
    for (b, made) in opt.bed.iter().zip(made_with) {
        for name in BED_PHYSICS {
            if made.section_toml(name) != cfg.section_toml(name) {
                bail!(
                    "{}: the bed was made with another [{name}] section than {}; injecting \
                     into it would mix two models. Use a bed made with this config, or pass \
                     --allow-bed-mismatch to inject anyway",
                    b.display(),
                    match &opt.config {
                        Some(p) => p.display().to_string(),
                        None => format!("the config of {}", opt.bed[0].display()),
                    }
                );
            }
        }
    }
    Ok(())
}

/// Open the journal `jpath` of the sweep `key` and take the injections it holds, each checked
/// to be one of `mine` (the sweep or shard).
fn resume(
    jpath: &Path,
    key: &str,
    mine: &[PlannedInjection],
) -> Result<(Journal, BTreeMap<u64, InjectionRecord>)> {
    let (journal, recovered) = Journal::open(jpath, key)?;
    if let Some(problem) = &recovered.problem {
        eprintln!(
            "inject: journal {}: {problem}; dropped the last {} bytes (that injection is rerun)",
            jpath.display(),
            recovered.dropped_bytes
        );
    }
    let wanted: BTreeMap<u64, &PlannedInjection> = mine.iter().map(|p| (p.index, p)).collect();
    let mut done: BTreeMap<u64, InjectionRecord> = BTreeMap::new();
    for r in recovered.records {
        match wanted.get(&r.index) {
            Some(p) if p.seed == r.seed => {
                done.insert(r.index, r);
            }
            _ => bail!(
                "{}: holds injection {} which is not part of this sweep/shard; remove the journal",
                jpath.display(),
                r.index
            ),
        }
    }
    Ok((journal, done))
}

/// Run the injections of `todo` in parallel (in the current rayon pool), injection k of a cell
/// on bed k mod the number of beds, each appended to the journal as it finishes.
fn run_injections(
    params: &InjectParams,
    (beds, states): (&[PathBuf], &[BedState]),
    todo: &[&PlannedInjection],
    journal: Journal,
    pb: &indicatif::ProgressBar,
) -> Result<Vec<InjectionRecord>> {
    let journal = Mutex::new(journal);
    todo.par_iter()
        .map(|p| -> Result<InjectionRecord> {
            let b = (p.k % states.len() as u64) as usize;
            let result = inject(params, &states[b], &p.launch(params.mode))
                .map_err(|e| anyhow!("{}: {e}", beds[b].display()))?;
            let rec = InjectionRecord {
                index: p.index,
                cell: p.cell,
                k: p.k,
                seed: p.seed,
                result,
            };
            journal
                .lock()
                .map_err(|_| anyhow!("journal lock poisoned"))?
                .append(&rec)?;
            pb.inc(1);
            Ok(rec)
        })
        .collect::<Result<Vec<_>>>()
}

fn summary(stage: &str, f: &EjectaFile, resumed: u64, secs: f64, out: &Path) {
    let t = crate::inject::Tally::of(&f.records);
    eprintln!(
        "{stage}: {} injections ({resumed} from the journal, mode {}) in {secs:.1} s: \
         {} bed ejecta ({:.2} per injection), {} rebounds, {} stopped at the time cap, {} steps \
         -> {}",
        t.injections,
        f.mode,
        t.bed_ejecta,
        t.ejecta_per_injection(),
        t.rebounds,
        t.time_caps,
        t.steps,
        out.display()
    );
}

/// Join the shard files of one sweep into the file an unsharded `inject` writes.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Output ejecta file.
    #[arg(long)]
    pub out: PathBuf,
    /// The shard files (all N of them).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

/// `splash merge --out OUT SHARD...`: check that the shards come from one sweep (same config,
/// same bed, same N), are disjoint and complete, and write what an unsharded run writes.
pub fn merge(a: &MergeArgs) -> Result<()> {
    let (out, shards) = (a.out.as_path(), a.shards.as_slice());
    if shards.is_empty() {
        bail!("merge: give at least one shard file");
    }
    let _lock = OutputLock::acquire(out)?;
    for s in shards {
        super::check_distinct(s, out)?;
    }
    let start = Instant::now();
    let mut first: Option<(PathBuf, EjectaFile)> = None;
    let mut seen_shards: BTreeMap<u64, PathBuf> = BTreeMap::new();
    let mut records: BTreeMap<u64, InjectionRecord> = BTreeMap::new();
    for path in shards {
        let f = read_ejecta(path)?;
        let (i, n) = f.shard.unwrap_or((0, 1));
        if let Some((p0, f0)) = &first {
            let what = if f.bed_hash != f0.bed_hash {
                Some(format!(
                    "another bed (content {} vs {})",
                    f.bed_hash, f0.bed_hash
                ))
            } else if f.config_toml != f0.config_toml {
                Some("another config".to_string())
            } else if f.shard.map_or(1, |s| s.1) != f0.shard.map_or(1, |s| s.1) {
                Some("another shard count N".to_string())
            } else {
                None
            };
            if let Some(w) = what {
                bail!(
                    "merge: {} is from {w} than {}; merge only shards of one sweep",
                    path.display(),
                    p0.display()
                );
            }
        }
        if let Some(prev) = seen_shards.insert(i, path.clone()) {
            bail!(
                "merge: {} and {} are both shard {i}/{n}",
                prev.display(),
                path.display()
            );
        }
        for r in &f.records {
            if r.index % n != i || r.index >= f.total {
                bail!(
                    "merge: {}: injection {} does not belong to shard {i}/{n}",
                    path.display(),
                    r.index
                );
            }
        }
        let recs = f.records.clone();
        if first.is_none() {
            first = Some((path.clone(), f));
        }
        for r in recs {
            records.insert(r.index, r);
        }
    }
    let (_, f0) = first.expect("at least one shard");
    let n = f0.shard.map_or(1, |s| s.1);
    let missing: Vec<u64> = (0..n).filter(|i| !seen_shards.contains_key(i)).collect();
    if !missing.is_empty() {
        bail!("merge: shards {missing:?} of {n} are missing");
    }
    if records.len() as u64 != f0.total {
        bail!(
            "merge: the shards hold {} injections, the sweep has {}; a shard is incomplete",
            records.len(),
            f0.total
        );
    }
    let records: Vec<InjectionRecord> = records.into_values().collect();
    let file = EjectaFile {
        config_toml: f0.config_toml,
        bed_hash: f0.bed_hash,
        mode: f0.mode,
        total: f0.total,
        shard: None,
        heights: f0.heights,
        cells: crate::inject::cell_summary(&records),
        records,
    };
    write_ejecta(out, &file)?;
    summary("merge", &file, 0, start.elapsed().as_secs_f64(), out);
    Ok(())
}

/// [`run`] for `splash run`: under the lock of `--out`, a journal there that belongs to another
/// sweep or bed (its key is not this sweep's) is removed first, so that the sweep starts
/// afresh instead of being refused; a journal of this sweep is resumed.
pub fn run_restarting_another_sweep(opt: &InjectArgs) -> Result<()> {
    let lock = OutputLock::acquire(&opt.out)?;
    let jpath = journal_path(&opt.out);
    if jpath.exists() {
        let Some(first) = opt.bed.first() else {
            bail!("inject: give a prepared bed with --bed");
        };
        let hashes = opt
            .bed
            .iter()
            .map(|b| Ok(H5File::open(b)?.attr_str("/", "content_sha256")?))
            .collect::<Result<Vec<_>>>()?;
        let cfg = match &opt.config {
            Some(p) => Config::load(p)?,
            None => Config::from_toml(
                &H5File::open(first)?.attr_str("/", "config")?,
                &format!("{} (stored config)", first.display()),
            )?,
        };
        let key = journal_key(&InjectParams::of(&cfg), &beds_key(&hashes), opt.shard);
        if Journal::open(&jpath, &key).is_err() {
            eprintln!(
                "run: inject: removing {}, the journal of another sweep or bed",
                jpath.display()
            );
            std::fs::remove_file(&jpath)
                .with_context(|| format!("removing {}", jpath.display()))?;
        }
    }
    run_locked(&lock, opt)
}
