use splash::config::Config;
use splash::dem::Simulation;
use splash::prep;
#[test]
#[ignore]
fn relax_full_bed() {
    let cfg = Config::default();
    let st = prep::generate(&cfg, cfg.bed.seed).unwrap();
    let mut sim = Simulation::new(cfg.sim_params(), st).unwrap();
    let stop = prep::relax(&mut sim, &cfg, None, |_| {});
    let sm = prep::summarize(&sim);
    eprintln!("{stop:?} {:?} steps {} t {}", sm, sim.steps, sim.t);
    let mut st = sim.state();
    let mut p = cfg.sim_params();
    p.law.eta_n = 0.0;
    p.law.eta_t = 0.0;
    p.law.eta_floor = 0.0;
    p.law.mu = 1e6;
    for spc in [20.0, 40.0] {
        p.dt = cfg.shortest_contact_time() / spc;
        let d = 240e-6;
        let m = cfg.mass(d);
        let v = 3.0;
        let th = 30f64.to_radians();
        let mut s2 = st.clone();
        s2.grains.push(
            0.01,
            sm.z_b + d,
            v * th.cos(),
            -v * th.sin(),
            cfg.material.gravity,
            d,
            m,
        );
        let mut sim = Simulation::new(p, s2).unwrap();
        let e0 = sim.energy();
        let einc = 0.5 * m * v * v;
        let mut maxdev: f64 = 0.0;
        for _ in 0..100_000 {
            sim.step();
            let e = sim.energy();
            maxdev = maxdev.max((e.mechanical() + e.dropped_tangential - e0.mechanical()).abs());
        }
        let e = sim.energy();
        eprintln!(
            "spc {spc}: max dev / E_inc = {:.3e}; dropped {:.3e}; ke {:.3e}",
            maxdev / einc,
            e.dropped_tangential / einc,
            e.kinetic / einc
        );
    }
    let _ = &mut st;
}
