//! `axonjam bench`: steps per second of the standard systems, one line each. Each system steps
//! inside a rayon pool of `--threads` threads (default all cores): the bead engine is serial, the
//! membrane of a deformable axon uses the pool. `--repeat N` runs each system N times and prints
//! the median and the best, the figures the README and the notes report. A second line gives the
//! distribution of the single steps' wall times over all runs (10th percentile, median, 90th,
//! longest): on a shared machine the rate is pulled down by steps that waited for the host (a
//! descheduled vCPU stalls every thread at the next join), and the percentiles show how much.

use anyhow::Result;
use axonjam_core::model::{AxonShape, Model, Protocol};
use axonjam_core::sim::Simulation;
use clap::Args;

struct System {
    name: &'static str,
    about: &'static str,
    model: Model,
}

fn systems() -> Vec<System> {
    let dense = Model::paper();
    let mut granular = Model::paper();
    granular.protocol.beads_per_mitochondrion = 1;
    let mut pearled = Model::paper();
    pearled.axon.shape = AxonShape::Pearled {
        amplitude: 0.3,
        wavelength: 3.8,
    };
    pearled.protocol.injection_disc_radius = Protocol::default_injection_disc_radius(
        &pearled.force,
        &pearled.axon,
        pearled.protocol.beads_per_mitochondrion,
    );
    let mut deformable = Model::paper();
    deformable.axon.deformable = true;
    deformable.run.membrane_interval = deformable.default_membrane_interval();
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
            name: "pearled-fixed",
            about: "dense-fixed in a fixed axon of two pearls, a = 0.3 (axon.shape = \"pearled\")",
            model: pearled,
        },
        System {
            name: "dense-deformable",
            about:
                "243 beads, N_chain = 5, deformable axon (9,648 moving nodes, moving every k steps)",
            model: deformable,
        },
    ]
}

/// `axonjam bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// Simulated seconds per system.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Only systems whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// Runs per system; with more than one, each line gives the median and the best (wall
    /// time on a shared machine varies from run to run).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Threads of the rayon pool the systems step in (0: all cores). The membrane of a
    /// deformable axon uses them; runs of a sweep get 1.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// The deformable axon's `run.membrane_interval_steps` (the nodes move every this many
    /// steps); default the configuration's default (13 at the paper's values).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub membrane_interval_steps: Option<u64>,
}

pub fn bench(args: &BenchArgs) -> Result<()> {
    let (seconds, only, repeat, threads) = (
        args.seconds,
        args.only.as_deref(),
        args.repeat as usize,
        args.threads,
    );
    // Inside a pool, as `axonjam run` steps: the loop runs on a rayon worker, so the per-step
    // parallel regions start from a worker instead of being injected from outside (which costs
    // a thread hand-off every step).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the thread pool: {e}"))?;
    let threads = pool.current_num_threads();
    for sys in systems() {
        if only.is_some_and(|o| !sys.name.contains(o)) {
            continue;
        }
        let mut model = sys.model;
        model.run.t_max = seconds;
        if let Some(k) = args.membrane_interval_steps {
            let (bound, term) = model.max_stable_membrane_step();
            if k as f64 * model.run.dt >= bound {
                anyhow::bail!(
                    "--membrane-interval-steps = {k}: k·dt = {} s must be below the membrane's \
                     stability bound {bound:.4} s set by {term}",
                    k as f64 * model.run.dt
                );
            }
            model.run.membrane_interval = k;
        }
        let mut rates = Vec::with_capacity(repeat);
        let mut step_times = Vec::new();
        let mut steps = 0;
        for _ in 0..repeat {
            let mut sim = match Simulation::new(model.clone()) {
                Ok(s) => s,
                Err(e) => {
                    if !crate::emit(&format!("{:<22} skipped: {e}", sys.name))? {
                        return Ok(());
                    }
                    break;
                }
            };
            let start = std::time::Instant::now();
            pool.install(|| -> Result<()> {
                while !sim.finished() {
                    let t = std::time::Instant::now();
                    sim.step().map_err(|e| anyhow::anyhow!("{e}"))?;
                    step_times.push(t.elapsed().as_secs_f64());
                }
                Ok(())
            })?;
            rates.push(sim.step as f64 / start.elapsed().as_secs_f64());
            steps = sim.step;
        }
        if rates.is_empty() {
            continue;
        }
        let line = if repeat == 1 {
            format!(
                "{:<22} {:>9.0} steps/s  ({steps} steps, first {seconds:.1} s simulated, {threads} thread(s); {})",
                sys.name, rates[0], sys.about
            )
        } else {
            let (median, best) = median_and_best(&mut rates);
            format!(
                "{:<22} {:>9.0} steps/s median, {best:.0} best of {repeat}  ({steps} steps, first {seconds:.1} s simulated, {threads} thread(s); {})",
                sys.name, median, sys.about
            )
        };
        if !crate::emit(&line)? {
            return Ok(());
        }
        if step_times.is_empty() {
            continue;
        }
        step_times.sort_by(f64::total_cmp);
        let us = |q: f64| 1e6 * percentile(&step_times, q);
        let spread = format!(
            "{:<22} per step: {:.1} µs at the 10th percentile, {:.1} median, {:.1} at the 90th, longest {:.1} ({} steps)",
            "",
            us(0.1),
            us(0.5),
            us(0.9),
            us(1.0),
            step_times.len()
        );
        if !crate::emit(&spread)? {
            return Ok(());
        }
    }
    Ok(())
}

/// The nearest-rank `q`-quantile of `sorted` (ascending, not empty): the smallest value with at
/// least a fraction `q` of the values at or below it.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// The median (mean of the middle two for an even count) and the largest value.
fn median_and_best(rates: &mut [f64]) -> (f64, f64) {
    rates.sort_by(f64::total_cmp);
    let n = rates.len();
    let median = if n % 2 == 1 {
        rates[n / 2]
    } else {
        0.5 * (rates[n / 2 - 1] + rates[n / 2])
    };
    (median, rates[n - 1])
}

#[cfg(test)]
mod tests {
    use super::{median_and_best, percentile};

    #[test]
    fn median_and_best_of_odd_and_even_counts() {
        assert_eq!(median_and_best(&mut [3.0, 1.0, 2.0]), (2.0, 3.0));
        assert_eq!(median_and_best(&mut [4.0, 1.0, 3.0, 2.0]), (2.5, 4.0));
        assert_eq!(median_and_best(&mut [7.0]), (7.0, 7.0));
    }

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.1), 1.0);
        assert_eq!(percentile(&v, 0.5), 5.0);
        assert_eq!(percentile(&v, 0.9), 9.0);
        assert_eq!(percentile(&v, 0.95), 10.0);
        assert_eq!(percentile(&v, 1.0), 10.0);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&[4.0], 0.5), 4.0);
    }
}
