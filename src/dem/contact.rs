//! The force law of docs/model.md §2, in one place: a linear Kelvin–Voigt normal spring–dashpot, a
//! tangential spring–dashpot with a Coulomb slider that truncates the spring, and the floor
//! contact (normal force only, its own damping). Swapping the law (a Hertz law, say) means
//! replacing this file; nothing else computes a contact force.
//!
//! Sign conventions: n points from grain i to grain j, t = (-n_z, n_x); overlap
//! delta_n = (d_i + d_j)/2 - |r_j - r_i| > 0; rates delta_n' = (v_i - v_j).n and
//! delta_t' = (v_i - v_j).t. The returned forces act on i along n and t; j receives the opposite.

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
        }
    }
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
