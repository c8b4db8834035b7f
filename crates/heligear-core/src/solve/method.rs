//! The method side of the seam between the problem and the method.
//!
//! A [`Problem`](super::Problem) (the pair or any system, with its
//! excitation) gives its force law at any time or phase
//! ([`Model::derivative`](crate::model::Model::derivative),
//! [`Model::derivative_with`](crate::model::Model::derivative_with) at the
//! excitation of a phase). A method turns a problem into a record:
//!
//! - [`Method::Rk4`]: fixed-step classical Runge-Kutta on a grid of
//!   `steps_per_mesh_period` steps per mesh period, its excitation tabulated
//!   once on that grid, several cases in the lanes of one kernel
//!   ([`kernel`](super::kernel), [`lanes`](super::lanes)).
//!
//! A study names its method with `solver.method` (`"rk4"` unless given).
//! A new method is a variant here, its name in [`Method::NAMES`], and one
//! module of `solve` that calls the same force law; [`run_batch`](super)
//! sends each batch to its method.

use serde::Serialize;

/// How a case is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Fixed-step classical Runge-Kutta through a transient and a record.
    #[default]
    Rk4,
}

impl Method {
    /// Every method, in the order of [`NAMES`](Self::NAMES).
    pub const ALL: [Method; 1] = [Method::Rk4];

    /// The names of the methods in configs (`solver.method`).
    pub const NAMES: [&'static str; 1] = ["rk4"];

    /// Its name in configs.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
        }
    }

    /// The method of that name.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether it is the default method (not written into the settings'
    /// JSON, so that fingerprints of studies made before the key stay).
    pub fn is_default(&self) -> bool {
        *self == Method::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_is_found_by_its_name() {
        for (m, n) in Method::ALL.iter().zip(Method::NAMES) {
            assert_eq!(m.name(), n);
            assert_eq!(Method::from_name(n), Some(*m));
        }
        assert_eq!(Method::from_name("euler"), None);
        assert_eq!(Method::default(), Method::Rk4);
    }
}
