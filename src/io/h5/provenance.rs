//! The standard root attributes: timestamps, the `inputs` encoding, [`Provenance`].

/// The current UTC time as ISO 8601, e.g. "2026-12-01T09:30:05Z".
pub fn utc_now_iso8601() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    iso8601_from_unix(secs)
}

/// Seconds since 1970-01-01T00:00:00Z as ISO 8601 UTC (proleptic Gregorian calendar).
pub fn iso8601_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil-from-days (H. Hinnant).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Encode the `inputs` root attribute: one "name=sha256hex" line per input.
pub fn format_inputs(inputs: &[(String, String)]) -> String {
    inputs.iter().map(|(n, h)| format!("{n}={h}\n")).collect()
}

/// Decode the `inputs` root attribute written by [`format_inputs`].
pub fn parse_inputs(text: &str) -> Result<Vec<(String, String)>, String> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split_once('=')
                .map(|(n, h)| (n.to_string(), h.to_string()))
                .ok_or_else(|| format!("inputs line {l:?} is not name=hash"))
        })
        .collect()
}

/// The standard root attributes of a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Provenance {
    pub kind: String,
    pub format_version: u64,
    pub splash_version: String,
    /// UTC ISO 8601.
    pub created: String,
    /// The full TOML configuration the file was made with.
    pub config: String,
    /// (name, content hash) of each input.
    pub inputs: Vec<(String, String)>,
    pub content_sha256: String,
}
