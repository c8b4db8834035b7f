//! The full record of a run: every recorded sample of every output the
//! system's map names.

use super::contact::Contact;
use super::kernel::{Lane, LaneState};
use super::lanes::Recorder;
use super::{MeshRecord, Simulation, SolverSettings, SupportLaw};
use crate::error::SimulationError;
use crate::model::law::{MeshPoint, MeshStates, Topology};
use crate::model::wide::Wide;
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

/// A simulation with no record.
fn empty(model: &Model) -> Simulation {
    Simulation {
        map: model.map_arc(),
        mesh_frequency_hz: 0.0,
        steps_per_mesh_period: 0,
        recorded_mesh_periods: 0,
        period_mesh_periods: 1,
        shaft_teeth: None,
        time: Vec::new(),
        acceleration: Vec::new(),
        meshes: Vec::new(),
        angular_acceleration: Vec::new(),
        state: Vec::new(),
        poincare: Vec::new(),
        final_state: Vec::new(),
        supports: Vec::new(),
    }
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
        let map = models[0].map();
        let bytes = used as f64 * Simulation::record_bytes(map, solver, cycle);
        let Some(n) = spp.checked_mul(solver.recorded_mesh_periods) else {
            return Err(SimulationError::OutOfMemory {
                samples: usize::MAX,
                bytes,
            });
        };
        let sections = solver.recorded_mesh_periods / cycle.max(1);
        // Only the lanes that are cases keep a record; the padding lanes of
        // a batch keep none. Every buffer is reserved fallibly, so that a
        // record the machine cannot hold is an error, not an abort.
        let failed = || SimulationError::OutOfMemory { samples: n, bytes };
        let series = |l: usize| -> Result<Vec<f64>, SimulationError> {
            let mut v = Vec::new();
            if l < used {
                v.try_reserve_exact(n).map_err(|_| failed())?;
            }
            Ok(v)
        };
        let many = |l: usize, k: usize| -> Result<Vec<Vec<f64>>, SimulationError> {
            (0..k).map(|_| series(l)).collect()
        };
        let mut sims: [Simulation; L] = std::array::from_fn(|l| empty(&models[l]));
        for (l, sim) in sims.iter_mut().enumerate() {
            let mut poincare = Vec::new();
            if l < used {
                poincare.try_reserve_exact(sections).map_err(|_| failed())?;
            }
            let model = &models[l];
            let system = model.system();
            let meshes = (0..system.meshes.len())
                .map(|m| {
                    Ok(MeshRecord {
                        force: series(l)?,
                        contact_force: series(l)?,
                        deflection: series(l)?,
                        transmission_error: series(l)?,
                        contact: Contact::default(),
                        shaft_teeth: system.shaft_teeth(m),
                        static_normal_force: model.static_normal_force(m),
                        flank_contact_transmission_error: model.flank_contact_transmission_error(m),
                    })
                })
                .collect::<Result<Vec<_>, SimulationError>>()?;
            let map = model.map();
            *sim = Simulation {
                map: model.map_arc(),
                mesh_frequency_hz: system.mesh_frequency_hz(0),
                steps_per_mesh_period: spp,
                recorded_mesh_periods: solver.recorded_mesh_periods,
                period_mesh_periods: cycle,
                shaft_teeth: system.shaft_teeth(0),
                time: series(l)?,
                acceleration: many(l, map.channels.len())?,
                meshes,
                angular_acceleration: many(l, map.bodies.len())?,
                state: many(l, map.state_len())?,
                poincare,
                final_state: Vec::new(),
                supports: SupportLaw::of(model),
            };
        }
        Ok(FullRecorder { sims, used })
    }

    fn cycle_start(&mut self, y: &LaneState<L, N>) {
        for (l, sim) in self.sims.iter_mut().enumerate().take(self.used) {
            let n = sim.map.len();
            let q = (0..n).map(|i| y[0][i][l]);
            let v = (0..n).map(|i| y[1][i][l]);
            sim.poincare.push(q.chain(v).collect());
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
        let n = topology.coordinates();
        let ports = topology.meshes();
        for l in 0..self.used {
            let sim = &mut self.sims[l];
            let model = &models[l];
            sim.time.push(step as f64 * model.step());
            let map = &*sim.map;
            for (c, info) in map.channels.iter().enumerate() {
                sim.acceleration[c].push(match info.source {
                    crate::system::ChannelSource::Coordinate(i) => acceleration[i][l],
                    crate::system::ChannelSource::Torsional(m) => {
                        let x = ports[m].x;
                        (Wide::<1>::new([acceleration[x][l]])
                            - Wide::new([error_acceleration[m][l]]))
                        .0[0]
                    }
                });
            }
            for (m, (record, p)) in sim.meshes.iter_mut().zip(ports).enumerate() {
                record.force.push(meshes.force[m][l]);
                record.contact_force.push(meshes.contact_force[m][l]);
                record.deflection.push(meshes.deflection[m][l]);
                record
                    .transmission_error
                    .push(y[0][p.x][l] - points[m].error[l]);
            }
            let state = |i: usize| if i < n { y[0][i][l] } else { y[1][i - n][l] };
            for (b, series) in sim.angular_acceleration.iter_mut().enumerate() {
                series.push(model.angular_acceleration(b, |m| meshes.force[m][l], state));
            }
            for (i, s) in sim.state.iter_mut().enumerate() {
                s.push(state(i));
            }
        }
    }

    fn finish(
        &mut self,
        l: usize,
        models: &[Model; L],
        final_state: Vec<f64>,
        contact: Vec<Contact>,
    ) -> Simulation {
        let mut sim = std::mem::replace(&mut self.sims[l], empty(&models[l]));
        for (record, c) in sim.meshes.iter_mut().zip(contact) {
            record.contact = c;
        }
        sim.final_state = final_state;
        sim
    }
}
