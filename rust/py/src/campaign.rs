//! `run_campaign`: many seeds of one model on Rust threads, in lock-step
//! groups of 8 seeds a thread (`vlfs_core::campaign`), the GIL released while
//! they run; Ctrl-C cancels them, `progress` hears of each finished seed.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vlfs_core::campaign::{Harmonics, Schedule, run_seeds};
use vlfs_core::{Error, Model};

use crate::arrays::{array, optional, view};
use crate::errors::{core_error, described_error, input_error};
use crate::model::{ModelArrays, ModelObjects};
use crate::solve::scheme_from;

/// Steps every seed of `omega` (n_seeds, n_c) with complex amplitudes
/// `amplitude_real` + i `amplitude_imag` (n_seeds, n_c, n) and returns the
/// statistics of the outputs, (n_cases, n_seeds, n_outputs): case 0 the outputs,
/// case 1 (with `offset_output`, (m, n_outputs) from sample `offset_start`) the
/// outputs plus the offset (see `vlfs.montecarlo`, which documents it).
#[pyfunction]
#[pyo3(signature = (mass, stiffness, dt, omega, amplitude_real, amplitude_imag, n_steps, *,
    damping=None, kernel=None, output_displacement=None, output_velocity=None,
    scheme="newmark", beta=0.25, gamma=0.5, rho_inf=0.8, ramp=0.0, discard=0,
    extra_start=0, extra_force=None, offset_start=0, offset_output=None, threads=1, record=Vec::new(), progress=None, memory_block=0, state_space_a=None, state_space_b=None,
    state_space_c=None, peaks=0))]
#[allow(clippy::too_many_arguments)]
pub fn run_campaign<'py>(
    py: Python<'py>,
    mass: &Bound<'py, PyAny>,
    stiffness: &Bound<'py, PyAny>,
    dt: f64,
    omega: &Bound<'py, PyAny>,
    amplitude_real: &Bound<'py, PyAny>,
    amplitude_imag: &Bound<'py, PyAny>,
    n_steps: usize,
    damping: Option<&Bound<'py, PyAny>>,
    kernel: Option<&Bound<'py, PyAny>>,
    output_displacement: Option<&Bound<'py, PyAny>>,
    output_velocity: Option<&Bound<'py, PyAny>>,
    scheme: &str,
    beta: f64,
    gamma: f64,
    rho_inf: f64,
    ramp: f64,
    discard: usize,
    extra_start: usize,
    extra_force: Option<&Bound<'py, PyAny>>,
    offset_start: usize,
    offset_output: Option<&Bound<'py, PyAny>>,
    threads: usize,
    record: Vec<bool>,
    progress: Option<&Bound<'py, PyAny>>,
    memory_block: usize,
    state_space_a: Option<&Bound<'py, PyAny>>,
    state_space_b: Option<&Bound<'py, PyAny>>,
    state_space_c: Option<&Bound<'py, PyAny>>,
    peaks: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let scheme = scheme_from(py, scheme, beta, gamma, rho_inf)?;
    let arrays = ModelArrays::new(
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
    let omega = array(py, "omega", omega)?;
    let real = array(py, "amplitude_real", amplitude_real)?;
    let imag = array(py, "amplitude_imag", amplitude_imag)?;
    let extra_force = optional(py, "extra_force", extra_force)?;
    let offset_output = optional(py, "offset_output", offset_output)?;
    let inputs = arrays.inputs(dt, scheme, memory_block);
    let model = Model::new(&inputs).map_err(|e| core_error(py, e, None))?;
    let n = model.n;
    let (o_shape, r_shape) = (omega.shape(), real.shape());
    if o_shape.len() != 2 || r_shape != [o_shape[0], o_shape[1], n] || imag.shape() != r_shape {
        return Err(input_error(
            py,
            format!(
                "`omega` must be (n_seeds, n_components) and `amplitude_real`, `amplitude_imag` \
                 (n_seeds, n_components, {n}); got {o_shape:?}, {r_shape:?}, {:?}",
                imag.shape()
            ),
        ));
    }
    let (n_seeds, n_c) = (o_shape[0], o_shape[1]);
    let (omega, real, imag) = (view(&omega).data, view(&real).data, view(&imag).data);
    let seeds: Vec<Harmonics> = (0..n_seeds)
        .map(|s| Harmonics {
            omega: &omega[s * n_c..(s + 1) * n_c],
            real: &real[s * n_c * n..(s + 1) * n_c * n],
            imag: &imag[s * n_c * n..(s + 1) * n_c * n],
        })
        .collect();
    let schedule = Schedule {
        n_steps,
        ramp,
        discard,
        extra: extra_force.as_ref().map(|f| (extra_start, view(f))),
        offset: offset_output.as_ref().map(|o| (offset_start, view(o))),
        peaks,
    };

    let (cancel, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    let mut interrupted = None;
    let outcomes = std::thread::scope(|scope| {
        let worker =
            scope.spawn(|| run_seeds(&model, &schedule, &seeds, &record, threads, &cancel, &done));
        let mut reported = 0;
        while !worker.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if interrupted.is_none()
                && let Err(err) = py.check_signals()
            {
                cancel.store(true, Ordering::Relaxed);
                interrupted = Some(err);
            }
            let now = done.load(Ordering::Relaxed);
            if let (Some(callback), true) = (progress, now > reported) {
                if let Err(err) = callback.call1((now - reported,)) {
                    cancel.store(true, Ordering::Relaxed);
                    interrupted.get_or_insert(err);
                }
                reported = now;
            }
        }
        let remaining = done.load(Ordering::Relaxed) - reported;
        if let (Some(callback), true) = (progress, remaining > 0 && interrupted.is_none()) {
            let _ = callback.call1((remaining,));
        }
        worker.join()
    });
    if let Some(err) = interrupted {
        return Err(err);
    }
    let outcomes = outcomes.map_err(|_| input_error(py, "a campaign thread panicked".into()))?;

    let (n_out, n_cases) = (model.n_outputs, 1 + usize::from(schedule.offset.is_some()));
    // Case by case, seed after seed: max, min, mean, std, the kept peaks (NaN
    // where an output had fewer cycles) and the cycle counts.
    let mut columns = vec![vec![Vec::new(); 4]; n_cases];
    let mut kept = vec![Vec::new(); n_cases];
    let mut cycles = vec![Vec::new(); n_cases];
    let histories = PyDict::new(py);
    for (s, outcome) in outcomes.into_iter().enumerate() {
        let run = match outcome {
            Ok(run) => run,
            Err(Error::Cancelled) => {
                return Err(input_error(py, format!("seed {s} was cancelled")));
            }
            Err(err) => {
                let message = format!("seed {s}: {err}");
                return Err(described_error(py, err, message, None));
            }
        };
        for (case, stats) in run.statistics.into_iter().enumerate() {
            for output in &stats.peaks {
                kept[case].extend(output.iter().copied());
                kept[case].extend(std::iter::repeat_n(f64::NAN, peaks - output.len()));
            }
            cycles[case].extend(stats.cycles.iter().map(|&c| c as i64));
            for (column, values) in columns[case]
                .iter_mut()
                .zip([stats.max, stats.min, stats.mean, stats.std])
            {
                column.extend(values);
            }
        }
        if !run.history.is_empty() {
            histories.set_item(
                s,
                PyArray1::from_vec(py, run.history).reshape([n_steps, n_out])?,
            )?;
        }
    }
    let out = PyDict::new(py);
    for (k, name) in ["max", "min", "mean", "std"].into_iter().enumerate() {
        let column: Vec<f64> = columns.iter().flat_map(|case| case[k].clone()).collect();
        out.set_item(
            name,
            PyArray1::from_vec(py, column).reshape([n_cases, n_seeds, n_out])?,
        )?;
    }
    if peaks > 0 {
        out.set_item(
            "peaks",
            PyArray1::from_vec(py, kept.concat()).reshape([n_cases, n_seeds, n_out, peaks])?,
        )?;
        out.set_item(
            "cycles",
            PyArray1::from_vec(py, cycles.concat()).reshape([n_cases, n_seeds, n_out])?,
        )?;
    }
    out.set_item("histories", histories)?;
    Ok(out)
}
