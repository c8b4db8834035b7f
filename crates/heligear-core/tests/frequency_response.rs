//! Linear limit against the closed-form frequency response
//! `Q = (K - Omega^2 M + i Omega C)^-1 F` of the same system.

use crate::common::{baseline_case, rel};
use heligear_core::modal::matrices;
use heligear_core::simulate;
use nalgebra::{Complex, SMatrix, SVector};

#[test]
fn linear_limit_matches_closed_form_frequency_response_in_all_five_channels() {
    // Constant stiffness, sinusoidal pitch error of 1 um, full load: the mesh
    // deflection stays far from the backlash gap, so the model is linear.
    let case = baseline_case(&[
        ("mesh.stiffness_cos_relative", "[]"),
        ("mesh.stiffness_sin_relative", "[]"),
        ("pitch_error.amplitude_um", "1.0"),
        ("pitch_error.phase_deg", "30"),
        ("solver.steps_per_mesh_period", "1024"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.meshes[0].contact.separation_fraction, 0.0);
    let p = &case.pair;
    let (m, kb, g) = matrices(p);
    let cb = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::<f64, 5>::from([
        p.pinion.transverse.damping(),
        p.gear.transverse.damping(),
        p.pinion.axial.damping(),
        p.gear.axial.damping(),
        0.0,
    ]));
    let gg = g * g.transpose();
    let k = kb + gg * p.excitation.mesh_stiffness.mean;
    let c = cb + gg * p.mesh_damping;
    let w = p.mesh_frequency();
    let e = p.excitation.pitch_error.amplitude;
    // e(t) = E sin(w t + phi): the generalized force is g cos(b) (k_m e + c_m e').
    let cosb = p.base_helix_angle.cos();
    let dyn_stiffness =
        (k - m * (w * w)).map(|v| Complex::new(v, 0.0)) + c.map(|v| Complex::new(0.0, w * v));
    let f = g.map(|v| {
        Complex::new(
            v * cosb * p.excitation.mesh_stiffness.mean * e,
            v * cosb * p.mesh_damping * w * e,
        )
    });
    let q = dyn_stiffness.lu().solve(&f).unwrap();
    let expected = [
        q[0].norm() * w * w,
        q[1].norm() * w * w,
        q[2].norm() * w * w,
        q[3].norm() * w * w,
        (q[4] - Complex::new(e, 0.0)).norm() * w * w,
    ];
    assert_eq!(sim.map.channels.len(), 5);
    for (ch, want) in (0..sim.map.channels.len()).zip(expected) {
        let a = sim.amplitudes(ch);
        // RK4 error of the steady forced response, measured: 1.0e-3 at 256
        // steps per mesh period and 3.7e-6 at 1024 (a factor 265, the 4^4 of
        // a fourth-order method; the constant is set by the 7 kHz mode, at 22
        // steps per its period with 256). The transient has decayed (every
        // mode damped at >= 1.5 % over 200 periods = 0.32 s, below 1e-60).
        // 2e-5 is five times the measured error at 1024 steps.
        assert!(
            rel(a.mesh_orders[0], want) < 2e-5,
            "{}: mesh1 {} vs closed form {}",
            sim.map.channels[ch].name,
            a.mesh_orders[0],
            want
        );
        // A pure sinusoid: RMS = amplitude / sqrt(2), no other harmonics.
        assert!(
            rel(a.rms, want / 2f64.sqrt()) < 2e-5,
            "{}: rms {} vs {}",
            sim.map.channels[ch].name,
            a.rms,
            want / 2f64.sqrt()
        );
        assert!(
            a.mesh_orders[1] < 1e-9 * want,
            "{}: mesh2 {}",
            sim.map.channels[ch].name,
            a.mesh_orders[1]
        );
    }
}
