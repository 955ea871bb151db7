//! The `splash` command line: parse the arguments, run one stage, and map errors to a one-line
//! message and a non-zero exit code. No physics and no file formats here.

use clap::{Parser, Subcommand};
use splash::stages;
use std::path::PathBuf;
use std::process::ExitCode;

/// Grain–bed collision ("splash") statistics from a 2-D discrete-element model.
///
/// The study runs as stages that exchange HDF5 files:
/// generate -> relax -> inject -> weight -> fit -> splash-function -> plot.
/// All quantities are SI unless a name says otherwise (angles in degrees).
#[derive(Parser)]
#[command(name = "splash", version, about, long_about)]
struct Cli {
    /// Without a terminal (a batch job's log), `inject` and `relax` print a progress line
    /// (done / total, rate, ETA) every this many seconds; on a terminal they draw a bar.
    #[arg(long, global = true, default_value_t = 60.0, value_name = "SECONDS")]
    progress_every: f64,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Place the bed's grains at random, at rest, in a loose column above the floor.
    Generate {
        /// Config file (TOML); defaults to the published study's values.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output bed file (HDF5), e.g. bed_raw.h5.
        #[arg(long)]
        out: PathBuf,
        /// Seed of the random placement (overrides bed.seed of the config).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Let a generated bed fall and settle until it is at rest (config section [relax]).
    ///
    /// The input may also be a checkpoint or any bed in mid-fall: relaxation continues exactly
    /// where it stopped, bit for bit.
    Relax {
        /// Input bed file (from `generate`, or a checkpoint).
        #[arg(long)]
        bed: PathBuf,
        /// Output bed file, e.g. bed.h5.
        #[arg(long)]
        out: PathBuf,
        /// Use this config instead of the one stored in the input bed.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the current state to this bed file every --checkpoint-every steps.
        #[arg(long)]
        checkpoint: Option<PathBuf>,
        /// Steps between checkpoints.
        #[arg(long, default_value_t = 100_000)]
        checkpoint_every: u64,
        /// Stop after this many steps even if the bed is not at rest (output marked not at rest).
        #[arg(long)]
        max_steps: Option<u64>,
    },
    /// Run the injection sweep of config section [sweep] (or one shard of it) on a prepared bed.
    ///
    /// Finished injections go to the journal <out>.journal as they finish; rerunning the same
    /// command after a kill continues where it stopped. The output is bit-identical for any
    /// --threads, any shard split (after `splash merge`) and any number of resumes.
    /// While it runs it holds the lock <out>.lock: a second inject (or merge) on the same --out
    /// is refused at once, naming the process that holds it.
    Inject {
        /// The prepared bed (from `splash relax`). Repeat it to use several beds (e.g. relaxed
        /// from different generation seeds): injection k of every cell then runs on bed
        /// k mod the number of beds, so the statistics include bed-to-bed variation.
        #[arg(long, required = true)]
        bed: Vec<PathBuf>,
        /// Use this config instead of the one stored in the bed.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output ejecta file, e.g. ejecta.h5.
        #[arg(long)]
        out: PathBuf,
        /// Run only shard I of N: the injections whose canonical index % N == I.
        #[arg(long, value_parser = stages::inject::parse_shard)]
        shard: Option<(u64, u64)>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Keep the journal after the output is written.
        #[arg(long)]
        keep_journal: bool,
        /// Inject even if the bed was made with other [material], [contact], [box] or
        /// [integration] values than --config.
        #[arg(long)]
        allow_bed_mismatch: bool,
    },
    /// Join the shard files of one sweep into the file an unsharded `inject` writes.
    Merge {
        /// Output ejecta file.
        #[arg(long)]
        out: PathBuf,
        /// The shard files (all N of them).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
    /// Superpose the impact-angle cells of each speed with the weights of [weighting].
    Weight {
        /// The ejecta file (from `splash inject` or `splash merge`). Repeat it to pool sweeps of
        /// the same bed and mode run with different master seeds.
        #[arg(long, required = true)]
        ejecta: Vec<PathBuf>,
        /// Use this config instead of the one stored in the ejecta file.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output weighted file, e.g. weighted.h5.
        #[arg(long)]
        out: PathBuf,
    },
    /// The splash function for saltation models: per cell (impact speed, angle) the rebound's
    /// probability, restitution and angle, the bed ejecta's number, mass, energy, speed and
    /// angle, each with a bootstrap error over injections; the fitted laws (restitution
    /// against angle, rebound probability, ejecta and ejection speed against impact speed)
    /// with 95 % intervals; the ejection distributions per speed. Writes OUT (HDF5) and,
    /// beside it, OUT with .csv (the cells) and .json (everything but the histograms).
    SplashFunction {
        /// The ejecta file (from `splash inject` or `splash merge`), in either counting mode.
        /// Repeat it to pool sweeps of the same bed and mode run with different master seeds.
        #[arg(long, required = true)]
        ejecta: Vec<PathBuf>,
        /// Take [weighting] (the impact-angle weights) and [fit] (bootstrap resamples and
        /// seed) from this config instead of the one stored in the ejecta file.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output file, e.g. splash_function.h5.
        #[arg(long)]
        out: PathBuf,
        /// Also draw the splash function's figures (PNG + SVG, sf_*) into this folder.
        #[arg(long)]
        figures: Option<PathBuf>,
        /// Reference values whose measured laws the figures draw (default: the copy of
        /// data/reference.toml built into splash); their hash is recorded in the output.
        #[arg(long)]
        reference: Option<PathBuf>,
    },
    /// Fit the weighted distributions (exponential, log-normal, others ranked by AIC) with
    /// bootstrap intervals over whole injections; write fits.h5 and Table 1.
    Fit {
        /// The weighted file (from `splash weight`).
        #[arg(long)]
        weighted: PathBuf,
        /// Output fits file, e.g. fits.h5.
        #[arg(long)]
        out: PathBuf,
        /// Also write Table 1 as CSV here, and as Markdown beside it (same name, .md).
        #[arg(long)]
        table: Option<PathBuf>,
        /// Take the [fit] section from this config instead of the weighted file's (the
        /// weighting stays the weighted file's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Reference values to set beside the results (default: the copy of
        /// data/reference.toml built into splash); their hash is recorded in the output.
        #[arg(long)]
        reference: Option<PathBuf>,
    },
    /// Draw the study's figures (PNG and SVG).
    Plot {
        /// The fits file (from `splash fit`).
        #[arg(long)]
        fits: PathBuf,
        /// The weighted file (from `splash weight`).
        #[arg(long)]
        weighted: PathBuf,
        /// The ejecta file (from `splash inject`).
        #[arg(long)]
        ejecta: PathBuf,
        /// Folder for the figures.
        #[arg(long)]
        out_dir: PathBuf,
        /// Also draw Fig 1 from this trajectory file (from `splash trajectory`).
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// Reference values to set beside the results (default: the copy of
        /// data/reference.toml built into splash); their hash is recorded in the output.
        #[arg(long)]
        reference: Option<PathBuf>,
    },
    /// Run one injection and record snapshots of it (for Fig 1 of `splash plot`).
    Trajectory {
        /// The prepared bed.
        #[arg(long)]
        bed: PathBuf,
        /// Impact speed (m/s).
        #[arg(long)]
        speed: f64,
        /// Impact angle below the horizontal (deg).
        #[arg(long)]
        angle: f64,
        /// Launch position x0 (m); default: that of the sweep's injection k = 0 of this cell.
        #[arg(long)]
        x0: Option<f64>,
        /// Number of snapshots.
        #[arg(long, default_value_t = 6)]
        frames: usize,
        /// Time window from launch (s); default: 1.25 x the time of the last ejectum. Given, the
        /// injection is run only this long (fast even in study mode).
        #[arg(long)]
        duration: Option<f64>,
        /// Sweep rules (mode, stopping rule, seed) from this config instead of the bed's.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Counting mode, overriding the config (study | single-impact).
        #[arg(long, value_parser = parse_mode)]
        mode: Option<splash::config::SweepMode>,
        /// Output trajectory file, e.g. traj.h5.
        #[arg(long)]
        out: PathBuf,
    },
    /// Every stage in order (generate -> relax, or the config's prepared bed -> inject -> weight
    /// -> fit -> plot), skipping each stage whose output is up to date.
    ///
    /// A stage is up to date when its output exists and records the same config sections, the
    /// same input content hashes and the current format version; otherwise it is redone, and so
    /// is everything downstream. An interrupted run resumes where it stopped (inject's journal).
    /// With no arguments: data/paper.toml and its prepared bed data/beds/paper_seed1.h5.
    Run {
        /// Config file (TOML). Its [run] bed names a prepared bed to use instead of generating one.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Folder of all outputs (default: results/<the config file's name without .toml>,
        /// e.g. results/paper for data/paper.toml).
        #[arg(long)]
        out_dir: Option<PathBuf>,
        /// Stop after this stage.
        #[arg(long, value_enum, default_value = "plot")]
        until: stages::run::Stage,
        /// Worker threads of inject (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Reference values to set beside the results (default: the copy of
        /// data/reference.toml built into splash); their hash is recorded in the output.
        #[arg(long)]
        reference: Option<PathBuf>,
    },
    /// Set fits files side by side (Markdown): per impact speed, B, exp(mu), sigma, bed ejecta
    /// per impact, backward fraction and mean ejection speeds, each with its bootstrap 95%
    /// interval
    Tabulate {
        /// One row source: LABEL=FITS.h5, or LABEL=FITS.h5#FIT to take B from another angle
        /// fit (angle_exp_ml, angle_exp_loglin; default angle_exp_ls); the path follows the
        /// last `=`. Repeat it.
        #[arg(long = "row", required = true)]
        rows: Vec<String>,
        /// Write the table here instead of printing it.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The bed-to-bed variation: each bed's surface figures, its fitted figures per speed,
    /// the spread between beds against the spread within one, and which surface figure
    /// correlates with B and the backward fraction (Markdown)
    BedVariation {
        /// A bed file. Repeat it, one per --fits, in the same order.
        #[arg(long = "bed", required = true)]
        beds: Vec<PathBuf>,
        /// The fits file of that bed's injections alone (`[weighting] bed`).
        #[arg(long = "fits", required = true)]
        fits: Vec<PathBuf>,
        /// The fits file of all beds pooled.
        #[arg(long)]
        pooled: Option<PathBuf>,
        /// The fits file of the one-bed study, for comparison.
        #[arg(long)]
        single: Option<PathBuf>,
        /// Write the report here instead of printing it.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Summarise any splash file: kind, provenance, and its key figures.
    Inspect {
        /// The file to summarise.
        file: PathBuf,
    },
    /// Recompute a file's content checksum and compare it with the stored one.
    Verify {
        /// The file to check.
        file: PathBuf,
    },
    /// Measure the engine's speed on a bed: one thread, every grain integrated every step.
    Bench {
        /// The bed to run (a relaxed bed, e.g. the shipped one in data/beds/).
        #[arg(long)]
        bed: PathBuf,
        /// Steps per run.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Number of runs (the median is reported).
        #[arg(long, default_value_t = 3)]
        repeats: u32,
        /// Instead: run a sample of the sweep (every cell, --per-cell injections each) and
        /// project the full study's wall time.
        #[arg(long)]
        sweep: bool,
        /// With --sweep: injections per cell in the sample.
        #[arg(long, default_value_t = 2)]
        per_cell: u64,
        /// With --sweep: the sweep and counting mode come from this config (default: the bed's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// With --sweep: counting mode, overriding the config (study | single-impact).
        #[arg(long)]
        mode: Option<String>,
        /// With --sweep: worker threads.
        #[arg(long)]
        threads: Option<usize>,
        /// With --sweep: the exact computation (every grain integrated every step), whatever
        /// the config's active_set and free_flight say.
        #[arg(long)]
        exact: bool,
        /// With --sweep: also write the sample's injections to this ejecta file (the file
        /// `splash inject` writes for the config with injections_per_cell = --per-cell), so a
        /// benchmark's hours of computing serve as data too.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Compare two sweeps of the same plan statistically (e.g. dt against dt/2, or the
    /// free-flight skip against the exact computation): bed ejecta per impact, rebound
    /// restitution and mean ejection speed per impact speed, and with --fits the fitted B,
    /// exp(mu), sigma; each with the 90% interval of the relative difference and an
    /// equivalence verdict (the interval inside +-margin).
    Compare {
        /// The reference ejecta file (the exact computation). Repeat it (and --candidate, in the
        /// same order) to pool sweeps run with different master seeds.
        #[arg(long, required = true)]
        reference: Vec<PathBuf>,
        /// The candidate ejecta file.
        #[arg(long, required = true)]
        candidate: Vec<PathBuf>,
        /// Fits files of the reference and of the candidate (from `splash fit`): fitted
        /// parameters compared with their independent bootstrap errors.
        #[arg(long, num_args = 2, value_names = ["REFERENCE_FITS", "CANDIDATE_FITS"])]
        fits: Option<Vec<PathBuf>>,
        /// Weighted files of the reference and of the candidate (from `splash weight`): the
        /// fitted B, exp(mu), sigma refitted on the same bootstrap resamples of both, so the
        /// error is that of the paired difference (far smaller than with --fits).
        #[arg(long, num_args = 2, value_names = ["REFERENCE_WEIGHTED", "CANDIDATE_WEIGHTED"])]
        weighted: Option<Vec<PathBuf>>,
        /// Equivalence margin, a fraction of the reference value.
        #[arg(long, default_value_t = 0.05)]
        margin: f64,
        /// Compare only the injections (seed, speed, angle, k) both sides hold, e.g. a sweep
        /// of 25 injections per cell against the first 25 of each cell of a larger one.
        /// Without it, the two must hold the same injections.
        #[arg(long)]
        common: bool,
    },
    /// Validate the stopping rule: run a sample of the sweep past each injection's stop and
    /// count the grains that came up to z0 after it, for the config's rule and for looser and
    /// tighter variants (energy fractions 1e-1 .. 3e-4, with and without "nothing airborne").
    CheckStop {
        /// The prepared bed.
        #[arg(long)]
        bed: PathBuf,
        /// Sweep and rule from this config (default: the bed's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Counting mode, overriding the config (study | single-impact).
        #[arg(long)]
        mode: Option<String>,
        /// Injections per cell of the planned sample.
        #[arg(long, default_value_t = 1)]
        per_cell: u64,
        /// Keep only this many injections, spread evenly over the planned ones.
        #[arg(long)]
        sample: Option<usize>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Run each injection to at least this multiple of its stop time...
        #[arg(long, default_value_t = 2.0)]
        factor: f64,
        /// ...and at least this long past it (s).
        #[arg(long, default_value_t = 0.05)]
        extra: f64,
        /// CSV table, one row per injection (rows are also appended to OUT.partial.csv as
        /// injections finish).
        #[arg(long)]
        out: PathBuf,
    },
}

fn parse_mode(s: &str) -> Result<splash::config::SweepMode, String> {
    splash::config::SweepMode::parse(s)
        .ok_or_else(|| format!("{s:?}: use `study` or `single-impact`"))
}

/// Output piped into a reader that stops early (`splash inspect f.h5 | head`) ends the
/// process quietly, as it does a Unix tool, instead of a panic in `println!`.
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first in `main`, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    restore_sigpipe();
    let cli = Cli::parse();
    if !(cli.progress_every > 0.0 && cli.progress_every.is_finite()) {
        eprintln!(
            "splash: error: --progress-every {}: give a positive number of seconds",
            cli.progress_every
        );
        return ExitCode::from(2);
    }
    stages::set_progress_every(std::time::Duration::from_secs_f64(cli.progress_every));
    let result = match cli.cmd {
        Cmd::Generate { config, out, seed } => stages::load_config(config.as_deref())
            .and_then(|cfg| stages::generate::run(&cfg, seed, &out)),
        Cmd::Relax {
            bed,
            out,
            config,
            checkpoint,
            checkpoint_every,
            max_steps,
        } => stages::relax::run(
            &bed,
            &out,
            &stages::relax::RelaxOptions {
                config: config.as_deref(),
                checkpoint: checkpoint.as_deref(),
                checkpoint_every,
                max_steps,
            },
        ),
        Cmd::Inject {
            bed,
            config,
            out,
            shard,
            threads,
            keep_journal,
            allow_bed_mismatch,
        } => stages::inject::run(
            &bed,
            &out,
            &stages::inject::InjectOptions {
                config: config.as_deref(),
                shard,
                threads,
                keep_journal,
                allow_bed_mismatch,
            },
        ),
        Cmd::Merge { out, shards } => stages::inject::merge(&out, &shards),
        Cmd::Weight {
            ejecta,
            config,
            out,
        } => stages::weight::run(&ejecta, config.as_deref(), &out),
        Cmd::SplashFunction {
            ejecta,
            config,
            out,
            figures,
            reference,
        } => splash::reference::Reference::load(reference.as_deref()).and_then(|r| {
            stages::splash_function::run(&ejecta, config.as_deref(), &out, figures.as_deref(), &r)
        }),
        Cmd::Fit {
            weighted,
            out,
            table,
            config,
            reference,
        } => splash::reference::Reference::load(reference.as_deref()).and_then(|r| {
            stages::fit::run(
                &weighted,
                &out,
                &stages::fit::FitOptions {
                    table: table.as_deref(),
                    config: config.as_deref(),
                    reference: &r,
                },
            )
        }),
        Cmd::Plot {
            fits,
            weighted,
            ejecta,
            out_dir,
            trajectory,
            reference,
        } => splash::reference::Reference::load(reference.as_deref()).and_then(|r| {
            stages::plot::run(
                &fits,
                &weighted,
                &ejecta,
                &out_dir,
                trajectory.as_deref(),
                &r,
            )
        }),
        Cmd::Trajectory {
            bed,
            speed,
            angle,
            x0,
            frames,
            duration,
            config,
            mode,
            out,
        } => stages::trajectory::run(
            &bed,
            config.as_deref(),
            &out,
            &stages::trajectory::TrajectoryOptions {
                speed,
                angle,
                x0,
                frames,
                duration,
                mode,
            },
        ),
        Cmd::Run {
            config,
            out_dir,
            until,
            threads,
            reference,
        } => stages::run::run(&stages::run::RunOptions {
            config: config.as_deref(),
            out_dir: out_dir.as_deref(),
            until,
            threads,
            reference: reference.as_deref(),
        }),
        Cmd::Tabulate { rows, out } => (|| {
            let specs = rows
                .iter()
                .map(|r| stages::tabulate::RowSpec::parse(r))
                .collect::<anyhow::Result<Vec<_>>>()?;
            stages::tabulate::emit(&stages::tabulate::tabulate(&specs)?, out.as_deref())
        })(),
        Cmd::BedVariation {
            beds,
            fits,
            pooled,
            single,
            out,
        } => stages::tabulate::bed_variation(&beds, &fits, pooled.as_deref(), single.as_deref())
            .and_then(|t| stages::tabulate::emit(&t, out.as_deref())),
        Cmd::Inspect { file } => stages::inspect::run(&file),
        Cmd::Verify { file } => stages::verify(&file),
        Cmd::Compare {
            reference,
            candidate,
            fits,
            weighted,
            margin,
            common,
        } => stages::compare::run(&stages::compare::CompareOptions {
            reference: &reference,
            candidate: &candidate,
            fits: fits.as_deref().map(|f| (f[0].as_path(), f[1].as_path())),
            weighted: weighted
                .as_deref()
                .map(|f| (f[0].as_path(), f[1].as_path())),
            margin,
            common,
        }),
        Cmd::CheckStop {
            bed,
            config,
            mode,
            per_cell,
            sample,
            threads,
            factor,
            extra,
            out,
        } => stages::check_stop::run(&stages::check_stop::CheckStop {
            bed: &bed,
            config: config.as_deref(),
            mode: mode.as_deref(),
            per_cell,
            sample,
            threads,
            factor,
            extra,
            out: &out,
        }),
        Cmd::Bench {
            bed,
            steps,
            repeats,
            sweep,
            per_cell,
            config,
            mode,
            threads,
            exact,
            out,
        } => {
            if (out.is_some() || exact) && !sweep {
                Err(anyhow::anyhow!(
                    "bench: --out and --exact need --sweep (the engine benchmark writes no file \
                     and always runs the exact computation)"
                ))
            } else if sweep {
                stages::bench::sweep(
                    &bed,
                    &stages::bench::SweepBench {
                        per_cell,
                        config: config.as_deref(),
                        mode: mode.as_deref(),
                        threads,
                        exact,
                        out: out.as_deref(),
                    },
                )
            } else {
                stages::bench::run(&bed, steps, repeats)
            }
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg.push_str(": ");
                    msg.push_str(&c);
                }
            }
            eprintln!("splash: error: {msg}");
            ExitCode::FAILURE
        }
    }
}
