//! The bed ejecta of each ejection-time window (`[weighting] time_windows`, docs/model.md §8.7):
//! per impact speed and window [tᵢ, tᵢ₊₁) (0 and +∞ at the ends) of the time of their z0
//! crossing since the incident grain's first contact, their speeds and vertical speeds with their
//! weights, for `splash fit` to fit (`analysis::time_windows`).

use super::{weigh, Impact, Population};
use crate::io::analysis_file::TimeWindowSample;

/// One bed ejectum of a time window: its speed, vertical speed and weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowEject {
    /// Speed at the z0 crossing (m/s).
    pub speed: f64,
    /// Vertical speed (m/s).
    pub vz: f64,
    /// Its weight in the superposition.
    pub weight: f64,
}

/// The edges of the ejection-time windows: 0, the configured edges (s), +∞; none without them.
pub fn window_edges(time_windows: &[f64]) -> Vec<f64> {
    if time_windows.is_empty() {
        vec![]
    } else {
        std::iter::once(0.0)
            .chain(time_windows.iter().copied())
            .chain(std::iter::once(f64::INFINITY))
            .collect()
    }
}

/// The bed ejecta of `impacts` that crossed z0 in the ejection-time window [lo, hi):
/// `times[i][j]` is ejectum j of impact i's time since the incident grain's first contact (s;
/// NaN, never in a window, if it never touched). Weighted as [`weigh`] weighs the population
/// `Bed` restricted to the window (so without `per_injection` each cell's window sample is
/// normalised). Returns the speed, vertical speed and weight of every ejectum; the vertical speed
/// is speed × sin(angle), the angle being atan2(v_z, v_x).
pub fn in_time_window(
    impacts: &[Impact],
    times: &[Vec<f64>],
    cell_w: &[f64],
    per_injection: bool,
    (lo, hi): (f64, f64),
) -> Vec<WindowEject> {
    let kept: Vec<Impact> = impacts
        .iter()
        .zip(times)
        .map(|(i, t)| Impact {
            cell: i.cell,
            ejecta: i
                .ejecta
                .iter()
                .zip(t)
                .filter(|(e, &t)| !e.is_rebound && t >= lo && t < hi)
                .map(|(e, _)| *e)
                .collect(),
        })
        .collect();
    let refs: Vec<&Impact> = kept.iter().collect();
    weigh(&refs, cell_w, per_injection, Population::Bed)
        .into_iter()
        .map(|x| WindowEject {
            speed: x.speed,
            vz: x.speed * x.angle.to_radians().sin(),
            weight: x.weight,
        })
        .collect()
}

/// The sample of every window between consecutive `edges` of speed `speed_index`: the window's
/// bed ejecta ([`in_time_window`]), their weighted mean speed and vertical speed (NaN for an
/// empty window) and v*, v_z* relative to those means.
pub fn time_window_samples(
    speed_index: usize,
    impacts: &[Impact],
    times: &[Vec<f64>],
    cell_w: &[f64],
    per_injection: bool,
    edges: &[f64],
) -> Vec<TimeWindowSample> {
    edges
        .windows(2)
        .enumerate()
        .map(|(w, win)| {
            let smp = in_time_window(impacts, times, cell_w, per_injection, (win[0], win[1]));
            let sw: f64 = smp.iter().map(|x| x.weight).sum();
            let mean = smp.iter().map(|x| x.weight * x.speed).sum::<f64>() / sw;
            let mean_vz = smp.iter().map(|x| x.weight * x.vz).sum::<f64>() / sw;
            TimeWindowSample {
                speed_index,
                window: w,
                t_lo: win[0],
                t_hi: win[1],
                mean_speed: mean,
                mean_vz,
                v_star: smp.iter().map(|x| x.speed / mean).collect(),
                vz_star: smp.iter().map(|x| x.vz / mean_vz).collect(),
                weights: smp.iter().map(|x| x.weight).collect(),
            }
        })
        .collect()
}
