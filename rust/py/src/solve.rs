//! `solve_cummins`: one run, stepped with the GIL released in chunks.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vlfs_core::{Inputs, Record, Scheme, Simulation};

use crate::arrays::{array, optional, view};
use crate::errors::{core_error, input_error};
use crate::model::{ModelArrays, ModelObjects};

/// The scheme named `scheme` with its parameters.
pub fn scheme_from(
    py: Python<'_>,
    scheme: &str,
    beta: f64,
    gamma: f64,
    rho_inf: f64,
) -> PyResult<Scheme> {
    match scheme {
        "newmark" => Scheme::newmark(beta, gamma),
        "generalized-alpha" => Scheme::generalized_alpha(rho_inf),
        other => {
            return Err(input_error(
                py,
                format!("`scheme` must be \"newmark\" or \"generalized-alpha\", got {other:?}"),
            ));
        }
    }
    .map_err(|e| core_error(py, e, None))
}

/// The recorded histories as a dict of numpy arrays (`None` where not kept).
pub fn record_dict<'py>(py: Python<'py>, record: Record, n: usize) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let steps = record.steps;
    let as_matrix = |data: Vec<f64>, cols: usize| -> PyResult<Option<Bound<'py, PyAny>>> {
        if data.is_empty() {
            return Ok(None);
        }
        Ok(Some(
            PyArray1::from_vec(py, data)
                .reshape([steps, cols])?
                .into_any(),
        ))
    };
    out.set_item("steps", steps)?;
    out.set_item("displacement", as_matrix(record.displacement, n)?)?;
    out.set_item("velocity", as_matrix(record.velocity, n)?)?;
    out.set_item("acceleration", as_matrix(record.acceleration, n)?)?;
    out.set_item("output", as_matrix(record.output, record.n_outputs)?)?;
    Ok(out)
}

/// Integrates `mass x'' + int K v + damping v + stiffness x = force` (see
/// `vlfs.solve_cummins`, which validates and documents the arguments).
#[pyfunction]
#[pyo3(signature = (mass, stiffness, force, dt, *, damping=None, kernel=None, x0=None, v0=None,
    output_displacement=None, output_velocity=None, scheme="newmark", beta=0.25, gamma=0.5,
    rho_inf=0.8, store_states=true, state_space_a=None, state_space_b=None, state_space_c=None,
    memory_block=0, force_midpoint=None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_cummins<'py>(
    py: Python<'py>,
    mass: &Bound<'py, PyAny>,
    stiffness: &Bound<'py, PyAny>,
    force: &Bound<'py, PyAny>,
    dt: f64,
    damping: Option<&Bound<'py, PyAny>>,
    kernel: Option<&Bound<'py, PyAny>>,
    x0: Option<&Bound<'py, PyAny>>,
    v0: Option<&Bound<'py, PyAny>>,
    output_displacement: Option<&Bound<'py, PyAny>>,
    output_velocity: Option<&Bound<'py, PyAny>>,
    scheme: &str,
    beta: f64,
    gamma: f64,
    rho_inf: f64,
    store_states: bool,
    state_space_a: Option<&Bound<'py, PyAny>>,
    state_space_b: Option<&Bound<'py, PyAny>>,
    state_space_c: Option<&Bound<'py, PyAny>>,
    memory_block: usize,
    force_midpoint: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // RK4 has no parameters; the model's (unused) scheme is plain Newmark.
    let rk4 = scheme == "rk4";
    if rk4 != force_midpoint.is_some() {
        return Err(input_error(
            py,
            "`force_midpoint` (the force at t_k + dt/2) is needed by scheme \"rk4\" and only by it"
                .into(),
        ));
    }
    let scheme = match rk4 {
        true => Scheme::newmark(0.25, 0.5).map_err(|e| core_error(py, e, None))?,
        false => scheme_from(py, scheme, beta, gamma, rho_inf)?,
    };
    let model = ModelArrays::new(
        py,
        ModelObjects {
            mass,
            stiffness,
            damping,
            kernel,
            output_displacement,
            output_velocity,
            state_space: [state_space_a, state_space_b, state_space_c],
        },
    )?;
    let force = array(py, "force", force)?;
    let x0 = optional(py, "x0", x0)?;
    let v0 = optional(py, "v0", v0)?;
    let force_midpoint = optional(py, "force_midpoint", force_midpoint)?;
    let inputs = Inputs {
        model: model.inputs(dt, scheme, memory_block),
        force: view(&force),
        rk4_midpoint_force: force_midpoint.as_ref().map(view),
        x0: x0.as_ref().map(view),
        v0: v0.as_ref().map(view),
        store_states,
    };
    let mut simulation = py
        .detach(|| Simulation::new(&inputs))
        .map_err(|e| core_error(py, e, None))?;
    let n = simulation.dofs();
    // About 0.1 s of work between interrupt checks.
    let lags = inputs.model.kernel.map_or(0, |k| k.shape[0]);
    let work_per_step = (n * n * (lags + 4)) as f64 + 2000.0; // plus a step's fixed cost
    let chunk = (2e8 / work_per_step).max(1.0) as usize;
    loop {
        match py.detach(|| simulation.advance(chunk)) {
            Ok(true) => break,
            Ok(false) => {}
            Err(err) => {
                let partial = record_dict(py, simulation.into_record(), n)?;
                return Err(core_error(py, err, Some(partial)));
            }
        }
        py.check_signals()?;
    }
    record_dict(py, simulation.into_record(), n)
}
