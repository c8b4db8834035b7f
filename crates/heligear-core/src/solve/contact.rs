//! Contact counts over the record: the share of samples with the teeth
//! apart and in back-side contact, and with per-tooth errors the share of
//! each tooth pair's time in the zone that it carries load.
//!
//! With one mesh-force term the mesh is apart when `|delta_n| <= b_n` and
//! on the back flank when `delta_n < -b_n`. With tooth pairs, a pair is
//! engaged while its contact-line share is positive and in contact while
//! `|delta_n - o_m| > b_n` (`o_m` its opening); the mesh is apart when no
//! engaged pair is in contact and on the back flank when any engaged pair
//! is.

#![allow(clippy::needless_range_loop)]

use super::kernel::Lane;
use crate::model::law::MeshPoint;
use serde::Serialize;

/// The contact shares of one finished case.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Contact {
    /// Share of recorded samples with the teeth apart.
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact.
    pub backside_fraction: f64,
    /// With per-tooth errors, for each tooth pair of the hunting-tooth
    /// cycle (pair `k` meshes pinion tooth `k mod z_p` with gear tooth
    /// `k mod z_g`), the share of its recorded time in the zone of action
    /// that it is in contact; empty otherwise.
    pub pair_contact_fractions: Vec<f64>,
}

/// Contact counts of `L` lanes over a record.
///
/// With tooth pairs the counts of each mesh period are kept per slot (no
/// index arithmetic per sample) and handed to the pairs in the slots when
/// the period ends ([`end_period`](Self::end_period)).
pub(crate) struct ContactCounts<const L: usize, const S: usize> {
    half_backlash: Lane<L>,
    samples: usize,
    apart: [usize; L],
    back: [usize; L],
    /// This mesh period's samples engaged and in contact, per slot.
    slot_engaged: [[u32; L]; S],
    slot_touching: [[u32; L]; S],
    /// Per pair of the cycle: samples engaged, samples in contact.
    engaged: Vec<[u32; L]>,
    touching: Vec<[u32; L]>,
    cycle: usize,
}

impl<const L: usize, const S: usize> ContactCounts<L, S> {
    pub(crate) fn new(half_backlash: Lane<L>, cycle: usize) -> Self {
        let n = if S > 1 { cycle } else { 0 };
        ContactCounts {
            half_backlash,
            samples: 0,
            apart: [0; L],
            back: [0; L],
            slot_engaged: [[0; L]; S],
            slot_touching: [[0; L]; S],
            engaged: vec![[0; L]; n],
            touching: vec![[0; L]; n],
            cycle,
        }
    }

    /// One sample of the paper's mesh (one term).
    #[inline(always)]
    pub(crate) fn mesh(&mut self, deflection: &Lane<L>) {
        self.samples += 1;
        for l in 0..L {
            let (d, b) = (deflection[l], self.half_backlash[l]);
            self.apart[l] += (d.abs() <= b) as usize;
            self.back[l] += (d < -b) as usize;
        }
    }

    /// One sample of `S` tooth pairs at grid point `g`, with the openings
    /// `o` (normal line of action) of the current mesh period.
    #[inline(always)]
    pub(crate) fn pairs(&mut self, g: &MeshPoint<L, S>, o: &[Lane<L>; S], deflection: &Lane<L>) {
        self.samples += 1;
        for l in 0..L {
            let b = self.half_backlash[l];
            let (mut any_contact, mut any_back) = (false, false);
            for m in 0..S {
                let engaged = g.stiffness[m][l] > 0.0;
                let d = deflection[l] - o[m][l];
                let contact = engaged & (d.abs() > b);
                self.slot_engaged[m][l] += engaged as u32;
                self.slot_touching[m][l] += contact as u32;
                any_contact |= contact;
                any_back |= engaged & (d < -b);
            }
            self.apart[l] += (!any_contact) as usize;
            self.back[l] += any_back as usize;
        }
    }

    /// The end of mesh period `n` of the cycle: the slots' counts go to
    /// their pairs (slot `m` holds the pair that entered `m` periods ago).
    pub(crate) fn end_period(&mut self, n: usize) {
        for m in 0..S {
            let k = (n + self.cycle - m % self.cycle) % self.cycle;
            for l in 0..L {
                self.engaged[k][l] += self.slot_engaged[m][l];
                self.touching[k][l] += self.slot_touching[m][l];
            }
            self.slot_engaged[m] = [0; L];
            self.slot_touching[m] = [0; L];
        }
    }

    /// The shares of lane `l`.
    pub(crate) fn finish(&self, l: usize) -> Contact {
        let n = self.samples as f64;
        Contact {
            separation_fraction: self.apart[l] as f64 / n,
            backside_fraction: self.back[l] as f64 / n,
            pair_contact_fractions: self
                .engaged
                .iter()
                .zip(&self.touching)
                .map(|(e, t)| {
                    if e[l] == 0 {
                        f64::NAN
                    } else {
                        t[l] as f64 / e[l] as f64
                    }
                })
                .collect(),
        }
    }
}
