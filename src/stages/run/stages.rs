//! The stages of `splash run` as one table, [`STAGES`]: per stage its output, how that output
//! records what it was made from, its inputs, its parameter struct (`crate::params`) and the
//! stage's entry point, called with the paths of the output folder. Adding a stage is a row
//! here (and its entry-point adapter below).

use super::{Ctx, Stage};
use crate::config::Config;
use crate::io::h5::FileKind;
use crate::io::splash_function_file::SPLASH_FUNCTION_FORMAT_VERSION;
use crate::io::EJECTA_FORMAT_VERSION;
use crate::params::{
    GenerateParams, InjectParams, RelaxParams, SplashFunctionParams, WeightParams,
};
use anyhow::Result;
use serde::Serialize;
use std::path::Path;

/// What a stage's output is made from.
#[derive(Clone, Copy, Debug)]
pub(super) enum Input {
    /// The output of an earlier stage.
    Output(Stage),
    /// The beds of the sweep: the prepared ones `[run]` names, or the relaxed bed.
    Beds,
    /// The reference values (`--reference`, else the built-in copy).
    Reference,
}

impl Input {
    /// How the input is named in the figures' stamp: an output by its file stem.
    pub(super) fn name(self) -> String {
        match self {
            Input::Output(stage) => {
                let out = Path::new(stage.def().output);
                out.file_stem().unwrap_or_default().to_string_lossy().into()
            }
            Input::Beds => "beds".into(),
            Input::Reference => "reference".into(),
        }
    }
}

/// How an output records what it was made from.
pub(super) enum Record {
    /// A splash file whose provenance holds its kind, format version (checked when given),
    /// config and inputs' hashes; `companions` are written beside it by the same stage, and
    /// `missing` says why the stage runs when one of them is not there.
    Provenance {
        kind: FileKind,
        version: Option<u64>,
        companions: &'static [&'static str],
        missing: &'static str,
    },
    /// A folder (the figures carry no provenance) with a stamp file listing its inputs'
    /// hashes; `missing` says why the stage runs when there is no stamp.
    Stamp {
        file: &'static str,
        missing: &'static str,
    },
}

/// An entry of the list of outputs printed at the end.
pub(super) enum Listed {
    /// A file (or folder) of the output folder, under a label.
    File(&'static str, &'static str),
    /// Every bed of the sweep, labelled "bed".
    Beds,
}

/// One stage of `splash run`.
pub(super) struct StageDef {
    pub(super) stage: Stage,
    /// The output's name inside the output folder.
    pub(super) output: &'static str,
    pub(super) record: Record,
    pub(super) inputs: &'static [Input],
    /// The stage's parameter struct (`crate::params`), serialised, of a config; `None` for a
    /// stage whose output records no config.
    pub(super) params: Option<fn(&Config) -> toml::Value>,
    /// The stage's entry point, writing the output (the path given).
    pub(super) run: fn(&Ctx, &Path) -> Result<()>,
    /// A stage that makes the bed: skipped when `[run]` names prepared beds.
    pub(super) makes_bed: bool,
    /// What the list of outputs shows of this stage.
    pub(super) listed: &'static [Listed],
    /// A text output printed after the stage (Table 1 ends the run's output).
    pub(super) shows: Option<&'static str>,
    /// What `run` says when `--until` stops it after this stage.
    pub(super) stop_note: Option<&'static str>,
}

/// Table 1 as written by fit (CSV; the Markdown beside it).
pub(super) const TABLE1: &str = "table1.csv";

/// The stages, in order.
pub(super) static STAGES: [StageDef; 7] = [
    StageDef {
        stage: Stage::Generate,
        output: "bed_raw.h5",
        record: bed_record(),
        inputs: &[],
        params: Some(|c| params_value(&GenerateParams::of(c))),
        run: |c, out| crate::stages::generate::write_generated(&c.cfg, out),
        makes_bed: true,
        listed: &[Listed::File("unrelaxed bed", "bed_raw.h5")],
        shows: None,
        stop_note: Some("stopped after generate"),
    },
    StageDef {
        stage: Stage::Relax,
        output: "bed.h5",
        record: bed_record(),
        inputs: &[Input::Output(Stage::Generate)],
        params: Some(|c| params_value(&RelaxParams::of(c))),
        run: run_relax,
        makes_bed: true,
        listed: &[Listed::Beds],
        shows: None,
        stop_note: Some("stopped after relax"),
    },
    StageDef {
        stage: Stage::Inject,
        output: "ejecta.h5",
        record: Record::Provenance {
            kind: FileKind::Ejecta,
            version: Some(EJECTA_FORMAT_VERSION),
            companions: &[],
            missing: "",
        },
        inputs: &[Input::Beds],
        params: Some(|c| params_value(&InjectParams::of(c))),
        run: run_inject,
        makes_bed: false,
        listed: &[Listed::File("ejecta", "ejecta.h5")],
        shows: None,
        stop_note: Some("stopped after inject (--until inject)"),
    },
    StageDef {
        stage: Stage::Weight,
        output: "weighted.h5",
        record: Record::Provenance {
            kind: FileKind::Weighted,
            version: None,
            companions: &[],
            missing: "",
        },
        inputs: &[Input::Output(Stage::Inject)],
        params: Some(|c| params_value(&WeightParams::of(c))),
        run: run_weight,
        makes_bed: false,
        listed: &[Listed::File("weighted", "weighted.h5")],
        shows: None,
        stop_note: None,
    },
    StageDef {
        stage: Stage::Fit,
        output: "fits.h5",
        record: Record::Provenance {
            kind: FileKind::Fits,
            version: None,
            companions: &[TABLE1],
            missing: "no table yet",
        },
        inputs: &[Input::Output(Stage::Weight), Input::Reference],
        params: Some(|c| params_value(&c.fit)),
        run: run_fit,
        makes_bed: false,
        listed: &[
            Listed::File("fits", "fits.h5"),
            Listed::File("table 1", TABLE1),
            Listed::File("table 1 (md)", "table1.md"),
        ],
        shows: None,
        stop_note: None,
    },
    StageDef {
        stage: Stage::SplashFunction,
        output: "splash_function.h5",
        record: Record::Provenance {
            kind: FileKind::SplashFunction,
            version: Some(SPLASH_FUNCTION_FORMAT_VERSION),
            companions: &["splash_function.csv", "splash_function.json"],
            missing: "no CSV or JSON yet",
        },
        inputs: &[Input::Output(Stage::Inject), Input::Reference],
        params: Some(|c| params_value(&SplashFunctionParams::of(c))),
        run: run_splash_function,
        makes_bed: false,
        listed: &[
            Listed::File("splash function", "splash_function.h5"),
            Listed::File("  its CSV", "splash_function.csv"),
            Listed::File("  its JSON", "splash_function.json"),
        ],
        shows: None,
        stop_note: None,
    },
    StageDef {
        stage: Stage::Plot,
        output: "figures",
        record: Record::Stamp {
            file: ".splash-run-stamp",
            missing: "no figures yet",
        },
        inputs: &[
            Input::Output(Stage::Fit),
            Input::Output(Stage::Weight),
            Input::Output(Stage::Inject),
            Input::Reference,
        ],
        params: None,
        run: run_plot,
        makes_bed: false,
        listed: &[Listed::File("figures", "figures")],
        shows: Some("table1.md"),
        stop_note: None,
    },
];

/// How a bed file records its making.
const fn bed_record() -> Record {
    Record::Provenance {
        kind: FileKind::Bed,
        // Format 1, or 2 for a bed whose grains spin: the bed reader checks which.
        version: None,
        companions: &[],
        missing: "",
    }
}

/// A parameter struct as the value its fields are compared through.
pub(super) fn params_value<P: Serialize>(p: &P) -> toml::Value {
    toml::Value::try_from(p).expect("parameters serialise")
}

fn run_relax(c: &Ctx, out: &Path) -> Result<()> {
    crate::stages::relax::run(&crate::stages::relax::RelaxArgs {
        bed: c.output(Stage::Generate),
        out: out.to_path_buf(),
        config: c.config(),
        checkpoint: None,
        checkpoint_every: u64::MAX,
        max_steps: None,
    })
}

fn run_inject(c: &Ctx, out: &Path) -> Result<()> {
    crate::stages::inject::run_restarting_another_sweep(&crate::stages::inject::InjectArgs {
        bed: c.beds(),
        config: c.config(),
        out: out.to_path_buf(),
        shard: None,
        threads: c.opt.threads,
        keep_journal: false,
        allow_bed_mismatch: false,
    })
}

fn run_weight(c: &Ctx, out: &Path) -> Result<()> {
    crate::stages::weight::run(&crate::stages::weight::WeightArgs {
        ejecta: vec![c.output(Stage::Inject)],
        config: c.config(),
        out: out.to_path_buf(),
    })
}

fn run_fit(c: &Ctx, out: &Path) -> Result<()> {
    let args = crate::stages::fit::FitArgs {
        weighted: c.output(Stage::Weight),
        out: out.to_path_buf(),
        table: Some(c.out_dir.join(TABLE1)),
        config: c.config(),
        reference: c.opt.reference.clone(),
    };
    crate::stages::fit::run_with(&args, &c.reference)
}

fn run_splash_function(c: &Ctx, out: &Path) -> Result<()> {
    let args = crate::stages::splash_function::SplashFunctionArgs {
        ejecta: vec![c.output(Stage::Inject)],
        config: c.config(),
        out: out.to_path_buf(),
        figures: Some(c.output(Stage::Plot)),
        reference: c.opt.reference.clone(),
    };
    crate::stages::splash_function::run_with(&args, &c.reference)
}

fn run_plot(c: &Ctx, out: &Path) -> Result<()> {
    let args = crate::stages::plot::PlotArgs {
        fits: c.output(Stage::Fit),
        weighted: c.output(Stage::Weight),
        ejecta: c.output(Stage::Inject),
        out_dir: out.to_path_buf(),
        trajectory: None,
        reference: c.opt.reference.clone(),
    };
    crate::stages::plot::run_with(&args, &c.reference)
}
