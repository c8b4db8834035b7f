//! Gear blanks as cylinders: mass, polar moment of inertia, and the equivalent
//! mass of a pair along the line of action (docs/model/02-equations.md and 09-baseline-and-validation.md).

use super::{positive, GeometryError};

/// Shape of a gear blank, modelled as a cylinder of the given outer radius and
/// face width (docs/model/09-baseline-and-validation.md uses solid discs on the reference diameter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Blank {
    /// Solid cylinder.
    SolidDisc,
    /// Cylinder with a concentric bore.
    DiscWithBore {
        /// Bore diameter, m (must be smaller than the outer diameter).
        bore_diameter: f64,
    },
}

/// Mass (kg) and polar moment of inertia about the axis (kg m^2) of a blank.
///
/// Solid: `m = rho pi r^2 b`, `I = m r^2 / 2`; bored:
/// `m = rho pi (r^2 - r_i^2) b`, `I = m (r^2 + r_i^2) / 2` (thick-walled
/// cylinder, any dynamics text). `outer_radius` and `face_width` in m,
/// `density` in kg/m^3. Errors for non-positive inputs or a bore not smaller
/// than the outer diameter.
pub fn mass_and_inertia(
    blank: &Blank,
    outer_radius: f64,
    face_width: f64,
    density: f64,
) -> Result<(f64, f64), GeometryError> {
    positive("blank outer radius r", outer_radius, 1e3, "mm")?;
    positive("blank face width b", face_width, 1e3, "mm")?;
    positive("blank density rho", density, 1.0, "kg/m^3")?;
    let r_i = match *blank {
        Blank::SolidDisc => 0.0,
        Blank::DiscWithBore { bore_diameter } => {
            positive("bore diameter d_i", bore_diameter, 1e3, "mm")?;
            if bore_diameter >= 2.0 * outer_radius {
                return Err(GeometryError::BoreTooLarge {
                    bore_diameter_mm: bore_diameter * 1e3,
                    outer_diameter_mm: 2.0 * outer_radius * 1e3,
                });
            }
            bore_diameter / 2.0
        }
    };
    let r = outer_radius;
    let mass = density * std::f64::consts::PI * (r * r - r_i * r_i) * face_width;
    Ok((mass, mass * (r * r + r_i * r_i) / 2.0))
}

/// Equivalent mass along the line of action, kg (docs/model/02-equations.md):
/// `m_e = 1 / (r_bp^2 / I_p + r_bg^2 / I_g)`, inertias in kg m^2, base radii in m.
pub fn equivalent_mass(i_p: f64, i_g: f64, r_bp: f64, r_bg: f64) -> Result<f64, GeometryError> {
    positive("pinion polar inertia I_p", i_p, 1.0, "kg m^2")?;
    positive("gear polar inertia I_g", i_g, 1.0, "kg m^2")?;
    positive("pinion base radius r_bp", r_bp, 1e3, "mm")?;
    positive("gear base radius r_bg", r_bg, 1e3, "mm")?;
    Ok(1.0 / (r_bp * r_bp / i_p + r_bg * r_bg / i_g))
}

#[cfg(test)]
mod tests {
    use super::super::involute::{derive, PairGeometry};
    use super::*;
    use std::f64::consts::PI;

    fn close(got: f64, want: f64, tol: f64) {
        assert!((got - want).abs() <= tol, "got {got}, want {want} +- {tol}");
    }

    #[test]
    fn baseline_masses_match_model_section_8() {
        let pair = PairGeometry::new(3e-3, [25, 40], 20.0 * PI / 180.0, 15.0 * PI / 180.0, 40e-3);
        let g = derive(&pair).unwrap();
        let (m_p, i_p) =
            mass_and_inertia(&Blank::SolidDisc, g.reference_radii[0], 40e-3, 7850.0).unwrap();
        let (m_g, i_g) =
            mass_and_inertia(&Blank::SolidDisc, g.reference_radii[1], 40e-3, 7850.0).unwrap();
        // The baseline table (docs, chapter 9; 5 significant digits) and lumped values (7 digits):
        // m_p 1.486807, m_g 3.806225 kg, I_p 1.120468e-3, I_g 7.343100e-3 kg m^2.
        close(m_p, 1.4868, 5e-5);
        close(m_g, 3.8062, 5e-5);
        close(m_p, 1.486807, 5e-7);
        close(m_g, 3.806225, 5e-7);
        close(i_p, 1.1205e-3, 5e-8);
        close(i_g, 7.3431e-3, 5e-8);
        close(i_p, 1.120468e-3, 5e-10);
        close(i_g, 7.343100e-3, 5e-10);
        let m_e = equivalent_mass(i_p, i_g, g.base_radii[0], g.base_radii[1]).unwrap();
        // Table 0.6105 kg, lumped 0.6104851 kg.
        close(m_e, 0.6105, 5e-5);
        close(m_e, 0.6104851, 5e-8);
    }

    #[test]
    fn bored_disc() {
        // Hand: r = 50 mm, r_i = 20 mm, b = 10 mm, rho = 1000:
        // m = 1000 pi (0.0025 - 0.0004) 0.01 = 0.0659734 kg,
        // I = m (0.0025 + 0.0004)/2 = 9.56615e-5 kg m^2.
        let (m, i) = mass_and_inertia(
            &Blank::DiscWithBore {
                bore_diameter: 40e-3,
            },
            50e-3,
            10e-3,
            1000.0,
        )
        .unwrap();
        close(m, 0.0659734, 1e-7);
        close(i, 9.56615e-5, 1e-10);
        let err = mass_and_inertia(
            &Blank::DiscWithBore {
                bore_diameter: 100e-3,
            },
            50e-3,
            10e-3,
            1000.0,
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("bore diameter d_i = 100.0000 mm is not smaller than the outer diameter 100.0000 mm"), "{msg}");
        assert!(equivalent_mass(0.0, 1.0, 1.0, 1.0).is_err());
    }
}
