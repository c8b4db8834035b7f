//! The non-dimensional form: the same model in units of `b'` (the half
//! backlash), `1/omega_n` and `m_e`, with `delta_5 = (x - e)/b'` in place of
//! `x`.
//!
//! It is not a second implementation of the equations of motion: it scales
//! the pair ([`GearPair::scaled`]) and evaluates the one force law of
//! [`super::law`] through [`Model`], so every form of the
//! excitation (higher harmonics included) and every support (rigid ones
//! included) is the same in both forms.

use super::law::{PAIR_COORDINATES as P, PAIR_STATE};
use super::{Model, State};
use crate::integrate::System;
use crate::params::{GearPair, Nondimensional};

/// The pair's mesh coordinate `x`, the last of its coordinates.
const X: usize = P - 1;

/// The non-dimensional model, integrated in `tau = omega_n t` with state
/// `[delta_1..delta_5, their tau-derivatives]`, `delta_1..4 = y_p/b', y_g/b',
/// z_p/b', z_g/b'` and `delta_5 = (x - e)/b'`.
///
/// Fixed-step RK4 gives the dimensional iterates (up to rounding, and to the
/// truncation error of the shift by `e(t)` when there is a pitch error), so
/// the two can be checked against each other.
#[derive(Debug, Clone)]
pub struct NondimensionalModel {
    params: Nondimensional,
    /// The pair in units of `b'`, `1/omega_n` and `m_e`, evaluated at any time.
    scaled: Model,
    /// That pair.
    pair: GearPair,
}

impl NondimensionalModel {
    /// Non-dimensional model of a resolved pair (with a positive half backlash).
    pub fn from_pair(pair: &GearPair) -> Self {
        let scaled = pair.scaled(
            pair.half_backlash,
            1.0 / pair.mesh_natural_frequency(),
            pair.equivalent_mass(),
        );
        NondimensionalModel {
            params: pair.nondimensional(),
            // The table is not used: this model is evaluated at any tau.
            scaled: Model::of_pair(&scaled, 1),
            pair: scaled,
        }
    }

    /// The non-dimensional parameters.
    pub fn params(&self) -> &Nondimensional {
        &self.params
    }

    /// The pair in units of `b'`, `1/omega_n` and `m_e`.
    pub fn scaled_pair(&self) -> &GearPair {
        &self.pair
    }

    /// Relative stiffness `k(tau)/k_m`.
    pub fn relative_stiffness(&self, tau: f64) -> f64 {
        self.scaled.excitation(0, tau).stiffness / self.pair.excitation.mesh_stiffness.mean
    }

    /// The non-dimensional state of a dimensional state `y` at time `t`.
    pub fn from_dimensional(&self, t: f64, y: &State) -> State {
        let b = self.params.nominal_displacement;
        let wn = self.params.natural_frequency;
        let ex = self.scaled.excitation(0, t * wn);
        let mut d = State::zeros();
        for i in 0..P {
            d[i] = y[i] / b;
            d[P + i] = y[P + i] / (b * wn);
        }
        // The mesh coordinate x is the last: delta_5 = x - e.
        d[X] -= ex.error;
        d[P + X] -= ex.error_rate;
        d
    }
}

impl System<PAIR_STATE> for NondimensionalModel {
    fn derivative(&self, tau: f64, d: &State) -> State {
        // Back to the scaled model's own coordinate x = delta_5 + e, its
        // right-hand side, and delta_5'' = x'' - e''.
        let phase = self.pair.mesh_frequency() * tau;
        let ex = self.scaled.excitation_at_phase(0, phase);
        let mut y = *d;
        y[X] += ex.error;
        y[P + X] += ex.error_rate;
        let mut out = State::from_column_slice(&self.scaled.derivative_with(&[ex], y.as_slice()));
        out[X] = d[P + X];
        out[P + X] -= self.scaled.error_acceleration_at_phase(0, phase);
        out
    }
}
