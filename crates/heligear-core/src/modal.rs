//! Modal analysis of the linearised model: mean mesh stiffness, teeth in
//! contact, no damping. Generalized symmetric eigenproblem `K phi = w^2 M phi`
//! in the 5 coordinates `[y_p, y_g, z_p, z_g, x]` of the pair, and in the
//! coordinates of any system ([`system_angular_frequencies`]).

use crate::model::law;
use crate::model::law::PAIR_COORDINATES as P;
use crate::params::{GearPair, Support};
use crate::system::rotation::Element;
use crate::system::{Direction, Reduction, System};
use nalgebra::{DMatrix, SMatrix, SVector, SymmetricEigen};
use serde::Serialize;
use std::f64::consts::PI;

/// One natural mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Mass-orthonormal mode shape (`phi^T M phi = 1`) in `[y_p, y_g, z_p, z_g, x]`, m/sqrt(kg).
    pub shape: [f64; P],
    /// Share of kinetic energy in the transverse coordinates `y_p, y_g`.
    pub transverse_share: f64,
    /// Share of kinetic energy in the axial coordinates `z_p, z_g`.
    pub axial_share: f64,
    /// Share of kinetic energy in the torsional coordinate `x`.
    pub torsional_share: f64,
    /// Share of strain energy in the mesh spring (the rest is in the bearings).
    pub mesh_strain_share: f64,
    /// Direction with the largest kinetic energy share: `transverse`, `axial` or `torsional`.
    pub dominant: &'static str,
    /// Pinion speeds, rpm, at which mesh orders 1, 2, 3 meet this frequency.
    pub resonance_speeds_rpm: [f64; 3],
}

/// Mass matrix, bearing stiffness matrix and mesh direction vector of the
/// linearised model, in the coordinates `[y_p, y_g, z_p, z_g, x]`.
///
/// The mesh direction is the gradient of the force law's own deflection
/// ([`law::deflection`]). Rigid supports appear with zero stiffness;
/// [`free_coordinates`] tells which coordinates move.
pub fn matrices(pair: &GearPair) -> (SMatrix<f64, P, P>, SMatrix<f64, P, P>, SVector<f64, P>) {
    let (c, s) = (pair.base_helix_angle.cos(), pair.base_helix_angle.sin());
    let m = SMatrix::<f64, P, P>::from_diagonal(&SVector::<f64, P>::from([
        pair.pinion.mass,
        pair.gear.mass,
        pair.pinion.mass,
        pair.gear.mass,
        pair.equivalent_mass(),
    ]));
    let supports = pair.supports();
    let kb = SMatrix::<f64, P, P>::from_diagonal(&SVector::<f64, P>::from([
        supports[0].stiffness(),
        supports[1].stiffness(),
        supports[2].stiffness(),
        supports[3].stiffness(),
        0.0,
    ]));
    // The deflection is linear: its value at each unit coordinate
    // [y_p, y_g, z_p, z_g, x] (read as [x, y_a, y_b, z_a, z_b]) is its
    // exact gradient, [-cos, cos, sin, -sin, cos].
    let g = SVector::<f64, P>::from_fn(|i, _| {
        let unit = |k: usize| if k == i { 1.0 } else { 0.0 };
        law::deflection_of([unit(4), unit(0), unit(1), unit(2), unit(3)], 0.0, c, s)
    });
    (m, kb, g)
}

/// Which of `[y_p, y_g, z_p, z_g, x]` can move: all but the coordinates of
/// rigid supports.
pub fn free_coordinates(pair: &GearPair) -> [bool; P] {
    let s = pair.supports();
    [
        !s[0].is_rigid(),
        !s[1].is_rigid(),
        !s[2].is_rigid(),
        !s[3].is_rigid(),
        true,
    ]
}

/// Natural modes, lowest first: one per free coordinate (rigid supports
/// hold their coordinates at zero in every mode).
pub fn modes(pair: &GearPair) -> Vec<Mode> {
    let (m, kb, g) = matrices(pair);
    let km = pair.excitation.mesh_stiffness.mean;
    let k = kb + g * g.transpose() * km;
    let free: Vec<usize> = (0..P).filter(|&i| free_coordinates(pair)[i]).collect();
    let n = free.len();
    // The symmetric problem M^-1/2 K M^-1/2 on the free coordinates.
    let inv_sqrt_m: Vec<f64> = (0..P).map(|i| 1.0 / m[(i, i)].sqrt()).collect();
    let a = DMatrix::<f64>::from_fn(n, n, |r, c| {
        let (i, j) = (free[r], free[c]);
        inv_sqrt_m[i] * k[(i, j)] * inv_sqrt_m[j]
    });
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let zp = pair.pinion.teeth as f64;
    order
        .into_iter()
        .map(|i| {
            let lambda = eig.eigenvalues[i].max(0.0);
            let f = lambda.sqrt() / (2.0 * PI);
            let mut phi = SVector::<f64, P>::zeros();
            for (r, &j) in free.iter().enumerate() {
                phi[j] = inv_sqrt_m[j] * eig.eigenvectors[(r, i)];
            }
            // Sign convention: the largest entry positive.
            let imax = phi.iamax();
            if phi[imax] < 0.0 {
                phi = -phi;
            }
            let ke: Vec<f64> = (0..P).map(|j| m[(j, j)] * phi[j] * phi[j]).collect();
            let total: f64 = ke.iter().sum();
            let (t, ax, tor) = (
                (ke[0] + ke[1]) / total,
                (ke[2] + ke[3]) / total,
                ke[4] / total,
            );
            let mesh_strain = km * g.dot(&phi).powi(2);
            let strain = (phi.transpose() * k * phi)[(0, 0)];
            let dominant = if tor >= t && tor >= ax {
                "torsional"
            } else if ax >= t {
                "axial"
            } else {
                "transverse"
            };
            Mode {
                frequency_hz: f,
                shape: phi.into(),
                transverse_share: t,
                axial_share: ax,
                torsional_share: tor,
                mesh_strain_share: if strain > 0.0 {
                    mesh_strain / strain
                } else {
                    0.0
                },
                dominant,
                resonance_speeds_rpm: [1.0, 2.0, 3.0].map(|order| 60.0 * f / (order * zp)),
            }
        })
        .collect()
}

/// Highest natural frequency, rad/s, of the linearised model with the mesh
/// stiffness at its upper bound over a period (`k_m + sum |a_n + i c_n|`):
/// the stiffest the mesh gets, which is what limits the RK4 step.
pub fn highest_angular_frequency(pair: &GearPair) -> f64 {
    let mut stiff = pair.clone();
    let k = &mut stiff.excitation.mesh_stiffness;
    k.mean = pair.excitation.mesh_stiffness.upper_bound();
    k.cos.clear();
    k.sin.clear();
    modes(&stiff)
        .last()
        .map(|m| 2.0 * PI * m.frequency_hz)
        .unwrap_or(0.0)
}

/// Undamped natural angular frequencies, rad/s in ascending order, of a
/// system linearised with the teeth in contact and mesh `m` at stiffness
/// `mesh_stiffness(m)`.
///
/// The coordinates are those the system integrates: the translations its
/// springs hold (a rigid support removes its coordinate) and the reduced
/// coordinates of its rotation ([`Reduction`]: one per mesh and shaft, the
/// rigid turn removed), with the mass matrix `diag(m) + M_q` and the
/// stiffness of the supports, the shafts and each mesh along its
/// deflection's gradient `k_m v v^T`. `K phi = w^2 M phi` is solved as the
/// symmetric problem `L^-1 K L^-T` of the Cholesky factor `M = L L^T`.
pub fn system_angular_frequencies(
    system: &System,
    mesh_stiffness: impl Fn(usize) -> f64,
) -> Vec<f64> {
    let Ok(reduction) = Reduction::of(system) else {
        return Vec::new();
    };
    // The free translations, gear by gear and direction by direction.
    let mut index = std::collections::HashMap::new();
    let mut mass = Vec::new();
    let mut spring = Vec::new();
    for g in system.gears() {
        for d in Direction::ALL {
            if let Support::Spring { stiffness, .. } = system.support(g, d) {
                index.insert((g, d), mass.len());
                mass.push(system.bodies[g].blank.expect("a gear").mass);
                spring.push(stiffness);
            }
        }
    }
    let t = mass.len();
    let k_edges = reduction.edges.len();
    let n = t + k_edges;
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut k = DMatrix::<f64>::zeros(n, n);
    for i in 0..t {
        m[(i, i)] = mass[i];
        k[(i, i)] = spring[i];
    }
    for i in 0..k_edges {
        for j in 0..k_edges {
            m[(t + i, t + j)] = reduction.mass[i * k_edges + j];
        }
    }
    for (e, edge) in reduction.edges.iter().enumerate() {
        match edge.element {
            Element::Mesh(j) => {
                let mesh = &system.meshes[j];
                let (c, s) = (mesh.base_helix_angle.cos(), mesh.base_helix_angle.sin());
                // delta_n = (x - y_a + y_b) cos(beta_b) + (z_a - z_b) sin(beta_b).
                let mut v = vec![(t + e, c)];
                for (body, dir, g) in [
                    (mesh.pinion, Direction::Transverse, -c),
                    (mesh.gear, Direction::Transverse, c),
                    (mesh.pinion, Direction::Axial, s),
                    (mesh.gear, Direction::Axial, -s),
                ] {
                    if let Some(&i) = index.get(&(body, dir)) {
                        v.push((i, g));
                    }
                }
                let km = mesh_stiffness(j);
                for &(a, ga) in &v {
                    for &(b, gb) in &v {
                        k[(a, b)] += km * ga * gb;
                    }
                }
            }
            Element::Shaft(j) => {
                if let crate::system::CouplingKind::Shaft { stiffness, .. } =
                    system.couplings[j].kind
                {
                    k[(t + e, t + e)] += stiffness;
                }
            }
        }
    }
    let Some(chol) = m.cholesky() else {
        return Vec::new();
    };
    let l = chol.l();
    let Some(x) = l.solve_lower_triangular(&k) else {
        return Vec::new();
    };
    let Some(a) = l.solve_lower_triangular(&x.transpose()) else {
        return Vec::new();
    };
    let a = (&a + a.transpose()) * 0.5;
    let mut w: Vec<f64> = SymmetricEigen::new(a)
        .eigenvalues
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// Highest natural frequency, rad/s, of a system with each mesh's stiffness
/// at its upper bound over a period: what limits its RK4 step, as
/// [`highest_angular_frequency`] for the pair.
pub fn system_highest_angular_frequency(system: &System) -> f64 {
    system_angular_frequencies(system, |m| {
        system.meshes[m].excitation.mesh_stiffness.upper_bound()
    })
    .last()
    .copied()
    .unwrap_or(0.0)
}
