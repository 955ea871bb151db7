//! The force law of docs/model.md §2, in one place: a linear Kelvin–Voigt normal spring–dashpot, a
//! tangential spring–dashpot with a Coulomb slider that truncates the spring, and the floor
//! contact (normal force only, its own damping). Swapping the law (a Hertz law, say) means
//! replacing this file; nothing else computes a contact force.
//!
//! With the rotation option (not in the published model) the same law acts at the contact point
//! of spinning grains, and an optional rolling-resistance torque (the elastic–plastic
//! spring–dashpot of Ai, Chen, Rotter and Ooi, Powder Technol. 206, 269 (2011)) resists their
//! relative rotation; [`ContactLaw::rolling`].
//!
//! Sign conventions: n points from grain i to grain j, t = (-n_z, n_x); overlap
//! delta_n = (d_i + d_j)/2 - |r_j - r_i| > 0; rates delta_n' = (v_i - v_j).n and
//! delta_t' = (v_i - v_j).t + b_i w_i + b_j w_j, with the spins w counter-clockwise positive (x to
//! the right, z up) and the branch lengths b = d/2 - delta_n/2 (so b_i + b_j = |r_j - r_i|). The
//! returned forces act on i along n and t; j receives the opposite. The tangential force F_t
//! exerts the torque b_i F_t on i and b_j F_t on j (the same sign: a force along t at +b_i n on i
//! and along -t at -b_j n on j), which with the orbital torque -|r_j - r_i| F_t of the force pair
//! conserves angular momentum.

/// Parameters of the contact law (SI units). Serde reads them as they are named here, each
/// missing one at its default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactLaw {
    /// Normal stiffness k_n (kg/s^2 = N/m).
    pub kn: f64,
    /// Tangential stiffness k_t (N/m).
    pub kt: f64,
    /// Normal damping eta_n (kg/s).
    pub eta_n: f64,
    /// Tangential damping eta_t (kg/s).
    pub eta_t: f64,
    /// Coulomb friction coefficient mu.
    pub mu: f64,
    /// Normal damping of contacts with floor grains eta_f (kg/s).
    pub eta_floor: f64,
    /// If true, the normal force is clamped so that it never pulls (F_n <= 0 on i along n).
    /// The published law, and the default, does not clamp.
    pub clamp_normal: bool,
    /// Grains spin (not in the published model, the default false): each has an angular
    /// velocity, the tangential force acts at the contact point and exerts a torque.
    #[serde(skip_serializing_if = "is_false")]
    pub rotation: bool,
    /// Rolling friction mu_r (dimensionless; 0, the default, for none; with rotation only): the
    /// rolling torque is limited to mu_r R_r |F_n|, R_r = r_i r_j / (r_i + r_j).
    #[serde(skip_serializing_if = "is_zero")]
    pub rolling_friction: f64,
    /// Prefactor c of the rolling stiffness k_r = c k_n mu_r^2 R_r^2 (N m / rad; default 2.25,
    /// Ai et al.'s value).
    #[serde(skip_serializing_if = "is_default_rolling_stiffness")]
    pub rolling_stiffness: f64,
    /// Rolling damping ratio eta_r: the rolling dashpot is eta_r times its critical value
    /// 2 sqrt(I_r k_r) (default 0.3, Ai et al.'s), switched off while the rolling spring is at
    /// its limit.
    #[serde(skip_serializing_if = "is_default_rolling_damping")]
    pub rolling_damping: f64,
}

/// The defaults of the rolling-resistance parameters (Ai et al. 2011).
pub const DEFAULT_ROLLING_STIFFNESS: f64 = 2.25;
pub const DEFAULT_ROLLING_DAMPING: f64 = 0.3;

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_default_rolling_stiffness(x: &f64) -> bool {
    *x == DEFAULT_ROLLING_STIFFNESS
}

fn is_default_rolling_damping(x: &f64) -> bool {
    *x == DEFAULT_ROLLING_DAMPING
}

impl Default for ContactLaw {
    /// The paper's values.
    fn default() -> Self {
        ContactLaw {
            kn: 1.0e4,
            kt: 3.0e2,
            eta_n: 4.1e-3,
            eta_t: 2.0e-3,
            mu: 0.3,
            eta_floor: 1.0e-2,
            clamp_normal: false,
            rotation: false,
            rolling_friction: 0.0,
            rolling_stiffness: DEFAULT_ROLLING_STIFFNESS,
            rolling_damping: DEFAULT_ROLLING_DAMPING,
        }
    }
}

/// A pair's rolling-resistance coefficients (rotation option).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingCoefficients {
    /// R_r = r_i r_j / (r_i + r_j) (m).
    pub r_r: f64,
    /// Rolling stiffness k_r = c k_n mu_r^2 R_r^2 (N m / rad).
    pub k_r: f64,
    /// Rolling dashpot C_r = eta_r 2 sqrt(I_r k_r) (N m s / rad), with the rolling inertia
    /// I_r = (1 / (I_i + m_i r_i^2) + 1 / (I_j + m_j r_j^2))^-1, I = (2/5) m r^2.
    pub c_r: f64,
}

/// The result of one grain–grain contact evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// Normal force on i along n (N); negative pushes i away from j.
    pub f_n: f64,
    /// Tangential force on i along t (N).
    pub f_t: f64,
    /// The tangential spring elongation after this step (m), to store as the contact's history.
    pub delta_t: f64,
    /// Full-window normal dashpot force (N), the history the closing edge needs.
    pub f_damp: f64,
    /// True when the Coulomb slider is active (|F_t*| > mu |F_n|).
    pub sliding: bool,
}

/// The fraction of the last step during which a contact that is seen for the first time has
/// existed: a = delta_n / (delta_n' dt), at most 1 (linear interpolation of the overlap).
///
/// It matters twice. The spring forces rise from zero, but the dashpot force jumps to
/// eta |delta_n'| as the contact closes (and back as it opens); applied over whole steps this is
/// an O(dt) error in the impulse (about 2 % in the restitution of two 240 um grains at
/// dt = t_c,min / 20, over 10 % for a grain on the floor). In velocity Verlet a force evaluated at
/// t acts over the window [t - dt/2, t + dt/2]; a contact that began a fraction a of a step before
/// t existed for a + 1/2 of that window plus the part of the previous window it was missed in,
/// so in its first step the dashpots are weighted by a + 1/2. And the tangential spring starts
/// with the displacement of that fraction of the step only, delta_t = delta_t' a dt, not a whole
/// step's. The closing edge is the mirror image, see [`end_correction`]. Both depend on the
/// current state and the stored history only, so a resumed run reproduces them exactly.
#[inline(always)]
pub fn onset_fraction(delta_n: f64, rate_n: f64, dt: f64) -> f64 {
    let span = rate_n.abs() * dt;
    if delta_n < span {
        delta_n / span
    } else {
        1.0
    }
}

/// The forces that jump to zero when a contact opens (the pulling dashpot of the unclamped law,
/// and the tangential force, which the spring still carries at separation) act over the
/// evaluation window of the last contact step, [t - dt/2, t + dt/2], although the contact really
/// ended a fraction s of the step after t (found from the overlaps at the two evaluations,
/// linearly interpolated). The step that first sees the pair apart therefore applies those
/// forces once more, weighted by s - 1/2 (negative when the contact ended inside the window).
/// Returns that weight.
#[inline(always)]
pub fn end_correction(overlap_prev: f64, overlap_now: f64) -> f64 {
    overlap_prev / (overlap_prev - overlap_now) - 0.5
}

impl ContactLaw {
    /// Normal force along n on i for overlap `delta_n` (m), its rate `rate_n` (m/s), damping
    /// `eta` and dashpot weight `w`; also the full-window dashpot part (force minus spring).
    #[inline(always)]
    fn normal(&self, delta_n: f64, rate_n: f64, eta: f64, w: f64) -> (f64, f64) {
        let spring = -self.kn * delta_n;
        let damp = -eta * rate_n;
        if self.clamp_normal {
            (
                (spring + w * damp).min(0.0),
                (spring + damp).min(0.0) - spring,
            )
        } else {
            (spring + w * damp, damp)
        }
    }

    /// A grain–grain contact: overlap `delta_n` (> 0) and rate `rate_n`, the stored tangential
    /// elongation `delta_t_old`, the tangential relative velocity `rate_t` (for the dashpot) and
    /// the tangential relative displacement of this step `shift_t`: the integral of delta_t' over
    /// the step, which is (dr_i - dr_j).t with the positions' own update (the half-step velocity
    /// of velocity Verlet). Integrating the spring with the predicted end-of-step velocity instead
    /// would lead the positions by half a step and leak energy at every contact. And
    /// `onset`: for a contact seen for the first time, the fraction of the step it has existed
    /// (see [`onset_fraction`]); None for an established contact.
    /// The elongation is integrated over this step (delta_t = delta_t_old + shift_t), then the
    /// trial force is checked against the Coulomb limit; a sliding contact has its spring
    /// truncated to carry exactly the limiting force, delta_t = -F_t / k_t.
    #[inline(always)]
    pub fn pair(
        &self,
        delta_n: f64,
        rate_n: f64,
        delta_t_old: f64,
        rate_t: f64,
        shift_t: f64,
        onset: Option<f64>,
    ) -> PairForce {
        let (w, span) = match onset {
            None => (1.0, 1.0),
            Some(a) => (a + 0.5, a),
        };
        let (f_n, f_damp) = self.normal(delta_n, rate_n, self.eta_n, w);
        let delta_t = delta_t_old + shift_t * span;
        let f_trial = -self.kt * delta_t - w * self.eta_t * rate_t;
        let limit = self.mu * f_n.abs();
        // Written with selects, not branches, so that the force loop can run several
        // contacts side by side in packed registers with identical results.
        let sliding = f_trial.abs() > limit;
        let f_slide = limit.copysign(f_trial);
        let slid_spring = -f_slide / self.kt;
        PairForce {
            f_n,
            f_t: if sliding { f_slide } else { f_trial },
            f_damp,
            delta_t: if sliding { slid_spring } else { delta_t },
            sliding,
        }
    }

    /// A contact with a fixed floor grain: normal force on the moving grain along n (from the
    /// moving grain to the floor grain) with the floor damping eta_f and no tangential force;
    /// returns (force, full-window dashpot part).
    #[inline(always)]
    pub fn floor(&self, delta_n: f64, rate_n: f64, onset: Option<f64>) -> (f64, f64) {
        let w = onset.map_or(1.0, |a| a + 0.5);
        self.normal(delta_n, rate_n, self.eta_floor, w)
    }

    /// Elastic energy of a normal overlap (J).
    #[inline]
    pub fn normal_energy(&self, delta_n: f64) -> f64 {
        0.5 * self.kn * delta_n * delta_n
    }

    /// Elastic energy of a tangential elongation (J).
    #[inline]
    pub fn tangential_energy(&self, delta_t: f64) -> f64 {
        0.5 * self.kt * delta_t * delta_t
    }

    /// The rolling coefficients of a pair of radii `ri`, `rj` (m) and masses `mi`, `mj` (kg)
    /// (Ai et al. 2011, their model C); zero stiffness and dashpot without rolling friction.
    #[inline(always)]
    pub fn rolling_coefficients(&self, ri: f64, rj: f64, mi: f64, mj: f64) -> RollingCoefficients {
        let r_r = ri * rj / (ri + rj);
        let k_r = self.rolling_stiffness
            * self.kn
            * self.rolling_friction
            * self.rolling_friction
            * r_r
            * r_r;
        let i_r = 1.0 / (1.0 / (1.4 * mi * ri * ri) + 1.0 / (1.4 * mj * rj * rj));
        RollingCoefficients {
            r_r,
            k_r,
            c_r: self.rolling_damping * 2.0 * (i_r * k_r).sqrt(),
        }
    }

    /// The rolling-resistance torque on i (N m; j receives the opposite) and the new spring
    /// torque to store, for the relative rotation rate `rate_r` = w_i - w_j (rad/s, for the
    /// dashpot), the relative rotation of this step `shift_r` (rad; the half-step spins times
    /// dt, as the tangential spring's `shift_t`), the stored spring torque `m_old`, the normal
    /// force `f_n`, the pair's coefficients `c` ([`ContactLaw::rolling_coefficients`]) and the
    /// onset fraction (see [`ContactLaw::pair`]). The spring integrates the rotation and is
    /// truncated at the full mobilisation torque mu_r R_r |F_n|, where the dashpot is off.
    #[inline(always)]
    pub fn rolling(
        &self,
        m_old: f64,
        f_n: f64,
        rate_r: f64,
        shift_r: f64,
        c: &RollingCoefficients,
        onset: Option<f64>,
    ) -> (f64, f64) {
        let (w, span) = match onset {
            None => (1.0, 1.0),
            Some(a) => (a + 0.5, a),
        };
        let limit = self.rolling_friction * c.r_r * f_n.abs();
        let spring = m_old - c.k_r * shift_r * span;
        if spring.abs() > limit {
            let m = limit.copysign(spring);
            (m, m)
        } else {
            (spring - w * c.c_r * rate_r, spring)
        }
    }

    /// Elastic energy of a rolling spring carrying the torque `m` (J), m^2 / (2 k_r).
    #[inline]
    pub fn rolling_energy(&self, m: f64, k_r: f64) -> f64 {
        if k_r > 0.0 {
            0.5 * m * m / k_r
        } else {
            0.0
        }
    }
}

/// Analytic contact time t_c = pi / (omega0 sqrt(1 - zeta^2)) (s) and restitution coefficient
/// e = exp(-pi zeta / sqrt(1 - zeta^2)) of a linear spring–dashpot contact with reduced mass
/// `m_red` (kg), stiffness `kn` and damping `eta`. Returns None when overdamped (zeta >= 1).
/// The time step is chosen from it (docs/model.md §2.7).
pub fn contact_time(m_red: f64, kn: f64, eta: f64) -> Option<(f64, f64)> {
    let omega0 = (kn / m_red).sqrt();
    let zeta = eta / (2.0 * (m_red * kn).sqrt());
    if zeta >= 1.0 {
        return None;
    }
    let s = (1.0 - zeta * zeta).sqrt();
    Some((
        std::f64::consts::PI / (omega0 * s),
        libm::exp(-std::f64::consts::PI * zeta / s),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slider_starts_at_coulomb_limit_and_truncates_spring() {
        let law = ContactLaw {
            eta_t: 0.0,
            ..ContactLaw::default()
        };
        let delta_n = 1e-6; // |F_n| = 1e-2 N, limit 3e-3 N, spring slips at delta_t = 1e-5 m
        let rate_n = 0.0;
        let f_n = -law.kn * delta_n;
        let limit = law.mu * f_n.abs();
        let dt = 1e-8;
        let rate_t = 1.0; // 1e-8 m per step
        let mut dtan = 0.0;
        let mut first_slide = None;
        for step in 0..2000 {
            let p = law.pair(delta_n, rate_n, dtan, rate_t, rate_t * dt, None);
            if p.sliding {
                first_slide.get_or_insert(step);
                assert!((p.f_t.abs() - limit).abs() <= 1e-15);
                assert!((law.kt * p.delta_t.abs() - limit).abs() <= 1e-15);
                assert_eq!(p.f_t.signum(), -1.0);
            } else {
                assert!(p.f_t.abs() <= limit);
                assert!(first_slide.is_none(), "stuck again while still pushed");
            }
            dtan = p.delta_t;
        }
        // Sticking lasts until k_t delta_t exceeds mu |F_n|: delta_t = 1e-5 m = 1000 steps.
        let s = first_slide.expect("never slid");
        assert!((999..=1001).contains(&s), "slid at step {s}");
        // Reversing the motion: the truncated spring unloads elastically at once.
        let p = law.pair(delta_n, rate_n, dtan, -rate_t, -rate_t * dt, None);
        assert!(!p.sliding);
        assert!(p.f_t.abs() < limit);
    }

    /// The rolling spring integrates the relative rotation elastically (with its dashpot) up to
    /// the full mobilisation torque mu_r R_r |F_n|, is cut back to it there with the dashpot
    /// off, and unloads elastically as soon as the rotation reverses.
    #[test]
    fn rolling_spring_is_elastic_then_plastic_at_mu_r_r_fn() {
        let law = ContactLaw {
            rotation: true,
            rolling_friction: 0.1,
            ..ContactLaw::default()
        };
        let (r, m) = (120e-6, 1.8e-8);
        let coef = law.rolling_coefficients(r, r, m, m);
        let (k_r, c_r) = (coef.k_r, coef.c_r);
        let rr = 0.5 * r;
        assert!((coef.r_r - rr).abs() <= 1e-15 * rr);
        assert!((k_r - 2.25 * law.kn * 0.01 * rr * rr).abs() <= 1e-15 * k_r);
        let i_r = 0.5 * 1.4 * m * r * r;
        assert!((c_r - 0.3 * 2.0 * (i_r * k_r).sqrt()).abs() <= 1e-12 * c_r);
        let f_n = -1e-3;
        let limit = 0.1 * rr * 1e-3;
        let (rate, dphi) = (10.0, 1e-4);
        let mut spring = 0.0;
        let mut first_plastic = None;
        for step in 0..100 {
            let (torque, s) = law.rolling(spring, f_n, rate, dphi, &coef, None);
            if s.abs() < limit {
                assert!(first_plastic.is_none(), "elastic again while still turning");
                assert!((s - (spring - k_r * dphi)).abs() <= 1e-15 * limit);
                assert!((torque - (s - c_r * rate)).abs() <= 1e-15 * limit);
            } else {
                first_plastic.get_or_insert(step);
                assert_eq!(s, -limit);
                assert_eq!(torque, -limit, "the dashpot is off at the limit");
            }
            spring = s;
        }
        let n = first_plastic.expect("never reached the limit");
        assert_eq!(n, (limit / (k_r * dphi)).floor() as usize);
        let (_, back) = law.rolling(spring, f_n, -rate, -dphi, &coef, None);
        assert!(back.abs() < limit);
        assert_eq!(back, spring + k_r * dphi);
        // Without rolling friction there is no rolling torque.
        let free = ContactLaw {
            rotation: true,
            ..ContactLaw::default()
        };
        let coef = free.rolling_coefficients(r, r, m, m);
        assert_eq!((coef.k_r, coef.c_r), (0.0, 0.0));
        assert_eq!(free.rolling(0.0, f_n, rate, dphi, &coef, None), (0.0, 0.0));
    }

    #[test]
    fn normal_force_is_unclamped_by_default_and_clamped_on_request() {
        let law = ContactLaw::default();
        // Separating fast at a small overlap: the dashpot pulls.
        let f = law.pair(1e-9, -1.0, 0.0, 0.0, 1e-8, None).f_n;
        assert!(f > 0.0);
        let clamped = ContactLaw {
            clamp_normal: true,
            ..law
        };
        assert_eq!(clamped.pair(1e-9, -1.0, 0.0, 0.0, 1e-8, None).f_n, 0.0);
        assert_eq!(law.floor(1e-6, 0.0, None).0, -law.kn * 1e-6);
    }
}
