//! Physics checks of heligear-core against independent references.
//! One test binary; each module states its reference and tolerance.

mod batch;
mod common;
mod convergence;
mod dynamics;
mod forces;
mod frequency_response;
mod geometric_baseline;
mod limits;
mod mesh_damping;
mod modes;
mod nondimensional;
mod plans;
mod systems;
mod tooth_errors;
mod tooth_inputs;
