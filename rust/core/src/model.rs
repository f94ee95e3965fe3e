//! A validated linear model: system matrices, kernel, scheme and output
//! matrices, shared by single runs ([`crate::Simulation`]) and seed campaigns
//! ([`crate::campaign`]).

use crate::array::ArrayView;
use crate::error::{Error, Result};
use crate::memory::StateSpaceView;
use crate::scheme::Scheme;
use crate::simd::Lanes;
use crate::sparse::SparseLanes;
use crate::stepper::System;

/// The parts of a run that do not depend on its forcing, as borrowed row-major arrays.
#[derive(Debug, Clone, Copy)]
pub struct ModelInputs<'a> {
    /// `M + A_inf`, `(n, n)`.
    pub mass: ArrayView<'a>,
    /// `C`, `(n, n)`.
    pub stiffness: ArrayView<'a>,
    /// Time step (s), > 0.
    pub dt: f64,
    /// `B`, `(n, n)`; zero when absent.
    pub damping: Option<ArrayView<'a>>,
    /// `K`, `(n_lags, n, n)` with `n_lags >= 2`, sampled at `dt` from t = 0.
    pub kernel: Option<ArrayView<'a>>,
    /// Output matrices of `y = D x + E v`, `(n_out, n)` each; either may be absent.
    pub output_displacement: Option<ArrayView<'a>>,
    pub output_velocity: Option<ArrayView<'a>>,
    /// The time-integration scheme.
    pub scheme: Scheme,
    /// The memory convolution's evaluation (`0`: chosen from the memory length,
    /// FFT over the far lags of long memories; `b >= 1`: the blocked direct sum
    /// in blocks of `b` steps, `1` being one kernel pass per step).
    pub memory_block: usize,
    /// `[A (q, q), B (q, n), C (n, q)]` of a state-space fit of the memory
    /// (`C A^(k-1) B ~ dt K_k`) used instead of the convolution; needs `kernel`
    /// for `K_0`.
    pub state_space: Option<[ArrayView<'a>; 3]>,
}

/// [`ModelInputs`] checked: every shape, value and parameter.
#[derive(Debug, Clone)]
pub struct Model<'a> {
    pub n: usize,
    pub n_outputs: usize,
    pub dt: f64,
    pub scheme: Scheme,
    memory_block: usize,
    state_space: Option<StateSpaceView<'a>>,
    mass: &'a [f64],
    stiffness: &'a [f64],
    damping: Vec<f64>,
    kernel: Option<(&'a [f64], usize)>,
    /// `D` and `E` of `y = D x + E v`, by their nonzeros.
    output_displacement: Option<SparseLanes>,
    output_velocity: Option<SparseLanes>,
}

impl<'a> Model<'a> {
    /// Checks every input and names the first bad one.
    pub fn new(inputs: &ModelInputs<'a>) -> Result<Self> {
        let mass = inputs.mass;
        if mass.shape.len() != 2 || mass.shape[0] != mass.shape[1] || mass.shape[0] == 0 {
            return Err(Error::Shape {
                argument: "mass",
                expected: "(n, n) with n >= 1".into(),
                found: mass.shape.to_vec(),
            });
        }
        let n = mass.shape[0];
        let nn = format!("({n}, {n})");
        let square = [Some(n), Some(n)];
        mass.check("mass", &square, &nn)?;
        inputs.stiffness.check("stiffness", &square, &nn)?;
        if !(inputs.dt.is_finite() && inputs.dt > 0.0) {
            return Err(Error::Parameter {
                argument: "dt",
                expected: "finite and > 0 (s)",
                value: inputs.dt,
            });
        }
        let damping = match inputs.damping {
            Some(b) => {
                b.check("damping", &square, &nn)?;
                b.data.to_vec()
            }
            None => vec![0.0; n * n],
        };
        let kernel = match inputs.kernel {
            Some(k) => {
                let description = format!("(n_lags, {n}, {n}) with n_lags >= 2");
                k.check("kernel", &[None, Some(n), Some(n)], &description)?;
                if k.shape[0] < 2 {
                    return Err(Error::Shape {
                        argument: "kernel",
                        expected: description,
                        found: k.shape.to_vec(),
                    });
                }
                Some((k.data, k.shape[0]))
            }
            None => None,
        };
        let mut n_outputs = None;
        let mut output_matrix =
            |view: Option<ArrayView<'a>>, name: &'static str| -> Result<Option<SparseLanes>> {
                let Some(d) = view else { return Ok(None) };
                let rows = *n_outputs.get_or_insert(d.shape.first().copied().unwrap_or(0));
                d.check(
                    name,
                    &[Some(rows), Some(n)],
                    &format!("(n_outputs, {n}), n_outputs the same for both output matrices"),
                )?;
                Ok(Some(SparseLanes::new(d.data, n)))
            };
        let state_space = match inputs.state_space {
            None => None,
            Some([a, b, c]) => {
                if kernel.is_none() {
                    return Err(Error::Shape {
                        argument: "kernel",
                        expected: "given with state_space (it supplies K_0)".into(),
                        found: vec![],
                    });
                }
                let q = a.shape.first().copied().unwrap_or(0);
                a.check("state_space_a", &[Some(q), Some(q)], "(q, q)")?;
                b.check("state_space_b", &[Some(q), Some(n)], &format!("({q}, {n})"))?;
                c.check("state_space_c", &[Some(n), Some(q)], &format!("({n}, {q})"))?;
                Some(StateSpaceView {
                    a: a.data,
                    b: b.data,
                    c: c.data,
                    states: q,
                })
            }
        };
        let output_displacement = output_matrix(inputs.output_displacement, "output_displacement")?;
        let output_velocity = output_matrix(inputs.output_velocity, "output_velocity")?;
        Ok(Self {
            n,
            n_outputs: n_outputs.unwrap_or(0),
            dt: inputs.dt,
            scheme: inputs.scheme,
            memory_block: inputs.memory_block,
            state_space,
            mass: mass.data,
            stiffness: inputs.stiffness.data,
            damping,
            kernel,
            output_displacement,
            output_velocity,
        })
    }

    /// The matrices as the stepper takes them.
    pub fn system(&self) -> System<'_> {
        System {
            n: self.n,
            mass: self.mass,
            damping: &self.damping,
            stiffness: self.stiffness,
            kernel: self.kernel,
            memory_block: self.memory_block,
            state_space: self.state_space,
            dt: self.dt,
        }
    }

    /// `y = D x + E v` into `y` (`n_outputs` long): each `y_i` sums the
    /// nonzero terms of `D`'s row in column order, then those of `E`'s.
    pub fn output(&self, x: &[f64], v: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for (matrix, state) in [(&self.output_displacement, x), (&self.output_velocity, v)] {
            if let Some(m) = matrix {
                m.add_product(state, y);
            }
        }
    }

    /// [`Model::output`] of several states at once, a state a lane, each lane
    /// bitwise [`Model::output`] of its own. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn output_across<const W: usize>(
        &self,
        x: &[Lanes<W>],
        v: &[Lanes<W>],
        y: &mut [Lanes<W>],
    ) {
        y.fill(Lanes::ZERO);
        for (matrix, state) in [(&self.output_displacement, x), (&self.output_velocity, v)] {
            if let Some(m) = matrix {
                m.add_product_across(state, y);
            }
        }
    }
}
