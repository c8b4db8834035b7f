//! `heligear.Result`: one simulated case as read-only numpy arrays.

use crate::config::PyConfig;
use crate::convert::swept_value;
use crate::errors::{integration_error, py_str_repr, HeligearError};
use crate::pickle::{frozen, STATE_FORMAT};
use crate::run::{run_study, Finished};
use heligear_core::layout::SummarySchema;
use heligear_core::measures::ShaftMeasure;
use heligear_core::solve::MeshRecord;
use heligear_core::{Case, Simulation, STANDARD_GRAVITY};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A numpy float64 vector held by a Python object.
pub(crate) type Array1 = Py<PyArray1<f64>>;

/// Names of the non-acceleration series of a result before its support
/// forces, in storage order.
const MESH_SERIES: [&str; 8] = [
    "time",
    "mesh_force",
    "mesh_deflection",
    "transmission_error",
    "pinion_angular_acceleration",
    "gear_angular_acceleration",
    "contact_force",
    "dynamic_transmission_error",
];

/// Names of the non-acceleration series of a result whose supports are
/// `supports` (as the map names them), in storage order: [`MESH_SERIES`],
/// then each support's force (`pinion_y_bearing_force`, ...).
pub(crate) fn series_names(supports: &[String]) -> Vec<String> {
    MESH_SERIES
        .iter()
        .map(|s| s.to_string())
        .chain(supports.iter().map(|s| format!("{s}_bearing_force")))
        .collect()
}

/// Whether a series was added after the first states were pickled (the
/// contact force, the DTE, the support forces): a state without it gets
/// NaN in its place.
pub(crate) fn later_series(name: &str) -> bool {
    matches!(name, "contact_force" | "dynamic_transmission_error")
        || name.ends_with("_bearing_force")
}

/// The divisor of an acceleration unit: None for m/s^2, g for `"g"`.
fn acceleration_unit(unit: &str) -> PyResult<Option<f64>> {
    match unit {
        "m/s2" | "m/s^2" => Ok(None),
        "g" => Ok(Some(STANDARD_GRAVITY)),
        other => Err(PyValueError::new_err(format!(
            "unit: expected \"m/s2\" or \"g\", got {}",
            py_str_repr(other)
        ))),
    }
}

/// The outcome of one simulated case: the recorded steady state as
/// read-only numpy float64 arrays, its summary and its parameters.
///
/// Arrays are shared, not copied, on every access; take `numpy.array(x)` for
/// a writable copy. Results pickle with all their arrays.
#[pyclass(module = "heligear", name = "Result", frozen)]
pub(crate) struct PyResult_ {
    pub(crate) case: String,
    pub(crate) values: Vec<(String, String)>,
    pub(crate) header: Vec<String>,
    pub(crate) row: String,
    pub(crate) metrics: Vec<f64>,
    pub(crate) mesh_frequency_hz: f64,
    pub(crate) steps_per_mesh_period: usize,
    pub(crate) recorded_mesh_periods: usize,
    pub(crate) period_mesh_periods: usize,
    pub(crate) shaft_teeth: Option<[usize; 2]>,
    pub(crate) separation_fraction: f64,
    pub(crate) backside_fraction: f64,
    pub(crate) pair_contact_fractions: Py<PyArray1<f64>>,
    /// The channels' names, in the order of `acceleration`, the spectra
    /// and the amplitudes: the simulation's map's.
    pub(crate) channels: Vec<String>,
    /// The supports' names (the map's), in the order of `series`' forces.
    pub(crate) supports: Vec<String>,
    /// The series named by [`series_names`] of `supports`.
    pub(crate) series: Vec<Py<PyArray1<f64>>>,
    pub(crate) acceleration: Vec<Py<PyArray1<f64>>>,
    pub(crate) poincare: Py<PyArray2<f64>>,
    /// The state at each sample, shape (samples, state entries of the map).
    pub(crate) state: Py<PyArray2<f64>>,
    pub(crate) final_state: Py<PyArray1<f64>>,
    pub(crate) spectrum_frequency: Py<PyArray1<f64>>,
    pub(crate) spectrum_amplitude: Vec<Py<PyArray1<f64>>>,
    pub(crate) amplitudes: Vec<[f64; 6]>,
    pub(crate) shaft_amplitudes: Option<Vec<[f64; 8]>>,
    pub(crate) parameters: Py<PyAny>,
}

impl PyResult_ {
    pub(crate) fn build(
        py: Python<'_>,
        case: &Case,
        name: String,
        header: &[String],
        row: String,
        metrics: Vec<f64>,
        f: Finished,
    ) -> PyResult<Self> {
        let Finished {
            sim,
            spectra,
            amplitudes,
            shaft_amplitudes,
            report,
        } = f;
        let arr = |v: Vec<f64>| -> PyResult<Py<PyArray1<f64>>> {
            Ok(frozen(PyArray1::from_vec(py, v))?.unbind())
        };
        let map = sim.map.clone();
        let n = sim.time.len();
        let first = sim
            .meshes
            .first()
            .ok_or_else(|| HeligearError::new_err("a simulation without a mesh"))?;
        let dte = first.dynamic_transmission_error(0..n);
        let bearings: Vec<Vec<f64>> = (0..map.supports.len())
            .map(|i| sim.bearing_force(i, 0..n))
            .collect();
        // The pinion and the gear of the (first) mesh.
        let body = |name: &str| {
            map.bodies
                .iter()
                .position(|b| b.name == name)
                .ok_or_else(|| HeligearError::new_err(format!("no body {name}")))
        };
        let [pinion, gear] = [
            body(&map.meshes[0].bodies[0])?,
            body(&map.meshes[0].bodies[1])?,
        ];
        let Simulation {
            mesh_frequency_hz,
            steps_per_mesh_period,
            recorded_mesh_periods,
            period_mesh_periods,
            shaft_teeth,
            time,
            acceleration,
            meshes,
            mut angular_acceleration,
            state: sim_state,
            poincare: sim_poincare,
            final_state,
            ..
        } = sim;
        let MeshRecord {
            force,
            contact_force,
            deflection,
            transmission_error,
            contact,
            ..
        } = meshes
            .into_iter()
            .next()
            .ok_or_else(|| HeligearError::new_err("a simulation without a mesh"))?;
        // The entries of the state: the map's coordinates and their rates.
        let width = map.state_len();
        let n_poincare = sim_poincare.len();
        let flat: Vec<f64> = sim_poincare.iter().flatten().copied().collect();
        let poincare = frozen(PyArray1::from_vec(py, flat).reshape([n_poincare, width])?)?.unbind();
        // Row-major (samples, entries), as the Poincaré section.
        let mut flat = Vec::with_capacity(n * width);
        for k in 0..n {
            flat.extend(sim_state.iter().map(|s| s[k]));
        }
        let state = frozen(PyArray1::from_vec(py, flat).reshape([n, width])?)?.unbind();
        let mut spectrum_frequency = None;
        let mut spectrum_amplitude = Vec::with_capacity(spectra.len());
        for s in spectra {
            if spectrum_frequency.is_none() {
                spectrum_frequency = Some(arr(s.frequency_hz)?);
            }
            spectrum_amplitude.push(arr(s.amplitude)?);
        }
        let parameters = pythonize::pythonize(py, &report)
            .map_err(|e| HeligearError::new_err(e.to_string()))?
            .unbind();
        let gear_angular = std::mem::take(&mut angular_acceleration[gear]);
        let pinion_angular = std::mem::take(&mut angular_acceleration[pinion]);
        let mut series = vec![
            arr(time)?,
            arr(force)?,
            arr(deflection)?,
            arr(transmission_error)?,
            arr(pinion_angular)?,
            arr(gear_angular)?,
            arr(contact_force)?,
            arr(dte)?,
        ];
        for b in bearings {
            series.push(arr(b)?);
        }
        Ok(PyResult_ {
            case: name,
            values: case
                .values
                .iter()
                .map(|v| (v.path.clone(), v.text.clone()))
                .collect(),
            header: header.to_vec(),
            row,
            metrics,
            mesh_frequency_hz,
            steps_per_mesh_period,
            recorded_mesh_periods,
            period_mesh_periods,
            shaft_teeth,
            separation_fraction: contact.separation_fraction,
            backside_fraction: contact.backside_fraction,
            pair_contact_fractions: arr(contact.pair_contact_fractions)?,
            channels: map.channels.iter().map(|c| c.name.clone()).collect(),
            supports: map.supports.iter().map(|s| s.name.clone()).collect(),
            series,
            acceleration: acceleration.into_iter().map(arr).collect::<PyResult<_>>()?,
            poincare,
            state,
            final_state: arr(final_state)?,
            spectrum_frequency: spectrum_frequency
                .ok_or_else(|| HeligearError::new_err("no spectrum"))?,
            spectrum_amplitude,
            amplitudes,
            shaft_amplitudes,
            parameters,
        })
    }

    /// The position of the channel named `channel`, or ValueError naming
    /// this result's channels.
    fn channel_index(&self, channel: &str) -> PyResult<usize> {
        self.channels
            .iter()
            .position(|c| c == channel)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown channel {}: expected one of {}",
                    py_str_repr(channel),
                    self.channels.join(", ")
                ))
            })
    }

    pub(crate) fn series_at(&self, py: Python<'_>, i: usize) -> Py<PyArray1<f64>> {
        self.series[i].clone_ref(py)
    }

    pub(crate) fn summary_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // A continuation run's branch is the third field of its row.
        let branch = (self.header.get(2).map(String::as_str) == Some("branch"))
            .then(|| self.row.split(',').nth(2))
            .flatten();
        summary_dict(
            py,
            &self.header,
            &self.case,
            "ok",
            branch,
            &self.values,
            Some(&self.metrics),
        )
    }
}

/// A summary row as a dict: `case`, `status` (and `branch`), the swept
/// values as Python values, the metrics as floats (NaN for a failed case).
pub(crate) fn summary_dict<'py>(
    py: Python<'py>,
    header: &[String],
    case: &str,
    status: &str,
    branch: Option<&str>,
    values: &[(String, String)],
    metrics: Option<&[f64]>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(&header[0], case)?;
    d.set_item(&header[1], status)?;
    if let Some(b) = branch {
        d.set_item("branch", b)?;
    }
    for (path, v) in values {
        d.set_item(path, swept_value(py, v)?)?;
    }
    let names = &header[2 + usize::from(branch.is_some()) + values.len()..];
    for (k, name) in names.iter().enumerate() {
        d.set_item(name, metrics.map_or(f64::NAN, |m| m[k]))?;
    }
    Ok(d)
}

#[pymethods]
impl PyResult_ {
    /// Case name, as in summary.csv (`case-000`).
    #[getter]
    fn case(&self) -> String {
        self.case.clone()
    }

    /// The swept values of this case (empty for `simulate`): numbers as
    /// int or float, as the config gives them; other values as str.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (p, v) in &self.values {
            d.set_item(p, swept_value(py, v)?)?;
        }
        Ok(d)
    }

    /// Sample times of the record, s (from the start of integration).
    #[getter]
    fn time(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 0)
    }

    /// Accelerations by channel (`pinion_y`, `gear_y`, `pinion_z`, `gear_z`,
    /// `torsional`: `heligear.CHANNELS`; `torsional` alone in the
    /// dimensionless form, whose supports are rigid), m/s^2; `torsional` is
    /// the dynamic transmission-error acceleration `(x - e)''` along the
    /// line of action.
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (c, a) in self.channels.iter().zip(&self.acceleration) {
            d.set_item(c, a.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Dynamic normal mesh force `F_n`, N.
    #[getter]
    fn mesh_force(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 1)
    }

    /// Contact force, N: the mesh force while the teeth are in contact,
    /// exactly zero while they are apart (where, in the paper's model, the
    /// mesh damping still acts and `mesh_force` can pull).
    #[getter]
    fn contact_force(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 6)
    }

    /// Dynamic transmission error, m: the transmission error less its mean
    /// over the record (the static transmission error under load).
    #[getter]
    fn dynamic_transmission_error(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 7)
    }

    /// Dynamic bearing (support) forces `k q + c q'` by support, N:
    /// `pinion_y`, `gear_y`, `pinion_z`, `gear_z` (none in the
    /// dimensionless form, whose supports are rigid).
    #[getter]
    fn bearing_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, name) in self.supports.iter().enumerate() {
            d.set_item(name, self.series_at(py, MESH_SERIES.len() + k))?;
        }
        Ok(d)
    }

    /// Normal mesh deflection `delta_n`, m.
    #[getter]
    fn mesh_deflection(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 2)
    }

    /// Dynamic transmission error `x - e` along the transverse line of action, m.
    #[getter]
    fn transmission_error(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 3)
    }

    /// Pinion angular acceleration, rad/s^2.
    #[getter]
    fn pinion_angular_acceleration(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 4)
    }

    /// Gear angular acceleration, rad/s^2.
    #[getter]
    fn gear_angular_acceleration(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 5)
    }

    /// State `[y_p, y_g, z_p, z_g, x, and their velocities]` (m, m/s) at the
    /// start of each recorded period of the excitation (`period_mesh_periods`
    /// mesh periods: one for the paper's model, a hunting-tooth cycle with
    /// per-tooth errors): a Poincaré section, shape (periods, 10).
    #[getter]
    fn poincare(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.poincare.clone_ref(py)
    }

    /// The state at each sample (the step's start), shape (samples, 10),
    /// its columns named by `heligear.STATE_COLUMNS`: `y_p, y_g, z_p, z_g,
    /// x` in m and their velocities in m/s, as the state columns of
    /// `timeseries.csv` (in the dimensionless form `x` is in `b'`, its rate
    /// in `b'` per `tau`, and the support coordinates are zero).
    #[getter]
    fn state(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.state.clone_ref(py)
    }

    /// State at the end of the run (m, m/s), shape (10,).
    #[getter]
    fn final_state(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.final_state.clone_ref(py)
    }

    /// Share of recorded samples with the teeth apart.
    #[getter]
    fn separation_fraction(&self) -> f64 {
        self.separation_fraction
    }

    /// Share of recorded samples in back-side contact.
    #[getter]
    fn backside_fraction(&self) -> f64 {
        self.backside_fraction
    }

    /// Mesh frequency, Hz.
    #[getter]
    fn mesh_frequency_hz(&self) -> f64 {
        self.mesh_frequency_hz
    }

    /// RK4 steps per mesh period (samples per period of the record).
    #[getter]
    fn steps_per_mesh_period(&self) -> usize {
        self.steps_per_mesh_period
    }

    /// Recorded mesh periods. With per-tooth errors the core rounds the
    /// transient and the record up to whole hunting-tooth cycles
    /// (`period_mesh_periods`).
    #[getter]
    fn recorded_mesh_periods(&self) -> usize {
        self.recorded_mesh_periods
    }

    /// Mesh periods after which the excitation repeats: 1 for the paper's
    /// model, the hunting-tooth cycle `lcm(z_p, z_g)` with per-tooth errors.
    /// The Poincaré section is taken once per such period.
    #[getter]
    fn period_mesh_periods(&self) -> usize {
        self.period_mesh_periods
    }

    /// With per-tooth pitch deviations, the tooth counts `(z_p, z_g)`: the
    /// summary then has the shaft-order columns (`C_pinion1_g` ..
    /// `C_mesh1_plus_gear1_g`, `min_pair_contact_fraction`). None otherwise.
    #[getter]
    fn shaft_teeth(&self) -> Option<(usize, usize)> {
        self.shaft_teeth.map(|[p, g]| (p, g))
    }

    /// With per-tooth pitch deviations, per tooth pair of the hunting-tooth
    /// cycle (`lcm(z_p, z_g)` pairs) the share of its time in the zone of
    /// action that it carries load, in [0, 1]; empty otherwise. Its minimum
    /// is the summary's `min_pair_contact_fraction`.
    #[getter]
    fn pair_contact_fractions(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.pair_contact_fractions.clone_ref(py)
    }

    /// The CLI's summary.csv row as a dict: `case`, `status`, the swept
    /// values (str), then the metrics (float): per channel `C_rms_g`,
    /// `C_peak_g`, `C_mesh1_g`..`C_mesh3_g` in g, `separation_fraction`,
    /// `backside_fraction`; with per-tooth pitch deviations also per channel
    /// the shaft orders and sidebands `C_pinion1_g`, `C_pinion2_g`,
    /// `C_gear1_g`, `C_gear2_g`, `C_mesh1_minus_pinion1_g`,
    /// `C_mesh1_plus_pinion1_g`, `C_mesh1_minus_gear1_g`,
    /// `C_mesh1_plus_gear1_g` (g), then `min_pair_contact_fraction`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.summary_dict(py)
    }

    /// The CLI's summary.csv line for this case, byte for byte (without the newline).
    #[getter]
    fn summary_row(&self) -> String {
        self.row.trim_end_matches('\n').to_string()
    }

    /// Single-sided amplitude spectrum of a channel from 0 Hz to Nyquist:
    /// `(frequency_hz, amplitude)`, the amplitude in m/s^2 (`unit="m/s2"`,
    /// the default) or in g (`unit="g"`, as the summary's `_g` columns).
    /// Mesh order k lies exactly on bin `k * recorded_mesh_periods`.
    #[pyo3(signature = (channel, unit = "m/s2"))]
    fn spectrum(&self, py: Python<'_>, channel: &str, unit: &str) -> PyResult<(Array1, Array1)> {
        let i = self.channel_index(channel)?;
        let amplitude = match acceleration_unit(unit)? {
            None => self.spectrum_amplitude[i].clone_ref(py),
            Some(g) => {
                let a = self.spectrum_amplitude[i].bind(py).to_vec()?;
                frozen(PyArray1::from_vec(py, a.iter().map(|v| v / g).collect()))?.unbind()
            }
        };
        Ok((self.spectrum_frequency.clone_ref(py), amplitude))
    }

    /// Amplitude measures of a channel over the record, in m/s^2
    /// (`unit="m/s2"`, the default) or g (`unit="g"`): `mean`, `rms`
    /// (of the fluctuating part), `peak` (`max |a - mean|`) and `mesh1`..`mesh3`
    /// (spectral amplitudes at mesh orders 1-3); with per-tooth pitch
    /// deviations also the shaft orders and sidebands `pinion1`, `pinion2`,
    /// `gear1`, `gear2`, `mesh1_minus_pinion1`, `mesh1_plus_pinion1`,
    /// `mesh1_minus_gear1`, `mesh1_plus_gear1`.
    #[pyo3(signature = (channel, unit = "m/s2"))]
    fn amplitudes<'py>(
        &self,
        py: Python<'py>,
        channel: &str,
        unit: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let i = self.channel_index(channel)?;
        let per = acceleration_unit(unit)?.unwrap_or(1.0);
        let a = self.amplitudes[i].map(|v| v / per);
        let d = PyDict::new(py);
        for (name, v) in ["mean", "rms", "peak", "mesh1", "mesh2", "mesh3"]
            .iter()
            .zip(a)
        {
            d.set_item(name, v)?;
        }
        if let Some(shaft) = &self.shaft_amplitudes {
            for (m, v) in ShaftMeasure::ALL.iter().zip(shaft[i]) {
                d.set_item(m.name(), v / per)?;
            }
        }
        Ok(d)
    }

    /// The parameter report of the case, as `heligear params --json` prints
    /// it: `resolved` (SI), `derived`, `nondimensional`, `modes`, `solver`,
    /// `step_note`. A fresh copy on each access.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("copy")?
            .call_method1("deepcopy", (self.parameters.bind(py),))
    }

    fn __repr__(&self) -> String {
        // The torsional RMS: torsional_rms_g, or delta_pp_rms in the
        // dimensionless form; the metrics are the header's last columns.
        let first = self.header.len().saturating_sub(self.metrics.len());
        let torsional = self.header[first..]
            .iter()
            .position(|n| n == "torsional_rms_g" || n == "delta_pp_rms")
            .map(|i| (self.header[first + i].as_str(), self.metrics[i]));
        let (name, value) = torsional.unwrap_or(("torsional_rms_g", f64::NAN));
        format!(
            "Result(case={}, samples={}, {name}={value})",
            py_str_repr(&self.case),
            self.recorded_mesh_periods * self.steps_per_mesh_period,
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let restore = py
            .import("heligear._heligear")?
            .getattr("_result_from_state")?;
        let d = PyDict::new(py);
        d.set_item("format", STATE_FORMAT)?;
        d.set_item("case", &self.case)?;
        d.set_item("values", self.values.clone())?;
        d.set_item("header", self.header.clone())?;
        d.set_item("row", &self.row)?;
        d.set_item("metrics", self.metrics.clone())?;
        d.set_item("mesh_frequency_hz", self.mesh_frequency_hz)?;
        d.set_item("steps_per_mesh_period", self.steps_per_mesh_period)?;
        d.set_item("recorded_mesh_periods", self.recorded_mesh_periods)?;
        d.set_item("period_mesh_periods", self.period_mesh_periods)?;
        d.set_item("shaft_teeth", self.shaft_teeth)?;
        d.set_item("separation_fraction", self.separation_fraction)?;
        d.set_item("backside_fraction", self.backside_fraction)?;
        d.set_item(
            "pair_contact_fractions",
            self.pair_contact_fractions.clone_ref(py),
        )?;
        d.set_item("channels", self.channels.clone())?;
        d.set_item("supports", self.supports.clone())?;
        for (name, a) in series_names(&self.supports).iter().zip(&self.series) {
            d.set_item(name, a.clone_ref(py))?;
        }
        d.set_item(
            "acceleration",
            self.acceleration
                .iter()
                .map(|a| a.clone_ref(py))
                .collect::<Vec<_>>(),
        )?;
        d.set_item("poincare", self.poincare.clone_ref(py))?;
        d.set_item("state", self.state.clone_ref(py))?;
        d.set_item("final_state", self.final_state.clone_ref(py))?;
        d.set_item(
            "spectrum_frequency_hz",
            self.spectrum_frequency.clone_ref(py),
        )?;
        d.set_item(
            "spectrum_amplitude",
            self.spectrum_amplitude
                .iter()
                .map(|a| a.clone_ref(py))
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "amplitudes",
            self.amplitudes
                .iter()
                .map(|a| a.to_vec())
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "shaft_amplitudes",
            self.shaft_amplitudes
                .as_ref()
                .map(|s| s.iter().map(|a| a.to_vec()).collect::<Vec<_>>()),
        )?;
        d.set_item("parameters", self.parameters.clone_ref(py))?;
        Ok((restore, (d,)))
    }
}

/// Simulates the config's base case (its `[sweep]` and `[continuation]`
/// left out, as the CLI's `simulate` does), from static equilibrium through
/// the transient to the recorded steady state. The GIL is released while it
/// runs.
///
/// Raises ConfigError for an invalid config and IntegrationError when the
/// integration diverges, both with the CLI's message.
#[pyfunction]
pub(crate) fn simulate(py: Python<'_>, config: PyRef<'_, PyConfig>) -> PyResult<PyResult_> {
    let single = config.single_case();
    drop(config);
    let run = run_study(py, single, Some(1), true, None)?;
    let header = SummarySchema::of(&run.study).header();
    let case = &run.study.case(0);
    let Some((_, outcome)) = run.outcomes.into_iter().next() else {
        return Err(HeligearError::new_err("the config has no case"));
    };
    match outcome.result {
        Ok(Some(f)) => PyResult_::build(
            py,
            case,
            case.name.clone(),
            &header,
            outcome.row,
            outcome.metrics.unwrap_or_default(),
            *f,
        ),
        Ok(None) => Err(HeligearError::new_err("the simulation was not kept")),
        Err(e) => Err(integration_error(py, &e, &case.name)),
    }
}
