//! The force law's pieces, written once: the backlash dead zone, the mesh
//! contact force of one or several tooth pairs, and a support's force on
//! its coordinate. [`super::law`] assembles them into a system's
//! accelerations for every path (the kernel's lanes, the one-case path, the
//! modal linearisation), so the operations (and their order, which fixes
//! the rounding) cannot drift apart.
//!
//! ```text
//! F_n = sum_m k_m f(delta_n - o_m) + c_m delta_n'
//! ```

use super::wide::{Isa, Mask, Portable, Wide};
use crate::excitation::MeshInputs;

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
    backlash_lanes::<1, Portable>(Wide::new([d]), Wide::new([b])).0[0]
}

/// [`backlash`] of `L` lanes.
#[inline(always)]
pub fn backlash_lanes<const L: usize, I: Isa>(d: Wide<L, I>, b: Wide<L, I>) -> Wide<L, I> {
    let lower = Wide::select((-b).gt(d), -b, d);
    let clamped = Wide::select(b.lt(lower), b, lower);
    d - clamped
}

/// The coefficients of one mesh of a case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshCoefficients {
    /// `cos(beta_b)`.
    pub cos_b: f64,
    /// `sin(beta_b)`.
    pub sin_b: f64,
    /// Half backlash `b_n`, m.
    pub half_backlash: f64,
    /// Mesh damping `c_m`, N s/m.
    pub damping: f64,
    /// The mesh damping while the teeth are apart: `c_m` (the paper's
    /// model) or zero ([`DampingScope`](crate::params::DampingScope)).
    pub separation_damping: f64,
}

/// The normal mesh force `F_n = k(t) f(delta_n) + c_m delta_n'`, N (with
/// the damping only in contact when the pair's
/// [`DampingScope`](crate::params::DampingScope) says so).
#[inline(always)]
pub fn mesh_force(c: &MeshCoefficients, ex: &MeshInputs, deflection: f64, rate: f64) -> f64 {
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
    c: &MeshCoefficients,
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
    c: &MeshCoefficients,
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
    c: &MeshCoefficients,
    stiffness: &[f64; S],
    opening: &[f64; S],
    deflection: f64,
    rate: f64,
) -> (f64, bool) {
    let (f, contact) = mesh_forces_lanes::<1, S, SCOPED, Portable>(
        Wide::new([c.half_backlash]),
        Wide::new([c.damping]),
        Wide::new([c.separation_damping]),
        &stiffness.map(|k| Wide::new([k])),
        &opening.map(|o| Wide::new([o])),
        Wide::new([deflection]),
        Wide::new([rate]),
    );
    (f.0[0], contact.lane(0))
}

/// [`mesh_forces_with`] of `L` lanes at once: the one formula of the mesh
/// force, which the scalar paths call with one lane.
#[inline(always)]
pub fn mesh_forces_lanes<const L: usize, const S: usize, const SCOPED: bool, I: Isa>(
    half_backlash: Wide<L, I>,
    damping: Wide<L, I>,
    separation_damping: Wide<L, I>,
    stiffness: &[Wide<L, I>; S],
    opening: &[Wide<L, I>; S],
    deflection: Wide<L, I>,
    rate: Wide<L, I>,
) -> (Wide<L, I>, Mask<L, I>) {
    let b = half_backlash;
    let mut f = if S == 1 {
        stiffness[0] * backlash_lanes(deflection, b)
    } else {
        stiffness[0] * backlash_lanes(deflection - opening[0], b)
    };
    for m in 1..S {
        f += stiffness[m] * backlash_lanes(deflection - opening[m], b);
    }
    // With no elastic force the teeth are apart: the damping that acts
    // then is `c_m` or zero. With the default both are `c_m`, the same bits.
    let contact = f.ne(Wide::splat(0.0));
    let c = if SCOPED {
        Wide::select(contact, damping, separation_damping)
    } else {
        damping
    };
    (f + c * rate, contact)
}

/// Acceleration of a support coordinate `q` (velocity `v`) under the
/// generalized mesh force `applied`: `(applied - c v - k q) / m`.
#[inline(always)]
pub fn support_acceleration<const L: usize, I: Isa>(
    applied: Wide<L, I>,
    damping: Wide<L, I>,
    stiffness: Wide<L, I>,
    q: Wide<L, I>,
    v: Wide<L, I>,
    inverse_mass: Wide<L, I>,
) -> Wide<L, I> {
    (applied - damping * v - stiffness * q) * inverse_mass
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
}
