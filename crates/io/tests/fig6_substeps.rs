//! Fig 6's run p003-r00 (configs/paper/fig6.toml: N_chain = 5, k_fission = 10 1/s, replicate 0),
//! built exactly as the sweep builds it but with the nodes moving every step
//! (`run.membrane_interval_steps = 1`), used to stop at step 6155 (t = 6.155 s) with "a
//! displacement larger than r_m in one step in the wca force on bead 160". Step 6155 is now
//! retried in sub-steps and the run goes on; no earlier step needs a retry, so everything before
//! it is the trajectory of a run without sub-stepping.
//!
//! Step 6155 needs sub-steps of dt/16. A deformable run of 6.2 s simulated: ~7 s in release and
//! ~27 s in the test profile (2 busy cores), so it is ignored in CI. Run it with
//! `cargo test --release -p axonjam-io --test fig6_substeps -- --ignored`.

use axonjam_core::sim::Simulation;
use axonjam_io::sweep::{run_config, SweepSpec};
use std::path::Path;

#[test]
#[ignore = "a 6.2 s deformable run; see the module docs"]
fn fig6_p003_r00_passes_6_155_s_with_sub_steps() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper/fig6.toml");
    let plan = SweepSpec::load(&file)
        .and_then(|s| s.expand())
        .unwrap_or_else(|e| panic!("{}", e.message()));
    let run = plan
        .runs
        .iter()
        .find(|r| r.dir == "runs/p003-r00")
        .expect("fig6 has run p003-r00");
    assert_eq!(run.seed, 9163764708235751583);
    let mut model = run_config(run)
        .and_then(|c| c.to_model())
        .unwrap_or_else(|e| panic!("{}", e.message()));
    // The plain step (nodes moving every step), whose trajectory reaches step 6155.
    model.run.membrane_interval = 1;
    assert!(model.axon.deformable);
    let mut sim = Simulation::new(model).unwrap();
    while sim.step < 6200 {
        sim.step()
            .unwrap_or_else(|e| panic!("{e} (after {} retried steps)", sim.counters.retried_steps));
        let expected = u64::from(sim.step >= 6155);
        if sim.step <= 6155 {
            assert_eq!(
                sim.counters.retried_steps, expected,
                "retries at step {}",
                sim.step
            );
        }
    }
    let c = sim.counters;
    println!(
        "t = {:.3} s: {} retried steps, {} sub-steps, finest dt/2^{}",
        sim.time, c.retried_steps, c.substeps, c.max_substep_halvings
    );
    assert!(sim.time > 6.155);
    assert!(sim.mito.pos.iter().all(|p| p.is_finite()));
    assert!(sim.mesh.nodes.iter().all(|p| p.is_finite()));
}
