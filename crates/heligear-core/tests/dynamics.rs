//! The dynamic factor, the dynamic transmission error and the bearing
//! forces of a case: against the closed-form linear frequency response,
//! the quasi-static limit, the time series they summarise, and the summary
//! path.

use crate::common::{baseline_case, rel};
use heligear_core::measures::{simulate_summary, BearingMetrics, Dynamics};
use heligear_core::modal::matrices;
use heligear_core::system::CoordinateMap;
use heligear_core::vocab::Form;
use heligear_core::{simulate, Metrics, Simulation};
use nalgebra::{Complex, SMatrix, SVector};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// RMS about the mean and `max |v - mean|` of a series, two-pass.
fn rms_peak(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let peak = v.iter().fold(0.0f64, |m, x| m.max((x - mean).abs()));
    (var.sqrt(), peak)
}

#[test]
fn dte_and_bearing_forces_match_the_closed_form_linear_frequency_response() {
    // Constant mesh stiffness, a sinusoidal pitch error of 1 um at full
    // load: the teeth never separate, so the model is linear and its steady
    // response at the mesh frequency is Q = (K - w^2 M + i w C)^-1 F.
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
    let damping = [
        p.pinion.transverse.damping(),
        p.gear.transverse.damping(),
        p.pinion.axial.damping(),
        p.gear.axial.damping(),
        0.0,
    ];
    let cb = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::<f64, 5>::from(damping));
    let gg = g * g.transpose();
    let k = kb + gg * p.excitation.mesh_stiffness.mean;
    let c = cb + gg * p.mesh_damping;
    let w = p.mesh_frequency();
    let e = p.excitation.pitch_error.amplitude;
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
    let metrics = sim.metrics();
    let d = metrics.meshes[0].dynamics;
    // The DTE x - e, um: its amplitude at mesh order 1, its RMS (a pure
    // sinusoid: amplitude / sqrt 2), its peak-to-peak (twice the amplitude
    // to the sampling of 1024 points a period: 1 - cos(pi / 1024) = 4.7e-6).
    let dte = (q[4] - Complex::new(e, 0.0)).norm() * 1e6;
    // RK4 error of the steady forced response, measured: 2.1e-8 for the
    // DTE and at most 2.5e-8 for the bearing forces at 1024 steps a period
    // (1.3e-9 and 1.6e-9 at 2048: 16 = 2^4 times less, a fourth-order
    // method). 1e-5 leaves a factor of 400.
    let tol = 1e-5;
    assert!(
        rel(d.dte_mesh[0], dte) < tol,
        "dte {} vs {dte}",
        d.dte_mesh[0]
    );
    assert!(
        rel(d.dte_rms, dte / 2f64.sqrt()) < tol,
        "dte rms {}",
        d.dte_rms
    );
    assert!(rel(d.dte_pp, 2.0 * dte) < tol, "dte pp {}", d.dte_pp);
    assert!(d.dte_mesh[1] < 1e-9 * dte && d.dte_mesh[2] < 1e-9 * dte);
    // The support forces k q + i w c q.
    let supports = p.supports();
    assert_eq!(metrics.bearings.len(), 4);
    for (i, b) in metrics.bearings.iter().enumerate() {
        let want = (Complex::new(supports[i].stiffness(), w * supports[i].damping()) * q[i]).norm();
        assert!(
            rel(b.mesh_n[0], want) < tol,
            "support {i}: mesh1 {} vs closed form {want}",
            b.mesh_n[0]
        );
        assert!(rel(b.rms_n, want / 2f64.sqrt()) < tol, "support {i}: rms");
        assert!(
            b.mesh_n[1] < 1e-9 * want,
            "support {i}: mesh2 {}",
            b.mesh_n[1]
        );
    }
    // The static transmission error under load, from the flanks touching
    // unloaded: the normal deflection F_n / k_m and the axial supports'
    // give, brought to the transverse line of action, and the transverse
    // supports' give. The mean of a linear response over whole periods of
    // a zero-mean excitation is the static one.
    let sinb = p.base_helix_angle.sin();
    let fy = p.static_normal_force() * cosb;
    let fz = fy * sinb / cosb;
    let yp = p.pinion.transverse.static_displacement(fy);
    let yg = p.gear.transverse.static_displacement(-fy);
    let zp = p.pinion.axial.static_displacement(-fz);
    let zg = p.gear.axial.static_displacement(fz);
    let normal = p.static_normal_force() / p.excitation.mesh_stiffness.mean;
    let want = ((normal - (zp - zg) * sinb) / cosb + yp - yg) * 1e6;
    // Measured: 1.9e-14 relative (28.0055 um; the mean of the RK4 steady
    // state over whole periods is exact but for rounding). 1e-9 leaves
    // five decades and still tells a missing support term or the backlash
    // (both over 1e-2) apart.
    assert!(
        rel(d.static_te, want) < 1e-9,
        "static TE {} um vs {want} um",
        d.static_te
    );
}

#[test]
fn the_dynamic_factors_tend_to_one_quasi_statically() {
    // No pitch error and 10 rpm: a mesh frequency of 4.2 Hz, far below
    // every natural frequency, so the contact force follows the static
    // force; what departs from it is the dynamic correction the stiffness
    // variation drives, which vanishes with the speed. Measured:
    // kv_peak - 1 = 9.7e-8, kv_rms - 1 = -1.1e-13 (the RMS of a force that
    // wobbles by 1e-7 about the static one differs from it in second
    // order). 1e-6 is ten times the measured departure.
    let case = baseline_case(&[
        ("pitch_error.amplitude_um", "0"),
        ("operating.speed_rpm", "10"),
        ("solver.steps_per_mesh_period", "auto"),
        ("solver.transient_mesh_periods", "20"),
        ("solver.recorded_mesh_periods", "8"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let d = sim.metrics().meshes[0].dynamics;
    assert!((d.kv_peak - 1.0).abs() < 1e-6, "kv_peak {}", d.kv_peak);
    assert!((d.kv_rms - 1.0).abs() < 1e-6, "kv_rms {}", d.kv_rms);
    assert!(d.kv_peak >= d.kv_rms - 1e-12);
}

/// A case whose teeth separate (7000 rpm, nine times the baseline's
/// error): the record's measures are not trivial.
fn separating() -> Simulation {
    let case = baseline_case(&[
        ("pitch_error.scale", "9"),
        ("operating.speed_rpm", "7000"),
        ("solver.transient_mesh_periods", "60"),
        ("solver.recorded_mesh_periods", "16"),
    ]);
    simulate(&case.pair, &case.solver).unwrap()
}

#[test]
fn the_dynamics_summarise_the_time_series_they_name() {
    let sim = separating();
    let mesh = &sim.meshes[0];
    assert!(mesh.contact.separation_fraction > 0.0);
    let metrics = sim.metrics();
    let d = metrics.meshes[0].dynamics;
    let n = sim.time.len();
    let fs = mesh.static_normal_force;
    let max_force = mesh.contact_force.iter().copied().fold(f64::MIN, f64::max);
    assert!(rel(d.kv_peak, max_force / fs) < 1e-12);
    let ms = mesh.contact_force.iter().map(|f| f * f).sum::<f64>() / n as f64;
    assert!(rel(d.kv_rms, ms.sqrt() / fs) < 1e-9, "kv_rms {}", d.kv_rms);
    // The DTE of the time series (less its record mean), in um.
    let dte: Vec<f64> = mesh.dynamic_transmission_error(0..n);
    let (rms, _) = rms_peak(&dte);
    assert!(
        rel(d.dte_rms, rms * 1e6) < 1e-9,
        "dte rms {} vs {}",
        d.dte_rms,
        rms * 1e6
    );
    let (lo, hi) = dte
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(rel(d.dte_pp, (hi - lo) * 1e6) < 1e-9);
    let mean = mesh.transmission_error.iter().sum::<f64>() / n as f64;
    let contact = mesh.flank_contact_transmission_error;
    assert!(contact > 0.0);
    assert!(rel(d.static_te, (mean - contact) * 1e6) < 1e-12);
    // Mesh order k of the DTE is bin k * recorded of its spectrum.
    let spectrum = heligear_core::measures::spectrum::amplitude_spectrum(&dte);
    for k in 0..3 {
        let bin = spectrum[(k + 1) * sim.recorded_mesh_periods] * 1e6;
        assert!(
            rel(d.dte_mesh[k], bin) < 1e-9,
            "dte mesh{} {} vs {bin}",
            k + 1,
            d.dte_mesh[k]
        );
    }
    assert_eq!(metrics.bearings.len(), 4);
    for (i, b) in metrics.bearings.iter().enumerate() {
        let f = sim.bearing_force(i, 0..n);
        let (rms, peak) = rms_peak(&f);
        assert!(
            rel(b.rms_n, rms) < 1e-9,
            "support {i}: rms {} vs {rms}",
            b.rms_n
        );
        assert!(rel(b.peak_n, peak) < 1e-9, "support {i}: peak");
        let spectrum = heligear_core::measures::spectrum::amplitude_spectrum(&f);
        for k in 0..3 {
            let bin = spectrum[(k + 1) * sim.recorded_mesh_periods];
            // Rounding of the fold against the FFT, relative to the force.
            assert!(
                (b.mesh_n[k] - bin).abs() <= 1e-9 * b.rms_n,
                "support {i}: mesh{} {} vs {bin}",
                k + 1,
                b.mesh_n[k]
            );
        }
    }
}

#[test]
fn the_summary_path_gives_every_new_metric_of_the_full_path_to_the_bit() {
    let case = baseline_case(&[
        ("pitch_error.scale", "9"),
        ("operating.speed_rpm", "7000"),
        ("solver.transient_mesh_periods", "60"),
        ("solver.recorded_mesh_periods", "16"),
    ]);
    let full = simulate(&case.pair, &case.solver).unwrap().metrics();
    let summary = simulate_summary(&case.pair, &case.solver)
        .unwrap()
        .metrics();
    let mut columns = Dynamics::columns_in(Form::Physical, "");
    columns.extend(BearingMetrics::columns(&CoordinateMap::of_pair(
        Form::Physical,
    )));
    assert_eq!(columns.len(), 29);
    for c in &columns {
        let (a, b) = (full.get(&c.name).unwrap(), summary.get(&c.name).unwrap());
        assert_eq!(a.to_bits(), b.to_bits(), "{}: {a} vs {b}", c.name);
        if c.name != "kv_iso6336" {
            assert!(a.is_finite() && a != 0.0, "{}: {a}", c.name);
        }
    }
    assert_eq!(bits(&full.values()), bits(&summary.values()));
    assert!(Metrics::may_be_absent("kv_iso6336"));
}
