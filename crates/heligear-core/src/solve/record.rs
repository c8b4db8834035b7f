//! The full record of a run: every recorded sample of every output.

use super::contact::Contact;
use super::kernel::{Lane, LaneState};
use super::lanes::Recorder;
use super::{Simulation, SolverSettings};
use crate::error::SimulationError;
use crate::model::law::{MeshPoint, MeshStates, Topology};
use crate::model::Model;

/// The full recorders, of every width.
pub(crate) struct Full;

impl super::lanes::RecorderFamily for Full {
    type Output = Simulation;
    type At<const L: usize, const N: usize> = FullRecorder<L>;
}

/// Keeps everything [`Simulation`] holds.
pub(crate) struct FullRecorder<const L: usize> {
    sims: [Simulation; L],
    /// The lanes that are cases (the rest pad the batch).
    used: usize,
}

impl<const L: usize, const N: usize> Recorder<L, N> for FullRecorder<L> {
    type Output = Simulation;
    const READS_STATE: bool = true;

    fn new(
        models: &[Model; L],
        solver: &SolverSettings,
        used: usize,
    ) -> Result<Self, SimulationError> {
        let spp = solver.steps_per_mesh_period;
        let cycle = models[0].period_mesh_periods();
        let Some(n) = spp.checked_mul(solver.recorded_mesh_periods) else {
            return Err(SimulationError::OutOfMemory {
                samples: usize::MAX,
                bytes: used as f64 * Simulation::record_bytes(solver, cycle),
            });
        };
        let sections = solver.recorded_mesh_periods / cycle.max(1);
        // Only the lanes that are cases keep a record; the padding lanes of
        // a batch keep none. Every buffer is reserved fallibly, so that a
        // record the machine cannot hold is an error, not an abort.
        let failed = || SimulationError::OutOfMemory {
            samples: n,
            bytes: used as f64 * Simulation::record_bytes(solver, cycle),
        };
        let series = |l: usize| -> Result<Vec<f64>, SimulationError> {
            let mut v = Vec::new();
            if l < used {
                v.try_reserve_exact(n).map_err(|_| failed())?;
            }
            Ok(v)
        };
        let mut sims: [Simulation; L] = std::array::from_fn(|_| Simulation::empty());
        for (l, sim) in sims.iter_mut().enumerate() {
            let mut poincare = Vec::new();
            if l < used {
                poincare.try_reserve_exact(sections).map_err(|_| failed())?;
            }
            let system = models[l].system();
            *sim = Simulation {
                form: system.form,
                mesh_frequency_hz: system.mesh_frequency_hz(0),
                steps_per_mesh_period: spp,
                recorded_mesh_periods: solver.recorded_mesh_periods,
                period_mesh_periods: cycle,
                shaft_teeth: system.shaft_teeth(0),
                time: series(l)?,
                acceleration: [series(l)?, series(l)?, series(l)?, series(l)?, series(l)?],
                mesh_force: series(l)?,
                contact_force: series(l)?,
                mesh_deflection: series(l)?,
                transmission_error: series(l)?,
                pinion_angular_acceleration: series(l)?,
                gear_angular_acceleration: series(l)?,
                state: [
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                    series(l)?,
                ],
                separation_fraction: 0.0,
                backside_fraction: 0.0,
                pair_contact_fractions: Vec::new(),
                poincare,
                final_state: [0.0; 10],
                supports: super::SupportLaw::of(models[l].coefficients()),
                static_normal_force: models[l].static_normal_force(0),
                flank_contact_transmission_error: models[l].flank_contact_transmission_error(0),
            };
        }
        Ok(FullRecorder { sims, used })
    }

    fn cycle_start(&mut self, y: &LaneState<L, N>) {
        for (l, sim) in self.sims.iter_mut().enumerate().take(self.used) {
            sim.poincare.push(std::array::from_fn(|i| {
                if i < 5 {
                    y[0][i][l]
                } else {
                    y[1][i - 5][l]
                }
            }));
        }
    }

    #[inline(always)]
    fn sample<T: Topology, const S: usize>(
        &mut self,
        topology: &T,
        models: &[Model; L],
        step: u64,
        y: &LaneState<L, N>,
        acceleration: &[Lane<L>; N],
        meshes: &MeshStates<L, N>,
        points: &[MeshPoint<L, S>],
        error_acceleration: &[Lane<L>],
    ) {
        let x = topology.meshes()[0].x;
        let nt = topology.translations();
        for l in 0..self.used {
            let sim = &mut self.sims[l];
            let model = &models[l];
            sim.time.push(step as f64 * model.step());
            for (c, a) in acceleration.iter().take(nt).enumerate() {
                sim.acceleration[c].push(a[l]);
            }
            sim.acceleration[nt].push(acceleration[x][l] - error_acceleration[0][l]);
            let (force, deflection) = (meshes.force[0][l], meshes.deflection[0][l]);
            sim.mesh_force.push(force);
            sim.contact_force.push(meshes.contact_force[0][l]);
            sim.mesh_deflection.push(deflection);
            sim.transmission_error.push(y[0][x][l] - points[0].error[l]);
            let n = topology.coordinates();
            let state = |i: usize| if i < n { y[0][i][l] } else { y[1][i - n][l] };
            sim.pinion_angular_acceleration
                .push(model.angular_acceleration(0, |_| force, state));
            sim.gear_angular_acceleration
                .push(model.angular_acceleration(1, |_| force, state));
            for (i, s) in sim.state.iter_mut().enumerate() {
                s.push(if i < 5 { y[0][i][l] } else { y[1][i - 5][l] });
            }
        }
    }

    fn finish(
        &mut self,
        l: usize,
        _models: &[Model; L],
        final_state: Vec<f64>,
        contact: Vec<Contact>,
    ) -> Simulation {
        let contact = contact.into_iter().next().expect("a mesh");
        let final_state: [f64; 10] = final_state.try_into().expect("the pair's state");
        let mut sim = std::mem::replace(&mut self.sims[l], Simulation::empty());
        sim.separation_fraction = contact.separation_fraction;
        sim.backside_fraction = contact.backside_fraction;
        sim.pair_contact_fractions = contact.pair_contact_fractions;
        sim.final_state = final_state;
        sim
    }
}
