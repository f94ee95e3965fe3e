//! A seed's wave force `sum_j Re{c_j exp(i w_j t)}` (see [`crate::campaign`]),
//! evaluated [`AHEAD`] steps at a time: it does not depend on the motion, so
//! the amplitudes (`2 n_c n` numbers, 24 kB for 50 components on 30 DOF) are
//! read once for [`AHEAD`] steps, and the sums for [`AHEAD`] steps and up to
//! 32 DOF stay in registers. Each DOF's sum runs over the components in order,
//! `f += re_j cos_j - im_j sin_j` from zero, the same in every vector extension.

use crate::campaign::Harmonics;
use crate::simd::{LANES, Lanes};

/// Steps evaluated together.
const AHEAD: usize = 4;

/// Lane arrays of DOF summed together in registers.
const CHUNK: usize = 4;

/// `cos(w_j t)` and `sin(w_j t)` at `t = step dt`, advanced step by step by a
/// rotation through `w_j dt` and computed afresh every [`Phasors::EXACT_EVERY`]
/// steps, so the rotations' round-off (about 1e-16 each) stays below ~1e-13.
/// Costs 4 multiply-adds per component per step instead of a `sin_cos`.
struct Phasors {
    omega: Vec<f64>,
    dt: f64,
    step: usize,
    cos: Vec<f64>,
    sin: Vec<f64>,
    turn_cos: Vec<f64>,
    turn_sin: Vec<f64>,
}

impl Phasors {
    const EXACT_EVERY: usize = 256;

    fn new(omega: &[f64], dt: f64) -> Self {
        let (turn_sin, turn_cos) = omega.iter().map(|w| (w * dt).sin_cos()).unzip();
        Self {
            omega: omega.to_vec(),
            dt,
            step: 0,
            cos: vec![1.0; omega.len()],
            sin: vec![0.0; omega.len()],
            turn_cos,
            turn_sin,
        }
    }

    /// Moves to `step`: by one rotation from the step before, afresh otherwise
    /// (and every [`Phasors::EXACT_EVERY`] steps).
    fn advance_to(&mut self, step: usize) {
        if step == self.step {
            return;
        }
        let consecutive = step == self.step + 1;
        self.step = step;
        if !consecutive || step.is_multiple_of(Self::EXACT_EVERY) {
            let t = step as f64 * self.dt;
            for ((c, s), w) in self.cos.iter_mut().zip(&mut self.sin).zip(&self.omega) {
                (*s, *c) = (w * t).sin_cos();
            }
        } else {
            let turns = self.turn_cos.iter().zip(&self.turn_sin);
            for ((c, s), (tc, ts)) in self.cos.iter_mut().zip(&mut self.sin).zip(turns) {
                (*c, *s) = (*c * tc - *s * ts, *s * tc + *c * ts);
            }
        }
    }
}

/// The force of a seed's harmonics at the steps `first..first + AHEAD`.
pub(crate) struct WaveForce {
    n: usize,
    /// Lane arrays of DOF: `n` rounded up to a multiple of [`LANES`].
    blocks: usize,
    /// Chunk by chunk of [`CHUNK`] (the last maybe fewer) lane arrays of DOF,
    /// component by component, the real then the imaginary parts: the chunk
    /// from lane array `first` is `amplitudes[2 n_c first..2 n_c (first + width)]`.
    amplitudes: Vec<Lanes>,
    phasors: Phasors,
    /// Per component, `cos(w_j t)` and `sin(w_j t)` at the block's steps.
    cos: Vec<[f64; AHEAD]>,
    sin: Vec<[f64; AHEAD]>,
    /// The block's forces, `blocks * LANES` a step.
    forces: Vec<f64>,
    first: Option<usize>,
}

impl WaveForce {
    /// For a system of `n` DOF stepped at `dt` (s).
    pub(crate) fn new(harmonics: &Harmonics<'_>, n: usize, dt: f64) -> Self {
        let n_c = harmonics.omega.len();
        let blocks = n.div_ceil(LANES);
        let mut amplitudes = vec![Lanes::ZERO; 2 * blocks * n_c];
        for first in (0..blocks).step_by(CHUNK) {
            let width = CHUNK.min(blocks - first);
            for j in 0..n_c {
                for (part, values) in [harmonics.real, harmonics.imag].iter().enumerate() {
                    for i in first * LANES..n.min((first + width) * LANES) {
                        let at = 2 * n_c * first + (2 * j + part) * width + i / LANES - first;
                        amplitudes[at].0[i % LANES] = values[j * n + i];
                    }
                }
            }
        }
        Self {
            n,
            blocks,
            amplitudes,
            phasors: Phasors::new(harmonics.omega, dt),
            cos: vec![[0.0; AHEAD]; n_c],
            sin: vec![[0.0; AHEAD]; n_c],
            forces: vec![0.0; AHEAD * blocks * LANES],
            first: None,
        }
    }

    /// The force (N per DOF) at `step`; the steps after it come cheaper in order.
    /// A step reached in order (by rotation) and the same step reached by a jump
    /// (computed afresh) can differ in the last bits (1e-13 at most): results are
    /// bitwise reproducible for the same sequence of calls, which a seed's run
    /// always makes.
    pub(crate) fn at(&mut self, step: usize) -> &[f64] {
        let k = match self.first {
            Some(first) if (first..first + AHEAD).contains(&step) => step - first,
            _ => {
                self.evaluate(step);
                0
            }
        };
        let width = self.blocks * LANES;
        &self.forces[k * width..k * width + self.n]
    }

    /// The block of steps from `first`.
    fn evaluate(&mut self, first: usize) {
        self.first = Some(first);
        crate::simd::widest(
            #[inline(always)]
            || {
                for k in 0..AHEAD {
                    self.phasors.advance_to(first + k);
                    let now = self.phasors.cos.iter().zip(&self.phasors.sin);
                    for ((c, s), (&cos, &sin)) in self.cos.iter_mut().zip(&mut self.sin).zip(now) {
                        (c[k], s[k]) = (cos, sin);
                    }
                }
                for start in (0..self.blocks).step_by(CHUNK) {
                    match self.blocks - start {
                        1 => self.chunk::<1>(start),
                        2 => self.chunk::<2>(start),
                        3 => self.chunk::<3>(start),
                        _ => self.chunk::<CHUNK>(start),
                    }
                }
            },
        );
    }

    /// DOF `first * LANES..(first + B) * LANES` of the block's forces.
    #[inline(always)]
    fn chunk<const B: usize>(&mut self, first: usize) {
        let n_c = self.cos.len();
        let chunk = &self.amplitudes[2 * n_c * first..2 * n_c * (first + B)];
        let (parts, _) = chunk.as_chunks::<B>();
        let mut sums = [[Lanes::ZERO; B]; AHEAD];
        for ((parts, cos), sin) in parts.chunks_exact(2).zip(&self.cos).zip(&self.sin) {
            let (re, im) = (&parts[0], &parts[1]);
            for k in 0..AHEAD {
                let (cos, sin) = (Lanes::splat(cos[k]), Lanes::splat(sin[k]));
                for b in 0..B {
                    sums[k][b] = sums[k][b] + (re[b] * cos - im[b] * sin);
                }
            }
        }
        let width = self.blocks * LANES;
        for (k, sum) in sums.iter().enumerate() {
            let row = &mut self.forces[k * width + first * LANES..][..B * LANES];
            for (out, s) in row.chunks_exact_mut(LANES).zip(sum) {
                out.copy_from_slice(&s.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_phasors_stay_on_the_exact_ones() {
        // w dt and w t exact in binary, so the reference sin_cos(w t) is exact to
        // its last bit and the bound measures the rotations alone: 255 of them at
        // a few ulp each (without re-anchoring the error would grow ~400-fold).
        let omega = [0.5, 1.25, 3.0, 4.75];
        let dt = 0.0625;
        let mut phasors = Phasors::new(&omega, dt);
        let mut worst: f64 = 0.0;
        for step in 0..100_000 {
            phasors.advance_to(step);
            for (j, w) in omega.iter().enumerate() {
                let (s, c) = (w * step as f64 * dt).sin_cos();
                worst = worst.max((phasors.cos[j] - c).abs().max((phasors.sin[j] - s).abs()));
            }
        }
        let bound = 256.0 * 4.0 * f64::EPSILON;
        assert!(worst < bound, "largest departure {worst:e} > {bound:e}");
        // A step that is not the next one is computed afresh.
        phasors.advance_to(12_345);
        let (s, c) = (omega[1] * 12_345.0 * dt).sin_cos();
        assert_eq!((phasors.sin[1], phasors.cos[1]), (s, c));
    }

    #[test]
    fn blocks_of_steps_give_the_sums_in_order() {
        // 37 DOF (five lane arrays: a chunk of four and one), 9 components;
        // every step of a run and a jump back, bitwise against the plain sum.
        let (n, n_c, dt) = (37, 9, 0.05);
        let omega: Vec<f64> = (0..n_c).map(|j| 0.3 + 0.17 * j as f64).collect();
        let real: Vec<f64> = (0..n_c * n)
            .map(|k| (k as f64 * 0.37).sin() * 1e6)
            .collect();
        let imag: Vec<f64> = (0..n_c * n)
            .map(|k| (k as f64 * 0.91).cos() * 1e6)
            .collect();
        let harmonics = Harmonics {
            omega: &omega,
            real: &real,
            imag: &imag,
        };
        let mut waves = WaveForce::new(&harmonics, n, dt);
        let mut phasors = Phasors::new(&omega, dt);
        for step in (0..300).chain([7, 8, 1000, 1001]) {
            phasors.advance_to(step);
            let got = waves.at(step);
            for i in 0..n {
                let mut want = 0.0;
                for j in 0..n_c {
                    want += real[j * n + i] * phasors.cos[j] - imag[j * n + i] * phasors.sin[j];
                }
                assert_eq!(got[i], want, "step {step}, DOF {i}");
            }
        }
    }
}

#[cfg(test)]
mod shape_tests {
    use super::*;

    #[test]
    fn every_width_and_component_count_matches_the_plain_sum() {
        for n in [1usize, 7, 8, 9, 16, 24, 31, 32, 33, 40, 64, 65, 70] {
            for n_c in [0usize, 1, 2, 5] {
                let dt = 0.07;
                let omega: Vec<f64> = (0..n_c).map(|j| 0.3 + 0.17 * j as f64).collect();
                let real: Vec<f64> = (0..n_c * n).map(|k| (k as f64 * 0.37).sin()).collect();
                let imag: Vec<f64> = (0..n_c * n).map(|k| (k as f64 * 0.91).cos()).collect();
                let h = Harmonics {
                    omega: &omega,
                    real: &real,
                    imag: &imag,
                };
                let mut waves = WaveForce::new(&h, n, dt);
                let mut phasors = Phasors::new(&omega, dt);
                for step in (0..531).chain([3, 2, 1, 0, 900, 899, 901, 902, 903, 904]) {
                    phasors.advance_to(step);
                    let got = waves.at(step).to_vec();
                    assert_eq!(got.len(), n);
                    for i in 0..n {
                        let mut want = 0.0;
                        for j in 0..n_c {
                            want +=
                                real[j * n + i] * phasors.cos[j] - imag[j * n + i] * phasors.sin[j];
                        }
                        if step < 531 {
                            assert_eq!(got[i], want, "n {n} n_c {n_c} step {step} dof {i}");
                        } else {
                            assert!((got[i] - want).abs() < 1e-12, "n {n} step {step}");
                        }
                    }
                }
            }
        }
    }
}
