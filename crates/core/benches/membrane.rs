//! Criterion benchmark of one full membrane evaluation (bending, area, spectrin, actin) on the
//! paper mesh (9,648 nodes, 28,560 hinges, 19,104 triangles, 29,760 bonds), slightly perturbed:
//! serial, and on rayon pools of 1 and 2 threads (bitwise identical results); the column path with
//! each instruction set this CPU has, and the block path.

use axonjam_core::force::membrane::{Isa, MembraneEvaluator, MembraneForces, Method};
use axonjam_core::mesh::Mesh;
use axonjam_core::model::{AxonSpec, ForceParams};
use axonjam_core::DVec3;
use criterion::{criterion_group, criterion_main, Criterion};

fn perturbed_paper_mesh() -> Mesh {
    let mut m = Mesh::cylinder(&AxonSpec::paper());
    // Deterministic small perturbation (~2 % of an edge) so that no term is trivially zero.
    let mut s = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for r in &mut m.nodes {
        *r += DVec3::new(next(), next(), next()) * 0.0015;
    }
    m
}

fn bench_membrane(c: &mut Criterion) {
    let m = perturbed_paper_mesh();
    let p = ForceParams::paper();
    let mut out = MembraneForces::zeros(m.len());
    let mut serial = MembraneEvaluator::new(&m).with_parallel(false);
    c.bench_function("membrane forces, 9,648 nodes, serial", |b| {
        b.iter(|| serial.evaluate(&m, &p, &mut out))
    });
    for isa in Isa::available() {
        let mut ev = MembraneEvaluator::new(&m)
            .with_isa(isa)
            .with_parallel(false);
        c.bench_function(
            &format!("membrane forces, 9,648 nodes, serial, column path {isa:?}"),
            |b| b.iter(|| ev.evaluate(&m, &p, &mut out)),
        );
    }
    let mut blocks = MembraneEvaluator::new(&m)
        .with_method(Method::Blocks)
        .with_parallel(false);
    c.bench_function("membrane forces, 9,648 nodes, serial, block path", |b| {
        b.iter(|| blocks.evaluate(&m, &p, &mut out))
    });
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut ev = MembraneEvaluator::new(&m);
        c.bench_function(
            &format!("membrane forces, 9,648 nodes, rayon {threads} thread(s)"),
            |b| pool.install(|| b.iter(|| ev.evaluate(&m, &p, &mut out))),
        );
    }
}

criterion_group!(benches, bench_membrane);
criterion_main!(benches);
