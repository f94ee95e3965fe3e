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
//! Seeds run in lock-step groups on the threads (the crate's `lockstep`
//! module): the seeds are dealt into groups of 8 (`GROUP`) in order, the
//! rest into one group of the narrowest width of 1, 2, 4 or 8 that holds
//! them (`group_widths`), and each group runs on one thread from start to
//! end, every shared coefficient read once a step for its seeds. A seed's
//! arithmetic is its own lane, in a fixed order, so its result is bitwise the
//! same whatever the number of threads, the seeds in the call, its group or
//! the group's width, and the same as a single run ([`crate::Simulation`])
//! under the same force.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::array::ArrayView;
use crate::error::{Error, Result, guarded};
use crate::lockstep::{GROUP, Group, Shared};
use crate::model::Model;
use crate::simd::{Aligned, Lanes, Width};
use crate::waves::SeedWaves;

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
    /// A force added to every seed (N, `(m, n)`).
    pub extra: Option<Window<'a>>,
    /// Outputs added to every seed's (`(m, n_outputs)`) for a second set of
    /// statistics (the response to a deterministic load).
    pub offset: Option<Window<'a>>,
    /// A deterministic load (N, `(m, n)`) whose response from rest at the
    /// window's first sample, stepped beside each group in a group of its own
    /// (zero force after the window), is added to every seed's outputs for a
    /// second set of statistics: `offset` computed on the way, for a response
    /// too long to hold. Bitwise the `offset` of that response. Not with `offset`.
    pub impact: Option<Window<'a>>,
    /// How many of the largest cycle peaks of each output to keep (0: none).
    pub peaks: usize,
    /// Keep each output's reversals (turning points) for rainflow counting, with
    /// this hysteresis (in the outputs' units; see [`Reversals`]); `None`: none.
    pub reversals: Option<f64>,
    /// The velocity (`n`, m/s and rad/s) every seed starts with, at rest when
    /// `None` (a striking ship's speed).
    pub start_velocity: Option<&'a [f64]>,
    /// Nonlinear springs that carry nothing in this schedule's runs (a ship's
    /// contact in the case without it); each must carry nothing at the start.
    pub left_out: &'a [usize],
    /// Contacts followed over each seed's whole record ([`ContactRun`]).
    pub contacts: &'a [Contact],
}

/// A nonlinear spring followed over a whole record, from t = 0 whatever the
/// discarded start-up, with the DOF of the body its force `g` pushes (a
/// ship's contact with the structure, and the ship's DOF along its course).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// The spring's index among the model's nonlinear springs.
    pub spring: usize,
    /// The DOF's index among the model's.
    pub dof: usize,
}

/// What a seed's record gives of a [`Contact`]: sums by the trapezoid rule
/// over the steps, `(g_k + g_{k+1}) / 2` times the step's increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRun {
    /// The largest of `-g` (N): the peak compressive force of a contact law.
    pub peak_force: f64,
    /// The least spring displacement `delta` (m).
    pub least_displacement: f64,
    /// `sum (g_k + g_{k+1}) / 2 (delta_{k+1} - delta_k)` (J): the work the
    /// spring absorbed.
    pub work: f64,
    /// `sum (g_k + g_{k+1}) / 2 (x_{k+1} - x_k)` (J), `x` the DOF's displacement.
    pub dof_work: f64,
    /// `sum (g_k + g_{k+1}) / 2 dt` (N s).
    pub impulse: f64,
    /// The first step at which `g` was not zero; `None` if never.
    pub first_step: Option<usize>,
    /// The last step at which `g` was not zero; `None` if never.
    pub last_step: Option<usize>,
    /// The DOF's velocity at the record's last step (m/s).
    pub final_velocity: f64,
}

/// Rows added to a run from sample `start` on: row-major `(m, width)`, row
/// `step - start` at `step`.
#[derive(Debug, Clone, Copy)]
pub struct Window<'a> {
    pub start: usize,
    pub rows: ArrayView<'a>,
}

impl<'a> Window<'a> {
    /// The row at `step`, if `step` falls in the window.
    fn row(&self, step: usize) -> Option<&'a [f64]> {
        let r = step
            .checked_sub(self.start)
            .filter(|&r| r < self.rows.shape[0])?;
        let width = self.rows.shape[1];
        Some(&self.rows.data[r * width..(r + 1) * width])
    }
}

impl Schedule<'_> {
    /// The sets of statistics each seed gives: its outputs', and with an
    /// `offset` or an `impact` its outputs' plus theirs.
    pub fn cases(&self) -> usize {
        1 + usize::from(self.offset.is_some() || self.impact.is_some())
    }

    /// Checks what does not depend on the model, naming the bad argument:
    /// the counts, the ramp, and that the windows are finite 2-D arrays.
    pub fn check(&self) -> Result<()> {
        if self.n_steps < 2 {
            return Err(Error::Parameter {
                argument: "n_steps",
                expected: ">= 2",
                value: self.n_steps as f64,
            });
        }
        if !(self.ramp.is_finite() && self.ramp >= 0.0) {
            return Err(Error::Parameter {
                argument: "ramp",
                expected: "finite and >= 0 (s)",
                value: self.ramp,
            });
        }
        if self.discard >= self.n_steps {
            return Err(Error::Parameter {
                argument: "discard",
                expected: "fewer samples than n_steps",
                value: self.discard as f64,
            });
        }
        if self.peaks > self.n_steps / 2 {
            return Err(Error::Parameter {
                argument: "peaks",
                expected: "at most n_steps / 2 (a cycle takes two steps or more)",
                value: self.peaks as f64,
            });
        }
        if let Some(threshold) = self.reversals
            && !(threshold.is_finite() && threshold >= 0.0)
        {
            return Err(Error::Parameter {
                argument: "reversals",
                expected: "a hysteresis threshold finite and >= 0 (the outputs' units)",
                value: threshold,
            });
        }
        if self.offset.is_some() && self.impact.is_some() {
            return Err(Error::Scheme {
                argument: "impact",
                reason: "a schedule takes the impacts' response as `offset` rows or as \
                         the `impact` force stepped on the way, not both",
            });
        }
        for (name, window) in [
            ("extra_force", self.extra),
            ("offset", self.offset),
            ("impact", self.impact),
        ] {
            if let Some(window) = window {
                window.rows.check(name, &[None, None], "(m, width)")?;
            }
        }
        Ok(())
    }
}

/// What one seed gives: the statistics of its outputs, then (with an offset)
/// those of its outputs plus the offset; and, when recorded, its output history
/// (row-major `(n_steps, n_outputs)`, without the offset).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    pub statistics: Vec<Statistics>,
    pub history: Vec<f64>,
    /// Per nonlinear spring, the step from which it carried nothing (it
    /// broke or was released); `None` while it carried load.
    pub stopped_at: Vec<Option<usize>>,
    /// Per [`Schedule::contacts`] entry, what the record gave of it.
    pub contacts: Vec<ContactRun>,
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
    /// Per output, its reversals (with [`Schedule::reversals`], else none).
    pub reversals: Vec<Vec<f64>>,
}

/// An output's reversals (turning points), followed sample by sample.
///
/// With a threshold of 0 they are the points the `rainflow` package's
/// `reversals` gives of the whole record (its arithmetic, test and order, the
/// same bits): the first sample; a sample where the sign of the last nonzero
/// difference changes (`d_last * d_next < 0`), a repeated value skipped; the
/// last sample. Rainflow counting of them is then that of the record, cycle for
/// cycle. With a threshold `h > 0` a turning point is kept only once the output
/// has moved back from it by more than `h` (a hysteresis filter, lossy): every
/// cycle of range at most `h` goes, and the count of a few larger ones (where
/// they met such small ones, or in the residue) can change.
#[derive(Debug, Clone)]
pub struct Reversals {
    threshold: f64,
    /// Samples seen; the last one; the last nonzero difference (0 before one).
    seen: usize,
    current: f64,
    last: f64,
    difference: f64,
    pub points: Vec<f64>,
}

impl Reversals {
    pub fn new(threshold: f64) -> Self {
        Self {
            threshold,
            seen: 0,
            current: 0.0,
            last: 0.0,
            difference: 0.0,
            points: Vec::new(),
        }
    }

    /// Follows the next sample.
    #[inline(always)]
    pub fn add(&mut self, value: f64) {
        self.seen += 1;
        self.last = value;
        match self.seen {
            1 => {
                self.points.push(value);
                self.current = value;
            }
            2 => {
                self.difference = value - self.current;
                self.current = value;
            }
            _ => {
                if value == self.current {
                    return;
                }
                let next = value - self.current;
                if self.difference * next < 0.0 {
                    if self.threshold > 0.0 && next.abs() <= self.threshold {
                        return; // within the hysteresis band of the turning point
                    }
                    self.points.push(self.current);
                }
                self.current = value;
                self.difference = next;
            }
        }
    }

    /// The reversals of the samples followed: the turning points and the last
    /// sample (none of a single sample).
    pub fn finish(&self) -> Vec<f64> {
        if self.seen < 2 {
            return Vec::new();
        }
        let mut points = self.points.clone();
        points.push(self.last);
        points
    }
}

/// Welford's running mean and variance, with extremes and cycle peaks, of
/// every seed of a group at once (a seed a lane, each lane's arithmetic that
/// of one seed alone: the division of the mean's update is lane-wise).
struct Running<const W: usize>
where
    Width<W>: Aligned,
{
    count: f64,
    mean: Vec<Lanes<W>>,
    m2: Vec<Lanes<W>>,
    max: Vec<Lanes<W>>,
    min: Vec<Lanes<W>>,
    keep: usize,
    /// Each output's previous sample and the maximum of its current cycle
    /// (NaN before the first up-crossing).
    previous: Vec<Lanes<W>>,
    cycle_max: Vec<Lanes<W>>,
    /// Per output and seed (`[k W + s]`), the kept peaks and the cycles.
    peaks: Vec<Vec<f64>>,
    cycles: Vec<usize>,
    /// Per output and seed (`[k W + s]`), its reversals (none without a threshold).
    reversals: Vec<Reversals>,
}

impl<const W: usize> Running<W>
where
    Width<W>: Aligned,
{
    fn new(n: usize, keep: usize, reversals: Option<f64>) -> Self {
        let tracked = if keep > 0 { n } else { 0 };
        let turning = match reversals {
            Some(threshold) => vec![Reversals::new(threshold); n * W],
            None => Vec::new(),
        };
        Self {
            count: 0.0,
            mean: vec![Lanes::ZERO; n],
            m2: vec![Lanes::ZERO; n],
            max: vec![Lanes::splat(f64::NEG_INFINITY); n],
            min: vec![Lanes::splat(f64::INFINITY); n],
            keep,
            previous: vec![Lanes::splat(f64::NAN); tracked],
            cycle_max: vec![Lanes::splat(f64::NAN); tracked],
            peaks: vec![Vec::new(); tracked * W],
            cycles: vec![0; tracked * W],
            reversals: turning,
        }
    }

    /// Follows output `k`'s zero up-crossing cycles for the seeds of `active`
    /// lanes; a finished cycle's maximum joins the kept peaks when it is among
    /// the `keep` largest.
    #[inline(always)]
    fn track_peaks(&mut self, k: usize, value: Lanes<W>, active: &[bool; W]) {
        let (previous, cycle_max) = (&mut self.previous[k].0, &mut self.cycle_max[k].0);
        for s in (0..W).filter(|&s| active[s]) {
            let value = value.0[s];
            if previous[s] < 0.0 && value >= 0.0 {
                let peak = cycle_max[s];
                if !peak.is_nan() {
                    self.cycles[k * W + s] += 1;
                    let peaks = &mut self.peaks[k * W + s];
                    if peaks.len() < self.keep || peak > peaks[peaks.len() - 1] {
                        let at = peaks.partition_point(|&p| p >= peak);
                        peaks.insert(at, peak);
                        peaks.truncate(self.keep);
                    }
                }
                cycle_max[s] = value;
            } else if !cycle_max[s].is_nan() {
                cycle_max[s] = cycle_max[s].max(value);
            }
            previous[s] = value;
        }
    }

    /// Adds a sample of every output, a seed a lane (the peaks of the
    /// `active` lanes only).
    #[inline(always)]
    fn add(&mut self, y: &[Lanes<W>], active: &[bool; W]) {
        self.count += 1.0;
        let weight = Lanes::splat(1.0 / self.count);
        for (k, &value) in y.iter().enumerate() {
            let delta = value - self.mean[k];
            self.mean[k] = self.mean[k] + delta * weight;
            self.m2[k] = self.m2[k] + delta * (value - self.mean[k]);
            self.max[k] = self.max[k].max(value);
            self.min[k] = self.min[k].min(value);
        }
        if self.keep > 0 {
            for (k, &value) in y.iter().enumerate() {
                self.track_peaks(k, value, active);
            }
        }
        if !self.reversals.is_empty() {
            for (k, value) in y.iter().enumerate() {
                for s in (0..W).filter(|&s| active[s]) {
                    self.reversals[k * W + s].add(value.0[s]);
                }
            }
        }
    }

    /// Seed `s`'s statistics.
    fn finish(&self, s: usize) -> Statistics {
        let count = self.count.max(1.0);
        let lane = |values: &[Lanes<W>]| values.iter().map(|v| v.0[s]).collect();
        let tracked = self.previous.len();
        Statistics {
            std: self.m2.iter().map(|m| (m.0[s] / count).sqrt()).collect(),
            max: lane(&self.max),
            min: lane(&self.min),
            mean: lane(&self.mean),
            peaks: (0..tracked)
                .map(|k| self.peaks[k * W + s].clone())
                .collect(),
            cycles: (0..tracked).map(|k| self.cycles[k * W + s]).collect(),
            reversals: (0..self.reversals.len() / W)
                .map(|k| self.reversals[k * W + s].finish())
                .collect(),
        }
    }
}

/// The [`ContactRun`]s of every seed of a group at once, a seed a lane.
struct Contacts<const W: usize>
where
    Width<W>: Aligned,
{
    contacts: Vec<Contact>,
    /// Per contact, the previous step's `g`, `delta` and DOF displacement.
    force: Vec<Lanes<W>>,
    delta: Vec<Lanes<W>>,
    x: Vec<Lanes<W>>,
    peak: Vec<Lanes<W>>,
    least: Vec<Lanes<W>>,
    work: Vec<Lanes<W>>,
    dof_work: Vec<Lanes<W>>,
    impulse: Vec<Lanes<W>>,
    velocity: Vec<Lanes<W>>,
    /// Per contact, each lane's first and last step with load.
    first: Vec<[Option<usize>; W]>,
    last: Vec<[Option<usize>; W]>,
}

impl<const W: usize> Contacts<W>
where
    Width<W>: Aligned,
{
    fn new(contacts: &[Contact]) -> Self {
        let lanes = |value: f64| vec![Lanes::splat(value); contacts.len()];
        Self {
            contacts: contacts.to_vec(),
            force: lanes(0.0),
            delta: lanes(0.0),
            x: lanes(0.0),
            peak: lanes(f64::NEG_INFINITY),
            least: lanes(f64::INFINITY),
            work: lanes(0.0),
            dof_work: lanes(0.0),
            impulse: lanes(0.0),
            velocity: lanes(0.0),
            first: vec![[None; W]; contacts.len()],
            last: vec![[None; W]; contacts.len()],
        }
    }

    /// Adds step `step` of `group` (the `active` lanes' load steps).
    #[inline(always)]
    fn add(&mut self, step: usize, group: &Group<W>, dt: f64, active: &[bool; W]) {
        let (forces, deltas) = (group.spring_force(), group.spring_displacement());
        let (x, v) = (group.displacement(), group.velocity());
        let half = Lanes::splat(0.5);
        for (c, contact) in self.contacts.iter().enumerate() {
            let (g, delta, x) = (
                forces[contact.spring],
                deltas[contact.spring],
                x[contact.dof],
            );
            if step > 0 {
                let mean = (g + self.force[c]) * half;
                self.work[c] = self.work[c] + mean * (delta - self.delta[c]);
                self.dof_work[c] = self.dof_work[c] + mean * (x - self.x[c]);
                self.impulse[c] = self.impulse[c] + mean * Lanes::splat(dt);
            }
            self.peak[c] = self.peak[c].max(Lanes::ZERO - g);
            self.least[c] = self.least[c].min(delta);
            (self.force[c], self.delta[c], self.x[c]) = (g, delta, x);
            self.velocity[c] = v[contact.dof];
            for s in (0..W).filter(|&s| active[s] && g.0[s] != 0.0) {
                self.first[c][s].get_or_insert(step);
                self.last[c][s] = Some(step);
            }
        }
    }

    /// Seed `s`'s runs.
    fn finish(&self, s: usize) -> Vec<ContactRun> {
        (0..self.contacts.len())
            .map(|c| ContactRun {
                peak_force: self.peak[c].0[s],
                least_displacement: self.least[c].0[s],
                work: self.work[c].0[s],
                dof_work: self.dof_work[c].0[s],
                impulse: self.impulse[c].0[s],
                first_step: self.first[c][s],
                last_step: self.last[c][s],
                final_velocity: self.velocity[c].0[s],
            })
            .collect()
    }
}

/// Checks a schedule and a seed's harmonics against the model, naming the bad argument.
pub fn check(model: &Model, schedule: &Schedule<'_>, harmonics: &Harmonics<'_>) -> Result<()> {
    let (n, n_out) = (model.n(), model.n_outputs());
    schedule.check()?;
    if let Some(extra) = schedule.extra {
        let rows = extra.rows;
        rows.check("extra_force", &[None, Some(n)], &format!("(m, {n})"))?;
    }
    if let Some(offset) = schedule.offset {
        let rows = offset.rows;
        rows.check("offset", &[None, Some(n_out)], &format!("(m, {n_out})"))?;
    }
    if let Some(impact) = schedule.impact {
        impact
            .rows
            .check("impact", &[None, Some(n)], &format!("(m, {n})"))?;
    }
    if let Some(velocity) = schedule.start_velocity {
        ArrayView::new(velocity, &[velocity.len()]).check(
            "start_velocity",
            &[Some(n)],
            &format!("({n},)"),
        )?;
    }
    let m = model.springs().len();
    if let Some(&e) = schedule.left_out.iter().find(|&&e| e >= m) {
        return Err(Error::Parameter {
            argument: "left_out",
            expected: "indices of the model's nonlinear springs",
            value: e as f64,
        });
    }
    for contact in schedule.contacts {
        if contact.spring >= m || contact.dof >= n {
            return Err(Error::Scheme {
                argument: "contacts",
                reason: "must be (spring, dof) pairs of the model's nonlinear springs and DOFs",
            });
        }
    }
    if schedule.n_steps.checked_mul(n_out.max(1)).is_none() {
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

/// The force at `step` (N, a seed a lane): the waves, the ramp, the extra force.
#[inline(always)]
fn force_at<const W: usize>(
    waves: &mut SeedWaves<W>,
    schedule: &Schedule<'_>,
    dt: f64,
    step: usize,
    force: &mut [Lanes<W>],
) where
    Width<W>: Aligned,
{
    let t = step as f64 * dt;
    force.copy_from_slice(waves.at(step));
    if schedule.ramp > 0.0 && t < schedule.ramp {
        let r = Lanes::splat(0.5 * (1.0 - (std::f64::consts::PI * t / schedule.ramp).cos()));
        force.iter_mut().for_each(|f| *f = *f * r);
    }
    if let Some(row) = schedule.extra.and_then(|w| w.row(step)) {
        force
            .iter_mut()
            .zip(row)
            .for_each(|(f, &e)| *f = *f + Lanes::splat(e));
    }
}

/// The response to [`Schedule::impact`]'s load alone, in a group of width 1
/// stepped beside a group of seeds.
struct Impact<'a> {
    window: Window<'a>,
    group: Group<1>,
    force: Vec<Lanes<1>>,
    output: Vec<Lanes<1>>,
    row: Vec<f64>,
}

impl<'a> Impact<'a> {
    fn new(shared: &Shared<'_>, window: Window<'a>) -> Self {
        let model = shared.model;
        let mut force = vec![Lanes::ZERO; model.n()];
        if let Some(row) = window.row(window.start) {
            force
                .iter_mut()
                .zip(row)
                .for_each(|(f, &r)| *f = Lanes::splat(r));
        }
        let (group, _) = Group::<1>::at_rest(shared, &force);
        let n_out = model.n_outputs();
        Self {
            window,
            group,
            force,
            output: vec![Lanes::ZERO; n_out],
            row: vec![0.0; n_out],
        }
    }

    /// The response's outputs at `step` (`None` before the window's first
    /// sample), stepping it there from the previous step; its divergence, at
    /// the campaign's step, as the error.
    #[inline(always)]
    fn at(&mut self, model: &Model, step: usize) -> Result<Option<&[f64]>> {
        let Some(local) = step.checked_sub(self.window.start) else {
            return Ok(None);
        };
        if local > 0 {
            match self.window.row(step) {
                Some(row) => self
                    .force
                    .iter_mut()
                    .zip(row)
                    .for_each(|(f, &r)| *f = Lanes::splat(r)),
                None => self.force.fill(Lanes::ZERO),
            }
            let [finite] = self.group.step(&self.force);
            if !finite {
                return Err(match self.group.failure(0, model.dt()) {
                    Error::Diverged { .. } => Error::Diverged {
                        step,
                        time: step as f64 * model.dt(),
                    },
                    Error::NotConverged {
                        spring, residual, ..
                    } => Error::NotConverged {
                        step,
                        time: step as f64 * model.dt(),
                        spring,
                        residual,
                    },
                    other => other,
                });
            }
        }
        self.group.output(model, &mut self.output);
        self.row
            .iter_mut()
            .zip(&self.output)
            .for_each(|(r, y)| *r = y.0[0]);
        Ok(Some(&self.row))
    }
}

/// The seeds of one group of width `W` (at most `W` seeds), `record`ed ones
/// keeping their output history; `done` counts each seed as it ends.
/// `cancel` is polled every 1024 steps.
fn run_group<const W: usize>(
    shared: &Shared<'_>,
    schedule: &Schedule<'_>,
    seeds: &[Harmonics<'_>],
    record: &[bool],
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Vec<SeedOutcome>
where
    Width<W>: Aligned,
{
    let model = shared.model;
    let (n, dt, n_out) = (model.n(), model.dt(), model.n_outputs());
    let mut outcomes: Vec<Option<SeedOutcome>> = vec![None; seeds.len()];
    let mut histories: Vec<Vec<f64>> = vec![Vec::new(); seeds.len()];
    for (s, seed) in seeds.iter().enumerate() {
        // `check` refuses a record whose sample count overflows; so does this.
        let samples = schedule.n_steps.saturating_mul(n_out);
        let reserved = match record.get(s) {
            Some(true) => histories[s]
                .try_reserve_exact(samples)
                .map_err(|_| Error::Parameter {
                    argument: "record",
                    expected: "an output history that fits in memory (samples)",
                    value: samples as f64,
                }),
            _ => Ok(()),
        };
        if let Err(err) = check(model, schedule, seed).and(reserved) {
            outcomes[s] = Some(Err(err));
            done.fetch_add(1, Ordering::Relaxed);
        }
    }
    // Lanes past the seeds and of refused seeds are inert: no waves (the shared
    // extra force only), no results.
    let mut active: [bool; W] = std::array::from_fn(|s| s < seeds.len() && outcomes[s].is_none());
    let none = Harmonics {
        omega: &[],
        real: &[],
        imag: &[],
    };
    let lanes: Vec<Harmonics> = (0..seeds.len())
        .map(|s| if active[s] { seeds[s] } else { none })
        .collect();
    let mut waves = SeedWaves::<W>::new(&lanes, n, dt);
    let mut end = |s: usize, outcome: SeedOutcome, active: &mut [bool; W]| {
        outcomes[s] = Some(outcome);
        active[s] = false;
        done.fetch_add(1, Ordering::Relaxed);
    };
    let mut force = vec![Lanes::ZERO; n];
    crate::simd::widest(
        #[inline(always)]
        |_| force_at(&mut waves, schedule, dt, 0, &mut force),
    );
    let (mut group, mut finite) = match schedule.start_velocity {
        Some(velocity) => {
            let v0: Vec<Lanes<W>> = velocity.iter().map(|&v| Lanes::splat(v)).collect();
            Group::<W>::new(shared, &vec![Lanes::ZERO; n], &v0, &force)
        }
        None => Group::<W>::at_rest(shared, &force),
    };
    group.leave_out(schedule.left_out);
    let mut stats = Running::new(n_out, schedule.peaks, schedule.reversals);
    let mut contacts = Contacts::<W>::new(schedule.contacts);
    let mut impact = schedule.impact.map(|window| Impact::new(shared, window));
    let mut offset_stats =
        (schedule.cases() > 1).then(|| Running::new(n_out, schedule.peaks, schedule.reversals));
    let recording = (0..seeds.len()).any(|s| active[s] && record.get(s) == Some(&true));
    let (mut y, mut shifted) = (vec![Lanes::ZERO; n_out], vec![Lanes::ZERO; n_out]);
    crate::simd::widest(
        #[inline(always)]
        |_| {
            for step in 0..schedule.n_steps {
                if step > 0 {
                    force_at(&mut waves, schedule, dt, step, &mut force);
                    finite = group.step(&force);
                }
                for s in 0..W {
                    if active[s] && !finite[s] {
                        end(s, Err(group.failure(s, dt)), &mut active);
                    }
                }
                if !active.contains(&true) {
                    break;
                }
                contacts.add(step, &group, dt, &active);
                if step >= schedule.discard || recording {
                    group.output(model, &mut y);
                }
                let streamed = match impact.as_mut().map(|i| i.at(model, step)) {
                    Some(Err(err)) => {
                        for s in 0..W {
                            if active[s] {
                                end(s, Err(err.clone()), &mut active);
                            }
                        }
                        break;
                    }
                    Some(Ok(row)) => row,
                    None => None,
                };
                if step >= schedule.discard {
                    stats.add(&y, &active);
                    if let Some(running) = &mut offset_stats {
                        let added = streamed.or_else(|| schedule.offset.and_then(|w| w.row(step)));
                        match added {
                            Some(added) => {
                                shifted
                                    .iter_mut()
                                    .zip(&y)
                                    .zip(added)
                                    .for_each(|((s, &y), &a)| *s = y + Lanes::splat(a));
                                running.add(&shifted, &active);
                            }
                            None => running.add(&y, &active),
                        }
                    }
                }
                if recording {
                    for (s, history) in histories.iter_mut().enumerate() {
                        if active[s] && record.get(s) == Some(&true) {
                            history.extend(y.iter().map(|y| y.0[s]));
                        }
                    }
                }
                if step % 1024 == 0 && cancel.load(Ordering::Relaxed) {
                    for s in 0..W {
                        if active[s] {
                            end(s, Err(Error::Cancelled), &mut active);
                        }
                    }
                }
            }
        },
    );
    for s in (0..W).filter(|&s| active[s]).collect::<Vec<_>>() {
        let statistics = std::iter::once(&stats)
            .chain(&offset_stats)
            .map(|running| running.finish(s))
            .collect();
        let history = std::mem::take(&mut histories[s]);
        end(
            s,
            Ok(SeedRun {
                statistics,
                history,
                stopped_at: group.stopped_at(s),
                contacts: contacts.finish(s),
            }),
            &mut active,
        );
    }
    outcomes
        .into_iter()
        .map(|o| o.unwrap_or(Err(Error::Cancelled)))
        .collect()
}

/// The shared iteration of a campaign's groups; refuses an explicit scheme.
fn shared(model: &Model) -> Result<Shared<'_>> {
    let scheme = model.scheme().implicit().ok_or(Error::Scheme {
        argument: "scheme",
        reason: "\"rk4\" (explicit, for cross-checks with WEC-Sim) is for single runs; \
                 seed campaigns use \"newmark\" or \"generalized-alpha\"",
    })?;
    Shared::new(model, scheme)
}

/// The widths of the groups `seeds` seeds are dealt into, in order: groups of
/// [`GROUP`], then the rest in the narrowest of 1, 2, 4 and 8 that holds it
/// (a lane costs little next to the coefficients every lane reads once a
/// step, so one group of 4 for 3 seeds is cheaper than one of 2 and one of 1).
fn group_widths(seeds: usize) -> Vec<usize> {
    let mut widths = vec![GROUP; seeds / GROUP];
    let rest = seeds % GROUP;
    if rest > 0 {
        widths.push(rest.next_power_of_two());
    }
    widths
}

/// [`run_group`] in a group of width `width` (1, 2, 4 or 8).
fn run_group_of(
    width: usize,
    shared: &Shared<'_>,
    schedule: &Schedule<'_>,
    seeds: &[Harmonics<'_>],
    record: &[bool],
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Vec<SeedOutcome> {
    match width {
        1 => run_group::<1>(shared, schedule, seeds, record, cancel, done),
        2 => run_group::<2>(shared, schedule, seeds, record, cancel, done),
        4 => run_group::<4>(shared, schedule, seeds, record, cancel, done),
        _ => run_group::<GROUP>(shared, schedule, seeds, record, cancel, done),
    }
}

/// Runs one seed (with `record`, keeping its output history), in a group of
/// its own, of width 1: its result is bitwise the same as in any group of
/// [`run_seeds`]. `cancel` is polled every 1024 steps.
pub fn run_seed(
    model: &Model,
    schedule: &Schedule<'_>,
    harmonics: &Harmonics<'_>,
    record: bool,
    cancel: &AtomicBool,
) -> SeedOutcome {
    check(model, schedule, harmonics)?;
    let shared = shared(model)?;
    let done = AtomicUsize::new(0);
    let mut outcome = run_group::<1>(&shared, schedule, &[*harmonics], &[record], cancel, &done);
    outcome.pop().unwrap_or(Err(Error::Cancelled))
}

/// Runs every seed in lock-step groups (groups of 8, the
/// seeds in order, the rest in one narrower group) on `threads` threads (at
/// least one); `done` counts seeds as they end, and setting `cancel` stops
/// the campaign early (the seeds not finished then come back as
/// [`Error::Cancelled`]). A group that panics (a bug) gives its seeds
/// [`Error::Internal`], the others go on.
pub fn run_seeds(
    model: &Model,
    schedule: &Schedule<'_>,
    seeds: &[Harmonics<'_>],
    record: &[bool],
    threads: usize,
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Vec<SeedOutcome> {
    let shared = match shared(model) {
        Ok(shared) => shared,
        Err(err) => {
            done.fetch_add(seeds.len(), Ordering::Relaxed);
            return seeds
                .iter()
                .map(|seed| check(model, schedule, seed).and(Err(err.clone())))
                .collect();
        }
    };
    let record: Vec<bool> = (0..seeds.len())
        .map(|k| record.get(k).copied().unwrap_or(false))
        .collect();
    let widths = group_widths(seeds.len());
    let groups: Vec<(&[Harmonics], &[bool])> =
        seeds.chunks(GROUP).zip(record.chunks(GROUP)).collect();
    let sizes: Vec<usize> = groups.iter().map(|(seeds, _)| seeds.len()).collect();
    let run = |g: usize| {
        let (seeds, record) = groups[g];
        run_group_of(widths[g], &shared, schedule, seeds, record, cancel, done)
    };
    run_groups(&sizes, threads, cancel, done, run)
}

/// `run(g)`, the outcomes of group `g`'s `sizes[g]` seeds, for every group on
/// `threads` threads (at least one), in the groups' order. Groups not started
/// when `cancel` is set come back as [`Error::Cancelled`]; a group whose `run`
/// panics, as [`Error::Internal`].
fn run_groups(
    sizes: &[usize],
    threads: usize,
    cancel: &AtomicBool,
    done: &AtomicUsize,
    run: impl Fn(usize) -> Vec<SeedOutcome> + Sync,
) -> Vec<SeedOutcome> {
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Vec<SeedOutcome>>>> =
        sizes.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(sizes.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let g = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&size) = sizes.get(g) else {
                        break;
                    };
                    let outcomes = if cancel.load(Ordering::Relaxed) {
                        done.fetch_add(size, Ordering::Relaxed);
                        vec![Err(Error::Cancelled); size]
                    } else {
                        guarded(|| run(g)).unwrap_or_else(|err| vec![Err(err); size])
                    };
                    if let Ok(mut slot) = results[g].lock() {
                        *slot = Some(outcomes);
                    }
                }
            });
        }
    });
    results
        .into_iter()
        .zip(sizes)
        .flat_map(|(slot, &size)| {
            slot.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| vec![Err(Error::Cancelled); size])
        })
        .collect()
}

/// A campaign of `seeds` seeds in groups of 8 on `threads` threads whose
/// every group panics: the way a bug in a group comes back (each seed an
/// [`Error::Internal`]), for the tests of the binding's handling of it.
#[doc(hidden)]
pub fn panicking_campaign(
    seeds: usize,
    threads: usize,
    cancel: &AtomicBool,
    done: &AtomicUsize,
) -> Vec<SeedOutcome> {
    let sizes: Vec<usize> = (0..seeds)
        .step_by(GROUP)
        .map(|first| GROUP.min(seeds - first))
        .collect();
    run_groups(&sizes, threads, cancel, done, |g| {
        panic!("group {g} panicked on purpose")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_group_that_panics_fails_its_seeds_alone_as_an_internal_error() {
        let (cancel, done) = (AtomicBool::new(false), AtomicUsize::new(0));
        let seed = SeedRun {
            statistics: Vec::new(),
            history: vec![1.0],
            stopped_at: Vec::new(),
            contacts: Vec::new(),
        };
        let outcomes = run_groups(&[8, 8, 3], 2, &cancel, &done, |g| {
            assert_ne!(g, 1, "a bug in group 1");
            vec![Ok(seed.clone()); [8, 8, 3][g]]
        });
        assert_eq!(outcomes.len(), 19);
        for (s, outcome) in outcomes.iter().enumerate() {
            match (s / 8, outcome) {
                (1, Err(Error::Internal { message })) => {
                    assert!(message.contains("a bug in group 1"), "{message}");
                }
                (0 | 2, Ok(run)) => assert_eq!(run, &seed),
                _ => panic!("seed {s}: {outcome:?}"),
            }
        }
        let all = panicking_campaign(11, 2, &cancel, &done);
        assert_eq!(all.len(), 11);
        assert!(all.iter().all(|o| matches!(o, Err(Error::Internal { .. }))));
    }

    #[test]
    fn reversals_are_the_turning_points_and_the_ends_a_threshold_drops_small_ones() {
        let signal = [0.0, 0.0, 1.0, 1.0, 3.0, 2.0, 2.0, 5.0, -1.0, -1.0];
        for (threshold, want) in [
            (0.0, vec![0.0, 3.0, 2.0, 5.0, -1.0]),
            (1.5, vec![0.0, 5.0, -1.0]),
        ] {
            let mut reversals = Reversals::new(threshold);
            signal.iter().for_each(|&v| reversals.add(v));
            assert_eq!(reversals.finish(), want, "threshold {threshold}");
        }
        let mut one = Reversals::new(0.0);
        one.add(4.0);
        assert_eq!(one.finish(), Vec::<f64>::new());
        one.add(4.0);
        assert_eq!(one.finish(), vec![4.0, 4.0]);
    }

    #[test]
    fn cycle_peaks_are_the_maxima_between_zero_up_crossings() {
        // Cycles start at the up-crossings at samples 2, 6 and 10; the part
        // before the first one and the unfinished last cycle give no peak.
        let signal = [
            5.0, -1.0, 0.5, 3.0, 1.0, -2.0, 1.0, 2.0, 4.0, -1.0, 0.0, 9.0,
        ];
        // Lane 0 the signal, lane 1 its negative, the other lanes inactive.
        let active: [bool; GROUP] = std::array::from_fn(|s| s < 2);
        for (keep, want) in [(2, vec![4.0, 3.0]), (1, vec![4.0])] {
            let mut running = Running::new(1, keep, None);
            for value in signal {
                let mut lanes = Lanes::splat(f64::NAN);
                (lanes.0[0], lanes.0[1]) = (value, -value);
                running.add(&[lanes], &active);
            }
            let stats = running.finish(0);
            assert_eq!(stats.cycles, vec![2]);
            assert_eq!(stats.peaks, vec![want]);
            // -signal: up-crossings at samples 1, 5, 9, peaks 2.0 (samples 1..5) and 1.0 (5..9).
            assert_eq!(
                running.finish(1).peaks,
                vec![vec![2.0, 1.0][..keep].to_vec()]
            );
            assert_eq!(running.finish(2).cycles, vec![0]);
        }
    }
}
