//! Fixed-step classical Runge-Kutta (RK4) on `nalgebra` state vectors: the
//! problem as a method sees it, one case at a time.
//!
//! [`System`] and [`GridSystem`] are the seam between a problem and a
//! method that steps it: the model of any system (the pair, a pair on
//! shafts) implements both, its force law evaluated at any time or on the
//! RK4 grid, and [`rk4_step`] and [`rk4_grid_step`] are the reference RK4
//! the batched kernel of the solve layer is checked against. A method that
//! integrates one case (shooting for periodic orbits) steps the same
//! traits; the lanes of a batch read the force law directly.
//!
//! The integrator knows nothing about gears. A [`System`] gives the time
//! derivative of its state at any time; a [`GridSystem`] gives it only on a
//! uniform grid of half steps, which is what RK4 with a fixed step `h` ever
//! asks for (`t_n`, `t_n + h/2`, `t_n + h`). Excitations that are periodic in
//! an exact number of steps can then be tabulated once instead of calling
//! `sin`/`cos` at every stage.
//!
//! ```
//! use heligear_core::integrate::{rk4_step, System};
//! use nalgebra::SVector;
//!
//! /// Undamped unit oscillator `x'' + x = 0`.
//! struct Oscillator;
//! impl System<2> for Oscillator {
//!     fn derivative(&self, _t: f64, y: &SVector<f64, 2>) -> SVector<f64, 2> {
//!         SVector::<f64, 2>::new(y[1], -y[0])
//!     }
//! }
//!
//! let h = std::f64::consts::TAU / 1000.0;
//! let mut y = SVector::<f64, 2>::new(1.0, 0.0);
//! for n in 0..1000 {
//!     y = rk4_step(&Oscillator, n as f64 * h, h, &y);
//! }
//! // One full period: back to the start, with RK4's O(h^4) global error.
//! assert!((y[0] - 1.0).abs() < 1e-10 && y[1].abs() < 1e-10);
//! ```

use nalgebra::SVector;

/// A first-order system `y' = f(t, y)` with `N` states.
pub trait System<const N: usize> {
    /// Time derivative of the state `y` at time `t` (seconds, or the
    /// system's own time unit).
    fn derivative(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
}

/// A first-order system sampled on a uniform grid of half steps.
///
/// Grid point `j` is the time `t_0 + j h / 2`; an RK4 step `n` uses the points
/// `2n`, `2n + 1` and `2n + 2`.
pub trait GridSystem<const N: usize> {
    /// Time derivative of the state `y` at grid point `j`.
    fn derivative_on_grid(&self, j: usize, y: &SVector<f64, N>) -> SVector<f64, N>;
}

/// One classical RK4 step of size `h` from `(t, y)`.
#[inline]
pub fn rk4_step<S: System<N>, const N: usize>(
    system: &S,
    t: f64,
    h: f64,
    y: &SVector<f64, N>,
) -> SVector<f64, N> {
    let half = 0.5 * h;
    let k1 = system.derivative(t, y);
    let k2 = system.derivative(t + half, &(y + k1 * half));
    let k3 = system.derivative(t + half, &(y + k2 * half));
    let k4 = system.derivative(t + h, &(y + k3 * h));
    y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// One classical RK4 step of size `h` that starts at grid point `2 n`
/// (`j0 = 2 n`), returning the new state and the derivative at the start
/// (the first stage, which is the derivative of the state `y` itself).
#[inline]
pub fn rk4_grid_step<S: GridSystem<N>, const N: usize>(
    system: &S,
    j0: usize,
    h: f64,
    y: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let half = 0.5 * h;
    let k1 = system.derivative_on_grid(j0, y);
    let k2 = system.derivative_on_grid(j0 + 1, &(y + k1 * half));
    let k3 = system.derivative_on_grid(j0 + 1, &(y + k2 * half));
    let k4 = system.derivative_on_grid(j0 + 2, &(y + k3 * h));
    (y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), k1)
}

/// Exact number of steps for `periods` periods of `steps_per_period` steps,
/// or `None` on overflow.
pub fn step_count(periods: u64, steps_per_period: u64) -> Option<u64> {
    periods.checked_mul(steps_per_period)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl System<1> for Decay {
        fn derivative(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
            -y
        }
    }

    #[test]
    fn rk4_global_error_is_fourth_order_on_exponential_decay() {
        // y' = -y, y(0) = 1, y(1) = exp(-1). Halving h must divide the error by
        // 2^4 = 16; the ratio of successive errors is within 3 % of 16 once the
        // leading term dominates (h <= 1/16).
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut y = SVector::<f64, 1>::new(1.0);
            for i in 0..n {
                y = rk4_step(&Decay, i as f64 * h, h, &y);
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(16) / err(32);
        assert!((ratio / 16.0 - 1.0).abs() < 0.03, "ratio {ratio}");
    }

    #[test]
    fn step_count_is_exact_or_refused() {
        assert_eq!(step_count(200, 256), Some(51_200));
        assert_eq!(step_count(u64::MAX, 2), None);
    }
}
