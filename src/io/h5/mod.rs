//! The HDF5 layer: the only module in the project that names the `hdf5-pure` crate. Its files:
//! `values` (attribute and dataset values), `tree` (a file's canonical content and its hash),
//! `provenance` (the standard root attributes), `writer` ([`H5Writer`], [`write_atomic`]),
//! `reader` ([`H5File`], [`verify`]).
//!
//! - [`H5Writer`] collects root attributes, groups, 1-D datasets (each with a mandatory `units`
//!   attribute) and writes them atomically: to a temporary file in the target's folder, fsync,
//!   then rename over the target, so a crash or a refused write never leaves a half file and
//!   never damages an existing one. Datasets are stored contiguous and uncompressed (no chunks,
//!   so no chunk dimension can exceed h5py's 65535 limit); string attributes are
//!   variable-length UTF-8 strings; a `bool` is stored as a `u8` 0/1.
//! - [`H5File`] reads a file into memory and answers attribute and dataset queries by path.
//!   Every call into `hdf5-pure` runs under `catch_unwind`, so corrupt input gives an
//!   [`IoError`] naming the file, never a panic.
//! - Every file carries the root attributes `kind`, `format_version`, `splash_version`,
//!   `created`, `config`, `inputs` and `content_sha256`. The content hash is SHA-256 over the
//!   datasets (path, dtype, shape, little-endian bytes, in sorted path order) and every attribute
//!   except the root's `created` and `content_sha256`, so the same data written twice hashes the
//!   same; [`verify`] recomputes it.

use super::{IoError, DEFAULT_HINT};
use hdf5_pure::{AttrValue, DType, DatasetBuilder, FileBuilder, FinishedGroup, GroupBuilder};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Root attributes every file gets; the writer sets them, callers may not.
pub(super) const RESERVED_ROOT: [&str; 7] = [
    "kind",
    "format_version",
    "splash_version",
    "created",
    "config",
    "inputs",
    "content_sha256",
];

/// Root attributes left out of the content hash: they differ between identical runs.
pub(super) const UNHASHED_ROOT: [&str; 2] = ["created", "content_sha256"];

/// Which stage wrote a file (root attribute `kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    Bed,
    Ejecta,
    Weighted,
    Fits,
    Trajectory,
    SplashFunction,
}

impl FileKind {
    pub fn as_str(self) -> &'static str {
        match self {
            FileKind::Bed => "bed",
            FileKind::Ejecta => "ejecta",
            FileKind::Weighted => "weighted",
            FileKind::Fits => "fits",
            FileKind::Trajectory => "trajectory",
            FileKind::SplashFunction => "splash-function",
        }
    }
}

impl std::fmt::Display for FileKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

mod provenance;
mod reader;
mod tree;
mod values;
mod writer;

pub use provenance::{format_inputs, iso8601_from_unix, parse_inputs, utc_now_iso8601, Provenance};
pub use reader::{verify, Element, H5File};
pub use tree::sha256_hex;
use tree::{normalize, parent_of, DatasetEntry, Tree};
pub use values::{Attr, Column};
pub use writer::{write_atomic, H5Writer};

#[cfg(test)]
mod tests {
    use super::tree::child_name;
    use super::*;

    #[test]
    fn iso8601_known_dates() {
        assert_eq!(iso8601_from_unix(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601_from_unix(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(iso8601_from_unix(1_700_000_000), "2023-11-14T22:13:20Z");
        assert_eq!(iso8601_from_unix(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn paths_normalise() {
        assert_eq!(normalize("grains/x").unwrap(), "/grains/x");
        assert_eq!(normalize("/grains//x/").unwrap(), "/grains/x");
        assert_eq!(normalize("/").unwrap(), "/");
        assert!(normalize("a/../b").is_none());
        assert_eq!(parent_of("/grains/x"), "/grains");
        assert_eq!(parent_of("/x"), "/");
        assert_eq!(child_name("/", "/a"), Some("a"));
        assert_eq!(child_name("/", "/a/b"), None);
        assert_eq!(child_name("/a", "/a/b"), Some("b"));
        assert_eq!(child_name("/a", "/ab/c"), None);
    }

    #[test]
    fn inputs_round_trip() {
        let v = vec![("bed".to_string(), "ab12".to_string())];
        assert_eq!(parse_inputs(&format_inputs(&v)).unwrap(), v);
        assert!(parse_inputs("no hash here").is_err());
    }

    fn sample() -> H5Writer {
        let mut w = H5Writer::new(FileKind::Ejecta, 3, "[a]\nb = 1\n", &[]);
        w.root_attr("note", "hello")
            .group_attr("run", "seed", 7u64)
            .group_attr("run", "ok", true)
            .group_attr("run/deep", "scale", -2.5)
            .dataset("run/x", "m", vec![0.1 + 0.2, -0.0, f64::MIN_POSITIVE / 4.0])
            .dataset("run/deep/i", "1", vec![1u32, 2, 3])
            .dataset("run/flag", "1", Column::from_bools(&[true, false]))
            .dataset("top", "1", vec![-5i64])
            .dataset("empty", "m/s", Vec::<f64>::new());
        w
    }

    #[test]
    fn writer_round_trip_and_hash() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.h5");
        let w = sample();
        let hash = w.write(&p).unwrap();
        let f = H5File::open(&p).unwrap();
        assert_eq!(f.attr_str("/", "note").unwrap(), "hello");
        assert_eq!(f.attr_u64("/run", "seed").unwrap(), 7);
        assert!(f.attr_bool("/run", "ok").unwrap());
        assert_eq!(f.attr_f64("run/deep", "scale").unwrap(), -2.5);
        let x = f.read::<f64>("/run/x").unwrap();
        assert_eq!(x[0].to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(x[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(x[2].to_bits(), (f64::MIN_POSITIVE / 4.0).to_bits());
        assert_eq!(f.read::<u32>("run/deep/i").unwrap(), vec![1, 2, 3]);
        assert_eq!(f.read_bool("run/flag").unwrap(), vec![true, false]);
        assert_eq!(f.read::<i64>("top").unwrap(), vec![-5]);
        assert!(f.read::<f64>("empty").unwrap().is_empty());
        assert_eq!(f.units("empty").unwrap(), "m/s");
        let prov = f.provenance().unwrap();
        assert_eq!(prov.kind, "ejecta");
        assert_eq!(prov.format_version, 3);
        assert_eq!(prov.config, "[a]\nb = 1\n");
        assert_eq!(prov.content_sha256, hash);
        assert_eq!(f.recompute_content_sha256().unwrap(), hash);
        let (stored, recomputed) = verify(&p).unwrap();
        assert_eq!(stored, recomputed);
    }

    #[test]
    fn missing_things_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.h5");
        sample().write(&p).unwrap();
        let f = H5File::open(&p).unwrap();
        let e = f.read::<f64>("/grains/x").unwrap_err().to_string();
        assert!(e.contains("t.h5: dataset /grains/x missing"), "{e}");
        let e = f.read::<f64>("/run/nope").unwrap_err().to_string();
        assert!(e.contains("dataset /run/nope missing"), "{e}");
        let e = f.attr_f64("/run", "nope").unwrap_err().to_string();
        assert!(e.contains("attribute nope of /run missing"), "{e}");
        let e = f.read::<u64>("/run/x").unwrap_err().to_string();
        assert!(e.contains("has type f64, expected u64"), "{e}");
        let e = f.expect_kind(FileKind::Bed, 1).unwrap_err().to_string();
        assert!(
            e.contains("is this a bed file? its kind is 'ejecta'"),
            "{e}"
        );
    }

    #[test]
    fn writer_refuses_mistakes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.h5");
        let mut w = H5Writer::new(FileKind::Bed, 1, "", &[]);
        w.dataset("a", "", vec![1.0]);
        let e = w.write(&p).unwrap_err().to_string();
        assert!(e.contains("no units"), "{e}");
        let mut w = H5Writer::new(FileKind::Bed, 1, "", &[]);
        w.dataset("a", "m", vec![1.0]).dataset("a", "m", vec![1.0]);
        assert!(w.write(&p).is_err());
        let mut w = H5Writer::new(FileKind::Bed, 1, "", &[]);
        w.root_attr("created", "now");
        assert!(w.write(&p).is_err());
        assert!(!p.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn hash_ignores_created_only() {
        let a = sample();
        let (bytes1, h1) = a.to_bytes("2000-01-01T00:00:00Z").unwrap();
        let (bytes2, h2) = a.to_bytes("2030-01-01T00:00:00Z").unwrap();
        assert_eq!(h1, h2);
        assert_ne!(bytes1, bytes2);
        let mut b = sample();
        b.root_attr("other", 1u64);
        assert_ne!(b.content_sha256(), h1);
    }
}
