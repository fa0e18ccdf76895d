//! Criterion benchmarks of the engine's hot paths on the dense default (243 beads, N_chain = 5,
//! fixed axon with 9,648 nodes), in a jammed state (t = 3 s). `axonjam bench` gives whole-run
//! steps per second.

use axonjam_core::model::Model;
use axonjam_core::neighbor::VerletLists;
use axonjam_core::sim::{bead_forces, BeadForces, Simulation};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn jammed() -> Simulation {
    let mut sim = Simulation::new(Model::paper()).expect("default model");
    while sim.time < 3.0 {
        sim.step().expect("stable");
    }
    sim
}

fn bench_step(c: &mut Criterion) {
    let base = jammed();
    c.bench_function("step (dense default, jammed)", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |sim| {
                for _ in 0..100 {
                    sim.step().expect("stable");
                }
            },
            criterion::BatchSize::LargeInput,
        )
    });
    let sim = jammed();
    let mut out = BeadForces::default();
    c.bench_function("bead forces (all four terms, lists given)", |b| {
        b.iter(|| {
            black_box(bead_forces(
                &sim.model,
                &sim.mito,
                &sim.mesh.nodes,
                &sim.lists,
                &mut out,
                None,
            ))
        })
    });
    c.bench_function("list rebuild (bead pairs + bead-node)", |b| {
        let p = &sim.model.force;
        b.iter(|| {
            let mut lists = VerletLists::new(0.1, 0.04);
            lists.update(
                &sim.mito.pos,
                &sim.mesh.nodes,
                None,
                2.0 * p.r_m,
                p.wca_cutoff(),
            );
            black_box(lists.bead_nodes.pairs())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench_step
}
criterion_main!(benches);
