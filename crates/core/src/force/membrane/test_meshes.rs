//! Perturbed meshes for the membrane tests.

use crate::force::testing::random_points;
use crate::mesh::Mesh;
use crate::model::AxonSpec;
use glam::DVec3;

/// A small cylinder (11 columns × 8 nodes) with every node moved by a uniform random vector of up
/// to `amp` × the mean edge length per coordinate; with `rest_dihedral`, φ0 of every hinge is the
/// dihedral of a *different* random perturbation (so φ0 ≠ 0 and φ ≠ φ0).
pub(crate) fn perturbed_cylinder(seed: u64, amp: f64, rest_dihedral: bool) -> Mesh {
    let spec = AxonSpec {
        columns: 11,
        nodes_per_column: 8,
        ..AxonSpec::paper()
    };
    let perturb = |m: &mut Mesh, seed: u64| {
        let edge = m.spectrin.iter().map(|b| b.rest).sum::<f64>() / m.spectrin.len() as f64;
        let d = random_points(seed, m.nodes.len(), 1.0);
        for (r, d) in m.nodes.iter_mut().zip(d) {
            *r += (d - DVec3::splat(0.5)) * (2.0 * amp * edge);
        }
    };
    let mut m = Mesh::cylinder(&spec);
    perturb(&mut m, seed);
    if rest_dihedral {
        let mut other = Mesh::cylinder(&spec);
        perturb(&mut other, seed ^ 0xABCD_EF01);
        m.hinges = crate::mesh::build_hinges(&other.nodes, &m.triangles, true);
    }
    m
}

/// A paper-size mesh (9,648 nodes) with every node moved randomly by ~5 % of an edge.
pub(crate) fn perturbed_paper_mesh(rest_dihedral: bool) -> Mesh {
    let mut m = Mesh::cylinder(&AxonSpec {
        rest_dihedral,
        ..AxonSpec::paper()
    });
    let d = random_points(11, m.len(), 1.0);
    for (r, d) in m.nodes.iter_mut().zip(d) {
        *r += (d - DVec3::splat(0.5)) * 0.0076;
    }
    m
}

/// A perturbed cylinder of `n` nodes per ring, for the padded lanes of the column path
/// (n not a multiple of 8: n_pad > n, and for n = 20 a gather pass beyond n_pad).
pub(crate) fn perturbed_ring_cylinder(n: usize, seed: u64) -> Mesh {
    let mut m = Mesh::cylinder(&AxonSpec {
        columns: 11,
        nodes_per_column: n,
        ..AxonSpec::paper()
    });
    let d = random_points(seed, m.nodes.len(), 1.0);
    for (r, d) in m.nodes.iter_mut().zip(d) {
        *r += (d - DVec3::splat(0.5)) * 0.01;
    }
    m.area0 *= 0.98;
    m
}
