//! The force law of the model, written once: the normal mesh deflection,
//! the mesh contact force with its backlash dead zone, the support forces
//! and the accelerations they give.
//!
//! ```text
//! delta_n = (x - y_p + y_g - e(t)) cos(beta_b) + (z_p - z_g) sin(beta_b)
//! F_n     = k(t) f(delta_n) + c_m delta_n'
//! ```
//!
//! Every generalized force is `-F_n d(delta_n)/dq`, which gives the signs of
//! the paper's dimensional equations exactly. The one-case right-hand side
//! ([`GearPairModel`](super::GearPairModel)), every lane of the batched
//! kernel and the gradient the modal analysis linearises all call these
//! functions, so the operations (and their order, which fixes the rounding)
//! cannot drift apart.

use crate::excitation::MeshInputs;
use crate::params::GearPair;
use crate::vocab::X;

/// Backlash dead zone with half backlash `b >= 0`: `d - b` above `b`, zero in
/// `[-b, b]`, `d + b` below `-b`.
///
/// Written as `d - clamp(d, -b, b)`, which is exact in floating point (in the
/// gap the result is `d - d = 0`) and free of data-dependent branches. The
/// clamp is two compare-selects, which compile to one `maxsd`/`minsd` each
/// (`f64::max`/`min` would add NaN fix-ups to the critical path of the
/// step); a NaN deflection stays NaN.
#[inline(always)]
pub fn backlash(d: f64, b: f64) -> f64 {
    let lower = if -b > d { -b } else { d };
    let clamped = if b < lower { b } else { lower };
    d - clamped
}

/// The constants of the right-hand side of one case: direction cosines of
/// the normal line of action, mesh and support coefficients, inverse masses.
///
/// Support entries are in the order of the state: `y_p, y_g, z_p, z_g`. A
/// rigid support has zero coefficients and a zero inverse mass, so its
/// coordinate never moves from zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// `cos(beta_b)`.
    pub cos_b: f64,
    /// `sin(beta_b)`.
    pub sin_b: f64,
    /// Half backlash `b_n`, m.
    pub half_backlash: f64,
    /// Mesh damping `c_m`, N s/m.
    pub mesh_damping: f64,
    /// The mesh damping while the teeth are apart: `c_m` (the paper's
    /// model) or zero ([`DampingScope`](crate::params::DampingScope)).
    pub separation_damping: f64,
    /// Support damping per support coordinate, N s/m.
    pub support_damping: [f64; 4],
    /// Support stiffness per support coordinate, N/m.
    pub support_stiffness: [f64; 4],
    /// Inverse mass per support coordinate, 1/kg (0 where the support is rigid).
    pub inverse_mass: [f64; 4],
    /// `1 / m_e`, 1/kg.
    pub inverse_equivalent_mass: f64,
    /// Static transverse mesh force `F_m = T_p / r_bp`, N.
    pub mean_force: f64,
}

impl Coefficients {
    /// The coefficients of a resolved pair.
    pub fn of(pair: &GearPair) -> Self {
        let supports = pair.supports();
        let masses = [
            pair.pinion.mass,
            pair.gear.mass,
            pair.pinion.mass,
            pair.gear.mass,
        ];
        Coefficients {
            cos_b: pair.base_helix_angle.cos(),
            sin_b: pair.base_helix_angle.sin(),
            half_backlash: pair.half_backlash,
            mesh_damping: pair.mesh_damping,
            separation_damping: pair
                .mesh_damping_scope
                .separation_damping(pair.mesh_damping),
            support_damping: supports.map(|s| s.damping()),
            support_stiffness: supports.map(|s| s.stiffness()),
            inverse_mass: std::array::from_fn(|i| {
                if supports[i].is_rigid() {
                    0.0
                } else {
                    1.0 / masses[i]
                }
            }),
            inverse_equivalent_mass: 1.0 / pair.equivalent_mass(),
            mean_force: pair.mean_mesh_force(),
        }
    }
}

/// The normal mesh deflection `delta_n` and its rate `delta_n'` of a state
/// under the error `e`, `e'` of `ex`.
#[inline(always)]
pub fn mesh_deflection(c: &Coefficients, ex: &MeshInputs, y: &[f64; 10]) -> (f64, f64) {
    let deflection = (y[X] - y[0] + y[1] - ex.error) * c.cos_b + (y[2] - y[3]) * c.sin_b;
    let rate = (y[9] - y[5] + y[6] - ex.error_rate) * c.cos_b + (y[7] - y[8]) * c.sin_b;
    (deflection, rate)
}

/// The normal mesh force `F_n = k(t) f(delta_n) + c_m delta_n'`, N (with
/// the damping only in contact when the pair's
/// [`DampingScope`](crate::params::DampingScope) says so).
#[inline(always)]
pub fn mesh_force(c: &Coefficients, ex: &MeshInputs, deflection: f64, rate: f64) -> f64 {
    mesh_force_in::<1>(c, &[ex.stiffness], &[0.0], deflection, rate)
}

/// The normal mesh force of `S` tooth pairs, N:
/// `sum_m k_m f(delta_n - o_m) + c_m delta_n'`, pair `m` with stiffness
/// `k_m` and opening `o_m` along the normal line of action (its pitch error
/// there). With one term (`S = 1`)
/// the opening is not used: `k(t) f(delta_n) + c_m delta_n'`, the paper's
/// mesh. The sum starts from the first term, so that one term is exactly
/// that product.
#[inline(always)]
pub fn mesh_force_in<const S: usize>(
    c: &Coefficients,
    stiffness: &[f64; S],
    opening: &[f64; S],
    deflection: f64,
    rate: f64,
) -> f64 {
    mesh_forces_in(c, stiffness, opening, deflection, rate).0
}

/// [`mesh_force_in`] and whether the teeth are in contact (some pair's
/// elastic force is not zero).
#[inline(always)]
pub fn mesh_forces_in<const S: usize>(
    c: &Coefficients,
    stiffness: &[f64; S],
    opening: &[f64; S],
    deflection: f64,
    rate: f64,
) -> (f64, bool) {
    mesh_forces_with::<S, true>(c, stiffness, opening, deflection, rate)
}

/// [`mesh_forces_in`] for a damping that acts in separation as in contact
/// (`SCOPED = false`: `c.separation_damping == c.mesh_damping`, the
/// default), with no choice between them to make; `SCOPED = true` makes it.
/// Both give the same bits where `SCOPED = false` applies.
#[inline(always)]
pub fn mesh_forces_with<const S: usize, const SCOPED: bool>(
    c: &Coefficients,
    stiffness: &[f64; S],
    opening: &[f64; S],
    deflection: f64,
    rate: f64,
) -> (f64, bool) {
    let b = c.half_backlash;
    let mut f = if S == 1 {
        stiffness[0] * backlash(deflection, b)
    } else {
        stiffness[0] * backlash(deflection - opening[0], b)
    };
    for (k, o) in stiffness.iter().zip(opening).skip(1) {
        f += k * backlash(deflection - o, b);
    }
    // With no elastic force the teeth are apart: the damping that acts
    // then is `c_m` or zero. With the default both are `c_m`, the same bits.
    let contact = f != 0.0;
    let damping = if !SCOPED || contact {
        c.mesh_damping
    } else {
        c.separation_damping
    };
    (f + damping * rate, contact)
}

/// Acceleration of a support coordinate `q` (velocity `v`) under the
/// generalized mesh force `applied`: `(applied - c v - k q) / m`.
#[inline(always)]
pub fn support_acceleration(
    applied: f64,
    damping: f64,
    stiffness: f64,
    q: f64,
    v: f64,
    inverse_mass: f64,
) -> f64 {
    (applied - damping * v - stiffness * q) * inverse_mass
}

/// The right-hand side at one state and instant: the five accelerations
/// `[y_p'', y_g'', z_p'', z_g'', x'']` (the velocities are the state's own)
/// with the mesh deflection and force they come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rhs {
    /// Accelerations `[y_p'', y_g'', z_p'', z_g'', x'']`.
    pub acceleration: [f64; 5],
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: f64,
    /// Normal mesh force `F_n`, N.
    pub force: f64,
    /// The contact force: `F_n` while the teeth are in contact, zero while
    /// they are apart (whatever the damping does then), N.
    pub contact_force: f64,
}

/// Accelerations of a state under the mesh inputs `ex`.
#[inline(always)]
pub fn accelerations(c: &Coefficients, ex: &MeshInputs, y: &[f64; 10]) -> Rhs {
    accelerations_in::<1>(c, ex, &[ex.stiffness], &[0.0], y)
}

/// [`accelerations_in`] for as many pairs as the slices hold (1 to
/// [`MAX_SLOTS`](crate::excitation::MAX_SLOTS)), for the one-case paths that
/// evaluate the pairs at any instant.
pub fn accelerations_of_pairs(
    c: &Coefficients,
    ex: &MeshInputs,
    stiffness: &[f64],
    opening: &[f64],
    y: &[f64; 10],
) -> Rhs {
    fn run<const S: usize>(
        c: &Coefficients,
        ex: &MeshInputs,
        k: &[f64],
        o: &[f64],
        y: &[f64; 10],
    ) -> Rhs {
        accelerations_in::<S>(
            c,
            ex,
            &std::array::from_fn(|m| k[m]),
            &std::array::from_fn(|m| o[m]),
            y,
        )
    }
    assert_eq!(stiffness.len(), opening.len(), "one opening per pair");
    match stiffness.len() {
        1 => run::<1>(c, ex, stiffness, opening, y),
        2 => run::<2>(c, ex, stiffness, opening, y),
        3 => run::<3>(c, ex, stiffness, opening, y),
        4 => run::<4>(c, ex, stiffness, opening, y),
        5 => run::<5>(c, ex, stiffness, opening, y),
        6 => run::<6>(c, ex, stiffness, opening, y),
        n => panic!("{n} tooth pairs: at most 6 are integrated"),
    }
}

/// Accelerations of a state whose mesh force has `S` tooth-pair terms
/// ([`mesh_force_in`]): `ex` gives the error and its rate common to every
/// pair, `stiffness` and `opening` each pair's own (`S = 1`: the paper's
/// mesh, `stiffness = [k(t)]`).
#[inline(always)]
pub fn accelerations_in<const S: usize>(
    c: &Coefficients,
    ex: &MeshInputs,
    stiffness: &[f64; S],
    opening: &[f64; S],
    y: &[f64; 10],
) -> Rhs {
    accelerations_with::<S, true>(c, ex, stiffness, opening, y)
}

/// [`accelerations_in`] with the damping choice made at compile time
/// ([`mesh_forces_with`]): the batched kernel runs `SCOPED = false` for
/// batches whose every lane damps in separation as in contact.
#[inline(always)]
pub fn accelerations_with<const S: usize, const SCOPED: bool>(
    c: &Coefficients,
    ex: &MeshInputs,
    stiffness: &[f64; S],
    opening: &[f64; S],
    y: &[f64; 10],
) -> Rhs {
    let (deflection, rate) = mesh_deflection(c, ex, y);
    let (force, contact) = mesh_forces_with::<S, SCOPED>(c, stiffness, opening, deflection, rate);
    let contact_force = if contact { force } else { 0.0 };
    let fy = force * c.cos_b;
    let fz = force * c.sin_b;
    // -F_n d(delta_n)/dq for q = y_p, y_g, z_p, z_g.
    let applied = [fy, -fy, -fz, fz];
    let acceleration = [
        support_acceleration(
            applied[0],
            c.support_damping[0],
            c.support_stiffness[0],
            y[0],
            y[5],
            c.inverse_mass[0],
        ),
        support_acceleration(
            applied[1],
            c.support_damping[1],
            c.support_stiffness[1],
            y[1],
            y[6],
            c.inverse_mass[1],
        ),
        support_acceleration(
            applied[2],
            c.support_damping[2],
            c.support_stiffness[2],
            y[2],
            y[7],
            c.inverse_mass[2],
        ),
        support_acceleration(
            applied[3],
            c.support_damping[3],
            c.support_stiffness[3],
            y[3],
            y[8],
            c.inverse_mass[3],
        ),
        (c.mean_force - fy) * c.inverse_equivalent_mass,
    ];
    Rhs {
        acceleration,
        deflection,
        force,
        contact_force,
    }
}

/// `d(delta_n)/dq` in the coordinates `[y_p, y_g, z_p, z_g, x]`: the mesh
/// deflection of each unit coordinate, with no error. The deflection is
/// linear, so this is its exact gradient, `[-cos, cos, sin, -sin, cos]`.
pub fn mesh_gradient(cos_b: f64, sin_b: f64) -> [f64; 5] {
    let c = Coefficients {
        cos_b,
        sin_b,
        half_backlash: 0.0,
        mesh_damping: 0.0,
        separation_damping: 0.0,
        support_damping: [0.0; 4],
        support_stiffness: [0.0; 4],
        inverse_mass: [0.0; 4],
        inverse_equivalent_mass: 0.0,
        mean_force: 0.0,
    };
    let still = MeshInputs {
        stiffness: 0.0,
        error: 0.0,
        error_rate: 0.0,
    };
    std::array::from_fn(|i| {
        let mut y = [0.0; 10];
        y[i] = 1.0;
        mesh_deflection(&c, &still, &y).0
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backlash_dead_zone_matches_its_three_branches() {
        let b = 50e-6;
        // Drive side, gap, back side, and the two edges, against the
        // piecewise definition f(d) = d - b, 0, d + b.
        assert_eq!(backlash(80e-6, b), 80e-6 - b);
        assert_eq!(backlash(10e-6, b), 0.0);
        assert_eq!(backlash(-10e-6, b), 0.0);
        assert_eq!(backlash(-80e-6, b), -80e-6 + b);
        assert_eq!(backlash(b, b), 0.0);
        assert_eq!(backlash(-b, b), 0.0);
        assert_eq!(backlash(3.0, 0.0), 3.0);
        assert!(backlash(f64::NAN, b).is_nan());
    }

    #[test]
    fn mesh_gradient_is_the_direction_of_the_normal_line_of_action() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        assert_eq!(mesh_gradient(c, s), [-c, c, s, -s, c]);
    }
}
