//! What a membrane evaluation returns: per-term forces and energies ([`MembraneForces`]), the
//! two sums a time step reads ([`StepForces`]), and the per-set sums both paths add up in a fixed
//! order ([`TermSums`]).

use glam::DVec3;

/// Energies of the membrane terms (reduced units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MembraneEnergies {
    /// Σ_e k_b w_e (1 − cos(φ_e − φ0_e)).
    pub bending: f64,
    /// k_AE/2 · (A/A0 − 1)².
    pub area: f64,
    /// Σ k_S/2 · (|r_ij| − ℓ0)² over spectrin bonds.
    pub spectrin: f64,
    /// Σ k_A/2 · (|r_ij| − ℓ0)² over actin bonds.
    pub actin: f64,
}

impl MembraneEnergies {
    /// bending + area + spectrin + actin.
    pub fn total(&self) -> f64 {
        self.bending + self.area + self.spectrin + self.actin
    }
}

/// Per-node forces of each membrane term (index = node index), their energies, and the total
/// membrane area A they were evaluated at.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MembraneForces {
    /// −∇ of the bending energy.
    pub bending: Vec<DVec3>,
    /// −∇ of the area energy: −(k_AE/A0)(A/A0 − 1) Σ_{f∋q} ∇_q A_f.
    pub area: Vec<DVec3>,
    /// −∇ of the spectrin energy: Σ_j −k_S (|r_qj| − ℓ0) r̂_qj.
    pub spectrin: Vec<DVec3>,
    /// −∇ of the actin energy: Σ_j −k_A (|r_qj| − ℓ0) r̂_qj.
    pub actin: Vec<DVec3>,
    pub energy: MembraneEnergies,
    /// Total current area A = Σ_f A_f.
    pub total_area: f64,
}

impl MembraneForces {
    /// All-zero forces for `n` nodes.
    pub fn zeros(n: usize) -> Self {
        Self {
            bending: vec![DVec3::ZERO; n],
            area: vec![DVec3::ZERO; n],
            spectrin: vec![DVec3::ZERO; n],
            actin: vec![DVec3::ZERO; n],
            energy: MembraneEnergies::default(),
            total_area: 0.0,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.bending.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bending.is_empty()
    }

    /// Total membrane force on node `i`: ((bending + area) + spectrin) + actin, in that order.
    #[inline]
    pub fn total(&self, i: usize) -> DVec3 {
        self.bending[i] + self.area[i] + self.spectrin[i] + self.actin[i]
    }

    pub(super) fn resize(&mut self, n: usize) {
        for v in [
            &mut self.bending,
            &mut self.area,
            &mut self.spectrin,
            &mut self.actin,
        ] {
            v.clear();
            v.resize(n, DVec3::ZERO);
        }
    }
}

/// The membrane forces as a time step uses them
/// ([`MembraneEvaluator::evaluate_for_step`](super::MembraneEvaluator::evaluate_for_step)), one
/// array per coordinate: the force on node i is `elastic(i) + area_factor · area_gradient(i)`
/// ([`StepForces::force`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepForces {
    /// −∇ of the bending, spectrin and actin energies, summed: `elastic[d][i]`.
    pub elastic: [Vec<f64>; 3],
    /// Σ_{f∋i} ∇_i A_f, unscaled: `area_gradient[d][i]`.
    pub area_gradient: [Vec<f64>; 3],
    /// −(k_AE/A0)(A/A0 − 1), the factor of the area gradient in the force.
    pub area_factor: f64,
    /// Total current area A = Σ_f A_f. (No energies: a step needs none, and the hinge energy
    /// costs a division per hinge;
    /// [`MembraneEvaluator::evaluate_positions`](super::MembraneEvaluator::evaluate_positions)
    /// has them.)
    pub total_area: f64,
}

impl StepForces {
    /// Total membrane force on node `i`.
    #[inline]
    pub fn force(&self, i: usize) -> DVec3 {
        self.nodes(i..i + 1).iter().next().expect("one node")
    }

    /// The forces of nodes `range`, for a loop over them ([`StepForcesOf::iter`]).
    #[inline]
    pub fn nodes(&self, range: std::ops::Range<usize>) -> StepForcesOf<'_> {
        let (start, len) = (range.start, range.len());
        fn cut(v: &[Vec<f64>; 3], start: usize, len: usize) -> [&[f64]; 3] {
            let [x, y, z] = v;
            [&x[start..][..len], &y[start..][..len], &z[start..][..len]]
        }
        StepForcesOf {
            elastic: cut(&self.elastic, start, len),
            area_gradient: cut(&self.area_gradient, start, len),
            area_factor: self.area_factor,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.elastic[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub(super) fn resize(&mut self, n: usize) {
        for v in self.elastic.iter_mut().chain(&mut self.area_gradient) {
            v.resize(n, 0.0);
        }
    }
}

/// The step forces of a range of nodes ([`StepForces::nodes`]).
#[derive(Clone, Copy, Debug)]
pub struct StepForcesOf<'a> {
    elastic: [&'a [f64]; 3],
    area_gradient: [&'a [f64]; 3],
    area_factor: f64,
}

impl<'a> StepForcesOf<'a> {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.elastic[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The total membrane force on each node of the range in turn: elastic + area_factor ·
    /// area_gradient. An iterator over zipped slices, so a loop over it has no bounds checks
    /// (indexed, six slices per node, the integrator ran ≈ 30 % more instructions).
    #[inline(always)]
    pub fn iter(&self) -> impl Iterator<Item = DVec3> + 'a {
        let [ex, ey, ez] = self.elastic;
        let [ax, ay, az] = self.area_gradient;
        let c = self.area_factor;
        ex.iter()
            .zip(ey)
            .zip(ez)
            .zip(ax.iter().zip(ay).zip(az))
            .map(move |(((x, y), z), ((a, b), d))| DVec3::new(x + c * a, y + c * b, z + c * d))
    }
}

/// Sums over a set of elements (a node block's owned elements, an anchor ring's): the bending,
/// spectrin and actin energies and the total triangle area.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct TermSums {
    pub bending: f64,
    pub area: f64,
    pub spectrin: f64,
    pub actin: f64,
}

impl TermSums {
    /// Term by term `self + other` (left to right over blocks or rings: a fixed order).
    pub fn plus(self, other: Self) -> Self {
        Self {
            bending: self.bending + other.bending,
            area: self.area + other.area,
            spectrin: self.spectrin + other.spectrin,
            actin: self.actin + other.actin,
        }
    }
}
