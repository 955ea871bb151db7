//! Helpers shared by the integration tests (the modules of this crate, `tests/it/main.rs`).

mod skip;

#[allow(unused_imports)]
pub use skip::{skip_or_fail, skipped, under_ci};
use std::process::Command;

/// The Python interpreter with h5py and numpy that the interoperability checks run:
/// `$SPLASH_PYTHON`, or `python3`. Without one, `None` after printing why the calling test
/// (`who`) is skipped; under `CI=true` a missing one is a failure instead.
#[allow(dead_code)]
pub fn h5py_python(who: &str) -> Option<String> {
    let python = std::env::var("SPLASH_PYTHON").unwrap_or_else(|_| "python3".into());
    let why = match Command::new(&python)
        .args(["-c", "import h5py, numpy"])
        .output()
    {
        Err(e) => format!("cannot run `{python}`: {e}"),
        Ok(o) if !o.status.success() => format!(
            "`{python}` has no h5py/numpy: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .trim()
        ),
        Ok(_) => return Some(python),
    };
    skip_or_fail(who, &why);
    None
}
