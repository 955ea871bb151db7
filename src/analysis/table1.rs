//! Table 1 of the study as `splash fit` writes it: per impact speed the least-squares fits to
//! all ejecta (and B, sigma of the bed-only and rebound-only fits) with their errors and
//! bootstrap intervals, the published values beside them and the deviation in bootstrap
//! standard errors, then the wind-tunnel row of `data/reference.toml`; as a table of columns,
//! as CSV and as Markdown.

use super::fits::BootSummary;
use crate::io::table::Table;
use crate::reference::{Reference, Table1Row};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One figure of Table 1: the fitted value, its standard error from the fit and from the
/// bootstrap, and the bootstrap 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub value: f64,
    /// The fit's own standard error.
    pub se: f64,
    /// The bootstrap standard error.
    pub boot_se: f64,
    /// The bootstrap 95 % interval.
    pub lo: f64,
    pub hi: f64,
}

impl Cell {
    /// A fitted value with its own error and its bootstrap summary.
    pub fn of(value: f64, se: f64, boot: &BootSummary) -> Cell {
        Cell {
            value,
            se,
            boot_se: boot.std_error,
            lo: boot.ci_low,
            hi: boot.ci_high,
        }
    }

    /// Every figure of the cell times `k` (a change of units).
    pub fn scaled(self, k: f64) -> Cell {
        Cell {
            value: self.value * k,
            se: self.se * k,
            boot_se: self.boot_se * k,
            lo: self.lo * k,
            hi: self.hi * k,
        }
    }
}

const NO_CELL: Cell = Cell {
    value: f64::NAN,
    se: f64::NAN,
    boot_se: f64::NAN,
    lo: f64::NAN,
    hi: f64::NAN,
};

/// The cells of one impact speed's row of Table 1: population -> `BOOT` name -> cell.
pub struct SpeedRow {
    /// Impact speed (m/s).
    pub speed: f64,
    pub populations: BTreeMap<&'static str, BTreeMap<&'static str, Cell>>,
}

/// Column (population, parameter) of Table 1, in order.
const COLUMNS: [(&str, &str, &str); 10] = [
    ("all", "ls:A", "A"),
    ("all", "ls:A_per_bin", "A_per_bin"),
    ("all", "ls:B", "B"),
    ("all", "ls:alpha", "alpha"),
    ("all", "ls:mu", "mu"),
    ("all", "ls:sigma", "sigma"),
    ("bed", "ls:B", "B_bed"),
    ("bed", "ls:sigma", "sigma_bed"),
    ("rebound", "ls:B", "B_rebound"),
    ("rebound", "ls:sigma", "sigma_rebound"),
];

/// The columns with a published value beside them (the study's Table 1).
const PUBLISHED: [&str; 6] = ["A", "A_per_bin", "B", "alpha", "mu", "sigma"];
/// The shape parameters compared with the published ones as numbers: (ours − published) / our
/// bootstrap standard error. A and alpha depend on the histogram normalisation and are not.
const COMPARED: [&str; 3] = ["B", "mu", "sigma"];

/// The published value of column `name` in `row`.
fn published_value(row: &Table1Row, name: &str) -> f64 {
    match name {
        "A" | "A_per_bin" => row.a,
        "B" => row.b,
        "alpha" => row.alpha,
        "mu" => row.mu,
        "sigma" => row.sigma,
        _ => f64::NAN,
    }
}

/// Table 1: one row per impact speed (this project's fits, the study's published values and,
/// for B, mu and sigma, the deviation in bootstrap standard errors), then the wind-tunnel row.
/// `a_per_bin`: the angle fit's A is already a fraction per bin (dimensionless).
pub fn table1(rows: &[SpeedRow], r: &Reference, a_per_bin: bool) -> Table {
    let wt = &r.wind_tunnel;
    let mut t = Table::new();
    let mut speed: Vec<f64> = rows.iter().map(|r| r.speed).collect();
    speed.push(f64::NAN);
    t.push("speed", "m/s", speed);
    for (pop, key, name) in COLUMNS {
        let units = match name {
            "A_per_bin" => "1",
            "A" if a_per_bin => "1",
            _ if name.starts_with('A') || name.starts_with('B') => "deg",
            _ => "1",
        };
        let cells: Vec<Cell> = rows
            .iter()
            .map(|r| {
                r.populations
                    .get(pop)
                    .and_then(|m| m.get(key))
                    .copied()
                    .unwrap_or(NO_CELL)
            })
            .collect();
        let col = |g: fn(&Cell) -> f64, last: f64| -> Vec<f64> {
            cells.iter().map(g).chain(std::iter::once(last)).collect()
        };
        let refv = match name {
            "A" | "A_per_bin" => wt.a.value,
            "B" => wt.b.value,
            "alpha" => wt.alpha.value,
            "mu" => wt.mu(),
            "sigma" => wt.sigma.value,
            _ => f64::NAN,
        };
        t.push(name, units, col(|c| c.value, refv))
            .push(&format!("{name}_se"), units, col(|c| c.se, f64::NAN))
            .push(
                &format!("{name}_boot_se"),
                units,
                col(|c| c.boot_se, f64::NAN),
            )
            .push(&format!("{name}_ci_low"), units, col(|c| c.lo, f64::NAN))
            .push(&format!("{name}_ci_high"), units, col(|c| c.hi, f64::NAN));
        if PUBLISHED.contains(&name) {
            let published: Vec<f64> = rows
                .iter()
                .map(|row| {
                    r.study
                        .table1
                        .row(row.speed)
                        .map_or(f64::NAN, |p| published_value(&p, name))
                })
                .collect();
            let mut pc = published.clone();
            pc.push(f64::NAN);
            t.push(&format!("{name}_published"), units, pc);
            if COMPARED.contains(&name) {
                let dev: Vec<f64> = cells
                    .iter()
                    .zip(&published)
                    .map(|(c, p)| (c.value - p) / c.boot_se)
                    .chain(std::iter::once(f64::NAN))
                    .collect();
                t.push(&format!("{name}_dev"), "bootstrap se", dev);
            }
        }
    }
    t
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        String::new()
    }
}

/// (CSV, Markdown) of Table 1.
pub fn table_text(t: &Table) -> (String, String) {
    (table_csv(t), table_markdown(t))
}

/// Table 1 as CSV: a column `source` (simulation, and the wind tunnel's last row), then every
/// column of `t`.
fn table_csv(t: &Table) -> String {
    let mut csv = String::new();
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    csv.push_str("source,");
    csv.push_str(&names.join(","));
    csv.push('\n');
    let col = |n: &str| t.f64(n).unwrap_or(&[]).to_vec();
    let n = t.rows();
    for i in 0..n {
        let src = if i + 1 == n {
            "wind tunnel (Kang et al. 2008)"
        } else {
            "simulation"
        };
        let cells: Vec<String> = names.iter().map(|c| num(col(c)[i])).collect();
        let _ = writeln!(csv, "{src},{}", cells.join(","));
    }
    csv
}

/// Table 1 as Markdown: its caption, one row per speed (value ± the fit's error [bootstrap
/// interval]) with the published values under it, and the wind tunnel's row.
fn table_markdown(t: &Table) -> String {
    let col = |n: &str| t.f64(n).unwrap_or(&[]).to_vec();
    let n = t.rows();
    let mut md = String::new();
    md.push_str(
        "Table 1: fits to the weighted distributions, all ejecta (rebound included) by least \
         squares on the histograms (angle: probability per degree on theta_e in the fit range; \
         v*: probability per unit v*). Value ± the fit's own standard error (its covariance \
         matrix) [bootstrap 95% interval over whole injections; the bootstrap standard errors \
         are in table1.csv]. Rows \"published\": the study's Table 1 (data/reference.toml); for B, \
         mu and sigma, Δ = (this value − published) / this value's bootstrap standard error. A \
         and alpha depend on how a histogram is normalised: both are stated, not compared. A \
         per bin: A with the histogram as the fraction of all ejecta per angle bin (A / bin \
         width), the normalisation under which the published A and B give the published \
         fraction of ejecta above 35 deg (docs/reproduction.md §1); the wind tunnel's A reads \
         the same way.\n\n",
    );
    let heads = [
        "v_i (m/s)",
        "A (deg)",
        "A per bin",
        "B (deg)",
        "alpha",
        "mu",
        "sigma",
        "B bed (deg)",
        "sigma bed",
        "B rebound (deg)",
        "sigma rebound",
    ];
    let _ = writeln!(md, "| {} |", heads.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(heads.len()));
    let get = |name: &str, i: usize| t.f64(name).map_or(f64::NAN, |c| c[i]);
    for i in 0..n {
        let mut cells = vec![if i + 1 == n {
            "wind tunnel".to_string()
        } else {
            format!("{}", col("speed")[i])
        }];
        for (_, _, name) in COLUMNS {
            let v = col(name)[i];
            let se = col(&format!("{name}_se"))[i];
            let lo = col(&format!("{name}_ci_low"))[i];
            let hi = col(&format!("{name}_ci_high"))[i];
            let mut c = if v.is_finite() {
                format!("{v:.3}")
            } else {
                "–".into()
            };
            if se.is_finite() {
                let _ = write!(c, " ± {se:.3}");
            }
            if lo.is_finite() && hi.is_finite() {
                let _ = write!(c, " [{lo:.3}, {hi:.3}]");
            }
            cells.push(c);
        }
        let _ = writeln!(md, "| {} |", cells.join(" | "));
        let published: Vec<String> = COLUMNS
            .iter()
            .map(|(_, _, name)| {
                let p = get(&format!("{name}_published"), i);
                let d = get(&format!("{name}_dev"), i);
                match (p.is_finite(), d.is_finite()) {
                    (false, _) => "–".to_string(),
                    (true, false) => format!("{p:.3}"),
                    (true, true) => format!("{p:.3} (Δ = {d:+.1})"),
                }
            })
            .collect();
        if i + 1 < n && published.iter().any(|c| c != "–") {
            let _ = writeln!(
                md,
                "| {} published | {} |",
                col("speed")[i],
                published.join(" | ")
            );
        }
    }
    md
}
