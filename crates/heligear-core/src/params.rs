//! Resolved model parameters: every quantity of the model in SI units.
//!
//! A [`GearPair`] is a plain value. It is what a config resolves to, what the
//! model integrates and what the non-dimensional set, the modal analysis and
//! the reports are computed from.

use crate::excitation::{Excitation, MeshStiffness};
use crate::vocab::Form;
use serde::Serialize;
use std::f64::consts::PI;

/// How a body is held in one direction (transverse or axial).
///
/// The support's formula is its force on the body; the force law (the
/// model's `force` module) reads it through [`stiffness`](Self::stiffness),
/// [`damping`](Self::damping) and [`is_rigid`](Self::is_rigid). A bearing
/// model (a nonlinear or load-dependent stiffness) is a new variant here.
///
/// Serialised as `{"stiffness": k, "damping": c}` for a spring, `null` for a
/// rigid support.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Support {
    /// A linear spring and viscous damper to ground: force `-k q - c q'`.
    Spring {
        /// Stiffness, N/m.
        stiffness: f64,
        /// Viscous damping coefficient, N s/m.
        damping: f64,
    },
    /// No motion in this direction: the coordinate stays at zero.
    Rigid,
}

impl Support {
    /// Stiffness, N/m (0 for a rigid support, whose coordinate never moves).
    pub fn stiffness(&self) -> f64 {
        match self {
            Support::Spring { stiffness, .. } => *stiffness,
            Support::Rigid => 0.0,
        }
    }

    /// Damping coefficient, N s/m (0 for a rigid support).
    pub fn damping(&self) -> f64 {
        match self {
            Support::Spring { damping, .. } => *damping,
            Support::Rigid => 0.0,
        }
    }

    /// Whether the support allows no motion.
    pub fn is_rigid(&self) -> bool {
        matches!(self, Support::Rigid)
    }

    /// Static displacement under a constant force `f`, m: `f / k` for a
    /// spring, 0 for a rigid support.
    pub fn static_displacement(&self, f: f64) -> f64 {
        match self {
            Support::Spring { stiffness, .. } => f / stiffness,
            Support::Rigid => 0.0,
        }
    }

    /// The same support in units where stiffness is `k_unit` N/m and
    /// damping `c_unit` N s/m.
    fn scaled(&self, k_unit: f64, c_unit: f64) -> Support {
        match self {
            Support::Spring { stiffness, damping } => Support::Spring {
                stiffness: stiffness / k_unit,
                damping: damping / c_unit,
            },
            Support::Rigid => Support::Rigid,
        }
    }
}

/// One body of the pair (pinion or gear) as the lumped model sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Body {
    /// Number of teeth.
    pub teeth: u32,
    /// Translating mass, kg.
    pub mass: f64,
    /// Polar moment of inertia about the axis, kg m^2.
    pub polar_inertia: f64,
    /// Base circle radius, m.
    pub base_radius: f64,
    /// Transverse support (along the line of action).
    pub transverse: Support,
    /// Axial support.
    pub axial: Support,
}

/// The resolved gear pair: every parameter of docs/model (chapters 2 and 3) in SI.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearPair {
    /// Driving pinion.
    pub pinion: Body,
    /// Driven gear.
    pub gear: Body,
    /// Base helix angle `beta_b`, rad.
    pub base_helix_angle: f64,
    /// The excitation: mesh stiffness and pitch error (serialised as the
    /// two keys `mesh_stiffness` and `pitch_error`).
    #[serde(flatten)]
    pub excitation: Excitation,
    /// Mesh damping `c_m`, N s/m.
    pub mesh_damping: f64,
    /// When the mesh damping acts: always (the paper's model, the default)
    /// or only while the teeth are in contact. Left out of the serialised
    /// pair when it is the default, so that the fingerprints of existing
    /// studies stay as they were.
    #[serde(default, skip_serializing_if = "DampingScope::is_always")]
    pub mesh_damping_scope: DampingScope,
    /// Half backlash `b_n` along the normal line of action, m.
    pub half_backlash: f64,
    /// Pinion torque `T_p`, N m (the gear torque is in static balance).
    pub pinion_torque: f64,
    /// Pinion speed, rev/min.
    pub pinion_speed_rpm: f64,
}

/// When the viscous mesh damping `c_m delta_n'` acts (config key
/// `mesh.damping_in_separation`, `dimensionless.damping_in_separation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingScope {
    /// In contact and in separation alike (`true`, the default): the paper's
    /// model, in which the damper pulls the teeth while they are apart.
    #[default]
    Always,
    /// Only while the teeth are in contact (`false`), as much of the later
    /// literature models it: the mesh force is exactly zero whenever the
    /// teeth are apart.
    InContact,
}

impl DampingScope {
    /// `Always` for `true`, `InContact` for `false`.
    pub fn from_in_separation(in_separation: bool) -> Self {
        if in_separation {
            DampingScope::Always
        } else {
            DampingScope::InContact
        }
    }

    /// Whether the damping acts while the teeth are apart.
    pub fn in_separation(self) -> bool {
        self == DampingScope::Always
    }

    /// The damping coefficient that acts while the teeth are apart, for a
    /// mesh damping `c_m`: `c_m`, or zero.
    pub fn separation_damping(self, mesh_damping: f64) -> f64 {
        match self {
            DampingScope::Always => mesh_damping,
            DampingScope::InContact => 0.0,
        }
    }

    fn is_always(&self) -> bool {
        *self == DampingScope::Always
    }
}

impl GearPair {
    /// A pair of unit values (1 kg, 1 kg m^2, 1 m, 1 N/m, one tooth), for
    /// what depends on a pair's shape alone and not on its numbers: its map
    /// of coordinates.
    pub fn nominal() -> GearPair {
        let spring = Support::Spring {
            stiffness: 1.0,
            damping: 0.0,
        };
        let body = Body {
            teeth: 1,
            mass: 1.0,
            polar_inertia: 1.0,
            base_radius: 1.0,
            transverse: spring,
            axial: spring,
        };
        GearPair {
            pinion: body,
            gear: body,
            base_helix_angle: 0.0,
            excitation: Excitation {
                mesh_stiffness: MeshStiffness {
                    mean: 1.0,
                    cos: Vec::new(),
                    sin: Vec::new(),
                },
                pitch_error: crate::excitation::PitchError {
                    mean: 0.0,
                    amplitude: 0.0,
                    phase: 0.0,
                    higher_harmonics: Vec::new(),
                },
                tooth_errors: None,
            },
            mesh_damping: 0.0,
            mesh_damping_scope: DampingScope::Always,
            half_backlash: 0.0,
            pinion_torque: 1.0,
            pinion_speed_rpm: 1.0,
        }
    }

    /// Equivalent mass of the relative rotation, `m_e = 1/(r_bp^2/I_p + r_bg^2/I_g)`, kg.
    pub fn equivalent_mass(&self) -> f64 {
        1.0 / (self.pinion.base_radius.powi(2) / self.pinion.polar_inertia
            + self.gear.base_radius.powi(2) / self.gear.polar_inertia)
    }

    /// Gear torque in static balance, `T_g = T_p r_bg / r_bp`, N m.
    pub fn gear_torque(&self) -> f64 {
        self.pinion_torque * self.gear.base_radius / self.pinion.base_radius
    }

    /// Static mesh force along the transverse line of action, `F_m = T_p / r_bp`, N.
    pub fn mean_mesh_force(&self) -> f64 {
        self.pinion_torque / self.pinion.base_radius
    }

    /// Mesh frequency `Omega = 2 pi z_p n_p / 60`, rad/s.
    pub fn mesh_frequency(&self) -> f64 {
        2.0 * PI * self.pinion.teeth as f64 * self.pinion_speed_rpm / 60.0
    }

    /// Mesh frequency in Hz.
    pub fn mesh_frequency_hz(&self) -> f64 {
        self.pinion.teeth as f64 * self.pinion_speed_rpm / 60.0
    }

    /// Mesh period `T_z`, s.
    pub fn mesh_period(&self) -> f64 {
        60.0 / (self.pinion.teeth as f64 * self.pinion_speed_rpm)
    }

    /// Mesh natural frequency `omega_n = sqrt(k_m / m_e)`, rad/s.
    pub fn mesh_natural_frequency(&self) -> f64 {
        (self.excitation.mesh_stiffness.mean / self.equivalent_mass()).sqrt()
    }

    /// Static normal mesh force `F_m / cos(beta_b)`, N.
    pub fn static_normal_force(&self) -> f64 {
        self.mean_mesh_force() / self.base_helix_angle.cos()
    }

    /// The transmission error `x - e` of the unloaded pair with the flanks
    /// touching on the side the load presses (the drive flanks for a
    /// positive or zero torque): `± b_n / cos(beta_b)`, m. The static
    /// transmission error under load is measured from it.
    pub fn flank_contact_transmission_error(&self) -> f64 {
        let side = if self.static_normal_force() < 0.0 {
            -1.0
        } else {
            1.0
        };
        side * self.half_backlash / self.base_helix_angle.cos()
    }

    /// Static elastic normal mesh deflection `F_n / k_m` (beyond the backlash), m.
    pub fn static_mesh_deflection(&self) -> f64 {
        self.static_normal_force() / self.excitation.mesh_stiffness.mean
    }

    /// The supports of the four support coordinates, in state order:
    /// `y_p, y_g, z_p, z_g`.
    pub fn supports(&self) -> [Support; 4] {
        [
            self.pinion.transverse,
            self.gear.transverse,
            self.pinion.axial,
            self.gear.axial,
        ]
    }

    /// The same pair in other units: lengths in `length` m, times in `time`
    /// s, masses in `mass` kg (angles, tooth counts and ratios unchanged).
    /// With `b'`, `1/omega_n` and `m_e` as the units this is the pair of the
    /// non-dimensional form: every displacement is a `delta`, every time a
    /// `tau`, and the same model integrates both.
    pub fn scaled(&self, length: f64, time: f64, mass: f64) -> GearPair {
        let force = mass * length / (time * time);
        let stiffness = mass / (time * time);
        let damping = mass / time;
        let body = |b: &Body| Body {
            teeth: b.teeth,
            mass: b.mass / mass,
            polar_inertia: b.polar_inertia / (mass * length * length),
            base_radius: b.base_radius / length,
            transverse: b.transverse.scaled(stiffness, damping),
            axial: b.axial.scaled(stiffness, damping),
        };
        let k = &self.excitation.mesh_stiffness;
        let e = &self.excitation.pitch_error;
        GearPair {
            mesh_damping_scope: self.mesh_damping_scope,
            pinion: body(&self.pinion),
            gear: body(&self.gear),
            base_helix_angle: self.base_helix_angle,
            excitation: Excitation {
                mesh_stiffness: MeshStiffness {
                    mean: k.mean / stiffness,
                    cos: k.cos.iter().map(|a| a / stiffness).collect(),
                    sin: k.sin.iter().map(|c| c / stiffness).collect(),
                },
                pitch_error: crate::excitation::PitchError {
                    mean: e.mean / length,
                    amplitude: e.amplitude / length,
                    phase: e.phase,
                    higher_harmonics: e
                        .higher_harmonics
                        .iter()
                        .map(|&(a, phi)| (a / length, phi))
                        .collect(),
                },
                tooth_errors: self.excitation.tooth_errors.as_ref().map(|t| {
                    crate::excitation::ToothErrors {
                        pinion: t.pinion.iter().map(|v| v / length).collect(),
                        gear: t.gear.iter().map(|v| v / length).collect(),
                        ..t.clone()
                    }
                }),
            },
            mesh_damping: self.mesh_damping / damping,
            half_backlash: self.half_backlash / length,
            pinion_torque: self.pinion_torque / (force * length),
            // rev/min is a frequency: in the new unit of time it is `rpm * time`.
            pinion_speed_rpm: self.pinion_speed_rpm * time,
        }
    }

    /// The form whose units the pair is in, which names its outputs:
    /// [`Form::Dimensionless`] for a pair in the unit scales of the
    /// non-dimensional form (half backlash `b' = 1 m`, `m_e = 1 kg`, `k_m =
    /// 1 N/m`, so `omega_n = 1 rad/s`) on rigid supports, a spur mesh:
    /// the pair a `[dimensionless]` config resolves to, whose metres are
    /// `b'` and whose seconds are `1/omega_n`. [`Form::Physical`] for every
    /// other pair (a physical config's half backlash is at most 50 mm).
    pub fn form(&self) -> Form {
        let unit_scales = self.half_backlash == 1.0
            && self.equivalent_mass() == 1.0
            && self.excitation.mesh_stiffness.mean == 1.0;
        let torsional_only = self.supports().iter().all(Support::is_rigid);
        if unit_scales && torsional_only && self.base_helix_angle == 0.0 {
            Form::Dimensionless
        } else {
            Form::Physical
        }
    }

    /// With per-tooth errors, the tooth counts `(z_p, z_g)` whose shaft
    /// orders the measures resolve; `None` otherwise.
    pub fn shaft_teeth(&self) -> Option<[usize; 2]> {
        self.excitation
            .tooth_errors
            .as_ref()
            .map(|_| [self.pinion.teeth as usize, self.gear.teeth as usize])
    }

    /// The non-dimensional parameter set: `b'` the half backlash, `omega_n
    /// = sqrt(k_m/m_e)`. Entries of a rigid support (and the mesh's ratios
    /// to a body held rigid in both directions) are `None`.
    ///
    /// Requires a positive half backlash (the nominal displacement `b'`).
    pub fn nondimensional(&self) -> Nondimensional {
        let me = self.equivalent_mass();
        let km = self.excitation.mesh_stiffness.mean;
        let wn = self.mesh_natural_frequency();
        let b = self.half_backlash;
        let (mp, mg) = (self.pinion.mass, self.gear.mass);
        let cm = self.mesh_damping;
        let kappa = |s: &Support, m: f64| (!s.is_rigid()).then(|| s.stiffness() / (m * wn * wn));
        let eta = |s: &Support, m: f64| (!s.is_rigid()).then(|| s.damping() / (2.0 * m * wn));
        let moves = |body: &Body| !(body.transverse.is_rigid() && body.axial.is_rigid());
        let (p, g) = (&self.pinion, &self.gear);
        Nondimensional {
            nominal_displacement: b,
            natural_frequency: wn,
            natural_frequency_hz: wn / (2.0 * PI),
            omega: self.mesh_frequency() / wn,
            kappa_11: kappa(&p.transverse, mp),
            kappa_21: kappa(&g.transverse, mg),
            kappa_12: kappa(&p.axial, mp),
            kappa_22: kappa(&g.axial, mg),
            kappa_10: moves(p).then(|| km / (mp * wn * wn)),
            kappa_20: moves(g).then(|| km / (mg * wn * wn)),
            kappa_0: km / (me * wn * wn),
            eta_11: eta(&p.transverse, mp),
            eta_21: eta(&g.transverse, mg),
            eta_12: eta(&p.axial, mp),
            eta_22: eta(&g.axial, mg),
            epsilon_10: moves(p).then(|| cm / (2.0 * mp * wn)),
            epsilon_20: moves(g).then(|| cm / (2.0 * mg * wn)),
            epsilon_0: cm / (2.0 * me * wn),
            f_n: self.mean_mesh_force() / (me * b * wn * wn),
            e_bar_mean: self.excitation.pitch_error.mean / b,
            e_bar_amplitude: self.excitation.pitch_error.amplitude / b,
            stiffness_cos: self
                .excitation
                .mesh_stiffness
                .cos
                .iter()
                .map(|a| a / km)
                .collect(),
            stiffness_sin: self
                .excitation
                .mesh_stiffness
                .sin
                .iter()
                .map(|c| c / km)
                .collect(),
        }
    }
}

/// The non-dimensional parameters of docs/model/04-dimensionless.md.
///
/// Index convention: first digit the body (1 pinion, 2 gear), second the
/// direction (1 transverse, 2 axial, 0 the mesh).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Nondimensional {
    /// Nominal displacement `b'` (the half backlash), m.
    pub nominal_displacement: f64,
    /// `omega_n = sqrt(k_m/m_e)`, rad/s.
    pub natural_frequency: f64,
    /// `omega_n / (2 pi)`, Hz.
    pub natural_frequency_hz: f64,
    /// Mesh frequency over natural frequency, `Omega / omega_n`.
    pub omega: f64,
    /// `k_py / (m_p omega_n^2)`.
    pub kappa_11: Option<f64>,
    /// `k_gy / (m_g omega_n^2)`.
    pub kappa_21: Option<f64>,
    /// `k_pz / (m_p omega_n^2)`.
    pub kappa_12: Option<f64>,
    /// `k_gz / (m_g omega_n^2)`.
    pub kappa_22: Option<f64>,
    /// `k_m / (m_p omega_n^2)`.
    pub kappa_10: Option<f64>,
    /// `k_m / (m_g omega_n^2)`.
    pub kappa_20: Option<f64>,
    /// `k_m / (m_e omega_n^2)`, 1 by construction.
    pub kappa_0: f64,
    /// `c_py / (2 m_p omega_n)`.
    pub eta_11: Option<f64>,
    /// `c_gy / (2 m_g omega_n)`.
    pub eta_21: Option<f64>,
    /// `c_pz / (2 m_p omega_n)`.
    pub eta_12: Option<f64>,
    /// `c_gz / (2 m_g omega_n)`.
    pub eta_22: Option<f64>,
    /// `c_m / (2 m_p omega_n)`.
    pub epsilon_10: Option<f64>,
    /// `c_m / (2 m_g omega_n)`.
    pub epsilon_20: Option<f64>,
    /// `c_m / (2 m_e omega_n)`.
    pub epsilon_0: f64,
    /// `F_m / (m_e b' omega_n^2)`.
    pub f_n: f64,
    /// `e_0 / b'`.
    pub e_bar_mean: f64,
    /// `e_r / b'`.
    pub e_bar_amplitude: f64,
    /// `a_n / k_m`.
    pub stiffness_cos: Vec<f64>,
    /// `c_n / k_m`.
    pub stiffness_sin: Vec<f64>,
}
