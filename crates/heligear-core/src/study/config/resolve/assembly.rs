//! The general form: rotors and couplings added to the pair's two gears and
//! mesh, resolved into a [`System`].
//!
//! ```toml
//! [rotors.motor]                       # a body that only rotates
//! polar_inertia_kg_m2 = 2.0e-3
//!
//! [couplings.input_shaft]              # a torsional spring and damper
//! between = ["motor", "pinion"]        # twist theta_motor - theta_pinion
//! torsional_stiffness_nm_per_rad = 5.0e4
//! damping_ratio = 0.02                 # or torsional_damping_nm_s_per_rad
//!
//! [couplings.output]
//! between = ["gear", "load"]
//! kind = "rigid"                       # the two turn as one
//!
//! [operating]
//! driving = "motor"                    # the body the torque acts on
//! braking = "load"
//! ```
//!
//! A config without rotors and couplings, driving the pinion and braking
//! the gear, is the pair alone (`None`): it runs on the pair's fast path
//! and gives its results to the bit.

use crate::error::ConfigError;
use crate::params::GearPair;
use crate::solve::MAX_SYSTEM_COORDINATES;
use crate::study::config::check::*;
use crate::study::config::raw::{RawConfig, RawCoupling};
use crate::system::{Body, Coupling, CouplingKind, System};

/// Largest torsional stiffness of a coupling, N m/rad.
pub const MAX_TORSIONAL_STIFFNESS_NM_PER_RAD: f64 = 1e12;
/// Largest torsional damping of a coupling, N m s/rad.
pub const MAX_TORSIONAL_DAMPING_NM_S_PER_RAD: f64 = 1e9;

/// The system the config assembles, or `None` for the pair alone.
pub(crate) fn resolve_assembly(
    raw: &RawConfig,
    pair: &GearPair,
    c: &Checker,
) -> Result<Option<System>, ConfigError> {
    let op = &raw.operating;
    let default_drive = op.driving.as_deref().is_none_or(|d| d == "pinion")
        && op.braking.as_deref().is_none_or(|b| b == "gear");
    if raw.rotors.is_empty() && raw.couplings.is_empty() && default_drive {
        return Ok(None);
    }
    let mut system = System::of_pair(pair);
    for (name, rotor) in &raw.rotors {
        let key = format!("rotors.{name}");
        check_name(c, &key, name)?;
        if system.bodies.iter().any(|b| &b.name == name) {
            return Err(c.err(
                &key,
                format!("{name:?}"),
                "the pair's gears are named pinion and gear: give the rotor another name",
            ));
        }
        let inertia = c.positive_up_to(
            &format!("{key}.polar_inertia_kg_m2"),
            rotor.polar_inertia_kg_m2,
            MAX_POLAR_INERTIA_KG_M2,
            "kg m^2",
        )?;
        system.bodies.push(Body {
            name: name.clone(),
            symbol: name.clone(),
            polar_inertia: inertia,
            blank: None,
        });
    }
    let body = |key: &str, name: &str, system: &System| {
        system
            .bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = system.bodies.iter().map(|b| b.name.as_str()).collect();
                c.err(
                    key,
                    format!("{name:?}"),
                    &format!("no body of that name; the bodies are {}", names.join(", ")),
                )
            })
    };
    for (name, raw_coupling) in &raw.couplings {
        let key = format!("couplings.{name}");
        check_name(c, &key, name)?;
        let coupling = resolve_coupling(c, &key, name, raw_coupling, &system, &body)?;
        system.couplings.push(coupling);
    }
    let driving = op.driving.as_deref().unwrap_or("pinion");
    let braking = op.braking.as_deref().unwrap_or("gear");
    system.drive.driving = body("operating.driving", driving, &system)?;
    system.drive.braking = body("operating.braking", braking, &system)?;
    if let Err(e) = system.check() {
        let key = if system.couplings.is_empty() {
            "rotors"
        } else {
            "couplings"
        };
        return Err(c.err(key, "", &format!("these elements make no system: {e}")));
    }
    // The torque and speed given are the pinion's: a coupling has no
    // ratio, so the driving body turns with the pinion and carries its
    // torque in static balance.
    let speeds = system.speeds_rpm();
    if (speeds[system.drive.driving] - speeds[0]).abs() > 1e-9 * speeds[0].abs() {
        return Err(c.err(
            "operating.driving",
            format!("{driving:?}"),
            "the driving body must turn with the pinion (on its side of the mesh, joined by couplings)",
        ));
    }
    if let Err(reason) = crate::model::Model::supports(&system) {
        return Err(c.err("couplings", "", &reason));
    }
    let n = system.map().len();
    if n > MAX_SYSTEM_COORDINATES {
        return Err(c.err(
            "rotors",
            n,
            &format!(
                "the system has {n} coordinates, more than the kernel's {MAX_SYSTEM_COORDINATES}"
            ),
        ));
    }
    Ok(Some(system))
}

fn resolve_coupling(
    c: &Checker,
    key: &str,
    name: &str,
    raw: &RawCoupling,
    system: &System,
    body: &dyn Fn(&str, &str, &System) -> Result<usize, ConfigError>,
) -> Result<Coupling, ConfigError> {
    let between_key = format!("{key}.between");
    let [a, b] = match raw.between.as_slice() {
        [a, b] => [a, b],
        other => {
            return Err(c.err(
                &between_key,
                format!("{other:?}"),
                "expected the names of two bodies, [\"motor\", \"pinion\"]",
            ))
        }
    };
    let bodies = [
        body(&between_key, a, system)?,
        body(&between_key, b, system)?,
    ];
    if bodies[0] == bodies[1] {
        return Err(c.err(
            &between_key,
            format!("{:?}", raw.between),
            "a coupling joins two different bodies",
        ));
    }
    let stiffness_key = format!("{key}.torsional_stiffness_nm_per_rad");
    let damping_key = format!("{key}.torsional_damping_nm_s_per_rad");
    let ratio_key = format!("{key}.damping_ratio");
    let kind = match raw.kind.as_deref().unwrap_or("shaft") {
        "rigid" => {
            for (k, given) in [
                (&stiffness_key, raw.torsional_stiffness_nm_per_rad.is_some()),
                (&damping_key, raw.torsional_damping_nm_s_per_rad.is_some()),
                (&ratio_key, raw.damping_ratio.is_some()),
            ] {
                if given {
                    return Err(c.err(
                        k,
                        "",
                        "a rigid coupling has no stiffness or damping (leave the key out, or make it kind = \"shaft\")",
                    ));
                }
            }
            CouplingKind::Rigid
        }
        "shaft" => {
            let stiffness = match raw.torsional_stiffness_nm_per_rad {
                Some(k) => c.positive_up_to(
                    &stiffness_key,
                    k,
                    MAX_TORSIONAL_STIFFNESS_NM_PER_RAD,
                    "N m/rad",
                )?,
                None => return Err(c.err(
                    &stiffness_key,
                    "",
                    "missing: a shaft needs its torsional stiffness (or make it kind = \"rigid\")",
                )),
            };
            let damping = match (raw.torsional_damping_nm_s_per_rad, raw.damping_ratio) {
                (Some(_), Some(_)) => {
                    return Err(c.err(
                        &damping_key,
                        "",
                        &format!("give either {ratio_key} or {damping_key}, not both"),
                    ))
                }
                (Some(d), None) => c.non_negative_up_to(
                    &damping_key,
                    d,
                    MAX_TORSIONAL_DAMPING_NM_S_PER_RAD,
                    "N m s/rad",
                )?,
                (None, Some(r)) => {
                    let [ja, jb] = bodies.map(|i| system.bodies[i].polar_inertia);
                    2.0 * c.ratio(&ratio_key, r)? * (stiffness * ja * jb / (ja + jb)).sqrt()
                }
                (None, None) => {
                    return Err(c.err(
                        &ratio_key,
                        "",
                        &format!("missing: give {ratio_key} or {damping_key}"),
                    ))
                }
            };
            CouplingKind::Shaft { stiffness, damping }
        }
        other => {
            return Err(c.err(
                &format!("{key}.kind"),
                format!("{other:?}"),
                "expected \"shaft\" (a torsional spring and damper) or \"rigid\"",
            ))
        }
    };
    Ok(Coupling {
        name: name.to_string(),
        bodies,
        kind,
    })
}

/// A body or coupling name becomes part of column names: lower-case
/// letters, digits and `_`, starting with a letter.
fn check_name(c: &Checker, key: &str, name: &str) -> Result<(), ConfigError> {
    let ok = name.len() <= 32
        && name.starts_with(|ch: char| ch.is_ascii_lowercase())
        && name
            .chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_');
    if ok {
        Ok(())
    } else {
        Err(c.err(
            key,
            format!("{name:?}"),
            "a name of lower-case letters, digits and _, starting with a letter, at most 32 characters",
        ))
    }
}
