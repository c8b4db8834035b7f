//! Systems assembled from elements: bodies, meshes, supports, torsional
//! couplings and the drive's torques, with the map of coordinates every
//! other part of heligear reads.
//!
//! A [`System`] is a plain value in SI units, like [`GearPair`]: what a
//! config resolves to and what the model integrates. Its elements are
//!
//! - [`Body`]: a gear blank (teeth, mass, polar inertia, base radius), which
//!   moves along its mesh's line of action (transverse), along its axis
//!   (axial) and rotates; or a rotor (a motor, a load, a coupling hub),
//!   which only rotates;
//! - [`Mesh`]: two gear bodies in mesh, each mesh with its own excitation
//!   (stiffness, pitch error in all its forms, per-tooth deviations),
//!   backlash and damping;
//! - [`Mount`]: a support from a gear body to the ground in one direction
//!   ([`Support`]: a spring and damper, or rigid);
//! - [`Coupling`]: a torsional connection between two bodies, a shaft with
//!   stiffness and damping or a rigid joint (two gears on one shaft);
//! - [`Drive`]: the driving torque on one body and the braking torque, in
//!   static balance, on another, with the driving body's speed.
//!
//! The system owns its map of coordinates ([`CoordinateMap`]): the names
//! and units of the state, which coordinates carry supports, and which
//! channels and metrics exist. The rotation of a train is written in
//! reduced coordinates ([`rotation`]): one relative coordinate per mesh or
//! shaft that is independent of the others (the pair's
//! `x = r_bp theta_p - r_bg theta_g`), the rigid-body rotation removed
//! exactly.
//!
//! Today's pair is one such system: two gear bodies, one mesh, four mounts,
//! the pinion driven and the gear braked ([`System::of_pair`]).

pub mod map;
pub mod rotation;

use crate::excitation::Excitation;
use crate::params::{DampingScope, GearPair, Support};
use crate::vocab::Form;
use serde::Serialize;

pub use map::{
    BodyInfo, ChannelInfo, ChannelSource, Coordinate, CoordinateKind, CoordinateMap, MeshInfo,
    SupportInfo,
};
pub use rotation::Reduction;

/// The gear blank of a gear body: what its meshes and its translation
/// need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Blank {
    /// Number of teeth.
    pub teeth: u32,
    /// Translating mass, kg.
    pub mass: f64,
    /// Base circle radius, m.
    pub base_radius: f64,
}

/// One body of a system: a gear (with a blank, which translates and
/// rotates) or a rotor (rotation only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Body {
    /// Its name in configs and column names (`pinion`, `motor`).
    pub name: String,
    /// Its symbol in the names of its coordinates (`p` gives `y_p`, `z_p`).
    pub symbol: String,
    /// Polar moment of inertia about the axis, kg m^2.
    pub polar_inertia: f64,
    /// The gear blank, for a gear; `None` for a rotor.
    pub blank: Option<Blank>,
}

impl Body {
    /// Whether the body is a gear (it translates and meshes).
    pub fn is_gear(&self) -> bool {
        self.blank.is_some()
    }
}

/// Two gear bodies in mesh along their line of action.
///
/// The normal mesh deflection is
/// `delta_n = (x - y_a + y_b - e) cos(beta_b) + (z_a - z_b) sin(beta_b)`
/// with `x = r_ba theta_a - r_bb theta_b` (docs/model, chapters 2 and 11),
/// `a` the driving member (the pinion of the pair) and `b` the driven one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mesh {
    /// Its name (`mesh`, `stage1`).
    pub name: String,
    /// The driving member: index of a gear body.
    pub pinion: usize,
    /// The driven member: index of a gear body.
    pub gear: usize,
    /// Base helix angle `beta_b`, rad (negative for a left-hand pinion).
    pub base_helix_angle: f64,
    /// Stiffness and pitch error of this mesh.
    pub excitation: Excitation,
    /// Mesh damping `c_m`, N s/m.
    pub damping: f64,
    /// When the mesh damping acts.
    pub damping_scope: DampingScope,
    /// Half backlash `b_n` along the normal line of action, m.
    pub half_backlash: f64,
}

/// The direction a mount holds a gear body in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Along the line of action of the body's mesh (`y`).
    Transverse,
    /// Along the body's axis (`z`).
    Axial,
}

impl Direction {
    /// Both directions, in the order of the coordinates.
    pub const ALL: [Direction; 2] = [Direction::Transverse, Direction::Axial];

    /// `y` or `z`, the letter of its coordinates and channels.
    pub fn letter(self) -> &'static str {
        match self {
            Direction::Transverse => "y",
            Direction::Axial => "z",
        }
    }

    /// `transverse` or `axial`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Transverse => "transverse",
            Direction::Axial => "axial",
        }
    }
}

/// A support from a gear body to the ground in one direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mount {
    /// Index of the gear body held.
    pub body: usize,
    /// The direction it holds it in.
    pub direction: Direction,
    /// Its law: a spring and damper, or rigid.
    pub support: Support,
}

/// How a coupling joins the rotations of two bodies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingKind {
    /// A torsional spring and damper: torque `k phi + c phi'` for the twist
    /// `phi = theta_a - theta_b`.
    Shaft {
        /// Torsional stiffness, N m/rad.
        stiffness: f64,
        /// Torsional damping, N m s/rad.
        damping: f64,
    },
    /// The two turn as one (two gears on one shaft, a rotor on a gear).
    Rigid,
}

/// A torsional connection between two bodies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coupling {
    /// Its name (`input_shaft`).
    pub name: String,
    /// The two bodies, `[a, b]`: the twist is `theta_a - theta_b`.
    pub bodies: [usize; 2],
    /// A shaft or a rigid joint.
    pub kind: CouplingKind,
}

/// The drive: a torque on one body, the torque on another that balances it
/// statically, and the driving body's speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Drive {
    /// The body the driving torque acts on.
    pub driving: usize,
    /// The driving torque, N m, in the body's sense of rotation.
    pub torque: f64,
    /// The body the braking torque acts on.
    pub braking: usize,
    /// The driving body's speed, rev/min.
    pub speed_rpm: f64,
}

/// A system assembled from elements, every quantity in SI units.
///
/// Each body's angle is counted in its own sense of rotation under the
/// drive, so that every mesh's relative rotation is `r_ba theta_a - r_bb
/// theta_b` and a rigid turn of the whole train leaves it zero.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct System {
    /// The form whose units and names the system's outputs take.
    pub form: Form,
    /// The bodies, gears and rotors.
    pub bodies: Vec<Body>,
    /// The meshes.
    pub meshes: Vec<Mesh>,
    /// The supports of the gear bodies, two per gear (transverse, axial).
    pub mounts: Vec<Mount>,
    /// The torsional couplings.
    pub couplings: Vec<Coupling>,
    /// The driving and braking torques.
    pub drive: Drive,
}

/// Why a set of elements is not a system heligear can integrate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AssemblyError(pub String);

impl std::fmt::Display for AssemblyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for AssemblyError {}

impl System {
    /// The pair as a system: the bodies `pinion` (`p`) and `gear` (`g`),
    /// one mesh `mesh`, the four supports of its bodies, the pinion driven
    /// at its torque and speed and the gear braked in static balance.
    pub fn of_pair(pair: &GearPair) -> System {
        let body = |name: &str, symbol: &str, b: &crate::params::Body| Body {
            name: name.into(),
            symbol: symbol.into(),
            polar_inertia: b.polar_inertia,
            blank: Some(Blank {
                teeth: b.teeth,
                mass: b.mass,
                base_radius: b.base_radius,
            }),
        };
        let mounts = [
            (0, Direction::Transverse, pair.pinion.transverse),
            (1, Direction::Transverse, pair.gear.transverse),
            (0, Direction::Axial, pair.pinion.axial),
            (1, Direction::Axial, pair.gear.axial),
        ]
        .map(|(body, direction, support)| Mount {
            body,
            direction,
            support,
        });
        System {
            form: pair.form(),
            bodies: vec![
                body("pinion", "p", &pair.pinion),
                body("gear", "g", &pair.gear),
            ],
            meshes: vec![Mesh {
                name: "mesh".into(),
                pinion: 0,
                gear: 1,
                base_helix_angle: pair.base_helix_angle,
                excitation: pair.excitation.clone(),
                damping: pair.mesh_damping,
                damping_scope: pair.mesh_damping_scope,
                half_backlash: pair.half_backlash,
            }],
            mounts: mounts.to_vec(),
            couplings: Vec::new(),
            drive: Drive {
                driving: 0,
                torque: pair.pinion_torque,
                braking: 1,
                speed_rpm: pair.pinion_speed_rpm,
            },
        }
    }

    /// Checks that the elements make a system: names unique, every index a
    /// body of the right kind, every gear held in both directions once,
    /// every body turning with the drive, and the drive's bodies apart.
    pub fn check(&self) -> Result<(), AssemblyError> {
        let err = |m: String| Err(AssemblyError(m));
        let n = self.bodies.len();
        let mut names = std::collections::BTreeSet::new();
        for b in &self.bodies {
            if !names.insert(b.name.as_str()) {
                return err(format!("body {:?} is named twice", b.name));
            }
        }
        for m in &self.meshes {
            for (role, i) in [("pinion", m.pinion), ("gear", m.gear)] {
                match self.bodies.get(i) {
                    Some(b) if b.is_gear() => {}
                    Some(b) => {
                        return err(format!(
                            "mesh {:?}: its {role} {:?} is a rotor: a mesh joins two gears (give the body teeth, mass and base radius)",
                            m.name, b.name
                        ))
                    }
                    None => return err(format!("mesh {:?}: no body {i}", m.name)),
                }
            }
            if m.pinion == m.gear {
                return err(format!("mesh {:?}: a gear cannot mesh with itself", m.name));
            }
        }
        for (i, b) in self.bodies.iter().enumerate().filter(|(_, b)| b.is_gear()) {
            for d in Direction::ALL {
                let held = self
                    .mounts
                    .iter()
                    .filter(|m| m.body == i && m.direction == d)
                    .count();
                if held != 1 {
                    return err(format!(
                        "body {:?}: {held} {} supports (a gear is held once in each direction, by a spring or rigidly)",
                        b.name,
                        d.name()
                    ));
                }
            }
        }
        if let Some(m) = self.mounts.iter().find(|m| m.body >= n) {
            return err(format!("a support holds no body ({})", m.body));
        }
        for c in &self.couplings {
            let [a, b] = c.bodies;
            if a >= n || b >= n || a == b {
                return err(format!(
                    "coupling {:?}: it joins two different bodies",
                    c.name
                ));
            }
        }
        let d = &self.drive;
        if d.driving >= n || d.braking >= n || d.driving == d.braking {
            return err("the drive needs a driving and a braking body, apart".into());
        }
        Reduction::of(self).map(|_| ())
    }

    /// The map of coordinates of this system.
    pub fn map(&self) -> CoordinateMap {
        CoordinateMap::of(self)
    }

    /// The gear bodies, as indices into [`bodies`](Self::bodies).
    pub fn gears(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.bodies.len()).filter(|&i| self.bodies[i].is_gear())
    }

    /// The support of gear body `body` in direction `d`.
    pub fn support(&self, body: usize, d: Direction) -> Support {
        self.mounts
            .iter()
            .find(|m| m.body == body && m.direction == d)
            .map_or(Support::Rigid, |m| m.support)
    }

    /// The static torque on each body, N m, in its own sense of rotation:
    /// the driving torque, the braking torque that balances it (`-T_p r_bg
    /// / r_bp` through a pair's mesh), zero elsewhere.
    pub fn static_torques(&self) -> Vec<f64> {
        Reduction::of(self)
            .expect("a checked system")
            .body_torques(self)
    }

    /// The speed of each body, rev/min, from the driving body's through
    /// the ratios of the meshes (each in its own sense of rotation).
    pub fn speeds_rpm(&self) -> Vec<f64> {
        Reduction::of(self)
            .expect("a checked system")
            .speeds_rpm(self)
    }

    /// Mesh frequency of mesh `m`, rad/s: `2 pi z_p n_p / 60` of its pinion.
    pub fn mesh_frequency(&self, m: usize) -> f64 {
        let (z, n) = self.pinion_teeth_and_speed(m);
        2.0 * std::f64::consts::PI * z * n / 60.0
    }

    /// Mesh frequency of mesh `m`, Hz: `z_p n_p / 60` of its pinion.
    pub fn mesh_frequency_hz(&self, m: usize) -> f64 {
        let (z, n) = self.pinion_teeth_and_speed(m);
        z * n / 60.0
    }

    /// With per-tooth errors on mesh `m`, its tooth counts `(z_p, z_g)`,
    /// whose shaft orders the measures resolve; `None` otherwise.
    pub fn shaft_teeth(&self, m: usize) -> Option<[usize; 2]> {
        let mesh = &self.meshes[m];
        let teeth = |b: usize| self.bodies[b].blank.expect("a gear").teeth as usize;
        mesh.excitation
            .tooth_errors
            .as_ref()
            .map(|_| [teeth(mesh.pinion), teeth(mesh.gear)])
    }

    fn pinion_teeth_and_speed(&self, m: usize) -> (f64, f64) {
        let p = self.meshes[m].pinion;
        let teeth = self.bodies[p].blank.expect("a mesh joins gears").teeth as f64;
        (teeth, self.speeds_rpm()[p])
    }
}

#[cfg(test)]
mod tests;
