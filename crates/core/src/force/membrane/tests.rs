//! Tests of the membrane evaluation through its public interface: both paths against each other
//! and the scatter loops, bits across thread counts and instruction sets, gradients, and the
//! rest states.

use super::test_meshes::{perturbed_cylinder, perturbed_paper_mesh, perturbed_ring_cylinder};
use super::*;
use crate::force::testing::{assert_gradient, random_points};
use crate::force::{area, bond};
use crate::mesh::{Mesh, MeshBond};
use crate::model::{AxonSpec, ForceParams};
use glam::DVec3;
use proptest::prelude::*;

fn unit_params() -> ForceParams {
    ForceParams {
        k_b: 1.0,
        k_ae: 1.0,
        k_s: 1.0,
        k_a: 3.0,
        ..ForceParams::paper()
    }
}

fn eval(m: &Mesh, p: &ForceParams) -> MembraneForces {
    MembraneEvaluator::new(m).compute(m, p)
}

fn eval_blocks(m: &Mesh, p: &ForceParams) -> MembraneForces {
    MembraneEvaluator::new(m)
        .with_method(Method::Blocks)
        .compute(m, p)
}

/// Every bit of a result: forces, energies and area (PartialEq on f64 would accept
/// −0.0 == 0.0).
fn bits(f: &MembraneForces) -> Vec<u64> {
    [&f.bending, &f.area, &f.spectrin, &f.actin]
        .iter()
        .flat_map(|v| v.iter().flat_map(|x| x.to_array()))
        .chain([
            f.energy.bending,
            f.energy.area,
            f.energy.spectrin,
            f.energy.actin,
            f.total_area,
        ])
        .map(f64::to_bits)
        .collect()
}

#[test]
fn the_cylinder_takes_the_column_path_and_other_meshes_the_blocks() {
    let m = perturbed_paper_mesh(true);
    assert_eq!(MembraneEvaluator::new(&m).method(), Method::Columns);
    assert_eq!(
        MembraneEvaluator::new(&m)
            .with_method(Method::Blocks)
            .method(),
        Method::Blocks
    );
    // One triangle fewer: its type no longer fills its ring.
    let mut broken = m.clone();
    broken.triangles.pop();
    assert_eq!(MembraneEvaluator::new(&broken).method(), Method::Blocks);
    // Nodes numbered across rings (swap two nodes of different rings everywhere).
    let mut shuffled = m.clone();
    let (a, b) = (5u32, 5000u32);
    let swap = |i: u32| {
        if i == a {
            b
        } else if i == b {
            a
        } else {
            i
        }
    };
    shuffled.nodes.swap(a as usize, b as usize);
    for t in &mut shuffled.triangles {
        *t = t.map(swap);
    }
    for h in &mut shuffled.hinges {
        (h.i, h.j, h.k, h.l) = (swap(h.i), swap(h.j), swap(h.k), swap(h.l));
    }
    for bd in shuffled
        .spectrin
        .iter_mut()
        .chain(shuffled.actin.iter_mut())
    {
        (bd.i, bd.j) = (swap(bd.i), swap(bd.j));
    }
    assert_eq!(MembraneEvaluator::new(&shuffled).method(), Method::Blocks);
    // ... and the block path still gives that mesh the same forces, renumbered.
    let p = ForceParams::paper();
    let (f, g) = (eval(&m, &p), eval(&shuffled, &p));
    let scale = f.bending.iter().map(|x| x.length()).fold(0.0, f64::max);
    for i in 0..m.len() as u32 {
        let d = f.bending[i as usize] - g.bending[swap(i) as usize];
        assert!(d.length() <= 1e-12 * scale);
    }
}
#[test]
fn column_path_agrees_with_the_block_path() {
    let p = ForceParams::paper();
    let mut small = perturbed_cylinder(5, 0.05, true);
    small.area0 *= 1.05;
    let mut paper = perturbed_paper_mesh(true);
    paper.area0 *= 0.97;
    let padded = [
        perturbed_ring_cylinder(12, 3),
        perturbed_ring_cylinder(20, 4),
    ];
    for m in [small, paper].into_iter().chain(padded) {
        let ev = MembraneEvaluator::new(&m);
        assert_eq!(ev.method(), Method::Columns);
        let (c, b) = (eval(&m, &p), eval_blocks(&m, &p));
        for (name, x, y) in [
            ("bending", &c.bending, &b.bending),
            ("area", &c.area, &b.area),
            ("spectrin", &c.spectrin, &b.spectrin),
            ("actin", &c.actin, &b.actin),
        ] {
            let scale = y.iter().map(|v| v.length()).fold(0.0, f64::max);
            assert!(scale > 0.0, "{name}: no force");
            for (u, v) in x.iter().zip(y) {
                assert!((*u - *v).length() <= 1e-12 * scale, "{name}: {u} vs {v}");
            }
        }
        for (name, x, y) in [
            ("bending", c.energy.bending, b.energy.bending),
            ("area", c.energy.area, b.energy.area),
            ("spectrin", c.energy.spectrin, b.energy.spectrin),
            ("actin", c.energy.actin, b.energy.actin),
            ("total area", c.total_area, b.total_area),
        ] {
            assert!((x - y).abs() <= 1e-12 * y.abs(), "{name}: {x} vs {y}");
        }
    }
}

/// The instruction sets this CPU runs, for a bit-identity test: names them, and the ones it
/// cannot cover because the CPU lacks them, on stderr directly (so the line shows in `cargo
/// test`'s output even when the test passes).
fn isas_covered_by(test: &str) -> Vec<Isa> {
    use std::io::Write;
    let covered = Isa::available();
    let skipped: Vec<Isa> = Isa::ALL
        .into_iter()
        .filter(|i| !covered.contains(i))
        .collect();
    let _ = writeln!(
        std::io::stderr(),
        "{test}: covers {covered:?}; skipped because this CPU lacks them: {}",
        if skipped.is_empty() {
            "none".to_string()
        } else {
            format!("{skipped:?}")
        }
    );
    covered
}

#[test]
fn column_path_gives_the_same_bits_with_every_instruction_set() {
    let m = perturbed_paper_mesh(true);
    let p = ForceParams::paper();
    let reference = MembraneEvaluator::new(&m)
        .with_isa(Isa::Baseline)
        .with_parallel(false)
        .compute(&m, &p);
    for isa in isas_covered_by("column_path_gives_the_same_bits_with_every_instruction_set") {
        let f = MembraneEvaluator::new(&m)
            .with_isa(isa)
            .with_parallel(false)
            .compute(&m, &p);
        assert!(
            bits(&f) == bits(&reference),
            "{isa:?} differs from the baseline"
        );
    }
}

/// The bits of a step evaluation: both sums, the factor, energies and area.
fn step_bits(f: &StepForces) -> Vec<u64> {
    f.elastic
        .iter()
        .chain(&f.area_gradient)
        .flatten()
        .copied()
        .chain([f.area_factor, f.total_area])
        .map(f64::to_bits)
        .collect()
}

fn step_forces(ev: &mut MembraneEvaluator, m: &Mesh, p: &ForceParams) -> StepForces {
    let mut f = StepForces::default();
    ev.evaluate_for_step(&m.nodes, p, &mut f);
    f
}

/// The step evaluation (two sums, area gradient unscaled) is the per-term evaluation summed:
/// the same force on every node to rounding, with either method, on the paper mesh and on a
/// mesh the column path refuses and on one with padded lanes (20 nodes per ring); the same
/// total area and area factor bit for bit.
#[test]
fn step_forces_are_the_per_term_forces_summed() {
    let p = ForceParams::paper();
    let mut paper = perturbed_paper_mesh(true);
    paper.area0 *= 0.97;
    let mut odd = perturbed_cylinder(3, 0.05, false);
    odd.area0 *= 1.04;
    odd.hinges.pop(); // one ring no longer full: blocks only
    assert_eq!(MembraneEvaluator::new(&odd).method(), Method::Blocks);
    let mut checked = 0;
    for m in [paper, odd, perturbed_ring_cylinder(20, 5)] {
        for method in [Method::Columns, Method::Blocks] {
            let mut ev = MembraneEvaluator::new(&m).with_method(method);
            let terms = ev.compute(&m, &p);
            let step = step_forces(&mut ev, &m, &p);
            assert_eq!(step.len(), m.nodes.len());
            let scale = (0..m.nodes.len())
                .map(|i| terms.total(i).length())
                .fold(0.0, f64::max);
            assert!(scale > 0.0);
            for i in 0..m.nodes.len() {
                let (a, b) = (step.force(i), terms.total(i));
                assert!(
                    (a - b).length() <= 1e-12 * scale,
                    "{method:?}, node {i}: {a} vs {b}"
                );
            }
            assert_eq!(step.total_area, terms.total_area, "{method:?}");
            let c = area::force_factor(p.k_ae, m.area0, terms.total_area);
            assert_eq!(step.area_factor, c);
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
}

#[test]
fn step_forces_have_the_same_bits_for_any_thread_count_and_instruction_set() {
    let m = perturbed_paper_mesh(true);
    let p = ForceParams::paper();
    let mut serial = MembraneEvaluator::new(&m)
        .with_isa(Isa::Baseline)
        .with_parallel(false);
    let reference = step_bits(&step_forces(&mut serial, &m, &p));
    let test = "step_forces_have_the_same_bits_for_any_thread_count_and_instruction_set";
    for isa in isas_covered_by(test) {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut ev = MembraneEvaluator::new(&m).with_isa(isa);
            let f = pool.install(|| step_forces(&mut ev, &m, &p));
            assert!(
                step_bits(&f) == reference,
                "{isa:?} on {threads} threads differs"
            );
        }
    }
}

/// `m` with its nodes at `pos`.
fn at(m: &Mesh, pos: &[DVec3]) -> Mesh {
    Mesh {
        nodes: pos.to_vec(),
        ..m.clone()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_term_is_minus_gradient(seed in 0u64..100_000, rest in proptest::bool::ANY) {
        let mut m = perturbed_cylinder(seed, 0.05, rest);
        m.area0 *= 0.9; // so that the area force is not tiny
        let p = unit_params();
        assert_gradient(
            &m.nodes,
            |x| bending::energy(p.k_b, &m.hinges, x),
            |x| eval(&at(&m, x), &p).bending,
        );
        assert_gradient(
            &m.nodes,
            |x| area::energy(p.k_ae, m.area0, &m.triangles, x),
            |x| eval(&at(&m, x), &p).area,
        );
        // Literal rest lengths (not the initial ones) so the bonds are under tension.
        let mut lit = m.clone();
        for b in lit.spectrin.iter_mut().chain(lit.actin.iter_mut()) {
            b.rest *= 0.8;
        }
        assert_gradient(
            &lit.nodes,
            |x| bonds_energy(p.k_s, &lit.spectrin, x),
            |x| eval(&at(&lit, x), &p).spectrin,
        );
        assert_gradient(
            &lit.nodes,
            |x| bonds_energy(p.k_a, &lit.actin, x),
            |x| eval(&at(&lit, x), &p).actin,
        );
        // Energies agree with the reference definitions.
        let f = eval(&lit, &p);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
        prop_assert!(close(f.energy.bending, bending::energy(p.k_b, &lit.hinges, &lit.nodes)));
        prop_assert!(close(f.energy.area, area::energy(p.k_ae, lit.area0, &lit.triangles, &lit.nodes)));
        prop_assert!(close(f.energy.spectrin, bonds_energy(p.k_s, &lit.spectrin, &lit.nodes)));
        prop_assert!(close(f.energy.actin, bonds_energy(p.k_a, &lit.actin, &lit.nodes)));
    }

    #[test]
    fn every_term_has_zero_net_force_and_torque(seed in 0u64..100_000, rest in proptest::bool::ANY) {
        let mut m = perturbed_cylinder(seed, 0.05, rest);
        m.area0 *= 0.9;
        for b in m.spectrin.iter_mut().chain(m.actin.iter_mut()) {
            b.rest *= 0.8;
        }
        // Move the mesh off the origin so the torque test is not helped by symmetry.
        let shift = random_points(seed, 1, 3.0)[0];
        for r in &mut m.nodes {
            *r += shift;
        }
        let f = eval(&m, &unit_params());
        for (name, forces) in [
            ("bending", &f.bending),
            ("area", &f.area),
            ("spectrin", &f.spectrin),
            ("actin", &f.actin),
        ] {
            let (mut net, mut torque, mut scale_f, mut scale_t) = (DVec3::ZERO, DVec3::ZERO, 0.0, 0.0);
            for (r, f) in m.nodes.iter().zip(forces.iter()) {
                net += *f;
                torque += r.cross(*f);
                scale_f += f.length();
                scale_t += r.length() * f.length();
            }
            prop_assert!(scale_f > 0.0, "{name}: no force");
            prop_assert!(net.length() <= 1e-12 * scale_f, "{name}: net force {net} (scale {scale_f})");
            prop_assert!(torque.length() <= 1e-12 * scale_t, "{name}: net torque {torque} (scale {scale_t})");
        }
    }
}

#[test]
fn evaluator_matches_the_simple_scatter_implementations() {
    let mut m = perturbed_cylinder(3, 0.05, true);
    m.area0 *= 1.1;
    let p = unit_params();
    let f = eval_blocks(&m, &p);
    let mut bend = vec![DVec3::ZERO; m.len()];
    let eb = bending::add_forces(p.k_b, &m.hinges, &m.nodes, &mut bend);
    let mut ar = vec![DVec3::ZERO; m.len()];
    let ea = area::add_forces(p.k_ae, m.area0, &m.triangles, &m.nodes, &mut ar);
    let mut sp = vec![DVec3::ZERO; m.len()];
    for b in &m.spectrin {
        let fi = bond::force_on_i(p.k_s, b.rest, m.nodes[b.i as usize], m.nodes[b.j as usize]);
        sp[b.i as usize] += fi;
        sp[b.j as usize] -= fi;
    }
    let scale = |v: &[DVec3]| v.iter().map(|x| x.length()).fold(0.0, f64::max);
    for (a, b) in [(&f.bending, &bend), (&f.area, &ar), (&f.spectrin, &sp)] {
        let s = scale(b);
        for (x, y) in a.iter().zip(b.iter()) {
            assert!((*x - *y).length() <= 1e-13 * s, "{x} vs {y}");
        }
    }
    assert!((f.energy.bending - eb).abs() <= 1e-13 * eb);
    assert!((f.energy.area - ea).abs() <= 1e-13 * ea);
    // Each node sums in the scatter loop's order (ascending element, then position), so the
    // bending and bond forces are the same bits as the serial scatter loops.
    assert!(
        f.bending == bend,
        "bending differs bitwise from the scatter loop"
    );
    assert!(
        f.spectrin == sp,
        "spectrin differs bitwise from the scatter loop"
    );
}

#[test]
fn blocking_does_not_change_the_bits_of_a_node_force() {
    // Number the paper mesh backwards so that elements straddle blocks differently: every
    // node's force must be the same bits as the serial scatter loop's, over many blocks.
    let mut m = perturbed_paper_mesh(true);
    let n = m.len() as u32;
    let flip = |i: u32| n - 1 - i;
    m.nodes.reverse();
    for t in &mut m.triangles {
        *t = t.map(flip);
    }
    for h in &mut m.hinges {
        (h.i, h.j, h.k, h.l) = (flip(h.i), flip(h.j), flip(h.k), flip(h.l));
    }
    for b in m.spectrin.iter_mut().chain(m.actin.iter_mut()) {
        (b.i, b.j) = (flip(b.i), flip(b.j));
    }
    let p = ForceParams::paper();
    let f = eval_blocks(&m, &p);
    let mut bend = vec![DVec3::ZERO; m.len()];
    let eb = bending::add_forces(p.k_b, &m.hinges, &m.nodes, &mut bend);
    assert!(f.bending == bend);
    assert!((f.energy.bending - eb).abs() <= 1e-12 * eb.abs().max(1e-300));
    let mut ac = vec![DVec3::ZERO; m.len()];
    for b in &m.actin {
        let fi = bond::force_on_i(p.k_a, b.rest, m.nodes[b.i as usize], m.nodes[b.j as usize]);
        ac[b.i as usize] += fi;
        ac[b.j as usize] -= fi;
    }
    assert!(f.actin == ac);
}
#[test]
fn results_are_bitwise_identical_for_any_thread_count() {
    let m = perturbed_paper_mesh(true);
    let p = ForceParams::paper();
    for method in [Method::Columns, Method::Blocks] {
        let serial = MembraneEvaluator::new(&m)
            .with_method(method)
            .with_parallel(false)
            .compute(&m, &p);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let par = pool.install(|| {
                MembraneEvaluator::new(&m)
                    .with_method(method)
                    .compute(&m, &p)
            });
            assert!(
                bits(&serial) == bits(&par),
                "{method:?}: {threads} threads differ"
            );
        }
    }
}

#[test]
fn undisturbed_cylinder_with_rest_dihedral_is_force_free() {
    let m = Mesh::cylinder(&AxonSpec {
        columns: 21,
        rest_dihedral: true,
        ..AxonSpec::paper()
    });
    let f = eval(&m, &unit_params());
    for (name, v) in [
        ("bending", &f.bending),
        ("area", &f.area),
        ("spectrin", &f.spectrin),
        ("actin", &f.actin),
    ] {
        let max = v.iter().map(|x| x.length()).fold(0.0, f64::max);
        assert!(max <= 1e-12, "{name}: {max}");
    }
    assert!(f.energy.total() <= 1e-24, "{:?}", f.energy);
}

/// The rest-state bending force with the paper's φ0 = 0, and what it does in 1,000 steps.
///
/// Every triangle of the paper layout contains an axial edge, so every face is a strip
/// parallel to the axis and its normal depends only on the angular positions of its nodes: the
/// undisturbed mesh is a 96-sided prism. Its dihedrals are exactly 2π/96 = 0.06545 on the
/// 9,648 axial edges and 0 on the diagonal ones, and they do not change under a uniform radial
/// dilation (or an axial stretch). Hence, with φ0 = 0 and constant weights, the bending energy
/// (9.50e-5 reduced for the paper mesh) is stationary under the only symmetric modes, and the
/// rest-state bending force vanishes on every node whose surroundings look like an infinite
/// cylinder: on columns 2..=198 (all free nodes) it is ≤ 1e-18 (rounding; one hinge alone
/// gives ~4e-6). Only the end columns 0, 1, 199, 200, which miss hinges beyond the end, feel
/// |F| = 4.64e-6 reduced (2.3e-12 N): those are clamped. So the undisturbed axon stays put to
/// ~1e-18 in 1,000 steps of dt = 1e-3 even with φ0 = 0; with unclamped ends the end columns
/// would drift by ≈ |F|·t/γ_a ≈ 4.6e-6 (2.3 pm) in those 1,000 steps.
#[test]
fn paper_rest_state_bending_force_vanishes_on_free_nodes() {
    let spec = AxonSpec::paper();
    let m = Mesh::cylinder(&spec);
    let p = ForceParams::paper();
    let f = eval(&m, &p);
    // The prism's dihedrals: 2π/96 on axial edges, 0 on diagonals.
    for h in &m.hinges {
        let [i, j, k, l] = [h.i, h.j, h.k, h.l].map(|n| m.nodes[n as usize]);
        let phi = crate::mesh::dihedral(i, j, k, l);
        let axial = (i - j).x.abs() > 0.057;
        let expect = if axial {
            std::f64::consts::TAU / 96.0
        } else {
            0.0
        };
        assert!((phi - expect).abs() < 1e-12, "{phi} (axial {axial})");
    }
    let one_hinge = bending::hinge_forces(p.k_b, &m.hinges[0], &m.nodes)
        .iter()
        .map(|x| x.length())
        .fold(0.0, f64::max);
    let max_over = |pred: &dyn Fn(usize) -> bool| {
        (0..m.len())
            .filter(|&i| pred(i))
            .map(|i| f.bending[i].length())
            .fold(0.0, f64::max)
    };
    let free = max_over(&|i| !m.clamped[i]);
    let ends = max_over(&|i| m.clamped[i]);
    println!(
        "paper mesh, φ0 = 0: bending energy {:.6e}; one hinge's force {one_hinge:.3e}; \
         max rest-state bending force on free nodes {free:.3e}, on clamped end columns {ends:.6e}",
        f.energy.bending
    );
    assert!(free <= 1e-12 * one_hinge, "{free} vs {one_hinge}");
    assert!((4.5e-6..4.8e-6).contains(&ends), "{ends}");
    // At rest only bending is non-zero.
    for i in 0..m.len() {
        assert!((f.total(i) - f.bending[i]).length() <= 1e-12 * one_hinge);
    }

    // 1,000 overdamped Euler steps, dt = 1e-3, γ_a = 1.
    let run = |rest_dihedral: bool, clamped_columns: usize| {
        let mut m = Mesh::cylinder(&AxonSpec {
            rest_dihedral,
            clamped_columns,
            ..spec.clone()
        });
        let mut ev = MembraneEvaluator::new(&m);
        largest_drift(&mut m, &p, &mut ev, 1000)
    };
    let paper = run(false, 2);
    let rest = run(true, 2);
    let unclamped = run(false, 0);
    println!(
        "max displacement after 1,000 steps: φ0 = 0 {paper:.3e}, φ0 = rest {rest:.3e}, \
         φ0 = 0 with free ends {unclamped:.6e}"
    );
    assert!(paper < 1e-9 && rest < 1e-9);
    assert!((unclamped - ends * 1.0).abs() < 0.05 * ends);
}

/// Moves the free nodes of `m` for `steps` Euler steps of dt = 1e-3 under the membrane forces
/// alone; returns the largest distance of a node from its rest position.
fn largest_drift(m: &mut Mesh, p: &ForceParams, ev: &mut MembraneEvaluator, steps: usize) -> f64 {
    let mut f = MembraneForces::default();
    for _ in 0..steps {
        ev.evaluate(m, p, &mut f);
        for i in 0..m.len() {
            if !m.clamped[i] {
                m.nodes[i] += f.total(i) * (1e-3 / p.gamma_a);
            }
        }
    }
    m.nodes
        .iter()
        .zip(&m.rest_nodes)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max)
}

/// A pearled axon (`axon.shape = "pearled"`, a = 0.3, two pearls) built stress-free with
/// rest_dihedral = true is at rest: no node moves by more than 1e-9 in 1,000 steps of
/// dt = 1e-3 under the paper's membrane (the column path, checked against the blocks to
/// 1e-12), while with the paper's flat φ0 = 0 the curved pearls bend it visibly.
#[test]
fn undisturbed_pearled_axon_with_rest_dihedral_stays_put() {
    let spec = AxonSpec {
        deformable: true,
        shape: crate::model::AxonShape::Pearled {
            amplitude: 0.3,
            wavelength: 3.8,
        },
        ..AxonSpec::paper()
    };
    let p = ForceParams::paper();
    let run = |rest_dihedral: bool| {
        let mut m = Mesh::cylinder(&AxonSpec {
            rest_dihedral,
            ..spec.clone()
        });
        let mut ev = MembraneEvaluator::new(&m);
        assert_eq!(ev.method(), Method::Columns);
        let (cols, blocks) = (eval(&m, &p), eval_blocks(&m, &p));
        let scale = cols
            .bending
            .iter()
            .chain(&blocks.bending)
            .map(|x| x.length())
            .fold(1e-300, f64::max);
        for i in 0..m.len() {
            assert!((cols.total(i) - blocks.total(i)).length() <= 1e-12 * scale.max(1e-6));
        }
        largest_drift(&mut m, &p, &mut ev, 1000)
    };
    let (rest, flat) = (run(true), run(false));
    println!(
        "pearled axon, max displacement after 1,000 steps: φ0 = rest {rest:.3e}, φ0 = 0 {flat:.3e}"
    );
    assert!(rest < 1e-9, "{rest}");
    assert!(flat > 5e-8, "{flat}");
}

#[test]
fn isolated_actin_ring_dilates_as_predicted() {
    for (n, radius, f_out, k_a) in [(48, 1.0, 1e-4, 0.26), (8, 0.7, 2e-2, 1.3)] {
        let nodes: Vec<DVec3> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                DVec3::new(0.3, radius * t.cos(), radius * t.sin())
            })
            .collect();
        let actin = (0..n)
            .map(|k| {
                let (i, j) = (k as u32, ((k + 1) % n) as u32);
                MeshBond {
                    i,
                    j,
                    rest: nodes[i as usize].distance(nodes[j as usize]),
                }
            })
            .collect();
        let mut m = Mesh {
            rest_nodes: nodes.clone(),
            nodes,
            triangles: vec![],
            spectrin: vec![],
            actin,
            hinges: vec![],
            area0: 0.0,
            clamped: vec![false; n],
            column_of: vec![],
            column_x: vec![],
            radius0: radius,
            column_radius: vec![],
        };
        let p = ForceParams {
            k_a,
            ..ForceParams::paper()
        };
        let mut ev = MembraneEvaluator::new(&m);
        let mut f = MembraneForces::default();
        // Stiffest mode 4 k_A: stable for dt < 2/(4 k_A); slowest (breathing) mode
        // 4 k_A sin²(π/n).
        let dt = 0.4 / k_a;
        let slow = 4.0 * k_a * (std::f64::consts::PI / n as f64).sin().powi(2);
        let steps = (40.0 / (slow * dt)).ceil() as usize; // e^-40 of the initial error
        for _ in 0..steps {
            ev.evaluate(&m, &p, &mut f);
            for i in 0..n {
                let r = m.nodes[i];
                let out = DVec3::new(0.0, r.y, r.z).normalize() * f_out;
                m.nodes[i] += (f.total(i) + out) * (dt / p.gamma_a);
            }
        }
        let predicted = ring_dilation(f_out, k_a, n);
        for r in &m.nodes {
            let dr = r.y.hypot(r.z) - radius;
            // Tolerance: relative 1e-9 (the relaxation is converged to e^-40 ≈ 4e-18).
            assert!(
                (dr - predicted).abs() <= 1e-9 * predicted,
                "n = {n}: δR {dr} vs {predicted}"
            );
            assert!((r.x - 0.3).abs() < 1e-15);
        }
    }
    // The two forms of the formula agree.
    let (f, k, n) = (1e-3, 0.26, 48);
    let alt = f / (2.0 * k * (1.0 - (std::f64::consts::TAU / n as f64).cos()));
    assert!((ring_dilation(f, k, n) - alt).abs() <= 1e-12 * alt);
}

/// Best-of-40 mean time (µs) of one call of `f`, over batches of 25 calls: the minimum filters
/// out the time stolen by other processes on a shared machine.
fn best_time_us(mut f: impl FnMut()) -> f64 {
    for _ in 0..25 {
        f();
    }
    (0..40)
        .map(|_| {
            let t = std::time::Instant::now();
            for _ in 0..25 {
                f();
            }
            t.elapsed().as_secs_f64() / 25.0 * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
#[ignore]
fn membrane_timing() {
    let m = perturbed_paper_mesh(false);
    let p = ForceParams::paper();
    let mut f = MembraneForces::zeros(m.len());
    let mut ev = MembraneEvaluator::new(&m).with_parallel(false);
    let serial = best_time_us(|| ev.evaluate(&m, &p, &mut f));
    println!("membrane evaluation, 9,648 nodes, serial: {serial:.1} µs");
    let mut step = StepForces::default();
    let t = best_time_us(|| ev.evaluate_for_step(&m.nodes, &p, &mut step));
    println!("membrane evaluation for a step (two sums), serial: {t:.1} µs");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut ev = MembraneEvaluator::new(&m);
        let t = pool.install(|| best_time_us(|| ev.evaluate(&m, &p, &mut f)));
        println!("membrane evaluation, 9,648 nodes, rayon {threads} thread(s): {t:.1} µs");
    }
    let mut blocks = MembraneEvaluator::new(&m)
        .with_method(Method::Blocks)
        .with_parallel(false);
    let t = best_time_us(|| blocks.evaluate(&m, &p, &mut f));
    println!("membrane evaluation, 9,648 nodes, block path, serial: {t:.1} µs");
    for isa in Isa::available() {
        let mut ev = MembraneEvaluator::new(&m)
            .with_isa(isa)
            .with_parallel(false);
        let t = best_time_us(|| ev.evaluate(&m, &p, &mut f));
        println!("membrane evaluation, 9,648 nodes, column path {isa:?}, serial: {t:.1} µs");
    }
    let t = std::time::Instant::now();
    let _ = MembraneEvaluator::new(&m);
    println!(
        "evaluator construction: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
}

mod instr_count {
    use super::*;
    /// For `valgrind --tool=callgrind --toggle-collect='*evaluate_positions*'`: 10 serial
    /// evaluations of the perturbed paper mesh.
    #[test]
    #[ignore]
    fn ten_serial_evaluations() {
        let m = perturbed_paper_mesh(false);
        let p = ForceParams::paper();
        let mut f = MembraneForces::zeros(m.len());
        let mut ev = MembraneEvaluator::new(&m).with_parallel(false);
        for _ in 0..10 {
            ev.evaluate(&m, &p, &mut f);
        }
        std::hint::black_box(&f);
    }
}
