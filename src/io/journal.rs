//! The resume journal of `splash inject` (`<out>.journal`): a header naming what the sweep
//! is (magic bytes, schema version, a key hashing the config and the bed's content hash), then
//! one frame per finished injection: u32 payload length, u32 CRC-32 of the payload (both
//! little-endian), and the postcard encoding of an [`InjectionRecord`]. Frames are appended and
//! flushed as injections finish, so a killed run loses at most the frame being written; on
//! reopening, a torn or corrupt tail is cut off and reported.

use super::{os, IoError};
use crate::inject::InjectionRecord;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// First bytes of every journal.
pub const JOURNAL_MAGIC: &[u8; 8] = b"SPLJRNL\0";
/// Version of the frame payload; bump when [`InjectionRecord`] changes. Schema 2 added the spins
/// of the rotation option ([`crate::inject::Ejectum::w`], `lift_w`); a schema 1 journal is read
/// (every spin zero: it was written without rotation) and rewritten as schema 2 when opened.
pub const JOURNAL_SCHEMA: u32 = 2;

/// The records of schema 1, the same as today's without the spins: decoded, then converted.
mod schema1 {
    use crate::inject::{Ejectum, InjectionRecord, InjectionResult, StopReason};
    use serde::Deserialize;

    #[derive(Deserialize)]
    #[cfg_attr(test, derive(serde::Serialize))]
    pub(super) struct Ejectum1 {
        pub(super) grain: u32,
        pub(super) d: f64,
        pub(super) m: f64,
        pub(super) is_rebound: bool,
        pub(super) vx: f64,
        pub(super) vz: f64,
        pub(super) speed: f64,
        pub(super) angle: f64,
        pub(super) t: f64,
        pub(super) x: f64,
        pub(super) after_rebound: bool,
        pub(super) height_index: u32,
        pub(super) lift_t: f64,
        pub(super) lift_vx: f64,
        pub(super) lift_vz: f64,
        pub(super) t_contact: f64,
    }

    #[derive(Deserialize)]
    #[cfg_attr(test, derive(serde::Serialize))]
    pub(super) struct Result1 {
        pub(super) speed: f64,
        pub(super) angle: f64,
        pub(super) x0: f64,
        pub(super) ejecta: Vec<Ejectum1>,
        pub(super) other_heights: Vec<Ejectum1>,
        pub(super) first_contact: f64,
        pub(super) duration: f64,
        pub(super) steps: u64,
        pub(super) stop: StopReason,
    }

    #[derive(Deserialize)]
    #[cfg_attr(test, derive(serde::Serialize))]
    pub(super) struct Record1 {
        pub(super) index: u64,
        pub(super) cell: u64,
        pub(super) k: u64,
        pub(super) seed: u64,
        pub(super) result: Result1,
    }

    fn ejectum(e: Ejectum1) -> Ejectum {
        Ejectum {
            grain: e.grain,
            d: e.d,
            m: e.m,
            is_rebound: e.is_rebound,
            vx: e.vx,
            vz: e.vz,
            speed: e.speed,
            angle: e.angle,
            t: e.t,
            x: e.x,
            after_rebound: e.after_rebound,
            height_index: e.height_index,
            lift_t: e.lift_t,
            lift_vx: e.lift_vx,
            lift_vz: e.lift_vz,
            t_contact: e.t_contact,
            w: 0.0,
            lift_w: 0.0,
        }
    }

    impl From<Record1> for InjectionRecord {
        fn from(r: Record1) -> InjectionRecord {
            let q = r.result;
            InjectionRecord {
                index: r.index,
                cell: r.cell,
                k: r.k,
                seed: r.seed,
                result: InjectionResult {
                    speed: q.speed,
                    angle: q.angle,
                    x0: q.x0,
                    ejecta: q.ejecta.into_iter().map(ejectum).collect(),
                    other_heights: q.other_heights.into_iter().map(ejectum).collect(),
                    first_contact: q.first_contact,
                    duration: q.duration,
                    steps: q.steps,
                    stop: q.stop,
                },
            }
        }
    }
}

/// What was read back from a journal.
#[derive(Debug, Default)]
pub struct Recovered {
    /// Records of complete, intact frames, in file order.
    pub records: Vec<InjectionRecord>,
    /// Bytes cut from the end (a torn or corrupt frame and anything after it).
    pub dropped_bytes: u64,
    /// What was wrong with the dropped tail, when something was.
    pub problem: Option<String>,
}

/// An open journal, appending.
pub struct Journal {
    file: File,
    path: PathBuf,
}

fn header(key: &str) -> Vec<u8> {
    let mut h = JOURNAL_MAGIC.to_vec();
    h.extend_from_slice(&JOURNAL_SCHEMA.to_le_bytes());
    h.extend_from_slice(&(key.len() as u32).to_le_bytes());
    h.extend_from_slice(key.as_bytes());
    h
}

/// Parse the bytes of a journal: (key, recovered records, length of the good prefix, schema).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<(String, Recovered, usize, u32), IoError> {
    let shown = path.display().to_string();
    let bad = |detail: String| IoError::Invalid {
        path: shown.clone(),
        detail,
        hint: "remove it to start the sweep afresh".into(),
    };
    if bytes.len() < 16 || &bytes[..8] != JOURNAL_MAGIC {
        return Err(bad("not a splash inject journal (bad magic bytes)".into()));
    }
    let schema = u32::from_le_bytes(bytes[8..12].try_into().expect("4"));
    if schema != JOURNAL_SCHEMA && schema != 1 {
        return Err(bad(format!(
            "journal schema {schema}, this splash reads schemas 1 and {JOURNAL_SCHEMA}"
        )));
    }
    let klen = u32::from_le_bytes(bytes[12..16].try_into().expect("4")) as usize;
    if bytes.len() < 16 + klen {
        return Err(bad("truncated journal header".into()));
    }
    let key = String::from_utf8(bytes[16..16 + klen].to_vec())
        .map_err(|_| bad("journal key is not UTF-8".into()))?;
    let mut rec = Recovered::default();
    let mut pos = 16 + klen;
    while pos < bytes.len() {
        let rest = &bytes[pos..];
        if rest.len() < 8 {
            rec.problem = Some(format!("torn frame header at byte {pos}"));
            break;
        }
        let len = u32::from_le_bytes(rest[..4].try_into().expect("4")) as usize;
        let crc = u32::from_le_bytes(rest[4..8].try_into().expect("4"));
        if rest.len() - 8 < len {
            rec.problem = Some(format!(
                "torn frame at byte {pos} ({} of {len} payload bytes)",
                rest.len() - 8
            ));
            break;
        }
        let payload = &rest[8..8 + len];
        if crc32fast::hash(payload) != crc {
            rec.problem = Some(format!("corrupt frame at byte {pos} (CRC mismatch)"));
            break;
        }
        let decoded = if schema == 1 {
            postcard::from_bytes::<schema1::Record1>(payload).map(InjectionRecord::from)
        } else {
            postcard::from_bytes::<InjectionRecord>(payload)
        };
        match decoded {
            Ok(r) => rec.records.push(r),
            Err(e) => {
                rec.problem = Some(format!("undecodable frame at byte {pos}: {e}"));
                break;
            }
        }
        pos += 8 + len;
    }
    rec.dropped_bytes = (bytes.len() - pos) as u64;
    Ok((key, rec, pos, schema))
}

/// One record as a frame: payload length, CRC-32, postcard payload.
fn frame(path: &Path, r: &InjectionRecord) -> Result<Vec<u8>, IoError> {
    let payload = postcard::to_stdvec(r).map_err(|e| IoError::Write {
        path: path.display().to_string(),
        detail: format!("encoding a journal frame: {e}"),
    })?;
    let mut frame = Vec::with_capacity(payload.len() + 8);
    frame.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    frame.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    frame.extend_from_slice(&payload);
    Ok(frame)
}

impl Journal {
    /// Open the journal at `path` for the sweep identified by `key`, creating it if absent.
    /// An existing journal of another key is refused; a torn or corrupt tail is cut off (and
    /// reported in the returned [`Recovered`]).
    pub fn open(path: &Path, key: &str) -> Result<(Journal, Recovered), IoError> {
        let fresh = header(key);
        let recovered = match std::fs::read(path) {
            // Killed while writing the header of this very sweep: start afresh.
            Ok(bytes) if bytes.len() < fresh.len() && fresh.starts_with(&bytes) => {
                std::fs::write(path, &fresh)
                    .and_then(|_| File::open(path)?.sync_all())
                    .map_err(|e| os(path, "write", e))?;
                Recovered::default()
            }
            Ok(bytes) => {
                let (found, rec, good, schema) = parse(path, &bytes)?;
                if found != key {
                    return Err(IoError::Invalid {
                        path: path.display().to_string(),
                        detail: format!(
                            "this journal belongs to another sweep (key {found}, this run's key \
                             {key}: the config or the bed differs)"
                        ),
                        hint: "remove it, or rerun with the config and bed it was made with".into(),
                    });
                }
                if schema != JOURNAL_SCHEMA {
                    // An older schema: the same records rewritten in this one, atomically, so
                    // that the frames appended from now on match the header.
                    let mut all = header(key);
                    for r in &rec.records {
                        all.extend_from_slice(&frame(path, r)?);
                    }
                    super::h5::write_atomic(path, &all)?;
                } else if rec.dropped_bytes > 0 {
                    let f = OpenOptions::new()
                        .write(true)
                        .open(path)
                        .map_err(|e| os(path, "open", e))?;
                    f.set_len(good as u64)
                        .map_err(|e| os(path, "truncate", e))?;
                    f.sync_all().map_err(|e| os(path, "sync", e))?;
                }
                rec
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let mut f = File::create(path).map_err(|e| os(path, "create", e))?;
                f.write_all(&fresh)
                    .and_then(|_| f.sync_all())
                    .map_err(|e| os(path, "write", e))?;
                Recovered::default()
            }
            Err(e) => return Err(os(path, "read", e)),
        };
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| os(path, "open", e))?;
        Ok((
            Journal {
                file,
                path: path.to_path_buf(),
            },
            recovered,
        ))
    }

    /// Append one record as a frame and flush it to disk.
    pub fn append(&mut self, r: &InjectionRecord) -> Result<(), IoError> {
        let frame = frame(&self.path, r)?;
        self.file
            .write_all(&frame)
            .and_then(|_| self.file.sync_data())
            .map_err(|e| os(&self.path, "append to", e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inject::{InjectionResult, StopReason};

    fn rec(index: u64) -> InjectionRecord {
        InjectionRecord {
            index,
            cell: 0,
            k: index,
            seed: 7,
            result: InjectionResult {
                speed: 3.0,
                angle: 30.0,
                x0: 0.01,
                ejecta: vec![],
                other_heights: vec![],
                first_contact: 0.0,
                duration: 0.1,
                steps: 10,
                stop: StopReason::Settled,
            },
        }
    }

    #[test]
    fn round_trip_torn_tail_and_torn_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.h5.journal");
        let (mut j, r) = Journal::open(&p, "key").unwrap();
        assert!(r.records.is_empty());
        j.append(&rec(0)).unwrap();
        j.append(&rec(1)).unwrap();
        drop(j);
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 1]).unwrap();
        let (_, r) = Journal::open(&p, "key").unwrap();
        assert_eq!(r.records, vec![rec(0)]);
        assert!(r.problem.unwrap().contains("torn frame"));
        let e = Journal::open(&p, "other").err().unwrap().to_string();
        assert!(
            e.contains("another sweep") && e.contains("o.h5.journal"),
            "{e}"
        );
        std::fs::write(&p, &header("key")[..5]).unwrap();
        let (_, r) = Journal::open(&p, "key").unwrap();
        assert!(r.records.is_empty() && r.problem.is_none());
        std::fs::write(&p, b"garbage garbage garbage").unwrap();
        assert!(Journal::open(&p, "key").is_err());
    }

    /// A journal of schema 1 (before the spins), its frame encoded from the schema's own record
    /// types: read with zero spins, rewritten as schema 2 on opening, appendable after.
    #[test]
    fn a_schema_1_journal_is_read_and_upgraded() {
        use schema1::{Ejectum1, Record1, Result1};
        let e1 = Ejectum1 {
            grain: 3,
            d: 2e-4,
            m: 1e-8,
            is_rebound: false,
            vx: 0.1,
            vz: 0.2,
            speed: 0.3,
            angle: 40.0,
            t: 0.01,
            x: 0.02,
            after_rebound: true,
            height_index: 0,
            lift_t: 0.009,
            lift_vx: 0.11,
            lift_vz: 0.21,
            t_contact: 0.008,
        };
        let r0 = rec(0);
        let q = &r0.result;
        let payload = postcard::to_stdvec(&Record1 {
            index: r0.index,
            cell: r0.cell,
            k: r0.k,
            seed: r0.seed,
            result: Result1 {
                speed: q.speed,
                angle: q.angle,
                x0: q.x0,
                ejecta: vec![e1],
                other_heights: vec![],
                first_contact: q.first_contact,
                duration: q.duration,
                steps: q.steps,
                stop: q.stop,
            },
        })
        .unwrap();
        let mut bytes = JOURNAL_MAGIC.to_vec();
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(&3u32.to_le_bytes());
        bytes.extend_from_slice(b"key");
        bytes.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.h5.journal");
        std::fs::write(&p, &bytes).unwrap();
        let (mut j, r) = Journal::open(&p, "key").unwrap();
        assert!(r.problem.is_none());
        let got = &r.records[0].result.ejecta[0];
        assert_eq!((got.grain, got.lift_vz, got.t_contact), (3, 0.21, 0.008));
        assert_eq!((got.w, got.lift_w), (0.0, 0.0));
        j.append(&rec(1)).unwrap();
        drop(j);
        let upgraded = std::fs::read(&p).unwrap();
        assert_eq!(&upgraded[8..12], &JOURNAL_SCHEMA.to_le_bytes());
        let (_, r2) = Journal::open(&p, "key").unwrap();
        assert_eq!(r2.records.len(), 2);
        assert_eq!(r2.records[0], r.records[0]);
        assert_eq!(r2.records[1], rec(1));
    }
}
