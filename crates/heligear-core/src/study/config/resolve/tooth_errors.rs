//! Per-tooth pitch deviations of a config: given per tooth (single or
//! cumulative, in the config or in a CSV file), or drawn at random for an
//! ISO 1328-1 class; with the contact ratios that share the mesh among the
//! tooth pairs.

use super::geometric::GeometryReport;
use crate::error::ConfigError;
use crate::excitation::ToothErrors;
use crate::geometry::deviations::{self, Members};
use crate::geometry::{self, MEMBER};
use crate::solve::MAX_SLOTS;
use crate::study::config::check::{num, Checker, MAX_DISPLACEMENT_UM};
use crate::study::config::files::Files;
use crate::study::config::raw::{RawConfig, RawPitchError};

/// Whether a config gives per-tooth pitch deviations.
pub(crate) fn has_tooth_errors(pe: &RawPitchError) -> bool {
    member_inputs(pe)
        .iter()
        .any(|m| m.iter().any(|(_, given)| *given))
        || pe.random.is_some()
}

/// The per-tooth inputs of each member: `(key, given)`.
fn member_inputs(pe: &RawPitchError) -> [[(&'static str, bool); 4]; 2] {
    [
        [
            (
                "pitch_error.pinion_single_pitch_um",
                pe.pinion_single_pitch_um.is_some(),
            ),
            (
                "pitch_error.pinion_cumulative_pitch_um",
                pe.pinion_cumulative_pitch_um.is_some(),
            ),
            (
                "pitch_error.pinion_single_pitch_file",
                pe.pinion_single_pitch_file.is_some(),
            ),
            (
                "pitch_error.pinion_cumulative_pitch_file",
                pe.pinion_cumulative_pitch_file.is_some(),
            ),
        ],
        [
            (
                "pitch_error.gear_single_pitch_um",
                pe.gear_single_pitch_um.is_some(),
            ),
            (
                "pitch_error.gear_cumulative_pitch_um",
                pe.gear_cumulative_pitch_um.is_some(),
            ),
            (
                "pitch_error.gear_single_pitch_file",
                pe.gear_single_pitch_file.is_some(),
            ),
            (
                "pitch_error.gear_cumulative_pitch_file",
                pe.gear_cumulative_pitch_file.is_some(),
            ),
        ],
    ]
}

/// How single pitch deviations that do not sum to zero are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Closure {
    /// Subtract their mean from each (the default), and say so.
    Close,
    /// Refuse them.
    Refuse,
}

/// Largest sum of single pitch deviations that counts as closed, um: half
/// the 0.1 um a measuring report rounds to.
const CLOSED_SUM_UM: f64 = 0.05;

/// The per-tooth errors of a case, `None` when it gives none. `teeth` are
/// the checked tooth counts, `scale` the pitch-error scale (it multiplies
/// the deviations as it does the sinusoid).
pub(crate) fn resolve_tooth_errors(
    raw: &RawConfig,
    geo: Option<&GeometryReport>,
    teeth: [u32; 2],
    scale: f64,
    c: &Checker,
    files: &Files,
    provenance: &mut Vec<(String, String)>,
) -> Result<Option<ToothErrors>, ConfigError> {
    let pe = &raw.pitch_error;
    if !has_tooth_errors(pe) {
        return Ok(None);
    }
    let closure = match pe.single_pitch_closure.as_deref() {
        None | Some("close") => Closure::Close,
        Some("refuse") => Closure::Refuse,
        Some(other) => {
            return Err(c.err(
                "pitch_error.single_pitch_closure",
                format!("{other:?}"),
                "expected \"close\" (subtract the mean of the single deviations) or \"refuse\"",
            ))
        }
    };
    let random = match &pe.random {
        None => None,
        Some(r) => {
            let class = c.count("pitch_error.random.class", r.class, 1, 11)? as u32;
            let seed = c.count("pitch_error.random.seed", r.seed, 0, i64::MAX)? as u64;
            let members = match r.members.as_deref() {
                None => Members::Both,
                Some(name) => Members::from_name(name).ok_or_else(|| {
                    c.err(
                        "pitch_error.random.members",
                        format!("{name:?}"),
                        "expected \"pinion\", \"gear\" or \"both\"",
                    )
                })?,
            };
            Some((class, seed, members))
        }
    };
    let inputs = member_inputs(pe);
    let mut cumulative: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for i in 0..2 {
        let given: Vec<&str> = inputs[i]
            .iter()
            .filter(|(_, g)| *g)
            .map(|(k, _)| *k)
            .collect();
        if given.len() > 1 {
            return Err(c.err(
                given[1],
                "",
                &format!("give one of {} and {}, not both", given[0], given[1]),
            ));
        }
        let z = teeth[i] as usize;
        let drawn = random.filter(|(_, _, m)| m.includes(i));
        if let (Some(key), Some(_)) = (given.first(), drawn) {
            return Err(c.err(
                key,
                "",
                &format!(
                    "the {} is also drawn by pitch_error.random (members = \"{}\"): give its deviations or draw them, not both",
                    MEMBER[i],
                    drawn.map_or("", |d| d.2.name())
                ),
            ));
        }
        cumulative[i] = if let Some((class, seed, _)) = drawn {
            draw(geo, i, z, class, seed, c, provenance)?
        } else if let Some(&key) = given.first() {
            let single = key.contains("single");
            let values = member_values(pe, i, key, z, c, files, provenance)?;
            if single {
                close_single(values, key, closure, c, provenance)?
            } else {
                values
            }
        } else {
            // A member with no deviations given is perfect.
            vec![0.0; z]
        };
    }
    let (ea, eb) = contact_ratios(raw, geo, c)?;
    let errors = ToothErrors {
        pinion: cumulative[0].iter().map(|v| v * 1e-6 * scale).collect(),
        gear: cumulative[1].iter().map(|v| v * 1e-6 * scale).collect(),
        transverse_contact_ratio: ea,
        overlap_ratio: eb,
    };
    if errors.slots() > MAX_SLOTS {
        return Err(c.err(
            "mesh.overlap_ratio",
            num(eb),
            &format!(
                "eps_a + eps_b = {} puts {} tooth pairs in the zone at once; per-tooth errors integrate at most {MAX_SLOTS}",
                num(ea + eb),
                errors.slots()
            ),
        ));
    }
    Ok(Some(errors))
}

/// The deviations of member `i` given under `key` (in the config or a
/// file), um, `z` of them in tooth order, each finite and within bounds.
fn member_values(
    pe: &RawPitchError,
    i: usize,
    key: &str,
    z: usize,
    c: &Checker,
    files: &Files,
    provenance: &mut Vec<(String, String)>,
) -> Result<Vec<f64>, ConfigError> {
    let list = |v: &Option<Vec<f64>>| v.clone();
    let inline = match (i, key.contains("single")) {
        (0, true) => list(&pe.pinion_single_pitch_um),
        (0, false) => list(&pe.pinion_cumulative_pitch_um),
        (_, true) => list(&pe.gear_single_pitch_um),
        (_, false) => list(&pe.gear_cumulative_pitch_um),
    };
    let values = match (inline, key.ends_with("_file")) {
        (Some(v), false) => {
            if v.len() != z {
                return Err(c.err(
                    key,
                    format!("{} values", v.len()),
                    &format!(
                        "expected one value per tooth: the {} has {z} teeth",
                        MEMBER[i]
                    ),
                ));
            }
            provenance.push((key.to_string(), format!("given, {z} teeth")));
            v
        }
        _ => {
            let name = match (i, key.contains("single")) {
                (0, true) => pe.pinion_single_pitch_file.as_deref(),
                (0, false) => pe.pinion_cumulative_pitch_file.as_deref(),
                (_, true) => pe.gear_single_pitch_file.as_deref(),
                (_, false) => pe.gear_cumulative_pitch_file.as_deref(),
            }
            .unwrap_or_default();
            let t = files.table(key, name, c)?;
            let tooth = t.column("tooth", key, c)?;
            let dev = t.column("deviation_um", key, c)?;
            let mut v = vec![f64::NAN; z];
            for ((row, &k), &d) in t.rows.iter().map(|(l, _)| l).zip(&tooth).zip(&dev) {
                let slot = (k.fract() == 0.0 && k >= 1.0 && k <= z as f64).then(|| k as usize - 1);
                match slot {
                    Some(s) if v[s].is_nan() => v[s] = d,
                    Some(_) => {
                        return Err(c.err(
                            key,
                            format!("{name:?}"),
                            &format!("{}, line {row}: tooth {k} appears twice", t.path),
                        ))
                    }
                    None => {
                        return Err(c.err(
                            key,
                            format!("{name:?}"),
                            &format!(
                                "{}, line {row}: tooth {} is not a tooth of the {} (1 to {z})",
                                t.path,
                                num(k),
                                MEMBER[i]
                            ),
                        ))
                    }
                }
            }
            if let Some(missing) = v.iter().position(|x| x.is_nan()) {
                return Err(c.err(
                    key,
                    format!("{name:?}"),
                    &format!(
                        "{}: {} rows where the {} has {z} teeth (tooth {} is missing)",
                        t.path,
                        t.rows.len(),
                        MEMBER[i],
                        missing + 1
                    ),
                ));
            }
            provenance.push((key.to_string(), t.describe()));
            v
        }
    };
    for (k, v) in values.iter().enumerate() {
        c.within(
            &format!("{key}[tooth {}]", k + 1),
            *v,
            MAX_DISPLACEMENT_UM,
            "um",
        )?;
    }
    Ok(values)
}

/// Cumulative deviations from single ones, closing (or refusing) a sum
/// that is not zero.
fn close_single(
    mut single: Vec<f64>,
    key: &str,
    closure: Closure,
    c: &Checker,
    provenance: &mut Vec<(String, String)>,
) -> Result<Vec<f64>, ConfigError> {
    let sum: f64 = single.iter().sum();
    if sum.abs() > CLOSED_SUM_UM {
        match closure {
            Closure::Refuse => {
                return Err(c.err(
                    key,
                    format!("sum {} um", num(sum)),
                    "the single pitch deviations of a gear sum to zero (the last tooth closes the circle); set pitch_error.single_pitch_closure = \"close\" to subtract their mean",
                ))
            }
            Closure::Close => {
                let mean = sum / single.len() as f64;
                for f in &mut single {
                    *f -= mean;
                }
                provenance.push((
                    format!("{key} (closure)"),
                    format!(
                        "the single deviations summed to {} um; their mean {} um was subtracted from each so that the cumulative deviations close",
                        num(to_picometre(sum)),
                        num(to_picometre(mean))
                    ),
                ));
            }
        }
    }
    Ok(deviations::cumulative_from_single(&single))
}

/// A value in um rounded to whole picometres for a message (a sum of
/// report values such as -0.1 carries rounding noise in its last digits).
fn to_picometre(um: f64) -> f64 {
    (um * 1e6).round() / 1e6
}

/// A random gear of `class` for member `i`, um.
fn draw(
    geo: Option<&GeometryReport>,
    i: usize,
    z: usize,
    class: u32,
    seed: u64,
    c: &Checker,
    provenance: &mut Vec<(String, String)>,
) -> Result<Vec<f64>, ConfigError> {
    let g = geo.ok_or_else(|| {
        c.err(
            "pitch_error.random",
            "",
            "needs the geometric form (a [geometry] table): the class tolerances depend on the reference diameter and the module",
        )
    })?;
    let gear = &g.tolerance_gears[i];
    let key = "pitch_error.random.class";
    let geo_err = |e: geometry::GeometryError| c.err(key, class, &e.to_string());
    let f = geometry::single_pitch_tolerance(gear, class)
        .map_err(geo_err)?
        .rounded
        * 1e6;
    let cap = geometry::cumulative_pitch_tolerance(gear, class)
        .map_err(geo_err)?
        .rounded
        * 1e6;
    let drawn = deviations::random_cumulative(z, f, cap, seed, i);
    provenance.push((
        format!("pitch_error.random ({})", MEMBER[i]),
        format!(
            "ISO 1328-1:2013 class {class}, seed {seed}: f_pT {} um, F_pT {} um; drawn max |f_p| {} um, F_p {} um",
            num(f),
            num(cap),
            num(deviations::largest_single(&drawn)),
            num(deviations::cumulative_range(&drawn))
        ),
    ));
    Ok(drawn)
}

/// The contact ratios that share the mesh among the pairs: the geometry's,
/// or the lumped form's `mesh.transverse_contact_ratio` and `mesh.overlap_ratio`.
fn contact_ratios(
    raw: &RawConfig,
    geo: Option<&GeometryReport>,
    c: &Checker,
) -> Result<(f64, f64), ConfigError> {
    if let Some(g) = geo {
        return Ok((g.derived.transverse_contact_ratio, g.derived.overlap_ratio));
    }
    let m = &raw.mesh;
    match (m.transverse_contact_ratio, m.overlap_ratio) {
        (Some(ea), Some(eb)) => Ok((
            c.range("mesh.transverse_contact_ratio", ea, 1.0, 10.0, "")?,
            c.range("mesh.overlap_ratio", eb, 0.0, 20.0, "")?,
        )),
        _ => Err(c.err(
            "mesh.transverse_contact_ratio",
            "",
            "per-tooth pitch deviations share the mesh among the tooth pairs by their contact lines: give mesh.transverse_contact_ratio and mesh.overlap_ratio, or use the geometric form",
        )),
    }
}
