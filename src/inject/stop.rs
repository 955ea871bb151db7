//! The stopping rule's conditions at one instant, and [`probe_stop`], which runs an injection
//! past the rule's stop to count what the rule and its variants would have missed.

use super::*;

/// A variant of the stopping rule checked by [`probe_stop`]: condition 1 of docs/model.md §5.6,
/// kinetic energy below `energy_fraction` x the incident energy, and condition 2 with
/// `airborne` (`None` for no condition 2 at all: any grain may fly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopVariant {
    pub energy_fraction: f64,
    pub airborne: Option<Airborne>,
}

/// When a variant of the rule would have stopped an injection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VariantStop {
    pub variant: StopVariant,
    /// Time (s) and steps since launch of the first check at which the variant held; None if
    /// it never held within the probe.
    pub t: Option<f64>,
    pub steps: Option<u64>,
}

/// The result of [`probe_stop`]: the injection run past the stop of the config's rule, and
/// when each variant would have stopped it.
#[derive(Clone, Debug, PartialEq)]
pub struct StopProbe {
    /// Everything recorded up to the end of the probe (the rule's own stop ignored).
    pub extended: InjectionResult,
    /// The config's rule (its energy fraction, grounded): when it held (None: time cap).
    pub rule: VariantStop,
    pub variants: Vec<VariantStop>,
}

impl StopProbe {
    /// Grains the rule's variant `v` would have missed: recorded after its stop (all of them
    /// past the probe's end when it never held are not counted).
    pub fn missed(&self, v: &VariantStop) -> usize {
        match v.t {
            Some(t) => self.extended.ejecta.iter().filter(|e| e.t > t).count(),
            None => 0,
        }
    }
}

/// Run one injection as [`inject`] does, free-flight skip off, but do not stop where the
/// stopping rule holds: go on to max(`factor` x that time, that time + `extra`) (or to the time
/// cap), noting the first check at which each of `variants` held. The stepping is that of
/// [`inject`], so everything recorded up to the rule's stop is what `inject` records.
pub fn probe_stop(
    p: &InjectParams,
    bed: &BedState,
    launch: &Launch,
    variants: &[StopVariant],
    factor: f64,
    extra: f64,
) -> Result<StopProbe, String> {
    let mut run = Injection::new(p, bed, launch)?;
    let rule_v = StopVariant {
        energy_fraction: p.stop.energy_fraction,
        airborne: Some(p.stop.airborne),
    };
    let blank = |variant| VariantStop {
        variant,
        t: None,
        steps: None,
    };
    let mut rule = blank(rule_v);
    let mut found: Vec<VariantStop> = variants.iter().map(|&v| blank(v)).collect();
    let mut end = p.stop.max_time;
    let stop = loop {
        run.step();
        if run.steps() % CHECK_EVERY == 0 {
            let (t, s) = (run.elapsed(), run.steps());
            if t >= end {
                break if rule.t.is_some() {
                    StopReason::Settled
                } else {
                    StopReason::TimeCap
                };
            }
            let state = run.stop_state();
            for f in found.iter_mut().chain(std::iter::once(&mut rule)) {
                let v = f.variant;
                let ke_max = run.incident_energy * v.energy_fraction;
                let held = match v.airborne {
                    Some(a) => state.holds(ke_max, a),
                    None => state.out_of_reach && state.ke < ke_max,
                };
                if f.t.is_none() && held {
                    f.t = Some(t);
                    f.steps = Some(s);
                }
            }
            if let (Some(tr), true) = (rule.t, end == p.stop.max_time) {
                end = (factor * tr).max(tr + extra).min(p.stop.max_time);
            }
        }
    };
    Ok(StopProbe {
        extended: run.finish(launch, stop),
        rule,
        variants: found,
    })
}

/// The conditions of the stopping rule at one instant.
pub(super) struct StopState {
    /// Condition 1: no grain can reach z0 ballistically.
    pub(super) out_of_reach: bool,
    /// Condition 2, `airborne = "none"`: every grain touches a grain or the floor.
    pub(super) all_grounded: bool,
    /// Condition 2, `airborne = "below-z0"`: so does every grain that has been at or above z0.
    pub(super) above_grounded: bool,
    /// Kinetic energy of the grains still in the simulation (J).
    pub(super) ke: f64,
}

impl StopState {
    pub(super) fn holds(&self, ke_max: f64, airborne: Airborne) -> bool {
        let grounded = match airborne {
            Airborne::Nothing => self.all_grounded,
            Airborne::BelowZ0 => self.above_grounded,
        };
        self.out_of_reach && self.ke < ke_max && grounded
    }
}
