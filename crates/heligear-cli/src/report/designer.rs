//! What a gear designer reads first, per error scale: the dynamic factor
//! beside ISO 6336-1's, the dynamic transmission error, and the dynamic
//! bearing forces that drive a housing. The numbers are the summary's
//! (the `kv_*`, `dte_*`, `static_te_um` and `*_bearing_*_n` columns).

use heligear_core::analysis::claims::{PointDynamics, ScalePoint};
use heligear_core::system::map::CoordinateMap;
use std::fmt::Write as _;

fn number(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        _ => "–".into(),
    }
}

/// The report's section, empty without points that have the dynamics
/// (the dimensionless form's have none).
pub(super) fn section(map: &CoordinateMap, points: &[ScalePoint]) -> String {
    let mut s = String::new();
    let points: Vec<(f64, &PointDynamics)> = points
        .iter()
        .filter_map(|p| p.dynamics.as_ref().map(|d| (p.scale, d)))
        .collect();
    if points.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "## Dynamic factor, transmission error and bearing forces\n"
    );
    let _ = writeln!(s, "What a gear designer reads first. `K_v` peak is the largest dynamic normal contact force over the static normal force `T_p / (r_bp cos β_b)`, and `K_v` RMS is the RMS of the contact force over the same; the contact force is zero whenever the teeth are apart. ISO 6336-1 `K_v` is method B for the pair at its speed, a rating figure for comparison, not a measure of this run. The dynamic transmission error (DTE) is the relative displacement along the line of action less its mean; the static TE is that mean less its value with the flanks touching unloaded (`b_n / cos β_b`): the mesh deflection and the supports' give under load, without the backlash. A bearing force is `k y + c ẏ` of a support, less its mean: what couples to a housing.\n");
    let _ = writeln!(s, "| scale | K_v peak | K_v RMS | ISO 6336-1 K_v | DTE RMS (µm) | DTE p-p (µm) | DTE mesh-1 (µm) | static TE (µm) | largest bearing force RMS (N) |\n|---|---|---|---|---|---|---|---|---|");
    for &(scale, p) in &points {
        let (k, rms) = p.bearing_rms_n.iter().copied().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |a, (i, v)| if v > a.1 { (i, v) } else { a },
        );
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) |",
            scale,
            number(Some(p.kv_peak), 3),
            number(Some(p.kv_rms), 3),
            number(p.kv_iso6336, 3),
            number(Some(p.dte_rms_um), 3),
            number(Some(p.dte_pp_um), 3),
            number(Some(p.dte_mesh1_um), 3),
            number(Some(p.static_te_um), 2),
            number(Some(rms), 1),
            map.supports[k].name
        );
    }
    let _ = writeln!(s);
    // The supports one by one at the nominal error (scale 1), else the
    // largest scale run.
    let nominal = points
        .iter()
        .find(|p| p.0 == 1.0)
        .or_else(|| points.iter().max_by(|a, b| a.0.total_cmp(&b.0)));
    if let Some(&(scale, p)) = nominal {
        let _ = writeln!(
            s,
            "Dynamic bearing forces of each support at scale {scale}:\n"
        );
        let _ = writeln!(
            s,
            "| support | RMS (N) | peak (N) | mesh-1 (N) |\n|---|---|---|---|"
        );
        // The supports of the map, in the order of the bearing arrays.
        for (i, support) in map.supports.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                support.name,
                number(Some(p.bearing_rms_n[i]), 1),
                number(Some(p.bearing_peak_n[i]), 1),
                number(Some(p.bearing_mesh1_n[i]), 1)
            );
        }
        let _ = writeln!(s);
    }
    s
}
