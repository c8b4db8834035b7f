//! A `heligear.Result` made again from its pickled state: every item read
//! and checked against the others before anything is built.

use crate::pickle::{check_format, frozen, state_array, state_arrays, state_item, state_item_or};
use crate::result::{later_series, series_names, PyResult_};
use heligear_core::layout::SummarySchema;
use heligear_core::system::CoordinateMap;
use heligear_core::Form;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Unpickles a Result. The items of per-tooth errors (`shaft_teeth`,
/// `pair_contact_fractions`, `shaft_amplitudes`, `period_mesh_periods`) may
/// be missing: states of earlier versions have none (and no per-tooth errors).
#[pyfunction]
pub(crate) fn _result_from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<PyResult_> {
    let d = state;
    check_format(d)?;
    // States of versions before the coordinate map hold no names: they hold
    // every channel and support of the pair, in either form.
    let pair = CoordinateMap::of_pair(Form::Physical);
    let channels: Vec<String> = state_item_or(
        d,
        "channels",
        pair.channels.iter().map(|c| c.name.clone()).collect(),
    )?;
    let supports: Vec<String> = state_item_or(
        d,
        "supports",
        pair.supports.iter().map(|s| s.name.clone()).collect(),
    )?;
    // States of versions before the contact force have none: NaN stands in.
    let series = series_names(&supports)
        .iter()
        .map(|k| match d.get_item(k)? {
            None if later_series(k) => {
                let n = state_array(d, "time")?.bind(py).len();
                Ok(numpy::PyArray1::from_vec(py, vec![f64::NAN; n]).unbind())
            }
            _ => state_array(d, k),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let n = series[0].bind(py).shape()[0];
    let acceleration = state_arrays(d, "acceleration", channels.len())?;
    let spectrum_amplitude = state_arrays(d, "spectrum_amplitude", channels.len())?;
    let header: Vec<String> = state_item(d, "header")?;
    let values: Vec<(String, String)> = state_item(d, "values")?;
    let metrics: Vec<f64> = state_item(d, "metrics")?;
    let amplitudes: Vec<[f64; 6]> = state_item(d, "amplitudes")?;
    let shaft_teeth: Option<[usize; 2]> = state_item_or(d, "shaft_teeth", None)?;
    let shaft_amplitudes: Option<Vec<[f64; 8]>> = state_item_or(d, "shaft_amplitudes", None)?;
    let pair_contact_fractions = match d.get_item("pair_contact_fractions")? {
        Some(_) => state_array(d, "pair_contact_fractions")?,
        None => frozen(PyArray1::<f64>::zeros(py, 0, false))?.unbind(),
    };
    let poincare: Bound<'_, PyArray2<f64>> = state_item(d, "poincare")?;
    let final_state = state_array(d, "final_state")?;
    // The entries of the state (10 for the pair).
    let width = final_state.bind(py).len();
    // States of versions before the state series have none: NaN stands in.
    let state: Bound<'_, PyArray2<f64>> = match d.get_item("state")? {
        Some(_) => state_item(d, "state")?,
        None => PyArray1::from_vec(py, vec![f64::NAN; n * width]).reshape([n, width])?,
    };
    let recorded_mesh_periods: usize = state_item(d, "recorded_mesh_periods")?;
    let steps_per_mesh_period: usize = state_item(d, "steps_per_mesh_period")?;
    let spectrum_frequency = state_array(d, "spectrum_frequency_hz")?;
    // States before per-tooth errors: one Poincaré point per period.
    let n_poincare = poincare.shape()[0];
    let period_mesh_periods: usize = state_item_or(
        d,
        "period_mesh_periods",
        recorded_mesh_periods.checked_div(n_poincare).unwrap_or(1),
    )?;
    let shaft = shaft_teeth.is_some();
    // The summary header of the run (either form, with the branch of a
    // continuation run) gives the metrics' names.
    let schema = SummarySchema::from_header(&header);
    let names = schema
        .as_ref()
        .map(|sc| sc.metric_names())
        .unwrap_or_default();
    let first = 2 + usize::from(schema.as_ref().is_some_and(|sc| sc.branches));
    let lengths_ok = series
        .iter()
        .chain(&acceleration)
        .all(|a| a.bind(py).shape()[0] == n)
        && schema.as_ref().is_some_and(|sc| sc.shaft_orders == shaft)
        && header.len() == first + values.len() + metrics.len()
        && metrics.len() == names.len()
        && header[first + values.len()..] == names[..]
        && amplitudes.len() == channels.len()
        && shaft_amplitudes.is_some() == shaft
        && shaft_amplitudes
            .as_ref()
            .is_none_or(|s| s.len() == channels.len())
        && (shaft || pair_contact_fractions.bind(py).len() == 0)
        && state.shape() == [n, width]
        && poincare.shape()[1] == width
        && period_mesh_periods >= 1
        // The record is every step of the recorded periods (a count that
        // wraps, such as 2^63 periods, is not), the state has positions
        // and rates, the section one point per period of the excitation,
        // and every spectrum the frequencies' length.
        && recorded_mesh_periods.checked_mul(steps_per_mesh_period) == Some(n)
        && width >= 2
        && width % 2 == 0
        && n_poincare == recorded_mesh_periods / period_mesh_periods
        && spectrum_amplitude
            .iter()
            .all(|a| a.bind(py).len() == spectrum_frequency.bind(py).len())
        && spectrum_frequency.bind(py).len() <= n / 2 + 1;
    if !lengths_ok {
        return Err(PyValueError::new_err(
            "not a heligear state: inconsistent lengths",
        ));
    }
    Ok(PyResult_ {
        case: state_item(d, "case")?,
        values,
        header,
        row: state_item(d, "row")?,
        metrics,
        mesh_frequency_hz: state_item(d, "mesh_frequency_hz")?,
        steps_per_mesh_period,
        recorded_mesh_periods,
        period_mesh_periods,
        shaft_teeth,
        separation_fraction: state_item(d, "separation_fraction")?,
        backside_fraction: state_item(d, "backside_fraction")?,
        pair_contact_fractions,
        channels,
        supports,
        series,
        acceleration,
        poincare: frozen(poincare)?.unbind(),
        state: frozen(state)?.unbind(),
        final_state,
        spectrum_frequency,
        spectrum_amplitude,
        amplitudes,
        shaft_amplitudes,
        parameters: state_item::<Bound<'_, PyDict>>(d, "parameters")?
            .into_any()
            .unbind(),
    })
}
