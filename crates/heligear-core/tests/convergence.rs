//! RK4 global error is fourth order in the step.

use crate::common::baseline_case;
use heligear_core::simulate;

#[test]
fn rk4_error_falls_sixteenfold_when_steps_per_period_double() {
    // The baseline (time-varying stiffness, pitch error, teeth in contact)
    // over 12 mesh periods from static equilibrium, so that the start-up
    // transient of every mode is in the error. Reference: 4096 steps per
    // period, whose own error is 16^-2 of the 1024-step run's.
    let run = |spp: usize| {
        let case = baseline_case(&[
            ("solver.steps_per_mesh_period", &spp.to_string()),
            ("solver.transient_mesh_periods", "10"),
            ("solver.recorded_mesh_periods", "2"),
            ("pitch_error.scale", "5"),
        ]);
        simulate(&case.pair, &case.solver).unwrap().final_state
    };
    let reference = run(4096);
    let err = |spp: usize| {
        let s = run(spp);
        (0..10)
            .map(|i| (s[i] - reference[i]).abs() / scale(i, &reference))
            .fold(0.0, f64::max)
    };
    fn scale(i: usize, r: &[f64]) -> f64 {
        // Displacements and velocities on their own scales.
        let group = if i < 5 { &r[..5] } else { &r[5..] };
        group.iter().map(|v| v.abs()).fold(0.0, f64::max)
    }
    let (e1, e2, e3) = (err(128), err(256), err(512));
    let (r1, r2) = (e1 / e2, e2 / e3);
    // Fourth order: ratios of 2^4 = 16; within 20 % once the step is in the
    // asymptotic range (128 steps per mesh period is 11 per period of the
    // highest mode).
    assert!(
        (r1 / 16.0 - 1.0).abs() < 0.2 && (r2 / 16.0 - 1.0).abs() < 0.2,
        "error ratios {r1:.2} {r2:.2} (errors {e1:.3e} {e2:.3e} {e3:.3e})"
    );
}
