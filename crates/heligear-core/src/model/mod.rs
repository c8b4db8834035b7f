//! The equations of motion: a system ready to integrate.
//!
//! The state of a system of `n` coordinates has `2 n` entries: the
//! coordinates of its map ([`CoordinateMap`]), then their velocities; the
//! pair's is `[y_p, y_g, z_p, z_g, x, y_p', y_g', z_p', z_g', x']` with `x =
//! r_bp theta_p - r_bg theta_g`. The force law is in [`law`], written once
//! for every path; the excitation of each mesh comes from its
//! [`Excitation`](crate::excitation::Excitation), tabulated on the RK4 grid
//! or evaluated at any time.

pub mod force;
pub mod law;
pub mod nondimensional;
pub mod wide;

use crate::excitation::{ExcitationTable, MeshInputs};
use crate::params::GearPair;
use crate::system::rotation::{coefficient, Element, Reduction};
use crate::system::{CoordinateMap, CouplingKind, Direction, System};
use law::{Assembled, Coefficients, LaneLaw, MeshPoint, MeshStates, Topology};

pub use force::backlash;
pub use nondimensional::NondimensionalModel;

/// Mesh quantities at one state and instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: f64,
    /// Normal mesh force `F_n`, N.
    pub force: f64,
    /// The force while the teeth are in contact, zero while apart, N.
    pub contact_force: f64,
}

/// What turns a mesh's force into each body's angular acceleration:
/// Newton's law on the body's node, `theta'' = (T - sum g f) / J`.
#[derive(Debug, Clone, PartialEq)]
struct NodeLaw {
    torque: f64,
    inertia: f64,
    /// `(mesh, g)`: the mesh's `F_n cos(beta_b)` times `g` is a torque on
    /// the node.
    meshes: Vec<(usize, f64)>,
    /// `(shaft, its coordinate, g)`: the shaft's torque times `g`.
    shafts: Vec<(usize, usize, f64)>,
}

/// A system ready to integrate: its map, its topology and force law, and
/// the excitation of each mesh tabulated on the RK4 half-step grid of one
/// period of the excitation.
#[derive(Debug, Clone)]
pub struct Model {
    system: System,
    map: std::sync::Arc<CoordinateMap>,
    topology: Assembled,
    coefficients: Coefficients,
    tables: Vec<ExcitationTable>,
    mesh_frequency: Vec<f64>,
    step: f64,
    nodes: Vec<NodeLaw>,
    node_of: Vec<usize>,
}

impl Model {
    /// The model of `system` with the excitation tabulated for
    /// `steps_per_period` RK4 steps per period of its first mesh.
    ///
    /// Every mesh of the system must mesh at the first one's frequency and
    /// repeat over the same cycle ([`Model::supports`]).
    ///
    /// Panics when its excitation tables cannot be allocated; see
    /// [`try_new`](Self::try_new).
    pub fn new(system: &System, steps_per_period: usize) -> Self {
        Model::try_new(system, steps_per_period).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`new`](Self::new), with the excitation tables allocated fallibly:
    /// a hunting-tooth cycle too long for the memory there is is an error,
    /// not an abort.
    pub fn try_new(
        system: &System,
        steps_per_period: usize,
    ) -> Result<Self, std::collections::TryReserveError> {
        if let Err(e) = Model::supports(system) {
            panic!("{e}");
        }
        let reduction = Reduction::of(system).expect("a checked system");
        let mesh_frequency: Vec<f64> = (0..system.meshes.len())
            .map(|m| system.mesh_frequency(m))
            .collect();
        let tables = system
            .meshes
            .iter()
            .zip(&mesh_frequency)
            .map(|(m, &w)| m.excitation.try_tabulate(steps_per_period, w))
            .collect::<Result<_, _>>()?;
        let (z, n) = {
            let p = system.meshes[0].pinion;
            let teeth = system.bodies[p].blank.expect("a gear").teeth as f64;
            (teeth, system.speeds_rpm()[p])
        };
        let mesh_period = 60.0 / (z * n);
        let map = system.map().shared();
        let nt = map.translations;
        let torques = reduction.node_torques(system);
        let nodes = (0..reduction.inertia.len())
            .map(|node| {
                let mut law = NodeLaw {
                    torque: torques[node],
                    inertia: reduction.inertia[node],
                    meshes: Vec::new(),
                    shafts: Vec::new(),
                };
                let mut shaft = 0;
                for (j, e) in reduction.edges.iter().enumerate() {
                    let g = coefficient(e, node);
                    match e.element {
                        Element::Mesh(m) if g != 0.0 => law.meshes.push((m, g)),
                        Element::Shaft(_) => {
                            if g != 0.0 {
                                law.shafts.push((shaft, nt + j, g));
                            }
                            shaft += 1;
                        }
                        Element::Mesh(_) => {}
                    }
                }
                law
            })
            .collect();
        Ok(Model {
            topology: Assembled::of(system),
            coefficients: Coefficients::of(system),
            map,
            tables,
            mesh_frequency,
            step: mesh_period / steps_per_period as f64,
            nodes,
            node_of: reduction.node_of,
            system: system.clone(),
        })
    }

    /// The model of the pair.
    pub fn of_pair(pair: &GearPair, steps_per_period: usize) -> Self {
        Model::new(&System::of_pair(pair), steps_per_period)
    }

    /// Whether the RK4 grid can carry `system`: every mesh at the frequency
    /// of the first, its excitation repeating over the same number of mesh
    /// periods (trains of other ratios tabulate over their common period).
    pub fn supports(system: &System) -> Result<(), String> {
        let f0 = system.mesh_frequency_hz(0);
        let c0 = system.meshes[0].excitation.period_mesh_periods();
        for (m, mesh) in system.meshes.iter().enumerate().skip(1) {
            if system.mesh_frequency_hz(m) != f0 || mesh.excitation.period_mesh_periods() != c0 {
                return Err(format!(
                    "mesh {:?} meshes at {} Hz against the first mesh's {f0} Hz: the RK4 grid holds meshes of one frequency and cycle",
                    mesh.name,
                    system.mesh_frequency_hz(m)
                ));
            }
        }
        Ok(())
    }

    /// The system this model integrates.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// Its map of coordinates.
    pub fn map(&self) -> &CoordinateMap {
        &self.map
    }

    /// Its map of coordinates, shared.
    pub fn map_arc(&self) -> std::sync::Arc<CoordinateMap> {
        self.map.clone()
    }

    /// Its topology.
    pub fn topology(&self) -> &Assembled {
        &self.topology
    }

    /// The coefficients of its force law.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coefficients
    }

    /// The excitation of mesh `m` on the RK4 grid.
    pub fn table(&self, m: usize) -> &ExcitationTable {
        &self.tables[m]
    }

    /// RK4 step, s.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Steps per mesh period.
    pub fn steps_per_period(&self) -> usize {
        self.tables[0].steps_per_mesh_period()
    }

    /// Mesh periods after which the excitation of every mesh repeats.
    pub fn period_mesh_periods(&self) -> usize {
        self.tables[0].period_mesh_periods()
    }

    /// Terms of the mesh forces: the most tooth pairs a mesh has at once.
    pub fn slots(&self) -> usize {
        self.tables.iter().map(|t| t.slots()).max().unwrap_or(1)
    }

    /// Mesh frequency of the first mesh, rad/s.
    pub fn mesh_frequency(&self) -> f64 {
        self.mesh_frequency[0]
    }

    /// Excitation of mesh `m` at its mesh phase `Omega t` (radians).
    pub fn excitation_at_phase(&self, m: usize, phase: f64) -> MeshInputs {
        self.system.meshes[m]
            .excitation
            .at_phase(phase, self.mesh_frequency[m])
    }

    /// Excitation of mesh `m` at time `t`, s.
    pub fn excitation(&self, m: usize, t: f64) -> MeshInputs {
        self.excitation_at_phase(m, self.mesh_frequency[m] * t)
    }

    /// Second time derivative of mesh `m`'s pitch error at its phase, m/s^2.
    pub fn error_acceleration_at_phase(&self, m: usize, phase: f64) -> f64 {
        self.system.meshes[m]
            .excitation
            .error_acceleration_at_phase(phase, self.mesh_frequency[m])
    }

    /// The static normal force of mesh `m`, N: the drive's force along its
    /// coordinate (`F_m = T_p / r_bp` for the pair) over `cos(beta_b)`.
    pub fn static_normal_force(&self, m: usize) -> f64 {
        let x = self.topology.meshes()[m].x - self.map.translations;
        self.coefficients.load[x] / self.coefficients.meshes[m].cos_b
    }

    /// The transmission error of mesh `m` with the flanks touching unloaded
    /// on the side the load presses: `+- b_n / cos(beta_b)`, m.
    pub fn flank_contact_transmission_error(&self, m: usize) -> f64 {
        let side = if self.static_normal_force(m) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let c = &self.coefficients.meshes[m];
        side * c.half_backlash / c.cos_b
    }

    /// The mesh state of mesh `m` (one term: no per-tooth pairs) with
    /// excitation `ex` at state `y`.
    pub fn mesh(&self, m: usize, ex: &MeshInputs, y: &[f64]) -> MeshState {
        let n = self.map.len();
        let p = self.topology.meshes()[m];
        let c = &self.coefficients.meshes[m];
        let deflection = law::deflection_of(
            [y[p.x], y[p.ya], y[p.yb], y[p.za], y[p.zb]],
            ex.error,
            c.cos_b,
            c.sin_b,
        );
        let rate = law::deflection_of(
            [
                y[n + p.x],
                y[n + p.ya],
                y[n + p.yb],
                y[n + p.za],
                y[n + p.zb],
            ],
            ex.error_rate,
            c.cos_b,
            c.sin_b,
        );
        let (force, contact) =
            force::mesh_forces_in::<1>(c, &[ex.stiffness], &[0.0], deflection, rate);
        MeshState {
            deflection,
            force,
            contact_force: if contact { force } else { 0.0 },
        }
    }

    /// The angular acceleration of body `b`, rad/s^2, for the meshes'
    /// normal forces `force(m)` and the state's entries `y(i)`: Newton's law
    /// on its node.
    #[inline]
    pub fn angular_acceleration(
        &self,
        b: usize,
        force: impl Fn(usize) -> f64,
        y: impl Fn(usize) -> f64,
    ) -> f64 {
        let node = &self.nodes[self.node_of[b]];
        let n = self.map.len();
        let mut t = node.torque;
        for &(m, g) in &node.meshes {
            let fy = force(m) * self.coefficients.meshes[m].cos_b;
            t -= g * fy;
        }
        for &(s, j, g) in &node.shafts {
            let (k, c) = self.coefficients.shafts[s];
            t -= g * (k * y(j) + c * y(n + j));
        }
        t / node.inertia
    }

    /// The right-hand side of state `y` with each mesh's excitation point
    /// and openings: the derivative `[v, a]` and the mesh states.
    pub fn rhs<const S: usize>(
        &self,
        points: &[MeshPoint<1, S>],
        openings: &[[[f64; 1]; S]],
        y: &[f64],
    ) -> (Vec<f64>, MeshStates<1, MAX_COORDINATES>) {
        let n = self.map.len();
        let law: LaneLaw<1, MAX_COORDINATES> = LaneLaw::new(&[&self.coefficients]);
        let q: [[f64; 1]; MAX_COORDINATES] =
            std::array::from_fn(|i| [if i < n { y[i] } else { 0.0 }]);
        let v: [[f64; 1]; MAX_COORDINATES] =
            std::array::from_fn(|i| [if i < n { y[n + i] } else { 0.0 }]);
        let mut meshes = MeshStates::default();
        let a = law::accelerations::<_, 1, MAX_COORDINATES, S, true, true, wide::Portable>(
            &self.topology,
            &law,
            points,
            openings,
            &q,
            &v,
            &mut meshes,
        );
        let mut out = Vec::with_capacity(2 * n);
        out.extend_from_slice(&y[n..2 * n]);
        out.extend((0..n).map(|i| a[i][0]));
        (out, meshes)
    }

    /// The right-hand side at time `t`, evaluating every mesh's excitation
    /// (and with per-tooth errors each pair in the zone) directly: the
    /// problem at any time, for the methods that do not step on the grid.
    pub fn derivative(&self, t: f64, y: &[f64]) -> Vec<f64> {
        let s = self.slots();
        let meshes: Vec<(MeshInputs, Vec<f64>, Vec<f64>)> = (0..self.system.meshes.len())
            .map(|e| {
                let ex = self.excitation(e, t);
                let (mut k, mut o) = match &self.system.meshes[e].excitation.tooth_errors {
                    None => (vec![ex.stiffness], vec![0.0]),
                    Some(teeth) => {
                        let (shares, errors) = teeth.pairs_at(t * self.system.mesh_frequency_hz(e));
                        let cos = self.coefficients.meshes[e].cos_b;
                        (
                            shares.iter().map(|v| ex.stiffness * v).collect(),
                            errors.iter().map(|v| v * cos).collect(),
                        )
                    }
                };
                k.resize(s, 0.0);
                o.resize(s, 0.0);
                (ex, k, o)
            })
            .collect();
        self.rhs_of(&meshes, y)
    }

    /// The right-hand side of state `y` with each mesh's excitation `ex`
    /// given (one term per mesh: no per-tooth pairs).
    pub fn derivative_with(&self, ex: &[MeshInputs], y: &[f64]) -> Vec<f64> {
        let points: Vec<MeshPoint<1, 1>> = ex
            .iter()
            .map(|e| MeshPoint {
                stiffness: [[e.stiffness]],
                error: [e.error],
                error_rate: [e.error_rate],
            })
            .collect();
        let openings = vec![[[0.0]]; ex.len()];
        self.rhs(&points, &openings, y).0
    }

    /// The right-hand side at half-step grid point `j` of the excitation's
    /// period (`0..=2 spp P`): point `j mod 2 spp` of mesh period `j / 2
    /// spp`, from the tables the kernel reads.
    pub fn derivative_on_grid(&self, j: usize, y: &[f64]) -> Vec<f64> {
        let grid = 2 * self.steps_per_period();
        let n = (j / grid) % self.period_mesh_periods();
        let s = self.slots();
        let meshes: Vec<(MeshInputs, Vec<f64>, Vec<f64>)> = self
            .tables
            .iter()
            .enumerate()
            .map(|(e, t)| {
                let ex = t.at(j % grid);
                let (mut k, mut o) = if t.slots() == 1 {
                    (vec![ex.stiffness], vec![0.0])
                } else {
                    let cos = self.coefficients.meshes[e].cos_b;
                    (
                        (0..t.slots())
                            .map(|m| t.slot_stiffness(j % grid, m))
                            .collect(),
                        (0..t.slots()).map(|m| t.opening(n, m) * cos).collect(),
                    )
                };
                k.resize(s, 0.0);
                o.resize(s, 0.0);
                (ex, k, o)
            })
            .collect();
        self.rhs_of(&meshes, y)
    }

    /// The right-hand side with each mesh's inputs, term stiffnesses and
    /// openings (of one length).
    fn rhs_of(&self, meshes: &[(MeshInputs, Vec<f64>, Vec<f64>)], y: &[f64]) -> Vec<f64> {
        fn run<const S: usize>(
            model: &Model,
            meshes: &[(MeshInputs, Vec<f64>, Vec<f64>)],
            y: &[f64],
        ) -> Vec<f64> {
            let points: Vec<MeshPoint<1, S>> = meshes
                .iter()
                .map(|(ex, k, _)| MeshPoint {
                    stiffness: std::array::from_fn(|m| [k[m]]),
                    error: [ex.error],
                    error_rate: [ex.error_rate],
                })
                .collect();
            let openings: Vec<[[f64; 1]; S]> = meshes
                .iter()
                .map(|(_, _, o)| std::array::from_fn(|m| [o[m]]))
                .collect();
            model.rhs(&points, &openings, y).0
        }
        match meshes[0].1.len() {
            1 => run::<1>(self, meshes, y),
            2 => run::<2>(self, meshes, y),
            3 => run::<3>(self, meshes, y),
            4 => run::<4>(self, meshes, y),
            5 => run::<5>(self, meshes, y),
            _ => run::<{ crate::excitation::MAX_SLOTS }>(self, meshes, y),
        }
    }

    /// Static equilibrium at `t = 0` with each mesh's mean stiffness, its
    /// teeth in contact on the side the load presses (the drive flanks for
    /// a positive torque, and touching them when unloaded), every shaft
    /// twisted by the torque it carries, zero velocities.
    pub fn static_equilibrium(&self) -> Vec<f64> {
        let n = self.map.len();
        let nt = self.map.translations;
        let c = &self.coefficients;
        let mut applied = vec![-0.0; nt];
        for (e, p) in self.topology.meshes().iter().enumerate() {
            let mc = &c.meshes[e];
            let fy = c.load[p.x - nt];
            let fz = fy * mc.sin_b / mc.cos_b;
            applied[p.ya] += fy;
            applied[p.yb] -= fy;
            applied[p.za] -= fz;
            applied[p.zb] += fz;
        }
        let mut s = vec![0.0; 2 * n];
        for (i, coordinate) in self.map.coordinates.iter().enumerate().take(nt) {
            if let crate::system::CoordinateKind::Translation { body, direction } = coordinate.kind
            {
                s[i] = self
                    .system
                    .support(body, direction)
                    .static_displacement(applied[i]);
            }
        }
        for (e, p) in self.topology.meshes().iter().enumerate() {
            let mesh = &self.system.meshes[e];
            let mc = &c.meshes[e];
            let fnorm = c.load[p.x - nt] / mc.cos_b;
            let side = if fnorm < 0.0 { -1.0 } else { 1.0 };
            let delta = side * mesh.half_backlash + fnorm / mesh.excitation.mesh_stiffness.mean;
            let mut e0 = self.excitation_at_phase(e, 0.0).error;
            if let Some(teeth) = &mesh.excitation.tooth_errors {
                // The pairs in the zone at t = 0 in proportion to their shares.
                let (shares, errors) = teeth.pairs_at(0.0);
                e0 += shares.iter().zip(&errors).map(|(s, e)| s * e).sum::<f64>();
            }
            s[p.x] = (delta - (s[p.za] - s[p.zb]) * mc.sin_b) / mc.cos_b + s[p.ya] - s[p.yb] + e0;
        }
        for (k, &j) in self.topology.shafts().iter().enumerate() {
            let (stiffness, _) = c.shafts[k];
            s[j] = c.load[j - nt] / stiffness;
        }
        s
    }

    /// The gear bodies' translations' supports, as the map orders them.
    pub fn support_direction(&self, i: usize) -> Option<(usize, Direction)> {
        match self.map.coordinates[i].kind {
            crate::system::CoordinateKind::Translation { body, direction } => {
                Some((body, direction))
            }
            _ => None,
        }
    }

    /// Whether a coupling of the system is a shaft.
    pub fn has_shafts(&self) -> bool {
        self.system
            .couplings
            .iter()
            .any(|c| matches!(c.kind, CouplingKind::Shaft { .. }))
    }
}

/// The most coordinates a system has in the one-case evaluations of
/// [`Model::rhs`].
pub const MAX_COORDINATES: usize = 64;

/// The 10-entry state of the pair.
pub type State = nalgebra::SVector<f64, { law::PAIR_STATE }>;

/// The model as a first-order system of `N` states for the methods of
/// [`integrate`](crate::integrate): any system, `N` its
/// [`state_len`](CoordinateMap::state_len) (10 for the pair, 12 for a pair
/// with a shaft); another `N` is refused.
impl<const N: usize> crate::integrate::System<N> for Model {
    /// The right-hand side at time `t` ([`Model::derivative`]).
    fn derivative(&self, t: f64, y: &nalgebra::SVector<f64, N>) -> nalgebra::SVector<f64, N> {
        self.check_len(N);
        nalgebra::SVector::from_column_slice(&Model::derivative(self, t, y.as_slice()))
    }
}

impl<const N: usize> crate::integrate::GridSystem<N> for Model {
    /// The right-hand side at half-step grid point `j`
    /// ([`Model::derivative_on_grid`]).
    fn derivative_on_grid(
        &self,
        j: usize,
        y: &nalgebra::SVector<f64, N>,
    ) -> nalgebra::SVector<f64, N> {
        self.check_len(N);
        nalgebra::SVector::from_column_slice(&Model::derivative_on_grid(self, j, y.as_slice()))
    }
}

impl Model {
    fn check_len(&self, n: usize) {
        let len = self.map().state_len();
        assert_eq!(
            n, len,
            "a state of {n} entries for a system of {len} (its map's state_len)"
        );
    }
}
