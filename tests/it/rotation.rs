//! The rotation option proven part by part on collisions with analytic or independently
//! integrated answers (docs/model.md §2, "Rotation"): a sliding collision's impulses and spins,
//! a sticking collision's tangential oscillator with the rotational effective mass, the angular
//! momentum of an isolated pair, and a grain rolling off a fixed grain. Gravity is off except in
//! the roll-off; every run is two grains.

use splash::config::Config;
use splash::dem::{contact_time, BedState, Floor, Grains, SimParams, Simulation};

const D: f64 = 240e-6;

/// The paper's parameters with rotation on, no gravity, and the time step of the pair's own
/// contact (t_c / 20 of two `D` grains, as the study's step is of its smallest pair).
fn params(cfg: &Config) -> SimParams {
    let mut p = cfg.sim_params();
    p.gravity = 0.0;
    p.law.rotation = true;
    p
}

/// A two-grain simulation: grain 0 at `a` with velocity `va`, grain 1 at `b` with `vb`, both of
/// diameter `d0`, `d1`, no floor.
fn pair(cfg: &Config, p: SimParams, d: [f64; 2], r: [[f64; 2]; 2], v: [[f64; 2]; 2]) -> Simulation {
    let mut g = Grains::default();
    for k in 0..2 {
        g.push(
            r[k][0],
            r[k][1],
            v[k][0],
            v[k][1],
            p.gravity,
            d[k],
            cfg.mass(d[k]),
        );
    }
    let state = BedState {
        grains: g,
        floor: Floor {
            x: vec![],
            d: cfg.box_.floor_diameter,
        },
        contacts: vec![],
        floor_contacts: vec![],
        t: 0.0,
        steps: 0,
    };
    Simulation::new(p, state).unwrap()
}

/// The unit normal from grain 0 to grain 1 and the centre distance.
fn normal(sim: &Simulation) -> ([f64; 2], f64) {
    let g = &sim.grains;
    let (dx, dz) = (g.x[1] - g.x[0], g.z[1] - g.z[0]);
    let r = dx.hypot(dz);
    ([dx / r, dz / r], r)
}

/// The force (N) and torque (N m) grain `i` received in the last step, read back from its
/// accelerations (F = m a, tau = I dw/dt).
fn load(sim: &Simulation, i: usize) -> ([f64; 2], f64) {
    let g = &sim.grains;
    ([g.m[i] * g.ax[i], g.m[i] * g.az[i]], g.inertia(i) * g.aw[i])
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * b.abs().max(1e-300),
        "{what}: {a:e} against {b:e} (relative {:.2e}, tolerance {tol:e})",
        (a - b).abs() / b.abs()
    );
}

/// What a sliding collision did: the run's own sums and the velocities and spins after it.
struct Sliding {
    /// Sum over the steps in contact of F_t dt and of mu |F_n| dt on grain 0 (N s).
    impulse_t: f64,
    mu_impulse_n: f64,
    /// Sum over every step of b F_t dt / I per grain (rad/s): the spin change the torques give.
    spin_from_torques: [f64; 2],
    /// The largest departure of a step's torque from b F_t, relative to b |F|.
    worst_torque: f64,
    /// The normal at mid-contact, the velocities and spins after the collision.
    n_mid: [f64; 2],
    v_after: [[f64; 2]; 2],
    w_after: [f64; 2],
}

/// Grain 0 strikes grain 1 (held fixed when `held`) with normal speed `vn` and tangential speed
/// `vt` relative to it, in the frame where grain 1 lies straight below.
fn sliding(cfg: &Config, p: SimParams, held: bool, vn: f64, vt: f64) -> Sliding {
    let dt = p.dt;
    let (x0, z0) = (0.0125, 0.003);
    let gap = vn * dt * 10.3;
    let v = if held {
        [[vt, -vn], [0.0, 0.0]]
    } else {
        [[0.5 * vt, -0.5 * vn], [-0.5 * vt, 0.5 * vn]]
    };
    let mut sim = pair(cfg, p, [D, D], [[x0, z0 + D + gap], [x0, z0]], v);
    if held {
        sim.hold(1);
    }
    let mu = p.law.mu;
    let inertia = [sim.grains.inertia(0), sim.grains.inertia(1)];
    let (mut impulse_t, mut mu_impulse_n) = (0.0, 0.0);
    let mut spin = [0.0; 2];
    let mut worst: f64 = 0.0;
    let (mut first_n, mut last_n) = (None, [0.0; 2]);
    let mut touched = false;
    for _ in 0..2000 {
        sim.step();
        let (n, r) = normal(&sim);
        let delta = D - r;
        let in_contact = !sim.contacts().is_empty();
        for (i, sign) in [(0usize, 1.0), (1usize, -1.0)] {
            // Each grain's own normal (towards the other) and tangent t = (-n_z, n_x).
            let (nx, nz) = (sign * n[0], sign * n[1]);
            let (f, tau) = load(&sim, i);
            let f_t = -f[0] * nz + f[1] * nx;
            let f_n = f[0] * nx + f[1] * nz;
            let b = 0.5 * D - 0.5 * delta;
            if !(held && i == 1) {
                spin[i] += b * f_t * dt / inertia[i];
                // Relative to the whole force: the projection of a normal force on t is
                // rounding, not a tangential force.
                let size = b * f[0].hypot(f[1]);
                if size > 0.0 {
                    worst = worst.max((tau - b * f_t).abs() / size);
                }
            }
            if i == 0 && in_contact {
                impulse_t += f_t.abs() * dt;
                mu_impulse_n += mu * f_n.abs() * dt;
            }
        }
        if in_contact {
            touched = true;
            first_n.get_or_insert(n);
            last_n = n;
        } else if touched {
            // The kick of the next step completes the opening step's (velocity Verlet).
            sim.step();
            break;
        }
    }
    assert!(touched, "the grains never touched");
    let f = first_n.unwrap();
    let (mx, mz) = (f[0] + last_n[0], f[1] + last_n[1]);
    let m = mx.hypot(mz);
    let g = &sim.grains;
    Sliding {
        impulse_t,
        mu_impulse_n,
        spin_from_torques: spin,
        worst_torque: worst,
        n_mid: [mx / m, mz / m],
        v_after: [[g.vx[0], g.vz[0]], [g.vx[1], g.vz[1]]],
        w_after: [g.w[0], g.w[1]],
    }
}

/// Grain 0's velocity change in the frame of the mid-contact normal n (from 0 to 1, pointing
/// down) and its tangent t = (-n_z, n_x) (along +x): (along -n, along -t), the directions of the
/// normal impulse and of friction on a grain sliding along +x. The frame of the mid-contact
/// normal, not of the first, because the grain slides across the curved surface of the other
/// while they touch (the normal turns by v_t t_c / d).
fn velocity_change(s: &Sliding, v_in: [f64; 2]) -> (f64, f64) {
    let [nx, nz] = s.n_mid;
    let (tx, tz) = (-nz, nx);
    let dv = [s.v_after[0][0] - v_in[0], s.v_after[0][1] - v_in[1]];
    (-(dv[0] * nx + dv[1] * nz), -(dv[0] * tx + dv[1] * tz))
}

/// A steep tangential approach slides throughout, on a fixed grain and between two free ones.
/// With the published law the run's tangential impulse is its own mu sum |F_n| dt, every
/// torque is b F_t and the spins change by sum b F_t dt / I, to 1e-9. Its unclamped dashpot
/// pulls at the end of a contact, where friction still acts (mu |F_n|), so the tangential
/// impulse exceeds mu times the net normal impulse (by 3 % here); with the clamped normal force
/// the velocities and spins after the collision are the rigid-body impulse solution's within
/// 1 %: J_t = mu J_n, dv_t = J_t / m, dw = r J_t / I for both grains, with J_n that of the same
/// head-on collision, which friction does not change.
#[test]
fn a_sliding_collision_follows_coulomb_and_the_rigid_body_impulses() {
    let cfg = Config::default();
    // Slow, so that the grain's slide across the other's curved surface during the contact
    // (a centripetal v_t^2 / d against the contact's own accelerations) changes the normal
    // impulse by under 0.3 %, and steep enough (v_t / v_n = 3.5) to slide throughout.
    let (vn, vt) = (0.02, 0.07);
    let m = cfg.mass(D);
    let inertia = 0.1 * m * D * D;
    for held in [true, false] {
        let v_in = if held {
            [vt, -vn]
        } else {
            [0.5 * vt, -0.5 * vn]
        };
        for clamp in [false, true] {
            let mut p = params(&cfg);
            p.law.clamp_normal = clamp;
            let s = sliding(&cfg, p, held, vn, vt);
            close(
                s.impulse_t,
                s.mu_impulse_n,
                1e-9,
                "tangential impulse vs mu sum |F_n| dt",
            );
            assert!(
                s.worst_torque <= 1e-9,
                "a torque differs from b F_t by {:e}",
                s.worst_torque
            );
            for i in 0..if held { 1 } else { 2 } {
                close(
                    s.w_after[i],
                    s.spin_from_torques[i],
                    1e-9,
                    "spin vs sum b F_t dt / I",
                );
            }
            if !clamp {
                continue;
            }
            let head_on = sliding(&cfg, p, held, vn, 0.0);
            let j_n = m * velocity_change(&head_on, [0.0, v_in[1]]).0;
            let j_t = p.law.mu * j_n;
            let dw = 0.5 * D * j_t / inertia;
            let (dv_n, dv_t) = velocity_change(&s, v_in);
            for i in 0..if held { 1 } else { 2 } {
                // Friction opposes grain 0's slide along +x: both grains turn clockwise.
                close(s.w_after[i], -dw, 0.01, "spin after the collision");
            }
            close(dv_n, j_n / m, 0.01, "normal velocity change");
            close(dv_t, j_t / m, 0.01, "tangential velocity change");
            eprintln!(
                "held = {held}: head-on normal impulse {:.5} m/s of velocity; w after {:.2} \
                 rad/s (rigid body {:.2}); velocity change along -t {dv_t:.6} m/s ({:.6}), along \
                 -n {dv_n:.6} m/s ({:.6})",
                j_n / m,
                s.w_after[0],
                -dw,
                j_t / m,
                j_n / m
            );
        }
    }
}

/// The tangential velocity of the contact point after a collision over that before, for a
/// linear spring–dashpot oscillator of mass `m_t`, stiffness `kt` and damping `eta` started at
/// zero elongation and run for the contact time `tc`: x'(tc) / x'(0), over- or underdamped.
fn tangential_restitution(m_t: f64, kt: f64, eta: f64, tc: f64) -> f64 {
    let w0 = (kt / m_t).sqrt();
    let z = eta / (2.0 * (m_t * kt).sqrt());
    let decay = (-z * w0 * tc).exp();
    if z < 1.0 {
        let wd = w0 * (1.0 - z * z).sqrt();
        decay * ((wd * tc).cos() - z / (1.0 - z * z).sqrt() * (wd * tc).sin())
    } else {
        let wd = w0 * (z * z - 1.0).sqrt();
        decay * ((wd * tc).cosh() - z / (z * z - 1.0).sqrt() * (wd * tc).sinh())
    }
}

/// With mu = 100 the contact sticks: its tangential motion is the linear spring–dashpot of
/// stiffness k_t, damping eta_t and effective mass m_t = (1/m_i + 1/m_j + b_i^2/I_i +
/// b_j^2/I_j)^-1 (2/7 of the reduced mass for equal spheres with rotation, the reduced mass
/// without). The contact point's tangential velocity after the collision over that before is
/// that oscillator's after the normal contact time, within 1 % of the incoming velocity: with
/// the paper's eta_t (overdamped once grains spin, damping ratio 1.14; 0.61 without rotation)
/// and with eta_t / 4 (underdamped with rotation, 0.29).
#[test]
fn a_sticking_collision_is_the_tangential_oscillator_of_the_effective_mass() {
    let cfg = Config::default();
    let m = cfg.mass(D);
    let m_red = 0.5 * m;
    let (vn, vt) = (0.1, 0.1);
    for (rotation, eta_scale) in [(true, 1.0), (true, 0.25), (false, 1.0)] {
        let mut p = params(&cfg);
        p.law.rotation = rotation;
        p.law.mu = 100.0;
        p.law.eta_t *= eta_scale;
        let dt = p.dt;
        let gap = vn * dt * 10.6;
        let mut sim = pair(
            &cfg,
            p,
            [D, D],
            [[0.0125, 0.003 + D + gap], [0.0125, 0.003]],
            [[0.5 * vt, -0.5 * vn], [-0.5 * vt, 0.5 * vn]],
        );
        let contact_point_slip = |sim: &Simulation| {
            // (v_0 - v_1).t + r (w_0 + w_1), t = (-n_z, n_x) with n from 0 to 1.
            let g = &sim.grains;
            let (n, _) = normal(sim);
            let (tx, tz) = (-n[1], n[0]);
            (g.vx[0] - g.vx[1]) * tx + (g.vz[0] - g.vz[1]) * tz + 0.5 * D * (g.w[0] + g.w[1])
        };
        let before = contact_point_slip(&sim);
        let mut touched = false;
        for _ in 0..2000 {
            sim.step();
            let c = !sim.contacts().is_empty();
            touched |= c;
            if touched && !c {
                sim.step();
                break;
            }
        }
        assert!(touched);
        let after = contact_point_slip(&sim);
        let m_t = if rotation {
            1.0 / (2.0 / m + 2.0 * (0.25 * D * D) / (0.1 * m * D * D))
        } else {
            m_red
        };
        let tc = contact_time(m_red, p.law.kn, p.law.eta_n).unwrap().0;
        let e_t = tangential_restitution(m_t, p.law.kt, p.law.eta_t, tc);
        let zeta = p.law.eta_t / (2.0 * (m_t * p.law.kt).sqrt());
        eprintln!(
            "rotation = {rotation}, eta_t = {:.1e}: damping ratio {zeta:.2}; tangential \
             restitution {:.4} (analytic {e_t:.4})",
            p.law.eta_t,
            after / before
        );
        assert!(
            (after / before - e_t).abs() <= 0.01,
            "rotation = {rotation}, eta_t = {:e}: tangential restitution {} against the \
             oscillator's {e_t}",
            p.law.eta_t,
            after / before
        );
    }
}

/// Angular momentum about a fixed point (orbital m r x v plus spin I w, counter-clockwise
/// positive) of the two grains.
fn angular_momentum(sim: &Simulation, about: [f64; 2]) -> f64 {
    let g = &sim.grains;
    (0..2)
        .map(|i| {
            g.m[i] * ((g.x[i] - about[0]) * g.vz[i] - (g.z[i] - about[1]) * g.vx[i])
                + g.inertia(i) * g.w[i]
        })
        .sum()
}

/// An isolated pair of unequal grains in a glancing frictional collision (sliding, then
/// sticking) conserves its angular momentum, orbital plus spin, to rounding, while the spins
/// carry a good part of it away from the orbit.
#[test]
fn an_isolated_pair_conserves_angular_momentum() {
    let cfg = Config::default();
    let p = params(&cfg);
    let (d0, d1) = (200e-6, 280e-6);
    let s = 0.5 * (d0 + d1);
    let dt = p.dt;
    let about = [0.0125, 0.003];
    let mut sim = pair(
        &cfg,
        p,
        [d0, d1],
        [
            [about[0] - 0.4 * s, about[1] + 0.92 * s + 20.0 * dt],
            [about[0], about[1]],
        ],
        [[0.6, -0.4], [-0.1, 0.2]],
    );
    let l0 = angular_momentum(&sim, about);
    let scale = cfg.mass(d1) * s * 1.0;
    let (mut worst, mut spin_share): (f64, f64) = (0.0, 0.0);
    let mut touched = false;
    for _ in 0..5000 {
        sim.step();
        worst = worst.max((angular_momentum(&sim, about) - l0).abs());
        let g = &sim.grains;
        spin_share = spin_share.max((g.inertia(0) * g.w[0]).abs() / scale);
        let c = !sim.contacts().is_empty();
        touched |= c;
        if touched && !c {
            break;
        }
    }
    assert!(touched);
    eprintln!(
        "max |L(t) - L(0)| = {:.2e} of m s v; spin angular momentum up to {spin_share:.3} of it",
        worst / scale
    );
    assert!(spin_share > 0.01, "the collision hardly spun the grains");
    assert!(
        worst <= 1e-12 * scale,
        "angular momentum changed by {:e} of m s v",
        worst / scale
    );
}

/// The angle from the vertical (degrees) at which a grain of diameter `d` released at rest at
/// `theta0` (rad) on top of a fixed grain of its size leaves it, by an independent integration
/// of the rigid-body problem (RK4, centre distance d, I = (2/5) m r^2): it rolls without
/// slipping while the friction it needs, |F| = I R theta'' / r^2, is within mu N, then slides
/// with F = -mu N; it leaves where N = m g cos(theta) - m R theta'^2 falls to zero.
fn roll_off_reference(mu: f64, theta0: f64, g: f64, d: f64) -> f64 {
    let (big_r, r) = (d, 0.5 * d);
    // Per unit mass: I/m = 0.4 r^2.
    let i_m = 0.4 * r * r;
    let mut s = [theta0, 0.0, 0.0]; // theta, theta', w (counter-clockwise)
    let mut sliding = false;
    let h = 1e-7;
    let normal = |s: &[f64; 3]| g * s[0].cos() - big_r * s[1] * s[1];
    let rhs = |s: &[f64; 3], sliding: bool| -> [f64; 3] {
        if !sliding {
            let acc = g * s[0].sin() / (big_r * (1.0 + i_m / (r * r)));
            [s[1], acc, -big_r * acc / r]
        } else {
            let f = -mu * normal(s).max(0.0);
            [s[1], (g * s[0].sin() + f) / big_r, r * f / i_m]
        }
    };
    loop {
        let n = normal(&s);
        if n <= 0.0 {
            return s[0].to_degrees();
        }
        if !sliding {
            let acc = g * s[0].sin() / (big_r * (1.0 + i_m / (r * r)));
            let need = i_m * big_r * acc / (r * r);
            if need > mu * n {
                sliding = true;
            }
        }
        let k1 = rhs(&s, sliding);
        let step = |s: &[f64; 3], k: &[f64; 3], f: f64| {
            [
                s[0] + f * h * k[0],
                s[1] + f * h * k[1],
                s[2] + f * h * k[2],
            ]
        };
        let k2 = rhs(&step(&s, &k1, 0.5), sliding);
        let k3 = rhs(&step(&s, &k2, 0.5), sliding);
        let k4 = rhs(&step(&s, &k3, 1.0), sliding);
        for q in 0..3 {
            s[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
        }
    }
}

/// A grain released at rest 2 degrees off the top of a fixed grain of its size (held by
/// `Simulation::hold`, friction and torque included) leaves it at the angle of the rigid-body
/// integration for the same mu, within 1 degree: from 48.19 degrees (cos = 2/3) at mu = 0 to
/// near the no-slip 53.97 degrees (cos = 10/17) at mu = 100.
#[test]
fn a_grain_rolls_off_a_fixed_grain_at_the_rigid_body_angle() {
    let cfg = Config::default();
    let theta0 = 2f64.to_radians();
    for mu in [0.0, 0.3, 1.0, 100.0] {
        let mut p = params(&cfg);
        p.gravity = cfg.material.gravity;
        p.law.mu = mu;
        let (x0, z0) = (0.0125, 0.003);
        let mut sim = pair(
            &cfg,
            p,
            [D, D],
            [[x0 + D * theta0.sin(), z0 + D * theta0.cos()], [x0, z0]],
            [[0.0, 0.0], [0.0, 0.0]],
        );
        sim.hold(1);
        let mut left = None;
        for _ in 0..2_000_000 {
            sim.step();
            if sim.contacts().is_empty() && sim.steps > 100 {
                let g = &sim.grains;
                left = Some((g.x[0] - x0).atan2(g.z[0] - z0).to_degrees());
                break;
            }
        }
        let got = left.expect("the grain never left");
        let want = roll_off_reference(mu, theta0, p.gravity, D);
        eprintln!("mu = {mu}: leaves at {got:.2} degrees (rigid body {want:.2})");
        assert!(
            (got - want).abs() <= 1.0,
            "mu = {mu}: left at {got:.2} degrees, the rigid-body integration at {want:.2}"
        );
    }
}

/// The reference integration itself against the closed forms: cos = 2/3 without friction and
/// cos = 10/17 when rolling without slipping to the end (approached as mu grows).
#[test]
fn the_roll_off_reference_meets_its_closed_forms() {
    let theta0 = 1e-3;
    let frictionless = roll_off_reference(0.0, theta0, 9.81, D);
    assert!((frictionless - (2f64 / 3.0).acos().to_degrees()).abs() < 0.05);
    let sticky = roll_off_reference(1e6, theta0, 9.81, D);
    assert!((sticky - (10f64 / 17.0).acos().to_degrees()).abs() < 0.05);
}

/// Rolling resistance (docs/model.md §2.10): a grain set spinning at 50 rad/s on top of a fixed
/// grain of its size (mu = 100, so the contact sticks and the grain rolls) comes to rest on top
/// with mu_r = 0.5, its rolling spring holding it without chattering: after 50 ms its kinetic
/// energy stays under 1e-6 of the initial, over the last 10 ms as at the end. Without rolling
/// resistance the same grain rolls off.
#[test]
fn rolling_resistance_brings_a_rolling_grain_to_rest() {
    let cfg = Config::default();
    for mu_r in [0.5, 0.0] {
        let mut p = params(&cfg);
        p.gravity = cfg.material.gravity;
        p.law.mu = 100.0;
        p.law.rolling_friction = mu_r;
        let (x0, z0) = (0.0125, 0.003);
        let mut g = Grains::default();
        g.push(x0, z0 + D, 0.0, 0.0, p.gravity, D, cfg.mass(D));
        g.push(x0, z0, 0.0, 0.0, p.gravity, D, cfg.mass(D));
        g.w[0] = -50.0;
        let mut sim = Simulation::new(
            p,
            BedState {
                grains: g,
                floor: Floor {
                    x: vec![],
                    d: cfg.box_.floor_diameter,
                },
                contacts: vec![],
                floor_contacts: vec![],
                t: 0.0,
                steps: 0,
            },
        )
        .unwrap();
        sim.hold(1);
        let ke = |sim: &Simulation| {
            let g = &sim.grains;
            0.5 * g.m[0] * (g.vx[0] * g.vx[0] + g.vz[0] * g.vz[0])
                + 0.5 * g.inertia(0) * g.w[0] * g.w[0]
        };
        let e0 = ke(&sim);
        let steps = (0.05 / p.dt) as u64;
        let mut late_max: f64 = 0.0;
        let mut left = false;
        for k in 0..steps {
            sim.step();
            if k > 100 && sim.contacts().is_empty() {
                left = true;
                break;
            }
            if k >= steps - steps / 5 {
                late_max = late_max.max(ke(&sim));
            }
        }
        let angle = (sim.grains.x[0] - x0)
            .atan2(sim.grains.z[0] - z0)
            .to_degrees();
        eprintln!(
            "mu_r = {mu_r}: left {left}, at {angle:.2} degrees, kinetic energy over the last 10 \
             ms up to {:.2e} of the initial",
            late_max / e0
        );
        if mu_r > 0.0 {
            assert!(!left, "mu_r = {mu_r}: the grain rolled off");
            assert!(
                late_max <= 1e-6 * e0,
                "kinetic energy over the last 10 ms up to {:e} of the initial",
                late_max / e0
            );
        } else {
            assert!(left, "without rolling resistance the grain stayed on top");
        }
    }
}
