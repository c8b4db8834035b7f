//! # heligear-core
//!
//! Nonlinear dynamics of a helical gear pair with manufacturing pitch error:
//! a 6-DOF bending-torsion-axial lumped model (transverse, axial and rotational
//! motion of pinion and gear) with time-varying mesh stiffness, mesh damping,
//! backlash and a sinusoidal pitch error, integrated with fixed-step RK4.
//!
//! The physics follows `MODEL.md` of the project. Everything inside is SI.
//!
//! ```
//! use heligear_core::{Channel, Config, simulate};
//!
//! // The baseline pair of MODEL.md section 8, from its gear geometry.
//! let text = include_str!("../../../configs/baseline.toml");
//! let mut config = Config::from_toml_str(text, "baseline.toml").unwrap();
//! config.set("solver.transient_mesh_periods", "50").unwrap();
//! let study = config.study().unwrap();
//! assert_eq!(study.cases.len(), 7); // pitch-error scales 0, 1, 3, ..., 11
//! let case = &study.cases[6]; // scale 11: e_r = 11 x 6.5 um
//! let sim = simulate(&case.pair, &case.solver).unwrap();
//! let torsional = sim.amplitudes(Channel::Torsional);
//! // With a large pitch error the mesh frequency dominates the torsional
//! // spectrum (5.6 g at order 1 against 0.6 g at order 2).
//! assert!(torsional.mesh_orders[0] > 5.0 * torsional.mesh_orders[1]);
//! ```
//!
//! Modules:
//! - [`params`]: resolved SI parameters ([`GearPair`]) and the non-dimensional set;
//! - [`config`]: TOML configs, overrides and validation into [`Study`] cases;
//! - [`model`]: the equations of motion on `nalgebra::SVector<f64, 10>`;
//! - [`integrate`]: fixed-step RK4, independent of gears;
//! - [`simulate`](mod@simulate): one case from equilibrium to its outputs;
//! - [`spectrum`]: single-sided amplitude spectra;
//! - [`modal`]: natural frequencies and mode shapes of the linearised model;
//! - [`sweep`]: parallel cases and the summary row;
//! - [`batch`]: several cases integrated at once (SIMD lanes), bit-identical to one.

#![deny(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod claims;
pub mod config;
pub mod continuation;
pub mod derived;
pub mod error;
pub mod geometry;
pub mod integrate;
pub mod modal;
pub mod model;
pub mod params;
pub mod simulate;
pub mod spectrum;
mod stats;
pub mod sweep;

pub use config::{Case, Config, Study};
pub use error::{ConfigError, SimulationError};
pub use params::{GearPair, Nondimensional};
pub use simulate::{
    simulate, simulate_from, simulate_summary, simulate_summary_from, Channel, InitialState,
    Simulation, SolverSettings, Summary,
};

/// Version of heligear.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
