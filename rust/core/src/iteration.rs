//! The factorised iteration of an implicit step of the Cummins equation
//! `M a + int_0^t K(t - tau) v(tau) dtau + B v + C x = F`.
//!
//! With the memory force's current-step term `dt K_0 v_{n+1} / 2` folded into
//! an effective damping `B_e = B + dt K_0 / 2`, an implicit [`crate::Scheme`]
//! gives a linear system for `a_{n+1}` whose matrix
//!
//! ```text
//! S = (1 - alpha_m) M + (1 - alpha_f) (gamma dt B_e + beta dt^2 C)
//! ```
//!
//! does not change during a run: it is factorised once (LU with partial
//! pivoting, which also checks it is not singular) and inverted, so that
//! `a_{n+1} = S^{-1} (forces - [C | P | Q] [x; v; a])` is a few matrix-vector
//! products a step, besides the memory history (a pair of triangular solves
//! on a 30-DOF system cost more than the whole product). Newmark's method
//! (`alpha_m = alpha_f = 0`) takes it in predictor form,
//! `a_{n+1} = S^{-1} (forces - [C | B_e] [x~; v~])` (see `Update`). The
//! lock-step groups ([`crate::lockstep`]) step with it ([`Gain`]).

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::{Llt, PartialPivLu, Solve};
use faer::{Accum, Mat, MatRef, Par, Side};

use crate::error::{Error, Result};
use crate::matvec::LaneMatrix;
use crate::model::Radiation;
use crate::scheme::Implicit;
use crate::simd::{Aligned, Lanes, Width};
use crate::sparse::SparseLanes;

/// The linear system to integrate: square `n x n` matrices, row-major.
#[derive(Debug, Clone, Copy)]
pub(crate) struct System<'a> {
    /// Number of degrees of freedom.
    pub n: usize,
    /// `M + A_inf` (kg, kg m, kg m^2), symmetric positive definite.
    pub mass: &'a [f64],
    /// Linear damping `B` (N s/m and so on).
    pub damping: &'a [f64],
    /// Restoring `C` (N/m and so on).
    pub stiffness: &'a [f64],
    /// The radiation memory: its kernel `K` (N s/m per s) and how its history is taken.
    pub radiation: &'a Radiation,
    /// Time step (s).
    pub dt: f64,
}

impl System<'_> {
    /// `dt K_0 / 2`, the memory's current-step term, if there is a kernel.
    pub(crate) fn k0_half(&self) -> Option<Mat<f64>> {
        let n = self.n;
        self.radiation.kernel().map(|kernel| {
            square(&kernel.data()[..n * n], n) * faer::Scale(self.dt) * faer::Scale(0.5)
        })
    }
}

/// The row-major `n x n` matrix `data`.
pub(crate) fn square(data: &[f64], n: usize) -> Mat<f64> {
    MatRef::from_row_major_slice(data, n, n).to_owned()
}

/// The matrices of the implicit step, which depend on the system and the
/// scheme's coefficients only: shared by the lock-step groups of a run or a
/// campaign ([`crate::lockstep`]).
pub(crate) struct Iteration {
    /// `a_{n+1}` from the forces and [`Update::gain_input`].
    pub(crate) gain: Gain,
    pub(crate) update: Update,
    /// `dt K_0 / 2` when `alpha_f != 0`, to form `R_{n+1}`.
    pub(crate) k0_half: Option<LaneMatrix>,
    /// `S^{-1}`, which the nonlinear springs' coupling is made from.
    pub(crate) inverse: Mat<f64>,
    mass: Llt<f64>,
    damping: Mat<f64>,
    stiffness: Mat<f64>,
}

impl Iteration {
    /// Factorises the iteration matrix of `system` (its mass must be symmetric
    /// positive definite, the matrix not singular); the gain in predictor form
    /// when the scheme is Newmark's ([`Update`]).
    pub(crate) fn new(system: &System<'_>, scheme: Implicit) -> Result<Self> {
        Self::with_form(
            system,
            scheme,
            scheme.alpha_m == 0.0 && scheme.alpha_f == 0.0,
        )
    }

    /// As [`Iteration::new`], in predictor form if `predictor` (which needs
    /// `alpha_m = alpha_f = 0`).
    fn with_form(system: &System<'_>, scheme: Implicit, predictor: bool) -> Result<Self> {
        let (n, dt) = (system.n, system.dt);
        let mass = square(system.mass, n);
        let damping = square(system.damping, n);
        let stiffness = square(system.stiffness, n);
        let mass_factor = factor_spd(&mass)?;

        let k0_half = system.k0_half();
        let effective_damping = match &k0_half {
            Some(k) => &damping + k,
            None => damping.clone(),
        };

        let Implicit {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        } = scheme;
        let keep = 1.0 - alpha_f;
        let terms = [
            &mass * faer::Scale(1.0 - alpha_m),
            &effective_damping * faer::Scale(keep * gamma * dt),
            &stiffness * faer::Scale(keep * beta * dt * dt),
        ];
        let iteration = &terms[0] + &terms[1] + &terms[2];
        let lu = iteration.partial_piv_lu();
        check_pivots(&lu, terms.iter().map(max_abs).fold(0.0, f64::max))?;

        let on_velocity = &effective_damping * faer::Scale(keep)
            + &damping * faer::Scale(alpha_f)
            + &stiffness * faer::Scale(keep * dt);
        let on_acceleration = &effective_damping * faer::Scale(keep * dt * (1.0 - gamma))
            + &stiffness * faer::Scale(keep * dt * dt * (0.5 - beta))
            + &mass * faer::Scale(alpha_m);
        debug_assert!(!predictor || (alpha_m == 0.0 && alpha_f == 0.0));
        let update = Update {
            dt,
            beta,
            gamma,
            predictor,
        };
        let known: Vec<&Mat<f64>> = if update.predictor {
            vec![&stiffness, &effective_damping]
        } else {
            vec![&stiffness, &on_velocity, &on_acceleration]
        };
        let terms = known.len() * n;
        let mut applied = Mat::zeros(n, terms);
        for (k, m) in known.into_iter().enumerate() {
            applied.subcols_mut(k * n, n).copy_from(m);
        }

        let inverse = lu.solve(Mat::<f64>::identity(n, n));
        Ok(Self {
            gain: Gain::new(&inverse, &applied),
            update,
            k0_half: k0_half
                .filter(|_| alpha_f != 0.0)
                .map(|k| LaneMatrix::new(k.as_ref())),
            inverse,
            mass: mass_factor,
            damping,
            stiffness,
        })
    }

    /// The acceleration solving `M a_0 = f0 - B v0 - C x0` (the memory force is
    /// zero at t = 0).
    pub(crate) fn initial_acceleration(&self, x0: &[f64], v0: &[f64], f0: &[f64]) -> Vec<f64> {
        let n = x0.len();
        let mut a0 = Mat::from_fn(n, 1, |i, _| f0[i]);
        let x = MatRef::from_column_major_slice(x0, n, 1);
        let v = MatRef::from_column_major_slice(v0, n, 1);
        matmul(a0.as_mut(), Accum::Add, &self.damping, v, -1.0, Par::Seq);
        matmul(a0.as_mut(), Accum::Add, &self.stiffness, x, -1.0, Par::Seq);
        let a0 = self.mass.solve(&a0);
        (0..n).map(|i| a0[(i, 0)]).collect()
    }
}

/// The new acceleration from the step's `input`: the force terms `f`, then
/// the known terms `y` ([`Update::gain_input`]) that the matrix `K`
/// (`[C | B_e]` or `[C | P | Q]`) takes to forces, `a_{n+1} = S^{-1} (f - K y)`.
/// Each lane is its own product, in the same order whatever the width.
#[derive(Debug, Clone)]
pub(crate) enum Gain {
    /// `[S^{-1} | -S^{-1} K] [f; y]`, one dense product: `n (n + m)`
    /// multiply-adds for `m` known terms.
    Dense(LaneMatrix),
    /// `S^{-1} (f - K y)` with `K`'s nonzeros only: `n^2` multiply-adds and
    /// `K`'s terms, the cheaper where `K` is sparse (the stiffness and damping
    /// of a chain of modules join neighbours only).
    Residual {
        inverse: LaneMatrix,
        minus_known: SparseLanes,
    },
}

/// What a sparse term costs against a dense one (its column index and its
/// coefficient's broadcast are loads of their own).
const SPARSE_TERM_COST: usize = 2;

impl Gain {
    /// From `S^{-1}` and `K` (`n x m`): the residual form where its products
    /// cost fewer multiply-adds ([`SPARSE_TERM_COST`]).
    fn new(inverse: &Mat<f64>, known: &Mat<f64>) -> Self {
        let (n, m) = (known.nrows(), known.ncols());
        let row_major: Vec<f64> = (0..n)
            .flat_map(|i| (0..m).map(move |k| -known[(i, k)]))
            .collect();
        let minus_known = SparseLanes::new(&row_major, m);
        if n * n + SPARSE_TERM_COST * minus_known.terms() < n * (n + m) {
            Self::Residual {
                inverse: LaneMatrix::new(inverse.as_ref()),
                minus_known,
            }
        } else {
            Self::dense(inverse, known)
        }
    }

    /// [`Gain::Dense`] from `S^{-1}` and `K`.
    fn dense(inverse: &Mat<f64>, known: &Mat<f64>) -> Self {
        let (n, m) = (known.nrows(), known.ncols());
        let mut gain = Mat::zeros(n, n + m);
        gain.subcols_mut(0, n).copy_from(inverse);
        matmul(
            gain.subcols_mut(n, m),
            Accum::Replace,
            inverse,
            known,
            -1.0,
            Par::Seq,
        );
        Self::Dense(LaneMatrix::new(gain.as_ref()))
    }

    /// Length of the input: the `n` force terms and the known terms.
    pub(crate) fn cols(&self) -> usize {
        match self {
            Self::Dense(gain) => gain.cols(),
            Self::Residual {
                inverse,
                minus_known,
            } => inverse.cols() + minus_known.cols(),
        }
    }

    /// `a = S^{-1} (f - K y)` lane by lane for `input = [f; y]`; the residual
    /// form leaves `f - K y` in place of `f`. Call it inside
    /// [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn apply_across<const W: usize>(&self, input: &mut [Lanes<W>], a: &mut [Lanes<W>])
    where
        Width<W>: Aligned,
    {
        match self {
            Self::Dense(gain) => gain.apply_across(input, a),
            Self::Residual {
                inverse,
                minus_known,
            } => {
                let (forces, known) = input.split_at_mut(a.len());
                minus_known.add_product_across(known, forces);
                inverse.apply_across(forces, a);
            }
        }
    }
}

/// Newmark's update of the state `[x; v; a]` from the new acceleration, and
/// what the gain multiplies besides the forces. With `alpha_m = alpha_f = 0`,
/// Newmark's predictors `x~ = x + dt v + dt^2 (1/2 - beta) a` and
/// `v~ = v + dt (1 - gamma) a`: then `S a_{n+1} = forces - C x~ - B_e v~`
/// (`[x~; v~]` the known terms of the [`Gain`]), `x_{n+1} = x~ + beta dt^2 a_{n+1}`
/// and `v_{n+1} = v~ + gamma dt a_{n+1}`. Otherwise `[x; v; a]` itself.
/// Elementwise over slices of `m` values: a run's DOFs, or a lock-step
/// group's lanes end to end ([`crate::simd::flat`]), in the same order.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Update {
    dt: f64,
    beta: f64,
    gamma: f64,
    predictor: bool,
}

impl Update {
    /// `input[m..]` from `state = [x; v; a]` (`3 m` values; `input[..m]` are
    /// the force terms).
    #[inline(always)]
    pub(crate) fn gain_input(&self, state: &[f64], input: &mut [f64]) {
        let m = state.len() / 3;
        let (x, rest) = state.split_at(m);
        let (v, a) = rest.split_at(m);
        if self.predictor {
            let dt = self.dt;
            let (on_a, on_a_v) = (dt * dt * (0.5 - self.beta), dt * (1.0 - self.gamma));
            let (x_p, v_p) = input[m..].split_at_mut(m);
            for (i, (x_p, v_p)) in x_p.iter_mut().zip(v_p).enumerate() {
                *x_p = x[i] + (dt * v[i] + on_a * a[i]);
                *v_p = v[i] + on_a_v * a[i];
            }
        } else {
            input[m..].copy_from_slice(state);
        }
    }

    /// `state = [x; v; a]` at the next step from the gain's `input` and the
    /// new acceleration `a_new` (`m` values).
    #[inline(always)]
    pub(crate) fn advance(&self, state: &mut [f64], input: &[f64], a_new: &[f64]) {
        let (m, dt) = (a_new.len(), self.dt);
        let (x, rest) = state.split_at_mut(m);
        let (v, a) = rest.split_at_mut(m);
        if self.predictor {
            let (x_p, v_p) = input[m..].split_at(m);
            let (on_x, on_v) = (dt * dt * self.beta, dt * self.gamma);
            for (i, &a_new) in a_new.iter().enumerate() {
                x[i] = x_p[i] + on_x * a_new;
                v[i] = v_p[i] + on_v * a_new;
                a[i] = a_new;
            }
        } else {
            let (beta, gamma) = (self.beta, self.gamma);
            for (i, &a_new) in a_new.iter().enumerate() {
                x[i] += dt * v[i] + dt * dt * ((0.5 - beta) * a[i] + beta * a_new);
                v[i] += dt * ((1.0 - gamma) * a[i] + gamma * a_new);
                a[i] = a_new;
            }
        }
    }
}

/// The Cholesky factor of `mass`, once it is shown symmetric to a relative
/// 1e-8 and positive definite.
pub(crate) fn factor_spd(mass: &Mat<f64>) -> Result<Llt<f64>> {
    let n = mass.nrows();
    let scale = max_abs(mass);
    for i in 0..n {
        for j in 0..i {
            let gap = (mass[(i, j)] - mass[(j, i)]).abs();
            if gap > 1e-8 * scale {
                return Err(Error::MassNotSpd {
                    reason: format!(
                        "mass[{i}, {j}] = {:e} but mass[{j}, {i}] = {:e}; symmetrise it, e.g. (M + M.T) / 2",
                        mass[(i, j)],
                        mass[(j, i)]
                    ),
                });
            }
        }
    }
    mass.llt(Side::Lower).map_err(|_| Error::MassNotSpd {
        reason: "the Cholesky factorisation failed: an eigenvalue is zero or negative".into(),
    })
}

fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
        .map(|ij| m[ij].abs())
        .fold(0.0, f64::max)
}

/// A pivot at round-off level of the scale of the terms that make up `S`
/// means `S` is singular (for instance a negative stiffness cancelling the mass).
fn check_pivots(lu: &PartialPivLu<f64>, scale: f64) -> Result<()> {
    let u = lu.U();
    let n = u.nrows();
    let pivot = (0..n)
        .map(|i| u[(i, i)].abs())
        .fold(f64::INFINITY, f64::min);
    let tolerance = 16.0 * n as f64 * f64::EPSILON * scale;
    if pivot.is_nan() || pivot <= tolerance {
        return Err(Error::SingularEffectiveMatrix { pivot, scale });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::{MemoryEvaluation, PlanCache};
    use crate::model::Kernel;
    use crate::scheme::Scheme;
    use crate::simd::{assert_same_bits_on_every_path, single_mut};

    /// A 3-DOF system with coupled mass, damping, stiffness and memory.
    fn system_data() -> [Vec<f64>; 4] {
        let mass = vec![4.0, 0.5, 0.0, 0.5, 3.0, 0.2, 0.0, 0.2, 2.0];
        let damping = vec![0.3, -0.1, 0.0, -0.1, 0.2, 0.0, 0.0, 0.0, 0.1];
        let stiffness = vec![9.0, -4.0, 0.0, -4.0, 8.0, -4.0, 0.0, -4.0, 4.0];
        let kernel = vec![0.8, 0.1, 0.0, 0.1, 0.6, 0.05, 0.0, 0.05, 0.4];
        [mass, damping, stiffness, kernel]
    }

    /// The memory of a one-lag `kernel`.
    fn one_lag(kernel: Vec<f64>) -> Radiation {
        Radiation::Convolution {
            kernel: Kernel {
                data: kernel,
                lags: 1,
            },
            evaluation: MemoryEvaluation::Automatic,
            plan: PlanCache::default(),
        }
    }

    /// The system of these square matrices at dt = 0.05 s.
    fn system<'a>(
        mass: &'a [f64],
        damping: &'a [f64],
        stiffness: &'a [f64],
        radiation: &'a Radiation,
    ) -> System<'a> {
        let n = mass.len().isqrt();
        System {
            n,
            mass,
            damping,
            stiffness,
            radiation,
            dt: 0.05,
        }
    }

    #[test]
    fn newmarks_predictor_form_is_the_general_form_to_round_off() {
        let [mass, damping, stiffness, kernel] = system_data();
        let radiation = one_lag(kernel);
        let system = system(&mass, &damping, &stiffness, &radiation);
        for scheme in [Scheme::newmark(0.25, 0.5), Scheme::newmark(1.0 / 6.0, 0.5)] {
            let scheme = scheme.unwrap().implicit().unwrap();
            let predictor = Iteration::new(&system, scheme).unwrap();
            let general = Iteration::with_form(&system, scheme, false).unwrap();
            assert_eq!((predictor.gain.cols(), general.gain.cols()), (9, 12));
            let state = vec![0.3, -0.2, 0.1, 1.5, -0.7, 0.4, -2.0, 3.0, 0.5];
            let forces = [10.0, -4.0, 2.5];
            let mut next = Vec::new();
            for iteration in [&predictor, &general] {
                let mut input = forces.to_vec();
                input.resize(iteration.gain.cols(), 0.0);
                iteration.update.gain_input(&state, &mut input);
                let mut a_new = vec![0.0; 3];
                let (input_lanes, a_lanes) = (single_mut(&mut input), single_mut(&mut a_new));
                crate::simd::widest(|_| iteration.gain.apply_across(input_lanes, a_lanes));
                let mut advanced = state.clone();
                iteration.update.advance(&mut advanced, &input, &a_new);
                next.push(advanced);
            }
            for (p, g) in next[0].iter().zip(&next[1]) {
                assert!((p - g).abs() <= 1e-13 * g.abs().max(1.0), "{p} vs {g}");
            }
            // And the new acceleration solves the scheme's equation.
            let (m, c, k) = (square(&mass, 3), square(&damping, 3), square(&stiffness, 3));
            let k0_half = system.k0_half().unwrap();
            let column = |v: &[f64]| Mat::from_fn(3, 1, |i, _| v[i]);
            let (x, v, a) = (
                column(&next[0][..3]),
                column(&next[0][3..6]),
                column(&next[0][6..]),
            );
            let residual = &m * &a + (&c + &k0_half) * &v + &k * &x - column(&forces);
            let scale = 10.0;
            for i in 0..3 {
                assert!(residual[(i, 0)].abs() < 1e-12 * scale, "{:?}", residual);
            }
        }
        let alpha = Scheme::generalized_alpha(0.8).unwrap().implicit().unwrap();
        let alpha = Iteration::new(&system, alpha).unwrap();
        assert_eq!(alpha.gain.cols(), 12, "generalized-alpha keeps [x; v; a]");
    }

    /// A chain of `n` DOFs: mass and springs between neighbours, damping and
    /// a one-lag kernel on the diagonal.
    fn chain_data(n: usize) -> [Vec<f64>; 4] {
        let at = |i: usize, j: usize| i * n + j;
        let (mut mass, mut damping) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut stiffness, mut kernel) = (vec![0.0; n * n], vec![0.0; n * n]);
        for i in 0..n {
            for j in 0..n {
                mass[at(i, j)] = match i.abs_diff(j) {
                    0 => 3.0 + i as f64,
                    1 => 0.5 / (1 + i + j) as f64,
                    _ => 0.0,
                };
            }
            damping[at(i, i)] = 0.2 + 0.01 * i as f64;
            kernel[at(i, i)] = 0.6 - 0.02 * i as f64;
            stiffness[at(i, i)] = 8.0 + i as f64;
            if i + 1 < n {
                stiffness[at(i, i + 1)] = -3.0;
                stiffness[at(i + 1, i)] = -3.0;
            }
        }
        [mass, damping, stiffness, kernel]
    }

    #[test]
    fn a_chain_takes_the_residual_form_which_is_the_dense_one_to_round_off() {
        let n = 12;
        let [mass, damping, stiffness, kernel] = chain_data(n);
        let radiation = one_lag(kernel);
        let system = system(&mass, &damping, &stiffness, &radiation);
        let apply = |gain: &Gain, input: &[f64]| {
            let (mut input, mut a) = (input.to_vec(), vec![0.0; n]);
            crate::simd::widest(|_| gain.apply_across(single_mut(&mut input), single_mut(&mut a)));
            a
        };
        for scheme in [Scheme::newmark(0.25, 0.5), Scheme::generalized_alpha(0.8)] {
            let scheme = scheme.unwrap().implicit().unwrap();
            let iteration = Iteration::new(&system, scheme).unwrap();
            let Gain::Residual { minus_known, .. } = &iteration.gain else {
                panic!("a chain's stiffness and damping are sparse: {scheme:?}");
            };
            let known = Mat::from_fn(n, minus_known.cols(), |i, k| {
                let mut unit = vec![0.0; minus_known.cols()];
                unit[k] = -1.0;
                let mut row = vec![0.0; n];
                minus_known.add_product(&unit, &mut row);
                row[i]
            });
            let dense = Gain::dense(&iteration.inverse, &known);
            let input: Vec<f64> = (0..iteration.gain.cols())
                .map(|k| ((k * 7 % 11) as f64 - 5.0) * 0.37)
                .collect();
            let (residual, dense) = (apply(&iteration.gain, &input), apply(&dense, &input));
            for (r, d) in residual.iter().zip(&dense) {
                assert!((r - d).abs() <= 1e-13 * d.abs().max(1.0), "{r} vs {d}");
            }
            if iteration.update.predictor {
                // S a = f - C x~ - B_e v~, S = M + gamma dt B_e + beta dt^2 C.
                let (m, k) = (square(&mass, n), square(&stiffness, n));
                let b_e = square(&damping, n) + system.k0_half().unwrap();
                let s = &m + &b_e * faer::Scale(0.5 * 0.05) + &k * faer::Scale(0.25 * 0.05 * 0.05);
                let column = |v: &[f64]| Mat::from_fn(v.len(), 1, |i, _| v[i]);
                let (f, x, v) = (&input[..n], &input[n..2 * n], &input[2 * n..]);
                let balance =
                    &s * column(&residual) + &k * column(x) + &b_e * column(v) - column(f);
                for i in 0..n {
                    assert!(balance[(i, 0)].abs() < 1e-12 * 20.0, "{balance:?}");
                }
            }
            // Four runs a lane each, each bitwise alone, on every vector path.
            let runs: [Vec<f64>; 4] = std::array::from_fn(|l| {
                input
                    .iter()
                    .map(|x| x * (1.0 + l as f64) - l as f64)
                    .collect()
            });
            assert_same_bits_on_every_path("the residual gain across lanes", || {
                let mut lanes: Vec<Lanes<4>> = (0..input.len())
                    .map(|k| Lanes::new(std::array::from_fn(|l| runs[l][k])))
                    .collect();
                let mut a = vec![Lanes::<4>::ZERO; n];
                crate::simd::widest(|_| iteration.gain.apply_across(&mut lanes, &mut a));
                for (l, run) in runs.iter().enumerate() {
                    let alone = apply(&iteration.gain, run);
                    for (lanes, alone) in a.iter().zip(&alone) {
                        assert_eq!(lanes.0[l].to_bits(), alone.to_bits(), "lane {l}");
                    }
                }
                a.iter().flat_map(|a| a.0).collect()
            });
        }
    }

    #[test]
    fn a_dense_stiffness_keeps_the_dense_gain() {
        let [mass, damping, _, kernel] = chain_data(12);
        let stiffness: Vec<f64> = (0..144)
            .map(|k| if k % 13 == 0 { 20.0 } else { 0.1 })
            .collect();
        let radiation = one_lag(kernel);
        let system = system(&mass, &damping, &stiffness, &radiation);
        let scheme = Scheme::newmark(0.25, 0.5).unwrap().implicit().unwrap();
        let iteration = Iteration::new(&system, scheme).unwrap();
        assert!(matches!(iteration.gain, Gain::Dense(_)));
    }
}
