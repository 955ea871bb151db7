//! What a test does when it cannot test on this machine (no AVX2, no h5py, no `make`): it says
//! so, naming itself and the reason, and under `CI=true`, where the capability is expected, it
//! fails instead. Shared by the integration tests (`tests/it/util.rs`) and the library's
//! unit tests (`src/lib.rs` includes this file), so that no test passes silently untested.

/// Whether this run is under CI (`CI=true`), where every capability a test skips for is
/// expected.
pub fn under_ci() -> bool {
    std::env::var("CI").as_deref() == Ok("true")
}

/// The test `who` cannot test here, for the reason `why`, where the capability is expected: a
/// failure under `CI=true`, else a printed `SKIPPED` line. The caller then returns (or leaves
/// out the part it cannot run).
pub fn skip_or_fail(who: &str, why: &str) {
    if under_ci() {
        panic!("{who}: {why} (CI=true, so this is a failure)");
    }
    eprintln!("{who}: SKIPPED: {why}");
}

/// The test `who` does not apply here, for the reason `why`, and is not expected to (AVX2 on a
/// CPU that is not x86-64): a printed `SKIPPED` line, under CI too.
#[allow(dead_code)]
pub fn skipped(who: &str, why: &str) {
    eprintln!("{who}: SKIPPED: {why} (not expected here, so not a failure under CI)");
}
