//! `splash verify FILE`: recompute a splash file's content checksum and compare it with the one
//! stored in the file.

use anyhow::Result;
use std::path::PathBuf;

/// Recompute a file's content checksum and compare it with the stored one.
#[derive(clap::Args)]
pub struct VerifyArgs {
    /// The file to check.
    pub file: PathBuf,
}

/// `splash verify FILE`: recompute the content checksum and compare it with the stored one.
pub fn run(a: &VerifyArgs) -> Result<()> {
    let path = a.file.as_path();
    let (stored, recomputed) = crate::io::h5::verify(path)?;
    if stored != recomputed {
        anyhow::bail!(
            "{}: content checksum mismatch: stored {stored}, recomputed {recomputed}; the file was \
             changed or damaged after it was written",
            path.display()
        );
    }
    println!("{}: OK (content sha256 {stored})", path.display());
    Ok(())
}
