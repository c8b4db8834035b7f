//! The force law of a system, written once for every path that evaluates
//! it: `L` lanes (cases) at a time, each lane a case of the same topology.
//!
//! A [`Topology`] says where each mesh reads its bodies' coordinates and
//! which coordinates are shafts; [`LaneLaw`] holds each lane's
//! coefficients. [`accelerations`] evaluates, for every lane,
//!
//! ```text
//! per mesh e:  delta_n = (x_e - y_a + y_b - e_e) cos(beta_b) + (z_a - z_b) sin(beta_b)
//!              F_n = sum_m k_m f(delta_n - o_m) + c_m delta_n'
//! translation: q'' = (sum_e F_e g_e,q - c q' - k q) / m      (g: +-cos, +-sin)
//! rotation:    q'' = M_q^-1 (Q - f)                          (f: F_n cos(beta_b), k phi + c phi')
//! ```
//!
//! (docs/model, chapters 2 and 11). The pair is the topology
//! [`PairTopology`], known at compile time, so that its kernel has the
//! constant indices of a hand-written one; any other system is an
//! [`Assembled`] topology read at run time. Both run the same code, and a
//! sum starts from `-0.0` (`-0.0 + a = a` for every `a`), so the pair's
//! operations, and its bits, are those of its one-mesh equations.

// Lane loops index several arrays with the same lane `l`; that is the form
// the vectoriser reads best.
#![allow(clippy::needless_range_loop)]

pub use super::force::MeshCoefficients;
use super::force::{mesh_forces_lanes, support_acceleration};
use super::wide::{Isa, Portable, Wide};
use crate::system::rotation::{Element, Reduction};
use crate::system::{CoordinateKind, Direction, System};

/// Per-lane values, one array entry per lane.
pub type Lane<const L: usize> = [f64; L];

/// Where a mesh reads the coordinates of its two bodies: the translations
/// of its pinion (`a`) and gear (`b`) and its relative rotation `x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshPorts {
    /// Transverse coordinate of the pinion.
    pub ya: usize,
    /// Transverse coordinate of the gear.
    pub yb: usize,
    /// Axial coordinate of the pinion.
    pub za: usize,
    /// Axial coordinate of the gear.
    pub zb: usize,
    /// The mesh's relative rotation `x`.
    pub x: usize,
}

/// The shape of a system's force law: its coordinates, where its meshes
/// read them, and its shafts.
pub trait Topology {
    /// Coordinates `n`.
    fn coordinates(&self) -> usize;
    /// Translations (the first coordinates).
    fn translations(&self) -> usize;
    /// The meshes.
    fn meshes(&self) -> &[MeshPorts];
    /// The coordinate of each shaft's twist.
    fn shafts(&self) -> &[usize];
}

/// Coordinates of the pair, `[y_p, y_g, z_p, z_g, x]`: the length of
/// [`System::of_pair`](crate::system::System::of_pair)'s map, known at
/// compile time for the pair's kernel (the test
/// `the_pair_topology_is_the_pair_systems_map` holds them together).
pub const PAIR_COORDINATES: usize = 5;

/// Translations of the pair: its four supported directions.
pub const PAIR_TRANSLATIONS: usize = 4;

/// Entries of the pair's state: its coordinates and their rates.
pub const PAIR_STATE: usize = 2 * PAIR_COORDINATES;

/// The pair's topology: `[y_p, y_g, z_p, z_g, x]`, one mesh, no shaft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PairTopology;

/// The pair's one mesh.
const PAIR_MESH: [MeshPorts; 1] = [MeshPorts {
    ya: 0,
    yb: 1,
    za: 2,
    zb: 3,
    x: 4,
}];

impl Topology for PairTopology {
    #[inline(always)]
    fn coordinates(&self) -> usize {
        PAIR_COORDINATES
    }
    #[inline(always)]
    fn translations(&self) -> usize {
        PAIR_TRANSLATIONS
    }
    #[inline(always)]
    fn meshes(&self) -> &[MeshPorts] {
        &PAIR_MESH
    }
    #[inline(always)]
    fn shafts(&self) -> &[usize] {
        &[]
    }
}

/// The topology of an assembled system, read at run time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assembled {
    coordinates: usize,
    translations: usize,
    meshes: Vec<MeshPorts>,
    shafts: Vec<usize>,
}

impl Assembled {
    /// The topology of `system`.
    pub fn of(system: &System) -> Assembled {
        let map = system.map();
        let find = |want: CoordinateKind| {
            map.coordinates
                .iter()
                .position(|c| c.kind == want)
                .expect("the map has every coordinate")
        };
        let y = |body, direction| find(CoordinateKind::Translation { body, direction });
        let meshes = system
            .meshes
            .iter()
            .enumerate()
            .map(|(m, mesh)| MeshPorts {
                ya: y(mesh.pinion, Direction::Transverse),
                yb: y(mesh.gear, Direction::Transverse),
                za: y(mesh.pinion, Direction::Axial),
                zb: y(mesh.gear, Direction::Axial),
                x: find(CoordinateKind::Mesh { mesh: m }),
            })
            .collect();
        let shafts = map
            .coordinates
            .iter()
            .enumerate()
            .filter(|(_, c)| matches!(c.kind, CoordinateKind::Twist { .. }))
            .map(|(i, _)| i)
            .collect();
        Assembled {
            coordinates: map.len(),
            translations: map.translations,
            meshes,
            shafts,
        }
    }

    /// Whether this is the pair's topology (two gears, one mesh, no shaft).
    pub fn is_pair(&self) -> bool {
        self.coordinates == 5 && self.meshes == PAIR_MESH && self.shafts.is_empty()
    }
}

impl Topology for Assembled {
    fn coordinates(&self) -> usize {
        self.coordinates
    }
    fn translations(&self) -> usize {
        self.translations
    }
    fn meshes(&self) -> &[MeshPorts] {
        &self.meshes
    }
    fn shafts(&self) -> &[usize] {
        &self.shafts
    }
}

/// The coefficients of a case's force law (one lane).
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    /// Per coordinate: support stiffness, N/m (zero for a rotation).
    pub stiffness: Vec<f64>,
    /// Per coordinate: support damping, N s/m (zero for a rotation).
    pub damping: Vec<f64>,
    /// Per coordinate: `1 / m` of a translation (0 where its support is
    /// rigid, so that it never moves), 1/kg; zero for a rotation.
    pub inverse_mass: Vec<f64>,
    /// Per mesh.
    pub meshes: Vec<MeshCoefficients>,
    /// Per shaft: torsional stiffness, N m/rad, and damping, N m s/rad.
    pub shafts: Vec<(f64, f64)>,
    /// `Q`: the drive's generalized force on each rotation coordinate.
    pub load: Vec<f64>,
    /// `M_q^-1`, row-major over the rotation coordinates.
    pub inverse_mass_matrix: Vec<f64>,
}

impl Coefficients {
    /// The coefficients of `system`, in the order of its map.
    pub fn of(system: &System) -> Coefficients {
        let map = system.map();
        let reduction = Reduction::of(system).expect("a checked system");
        let n = map.len();
        let (mut stiffness, mut damping, mut inverse_mass) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, c) in map.coordinates.iter().enumerate() {
            if let CoordinateKind::Translation { body, direction } = c.kind {
                let s = system.support(body, direction);
                stiffness[i] = s.stiffness();
                damping[i] = s.damping();
                let mass = system.bodies[body].blank.expect("a gear").mass;
                inverse_mass[i] = if s.is_rigid() { 0.0 } else { 1.0 / mass };
            }
        }
        let meshes = system
            .meshes
            .iter()
            .map(|m| MeshCoefficients {
                cos_b: m.base_helix_angle.cos(),
                sin_b: m.base_helix_angle.sin(),
                half_backlash: m.half_backlash,
                damping: m.damping,
                separation_damping: m.damping_scope.separation_damping(m.damping),
            })
            .collect();
        let shafts = reduction
            .edges
            .iter()
            .filter_map(|e| match e.element {
                Element::Shaft(c) => match system.couplings[c].kind {
                    crate::system::CouplingKind::Shaft { stiffness, damping } => {
                        Some((stiffness, damping))
                    }
                    crate::system::CouplingKind::Rigid => None,
                },
                Element::Mesh(_) => None,
            })
            .collect();
        Coefficients {
            stiffness,
            damping,
            inverse_mass,
            meshes,
            shafts,
            load: reduction.load.clone(),
            inverse_mass_matrix: reduction.inverse_mass.clone(),
        }
    }

    /// Whether some mesh damps differently while its teeth are apart.
    pub fn scoped(&self) -> bool {
        self.meshes
            .iter()
            .any(|m| m.separation_damping != m.damping)
    }
}

/// [`Coefficients`] of `L` lanes, in arrays of capacity `N` coordinates.
#[derive(Debug, Clone)]
pub struct LaneLaw<const L: usize, const N: usize> {
    stiffness: [Lane<L>; N],
    damping: [Lane<L>; N],
    inverse_mass: [Lane<L>; N],
    meshes: Vec<LaneMesh<L>>,
    shafts: Vec<(Lane<L>, Lane<L>)>,
    load: [Lane<L>; N],
    /// `M_q^-1`, row-major over the rotation coordinates.
    minv: Vec<Lane<L>>,
}

/// [`MeshCoefficients`] of `L` lanes.
#[derive(Debug, Clone, Copy)]
struct LaneMesh<const L: usize> {
    cos_b: Lane<L>,
    sin_b: Lane<L>,
    half_backlash: Lane<L>,
    damping: Lane<L>,
    separation_damping: Lane<L>,
}

impl<const L: usize, const N: usize> LaneLaw<L, N> {
    /// The lanes' coefficients, each lane of the same topology.
    pub fn new(c: &[&Coefficients; L]) -> Self {
        let n = c[0].stiffness.len();
        assert!(n <= N, "{n} coordinates in a law of {N}");
        let per = |f: &dyn Fn(&Coefficients, usize) -> f64, len: usize| -> Vec<Lane<L>> {
            (0..len)
                .map(|i| std::array::from_fn(|l| f(c[l], i)))
                .collect()
        };
        let fixed = |v: Vec<Lane<L>>| -> [Lane<L>; N] {
            std::array::from_fn(|i| v.get(i).copied().unwrap_or([0.0; L]))
        };
        let k = c[0].load.len();
        let rotation_start = n - k;
        let mut load = [[0.0; L]; N];
        for j in 0..k {
            load[rotation_start + j] = std::array::from_fn(|l| c[l].load[j]);
        }
        LaneLaw {
            stiffness: fixed(per(&|c, i| c.stiffness[i], n)),
            damping: fixed(per(&|c, i| c.damping[i], n)),
            inverse_mass: fixed(per(&|c, i| c.inverse_mass[i], n)),
            meshes: (0..c[0].meshes.len())
                .map(|e| {
                    let lane = |f: &dyn Fn(&MeshCoefficients) -> f64| -> Lane<L> {
                        std::array::from_fn(|l| f(&c[l].meshes[e]))
                    };
                    LaneMesh {
                        cos_b: lane(&|m| m.cos_b),
                        sin_b: lane(&|m| m.sin_b),
                        half_backlash: lane(&|m| m.half_backlash),
                        damping: lane(&|m| m.damping),
                        separation_damping: lane(&|m| m.separation_damping),
                    }
                })
                .collect(),
            shafts: (0..c[0].shafts.len())
                .map(|s| {
                    (
                        std::array::from_fn(|l| c[l].shafts[s].0),
                        std::array::from_fn(|l| c[l].shafts[s].1),
                    )
                })
                .collect(),
            load,
            minv: per(&|c, i| c.inverse_mass_matrix[i], k * k),
        }
    }

    /// The half backlash of mesh `e`, per lane.
    pub fn half_backlash(&self, e: usize) -> Lane<L> {
        self.meshes[e].half_backlash
    }

    /// The support stiffness, damping and inverse mass of coordinate `i`.
    pub fn support(&self, i: usize) -> (Lane<L>, Lane<L>, Lane<L>) {
        (self.stiffness[i], self.damping[i], self.inverse_mass[i])
    }
}

/// The excitation of one mesh at one grid point, per lane: the stiffness
/// of each of the `S` terms of its force, its error and the error's rate.
#[derive(Debug, Clone, Copy)]
pub struct MeshPoint<const L: usize, const S: usize> {
    /// Stiffness of each term, N/m.
    pub stiffness: [Lane<L>; S],
    /// Pitch error `e`, m.
    pub error: Lane<L>,
    /// `e'`, m/s.
    pub error_rate: Lane<L>,
}

/// What the first stage of a step leaves for the record: per mesh (the
/// first `M` entries) the deflection, the force and the contact force.
#[derive(Debug, Clone, Copy)]
pub struct MeshStates<const L: usize, const N: usize> {
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: [Lane<L>; N],
    /// Normal mesh force `F_n`, N.
    pub force: [Lane<L>; N],
    /// `F_n` while the teeth are in contact, zero while apart, N.
    pub contact_force: [Lane<L>; N],
}

impl<const L: usize, const N: usize> Default for MeshStates<L, N> {
    fn default() -> Self {
        MeshStates {
            deflection: [[0.0; L]; N],
            force: [[0.0; L]; N],
            contact_force: [[0.0; L]; N],
        }
    }
}

/// The accelerations of every coordinate of `L` lanes at positions `q` and
/// velocities `v`, with each mesh's excitation `points[e]` and each mesh's
/// term openings `openings[e]` (zeros for one term); with `RECORD` the mesh
/// states go to `meshes` (the first stage of a step, which the record
/// reads; the others leave it alone). `SCOPED = false` when every mesh
/// damps in separation as in contact (no choice to make per stage).
///
/// Written on [`Wide`] values: every operation one IEEE operation per lane,
/// so each lane has the bits of the one-case evaluation (`L = 1`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn accelerations<
    T: Topology,
    const L: usize,
    const N: usize,
    const S: usize,
    const SCOPED: bool,
    const RECORD: bool,
    I: Isa,
>(
    topology: &T,
    law: &LaneLaw<L, N>,
    points: &[MeshPoint<L, S>],
    openings: &[[Lane<L>; S]],
    q: &[Lane<L>; N],
    v: &[Lane<L>; N],
    meshes: &mut MeshStates<L, N>,
) -> [Lane<L>; N] {
    let nt = topology.translations();
    let n = topology.coordinates();
    let ports = topology.meshes();
    let mesh_law = &law.meshes[..ports.len()];
    let w = |x: &Lane<L>| Wide::<L, I>::new(*x);
    let mut applied = [Wide::<L, I>::splat(-0.0); N];
    // The rotation's generalized forces, Q - f, from Q.
    let mut g: [Wide<L, I>; N] = law.load.map(Wide::new);
    for (e, (p, c)) in ports.iter().zip(mesh_law).enumerate() {
        let (point, opening) = (&points[e], &openings[e]);
        let (cos_b, sin_b) = (w(&c.cos_b), w(&c.sin_b));
        let d = deflection(
            [
                w(&q[p.x]),
                w(&q[p.ya]),
                w(&q[p.yb]),
                w(&q[p.za]),
                w(&q[p.zb]),
            ],
            w(&point.error),
            cos_b,
            sin_b,
        );
        let rate = deflection(
            [
                w(&v[p.x]),
                w(&v[p.ya]),
                w(&v[p.yb]),
                w(&v[p.za]),
                w(&v[p.zb]),
            ],
            w(&point.error_rate),
            cos_b,
            sin_b,
        );
        let (force, contact) = mesh_forces_lanes::<L, S, SCOPED, I>(
            w(&c.half_backlash),
            w(&c.damping),
            w(&c.separation_damping),
            &point.stiffness.map(Wide::new),
            &opening.map(Wide::new),
            d,
            rate,
        );
        let fy = force * cos_b;
        let fz = force * sin_b;
        // -F_n d(delta_n)/dq for q = y_a, y_b, z_a, z_b.
        applied[p.ya] += fy;
        applied[p.yb] -= fy;
        applied[p.za] -= fz;
        applied[p.zb] += fz;
        g[p.x] -= fy;
        if RECORD {
            meshes.deflection[e] = d.0;
            meshes.force[e] = force.0;
            meshes.contact_force[e] = Wide::select(contact, force, Wide::splat(0.0)).0;
        }
    }
    for (s, &j) in topology.shafts().iter().enumerate() {
        let (k, c) = &law.shafts[s];
        g[j] -= w(k) * w(&q[j]) + w(c) * w(&v[j]);
    }
    let mut a = [[0.0; L]; N];
    for i in 0..nt {
        a[i] = support_acceleration(
            applied[i],
            w(&law.damping[i]),
            w(&law.stiffness[i]),
            w(&q[i]),
            w(&v[i]),
            w(&law.inverse_mass[i]),
        )
        .0;
    }
    let k = n - nt;
    for r in 0..k {
        let mut sum = Wide::<L, I>::splat(-0.0);
        for c in 0..k {
            sum += w(&law.minv[r * k + c]) * g[nt + c];
        }
        a[nt + r] = sum.0;
    }
    a
}

/// The normal mesh deflection of the coordinates `[x, y_a, y_b, z_a, z_b]`
/// under the error `e`, `delta_n = (x - y_a + y_b - e) cos(beta_b) + (z_a -
/// z_b) sin(beta_b)`: the mesh's one formula (its rate is the same of the
/// velocities and `e'`). It is linear, so the coordinates' unit values give
/// its exact gradient.
#[inline(always)]
pub fn deflection<const L: usize, I: Isa>(
    q: [Wide<L, I>; 5],
    error: Wide<L, I>,
    cos_b: Wide<L, I>,
    sin_b: Wide<L, I>,
) -> Wide<L, I> {
    let [x, ya, yb, za, zb] = q;
    (x - ya + yb - error) * cos_b + (za - zb) * sin_b
}

/// [`deflection`] of one case.
#[inline(always)]
pub fn deflection_of(q: [f64; 5], error: f64, cos_b: f64, sin_b: f64) -> f64 {
    deflection::<1, Portable>(
        q.map(|x| Wide::new([x])),
        Wide::new([error]),
        Wide::new([cos_b]),
        Wide::new([sin_b]),
    )
    .0[0]
}
