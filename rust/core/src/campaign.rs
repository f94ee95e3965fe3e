//! Seed campaigns: many wave realisations of one model, stepped in threads, each
//! reduced on the fly to the statistics of its outputs.
//!
//! A seed's wave force is a sum of harmonic components evaluated inside the
//! stepper, `F(t) = r(t) sum_j Re{c_j exp(i w_j t)}` (`c_j` complex per DOF,
//! `r` a cosine start-up ramp), plus an optional deterministic force window
//! shared by all seeds. Nothing per step is stored unless asked.
//!
//! The model is linear, so the response to the waves plus a deterministic load
//! (an impact) is the waves' response plus the load's: given that load's output
//! history once ([`Schedule::offset`]), each seed also gets the statistics of
//! its outputs with the offset added, at the cost of the statistics alone.
//!
//! Each seed runs on one thread from start to end with no arithmetic shared
//! with other seeds, so its result is bitwise the same whatever the number of
//! threads or seeds in the call. (Inside a seed the memory is already cheap:
//! blocked near lags, FFT far lags, identical modules together; see
//! [`crate::memory`].)

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::array::ArrayView;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::stepper::Stepper;
use crate::waves::WaveForce;

/// One seed's harmonic components: `omega` (rad/s, `n_c`), and the real and
/// imaginary parts of `c` (N per DOF, row-major `n_c x n`).
#[derive(Debug, Clone, Copy)]
pub struct Harmonics<'a> {
    pub omega: &'a [f64],
    pub real: &'a [f64],
    pub imag: &'a [f64],
}

/// What every seed of a campaign shares besides the model.
#[derive(Debug, Clone, Copy)]
pub struct Schedule<'a> {
    /// Number of samples, t = 0 included.
    pub n_steps: usize,
    /// Cosine ramp length (s); 0 for none.
    pub ramp: f64,
    /// Samples left out of the statistics from the start (the start-up).
    pub discard: usize,
    /// A force added to every seed from sample `start` on, row-major `(m, n)`.
    pub extra: Option<(usize, ArrayView<'a>)>,
    /// Outputs added from sample `start` on, row-major `(m, n_outputs)`, for a
    /// second set of statistics (the response to a deterministic load).
    pub offset: Option<(usize, ArrayView<'a>)>,
    /// How many of the largest cycle peaks of each output to keep (0: none).
    pub peaks: usize,
}

/// What one seed gives: the statistics of its outputs, then (with an offset)
/// those of its outputs plus the offset; and, when recorded, its output history
/// (row-major `(n_steps, n_outputs)`, without the offset).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    pub statistics: Vec<Statistics>,
    pub history: Vec<f64>,
}

/// A seed's run, or why it stopped.
pub type SeedOutcome = Result<SeedRun>;

/// Statistics of each output over a seed's record (after `discard`).
#[derive(Debug, Clone, PartialEq)]
pub struct Statistics {
    pub max: Vec<f64>,
    pub min: Vec<f64>,
    pub mean: Vec<f64>,
    /// Population standard deviation.
    pub std: Vec<f64>,
    /// Per output, the largest peaks (at most [`Schedule::peaks`], descending):
    /// a peak is the maximum between two successive zero up-crossings, the
    /// level about which a linear model's response oscillates.
    pub peaks: Vec<Vec<f64>>,
    /// Per output, the number of complete zero up-crossing cycles.
    pub cycles: Vec<usize>,
}

/// Welford's running mean and variance, with extremes and cycle peaks.
struct Running {
    count: f64,
    mean: Vec<f64>,
    m2: Vec<f64>,
    max: Vec<f64>,
    min: Vec<f64>,
    keep: usize,
    /// Each output's previous sample and the maximum of its current cycle
    /// (NaN before the first up-crossing).
    previous: Vec<f64>,
    cycle_max: Vec<f64>,
    peaks: Vec<Vec<f64>>,
    cycles: Vec<usize>,
}

impl Running {
    fn new(n: usize, keep: usize) -> Self {
        let tracked = if keep > 0 { n } else { 0 };
        Self {
            count: 0.0,
            mean: vec![0.0; n],
            m2: vec![0.0; n],
            max: vec![f64::NEG_INFINITY; n],
            min: vec![f64::INFINITY; n],
            keep,
            previous: vec![f64::NAN; tracked],
            cycle_max: vec![f64::NAN; tracked],
            peaks: vec![Vec::new(); tracked],
            cycles: vec![0; tracked],
        }
    }

    /// Follows output `k`'s zero up-crossing cycles; a finished cycle's maximum
    /// joins the kept peaks when it is among the `keep` largest.
    fn track_peak(&mut self, k: usize, value: f64) {
        if self.previous[k] < 0.0 && value >= 0.0 {
            let peak = self.cycle_max[k];
            if !peak.is_nan() {
                self.cycles[k] += 1;
                let peaks = &mut self.peaks[k];
                if peaks.len() < self.keep || peak > peaks[peaks.len() - 1] {
                    let at = peaks.partition_point(|&p| p >= peak);
                    peaks.insert(at, peak);
                    peaks.truncate(self.keep);
                }
            }
            self.cycle_max[k] = value;
        } else if !self.cycle_max[k].is_nan() {
            self.cycle_max[k] = self.cycle_max[k].max(value);
        }
        self.previous[k] = value;
    }

    fn add(&mut self, y: &[f64]) {
        self.count += 1.0;
        for (k, &value) in y.iter().enumerate() {
            let delta = value - self.mean[k];
            self.mean[k] += delta / self.count;
            self.m2[k] += delta * (value - self.mean[k]);
            self.max[k] = self.max[k].max(value);
            self.min[k] = self.min[k].min(value);
        }
        if self.keep > 0 {
            for (k, &value) in y.iter().enumerate() {
                self.track_peak(k, value);
            }
        }
    }

    fn finish(self) -> Statistics {
        let count = self.count.max(1.0);
        Statistics {
            std: self.m2.iter().map(|m| (m / count).sqrt()).collect(),
            max: self.max,
            min: self.min,
            mean: self.mean,
            peaks: self.peaks,
            cycles: if self.keep > 0 {
                self.cycles
            } else {
                Vec::new()
            },
        }
    }
}

/// Checks a schedule and a seed's harmonics against the model, naming the bad argument.
pub fn check(model: &Model<'_>, schedule: &Schedule<'_>, harmonics: &Harmonics<'_>) -> Result<()> {
    let n = model.n;
    if schedule.n_steps < 2 {
        return Err(Error::Parameter {
            argument: "n_steps",
            expected: ">= 2",
            value: schedule.n_steps as f64,
        });
    }
    if !(schedule.ramp.is_finite() && schedule.ramp >= 0.0) {
        return Err(Error::Parameter {
            argument: "ramp",
            expected: "finite and >= 0 (s)",
            value: schedule.ramp,
        });
    }
    if schedule.discard >= schedule.n_steps {
        return Err(Error::Parameter {
            argument: "discard",
            expected: "fewer samples than n_steps",
            value: schedule.discard as f64,
        });
    }
    if let Some((_, force)) = schedule.extra {
        force.check("extra_force", &[None, Some(n)], &format!("(m, {n})"))?;
    }
    if let Some((_, offset)) = schedule.offset {
        let n_out = model.n_outputs;
        offset.check(
            "offset_output",
            &[None, Some(n_out)],
            &format!("(m, {n_out})"),
        )?;
    }
    if schedule.peaks > schedule.n_steps / 2 {
        return Err(Error::Parameter {
            argument: "peaks",
            expected: "at most n_steps / 2 (a cycle takes two steps or more)",
            value: schedule.peaks as f64,
        });
    }
    if schedule
        .n_steps
        .checked_mul(model.n_outputs.max(1))
        .is_none()
    {
        return Err(Error::Parameter {
            argument: "n_steps",
            expected: "a record whose outputs can be counted",
            value: schedule.n_steps as f64,
        });
    }
    let n_c = harmonics.omega.len();
    let omega_shape = [n_c];
    ArrayView::new(harmonics.omega, &omega_shape).check(
        "omega",
        &[Some(n_c)],
        "(n_components,)",
    )?;
    let shape = [n_c, n];
    for (name, part) in [
        ("amplitude_real", harmonics.real),
        ("amplitude_imag", harmonics.imag),
    ] {
        let expected = format!("({n_c}, {n}), one row per component");
        if part.len() != n_c * n {
            return Err(Error::Shape {
                argument: name,
                expected,
                found: vec![part.len()],
            });
        }
        ArrayView::new(part, &shape).check(name, &[Some(n_c), Some(n)], &expected)?;
    }
    Ok(())
}

/// Row `step - start` of a window `(start, rows)` (row-major `(m, width)`), if
/// `step` falls in it.
fn window_row<'v>(window: Option<(usize, ArrayView<'v>)>, step: usize) -> Option<&'v [f64]> {
    let (start, rows) = window?;
    let r = step.checked_sub(start).filter(|&r| r < rows.shape[0])?;
    let width = rows.shape[1];
    Some(&rows.data[r * width..(r + 1) * width])
}

/// Runs one seed (with `record`, keeping its output history). `cancel` is
/// polled every 1024 steps.
pub fn run_seed(
    model: &Model<'_>,
    schedule: &Schedule<'_>,
    harmonics: &Harmonics<'_>,
    record: bool,
    cancel: &AtomicBool,
) -> SeedOutcome {
    check(model, schedule, harmonics)?;
    let (n, dt, n_out) = (model.n, model.dt, model.n_outputs);
    let mut force = vec![0.0; n];
    let mut waves = WaveForce::new(harmonics, n, dt);
    let mut force_at = |step: usize, force: &mut [f64]| {
        let t = step as f64 * dt;
        force.copy_from_slice(waves.at(step));
        if schedule.ramp > 0.0 && t < schedule.ramp {
            let r = 0.5 * (1.0 - (std::f64::consts::PI * t / schedule.ramp).cos());
            force.iter_mut().for_each(|f| *f *= r);
        }
        if let Some(row) = window_row(schedule.extra, step) {
            force.iter_mut().zip(row).for_each(|(f, e)| *f += e);
        }
    };
    force_at(0, &mut force);
    let zeros = vec![0.0; n];
    let mut stepper = Stepper::new(&model.system(), model.scheme, &zeros, &zeros, &force)?;
    let mut stats = Running::new(n_out, schedule.peaks);
    let mut offset_stats = schedule.offset.map(|_| Running::new(n_out, schedule.peaks));
    let mut history = Vec::new();
    if record {
        let samples = schedule.n_steps * n_out;
        history
            .try_reserve_exact(samples)
            .map_err(|_| Error::Parameter {
                argument: "record",
                expected: "an output history that fits in memory (samples)",
                value: samples as f64,
            })?;
    }
    let (mut y, mut shifted) = (vec![0.0; n_out], vec![0.0; n_out]);
    for step in 0..schedule.n_steps {
        if step > 0 {
            force_at(step, &mut force);
            stepper.step(&force)?;
        }
        if step >= schedule.discard || record {
            model.output(stepper.displacement(), stepper.velocity(), &mut y);
        }
        if step >= schedule.discard {
            stats.add(&y);
            if let Some(running) = &mut offset_stats {
                match window_row(schedule.offset, step) {
                    Some(added) => {
                        shifted
                            .iter_mut()
                            .zip(&y)
                            .zip(added)
                            .for_each(|((s, y), a)| *s = y + a);
                        running.add(&shifted);
                    }
                    None => running.add(&y),
                }
            }
        }
        if record {
            history.extend_from_slice(&y);
        }
        if step % 1024 == 0 && cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
    }
    let statistics = std::iter::once(stats)
        .chain(offset_stats)
        .map(Running::finish)
        .collect();
    Ok(SeedRun {
        statistics,
        history,
    })
}

/// Runs every seed on `threads` threads (at least one); `done` counts finished
/// seeds as they end, and setting `cancel` stops the campaign early (the seeds
/// not finished then come back as [`Error::Cancelled`]).
pub fn run_seeds(
    model: &Model<'_>,
    schedule: &Schedule<'_>,
    seeds: &[Harmonics<'_>],
    record: &[bool],
    threads: usize,
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Vec<SeedOutcome> {
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<SeedOutcome>>> = seeds.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(seeds.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= seeds.len() {
                        break;
                    }
                    let keep = record.get(k).copied().unwrap_or(false);
                    let outcome = if cancel.load(Ordering::Relaxed) {
                        Err(Error::Cancelled)
                    } else {
                        run_seed(model, schedule, &seeds[k], keep, cancel)
                    };
                    if let Ok(mut slot) = results[k].lock() {
                        *slot = Some(outcome);
                    }
                    done.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|slot| {
            slot.into_inner()
                .ok()
                .flatten()
                .unwrap_or(Err(Error::Cancelled))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_peaks_are_the_maxima_between_zero_up_crossings() {
        // Cycles start at the up-crossings at samples 2, 6 and 10; the part
        // before the first one and the unfinished last cycle give no peak.
        let signal = [
            5.0, -1.0, 0.5, 3.0, 1.0, -2.0, 1.0, 2.0, 4.0, -1.0, 0.0, 9.0,
        ];
        let mut running = Running::new(1, 2);
        for value in signal {
            running.add(&[value]);
        }
        let stats = running.finish();
        assert_eq!(stats.cycles, vec![2]);
        assert_eq!(stats.peaks, vec![vec![4.0, 3.0]]);
        let mut one = Running::new(1, 1);
        for value in signal {
            one.add(&[value]);
        }
        assert_eq!(one.finish().peaks, vec![vec![4.0]]);
    }
}
