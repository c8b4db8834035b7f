//! # heligear-core
//!
//! Nonlinear dynamics of a helical gear pair with manufacturing pitch error:
//! a 6-DOF bending-torsion-axial lumped model (transverse, axial and rotational
//! motion of pinion and gear) with time-varying mesh stiffness, mesh damping,
//! backlash and a sinusoidal pitch error, integrated with fixed-step RK4.
//!
//! The model is documented in the repository's `docs/` folder
//! (`docs/README.md`). Everything inside is SI.
//!
//! ```
//! use heligear_core::{Config, simulate};
//!
//! // The baseline pair, from its gear geometry.
//! let text = include_str!("../../../configs/baseline.toml");
//! let mut config = Config::from_toml_str(text, "baseline.toml").unwrap();
//! config.set("solver.transient_mesh_periods", "50").unwrap();
//! let study = config.study().unwrap();
//! assert_eq!(study.case_count(), 7); // pitch-error scales 0, 1, 3, ..., 11
//! let case = study.case(6); // scale 11: e_r = 11 x 6.5 um
//! let sim = simulate(&case.pair, &case.solver).unwrap();
//! // The channels are the system's map's: the pair's torsional one is
//! // that of its one mesh.
//! let torsional = sim.amplitudes(sim.map.torsional(0));
//! // With a large pitch error the mesh frequency dominates the torsional
//! // spectrum (5.6 g at order 1 against 0.6 g at order 2).
//! assert!(torsional.mesh_orders[0] > 5.0 * torsional.mesh_orders[1]);
//! ```
//!
//! ## Layers
//!
//! Each layer uses only the layers above it:
//!
//! 1. vocabulary: [`vocab`] (forms, units), [`error`];
//! 2. parameters and model: [`params`] ([`GearPair`], [`Support`](params::Support)),
//!    [`system`] (systems assembled from bodies, meshes, supports and
//!    couplings, with their map of coordinates),
//!    [`excitation`] ([`Excitation`](excitation::Excitation): stiffness,
//!    pitch error and their period), [`model`] (the force law once, in
//!    [`model::force`]), [`modal`], [`geometry`];
//! 3. solve: [`integrate`] (RK4, independent of gears), [`solve`] (the
//!    batched kernel, one case or several, recorders);
//! 4. measures: [`measures`] (amplitudes, spectra, regime, metrics, the
//!    summary path);
//! 5. study: [`study`] (configs, cases, sweeps, continuation, typed
//!    outcomes), with its thread pools from [`pool`];
//! 6. analysis: [`analysis`] (jumps, hysteresis, inverse estimate, the
//!    paper's claims);
//! 7. layout: [`layout`] (file names, column schemas, the CSV encoding of
//!    the records), for the fronts.

#![deny(missing_docs)]

pub mod analysis;
pub mod error;
pub mod excitation;
pub mod fourier;
pub mod geometry;
pub mod input;
pub mod integrate;
pub mod layout;
pub mod measures;
pub mod memory;
pub mod modal;
pub mod model;
pub mod params;
pub mod pool;
pub mod solve;
pub mod study;
pub mod system;
pub mod vocab;

pub use error::{ConfigError, SimulationError};
pub use measures::{simulate_summary, simulate_summary_from, Amplitudes, Metrics, Summary};
pub use params::{GearPair, Nondimensional};
pub use solve::{simulate, simulate_from, InitialState, Simulation, SolverSettings};
pub use study::config::Config;
pub use study::{Case, CaseReport, Study};
pub use vocab::{Form, STANDARD_GRAVITY};

/// Version of heligear.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
