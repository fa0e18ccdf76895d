//! `axonjam bench`: steps per second of the standard systems on one thread (membrane systems on
//! the threads rayon gives, i.e. all cores), one line each.

use anyhow::Result;
use axonjam_core::model::Model;
use axonjam_core::sim::Simulation;

struct System {
    name: &'static str,
    about: &'static str,
    model: Model,
}

fn systems() -> Vec<System> {
    let dense = Model::paper();
    let mut granular = Model::paper();
    granular.protocol.beads_per_mitochondrion = 1;
    let mut deformable = Model::paper();
    deformable.axon.deformable = true;
    vec![
        System {
            name: "dense-fixed",
            about: "243 beads, N_chain = 5, fixed axon, 9,648 wall nodes",
            model: dense,
        },
        System {
            name: "dense-fixed-granular",
            about: "243 beads, N_chain = 1, fixed axon",
            model: granular,
        },
        System {
            name: "dense-deformable",
            about: "243 beads, N_chain = 5, deformable axon (9,648 moving nodes)",
            model: deformable,
        },
    ]
}

pub fn bench(seconds: f64, only: Option<&str>) -> Result<()> {
    for sys in systems() {
        if only.is_some_and(|o| !sys.name.contains(o)) {
            continue;
        }
        let mut model = sys.model;
        model.run.t_max = seconds;
        let mut sim = match Simulation::new(model) {
            Ok(s) => s,
            Err(e) => {
                if !crate::emit(&format!("{:<22} skipped: {e}", sys.name))? {
                    return Ok(());
                }
                continue;
            }
        };
        // Inside a pool, as `axonjam run` steps: the loop runs on a rayon worker, so the
        // per-step parallel regions start from a worker instead of being injected from outside
        // (which costs a thread hand-off every step).
        let pool = rayon::ThreadPoolBuilder::new()
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start the thread pool: {e}"))?;
        let start = std::time::Instant::now();
        pool.install(|| -> Result<()> {
            while !sim.finished() {
                sim.step().map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            Ok(())
        })?;
        let wall = start.elapsed().as_secs_f64();
        let line = format!(
            "{:<22} {:>9.0} steps/s  ({} steps, first {:.1} s simulated; {})",
            sys.name,
            sim.step as f64 / wall,
            sim.step,
            seconds,
            sys.about
        );
        if !crate::emit(&line)? {
            return Ok(());
        }
    }
    Ok(())
}
