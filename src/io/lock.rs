//! One writer per output: the lock file `<out>.lock` a stage holds while it computes `<out>`, so
//! a second run on the same output is refused at once instead of computing alongside the first
//! and colliding with it at the end (two `splash inject` runs share one journal, and the one that
//! finishes second finds it gone).
//!
//! The lock is an OS advisory lock (`flock(2)`) on the open lock file, not the file's
//! existence. The kernel releases it when the holder's file is closed, however the process ends:
//! a lock file left behind by a run killed with SIGKILL (no cleanup runs) holds no lock and never
//! blocks a rerun, which simply takes it over. The alternative, creating the file with
//! `create_new` and writing the PID into it, has to guess whether a recorded PID is still the
//! holder (PIDs are reused; a PID from another host of a shared file system cannot be checked at
//! all) and has to take over a stale file atomically; `flock` has neither problem, and Linux's
//! NFS client maps it onto NFS locks, so it holds across the hosts of a mount too. `flock` is
//! called through `libc` (already a dependency of the tree) rather than
//! `std::fs::File::try_lock`, which would need Rust 1.89; the crate keeps Rust 1.85. That call is
//! the crate's only `unsafe` besides `dem/simd.rs` (the crate denies it everywhere else).
//!
//! The file's contents (PID, host, command) only serve the refusal message: the holder writes
//! them once it holds the lock. On release, the holder removes the file while still holding the
//! lock; a run that locked the file just before it was unlinked then finds that the path no
//! longer names the file it locked, and starts over. On a file system that refuses locks
//! altogether (some cluster file systems mounted without lock support) the run warns and
//! proceeds unlocked, as before this lock existed, rather than not at all.

use super::{os, IoError};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// How often a lock whose file was unlinked under us is tried again before giving up.
const ATTEMPTS: usize = 100;

/// The lock file of `out`: `<out>.lock` beside it.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".lock");
    PathBuf::from(s)
}

/// The lock on one output, held until dropped (which removes the lock file).
#[derive(Debug)]
pub struct OutputLock {
    /// The open, locked lock file (None: the file system does not lock; nothing is held).
    file: Option<File>,
    path: PathBuf,
}

/// This machine's name, when it can be read.
fn host() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
}

/// What the holder writes into the lock file.
fn holder_text() -> String {
    let exe = std::env::args_os()
        .next()
        .map(PathBuf::from)
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "splash".into());
    let sub = std::env::args().nth(1).unwrap_or_default();
    let mut t = format!("pid {}\n", std::process::id());
    if let Some(h) = host() {
        t.push_str(&format!("host {h}\n"));
    }
    if sub.is_empty() {
        t.push_str(&format!("command {exe}\n"));
    } else {
        t.push_str(&format!("command {exe} {sub}\n"));
    }
    t
}

/// The fields of a lock file's text: (pid, host, command).
fn parse_holder(text: &str) -> (Option<u32>, Option<&str>, Option<&str>) {
    let field = |name: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(name)?.strip_prefix(' '))
            .map(str::trim)
    };
    (
        field("pid").and_then(|p| p.parse().ok()),
        field("host"),
        field("command"),
    )
}

/// The holder of the lock, described from the lock file's text, and what to do about it.
fn describe_holder(text: &str) -> (String, String) {
    match parse_holder(text) {
        (Some(pid), host, command) => {
            let mut who = format!("`{}`, PID {pid}", command.unwrap_or("splash"));
            if let Some(h) = host {
                who.push_str(&format!(" on host {h}"));
            }
            let here = host.is_none() || host == self::host().as_deref();
            let stop = if here {
                format!("stop it (kill {pid})")
            } else {
                format!("stop it (PID {pid} on {})", host.unwrap_or("its host"))
            };
            (who, format!("wait for it to finish, or {stop}, then rerun"))
        }
        _ => (
            "another process (it has not recorded its PID yet)".into(),
            "wait for it to finish, or stop it, then rerun".into(),
        ),
    }
}

/// Take the exclusive lock of `file` without waiting: Ok(false) when another open file holds it.
#[cfg(unix)]
#[allow(unsafe_code)] // the crate's one `unsafe` outside the engine's SIMD (see the module doc)
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    loop {
        // SAFETY: flock(2) on the descriptor `file` owns, open for the whole call; no memory is
        // passed.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
            return Ok(true);
        }
        let e = std::io::Error::last_os_error();
        match e.kind() {
            std::io::ErrorKind::WouldBlock => return Ok(false),
            std::io::ErrorKind::Interrupted => continue,
            _ => return Err(e),
        }
    }
}

#[cfg(not(unix))]
fn try_lock(_file: &File) -> std::io::Result<bool> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "this build locks files on Unix only",
    ))
}

/// True when `path` still names the file `file` is open on.
#[cfg(unix)]
fn still_named(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Elsewhere the lock file is never removed (see [`Drop`]), so the name cannot move.
#[cfg(not(unix))]
fn still_named(_file: &File, _path: &Path) -> bool {
    true
}

/// The text of the lock file of a holder that may be writing it this very moment.
fn read_holder(path: &Path) -> String {
    let mut text = String::new();
    for _ in 0..50 {
        text = std::fs::read_to_string(path).unwrap_or_default();
        if parse_holder(&text).0.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    text
}

impl OutputLock {
    /// Take the lock of `out` (`<out>.lock`), or refuse with [`IoError::Locked`] naming the
    /// lock file and the process that holds it. Changes nothing when refused.
    pub fn acquire(out: &Path) -> Result<OutputLock, IoError> {
        let path = lock_path(out);
        for _ in 0..ATTEMPTS {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| os(&path, "create the lock file", e))?;
            match try_lock(&file) {
                Ok(true) => {}
                Ok(false) => {
                    let (holder, hint) = describe_holder(&read_holder(&path));
                    return Err(IoError::Locked {
                        path: path.display().to_string(),
                        out: out.display().to_string(),
                        holder,
                        hint,
                    });
                }
                Err(e) => {
                    eprintln!(
                        "splash: warning: {}: the file system refused a lock ({e}); running \
                         without the one-writer check",
                        path.display()
                    );
                    return Ok(OutputLock { file: None, path });
                }
            }
            if !still_named(&file, &path) {
                continue; // its holder removed it as we locked it: try the new one
            }
            let mut previous = String::new();
            let _ = file.read_to_string(&mut previous);
            if let (Some(pid), host, _) = parse_holder(&previous) {
                eprintln!(
                    "splash: {}: taking over the lock file of PID {pid}{}, which ended without \
                     removing it",
                    path.display(),
                    host.map(|h| format!(" on host {h}")).unwrap_or_default()
                );
            }
            file.set_len(0)
                .and_then(|_| file.seek(SeekFrom::Start(0)))
                .and_then(|_| file.write_all(holder_text().as_bytes()))
                .map_err(|e| os(&path, "write the lock file", e))?;
            return Ok(OutputLock {
                file: Some(file),
                path,
            });
        }
        Err(os(
            &path,
            "lock",
            std::io::Error::other("the lock file was replaced on every try"),
        ))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// True when this is the lock of `out`.
    pub fn covers(&self, out: &Path) -> bool {
        self.path == lock_path(out)
    }
}

impl Drop for OutputLock {
    /// Remove the lock file while still holding the lock (unless the path names another file
    /// by now, e.g. after someone removed it by hand); closing the file then releases it.
    fn drop(&mut self) {
        #[cfg(unix)]
        if let Some(f) = &self.file {
            if still_named(f, &self.path) {
                let _ = std::fs::remove_file(&self.path);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_and_a_stale_file_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o.h5");
        let lock = OutputLock::acquire(&out).unwrap();
        assert!(lock.covers(&out) && lock.path().exists());
        let e = OutputLock::acquire(&out).unwrap_err();
        assert!(matches!(e, IoError::Locked { .. }));
        let msg = e.to_string();
        let me = format!("PID {}", std::process::id());
        assert!(msg.contains("o.h5.lock") && msg.contains(&me), "{msg}");
        assert!(msg.contains("wait for it"), "{msg}");
        assert!(lock.path().exists(), "the refusal removed the lock file");
        drop(lock);
        assert!(!lock_path(&out).exists());
        // A file left by a killed holder holds no lock.
        std::fs::write(
            lock_path(&out),
            "pid 4000000\nhost elsewhere\ncommand splash inject\n",
        )
        .unwrap();
        let lock = OutputLock::acquire(&out).unwrap();
        let text = std::fs::read_to_string(lock.path()).unwrap();
        assert_eq!(parse_holder(&text).0, Some(std::process::id()), "{text}");
        drop(lock);
        assert!(!lock_path(&out).exists());
    }
}
