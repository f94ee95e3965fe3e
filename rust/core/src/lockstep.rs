//! Lock-step seed groups: [`GROUP`] seeds of one model stepped together on one
//! thread, SIMD lanes across the seeds ([`Lanes`]), every state a seed a lane.
//!
//! A step is the one of [`crate::stepper`] for all the seeds at once: the
//! memory's history ([`SeedRadiation`]: the state-space modes or the convolution,
//! their coefficients read once for the group), the `n x 4n` gain times the
//! `4n x GROUP` states, the Newmark update. The gain, output and state-space
//! coefficients and the convolution's spectra are read once a step for the
//! whole group (the near lags' kernel once per seed and block, once per step
//! for all of them), and each lane does its seed's arithmetic
//! alone, in the order of the one-seed kernels, with no sum across lanes: a
//! seed's result is bitwise the same whatever the other seeds of its group,
//! its lane, the batch or the threads (the group is always [`GROUP`] wide,
//! padded with inert seeds). A seed whose state turns non-finite keeps being
//! stepped with the others (its NaNs stay in its lane) and is reported by
//! [`Group::step`].

use crate::error::{Error, Result};
use crate::memory::MemoryConvolution;
use crate::model::{Model, Radiation};
use crate::scheme::Implicit;
use crate::simd::{LANES, Lanes, flat, flat_mut};
use crate::state_space::SeedStateSpace;
use crate::stepper::Iteration;

/// Seeds stepped together: one AVX-512 vector of `f64` a state.
pub(crate) const GROUP: usize = LANES;

/// A group's states, a seed a lane.
pub(crate) type SeedLanes = Lanes<GROUP>;

/// The memory of a group's seeds (made once per group, so the variants'
/// sizes do not matter).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum SeedRadiation {
    /// The convolution of every seed, seed by seed (`[s n + i]`), with the
    /// group's velocities and histories gathered that way.
    Convolution {
        memory: MemoryConvolution,
        velocity: Vec<f64>,
        history: Vec<f64>,
    },
    StateSpace(SeedStateSpace<GROUP>),
}

impl SeedRadiation {
    /// `out` = the history part of the memory force at the next step.
    #[inline(always)]
    fn history(&mut self, out: &mut [SeedLanes]) {
        match self {
            SeedRadiation::Convolution {
                memory, history, ..
            } => {
                memory.history(history);
                let n = out.len();
                for (i, out) in out.iter_mut().enumerate() {
                    for (s, lane) in out.0.iter_mut().enumerate() {
                        *lane = history[s * n + i];
                    }
                }
            }
            SeedRadiation::StateSpace(memory) => memory.history(out),
        }
    }

    /// Records the velocities of the step just taken.
    #[inline(always)]
    fn push(&mut self, v: &[SeedLanes]) {
        match self {
            SeedRadiation::Convolution {
                memory, velocity, ..
            } => {
                let n = v.len();
                for (i, v) in v.iter().enumerate() {
                    for (s, &value) in v.0.iter().enumerate() {
                        velocity[s * n + i] = value;
                    }
                }
                memory.push(velocity);
            }
            SeedRadiation::StateSpace(memory) => memory.push(v),
        }
    }
}

/// What every group of a campaign shares: the model, its factorised iteration,
/// and its memory at rest (each group starts from a copy).
pub(crate) struct Shared<'m> {
    pub(crate) model: &'m Model,
    scheme: Implicit,
    iteration: Iteration,
    memory: Option<SeedRadiation>,
}

impl<'m> Shared<'m> {
    /// Refuses an explicit scheme: seeds are stepped by an implicit one.
    pub(crate) fn new(model: &'m Model) -> Result<Self> {
        let scheme = model.scheme().implicit().ok_or(Error::Scheme {
            argument: "scheme",
            reason: "\"rk4\" (explicit, for cross-checks with WEC-Sim) is for single runs; \
                     seed campaigns use \"newmark\" or \"generalized-alpha\"",
        })?;
        let system = model.system();
        let (n, dt) = (system.n, system.dt);
        let iteration = Iteration::new(&system, scheme)?;
        let memory = match system.radiation {
            Radiation::None => None,
            Radiation::StateSpace { fit, .. } => {
                Some(SeedRadiation::StateSpace(SeedStateSpace::new(fit)))
            }
            Radiation::Convolution { kernel, evaluation } => {
                let lags = kernel.lags();
                Some(SeedRadiation::Convolution {
                    memory: MemoryConvolution::for_seeds(
                        kernel.data(),
                        lags,
                        n,
                        dt,
                        GROUP,
                        evaluation.plan(lags),
                    ),
                    velocity: vec![0.0; GROUP * n],
                    history: vec![0.0; GROUP * n],
                })
            }
        };
        Ok(Self {
            model,
            scheme,
            iteration,
            memory,
        })
    }
}

/// The evolving states of a group's seeds.
pub(crate) struct Group<'s> {
    shared: &'s Iteration,
    n: usize,
    scheme: Implicit,
    /// `[x; v; a]` and the gain's input, as in [`crate::stepper::Stepper`].
    state: Vec<SeedLanes>,
    input: Vec<SeedLanes>,
    memory: Option<SeedRadiation>,
    /// Memory force `R_n` and external force `F_n` at the current step.
    memory_force: Vec<SeedLanes>,
    force: Vec<SeedLanes>,
    history: Vec<SeedLanes>,
    acceleration: Vec<SeedLanes>,
}

impl<'s> Group<'s> {
    /// Starts every seed at rest under the force `f0` at t = 0 (N, a seed a
    /// lane); returns the group and which lanes are finite.
    pub(crate) fn new(shared: &'s Shared<'_>, f0: &[SeedLanes]) -> (Self, [bool; GROUP]) {
        let n = shared.model.n();
        let zeros = vec![0.0; n];
        let mut acceleration = vec![Lanes::ZERO; n];
        for s in 0..GROUP {
            let f: Vec<f64> = f0.iter().map(|f| f.0[s]).collect();
            let a0 = shared.iteration.initial_acceleration(&zeros, &zeros, &f);
            for (a, value) in acceleration.iter_mut().zip(a0) {
                a.0[s] = value;
            }
        }
        let mut state = vec![Lanes::ZERO; 2 * n];
        state.extend_from_slice(&acceleration);
        let group = Self {
            shared: &shared.iteration,
            n,
            scheme: shared.scheme,
            state,
            input: vec![Lanes::ZERO; shared.iteration.gain.cols()],
            memory: shared.memory.clone(),
            memory_force: vec![Lanes::ZERO; n],
            force: f0.to_vec(),
            history: vec![Lanes::ZERO; n],
            acceleration,
        };
        let finite = group.finite();
        (group, finite)
    }

    /// Displacement at the current step (m, rad), a seed a lane.
    pub(crate) fn displacement(&self) -> &[SeedLanes] {
        &self.state[..self.n]
    }

    /// Velocity at the current step (m/s, rad/s), a seed a lane.
    pub(crate) fn velocity(&self) -> &[SeedLanes] {
        &self.state[self.n..2 * self.n]
    }

    /// Whether each lane's displacement, velocity and acceleration are finite:
    /// `0 w` is zero for a finite `w` and NaN otherwise, and a NaN stays in
    /// the sums (four, for the additions' latency).
    #[inline(always)]
    fn finite(&self) -> [bool; GROUP] {
        let mut sums = [Lanes::ZERO; 4];
        for w in self.state.chunks(4) {
            for (sum, &w) in sums.iter_mut().zip(w) {
                *sum = *sum + w * Lanes::ZERO;
            }
        }
        let [a, b, c, d] = sums;
        let sum = (a + b) + (c + d);
        let mut finite = [false; GROUP];
        for (finite, sum) in finite.iter_mut().zip(sum.0) {
            *finite = sum == 0.0;
        }
        finite
    }

    /// Advances every seed one step to `t + dt` under the external force
    /// `f_next` at `t + dt` (N, a seed a lane), lane by lane the arithmetic of
    /// [`crate::stepper::Stepper::step`] (to round-off with a state-space
    /// memory, see `SeedRotations`); returns which lanes are finite. Call it
    /// inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn step(&mut self, f_next: &[SeedLanes]) -> [bool; GROUP] {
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
        let update = self.shared.update;
        update.gain_input(flat(&self.state), flat_mut(&mut self.input));
        self.shared
            .gain
            .apply_across(&self.input, &mut self.acceleration);
        update.advance(
            flat_mut(&mut self.state),
            flat(&self.input),
            flat(&self.acceleration),
        );
        let finite = self.finite();
        if let Some(k0_half) = &self.shared.k0_half {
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
    use crate::model::{ModelInputs, RadiationInputs};
    use crate::scheme::Scheme;
    use crate::stepper::Stepper;

    /// A 4-DOF chain: two 2-DOF modules, a spring between them.
    const N: usize = 4;
    const MASS: [f64; 16] = [
        2.0, 0.1, 0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.1, 0.0, 0.0, 0.1, 1.0,
    ];
    const STIFFNESS: [f64; 16] = [
        300.0, -100.0, 0.0, 0.0, -100.0, 250.0, -150.0, 0.0, 0.0, -150.0, 450.0, -100.0, 0.0, 0.0,
        -100.0, 100.0,
    ];
    const SQUARE: [usize; 2] = [N, N];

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

    #[test]
    fn every_lane_is_a_stepper_of_its_own() {
        // Newmark and generalized-alpha (R_{n+1} from dt K_0 / 2), the
        // state-space memory, the convolution by FFT far lags and blocked;
        // bitwise but for the state-space rotations, stepped a pass of
        // several steps at a time (to round-off, see SeedRotations). A
        // convolution column's sums are its own whatever the other columns
        // (see blocked.rs), so a convolution lane is bitwise its Stepper.
        let (dt, lags) = (0.05, 300);
        let k = kernel(lags, dt);
        let kernel_shape = [lags, N, N];
        let kernel = ArrayView::new(&k, &kernel_shape);
        let blocked = MemoryEvaluation::Blocked(NonZeroUsize::new(7).unwrap());
        for (scheme, evaluation, fitted) in [
            (
                Scheme::newmark(0.25, 0.5).unwrap(),
                MemoryEvaluation::Automatic,
                true,
            ),
            (
                Scheme::generalized_alpha(0.8).unwrap(),
                MemoryEvaluation::Automatic,
                true,
            ),
            (
                Scheme::generalized_alpha(0.8).unwrap(),
                MemoryEvaluation::Automatic,
                false,
            ),
            (Scheme::newmark(0.25, 0.5).unwrap(), blocked, false),
        ] {
            let radiation = match fitted {
                true => RadiationInputs::StateSpace { kernel, fit: fit() },
                false => RadiationInputs::Convolution { kernel, evaluation },
            };
            let inputs = ModelInputs {
                mass: ArrayView::new(&MASS, &SQUARE),
                stiffness: ArrayView::new(&STIFFNESS, &SQUARE),
                dt,
                damping: None,
                radiation,
                output_displacement: None,
                output_velocity: None,
                scheme,
            };
            let model = Model::new(&inputs).unwrap();
            let force = |step: usize, s: usize, i: usize| {
                (0.3 * step as f64 + 1.7 * s as f64 + i as f64).sin() * (1.0 + s as f64)
            };
            let lanes = |step: usize| -> Vec<SeedLanes> {
                (0..N)
                    .map(|i| Lanes(std::array::from_fn(|s| force(step, s, i))))
                    .collect()
            };
            let shared = Shared::new(&model).unwrap();
            let (mut group, finite) = Group::new(&shared, &lanes(0));
            assert_eq!(finite, [true; GROUP]);
            let zeros = [0.0; N];
            let mut steppers: Vec<Stepper> = (0..GROUP)
                .map(|s| {
                    let f0: Vec<f64> = (0..N).map(|i| force(0, s, i)).collect();
                    let implicit = scheme.implicit().unwrap();
                    Stepper::new(&model.system(), implicit, &zeros, &zeros, &f0).unwrap()
                })
                .collect();
            for step in 1..700 {
                let finite = crate::simd::widest(|| group.step(&lanes(step)));
                assert_eq!(finite, [true; GROUP]);
                for (s, stepper) in steppers.iter_mut().enumerate() {
                    let f: Vec<f64> = (0..N).map(|i| force(step, s, i)).collect();
                    stepper.step(&f).unwrap();
                    for i in 0..N {
                        let got = (group.displacement()[i].0[s], group.velocity()[i].0[s]);
                        let want = (stepper.displacement()[i], stepper.velocity()[i]);
                        let context = format!(
                            "{scheme:?} {evaluation:?} fitted {fitted} step {step} seed {s} DOF {i}"
                        );
                        if fitted {
                            for (got, want) in [(got.0, want.0), (got.1, want.1)] {
                                assert!(
                                    (got - want).abs() <= 1e-13 * (1.0 + want.abs()),
                                    "{context}"
                                );
                            }
                        } else {
                            assert_eq!(got, want, "{context}");
                        }
                    }
                }
            }
        }
    }
}
