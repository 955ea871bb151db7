use splash::config::Config;
use splash::dem::Simulation;
use splash::prep;
#[test]
#[ignore]
fn relax_full_bed() {
    let cfg = Config::default();
    let st = prep::generate(&cfg, cfg.bed.seed).unwrap();
    let mut sim = Simulation::new(cfg.sim_params(), st).unwrap();
    let t0 = std::time::Instant::now();
    let stop = prep::relax(&mut sim, &cfg, None, |s| {
        if s.steps % 50_000 == 0 {
            let sm = prep::summarize(s);
            eprintln!("t={:.4} steps={} vmax={:.3e} ke={:.3e} zb={:.4e} free={} ffw={:.5} c={} fc={} {:.1}s", s.t, s.steps, sm.max_speed, sm.kinetic_energy, sm.z_b, sm.free_grains, sm.floor_force_over_weight, sm.contacts, sm.floor_contacts, t0.elapsed().as_secs_f64());
        }
    });
    let sm = prep::summarize(&sim);
    eprintln!("{stop:?} {:?} steps {} t {}", sm, sim.steps, sim.t);
    for _ in 0..40 {
        sim.run(10_000);
        let sm = prep::summarize(&sim);
        eprintln!(
            "t={:.4} vmax={:.3e} ffw={:.6}",
            sim.t, sm.max_speed, sm.floor_force_over_weight
        );
    }
}
