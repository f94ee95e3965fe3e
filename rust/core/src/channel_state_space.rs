//! The state-space memory of a single run ([`crate::Simulation`]), its
//! channels across the lanes: the channels (see [`crate::state_space`]) are
//! stepped one a lane in groups of [`LANES`], one step at a time, each lane
//! summing its channel's history. A step costs about 3.5 multiply-adds a
//! state, whatever the memory length. The seeds of a campaign step the same
//! modes in passes of several steps ([`crate::state_space::SeedStateSpace`]),
//! the same to round-off (which a run of the paper's example amplifies to a
//! relative 1e-9 of its loads; the stored regression results of single runs
//! are this arithmetic's, to 1e-12).

use crate::simd::{LANES, Lanes};
use crate::state_space::{ModalFit, Mode, ROTATION, channels};

/// The modes stepped [`LANES`] at a time: the channels, most modes first, are
/// dealt into groups of [`LANES`], one a lane, and a group stores its
/// channels' modes row by row (a channel short of modes padded with zero
/// ones, which stay zero). A row is then one vector operation per
/// coefficient, the input is one gathered vector per group, and each lane
/// sums its channel's history in a register while the states are updated;
/// only the channel sums are scattered to the outputs. A step reads the
/// coefficients once, in order.
#[derive(Debug, Clone)]
struct Groups {
    /// Per group: its number of rows (the modes of its first channel).
    rows: Vec<usize>,
    /// Per group and row, lane-wise.
    coefficients: Vec<[Lanes; ROTATION]>,
    /// Per group and row, lane-wise: `[z1, z2]`.
    state: Vec<[Lanes; 2]>,
    /// Per lane (channel): input and output (zero on the padding lanes).
    input: Vec<usize>,
    output: Vec<usize>,
    /// Number of channels (lanes past it are padding).
    channels: usize,
    /// Per lane: the channel's `sum c1 z1 + c2 z2` after the last push.
    history: Vec<f64>,
}

impl Groups {
    fn new(modes: &[Mode]) -> Self {
        let channels = channels(modes);
        let mut groups = Self {
            rows: Vec::new(),
            coefficients: Vec::new(),
            state: Vec::new(),
            input: Vec::new(),
            output: Vec::new(),
            channels: channels.len(),
            history: Vec::new(),
        };
        for group in channels.chunks(LANES) {
            let rows = group[0].modes.len();
            groups.rows.push(rows);
            for r in 0..rows {
                let mut row = [Lanes::ZERO; ROTATION];
                for (l, channel) in group.iter().enumerate() {
                    if let Some(mode) = channel.modes.get(r) {
                        for (k, &value) in mode.iter().enumerate() {
                            row[k].0[l] = value;
                        }
                    }
                }
                groups.coefficients.push(row);
                groups.state.push([Lanes::ZERO; 2]);
            }
            for l in 0..LANES {
                let (input, output) = group.get(l).map_or((0, 0), |c| (c.input, c.output));
                groups.input.push(input);
                groups.output.push(output);
            }
        }
        groups.history = vec![0.0; groups.input.len()];
        groups
    }

    /// `z <- A z + e1 u` (`u` the inputs), and each channel's history from
    /// the new states. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    fn push(&mut self, v: &[f64]) {
        let mut at = 0;
        let lanes = self
            .input
            .chunks_exact(LANES)
            .zip(self.history.chunks_exact_mut(LANES));
        for (&rows, (input, history)) in self.rows.iter().zip(lanes) {
            let u = Lanes::new(std::array::from_fn(|l| v[input[l]]));
            let mut sum = Lanes::ZERO;
            let states = &mut self.state[at..at + rows];
            for (&[a11, a21, c1, c2], z) in self.coefficients[at..at + rows].iter().zip(states) {
                let [x1, x2] = *z;
                let (z1, z2) = (a11 * x1 - a21 * x2 + u, a21 * x1 + a11 * x2);
                sum = sum + (c1 * z1 + c2 * z2);
                *z = [z1, z2];
            }
            history.copy_from_slice(&sum.0);
            at += rows;
        }
    }

    fn add_history(&self, out: &mut [f64]) {
        let lanes = self.history.iter().zip(&self.output).take(self.channels);
        for (&h, &i) in lanes {
            out[i] += h;
        }
    }
}

/// The state-space memory of one run.
#[derive(Debug, Clone)]
pub(crate) struct StateSpaceMemory {
    modes: Groups,
}

impl StateSpaceMemory {
    /// From `fit` (the kernel's current-step term `dt K_0 / 2` is the
    /// stepper's), starting from `v0`.
    pub(crate) fn new(fit: &ModalFit, v0: &[f64]) -> Self {
        let mut memory = Self {
            modes: Groups::new(fit.modes()),
        };
        // v_0 is the integral's lower end: the trapezoid's half weight, always.
        let half: Vec<f64> = v0.iter().map(|v| 0.5 * v).collect();
        memory.push(&half);
        memory
    }

    /// `z <- A z + B v`.
    pub(crate) fn push(&mut self, v: &[f64]) {
        crate::simd::widest(
            #[inline(always)]
            || self.modes.push(v),
        );
    }

    /// `out = C z`.
    pub(crate) fn history(&mut self, out: &mut [f64]) {
        out.fill(0.0);
        self.modes.add_history(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state_space::SeedStateSpace;

    #[test]
    fn a_single_run_memory_is_a_seeds_to_round_off() {
        // 11 channels of 1 to 4 modes, real poles and damped rotations, on 3
        // DOFs (two groups of lanes), from a nonzero initial velocity.
        let n = 3;
        let mut modes = Vec::new();
        for channel in 0..11 {
            for m in 0..1 + channel % 4 {
                let (r, t) = (0.95 - 0.01 * m as f64, 0.2 + 0.1 * (channel + m) as f64);
                let im = if (channel + m) % 3 == 0 {
                    0.0
                } else {
                    r * t.sin()
                };
                modes.push(Mode {
                    re: r * t.cos(),
                    im,
                    residue: [1.0 + 0.1 * m as f64, if im == 0.0 { 0.0 } else { -0.4 }],
                    input: channel % n,
                    output: (channel * 2) % n,
                });
            }
        }
        let fit = ModalFit::new(n, modes).unwrap();
        let v0 = [0.3, -0.2, 0.5];
        let mut single = StateSpaceMemory::new(&fit, &v0);
        let half: Vec<Lanes<1>> = v0.iter().map(|&v| Lanes::new([0.5 * v])).collect();
        let mut seed = SeedStateSpace::<1>::new(&fit, &half);
        for step in 0..61 {
            let v: Vec<f64> = (0..n)
                .map(|j| (0.7 * step as f64 + j as f64).sin())
                .collect();
            single.push(&v);
            seed.push(&v.iter().map(|&v| Lanes::new([v])).collect::<Vec<_>>());
            let (mut got, mut want) = (vec![0.0; n], vec![Lanes::ZERO; n]);
            single.history(&mut got);
            seed.history(&mut want);
            for (got, want) in got.iter().zip(&want) {
                let want = want.0[0];
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                    "step {step}"
                );
            }
        }
    }
}
