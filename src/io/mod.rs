//! Files on disk: the HDF5 layer and the stage files built on it.
//!
//! This module owns everything that touches a result file:
//! - [`h5`]: the only code that names the HDF5 crate — an atomic writer ([`H5Writer`]),
//!   a reader that never panics on damaged input ([`H5File`]), the standard root attributes
//!   every file carries, and the content hash `splash verify` checks ([`verify`]).
//! - [`table`]: groups of equal-length 1-D columns with units, for per-row stage outputs.
//! - [`bed_file`]: the prepared bed (`kind = "bed"`): [`write_bed`] / [`read_bed`].
//! - [`ejecta_file`]: an injection sweep's results (`kind = "ejecta"`): [`write_ejecta`] /
//!   [`read_ejecta`].
//! - [`analysis_file`]: the weighted distributions (`kind = "weighted"`) and the fits
//!   (`kind = "fits"`).
//! - [`trajectory_file`]: snapshots of one injection (`kind = "trajectory"`), for Fig 1.
//! - [`splash_function_file`]: the splash function (`kind = "splash-function"`) and its CSV
//!   and JSON companions.
//! - [`journal`]: the resume log of `splash inject` (not HDF5: length, CRC, postcard frames).
//! - [`lock`]: one writer per output: the lock `<out>.lock` a stage holds while computing `out`.
//!
//! Every error is an [`IoError`] whose message names the file, says what was wrong and what to
//! do about it.

pub mod analysis_file;
pub mod bed_file;
pub mod ejecta_file;
pub mod h5;
pub mod journal;
pub mod lock;
pub mod splash_function_file;
pub mod table;
pub mod trajectory_file;

pub use bed_file::{
    read_bed, spins, write_bed, BedFile, BedInfo, BED_FORMAT_VERSION, BED_FORMAT_VERSION_SPIN,
};
pub use ejecta_file::{read_ejecta, write_ejecta, EjectaFile, EJECTA_FORMAT_VERSION};
pub use h5::{verify, Attr, Column, FileKind, H5File, H5Writer, Provenance};
pub use table::{Table, TableColumn};

/// The hint given when the reader of a file does not know which command made it.
pub const DEFAULT_HINT: &str = "regenerate it from its inputs";

/// An error reading or writing a result file. Every message names the file (`path`), what was
/// wrong, and, for files that cannot be used, what to do (`hint`).
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused an operation (open, read, write, rename, ...).
    #[error("{path}: cannot {action}: {source}")]
    Os {
        path: String,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: empty file (0 bytes); {hint}")]
    Empty { path: String, hint: String },
    #[error("{path}: not an HDF5 file (bad signature); {hint}")]
    NotHdf5 { path: String, hint: String },
    #[error("{path}: truncated or damaged: {detail}; {hint}")]
    Damaged {
        path: String,
        detail: String,
        hint: String,
    },
    /// A dataset, group or attribute the file must have is not there.
    #[error("{path}: {what} missing; {hint}")]
    Missing {
        path: String,
        what: String,
        hint: String,
    },
    #[error("{path}: {what} has type {found}, expected {expected}; {hint}")]
    WrongType {
        path: String,
        what: String,
        found: String,
        expected: String,
        hint: String,
    },
    /// A valid splash file of another kind (e.g. an ejecta file given where a bed is needed).
    #[error("{path}: is this a {expected} file? its kind is '{found}'")]
    WrongKind {
        path: String,
        expected: String,
        found: String,
    },
    #[error(
        "{path}: format_version {found} is not supported (splash {splash} reads version \
         {expected}); {hint}"
    )]
    FormatVersion {
        path: String,
        found: u64,
        expected: u64,
        splash: &'static str,
        hint: String,
    },
    /// The file is readable HDF5 but its contents break a rule (lengths, index ranges, ...).
    #[error("{path}: {detail}; {hint}")]
    Invalid {
        path: String,
        detail: String,
        hint: String,
    },
    /// Another process holds the lock of the output (`path` is the lock file): it is computing
    /// the same output.
    #[error("{path}: {out} is being written by {holder}; {hint}")]
    Locked {
        path: String,
        out: String,
        holder: String,
        hint: String,
    },
    /// The data handed to a writer was refused before anything was written.
    #[error("cannot write {path}: {detail}")]
    Write { path: String, detail: String },
}

/// An operating-system error on `path` while trying to `action` it.
pub(crate) fn os(path: &std::path::Path, action: &'static str, e: std::io::Error) -> IoError {
    IoError::Os {
        path: path.display().to_string(),
        action,
        source: e,
    }
}

impl IoError {
    /// Replace the "what to do" part of the message (e.g. with "regenerate it with
    /// `splash relax`"), for the stage that knows which command makes the file.
    pub fn with_hint(mut self, new_hint: &str) -> Self {
        match &mut self {
            IoError::Empty { hint, .. }
            | IoError::NotHdf5 { hint, .. }
            | IoError::Damaged { hint, .. }
            | IoError::Missing { hint, .. }
            | IoError::WrongType { hint, .. }
            | IoError::FormatVersion { hint, .. }
            | IoError::Invalid { hint, .. } => *hint = new_hint.to_string(),
            IoError::Os { .. }
            | IoError::WrongKind { .. }
            | IoError::Locked { .. }
            | IoError::Write { .. } => {}
        }
        self
    }

    /// The file the error is about, as displayed.
    pub fn path(&self) -> &str {
        match self {
            IoError::Os { path, .. }
            | IoError::Empty { path, .. }
            | IoError::NotHdf5 { path, .. }
            | IoError::Damaged { path, .. }
            | IoError::Missing { path, .. }
            | IoError::WrongType { path, .. }
            | IoError::WrongKind { path, .. }
            | IoError::FormatVersion { path, .. }
            | IoError::Invalid { path, .. }
            | IoError::Locked { path, .. }
            | IoError::Write { path, .. } => path,
        }
    }
}
