//! Modal analysis against closed forms.

use crate::common::{baseline_case, rel};
use heligear_core::modal::{matrices, modes};

#[test]
fn without_mesh_stiffness_the_frequencies_are_the_bearing_frequencies() {
    // k_m -> 0 (1 N/m) decouples the bodies: sqrt(k/m) for each support and
    // direction, and the torsional coordinate at ~0 Hz.
    let mut case = baseline_case(&[]);
    case.pair.excitation.mesh_stiffness.mean = 1.0;
    let f: Vec<f64> = modes(&case.pair).iter().map(|m| m.frequency_hz).collect();
    let p = &case.pair;
    let mut want = vec![
        0.0,
        (p.pinion.transverse.stiffness() / p.pinion.mass).sqrt(),
        (p.gear.transverse.stiffness() / p.gear.mass).sqrt(),
        (p.pinion.axial.stiffness() / p.pinion.mass).sqrt(),
        (p.gear.axial.stiffness() / p.gear.mass).sqrt(),
    ];
    for w in want.iter_mut() {
        *w /= std::f64::consts::TAU;
    }
    want.sort_by(f64::total_cmp);
    assert!(f[0] < 1.0, "{f:?}");
    for (got, w) in f.iter().zip(&want).skip(1) {
        // A 1 N/m mesh shifts k by 1e-9 relative: 1e-8 bounds it.
        assert!(rel(*got, *w) < 1e-8, "{got} vs {w}");
    }
}

#[test]
fn baseline_natural_frequencies_and_mass_orthonormal_shapes() {
    let case = baseline_case(&[]);
    let ms = modes(&case.pair);
    // docs/model/09-baseline-and-validation.md: about 1614, 1808, 2546, 2785, 7064 Hz (printed to
    // four digits: within half a unit of the last).
    for (m, want) in ms.iter().zip([1614.0, 1808.0, 2546.0, 2785.0, 7064.0]) {
        assert!(
            (m.frequency_hz - want).abs() <= 0.5,
            "{} vs {want}",
            m.frequency_hz
        );
    }
    // The highest mode is the torsional (mesh) mode.
    assert_eq!(ms[4].dominant, "torsional");
    let (m, _, _) = matrices(&case.pair);
    for (i, a) in ms.iter().enumerate() {
        for (j, b) in ms.iter().enumerate() {
            let dot: f64 = (0..5).map(|k| a.shape[k] * m[(k, k)] * b.shape[k]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((dot - want).abs() < 1e-10, "phi_{i}^T M phi_{j} = {dot}");
        }
        let shares = a.transverse_share + a.axial_share + a.torsional_share;
        assert!((shares - 1.0).abs() < 1e-12);
        // Resonance speed of order 1: f = z_p n / 60.
        assert!(rel(a.resonance_speeds_rpm[0], 60.0 * a.frequency_hz / 25.0) < 1e-12);
    }
}
