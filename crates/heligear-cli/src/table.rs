//! The `heligear params` table.

use heligear_core::study::report::ParameterReport;
use std::fmt::Write;

pub fn params_table(r: &ParameterReport, source: &str) -> String {
    let mut s = String::new();
    let p = &r.resolved;
    let d = &r.derived;
    let n = &r.nondimensional;
    let _ = writeln!(
        s,
        "heligear {}  parameters of {}",
        heligear_core::VERSION,
        source
    );
    let section = |s: &mut String, title: &str, rows: &[(&str, String, &str)]| {
        let _ = writeln!(s, "\n{title}");
        for (k, v, u) in rows {
            let _ = writeln!(s, "  {k:<44} {v:>16} {u}");
        }
    };
    let g = |v: f64| format!("{v:.6}");
    let e = |v: f64| format!("{v:.6e}");
    if let Some(geo) = &r.geometry {
        let d = &geo.derived;
        let iso = &geo.iso6336;
        let mm = |v: [f64; 2]| format!("{:.4} / {:.4}", v[0] * 1e3, v[1] * 1e3);
        let mut rows = vec![
            (
                "transverse module m_t",
                format!("{:.5}", d.transverse_module * 1e3),
                "mm",
            ),
            (
                "transverse pressure angle alpha_t",
                format!("{:.4}", d.transverse_pressure_angle.to_degrees()),
                "deg",
            ),
            (
                "working transverse pressure angle alpha_wt",
                format!("{:.4}", d.working_transverse_pressure_angle.to_degrees()),
                "deg",
            ),
            (
                "base helix angle beta_b",
                format!("{:.5}", d.base_helix_angle.to_degrees()),
                "deg",
            ),
            (
                "centre distance a (reference a_0)",
                format!(
                    "{:.4} ({:.4})",
                    d.centre_distance * 1e3,
                    d.reference_centre_distance * 1e3
                ),
                "mm",
            ),
            ("reference radii r_p / r_g", mm(d.reference_radii), "mm"),
            ("base radii r_bp / r_bg", mm(d.base_radii), "mm"),
            ("tip radii r_ap / r_ag", mm(d.tip_radii), "mm"),
            ("root radii r_fp / r_fg", mm(d.root_radii), "mm"),
            (
                "transverse tip tooth thickness p / g",
                mm(d.tip_tooth_thickness),
                "mm",
            ),
            (
                "transverse base pitch p_bt",
                format!("{:.4}", d.transverse_base_pitch * 1e3),
                "mm",
            ),
            (
                "length of path of contact g_alpha",
                format!("{:.4}", d.length_of_path_of_contact * 1e3),
                "mm",
            ),
            (
                "transverse contact ratio eps_a",
                format!("{:.6}", d.transverse_contact_ratio),
                "",
            ),
            ("overlap ratio eps_b", format!("{:.6}", d.overlap_ratio), ""),
            (
                "total contact ratio eps_g",
                format!("{:.6}", d.total_contact_ratio),
                "",
            ),
            (
                "blank masses m_p / m_g",
                format!("{:.6} / {:.6}", geo.blank_mass_kg[0], geo.blank_mass_kg[1]),
                "kg",
            ),
            (
                "blank inertias I_p / I_g",
                format!(
                    "{:.6e} / {:.6e}",
                    geo.blank_inertia_kg_m2[0], geo.blank_inertia_kg_m2[1]
                ),
                "kg m^2",
            ),
            (
                "ISO 6336-1 virtual teeth z_n1 / z_n2",
                format!("{:.2} / {:.2}", iso.virtual_teeth[0], iso.virtual_teeth[1]),
                "",
            ),
            ("ISO 6336-1 q'", format!("{:.6}", iso.q_prime), "mm um/N"),
            (
                "ISO 6336-1 c'_th",
                format!("{:.3}", iso.theoretical_single_stiffness),
                "N/(mm um)",
            ),
            (
                "ISO 6336-1 C_M / C_R / C_B",
                format!(
                    "{:.3} / {:.3} / {:.4}",
                    iso.correction_factor, iso.gear_blank_factor, iso.basic_rack_factor
                ),
                "",
            ),
            (
                "ISO 6336-1 line load F_t K_A/b (factor)",
                format!("{:.1} ({:.4})", iso.line_load, iso.line_load_factor),
                "N/mm",
            ),
            (
                "ISO 6336-1 c'",
                format!("{:.3}", iso.single_stiffness),
                "N/(mm um)",
            ),
            (
                "ISO 6336-1 c_gamma_alpha",
                format!("{:.3}", iso.mesh_stiffness),
                "N/(mm um)",
            ),
            (
                "ISO 6336-1 k_m = c_gamma_alpha b",
                format!("{:.6e}", iso.mean_mesh_stiffness),
                "N/m",
            ),
        ];
        if let Some(t) = &geo.pitch_tolerance {
            rows.push((
                "ISO 1328-1 class",
                format!("{} ({})", t.class, t.member),
                "",
            ));
            rows.push((
                "f_pT pinion (unrounded / rounded)",
                format!("{:.3} / {:.1}", t.pinion_um[0], t.pinion_um[1]),
                "um",
            ));
            rows.push((
                "f_pT gear (unrounded / rounded)",
                format!("{:.3} / {:.1}", t.gear_um[0], t.gear_um[1]),
                "um",
            ));
            rows.push((
                "pitch error amplitude e_r",
                format!("{:.3}", t.amplitude_um),
                "um",
            ));
        }
        section(&mut s, "Geometry and standards", &rows);
    }
    dynamic_factor_section(&mut s, r);
    section(
        &mut s,
        "Lumped model (SI)",
        &[
            (
                "pinion teeth / gear teeth",
                format!("{} / {}", p.pinion.teeth, p.gear.teeth),
                "",
            ),
            ("pinion mass m_p", g(p.pinion.mass), "kg"),
            ("gear mass m_g", g(p.gear.mass), "kg"),
            (
                "pinion polar inertia I_p",
                e(p.pinion.polar_inertia),
                "kg m^2",
            ),
            ("gear polar inertia I_g", e(p.gear.polar_inertia), "kg m^2"),
            (
                "pinion base radius r_bp",
                format!("{:.5}", p.pinion.base_radius * 1e3),
                "mm",
            ),
            (
                "gear base radius r_bg",
                format!("{:.5}", p.gear.base_radius * 1e3),
                "mm",
            ),
            (
                "base helix angle beta_b",
                format!("{:.5}", p.base_helix_angle.to_degrees()),
                "deg",
            ),
            (
                "equivalent mass m_e",
                format!("{:.7}", d.equivalent_mass_kg),
                "kg",
            ),
            (
                "bearing k_py / k_gy",
                format!(
                    "{:.4e} / {:.4e}",
                    p.pinion.transverse.stiffness(),
                    p.gear.transverse.stiffness()
                ),
                "N/m",
            ),
            (
                "bearing k_pz / k_gz",
                format!(
                    "{:.4e} / {:.4e}",
                    p.pinion.axial.stiffness(),
                    p.gear.axial.stiffness()
                ),
                "N/m",
            ),
            (
                "bearing c_py / c_gy",
                format!(
                    "{:.3} / {:.3}",
                    p.pinion.transverse.damping(),
                    p.gear.transverse.damping()
                ),
                "N s/m",
            ),
            (
                "bearing c_pz / c_gz",
                format!(
                    "{:.3} / {:.3}",
                    p.pinion.axial.damping(),
                    p.gear.axial.damping()
                ),
                "N s/m",
            ),
            (
                "mean mesh stiffness k_m",
                e(p.excitation.mesh_stiffness.mean),
                "N/m",
            ),
            (
                "mesh damping c_m",
                format!("{:.3}", p.mesh_damping),
                "N s/m",
            ),
            (
                "half backlash b_n",
                format!("{:.3}", p.half_backlash * 1e6),
                "um",
            ),
            (
                "pinion torque T_p / gear torque T_g",
                format!("{:.3} / {:.3}", p.pinion_torque, d.gear_torque_nm),
                "N m",
            ),
            ("pinion speed", format!("{:.3}", p.pinion_speed_rpm), "rpm"),
            (
                "pitch error e_0 / e_r / phi",
                format!(
                    "{:.3} / {:.4} / {:.2}",
                    p.excitation.pitch_error.mean * 1e6,
                    p.excitation.pitch_error.amplitude * 1e6,
                    p.excitation.pitch_error.phase.to_degrees()
                ),
                "um, um, deg",
            ),
        ],
    );
    // pitch_error.harmonics_um: the error's higher mesh orders 2, 3, ...
    let harmonics = &p.excitation.pitch_error.higher_harmonics;
    if !harmonics.is_empty() {
        let labels: Vec<String> = (0..harmonics.len())
            .map(|k| format!("mesh order {}: amplitude / phase", k + 2))
            .collect();
        let rows: Vec<(&str, String, &str)> = labels
            .iter()
            .zip(harmonics)
            .map(|(label, (a, phi))| {
                (
                    label.as_str(),
                    format!("{:.4} / {:.2}", a * 1e6, phi.to_degrees()),
                    "um, deg",
                )
            })
            .collect();
        section(
            &mut s,
            "Pitch-error harmonics (pitch_error.harmonics_um)",
            &rows,
        );
    }
    if let Some(t) = &r.tooth_errors {
        let member = |name: &str, m: &heligear_core::study::report::MemberDeviations| {
            (
                format!("{name} ({} teeth) max |f_p| / F_p", m.teeth),
                format!("{:.3} / {:.3}", m.largest_single_um, m.cumulative_range_um),
                "um",
            )
        };
        let (p_row, g_row) = (member("pinion", &t.pinion), member("gear", &t.gear));
        let cycle_unit = format!(
            "mesh periods ({} pinion, {} gear revolutions)",
            t.cycle_revolutions[0], t.cycle_revolutions[1]
        );
        section(
            &mut s,
            "Per-tooth pitch deviations",
            &[
                (
                    "hunting-tooth cycle lcm(z_p, z_g)",
                    t.cycle_mesh_periods.to_string(),
                    &cycle_unit,
                ),
                (
                    "tooth pairs per stage",
                    t.tooth_pairs_per_stage.to_string(),
                    "",
                ),
                (&p_row.0, p_row.1, p_row.2),
                (&g_row.0, g_row.1, g_row.2),
            ],
        );
        for (key, how) in &t.provenance {
            let _ = writeln!(s, "  {key}: {how}");
        }
    }
    let harm: Vec<String> = d
        .stiffness_harmonic_magnitudes
        .iter()
        .map(|m| format!("{m:.4}"))
        .collect();
    section(
        &mut s,
        "Derived",
        &[
            (
                "mesh frequency",
                format!("{:.3}", d.mesh_frequency_hz),
                "Hz",
            ),
            (
                "mean mesh force F_m = T_p / r_bp",
                format!("{:.3}", d.mean_mesh_force_n),
                "N",
            ),
            (
                "static normal mesh force",
                format!("{:.3}", d.static_normal_force_n),
                "N",
            ),
            (
                "static mesh deflection (beyond b_n)",
                format!("{:.4}", d.static_mesh_deflection_um),
                "um",
            ),
            (
                "omega_n / (2 pi) = sqrt(k_m/m_e) / (2 pi)",
                format!("{:.1}", d.mesh_natural_frequency_hz),
                "Hz",
            ),
            (
                "stiffness harmonics |a_n + i c_n| / k_m",
                harm.join(" "),
                "",
            ),
            ("RK4 step", e(d.step_s), "s"),
            (
                "mesh damping in separation",
                if d.mesh_damping_in_separation {
                    "yes (the paper's model)".to_string()
                } else {
                    "no: only in contact".to_string()
                },
                "",
            ),
        ],
    );
    let _ = writeln!(s, "  {}", r.step_note);
    section(
        &mut s,
        "Non-dimensional",
        &[
            ("omega = Omega / omega_n", g(n.omega), ""),
            (
                "kappa_11 / kappa_21 (transverse)",
                format!("{} / {}", opt6(n.kappa_11), opt6(n.kappa_21)),
                "",
            ),
            (
                "kappa_12 / kappa_22 (axial)",
                format!("{} / {}", opt6(n.kappa_12), opt6(n.kappa_22)),
                "",
            ),
            (
                "kappa_10 / kappa_20 / kappa_0 (mesh)",
                format!(
                    "{} / {} / {:.6}",
                    opt6(n.kappa_10),
                    opt6(n.kappa_20),
                    n.kappa_0
                ),
                "",
            ),
            (
                "eta_11 / eta_21 / eta_12 / eta_22",
                format!(
                    "{} / {} / {} / {}",
                    opt6(n.eta_11),
                    opt6(n.eta_21),
                    opt6(n.eta_12),
                    opt6(n.eta_22)
                ),
                "",
            ),
            (
                "epsilon_10 / epsilon_20 / epsilon_0",
                format!(
                    "{} / {} / {:.6}",
                    opt6(n.epsilon_10),
                    opt6(n.epsilon_20),
                    n.epsilon_0
                ),
                "",
            ),
            ("f_n = F_m / (m_e b' omega_n^2)", g(n.f_n), ""),
            ("e_bar = e_r / b'", g(n.e_bar_amplitude), ""),
        ],
    );
    let _ = writeln!(s, "\nNatural modes (mean stiffness, teeth in contact)");
    let _ = writeln!(
        s,
        "  {:>4} {:>10} {:>11} {:>7} {:>7} {:>7} {:>7}  {:>24}",
        "mode",
        "freq Hz",
        "dominant",
        "trans",
        "axial",
        "tors",
        "mesh",
        "resonance rpm (order 1/2/3)"
    );
    for (i, m) in r.modes.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:>4} {:>10.1} {:>11} {:>7.3} {:>7.3} {:>7.3} {:>7.3}  {:>8.0} {:>8.0} {:>8.0}",
            i + 1,
            m.frequency_hz,
            m.dominant,
            m.transverse_share,
            m.axial_share,
            m.torsional_share,
            m.mesh_strain_share,
            m.resonance_speeds_rpm[0],
            m.resonance_speeds_rpm[1],
            m.resonance_speeds_rpm[2]
        );
    }
    let _ = writeln!(
        s,
        "  (trans/axial/tors: kinetic energy shares; mesh: strain energy share in the mesh spring)"
    );
    if let Some(sys) = &r.system {
        system_section(&mut s, sys);
    }
    // Every provenance line; those of the per-tooth deviations are in
    // their own section above.
    let shown = r
        .tooth_errors
        .as_ref()
        .map_or(&[][..], |t| &t.provenance[..]);
    let rest: Vec<&(String, String)> = r.provenance.iter().filter(|l| !shown.contains(l)).collect();
    if !rest.is_empty() {
        let _ = writeln!(
            s,
            "\n{}",
            if shown.is_empty() {
                "Where the values came from"
            } else {
                "Where the other values came from"
            }
        );
        for (key, how) in rest {
            let _ = writeln!(s, "  {key}: {how}");
        }
    }
    s
}

/// The ISO 6336-1 method B dynamic factor and its intermediates, or why it
/// is not computed.
fn dynamic_factor_section(s: &mut String, r: &ParameterReport) {
    let title = "ISO 6336-1 method B dynamic factor K_v";
    let Some(d) = &r.dynamic_factor else {
        if let Some(why) = &r.dynamic_factor_missing {
            let _ = writeln!(s, "\n{title}\n  not computed: {why}");
        }
        return;
    };
    let f = &d.factor;
    let c = &f.c_v;
    let rows: [(&str, String, &str); 12] = [
        (
            "reduced mass m_red",
            format!("{:.6e}", f.reduced_mass_kg_per_mm),
            "kg/mm",
        ),
        (
            "resonance speed n_E1",
            format!("{:.1}", f.resonance_speed_rpm),
            "rpm",
        ),
        (
            "resonance ratio N = n_1 / n_E1",
            format!("{:.6}", f.resonance_ratio),
            "",
        ),
        (
            "main resonance lower bound N_S",
            format!("{:.4}", f.main_resonance_lower_bound),
            "",
        ),
        ("speed range", f.range.name().to_string(), ""),
        (
            "f_pb,eff / f_falpha,eff / C_a",
            format!(
                "{:.3} / {:.3} / {:.3}",
                f.effective_deviations_um[0], f.effective_deviations_um[1], f.tip_relief_um
            ),
            "um",
        ),
        (
            "B_p / B_f / B_k",
            format!("{:.6} / {:.6} / {:.6}", f.b_p, f.b_f, f.b_k),
            "",
        ),
        (
            "C_v1 .. C_v4",
            format!("{:.4} {:.4} {:.4} {:.4}", c[0], c[1], c[2], c[3]),
            "",
        ),
        (
            "C_v5 .. C_v7",
            format!("{:.4} {:.4} {:.4}", c[4], c[5], c[6]),
            "",
        ),
        (
            "K (subcritical) / K_v main / K_v supercrit.",
            format!(
                "{:.6} / {:.6} / {:.6}",
                f.k, f.main_resonance_k_v, f.supercritical_k_v
            ),
            "",
        ),
        (
            "(v z_1/100) sqrt(u^2/(1+u^2))",
            format!("{:.4}", f.speed_parameter_m_s),
            "m/s",
        ),
        ("dynamic factor K_v", format!("{:.6}", f.k_v), ""),
    ];
    let _ = writeln!(s, "\n{title}");
    for (k, v, u) in &rows {
        let _ = writeln!(s, "  {k:<44} {v:>16} {u}");
    }
    let _ = writeln!(s, "  ({})", d.inputs);
    if f.speed_parameter_m_s < 3.0 {
        let _ = writeln!(
            s,
            "  (below 3 m/s the standard does not recommend method B: method C suffices there)"
        );
    }
}

/// A ratio with 6 decimals, or `rigid` where the support holds the body.
fn opt6(v: Option<f64>) -> String {
    v.map_or_else(|| "rigid".to_string(), |v| format!("{v:.6}"))
}

/// The system a config assembles around its pair: its bodies, couplings,
/// drive, coordinates and natural frequencies.
fn system_section(s: &mut String, r: &heligear_core::study::report::SystemReport) {
    use heligear_core::system::CouplingKind;
    let sys = &r.system;
    let _ = writeln!(
        s,
        "\nSystem (the modes above are the pair's alone, its gears held by their bearings)"
    );
    for b in &sys.bodies {
        let what = if b.is_gear() { "gear" } else { "rotor" };
        let _ = writeln!(
            s,
            "  body {:<12} {:<5} I = {:.6e} kg m^2",
            b.name, what, b.polar_inertia
        );
    }
    for c in &sys.couplings {
        let [a, b] = c.bodies.map(|i| sys.bodies[i].name.as_str());
        let kind = match c.kind {
            CouplingKind::Shaft { stiffness, damping } => {
                format!("shaft k = {stiffness:.6e} N m/rad, c = {damping:.6e} N m s/rad")
            }
            CouplingKind::Rigid => "rigid".to_string(),
        };
        let _ = writeln!(s, "  coupling {:<12} {a} - {b}: {kind}", c.name);
    }
    let d = &sys.drive;
    let _ = writeln!(
        s,
        "  drive: {:.6} N m on {} at {} rpm, braked on {}",
        d.torque, sys.bodies[d.driving].name, d.speed_rpm, sys.bodies[d.braking].name
    );
    let _ = writeln!(s, "  coordinates: {}", r.coordinates.join(", "));
    let freqs: Vec<String> = r
        .natural_frequencies_hz
        .iter()
        .map(|f| format!("{f:.1}"))
        .collect();
    let _ = writeln!(
        s,
        "  natural frequencies, Hz (mean stiffness, teeth in contact): {}",
        freqs.join(", ")
    );
}
