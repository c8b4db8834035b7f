//! The full record of a run: every recorded sample of every output.

use super::contact::Contact;
use super::kernel::{Lane, LaneState, StageMesh};
use super::lanes::Recorder;
use super::{Simulation, SolverSettings};
use crate::model::GearPairModel;
use crate::vocab::X;

/// The full recorders, of every width.
pub(crate) struct Full;

impl super::lanes::RecorderFamily for Full {
    type Output = Simulation;
    type At<const L: usize> = FullRecorder<L>;
}

/// Keeps everything [`Simulation`] holds.
pub(crate) struct FullRecorder<const L: usize> {
    sims: [Simulation; L],
}

impl<const L: usize> Recorder<L> for FullRecorder<L> {
    type Output = Simulation;
    const READS_STATE: bool = true;

    fn new(models: &[GearPairModel; L], solver: &SolverSettings) -> Self {
        let spp = solver.steps_per_mesh_period;
        let n = spp * solver.recorded_mesh_periods;
        let cycle = models[0].table().period_mesh_periods();
        FullRecorder {
            sims: std::array::from_fn(|l| Simulation {
                mesh_frequency_hz: models[l].pair().mesh_frequency_hz(),
                steps_per_mesh_period: spp,
                recorded_mesh_periods: solver.recorded_mesh_periods,
                period_mesh_periods: cycle,
                shaft_teeth: models[l].pair().shaft_teeth(),
                time: Vec::with_capacity(n),
                acceleration: std::array::from_fn(|_| Vec::with_capacity(n)),
                mesh_force: Vec::with_capacity(n),
                mesh_deflection: Vec::with_capacity(n),
                transmission_error: Vec::with_capacity(n),
                pinion_angular_acceleration: Vec::with_capacity(n),
                gear_angular_acceleration: Vec::with_capacity(n),
                separation_fraction: 0.0,
                backside_fraction: 0.0,
                pair_contact_fractions: Vec::new(),
                poincare: Vec::with_capacity(solver.recorded_mesh_periods / cycle.max(1)),
                final_state: [0.0; 10],
            }),
        }
    }

    fn cycle_start(&mut self, y: &LaneState<L>) {
        for (l, sim) in self.sims.iter_mut().enumerate() {
            sim.poincare.push(std::array::from_fn(|i| y[i][l]));
        }
    }

    #[inline(always)]
    fn sample(
        &mut self,
        models: &[GearPairModel; L],
        step: u64,
        y: &LaneState<L>,
        acceleration: &[Lane<L>; 5],
        mesh: &StageMesh<L>,
        error: &Lane<L>,
    ) {
        for l in 0..L {
            let sim = &mut self.sims[l];
            let model = &models[l];
            sim.time.push(step as f64 * model.step());
            for (c, a) in acceleration.iter().enumerate() {
                sim.acceleration[c].push(a[l]);
            }
            let (force, deflection) = (mesh.force[l], mesh.deflection[l]);
            sim.mesh_force.push(force);
            sim.mesh_deflection.push(deflection);
            sim.transmission_error.push(y[X][l] - error[l]);
            let (ap, ag) = model.angular_accelerations(force);
            sim.pinion_angular_acceleration.push(ap);
            sim.gear_angular_acceleration.push(ag);
        }
    }

    fn finish(
        &mut self,
        l: usize,
        _models: &[GearPairModel; L],
        final_state: [f64; 10],
        contact: Contact,
    ) -> Simulation {
        let mut sim = std::mem::replace(&mut self.sims[l], Simulation::empty());
        sim.separation_fraction = contact.separation_fraction;
        sim.backside_fraction = contact.backside_fraction;
        sim.pair_contact_fractions = contact.pair_contact_fractions;
        sim.final_state = final_state;
        sim
    }
}
