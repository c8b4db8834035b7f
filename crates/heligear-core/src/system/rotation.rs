//! The rotation of a system in reduced coordinates.
//!
//! Every body's angle `theta` is counted in its own sense of rotation.
//! Bodies joined rigidly turn as one *node*. Each mesh and each torsional
//! shaft between nodes has a relative rotation, a row `g` over the nodes:
//!
//! ```text
//! mesh a-b:   x   = r_ba theta_a - r_bb theta_b     (m, along the line of action)
//! shaft a-b:  phi = theta_a - theta_b               (rad)
//! ```
//!
//! The meshes and shafts join the nodes in a tree (a train without loops:
//! stages in series, idlers), so their relative rotations are independent
//! and they are the coordinates `q` of the rotation: `q = R theta`, `R` the
//! rows of the meshes then of the shafts. A rigid turn of the whole train
//! (`theta` along the null vector `rho` of `R`, the train's speed ratios)
//! leaves every `q` at zero: it is removed exactly, and `q` stays bounded
//! over any record. The kinetic energy `theta'^T J theta' / 2`, with
//! `theta = T q + rho psi` and `T = J^-1 R^T (R J^-1 R^T)^-1`
//! (mass-orthogonal to `rho`), gives the reduced mass matrix
//!
//! ```text
//! M_q = (R J^-1 R^T)^-1          (the pair: m_e = 1 / (r_bp^2/I_p + r_bg^2/I_g))
//! M_q q'' = Q - f(q, q')
//! ```
//!
//! where `f_j` is the force of element `j` along its own coordinate (a
//! mesh's `F_n cos(beta_b)`, a shaft's `k phi + c phi'`) and `Q` the
//! generalized force of the drive's torques: with the braking body held,
//! turning coordinate `j` alone turns the part of the tree beyond it, so
//! `Q_j = T_drive (omega_drive / omega_c) / g_j[c]` when the driving body
//! lies beyond `j` (`c` the node of element `j` on that side), else zero:
//! the static force a mesh, or the static torque a shaft, carries (the
//! pair: `F_m = T_p / r_bp`). The rigid turn itself is not integrated: with
//! the braking torque in static balance nothing accelerates it.
//!
//! Each node's angular acceleration is Newton's law on the node, `theta_n''
//! = (T_n - sum_j g_j[n] f_j) / J_n`: the pair's `(T_p - F_y r_bp) / I_p`.
//!
//! Planetary stages, whose meshes join three members (sun or ring, planet
//! and carrier), make loops; their rows generalise this tree.

use super::AssemblyError;
use super::{CouplingKind, System};

/// What a reduced coordinate is the relative rotation of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// Mesh `m` of the system: `x = r_ba theta_a - r_bb theta_b`, m.
    Mesh(usize),
    /// Coupling `c` of the system, a shaft: `phi = theta_a - theta_b`, rad.
    Shaft(usize),
}

/// One reduced coordinate: its element and its row over the nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// The mesh or shaft.
    pub element: Element,
    /// `(node, coefficient)` of its row: `(a, r_ba), (b, -r_bb)` for a mesh,
    /// `(a, 1), (b, -1)` for a shaft.
    pub row: [(usize, f64); 2],
}

/// The rotation of a system in reduced coordinates (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    /// The node of each body.
    pub node_of: Vec<usize>,
    /// Polar inertia of each node (the sum of its bodies'), kg m^2.
    pub inertia: Vec<f64>,
    /// The reduced coordinates: the meshes, then the shafts, in system
    /// order.
    pub edges: Vec<Edge>,
    /// `M_q`, row-major, `k x k` for `k` edges.
    pub mass: Vec<f64>,
    /// `M_q^-1`, row-major: the inverse of [`mass`](Self::mass).
    pub inverse_mass: Vec<f64>,
    /// `Q`, the drive's generalized force on each coordinate (N for a
    /// mesh, N m for a shaft).
    pub load: Vec<f64>,
    /// Per node, `(num, den)` with `omega_n = omega_drive num / den`.
    ratio: Vec<(f64, f64)>,
    drive_node: usize,
    brake_node: usize,
}

impl Reduction {
    /// The reduction of `system`'s rotation; fails when its meshes and
    /// shafts do not join its bodies in one tree.
    pub fn of(system: &System) -> Result<Reduction, AssemblyError> {
        let n = system.bodies.len();
        // Nodes: bodies joined rigidly, numbered in the order of their
        // first body.
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for c in &system.couplings {
            if c.kind == CouplingKind::Rigid {
                let (a, b) = (
                    root(&mut parent, c.bodies[0]),
                    root(&mut parent, c.bodies[1]),
                );
                parent[a.max(b)] = a.min(b);
            }
        }
        let mut node_of = vec![usize::MAX; n];
        let mut count = 0;
        for i in 0..n {
            let r = root(&mut parent, i);
            if node_of[r] == usize::MAX {
                node_of[r] = count;
                count += 1;
            }
            node_of[i] = node_of[r];
        }
        let mut inertia = vec![0.0; count];
        let mut first = vec![true; count];
        for (i, b) in system.bodies.iter().enumerate() {
            let k = node_of[i];
            // The first body's inertia as it is, the others added.
            if first[k] {
                inertia[k] = b.polar_inertia;
                first[k] = false;
            } else {
                inertia[k] += b.polar_inertia;
            }
        }
        let mut edges = Vec::new();
        for (m, mesh) in system.meshes.iter().enumerate() {
            let radius = |b: usize| system.bodies[b].blank.expect("a gear").base_radius;
            let (a, b) = (node_of[mesh.pinion], node_of[mesh.gear]);
            if a == b {
                return Err(AssemblyError(format!(
                    "mesh {:?}: its gears turn as one (joined rigidly), so they cannot mesh",
                    mesh.name
                )));
            }
            edges.push(Edge {
                element: Element::Mesh(m),
                row: [(a, radius(mesh.pinion)), (b, -radius(mesh.gear))],
            });
        }
        for (c, coupling) in system.couplings.iter().enumerate() {
            if let CouplingKind::Shaft { .. } = coupling.kind {
                let (a, b) = (node_of[coupling.bodies[0]], node_of[coupling.bodies[1]]);
                if a == b {
                    return Err(AssemblyError(format!(
                        "coupling {:?}: its bodies are also joined rigidly",
                        coupling.name
                    )));
                }
                edges.push(Edge {
                    element: Element::Shaft(c),
                    row: [(a, 1.0), (b, -1.0)],
                });
            }
        }
        let drive_node = node_of[system.drive.driving];
        let brake_node = node_of[system.drive.braking];
        if drive_node == brake_node {
            return Err(AssemblyError(
                "the driving and the braking bodies turn as one".into(),
            ));
        }
        // The speed ratios from the driving node, along the tree.
        let ratio = tree_ratios(system, &node_of, &edges, count, drive_node)?;
        let k = edges.len();
        // A = R J^-1 R^T, each entry summed over the nodes in order.
        let mut a = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                let mut sum: Option<f64> = None;
                for (node, j_node) in inertia.iter().enumerate() {
                    let (gi, gj) = (coefficient(&edges[i], node), coefficient(&edges[j], node));
                    if gi == 0.0 || gj == 0.0 {
                        continue;
                    }
                    let term = gi * gj / j_node;
                    sum = Some(sum.map_or(term, |s| s + term));
                }
                a[i * k + j] = sum.unwrap_or(0.0);
            }
        }
        let mass = invert(&a, k).ok_or_else(|| {
            AssemblyError("the reduced mass matrix is singular (a body without inertia?)".into())
        })?;
        let inverse_mass =
            invert(&mass, k).ok_or_else(|| AssemblyError("the reduced mass is singular".into()))?;
        let mut reduction = Reduction {
            node_of,
            inertia,
            edges,
            mass,
            inverse_mass,
            load: Vec::new(),
            ratio,
            drive_node,
            brake_node,
        };
        reduction.load = reduction.loads(system);
        Ok(reduction)
    }

    /// Number of reduced coordinates.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether the rotation has no coordinate (never: a system has a mesh).
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// The index of the reduced coordinate of `element`, if it has one.
    pub fn coordinate_of(&self, element: Element) -> Option<usize> {
        self.edges.iter().position(|e| e.element == element)
    }

    /// Each body's speed, rev/min.
    pub fn speeds_rpm(&self, system: &System) -> Vec<f64> {
        let speed = system.drive.speed_rpm;
        self.node_of
            .iter()
            .map(|&k| {
                let (num, den) = self.ratio[k];
                speed * num / den
            })
            .collect()
    }

    /// The static torque on each body, N m: the driving torque on the
    /// driving body, `-T omega_drive / omega_brake` on the braking body
    /// (power in balance), zero on the others.
    pub fn body_torques(&self, system: &System) -> Vec<f64> {
        let t = system.drive.torque;
        let (num, den) = self.ratio[self.brake_node];
        (0..system.bodies.len())
            .map(|b| {
                if b == system.drive.driving {
                    t
                } else if b == system.drive.braking {
                    -(t * den / num)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The static torque on each node, N m (its bodies' summed).
    pub fn node_torques(&self, system: &System) -> Vec<f64> {
        let mut out = vec![0.0; self.inertia.len()];
        for (b, t) in self.body_torques(system).into_iter().enumerate() {
            if t != 0.0 {
                out[self.node_of[b]] += t;
            }
        }
        out
    }

    /// `Q`: with the braking node held, the drive's torque reflected onto
    /// each coordinate whose far side holds the driving node.
    fn loads(&self, system: &System) -> Vec<f64> {
        let t = system.drive.torque;
        let beyond = self.far_sides();
        self.edges
            .iter()
            .zip(&beyond)
            .map(|(e, &(child, holds_drive))| {
                if !holds_drive {
                    return 0.0;
                }
                // omega_drive / omega_child = den / num of the child.
                let (num, den) = self.ratio[child];
                t * den / num / coefficient(e, child)
            })
            .collect()
    }

    /// For each edge, the node on its side away from the braking node and
    /// whether the driving node lies on that side.
    fn far_sides(&self) -> Vec<(usize, bool)> {
        let count = self.inertia.len();
        // Depth from the braking node along the tree.
        let mut depth = vec![usize::MAX; count];
        let mut up = vec![usize::MAX; count]; // parent node
        depth[self.brake_node] = 0;
        let mut queue = std::collections::VecDeque::from([self.brake_node]);
        while let Some(k) = queue.pop_front() {
            for e in &self.edges {
                let [(a, _), (b, _)] = e.row;
                let next = if a == k {
                    b
                } else if b == k {
                    a
                } else {
                    continue;
                };
                if depth[next] == usize::MAX {
                    depth[next] = depth[k] + 1;
                    up[next] = k;
                    queue.push_back(next);
                }
            }
        }
        self.edges
            .iter()
            .map(|e| {
                let [(a, _), (b, _)] = e.row;
                let child = if depth[a] > depth[b] { a } else { b };
                // The driving node lies beyond the edge when the child is
                // on its path to the braking node.
                let mut k = self.drive_node;
                let mut holds = false;
                while k != usize::MAX {
                    if k == child {
                        holds = true;
                        break;
                    }
                    k = up[k];
                }
                (child, holds)
            })
            .collect()
    }
}

/// The coefficient of `node` in the row of `e` (zero when it has none).
pub fn coefficient(e: &Edge, node: usize) -> f64 {
    e.row
        .iter()
        .find(|(k, _)| *k == node)
        .map_or(0.0, |(_, g)| *g)
}

/// The speed ratio of every node to the driving node, `(num, den)`, along
/// the tree of `edges`; fails unless the edges join `count` nodes in one
/// tree.
fn tree_ratios(
    system: &System,
    node_of: &[usize],
    edges: &[Edge],
    count: usize,
    drive: usize,
) -> Result<Vec<(f64, f64)>, AssemblyError> {
    let mut ratio: Vec<Option<(f64, f64)>> = vec![None; count];
    ratio[drive] = Some((1.0, 1.0));
    let mut queue = std::collections::VecDeque::from([drive]);
    let mut used = 0;
    while let Some(k) = queue.pop_front() {
        for e in edges {
            let [(a, ga), (b, gb)] = e.row;
            let (from, to, g_from, g_to) = if a == k {
                (a, b, ga, gb)
            } else if b == k {
                (b, a, gb, ga)
            } else {
                continue;
            };
            if ratio[to].is_some() {
                continue;
            }
            used += 1;
            // g_from theta_from + g_to theta_to = 0 in a rigid turn:
            // omega_to = omega_from |g_from| / |g_to|.
            let (num, den) = ratio[from].expect("reached");
            ratio[to] = Some((num * g_from.abs(), den * g_to.abs()));
            queue.push_back(to);
        }
    }
    if ratio.iter().any(Option::is_none) {
        let apart: Vec<&str> = (0..system.bodies.len())
            .filter(|&b| ratio[node_of[b]].is_none())
            .map(|b| system.bodies[b].name.as_str())
            .collect();
        return Err(AssemblyError(format!(
            "{} turn apart from the driving body {}: every body needs a mesh or a coupling to the rest of the train",
            apart.join(", "),
            system.bodies[system.drive.driving].name
        )));
    }
    if used != edges.len() {
        return Err(AssemblyError(
            "the meshes and shafts make a loop; heligear integrates trains whose meshes and shafts form a tree (stages in series, idlers)".into(),
        ));
    }
    Ok(ratio.into_iter().map(|r| r.expect("reached")).collect())
}

/// The inverse of the `k x k` row-major matrix `a`, or `None` when it is
/// singular: one division for `k = 1`, Gauss-Jordan with partial pivoting
/// otherwise.
pub fn invert(a: &[f64], k: usize) -> Option<Vec<f64>> {
    if k == 1 {
        return (a[0] != 0.0 && a[0].is_finite()).then(|| vec![1.0 / a[0]]);
    }
    let m = nalgebra::DMatrix::from_row_slice(k, k, a);
    let inv = m.try_inverse()?;
    let out: Vec<f64> = (0..k * k).map(|i| inv[(i / k, i % k)]).collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}
