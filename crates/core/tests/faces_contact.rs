//! The faces contact (`membrane.contact = "faces"`, [`axonjam_core::force::faces`]) in the step
//! loop of a deformable axon: in a dense run its forces are those of the nearest of all the
//! triangles (the node lists find every candidate while the mesh moves), the run does not depend
//! on the number of threads, and a coarse mesh that the node contact leaks through holds every
//! bead (counted by `leaked_beads`, checked against an independent crossing test).

use axonjam_core::check::{evaluate, CheckState};
use axonjam_core::force::faces;
use axonjam_core::force::wca::Wca;
use axonjam_core::model::{MembraneContact, Model};
use axonjam_core::observe::{leaked, Enclosure};
use axonjam_core::sim::Simulation;
use glam::DVec3;

fn deformable(contact: MembraneContact) -> Model {
    let mut model = Model::paper();
    model.axon.deformable = true;
    model.axon.contact = contact;
    model
}

/// Every bead's faces force in a dense deformable run, every 200 steps, against the brute force
/// over every triangle: the bead forces to the bit, the node reactions to rounding; and the
/// beads outside against the parity over every triangle and Möller–Trumbore.
#[test]
fn faces_forces_in_a_run_equal_the_brute_force_over_all_triangles() {
    let mut model = deformable(MembraneContact::Faces);
    model.run.membrane_interval = 1;
    let mut sim = Simulation::new(model).unwrap();
    let wca = Wca::new(&sim.model.force);
    let mut touching = 0;
    for k in 0..8 {
        for _ in 0..200 {
            sim.step().unwrap();
        }
        sim.compute_forces();
        let n = sim.mito.n_beads();
        let mut fb = vec![DVec3::ZERO; n];
        let mut fnodes = vec![DVec3::ZERO; sim.mesh.nodes.len()];
        faces::brute_force(
            &wca,
            &sim.mito.pos,
            &sim.mesh.nodes,
            &sim.mesh.triangles,
            &mut fb,
            &mut fnodes,
        );
        assert_eq!(sim.forces.wca, fb, "bead forces differ at check {k}");
        // The force check (`axonjam forces`) evaluates the faces by brute force too.
        let report = evaluate(&CheckState {
            params: sim.model.force.clone(),
            mito: sim.mito.clone(),
            membrane: Some(sim.mesh.clone()),
            contact: MembraneContact::Faces,
        });
        assert_eq!(report.beads.wca, fb);
        assert_eq!(report.node_wca, fnodes);
        let node_wca = &sim.membrane.as_ref().unwrap().wca;
        let scale = fnodes.iter().map(|f| f.length()).fold(0.0, f64::max);
        for (i, (a, b)) in node_wca.iter().zip(&fnodes).enumerate() {
            assert!((*a - *b).length() <= 1e-12 * scale, "node {i}: {a} vs {b}");
        }
        touching += fb.iter().filter(|f| **f != DVec3::ZERO).count();
        leaks_agree(&sim);
    }
    assert!(touching > 100, "only {touching} bead contacts");
}

fn nodes_and_beads_after(threads: usize, contact: MembraneContact) -> (Vec<DVec3>, Vec<DVec3>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(deformable(contact)).unwrap();
        for _ in 0..300 {
            sim.step().unwrap();
        }
        (sim.mesh.nodes.clone(), sim.mito.pos.clone())
    })
}

#[test]
fn a_faces_run_is_the_same_on_1_and_2_threads_and_differs_from_nodes() {
    let one = nodes_and_beads_after(1, MembraneContact::Faces);
    let two = nodes_and_beads_after(2, MembraneContact::Faces);
    assert!(one == two, "1 and 2 threads differ");
    assert!(one != nodes_and_beads_after(1, MembraneContact::Nodes));
}

/// Whether the segment o–p crosses triangle (a, b, c) (Möller–Trumbore).
fn segment_crosses(o: DVec3, p: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
    let (e1, e2, dir) = (b - a, c - a, p - o);
    let h = dir.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-300 {
        return false;
    }
    let s = (o - a) / det;
    let u = s.dot(h);
    let q = s.cross(e1);
    let v = dir.dot(q);
    let t = e2.dot(q);
    u >= 0.0 && v >= 0.0 && u + v <= 1.0 && (0.0..=1.0).contains(&t)
}

/// Beads between the second and the second-to-last column outside the membrane by
/// Möller–Trumbore: the segment from the axis to the bead crosses the triangles an odd number of
/// times. Only there is the tube closed without the rims' closing triangles of
/// [`Enclosure`]: its triangles span three columns, so between the first two columns, and the
/// last two, its rim is a zigzag (notches one column deep, 19 nm).
fn outside(sim: &Simulation) -> Vec<usize> {
    let m = &sim.mesh;
    let (x0, x1) = (m.column_x[1], m.column_x[m.column_x.len() - 2]);
    (0..sim.mito.n_beads())
        .filter(|&b| {
            let p = sim.mito.pos[b];
            let o = DVec3::new(p.x, 0.0, 0.0);
            let crossings = m
                .triangles
                .iter()
                .filter(|t| segment_crosses(o, p, t.map(|i| m.nodes[i as usize])))
                .count();
            p.x > x0 && p.x < x1 && crossings % 2 == 1
        })
        .collect()
}

/// `leaked_beads`' beads against [`outside`] (where it looks) and against the parity over
/// every triangle (everywhere); returns the number of beads `leaked_beads` counts.
fn leaks_agree(sim: &Simulation) -> usize {
    let m = &sim.mesh;
    let leaks = leaked(&sim.mito.pos, m, true);
    let e = Enclosure::new(m);
    assert_eq!(
        leaks,
        e.leaked_brute_force(&sim.mito.pos),
        "at step {}",
        sim.step
    );
    let (x0, x1) = (m.column_x[1], m.column_x[m.column_x.len() - 2]);
    let inner: Vec<usize> = leaks
        .iter()
        .map(|l| l.bead)
        .filter(|&b| sim.mito.pos[b].x > x0 && sim.mito.pos[b].x < x1)
        .collect();
    assert_eq!(inner, outside(sim), "at step {}", sim.step);
    leaks.len()
}

/// A mesh of 5 nodes around (holes of 155 nm radius between them, wider than a bead) that the
/// configuration refuses for the node contact: with nodes the beads leak within 2 s; with faces
/// none crosses.
#[test]
fn a_coarse_mesh_holds_every_bead_with_faces() {
    let leaks = |contact| {
        let mut model = deformable(contact);
        model.axon.nodes_per_column = 5;
        let mut sim = Simulation::new(model).unwrap();
        let mut most = 0;
        for _ in 0..2000 {
            sim.step().unwrap();
            if sim.step.is_multiple_of(50) {
                most = most.max(leaks_agree(&sim));
            }
        }
        (most, sim.mito.n_beads())
    };
    let (nodes, _) = leaks(MembraneContact::Nodes);
    let (faces, beads) = leaks(MembraneContact::Faces);
    println!("most beads outside: nodes {nodes}, faces {faces} (of {beads})");
    assert!(nodes > 10, "the node contact leaked only {nodes}");
    assert!(beads > 50, "{beads} beads");
    assert_eq!(
        faces, 0,
        "{faces} of {beads} beads leaked through the faces"
    );
}

/// Fig 6's dense N = 5 run (0.9 φmax, nodes every 5 steps) with faces for 8 s: no bead outside
/// the membrane (`leaked_beads`, checked against the parity over every triangle and
/// Möller–Trumbore) at any second. Heavy (≈ 1 min): `cargo test --release -- --ignored
/// faces_dense`.
#[test]
#[ignore]
fn faces_dense_run_keeps_the_beads_inside() {
    let mut model = deformable(MembraneContact::Faces);
    model.run.membrane_interval = 5;
    let mut sim = Simulation::new(model).unwrap();
    let mut worst = 0;
    for _ in 0..8 {
        for _ in 0..1000 {
            sim.step().unwrap();
        }
        let out = leaks_agree(&sim);
        println!(
            "t = {:.1} s: {} beads, {out} outside, max dilation {:.2}",
            sim.time,
            sim.mito.n_beads(),
            axonjam_core::observe::max_dilation(&sim.mesh)
        );
        worst = worst.max(out);
    }
    assert_eq!(worst, 0);
}
