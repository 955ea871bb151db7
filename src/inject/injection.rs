//! An injection in progress and [`inject`]: the crossing, lift-off and contact bookkeeping of
//! each step, the records, and the loop under the stopping rule.

use super::*;

/// An injection in progress: the simulation of bed + incident grain and the crossing
/// bookkeeping of the module doc. [`inject`] steps it under the stopping rule; [`probe_stop`]
/// steps it past the rule's stop to check what the rule would have missed.
pub(super) struct Injection {
    /// The bed and the incident grain, integrated.
    pub(super) sim: Simulation,
    /// How recorded grains are counted (study or single impact).
    pub(super) mode: SweepMode,
    /// The incident grain's index in the simulation (the last grain).
    pub(super) incident: usize,
    /// The lowest of the heights' z0 (m): the stopping rule's, the freeze's, the skip's.
    pub(super) z0: f64,
    /// z0 of each listed height (m), the primary first.
    pub(super) z0s: Vec<f64>,
    /// The incident grain's kinetic energy at the launch (J).
    pub(super) incident_energy: f64,
    /// The simulation's time (s) and step count at the launch.
    pub(super) t_start: f64,
    pub(super) s_start: u64,
    /// Per height, grain at or above its z0 after the last step: a grain crossed z0 upward in a
    /// step when this changes from false to true (z_prev < z0 <= z_now).
    pub(super) at_or_above: Vec<Vec<bool>>,
    /// Per height, grain recorded there.
    pub(super) recorded: Vec<Vec<bool>>,
    /// Grain has been at or above the lowest z0 since the launch (the incident grain from the
    /// start).
    pub(super) reached_z0: Vec<bool>,
    /// Grain in contact after the last step (acceleration other than free fall).
    pub(super) contact: Vec<bool>,
    /// Each grain's last lift-off (module doc).
    pub(super) lift: Vec<LiftOff>,
    /// The incident grain has touched the bed; the time since launch of its first contact (s,
    /// NaN before).
    pub(super) touched: bool,
    pub(super) first_contact: f64,
    /// The rebound (the incident grain's crossing of the primary z0) is recorded.
    pub(super) rebound_done: bool,
    /// The records at the primary height, in the order of the crossings.
    pub(super) ejecta: Vec<Ejectum>,
    /// The records at the other heights, in the order of the crossings.
    pub(super) other_heights: Vec<Ejectum>,
    /// Scratch of [`Injection::step`]: the (height, grain) that went to the other side of the
    /// height's z0 in the step.
    pub(super) crossed: Vec<(u32, u32)>,
    /// The bed's index of each simulated grain (the bed is simulated in spatial order).
    pub(super) bed_index: Vec<u32>,
    /// Grains taken out (single-impact mode), and the grain-steps integrated so far: per step
    /// the active set's awake grains, or every grain still in the simulation without one.
    pub(super) n_removed: usize,
    pub(super) grain_steps: u64,
}

/// A grain's last lift-off: the end of the last step in which it went from contact to no
/// contact (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LiftOff {
    /// Time since launch (s).
    pub(super) t: f64,
    /// Velocity (m/s).
    pub(super) vx: f64,
    pub(super) vz: f64,
    /// Spin (rad/s; 0 without rotation).
    pub(super) w: f64,
}

impl Injection {
    pub(super) fn new(
        p: &InjectParams,
        bed: &BedState,
        launch: &Launch,
    ) -> Result<Injection, String> {
        let &Launch {
            speed,
            angle_deg,
            x0,
            mode,
        } = launch;
        let g = p.sim.gravity;
        let z_top = bed.z_top();
        let z_launch = z_top + D_MEAN;
        let z0s: Vec<f64> = p.heights.iter().map(|&h| z_top + h * D_MEAN).collect();
        let z0 = z0s.iter().copied().fold(f64::INFINITY, f64::min);
        let th = angle_deg.to_radians();
        let (vx, vz) = (speed * libm::cos(th), -speed * libm::sin(th));
        let Incident {
            diameter: d_inc,
            mass: m_inc,
        } = p.incident;
        // Simulated in spatial order (faster); records name the grains by their bed index.
        let (mut state, mut bed_index) = in_spatial_order(bed);
        state.grains.push(x0, z_launch, vx, vz, g, d_inc, m_inc);
        let incident = state.grains.len() - 1;
        bed_index.push(incident as u32);
        let mut sim = Simulation::new(p.sim, state)?;
        if let Some(a) = p.active_set {
            sim.enable_active_set(a);
        }
        let n = sim.grains.len();
        let at_or_above: Vec<Vec<bool>> = z0s
            .iter()
            .map(|&z0| sim.grains.z.iter().map(|&z| z >= z0).collect())
            .collect();
        let grav = sim.params.gravity;
        let contact: Vec<bool> = (0..n)
            .map(|i| sim.grains.ax[i] != 0.0 || sim.grains.az[i] != -grav)
            .collect();
        let lift: Vec<LiftOff> = (0..n)
            .map(|i| LiftOff {
                t: 0.0,
                vx: sim.grains.vx[i],
                vz: sim.grains.vz[i],
                w: sim.grains.w[i],
            })
            .collect();
        Ok(Injection {
            mode,
            incident,
            z0,
            incident_energy: 0.5 * m_inc * speed * speed,
            t_start: sim.t,
            s_start: sim.steps,
            recorded: vec![vec![false; n]; z0s.len()],
            reached_z0: sim.grains.z.iter().map(|&z| z >= z0).collect(),
            at_or_above,
            z0s,
            contact,
            lift,
            touched: false,
            first_contact: f64::NAN,
            rebound_done: false,
            ejecta: Vec::new(),
            other_heights: Vec::new(),
            crossed: Vec::new(),
            bed_index,
            n_removed: 0,
            grain_steps: 0,
            sim,
        })
    }

    /// Physical time (s) and steps since launch.
    pub(super) fn elapsed(&self) -> f64 {
        self.sim.t - self.t_start
    }

    pub(super) fn steps(&self) -> u64 {
        self.sim.steps - self.s_start
    }

    /// One time step, the lift-offs and the crossings it made.
    pub(super) fn step(&mut self) {
        let sim = &mut self.sim;
        let incident = self.incident;
        sim.step();
        self.grain_steps +=
            sim.awake()
                .map_or(sim.grains.len() - self.n_removed, <[u32]>::len) as u64;
        let grav = sim.params.gravity;
        if !self.touched && (sim.grains.ax[incident] != 0.0 || sim.grains.az[incident] != -grav) {
            self.touched = true;
            self.first_contact = sim.t - self.t_start;
        }
        let t_now = sim.t - self.t_start;
        // The grains that went to the other side of a height's z0 in this step, as (height,
        // grain): only they can have crossed it upward, and in most steps there are none.
        let crossed = &mut self.crossed;
        crossed.clear();
        let n = sim.grains.len();
        let g = &sim.grains;
        let (ax, az, z) = (&g.ax[..n], &g.az[..n], &g.z[..n]);
        let (vx, vz, w) = (&g.vx[..n], &g.vz[..n], &g.w[..n]);
        let (contact, lift) = (&mut self.contact[..n], &mut self.lift[..n]);
        // Grain i's contact state after this step, and its lift-off if it just left contact.
        let update = |i: usize, contact: &mut [bool], lift: &mut [LiftOff]| {
            let now = (ax[i] != 0.0) | (az[i] != -grav);
            if contact[i] & !now {
                lift[i] = LiftOff {
                    t: t_now,
                    vx: vx[i],
                    vz: vz[i],
                    w: w[i],
                };
            }
            contact[i] = now;
        };
        match sim.awake() {
            Some(awake) => {
                // Only the grains that moved in this step can have changed their contact state
                // or crossed z0: one pass over them with the first height, one more per other
                // height, so that the crossings come in the order of the heights, then of the
                // awake list.
                let (z0, up) = (self.z0s[0], &self.at_or_above[0][..n]);
                for &i in awake {
                    let i = i as usize;
                    update(i, contact, lift);
                    if (z[i] >= z0) != up[i] {
                        crossed.push((0, i as u32));
                    }
                }
                for (h, (&z0, up)) in self.z0s.iter().zip(&self.at_or_above).enumerate().skip(1) {
                    let up = &up[..n];
                    for &i in awake {
                        if (z[i as usize] >= z0) != up[i as usize] {
                            crossed.push((h as u32, i));
                        }
                    }
                }
            }
            None => {
                // Every grain moved: packed passes over blocks of grains find the few blocks
                // where a grain's contact state changed, and whether any grain went to the
                // other side of a z0.
                const BLOCK: usize = 32;
                for start in (0..n).step_by(BLOCK) {
                    let end = (start + BLOCK).min(n);
                    let changed = ax[start..end]
                        .iter()
                        .zip(&az[start..end])
                        .zip(&contact[start..end])
                        .fold(false, |ch, ((&ax, &az), &c)| {
                            ch | (((ax != 0.0) | (az != -grav)) != c)
                        });
                    if changed {
                        for i in start..end {
                            update(i, contact, lift);
                        }
                    }
                }
                for (h, (&z0, up)) in self.z0s.iter().zip(&self.at_or_above).enumerate() {
                    let up = &up[..n];
                    let changed = z
                        .iter()
                        .zip(up)
                        .fold(false, |c, (&z, &u)| c | ((z >= z0) != u));
                    if changed {
                        crossed.extend(
                            (0..n)
                                .filter(|&i| (z[i] >= z0) != up[i])
                                .map(|i| (h as u32, i as u32)),
                        );
                    }
                }
            }
        }
        self.record_crossings();
    }

    /// The crossings of the step just taken (`crossed`): each grain's side of each height's z0
    /// updated, and the upward crossings recorded (module doc); in single-impact mode a grain
    /// recorded at the primary height leaves the simulation. Most steps have none.
    fn record_crossings(&mut self) {
        let mut leaving = Vec::new();
        for &(h, i) in &self.crossed {
            let (h, i) = (h as usize, i as usize);
            let z0 = self.z0s[h];
            let up = self.sim.grains.z[i] >= z0;
            self.at_or_above[h][i] = up;
            if !up {
                continue;
            }
            if z0 == self.z0 {
                self.reached_z0[i] = true;
            }
            if self.recorded[h][i] || self.sim.removed[i] || self.sim.grains.vz[i] <= 0.0 {
                continue;
            }
            let is_rebound = i == self.incident;
            if is_rebound && !self.touched {
                continue;
            }
            self.recorded[h][i] = true;
            let (vx, vz) = (self.sim.grains.vx[i], self.sim.grains.vz[i]);
            let w = self.sim.grains.w[i];
            let t = self.sim.t - self.t_start;
            let LiftOff {
                t: lift_t,
                vx: lift_vx,
                vz: lift_vz,
                w: lift_w,
            } = if self.contact[i] {
                LiftOff { t, vx, vz, w }
            } else {
                self.lift[i]
            };
            let e = Ejectum {
                grain: self.bed_index[i],
                d: self.sim.grains.d[i],
                m: self.sim.grains.m[i],
                is_rebound,
                vx,
                vz,
                speed: (vx * vx + vz * vz).sqrt(),
                angle: libm::atan2(vz, vx).to_degrees(),
                t,
                x: self.sim.grains.x[i],
                after_rebound: self.rebound_done,
                height_index: h as u32,
                lift_t,
                lift_vx,
                lift_vz,
                t_contact: t - self.first_contact,
                w,
                lift_w,
            };
            if h > 0 {
                self.other_heights.push(e);
                continue;
            }
            self.ejecta.push(e);
            if is_rebound {
                self.rebound_done = true;
            }
            if self.mode == SweepMode::SingleImpact {
                leaving.push(i);
            }
        }
        self.n_removed += leaving.len();
        for i in leaving {
            self.sim.remove(i);
        }
    }

    pub(super) fn finish(self, launch: &Launch, stop: StopReason) -> InjectionResult {
        InjectionResult {
            speed: launch.speed,
            angle: launch.angle_deg,
            x0: launch.x0,
            duration: self.elapsed(),
            steps: self.steps(),
            ejecta: self.ejecta,
            other_heights: self.other_heights,
            first_contact: self.first_contact,
            stop,
        }
    }
}

impl Injection {
    /// When `o`'s next frame is due: the time since launch it asks for, less half a step.
    fn due(&self, o: &dyn Observer) -> f64 {
        o.next_time() - 0.5 * self.sim.params.dt
    }

    /// Show `o` the state `k` steps' worth of time from now, the grains `flying` on their
    /// free-flight parabolas ([`Simulation::flight_position`], the skip's own formula) and every other
    /// grain where it is (k = 0: the state now); returns when the next frame is due.
    fn show(&self, o: &mut dyn Observer, flying: &[usize], k: u64) -> f64 {
        let sim = &self.sim;
        let g = &sim.grains;
        let n = g.len();
        let (mut x, mut z) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        for s in (0..n).filter(|&s| !sim.removed[s]) {
            let b = self.bed_index[s] as usize;
            (x[b], z[b]) = (g.x[s], g.z[s]);
        }
        let tau = k as f64 * sim.params.dt;
        for &s in flying {
            let b = self.bed_index[s] as usize;
            (x[b], z[b]) = sim.flight_position(s, tau);
        }
        o.frame(&Frame {
            t: (sim.t + tau) - self.t_start,
            x: &x,
            z: &z,
            ejecta: &self.ejecta,
        });
        self.due(o)
    }

    /// The frames due while the free-flight skip moves `flying` by `n` steps' worth of time
    /// in one go: each at the end of the skipped step it would have been taken at, the state
    /// as [`Injection::show`] evaluates it, at most one per step; returns when the next frame
    /// is due.
    fn show_skip(&self, o: &mut dyn Observer, flying: &[usize], n: u64, mut due: f64) -> f64 {
        let dt = self.sim.params.dt;
        let at = |k: u64| (self.sim.t + k as f64 * dt) - self.t_start;
        // The last step shown (0: the one before the skip, already looked at).
        let mut k = 0;
        while k < n && due <= at(n) {
            // The first step after k that ends at or after `due`.
            let mut j = (((due - at(0)) / dt).ceil().max(0.0) as u64).clamp(k + 1, n);
            while j > k + 1 && at(j - 1) >= due {
                j -= 1;
            }
            while at(j) < due {
                j += 1;
            }
            due = self.show(o, flying, j);
            k = j;
        }
        due
    }
}

/// A frame of an injection, as [`inject_observed`] shows it to its [`Observer`].
pub struct Frame<'a> {
    /// Time since launch (s).
    pub t: f64,
    /// Every grain's centre x (m), in the bed's own order with the incident grain last (the
    /// injection simulates the bed in spatial order); NaN for a grain taken out (single-impact
    /// mode) from the step of its crossing on.
    pub x: &'a [f64],
    /// The same for z (m).
    pub z: &'a [f64],
    /// The records at the primary height so far.
    pub ejecta: &'a [Ejectum],
}

/// Watches an injection run by [`inject_observed`]. Asked at the launch and after each frame
/// for the time of the next frame it wants, it is shown the state at the end of the first step
/// that ends at or after that time less half a step (the nearest step), at most one frame per
/// step. Inside a free-flight skip the frames are those of the skipped steps: the flying
/// grains on their parabolas (the formula the skip moves them by), every other grain at rest
/// where it is, as the skip leaves it. The loop copies no state unless a frame is due.
pub trait Observer {
    /// Time since launch (s) of the next frame wanted; `f64::INFINITY` for none.
    fn next_time(&self) -> f64;
    /// Take a frame.
    fn frame(&mut self, frame: &Frame<'_>);
}

/// What is shot and how it is counted: the incident grain's speed (m/s) and angle below the
/// horizontal (deg), its launch position x0 (m), and the counting mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Launch {
    pub speed: f64,
    pub angle_deg: f64,
    pub x0: f64,
    pub mode: SweepMode,
}

/// The computing work of one injection: the time steps integrated (the free-flight skip's
/// jumps not counted) and the grain-steps among them (see [`inject_measured`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    pub steps: u64,
    /// Per integrated step, the grains the active set has awake (every grain still in the
    /// simulation without an active set), summed.
    pub grain_steps: u64,
    /// With a step profile ([`inject_measured`]'s `profile`): the steps, grain-steps and time
    /// of the steps in each band of awake grains ([`AWAKE_BANDS`]).
    pub bands: Option<[Band; AWAKE_BANDS.len() + 1]>,
}

/// The upper ends of the bands of awake grains per step that a step profile sorts the steps
/// into (each band holds the counts above the previous end up to its own; a last band holds
/// the rest). A band from a few grains to a few thousand, about doubling.
pub const AWAKE_BANDS: [usize; 10] = [1, 4, 9, 19, 39, 79, 159, 319, 639, 1279];

/// The steps of one band of awake grains per step: how many, their grain-steps, and their
/// time (ns, each step timed on its own, its bookkeeping included).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Band {
    pub steps: u64,
    pub grain_steps: u64,
    pub nanos: u64,
}

impl std::ops::AddAssign for Band {
    fn add_assign(&mut self, other: Band) {
        self.steps += other.steps;
        self.grain_steps += other.grain_steps;
        self.nanos += other.nanos;
    }
}

/// The band of [`AWAKE_BANDS`] of a step with `awake` grains awake.
pub fn awake_band(awake: usize) -> usize {
    AWAKE_BANDS.partition_point(|&end| end < awake)
}

/// Run one injection into a clone of `bed` (see the module doc for the rules).
pub fn inject(
    p: &InjectParams,
    bed: &BedState,
    launch: &Launch,
) -> Result<InjectionResult, String> {
    inject_measured(p, bed, launch, false).map(|(r, _)| r)
}

/// [`inject`], also returning its [`Work`] (for `splash bench`: the cost per awake grain-step);
/// with `profile`, each step is timed and the work sorted into bands of awake grains (two
/// clock readings a step: a few tens of ns).
pub fn inject_measured(
    p: &InjectParams,
    bed: &BedState,
    launch: &Launch,
    profile: bool,
) -> Result<(InjectionResult, Work), String> {
    run_injection(p, bed, launch, profile, None)
}

/// [`inject`], showing `observer` the frames it asks for (see [`Observer`]); the injection is
/// the same, bit for bit.
pub fn inject_observed(
    p: &InjectParams,
    bed: &BedState,
    launch: &Launch,
    observer: &mut dyn Observer,
) -> Result<InjectionResult, String> {
    run_injection(p, bed, launch, false, Some(observer)).map(|(r, _)| r)
}

/// [`inject_measured`] with an optional [`Observer`].
fn run_injection(
    p: &InjectParams,
    bed: &BedState,
    launch: &Launch,
    profile: bool,
    mut observer: Option<&mut dyn Observer>,
) -> Result<(InjectionResult, Work), String> {
    let mut run = Injection::new(p, bed, launch)?;
    let ke_max = run.incident_energy * p.stop.energy_fraction;
    let mut bands = [Band::default(); AWAKE_BANDS.len() + 1];
    // The time since launch from which the observer's next frame is due (never without one).
    let mut due = f64::INFINITY;
    if let Some(o) = observer.as_deref_mut() {
        due = run.due(o);
        if run.elapsed() >= due {
            due = run.show(o, &[], 0);
        }
    }
    let stop = loop {
        if profile {
            let (t0, before) = (std::time::Instant::now(), run.grain_steps);
            run.step();
            let nanos = t0.elapsed().as_nanos() as u64;
            let awake = run.grain_steps - before;
            bands[awake_band(awake as usize)] += Band {
                steps: 1,
                grain_steps: awake,
                nanos,
            };
        } else {
            run.step();
        }
        if run.elapsed() >= due {
            if let Some(o) = observer.as_deref_mut() {
                due = run.show(o, &[], 0);
            }
        }
        if run.steps() % CHECK_EVERY == 0 {
            if run.elapsed() >= p.stop.max_time {
                break StopReason::TimeCap;
            }
            if run.stop_holds(ke_max, p.stop.airborne) {
                break StopReason::Settled;
            }
            if let Some(ff) = p.free_flight {
                let left = p.stop.max_time - run.elapsed();
                if let Some((flying, n)) =
                    free_flight_plan(&run.sim, ff.rest_speed, &run.z0s, &run.recorded, left)
                {
                    if let Some(o) = observer.as_deref_mut() {
                        due = run.show_skip(o, &flying, n, due);
                    }
                    run.sim.skip_free_flight(&flying, n);
                    // Nothing unrecorded reached its z0 meanwhile (see `free_flight_plan`).
                    for &i in &flying {
                        for (h, &z0) in run.z0s.iter().enumerate() {
                            run.at_or_above[h][i] = run.sim.grains.z[i] >= z0;
                        }
                        run.reached_z0[i] |= run.sim.grains.z[i] >= run.z0;
                    }
                }
            }
        }
    };
    let work = Work {
        steps: run.steps(),
        grain_steps: run.grain_steps,
        bands: profile.then_some(bands),
    };
    Ok((run.finish(launch, stop), work))
}
