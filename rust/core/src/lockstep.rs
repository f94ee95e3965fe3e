//! Lock-step groups: `W` runs of one model stepped together on one thread,
//! SIMD lanes across the runs ([`Lanes`]), every state a run a lane. A seed
//! campaign's groups are up to [`GROUP`] wide, and a single run
//! ([`crate::Simulation`]) is a group of width 1.
//!
//! A step is the memory's history ([`GroupMemory`]: the state-space modes or
//! the convolution, their coefficients read once for the group), the
//! [`Iteration`]'s gain ([`crate::iteration::Gain`]) applied to the group's
//! forces and states, and the scheme's update. The gain, output and
//! state-space coefficients and the convolution's spectra are read once a
//! step for the whole group,
//! and each lane does its run's arithmetic alone, in a fixed order, with no
//! sum across lanes: a run's result is bitwise the same whatever the width of
//! its group, its lane, the other runs, the batch or the threads. A run whose
//! state turns non-finite keeps being stepped with the others (its NaNs stay
//! in its lane) and is reported by [`Group::step`]. With nonlinear springs,
//! each lane then iterates on the springs' forces on its own
//! ([`SpringLanes::correct`]), in scalar arithmetic, so the same holds.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::group_memory::GroupMemory;
use crate::iteration::Iteration;
use crate::model::Model;
use crate::nonlinear::{Coupling, SpringLanes, Unconverged};
use crate::scheme::Implicit;
use crate::simd::{Aligned, LANES, Lanes, Width, flat, flat_mut, single};

/// The widest group: one AVX-512 vector of `f64` a state.
pub(crate) const GROUP: usize = LANES;

/// What every group of a model shares: the model, the scheme and its
/// factorised iteration.
pub(crate) struct Shared<'m> {
    pub(crate) model: &'m Model,
    scheme: Implicit,
    iteration: Arc<Iteration>,
    /// The nonlinear springs' coupling with the iteration, if the model has springs.
    coupling: Option<Arc<Coupling>>,
}

impl<'m> Shared<'m> {
    /// Factorises the iteration of `model` stepped by `scheme`.
    pub(crate) fn new(model: &'m Model, scheme: Implicit) -> Result<Self> {
        let iteration = Iteration::new(&model.system(), scheme)?;
        let springs = model.springs();
        let coupling = (!springs.is_empty()).then(|| {
            Arc::new(Coupling::new(
                springs,
                iteration.inverse.as_ref(),
                model.dt(),
                scheme,
            ))
        });
        Ok(Self {
            model,
            scheme,
            iteration: Arc::new(iteration),
            coupling,
        })
    }
}

impl Group<1> {
    /// A single run ([`crate::Simulation`]) from `x0`, `v0` under `f0`: a
    /// group of width 1, bitwise a campaign seed's with the same force.
    pub(crate) fn single_run(
        shared: &Shared<'_>,
        x0: &[f64],
        v0: &[f64],
        f0: &[f64],
    ) -> (Self, [bool; 1]) {
        let model = shared.model;
        let memory = GroupMemory::new(model.radiation(), model.n(), model.dt(), single(v0));
        Self::with_memory(shared, single(x0), single(v0), single(f0), memory)
    }
}

/// The evolving states of a group of `W` runs.
pub(crate) struct Group<const W: usize>
where
    Width<W>: Aligned,
{
    iteration: Arc<Iteration>,
    n: usize,
    scheme: Implicit,
    /// `[x; v; a]`: displacement, velocity and acceleration at the current step.
    state: Vec<Lanes<W>>,
    /// The gain's input: the next step's force terms, then
    /// [`crate::iteration::Update::gain_input`] (the residual gain leaves
    /// `f - K y` in place of the force terms).
    input: Vec<Lanes<W>>,
    memory: Option<GroupMemory<W>>,
    /// Memory force `R_n` and external force `F_n` at the current step.
    memory_force: Vec<Lanes<W>>,
    force: Vec<Lanes<W>>,
    history: Vec<Lanes<W>>,
    acceleration: Vec<Lanes<W>>,
    /// The nonlinear springs, if any, with their state.
    springs: Option<Box<(Arc<Coupling>, SpringLanes<W>)>>,
    /// Steps taken (the current step's index).
    steps: usize,
}

impl<const W: usize> Group<W>
where
    Width<W>: Aligned,
{
    /// Starts every run at `x0`, `v0` (m, m/s and rad, rad/s) under the force
    /// `f0` at t = 0 (N), a run a lane; the initial acceleration solves
    /// `M a_0 = f0 - B v0 - C x0 - R^T g_0` (the memory force is zero at
    /// t = 0; `g_0` the springs' forces). Returns the group and which lanes
    /// are finite.
    pub(crate) fn new(
        shared: &Shared<'_>,
        x0: &[Lanes<W>],
        v0: &[Lanes<W>],
        f0: &[Lanes<W>],
    ) -> (Self, [bool; W]) {
        let model = shared.model;
        let memory = GroupMemory::new(model.radiation(), model.n(), model.dt(), v0);
        Self::with_memory(shared, x0, v0, f0, memory)
    }

    /// [`Group::new`] with the memory `memory`.
    fn with_memory(
        shared: &Shared<'_>,
        x0: &[Lanes<W>],
        v0: &[Lanes<W>],
        f0: &[Lanes<W>],
        memory: Option<GroupMemory<W>>,
    ) -> (Self, [bool; W]) {
        let n = shared.model.n();
        let mut acceleration = vec![Lanes::ZERO; n];
        let lane =
            |values: &[Lanes<W>], s: usize| -> Vec<f64> { values.iter().map(|v| v.0[s]).collect() };
        let springs = shared
            .coupling
            .as_ref()
            .map(|c| Box::new((Arc::clone(c), SpringLanes::new(c, x0, v0))));
        for s in 0..W {
            let mut f0 = lane(f0, s);
            if let Some((coupling, lanes)) = springs.as_deref() {
                lanes.subtract_from(coupling, &mut f0, s);
            }
            let a0 = shared
                .iteration
                .initial_acceleration(&lane(x0, s), &lane(v0, s), &f0);
            for (a, value) in acceleration.iter_mut().zip(a0) {
                a.0[s] = value;
            }
        }
        let mut state = x0.to_vec();
        state.extend_from_slice(v0);
        state.extend_from_slice(&acceleration);
        let group = Self {
            iteration: Arc::clone(&shared.iteration),
            n,
            scheme: shared.scheme,
            state,
            input: vec![Lanes::ZERO; shared.iteration.gain.cols()],
            memory,
            memory_force: vec![Lanes::ZERO; n],
            force: f0.to_vec(),
            history: vec![Lanes::ZERO; n],
            acceleration,
            springs,
            steps: 0,
        };
        let finite = group.finite();
        (group, finite)
    }

    /// [`Group::new`] with every run at rest.
    pub(crate) fn at_rest(shared: &Shared<'_>, f0: &[Lanes<W>]) -> (Self, [bool; W]) {
        let rest = vec![Lanes::ZERO; shared.model.n()];
        Self::new(shared, &rest, &rest, f0)
    }

    /// Leaves the nonlinear springs `springs` out of every run from the start
    /// ([`crate::campaign::Schedule::left_out`]).
    pub(crate) fn leave_out(&mut self, springs: &[usize]) {
        if let Some((_, lanes)) = self.springs.as_deref_mut() {
            lanes.leave_out(springs);
        }
    }

    /// Displacement at the current step (m, rad), a run a lane.
    pub(crate) fn displacement(&self) -> &[Lanes<W>] {
        &self.state[..self.n]
    }

    /// Velocity at the current step (m/s, rad/s), a run a lane.
    pub(crate) fn velocity(&self) -> &[Lanes<W>] {
        &self.state[self.n..2 * self.n]
    }

    /// Acceleration at the current step (m/s^2, rad/s^2), a run a lane.
    pub(crate) fn acceleration(&self) -> &[Lanes<W>] {
        &self.state[2 * self.n..]
    }

    /// The current step's index (steps taken since t = 0).
    pub(crate) fn steps(&self) -> usize {
        self.steps
    }

    /// The springs' forces `g` at the current step (N), a run a lane; empty without springs.
    pub(crate) fn spring_force(&self) -> &[Lanes<W>] {
        self.springs.as_deref().map_or(&[], |(_, s)| &s.force)
    }

    /// The springs' displacements `delta` at the current step (m, rad); empty without springs.
    pub(crate) fn spring_displacement(&self) -> &[Lanes<W>] {
        self.springs
            .as_deref()
            .map_or(&[], |(_, s)| &s.displacement)
    }

    /// Per spring, the step from which lane `lane`'s spring has carried
    /// nothing (it broke or was released); empty without springs.
    pub(crate) fn stopped_at(&self, lane: usize) -> Vec<Option<usize>> {
        self.springs
            .as_deref()
            .map_or(Vec::new(), |(_, s)| s.stopped_at[lane].clone())
    }

    /// Why lane `lane` turned non-finite at the current step `step`: the
    /// springs' iteration failing, or a divergence.
    pub(crate) fn failure(&self, lane: usize, dt: f64) -> Error {
        let (step, time) = (self.steps, self.steps as f64 * dt);
        match self.springs.as_deref().and_then(|(_, s)| s.failure[lane]) {
            Some(Unconverged { spring, residual }) => Error::NotConverged {
                step,
                time,
                spring,
                residual,
            },
            None => Error::Diverged { step, time },
        }
    }

    /// `y = D x + E v + Q g` of every run ([`Model::output_across`]).
    #[inline(always)]
    pub(crate) fn output(&self, model: &Model, y: &mut [Lanes<W>]) {
        model.output_across(self.displacement(), self.velocity(), self.spring_force(), y);
    }

    /// Whether each lane's displacement, velocity and acceleration are finite:
    /// `0 w` is zero for a finite `w` and NaN otherwise, and a NaN stays in
    /// the sums (four, for the additions' latency).
    #[inline(always)]
    fn finite(&self) -> [bool; W] {
        let mut sums = [Lanes::ZERO; 4];
        for w in self.state.chunks(4) {
            for (sum, &w) in sums.iter_mut().zip(w) {
                *sum = *sum + w * Lanes::ZERO;
            }
        }
        let [a, b, c, d] = sums;
        let sum = (a + b) + (c + d);
        let mut finite = [false; W];
        for (finite, sum) in finite.iter_mut().zip(sum.0) {
            *finite = sum == 0.0;
        }
        finite
    }

    /// Advances every run one step to `t + dt` under the external force
    /// `f_next` at `t + dt` (N, a run a lane); returns which lanes are finite.
    /// Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn step(&mut self, f_next: &[Lanes<W>]) -> [bool; W] {
        let n = self.n;
        let alpha_f = self.scheme.alpha_f;
        let keep = 1.0 - alpha_f;
        match &mut self.memory {
            Some(memory) => memory.history(&mut self.history),
            None => self.history.fill(Lanes::ZERO),
        }
        // Elementwise loops over the lanes `flat`.
        let (next, history) = (flat(&f_next[..n]), flat(&self.history[..n]));
        let (force, memory_force) = (flat(&self.force[..n]), flat(&self.memory_force[..n]));
        for (i, f) in flat_mut(&mut self.input[..n]).iter_mut().enumerate() {
            *f = keep * (next[i] - history[i]) + alpha_f * (force[i] - memory_force[i]);
        }
        let iteration = &*self.iteration;
        let update = iteration.update;
        update.gain_input(flat(&self.state), flat_mut(&mut self.input));
        iteration
            .gain
            .apply_across(&mut self.input, &mut self.acceleration);
        self.steps += 1;
        if let Some((coupling, springs)) = self.springs.as_deref_mut() {
            springs.correct(coupling, &self.state, &mut self.acceleration, self.steps);
        }
        update.advance(
            flat_mut(&mut self.state),
            flat(&self.input),
            flat(&self.acceleration),
        );
        if let Some((coupling, springs)) = self.springs.as_deref_mut() {
            springs.observe(coupling, &self.state[..n], &self.state[n..2 * n]);
        }
        let finite = self.finite();
        if let Some(k0_half) = &iteration.k0_half {
            // R_{n+1} = dt K_0 v_{n+1} / 2 + history
            k0_half.apply_across(&self.state[n..2 * n], &mut self.memory_force);
            for (r, &h) in self.memory_force.iter_mut().zip(&self.history) {
                *r = *r + h;
            }
        }
        if let Some(memory) = &mut self.memory {
            memory.push(&self.state[n..2 * n]);
        }
        self.force.copy_from_slice(f_next);
        finite
    }
}

#[cfg(test)]
mod tests {
    use std::num::NonZeroUsize;

    use super::*;
    use crate::array::ArrayView;
    use crate::memory::{MemoryEvaluation, ModalFit, Mode};
    use crate::model::{ModelInputs, Radiation, RadiationInputs};
    use crate::nonlinear::Spring;
    use crate::scheme::Scheme;
    use crate::simulation::{RunInputs, Simulation};

    /// A 4-DOF chain: two 2-DOF modules, a spring between them.
    const N: usize = 4;
    const MASS: [f64; 16] = [
        2.0, 0.1, 0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.1, 0.0, 0.0, 0.1, 1.0,
    ];
    const STIFFNESS: [f64; 16] = [
        300.0, -100.0, 0.0, 0.0, -100.0, 250.0, -150.0, 0.0, 0.0, -150.0, 450.0, -100.0, 0.0, 0.0,
        -100.0, 100.0,
    ];

    /// Identical modules' kernels (two families' members) of `lags` samples at `dt`.
    fn kernel(lags: usize, dt: f64) -> Vec<f64> {
        let mut k = vec![0.0; lags * N * N];
        for lag in 0..lags {
            let t = lag as f64 * dt;
            for module in 0..2 {
                for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    let (i, j) = (2 * module + a, 2 * module + b);
                    let scale = if a == b { 4.0 } else { 0.5 };
                    k[lag * N * N + i * N + j] = scale * (-0.3 * t).exp() * (1.1 * t).cos();
                }
            }
        }
        k
    }

    /// A fit of damped rotations (two of them on one channel) and real poles
    /// on the 4 DOFs.
    fn fit() -> ModalFit {
        let mut modes = Vec::new();
        for (r, (input, output)) in [(0, 0), (1, 1), (0, 0), (3, 3)].into_iter().enumerate() {
            let (rho, theta) = (0.97 - 0.01 * r as f64, 0.2 + 0.1 * r as f64);
            modes.push(Mode {
                re: rho * theta.cos(),
                im: rho * theta.sin(),
                residue: [0.3 * (1.0 + r as f64), -0.15],
                input,
                output,
            });
        }
        for (re, residue, input, output) in [(0.9, 0.2, 2, 2), (0.8, -0.1, 2, 3), (0.7, 0.05, 3, 2)]
        {
            modes.push(Mode {
                re,
                im: 0.0,
                residue: [residue, 0.0],
                input,
                output,
            });
        }
        ModalFit::new(N, modes).unwrap()
    }

    /// Seed `s`'s force on DOF `i` at `step` (N), and its initial
    /// displacement and velocity.
    fn force(step: usize, s: usize, i: usize) -> f64 {
        (0.3 * step as f64 + 1.7 * s as f64 + i as f64).sin() * (1.0 + s as f64)
    }

    fn start(s: usize, i: usize) -> [f64; 2] {
        [
            0.01 * (s + i) as f64 - 0.02,
            0.1 * ((s * 3 + i) % 5) as f64 - 0.2,
        ]
    }

    const STEPS: usize = 700;

    /// The displacements and velocities of the seeds `seeds` (a lane each)
    /// stepped in a group of width `W`, `[step][lane][x, v][DOF]`.
    fn group_run<const W: usize>(model: &Model, seeds: [usize; W]) -> Vec<[[[f64; N]; 2]; W]>
    where
        Width<W>: Aligned,
    {
        let shared = Shared::new(model, model.scheme().implicit().unwrap()).unwrap();
        let run = lanes_run(&shared, seeds);
        run.iter()
            .map(|states| {
                std::array::from_fn(|l| states.each_ref().map(|x| std::array::from_fn(|i| x[i][l])))
            })
            .collect()
    }

    /// The displacements and velocities of `seeds` (a lane each) in a group
    /// of `W` of `shared`'s model, `[step][x, v][DOF][lane]`, [`STEPS`] steps
    /// from the seeds' starts under their forces.
    fn lanes_run<const W: usize>(shared: &Shared<'_>, seeds: [usize; W]) -> Vec<[Vec<[f64; W]>; 2]>
    where
        Width<W>: Aligned,
    {
        let n = shared.model.n();
        let lanes = |value: &dyn Fn(usize, usize) -> f64| -> Vec<Lanes<W>> {
            (0..n)
                .map(|i| Lanes::new(seeds.map(|s| value(s, i))))
                .collect()
        };
        let (x0, v0) = (lanes(&|s, i| start(s, i)[0]), lanes(&|s, i| start(s, i)[1]));
        let (mut group, finite) = Group::new(shared, &x0, &v0, &lanes(&|s, i| force(0, s, i)));
        assert_eq!(finite, [true; W]);
        let states = |group: &Group<W>| {
            [group.displacement(), group.velocity()].map(|x| x.iter().map(|x| x.0).collect())
        };
        let mut run = vec![states(&group)];
        for step in 1..STEPS {
            let f = lanes(&|s, i| force(step, s, i));
            let finite = crate::simd::widest(|_| group.step(&f));
            assert_eq!(finite, [true; W]);
            run.push(states(&group));
        }
        run
    }

    /// Seed `s`'s record as a single run ([`Simulation`]).
    fn single_record(model: &Model, s: usize) -> crate::simulation::Record {
        let f: Vec<f64> = (0..STEPS)
            .flat_map(|step| (0..N).map(move |i| force(step, s, i)))
            .collect();
        let (x0, v0): (Vec<f64>, Vec<f64>) = (0..N).map(|i| start(s, i).into()).unzip();
        let (shape, vector) = ([STEPS, N], [N]);
        let inputs = RunInputs {
            force: ArrayView::new(&f, &shape),
            force_midpoint: None,
            x0: Some(ArrayView::new(&x0, &vector)),
            v0: Some(ArrayView::new(&v0, &vector)),
            store_states: true,
        };
        Simulation::new(model, &inputs).unwrap().run().unwrap()
    }

    /// The test system stepped at `dt` (s) with `radiation`, `springs` and
    /// `scheme`, without outputs.
    fn model_of(
        dt: f64,
        radiation: RadiationInputs<'_>,
        springs: &[Spring],
        scheme: Scheme,
    ) -> Model {
        let matrices = [MASS.to_vec(), STIFFNESS.to_vec()];
        model_with(&matrices, None, dt, radiation, springs, scheme)
    }

    /// A model of `[mass, stiffness]` (square, row-major) and `damping`
    /// stepped at `dt` (s) with `radiation`, `springs` and `scheme`, without
    /// outputs.
    fn model_with(
        [mass, stiffness]: &[Vec<f64>; 2],
        damping: Option<&[f64]>,
        dt: f64,
        radiation: RadiationInputs<'_>,
        springs: &[Spring],
        scheme: Scheme,
    ) -> Model {
        let n = mass.len().isqrt();
        let square = [n, n];
        let inputs = ModelInputs {
            mass: ArrayView::new(mass, &square),
            stiffness: ArrayView::new(stiffness, &square),
            dt,
            damping: damping.map(|d| ArrayView::new(d, &square)),
            radiation,
            output_displacement: None,
            output_velocity: None,
            springs,
            output_springs: None,
            scheme,
        };
        Model::new(&inputs).unwrap()
    }

    /// Seed `s` as a single run, `[step][x, v][DOF]`.
    fn single_run(model: &Model, s: usize) -> Vec<[[f64; N]; 2]> {
        let record = single_record(model, s);
        (0..STEPS)
            .map(|step| {
                [&record.displacement, &record.velocity]
                    .map(|x| std::array::from_fn(|i| x[step * N + i]))
            })
            .collect()
    }

    #[test]
    fn groups_and_single_runs_give_the_same_bits_on_every_vector_path() {
        // A group of 8 and a single run with the state-space memory, the
        // convolution (FFT far lags, and blocked), and none.
        let (dt, lags) = (0.05, 300);
        let k = kernel(lags, dt);
        let kernel_shape = [lags, N, N];
        let kernel = ArrayView::new(&k, &kernel_shape);
        let blocked = MemoryEvaluation::Blocked(NonZeroUsize::new(32).unwrap());
        let convolution = |evaluation| RadiationInputs::Convolution { kernel, evaluation };
        for radiation in [
            RadiationInputs::StateSpace { kernel, fit: fit() },
            convolution(MemoryEvaluation::Automatic),
            convolution(blocked),
            RadiationInputs::None,
        ] {
            let context = format!("{radiation:?}");
            let model = model_of(dt, radiation, &[], Scheme::generalized_alpha(0.8).unwrap());
            crate::simd::assert_same_bits_on_every_path(&format!("{context}: group"), || {
                let run = group_run(&model, [0, 1, 2, 3, 4, 5, 6, 7]);
                run.iter().flatten().flatten().flatten().copied().collect()
            });
            crate::simd::assert_same_bits_on_every_path(&format!("{context}: single"), || {
                let run = single_run(&model, 5);
                run.iter().flatten().flatten().copied().collect()
            });
        }
    }

    #[test]
    fn a_model_makes_its_memory_plan_once_for_all_its_runs_and_clones() {
        let (dt, lags) = (0.05, 300);
        let k = kernel(lags, dt);
        let kernel_shape = [lags, N, N];
        let model = model_of(
            dt,
            RadiationInputs::Convolution {
                kernel: ArrayView::new(&k, &kernel_shape),
                evaluation: MemoryEvaluation::Automatic,
            },
            &[],
            Scheme::newmark(0.25, 0.5).unwrap(),
        );
        let plan = |model: &Model| match model.radiation() {
            Radiation::Convolution { plan, .. } => {
                std::ptr::from_ref(plan.get(|| panic!("the plan is made again")))
            }
            _ => unreachable!(),
        };
        let first = single_run(&model, 3);
        let made = plan(&model);
        assert_eq!(single_run(&model, 3), first);
        let clone = model.clone();
        let group = group_run(&clone, [0, 1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(group.iter().map(|step| step[3]).collect::<Vec<_>>(), first);
        assert_eq!(plan(&model), made);
        assert_eq!(plan(&clone), made);
    }

    #[test]
    fn a_seed_is_bitwise_the_same_in_any_lane_of_any_width_and_alone() {
        // Newmark and generalized-alpha (R_{n+1} from dt K_0 / 2), the
        // state-space memory, the convolution by FFT far lags and blocked,
        // no memory; every seed from its own nonzero start. Each seed in a
        // group of 8, of 4 and of 2 (in other lanes, with other seeds), alone
        // in a group of 1 and as a single run: the same bits at every step.
        let (dt, lags) = (0.05, 300);
        let k = kernel(lags, dt);
        let kernel_shape = [lags, N, N];
        let kernel = ArrayView::new(&k, &kernel_shape);
        let blocked = MemoryEvaluation::Blocked(NonZeroUsize::new(7).unwrap());
        let convolution = |evaluation| RadiationInputs::Convolution { kernel, evaluation };
        let state_space = || RadiationInputs::StateSpace { kernel, fit: fit() };
        let newmark = Scheme::newmark(0.25, 0.5).unwrap();
        let alpha = Scheme::generalized_alpha(0.8).unwrap();
        for (scheme, radiation) in [
            (newmark, state_space()),
            (alpha, state_space()),
            (alpha, convolution(MemoryEvaluation::Automatic)),
            (newmark, convolution(blocked)),
            (alpha, RadiationInputs::None),
        ] {
            let context = format!("{scheme:?} {radiation:?}");
            let model = model_of(dt, radiation, &[], scheme);
            let eight = group_run(&model, [0, 1, 2, 3, 4, 5, 6, 7]);
            let quads = [[7, 5, 3, 1], [2, 0, 6, 4]];
            let four = quads.map(|seeds| group_run(&model, seeds));
            let pair = [6, 3];
            let two = group_run(&model, pair);
            for s in 0..GROUP {
                let alone = group_run(&model, [s]);
                let single = single_run(&model, s);
                let (g, l) = (0..8)
                    .map(|k| (k / 4, k % 4))
                    .find(|&(g, l)| quads[g][l] == s)
                    .unwrap();
                for (step, states) in eight.iter().enumerate() {
                    let want = states[s];
                    let at = format!("{context} seed {s} step {step}");
                    assert_eq!(four[g][step][l], want, "{at}: width 4");
                    assert_eq!(alone[step][0], want, "{at}: width 1");
                    assert_eq!(single[step], want, "{at}: a single run");
                    if let Some(l) = pair.iter().position(|&q| q == s) {
                        assert_eq!(two[step][l], want, "{at}: width 2");
                    }
                }
            }
        }
    }

    #[test]
    fn a_sparse_chains_residual_gain_keeps_a_seed_bitwise_in_any_lane_and_alone() {
        // Eight 2-DOF modules in a chain: the stiffness and damping join
        // neighbours only, so the step takes the residual gain, whose `f - K y`
        // replaces the force terms of the gain's input.
        const M: usize = 16;
        let (dt, lags) = (0.05, 40);
        let (mut mass, mut stiffness, mut damping) =
            (vec![0.0; M * M], vec![0.0; M * M], vec![0.0; M * M]);
        for i in 0..M {
            mass[i * M + i] = 2.0 - (i % 2) as f64;
            if i % 2 == 0 {
                (mass[i * M + i + 1], mass[(i + 1) * M + i]) = (0.1, 0.1);
            }
            stiffness[i * M + i] = 300.0 + 10.0 * i as f64;
            if i + 1 < M {
                (stiffness[i * M + i + 1], stiffness[(i + 1) * M + i]) = (-100.0, -100.0);
            }
            damping[i * M + i] = 0.5;
        }
        let decay = |k: usize| 3.0 * (-(k as f64) * dt).exp();
        let kernel: Vec<f64> = (0..lags * M * M)
            .map(|at| {
                if (at % (M * M)).is_multiple_of(M + 1) {
                    decay(at / (M * M))
                } else {
                    0.0
                }
            })
            .collect();
        let kernel_shape = [lags, M, M];
        let convolution = || RadiationInputs::Convolution {
            kernel: ArrayView::new(&kernel, &kernel_shape),
            evaluation: MemoryEvaluation::Automatic,
        };
        let newmark = Scheme::newmark(0.25, 0.5).unwrap();
        let alpha = Scheme::generalized_alpha(0.8).unwrap();
        let matrices = [mass, stiffness];
        for (scheme, radiation) in [
            (newmark, convolution()),
            (alpha, convolution()),
            (newmark, RadiationInputs::None),
        ] {
            let context = format!("{scheme:?} {radiation:?}");
            let model = model_with(&matrices, Some(&damping), dt, radiation, &[], scheme);
            let shared = Shared::new(&model, scheme.implicit().unwrap()).unwrap();
            assert!(
                matches!(
                    shared.iteration.gain,
                    crate::iteration::Gain::Residual { .. }
                ),
                "{context}"
            );
            crate::simd::assert_same_bits_on_every_path(&context, || {
                let eight = lanes_run(&shared, [0, 1, 2, 3, 4, 5, 6, 7]);
                for s in 0..GROUP {
                    let alone = lanes_run(&shared, [s]);
                    for (step, (eight, alone)) in eight.iter().zip(&alone).enumerate() {
                        let pairs = eight.iter().flatten().zip(alone.iter().flatten());
                        for (k, (eight, alone)) in pairs.enumerate() {
                            let at = format!("{context} seed {s} step {step} x, v entry {k}");
                            assert_eq!(eight[s].to_bits(), alone[0].to_bits(), "{at}");
                        }
                    }
                }
                eight
                    .iter()
                    .flatten()
                    .flatten()
                    .flatten()
                    .copied()
                    .collect()
            });
        }
    }

    #[test]
    fn with_springs_a_seed_is_bitwise_the_same_in_any_lane_of_any_width_and_alone() {
        // A dead band with damping and a tension-only link that break
        // together, a spring released at t = 10 s, a crushing one and friction
        // pressed by the dead band, on the memory chain; some seeds break the
        // joint, others do not, each on its own, and each lane crushes, unloads
        // and slides on its own.
        use crate::nonlinear::Law;
        let (dt, lags) = (0.05, 300);
        let k = kernel(lags, dt);
        let kernel_shape = [lags, N, N];
        let dead_band = Law::new(&[-0.05, -0.005, 0.005, 0.05], &[-9.0, 0.0, 0.0, 9.0]).unwrap();
        let tension = Law::new(&[-1.0, 0.0, 1.0], &[0.0, 0.0, 150.0]).unwrap();
        let linear = Law::new(&[-1.0, 1.0], &[-80.0, 80.0]).unwrap();
        let crushing = Law::new(&[-1.0, -0.002, 0.0, 1.0], &[-12.0, -2.0, 0.0, 0.0]).unwrap();
        let sliding = Law::new(&[-1.0, 1.0], &[0.0, 0.0]).unwrap();
        let springs = [
            Spring::new(
                &[1.0, 0.0, -1.0, 0.0],
                dead_band,
                0.5,
                Some(12.0),
                None,
                Some(0),
            )
            .unwrap(),
            Spring::new(&[0.0, 1.0, 0.0, -1.0], tension, 0.0, None, None, Some(0)).unwrap(),
            Spring::new(&[0.0, 0.0, 0.0, 1.0], linear, 0.0, None, Some(10.0), None).unwrap(),
            Spring::new(&[0.0, 0.0, 1.0, 0.0], crushing, 0.0, None, None, None)
                .and_then(|s| s.crushing(2000.0))
                .unwrap(),
            Spring::new(&[1.0, 0.0, 0.0, 0.0], sliding, 0.0, None, None, None)
                .and_then(|s| s.friction(0, 0.3, 0.05, None))
                .unwrap(),
        ];
        for scheme in [
            Scheme::newmark(0.25, 0.5).unwrap(),
            Scheme::generalized_alpha(0.8).unwrap(),
        ] {
            let model = model_of(
                dt,
                RadiationInputs::Convolution {
                    kernel: ArrayView::new(&k, &kernel_shape),
                    evaluation: MemoryEvaluation::Automatic,
                },
                &springs,
                scheme,
            );
            crate::simd::assert_same_bits_on_every_path(&format!("{scheme:?} springs"), || {
                let run = group_run(&model, [0, 1, 2, 3, 4, 5, 6, 7]);
                run.iter().flatten().flatten().flatten().copied().collect()
            });
            let eight = group_run(&model, [0, 1, 2, 3, 4, 5, 6, 7]);
            let four = group_run(&model, [6, 2, 4, 0]);
            let mut broke = [false; GROUP];
            for s in 0..GROUP {
                let single = single_run(&model, s);
                let at = |step| format!("{scheme:?} seed {s} step {step}");
                for (step, states) in eight.iter().enumerate() {
                    assert_eq!(single[step], states[s], "{}: a single run", at(step));
                    if let Some(l) = [6, 2, 4, 0].iter().position(|&q| q == s) {
                        assert_eq!(four[step][l], states[s], "{}: width 4", at(step));
                    }
                }
                broke[s] = springs_stopped(&model, s)[0].is_some();
            }
            assert!(broke.contains(&true) && broke.contains(&false), "{broke:?}");
        }
    }

    /// Seed `s`'s springs as a single run: the steps from which they carried
    /// nothing, checked exactly zero from then on.
    fn springs_stopped(model: &Model, s: usize) -> Vec<Option<usize>> {
        let record = single_record(model, s);
        let m = record.n_springs;
        let released = (10.0_f64 / model.dt()).ceil() as usize;
        assert_eq!(record.stopped_at[2], Some(released), "released at t = 10 s");
        assert_eq!(record.stopped_at[0], record.stopped_at[1], "one joint");
        let rows: Vec<&[f64]> = record.spring_force.chunks(m).collect();
        for (e, stopped) in record.stopped_at.iter().enumerate() {
            if let Some(from) = *stopped {
                // The tension-only link may be slack when its joint breaks.
                assert!(
                    e == 1 || rows[from - 1][e] != 0.0,
                    "spring {e} carried load before {from}"
                );
                assert!(
                    rows[from..].iter().all(|g| g[e] == 0.0),
                    "spring {e} after {from}"
                );
            }
        }
        record.stopped_at
    }
}
