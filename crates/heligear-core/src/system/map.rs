//! The map of a system's coordinates: what every entry of the state is,
//! its name and unit, which coordinates carry supports, and which channels
//! and per-element measures the system has.
//!
//! The order is the state's: the transverse coordinate of every gear body
//! (in body order), the axial ones, then the reduced rotation (the meshes,
//! then the shafts, [`super::rotation`]); the velocities follow in the same
//! order. The pair's map is `[y_p, y_g, z_p, z_g, x]` with the channels
//! `pinion_y, gear_y, pinion_z, gear_z, torsional` and the supports
//! `pinion_y .. gear_z`.
//!
//! Names follow from the elements: a gear body `b` with symbol `s` has the
//! coordinates `y_s`, `z_s` and the channels `b_y`, `b_z`; a mesh `m` has
//! the coordinate `x_m` and the channel `m_torsional`, or `x` and
//! `torsional` when it is the system's only mesh; a shaft `c` has `phi_c`.

use super::rotation::{Element, Reduction};
use super::{Direction, System};
use crate::vocab::{Form, DIMENSIONLESS};
use serde::Serialize;

/// What a coordinate measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CoordinateKind {
    /// The translation of gear body `body` in `direction`, m.
    Translation {
        /// The body.
        body: usize,
        /// Transverse or axial.
        direction: Direction,
    },
    /// The relative rotation of mesh `mesh` along its line of action, m.
    Mesh {
        /// The mesh.
        mesh: usize,
    },
    /// The twist of shaft `coupling`, rad.
    Twist {
        /// The coupling.
        coupling: usize,
    },
}

/// One coordinate of the state.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Coordinate {
    /// Its name in messages and columns (`y_p`, `x`, `phi_input`).
    pub name: String,
    /// Its unit: `m` or `rad`.
    pub unit: &'static str,
    /// What it measures.
    pub kind: CoordinateKind,
}

/// What a channel's acceleration is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChannelSource {
    /// The acceleration of coordinate `i` (a translation).
    Coordinate(usize),
    /// The dynamic transmission-error acceleration `(x - e)''` of mesh `m`.
    Torsional(usize),
}

/// One acceleration channel.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ChannelInfo {
    /// Its name, as options name it: `pinion_y`, `torsional`.
    pub name: String,
    /// The stem of its columns: its name, or `delta_pp` (`delta''`) for
    /// the torsional channel of the dimensionless form.
    pub stem: String,
    /// What it measures, for figure titles: `pinion transverse (y)`.
    pub label: String,
    /// The body and direction, or the mesh: `pinion transverse`.
    pub kind: String,
    /// The acceleration it records: `y_p''`, `(x - e)''`.
    pub symbol: String,
    /// Where it comes from.
    pub source: ChannelSource,
}

/// One support of a gear body, whose force `k q + c q'` is measured.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SupportInfo {
    /// Its name: the body and the direction, `pinion_y`.
    pub name: String,
    /// The coordinate it holds.
    pub coordinate: usize,
    /// The mesh whose force it carries (the first mesh of its body).
    pub mesh: usize,
}

/// One body, for its angular acceleration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct BodyInfo {
    /// Its name.
    pub name: String,
}

/// One mesh, for its per-mesh measures.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MeshInfo {
    /// Its name.
    pub name: String,
    /// The prefix of its measures' columns: empty for a system's only
    /// mesh (`kv_peak`), `NAME_` otherwise (`stage1_kv_peak`).
    pub prefix: String,
    /// Its relative-rotation coordinate.
    pub coordinate: usize,
    /// The names of its pinion and gear bodies (the shaft orders of its
    /// spectra: `pinion_order`, `gear_order`).
    pub bodies: [String; 2],
}

/// The map of a system's coordinates (see the module).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct CoordinateMap {
    /// The form of the system's units and names.
    pub form: Form,
    /// The coordinates, in state order.
    pub coordinates: Vec<Coordinate>,
    /// Coordinates that are translations (they come first).
    pub translations: usize,
    /// The acceleration channels, in output order.
    pub channels: Vec<ChannelInfo>,
    /// The supports, in output order (the translations').
    pub supports: Vec<SupportInfo>,
    /// The meshes.
    pub meshes: Vec<MeshInfo>,
    /// The bodies, in system order.
    pub bodies: Vec<BodyInfo>,
}

impl CoordinateMap {
    /// The map of `system` (a checked one).
    pub fn of(system: &System) -> CoordinateMap {
        let reduction = Reduction::of(system).expect("a checked system");
        let gears: Vec<usize> = system.gears().collect();
        let mut coordinates = Vec::new();
        for d in Direction::ALL {
            for &b in &gears {
                coordinates.push(Coordinate {
                    name: format!("{}_{}", d.letter(), system.bodies[b].symbol),
                    unit: "m",
                    kind: CoordinateKind::Translation {
                        body: b,
                        direction: d,
                    },
                });
            }
        }
        let translations = coordinates.len();
        let one_mesh = system.meshes.len() == 1;
        for e in &reduction.edges {
            coordinates.push(match e.element {
                Element::Mesh(m) => Coordinate {
                    name: if one_mesh {
                        "x".into()
                    } else {
                        format!("x_{}", system.meshes[m].name)
                    },
                    unit: "m",
                    kind: CoordinateKind::Mesh { mesh: m },
                },
                Element::Shaft(c) => Coordinate {
                    name: format!("phi_{}", system.couplings[c].name),
                    unit: "rad",
                    kind: CoordinateKind::Twist { coupling: c },
                },
            });
        }
        let meshes: Vec<MeshInfo> = system
            .meshes
            .iter()
            .enumerate()
            .map(|(m, mesh)| MeshInfo {
                name: mesh.name.clone(),
                prefix: if one_mesh {
                    String::new()
                } else {
                    format!("{}_", mesh.name)
                },
                coordinate: translations
                    + reduction
                        .coordinate_of(Element::Mesh(m))
                        .expect("every mesh is a coordinate"),
                bodies: [
                    system.bodies[mesh.pinion].name.clone(),
                    system.bodies[mesh.gear].name.clone(),
                ],
            })
            .collect();
        let mut channels = Vec::new();
        let mut supports = Vec::new();
        for (i, c) in coordinates.iter().enumerate().take(translations) {
            let CoordinateKind::Translation { body, direction } = c.kind else {
                continue;
            };
            let b = &system.bodies[body];
            let name = format!("{}_{}", b.name, direction.letter());
            channels.push(ChannelInfo {
                name: name.clone(),
                stem: name.clone(),
                label: format!("{} {} ({})", b.name, direction.name(), direction.letter()),
                kind: format!("{} {}", b.name, direction.name()),
                symbol: format!("{}''", c.name),
                source: ChannelSource::Coordinate(i),
            });
            let mesh = system
                .meshes
                .iter()
                .position(|m| m.pinion == body || m.gear == body)
                .expect("a gear meshes");
            supports.push(SupportInfo {
                name,
                coordinate: i,
                mesh,
            });
        }
        for (m, info) in meshes.iter().enumerate() {
            let x = &coordinates[info.coordinate].name;
            channels.push(ChannelInfo {
                name: format!("{}torsional", info.prefix),
                stem: if system.form == Form::Dimensionless {
                    "delta_pp".into()
                } else {
                    format!("{}torsional", info.prefix)
                },
                label: if one_mesh {
                    "torsional, along the line of action".into()
                } else {
                    format!(
                        "mesh {} torsional, along its line of action",
                        system.meshes[m].name
                    )
                },
                kind: if one_mesh {
                    "torsional".into()
                } else {
                    format!("{} torsional", system.meshes[m].name)
                },
                symbol: format!("({x} - e)''"),
                source: ChannelSource::Torsional(m),
            });
        }
        if system.form == Form::Dimensionless {
            // The dimensionless form is the torsional coordinate alone: its
            // supports are rigid and have no channels or columns.
            channels.retain(|c| matches!(c.source, ChannelSource::Torsional(_)));
            supports.clear();
        }
        CoordinateMap {
            form: system.form,
            coordinates,
            translations,
            channels,
            supports,
            meshes,
            bodies: system
                .bodies
                .iter()
                .map(|b| BodyInfo {
                    name: b.name.clone(),
                })
                .collect(),
        }
    }

    /// The map of every pair in `form`: a pair's map depends on its form
    /// alone (its names and sizes), not on its numbers.
    pub fn of_pair(form: Form) -> CoordinateMap {
        let mut map = System::of_pair(&crate::params::GearPair::nominal()).map();
        if form == Form::Dimensionless {
            map.form = form;
            map.channels
                .retain(|c| matches!(c.source, ChannelSource::Torsional(_)));
            for c in &mut map.channels {
                c.stem = "delta_pp".into();
            }
            map.supports.clear();
        }
        map
    }

    /// This map shared: the one `Arc` of every equal map, so that the
    /// records and metrics of a study point at one map and what is made of
    /// it once (the metrics' column names) is found again by it.
    pub fn shared(self) -> std::sync::Arc<CoordinateMap> {
        use std::sync::{Arc, Mutex};
        static MAPS: Mutex<Vec<Arc<CoordinateMap>>> = Mutex::new(Vec::new());
        let mut maps = MAPS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(m) = maps.iter().find(|m| ***m == self) {
            return m.clone();
        }
        let m = Arc::new(self);
        maps.push(m.clone());
        m
    }

    /// The torsional channel of mesh `m`.
    pub fn torsional(&self, m: usize) -> usize {
        self.channels
            .iter()
            .position(|c| c.source == ChannelSource::Torsional(m))
            .expect("every mesh has a torsional channel")
    }

    /// The channel of coordinate `i` (a translation), if the form has it.
    pub fn channel_of(&self, i: usize) -> Option<usize> {
        self.channels
            .iter()
            .position(|c| c.source == ChannelSource::Coordinate(i))
    }

    /// Number of coordinates `N` (the state has `2 N` entries).
    pub fn len(&self) -> usize {
        self.coordinates.len()
    }

    /// Whether the map has no coordinate (never, for a system).
    pub fn is_empty(&self) -> bool {
        self.coordinates.is_empty()
    }

    /// Entries of the state: the coordinates and their velocities.
    pub fn state_len(&self) -> usize {
        2 * self.len()
    }

    /// The names of the state's entries, for messages: `y_p`, ..., `x`,
    /// `y_p'`, ..., `x'`.
    pub fn state_names(&self) -> Vec<String> {
        let q = self.coordinates.iter().map(|c| c.name.clone());
        let v = self.coordinates.iter().map(|c| format!("{}'", c.name));
        q.chain(v).collect()
    }

    /// The state entries of the state tables (Poincaré section, final
    /// states) as `(index, column, unit)`: every entry, named with its unit
    /// (`y_p_m`, `x_m_s`, `phi_input_rad`), in the physical form; in the
    /// dimensionless form the mesh coordinates alone (`x`, `dx_dtau`), whose
    /// other entries rigid supports hold at zero.
    pub fn state_columns(&self) -> Vec<(usize, String, &'static str)> {
        let n = self.len();
        match self.form {
            Form::Physical => {
                let q = self
                    .coordinates
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (i, format!("{}_{}", c.name, c.unit), c.unit));
                let v = self.coordinates.iter().enumerate().map(|(i, c)| {
                    let unit = if c.unit == "m" { "m/s" } else { "rad/s" };
                    (n + i, format!("{}_{}_s", c.name, c.unit), unit)
                });
                q.chain(v).collect()
            }
            Form::Dimensionless => {
                let x = self.meshes[0].coordinate;
                vec![
                    (x, "x".to_string(), DIMENSIONLESS),
                    (n + x, "dx_dtau".to_string(), DIMENSIONLESS),
                ]
            }
        }
    }

    /// The position of the channel named `name`.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }
}
