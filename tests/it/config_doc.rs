//! `docs/config.md` against the code: every key of the configuration has a row in its table, and
//! every default the table writes as a number, a string, a boolean or a list of numbers is the
//! code's default (`Config::default()`, read through its canonical TOML), and every range the
//! table writes in numbers ("> 0", "≥ 5", "(0, 0.5]", "1 to 255") is the one the parser enforces:
//! each bound and a value just beyond it probed.

use splash::config::Config;
use std::collections::BTreeMap;

/// The table's rows: "section.key" (a row may name several keys: "speeds, angles, weights")
/// -> the default as written.
fn documented() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/config.md"))
        .expect("docs/config.md");
    let mut rows = BTreeMap::new();
    for line in text.lines().filter(|l| l.starts_with("| `[")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let key = cells[1].trim_matches('`');
        let (section, names) = key
            .strip_prefix('[')
            .and_then(|k| k.split_once("] "))
            .unwrap_or_else(|| panic!("docs/config.md: row {key:?} is not `[section] key`"));
        for name in names.split(", ") {
            rows.insert(format!("{section}.{name}"), cells[2].to_string());
        }
    }
    rows
}

/// Every leaf key of the default config: "section.key" (nested tables "weighting.table.x").
fn keys(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let name = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => keys(&name, sub, out),
            _ => {
                out.insert(name, v.clone());
            }
        }
    }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The keys a section accepts, as the config parser names them when it refuses an unknown one
/// (so keys left out of the canonical TOML at their default are counted too).
fn accepted(section: &str) -> Vec<String> {
    let err = Config::from_toml(&format!("[{section}]\nnot_a_key_zz = 1\n"), "probe")
        .expect_err("an unknown key is refused")
        .to_string();
    let list = err
        .split_once("expected")
        .unwrap_or_else(|| panic!("[{section}]: {err}"))
        .1;
    let keys: Vec<String> = list
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|s| s.to_string())
        .collect();
    // An error worded otherwise would give no key, and the row check would loop over nothing.
    assert!(
        !keys.is_empty(),
        "[{section}]: no accepted key read off the parser's refusal: {err}"
    );
    keys
}

#[test]
fn every_key_the_parser_accepts_has_a_row() {
    let rows = documented();
    assert!(!splash::config::sections().is_empty());
    let mut checked = 0;
    for &section in splash::config::sections() {
        for key in accepted(section) {
            checked += 1;
            let name = format!("{section}.{key}");
            let nested = rows.keys().any(|r| r.starts_with(&format!("{name}.")));
            assert!(
                rows.contains_key(&name) || nested,
                "docs/config.md has no row for `[{section}] {key}`"
            );
        }
    }
    // A parser refusal that stopped listing its keys, or a short list of sections, says so.
    assert!(checked >= 45, "only {checked} accepted keys checked");
}

#[test]
fn every_key_is_documented_with_the_codes_default() {
    let rows = documented();
    let cfg: toml::Table = toml::from_str(&Config::default().to_toml()).unwrap();
    let mut code = BTreeMap::new();
    keys("", &cfg, &mut code);
    for k in code.keys() {
        assert!(rows.contains_key(k), "docs/config.md has no row for `{k}`");
    }
    let mut checked = 0;
    for (k, written) in &rows {
        let Some(v) = code.get(k) else {
            // Keys left out of the canonical TOML at their default (so that files written
            // before the key existed keep their hashes), and keys whose default is "none":
            // the written default, given, must be accepted and give the default config.
            if written.starts_with("none") {
                continue;
            }
            let (section, key) = k.rsplit_once('.').unwrap();
            let text = format!("[{section}]\n{key} = {written}\n");
            let given = Config::from_toml(&text, "docs/config.md")
                .unwrap_or_else(|e| panic!("docs/config.md: `{k}` = {written}: {e}"));
            assert_eq!(
                given.to_toml(),
                Config::default().to_toml(),
                "docs/config.md: `{k}` = {written} is not the default"
            );
            checked += 1;
            continue;
        };
        let same = match v {
            toml::Value::Boolean(b) => written.parse::<bool>().ok().map(|w| w == *b),
            toml::Value::String(s) => Some(written.trim_matches('"') == s),
            toml::Value::Array(a) => {
                let want: Option<Vec<f64>> = a.iter().map(as_f64).collect();
                let got: Option<Vec<f64>> = written
                    .strip_prefix('[')
                    .and_then(|w| w.strip_suffix(']'))
                    .map(|w| w.split(',').filter_map(|x| x.trim().parse().ok()).collect());
                match (want, got) {
                    // "[5, 10, …, 90]" and the like are not checked value by value.
                    (Some(w), Some(g)) if g.len() == w.len() => Some(w == g),
                    (Some(w), Some(_)) if w.is_empty() => None,
                    _ => None,
                }
            }
            _ => as_f64(v).and_then(|x| {
                written
                    .parse::<f64>()
                    .ok()
                    .map(|w| (w - x).abs() <= 1e-12 * x.abs().max(1e-300))
            }),
        };
        match same {
            Some(true) => checked += 1,
            Some(false) => panic!("docs/config.md: `{k}` default {written:?}, the code's {v}"),
            None => {}
        }
    }
    // Almost every row is a plain value; a table that stopped being checked would say so.
    assert!(checked >= 45, "only {checked} defaults checked");
}

/// A range of the "allowed" column in numbers only: the lower bound (and whether it is
/// allowed), the upper bound (and whether it is allowed).
#[derive(Debug)]
struct Range {
    lo: Option<(f64, bool)>,
    hi: Option<(f64, bool)>,
}

/// "> 0", "≥ 5", "≤ 180", "(0, 0.5]", "(0, 1)", "1 to 255"; None for anything else (ranges that
/// name other keys, lists, choices).
fn range(allowed: &str) -> Option<Range> {
    let num = |s: &str| s.trim().parse::<f64>().ok();
    if let Some(a) = allowed.strip_prefix("> ") {
        return Some(Range {
            lo: Some((num(a)?, false)),
            hi: None,
        });
    }
    if let Some(a) = allowed.strip_prefix("≥ ") {
        return Some(Range {
            lo: Some((num(a)?, true)),
            hi: None,
        });
    }
    if let Some(b) = allowed.strip_prefix("≤ ") {
        return Some(Range {
            lo: None,
            hi: Some((num(b)?, true)),
        });
    }
    if let Some((a, b)) = allowed.split_once(" to ") {
        return Some(Range {
            lo: Some((num(a)?, true)),
            hi: Some((num(b)?, true)),
        });
    }
    let open_lo = allowed.starts_with('(');
    if !(open_lo || allowed.starts_with('[')) {
        return None;
    }
    let closed_hi = allowed.ends_with(']');
    if !(closed_hi || allowed.ends_with(')')) {
        return None;
    }
    let (a, b) = allowed[1..allowed.len() - 1].split_once(',')?;
    Some(Range {
        lo: Some((num(a)?, !open_lo)),
        hi: Some((num(b)?, closed_hi)),
    })
}

/// The allowed column of every row whose key has a plain number as its default.
fn documented_ranges() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/config.md"))
        .expect("docs/config.md");
    let mut out = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `[")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let key = cells[1].trim_matches('`');
        let Some((section, name)) = key.strip_prefix('[').and_then(|k| k.split_once("] ")) else {
            continue;
        };
        if name.contains(", ") {
            continue;
        }
        out.push((section.to_string(), name.to_string(), cells[4].to_string()));
    }
    out
}

/// Does the config parser accept `[section] key = value` (the rest at its defaults)?
fn accepts(section: &str, key: &str, value: &str) -> Result<(), String> {
    Config::from_toml(&format!("[{section}]\n{key} = {value}\n"), "probe")
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn every_numeric_range_is_the_codes() {
    let cfg: toml::Table = toml::from_str(&Config::default().to_toml()).unwrap();
    let mut code = BTreeMap::new();
    keys("", &cfg, &mut code);
    let mut checked = 0;
    for (section, key, allowed) in documented_ranges() {
        let Some(r) = range(&allowed) else { continue };
        let integer = match code.get(&format!("{section}.{key}")) {
            Some(toml::Value::Integer(_)) => true,
            Some(toml::Value::Float(_)) => false,
            _ => continue,
        };
        let show = |x: f64| {
            if integer {
                format!("{}", x as i64)
            } else {
                format!("{x:e}")
            }
        };
        // Just outside a bound: the next integer, or a relative step far above round-off.
        let beyond = |x: f64, up: bool| {
            let step = if integer {
                1.0
            } else {
                1e-9 * x.abs().max(1.0)
            };
            if up {
                x + step
            } else {
                x - step
            }
        };
        let mut probe = |value: f64, allowed_here: bool, what: &str| {
            let got = accepts(&section, &key, &show(value));
            assert_eq!(
                got.is_ok(),
                allowed_here,
                "docs/config.md: `[{section}] {key}` allows {allowed:?}, but {} = {} is {} by \
                 the code ({what}): {got:?}",
                key,
                show(value),
                if got.is_ok() { "accepted" } else { "refused" },
            );
            checked += 1;
        };
        if let Some((lo, closed)) = r.lo {
            if closed {
                probe(lo, true, "the lower bound");
            } else {
                probe(lo, false, "the excluded lower bound");
            }
            probe(beyond(lo, false), false, "below the lower bound");
        }
        if let Some((hi, closed)) = r.hi {
            if closed {
                probe(hi, true, "the upper bound");
            } else {
                probe(hi, false, "the excluded upper bound");
            }
            probe(beyond(hi, true), false, "above the upper bound");
        }
    }
    // Most numeric keys have a plain range; a table that stopped being checked would say so.
    assert!(checked >= 40, "only {checked} range probes");
}
