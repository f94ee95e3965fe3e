//! The memory integral's history as a discrete state-space model fitted to the
//! kernel (see `vlfs.hydro.statespace`): `h_{n+1} = C z_n`,
//! `z_n = A z_{n-1} + B v_n`, with `C A^(k-1) B ~ dt K_k`.
//!
//! A fit is usually block-diagonal (one realisation per kernel entry or DOF
//! group, often in modal form with 1 x 1 and 2 x 2 blocks), so `A` is split
//! into the connected components of its nonzero pattern and each block keeps
//! only the inputs its rows of `B` read and the outputs its columns of `C`
//! feed. Blocks of one or two states with one input and one output (the modal
//! form of a per-entry fit) are stepped together, [`LANES`] at a time in the
//! widest SIMD the processor has; others on their own. A step costs the
//! nonzeros of the blocks, whatever the memory length.

use crate::simd::{LANES, Lanes};

/// Borrowed matrices of a state-space fit: `a` (q x q), `b` (q x n), `c` (n x q), row-major.
#[derive(Debug, Clone, Copy)]
pub struct StateSpaceView<'a> {
    pub a: &'a [f64],
    pub b: &'a [f64],
    pub c: &'a [f64],
    pub states: usize,
}

/// One diagonal block of `A` with its rows of `B` and columns of `C`, dense.
#[derive(Debug, Clone)]
struct Block {
    states: usize,
    a: Vec<f64>,
    inputs: Vec<usize>,
    b: Vec<f64>,
    outputs: Vec<usize>,
    c: Vec<f64>,
    z: Vec<f64>,
    next: Vec<f64>,
}

impl Block {
    fn new(fit: &StateSpaceView<'_>, n: usize, rows: &[usize]) -> Self {
        let q = fit.states;
        let inputs: Vec<usize> = (0..n)
            .filter(|&j| rows.iter().any(|&r| fit.b[r * n + j] != 0.0))
            .collect();
        let outputs: Vec<usize> = (0..n)
            .filter(|&i| rows.iter().any(|&r| fit.c[i * q + r] != 0.0))
            .collect();
        let pick = |m: &[f64], stride: usize, is: &[usize], js: &[usize]| -> Vec<f64> {
            is.iter()
                .flat_map(|&i| js.iter().map(move |&j| m[i * stride + j]))
                .collect()
        };
        Self {
            states: rows.len(),
            a: pick(fit.a, q, rows, rows),
            b: pick(fit.b, n, rows, &inputs),
            c: pick(fit.c, q, &outputs, rows),
            inputs,
            outputs,
            z: vec![0.0; rows.len()],
            next: vec![0.0; rows.len()],
        }
    }

    fn push(&mut self, v: &[f64]) {
        let (q, m) = (self.states, self.inputs.len());
        for r in 0..q {
            let from_state: f64 = self.a[r * q..(r + 1) * q]
                .iter()
                .zip(&self.z)
                .map(|(a, z)| a * z)
                .sum();
            let from_input: f64 = self.b[r * m..(r + 1) * m]
                .iter()
                .zip(&self.inputs)
                .map(|(b, &j)| b * v[j])
                .sum();
            self.next[r] = from_state + from_input;
        }
        std::mem::swap(&mut self.z, &mut self.next);
    }

    fn add_history(&self, out: &mut [f64]) {
        let q = self.states;
        for (row, &i) in self.c.chunks_exact(q).zip(&self.outputs) {
            out[i] += row.iter().zip(&self.z).map(|(c, z)| c * z).sum::<f64>();
        }
    }
}

/// Connected components of the nonzero pattern of the `q x q` matrix `a`.
fn diagonal_blocks(a: &[f64], q: usize) -> Vec<Vec<usize>> {
    let mut block = vec![usize::MAX; q];
    let mut blocks = Vec::new();
    for start in 0..q {
        if block[start] != usize::MAX {
            continue;
        }
        let id = blocks.len();
        let mut members = vec![start];
        block[start] = id;
        let mut next = 0;
        while next < members.len() {
            let r = members[next];
            next += 1;
            for s in 0..q {
                if block[s] == usize::MAX && (a[r * q + s] != 0.0 || a[s * q + r] != 0.0) {
                    block[s] = id;
                    members.push(s);
                }
            }
        }
        members.sort_unstable();
        blocks.push(members);
    }
    blocks
}

/// A block of at most two states with one input and one output:
/// `z <- [[a11, a12], [a21, a22]] z + [b1, b2] v_input`, `h_output += c1 z1 + c2 z2`
/// (a one-state block has zeros for its second state).
#[derive(Debug, Clone, Copy)]
struct Mode {
    /// `[a11, a12, a21, a22, b1, b2, c1, c2]`.
    coefficients: [f64; 8],
    input: usize,
    output: usize,
}

impl Mode {
    /// `block` as a mode, if it has this shape.
    fn of(block: &Block) -> Option<Self> {
        let q = block.states;
        if q > 2 || block.inputs.len() != 1 || block.outputs.len() != 1 {
            return None;
        }
        let at = |m: &[f64], i: usize| if i < m.len() { m[i] } else { 0.0 };
        let a = if q == 2 {
            [block.a[0], block.a[1], block.a[2], block.a[3]]
        } else {
            [block.a[0], 0.0, 0.0, 0.0]
        };
        Some(Self {
            coefficients: [
                a[0],
                a[1],
                a[2],
                a[3],
                block.b[0],
                at(&block.b, 1),
                block.c[0],
                at(&block.c, 1),
            ],
            input: block.inputs[0],
            output: block.outputs[0],
        })
    }
}

/// The modes stepped [`LANES`] at a time. Modes with the same input and output
/// form a channel; the channels, most modes first, are dealt into groups of
/// [`LANES`], one a lane, and a group stores its channels' modes row by row
/// (a channel short of modes padded with zero ones, which stay zero). A row is
/// then one vector operation per coefficient, the input is one gathered
/// vector per group, and each lane sums its channel's history in a register
/// while the states are updated; only the channel sums are scattered to the
/// outputs. A step reads the coefficients once, in order.
#[derive(Debug, Clone, Default)]
struct Modes {
    /// Per group: its number of rows (the modes of its first channel).
    rows: Vec<usize>,
    /// Per group and row, lane-wise: `[a11, a12, a21, a22, b1, b2, c1, c2]`.
    coefficients: Vec<[Lanes; 8]>,
    /// Per group and row, lane-wise: `[z1, z2]`.
    state: Vec<[Lanes; 2]>,
    /// Per lane (channel): input and output (zero on the padding lanes).
    input: Vec<usize>,
    output: Vec<usize>,
    /// Number of modes, and of channels (lanes past it are padding).
    count: usize,
    channels: usize,
    /// Per lane: the channel's `sum c1 z1 + c2 z2` after the last push.
    history: Vec<f64>,
}

impl Modes {
    fn new(modes: &[Mode]) -> Self {
        let mut channels: Vec<Vec<&Mode>> = Vec::new();
        for mode in modes {
            let same = |c: &Vec<&Mode>| c[0].input == mode.input && c[0].output == mode.output;
            match channels.iter_mut().find(|c| same(c)) {
                Some(channel) => channel.push(mode),
                None => channels.push(vec![mode]),
            }
        }
        channels.sort_by_key(|c| std::cmp::Reverse(c.len())); // stable: ties keep their order
        let mut layout = Self {
            count: modes.len(),
            channels: channels.len(),
            ..Self::default()
        };
        for group in channels.chunks(LANES) {
            let rows = group[0].len();
            layout.rows.push(rows);
            for r in 0..rows {
                let mut row = [Lanes::ZERO; 8];
                for (l, channel) in group.iter().enumerate() {
                    if let Some(mode) = channel.get(r) {
                        for (k, &value) in mode.coefficients.iter().enumerate() {
                            row[k].0[l] = value;
                        }
                    }
                }
                layout.coefficients.push(row);
                layout.state.push([Lanes::ZERO; 2]);
            }
            for l in 0..LANES {
                let (input, output) = group.get(l).map_or((0, 0), |c| (c[0].input, c[0].output));
                layout.input.push(input);
                layout.output.push(output);
            }
        }
        layout.history = vec![0.0; layout.input.len()];
        layout
    }

    /// `z <- A z + B v`, and each channel's history from the new states.
    fn push(&mut self, v: &[f64]) {
        let Self {
            rows,
            coefficients,
            state,
            input,
            history,
            ..
        } = self;
        crate::simd::widest(
            #[inline(always)]
            || {
                let mut at = 0;
                for ((&rows, input), history) in rows
                    .iter()
                    .zip(input.chunks_exact(LANES))
                    .zip(history.chunks_exact_mut(LANES))
                {
                    let u = Lanes(std::array::from_fn(|l| v[input[l]]));
                    let mut sum = Lanes::ZERO;
                    for (&row, z) in coefficients[at..at + rows]
                        .iter()
                        .zip(&mut state[at..at + rows])
                    {
                        let [a11, a12, a21, a22, b1, b2, c1, c2] = row;
                        let [x1, x2] = *z;
                        let z1 = a11 * x1 + a12 * x2 + b1 * u;
                        let z2 = a21 * x1 + a22 * x2 + b2 * u;
                        sum = sum + (c1 * z1 + c2 * z2);
                        *z = [z1, z2];
                    }
                    history.copy_from_slice(&sum.0);
                    at += rows;
                }
            },
        );
    }

    fn add_history(&self, out: &mut [f64]) {
        let lanes = self.history.iter().zip(&self.output).take(self.channels);
        for (&h, &i) in lanes {
            out[i] += h;
        }
    }
}

#[derive(Debug, Clone)]
pub struct StateSpaceMemory {
    k0: Vec<f64>,
    modes: Modes,
    blocks: Vec<Block>,
}

impl StateSpaceMemory {
    /// From `fit` (`A`, `B`, `C` row-major), `k0` the kernel at t = 0 (row-major
    /// n x n, for the implicit current-step term); starts from `v0`.
    pub fn new(fit: StateSpaceView<'_>, k0: &[f64], dt: f64, v0: &[f64]) -> Self {
        let n = v0.len();
        let mut modes = Vec::new();
        let blocks = diagonal_blocks(fit.a, fit.states)
            .iter()
            .map(|rows| Block::new(&fit, n, rows))
            .filter(|block| match Mode::of(block) {
                Some(mode) => {
                    modes.push(mode);
                    false
                }
                None => true,
            })
            .collect();
        let mut memory = Self {
            k0: k0.iter().map(|&s| dt * s).collect(),
            modes: Modes::new(&modes),
            blocks,
        };
        // v_0 is the integral's lower end: the trapezoid's half weight, always.
        let half: Vec<f64> = v0.iter().map(|v| 0.5 * v).collect();
        memory.push(&half);
        memory
    }

    /// Number of one- or two-state single-input single-output blocks stepped
    /// together, and the sizes of the other diagonal blocks of `A`.
    pub fn block_sizes(&self) -> (usize, Vec<usize>) {
        (
            self.modes.count,
            self.blocks.iter().map(|b| b.states).collect(),
        )
    }

    /// `dt K_0`, row-major.
    pub fn k0_dt(&self) -> &[f64] {
        &self.k0
    }

    /// `z <- A z + B v`.
    pub fn push(&mut self, v: &[f64]) {
        self.modes.push(v);
        self.blocks.iter_mut().for_each(|b| b.push(v));
    }

    /// `out = C z`.
    pub fn history(&mut self, out: &mut [f64]) {
        out.fill(0.0);
        self.modes.add_history(out);
        self.blocks.iter().for_each(|b| b.add_history(out));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_diagonal_fit_is_split_and_gives_the_dense_products() {
        // Two blocks: states {0, 2} (coupled through a[2][0]) and {1}. With the
        // first `b`, {0, 2} reads both inputs and is stepped on its own; with the
        // second, it has one input and one output and joins {1} among the modes.
        let a = [0.9, 0.0, 0.0, 0.0, 0.5, 0.0, 0.1, 0.0, 0.8];
        let c = [1.0, 0.0, -1.0, 0.0, 3.0, 0.0];
        for (b, split) in [
            ([1.0, 0.0, 0.0, 2.0, 0.5, 0.7], (1, vec![2])),
            ([1.0, 0.0, 0.0, 2.0, 0.5, 0.0], (2, vec![])),
        ] {
            let fit = StateSpaceView {
                a: &a,
                b: &b,
                c: &c,
                states: 3,
            };
            let mut memory = StateSpaceMemory::new(fit, &[0.0; 4], 0.1, &[0.0, 0.0]);
            assert_eq!(memory.block_sizes(), split);
            let mut z = [0.0; 3];
            for step in 0..20 {
                let v = [(step as f64).sin(), (0.3 * step as f64).cos()];
                memory.push(&v);
                let mut next = [0.0; 3];
                for r in 0..3 {
                    next[r] = (0..3).map(|s| a[r * 3 + s] * z[s]).sum::<f64>()
                        + (0..2).map(|j| b[r * 2 + j] * v[j]).sum::<f64>();
                }
                z = next;
                let mut got = [0.0; 2];
                memory.history(&mut got);
                for i in 0..2 {
                    let want: f64 = (0..3).map(|s| c[i * 3 + s] * z[s]).sum();
                    assert!((got[i] - want).abs() <= 1e-14 * (1.0 + want.abs()));
                }
            }
        }
    }

    #[test]
    fn modes_in_lane_groups_give_the_dense_products() {
        // 13 channels (two groups of eight lanes) of 1 to 6 modes, one- and
        // two-state, on 4 inputs and outputs, dealt in no particular order.
        let n = 4;
        let mut blocks: Vec<(usize, usize, Vec<f64>)> = Vec::new(); // (input, output, 2 x 2 a)
        for channel in 0..13 {
            for mode in 0..1 + (channel * 5) % 6 {
                let r = 0.9 - 0.01 * (channel + mode) as f64;
                let t = 0.1 + 0.05 * mode as f64;
                let a = if (channel + mode) % 3 == 0 {
                    vec![r]
                } else {
                    vec![r * t.cos(), -r * t.sin(), r * t.sin(), r * t.cos()]
                };
                blocks.push((channel % n, (channel / n) % n, a));
            }
        }
        blocks.reverse();
        let q: usize = blocks
            .iter()
            .map(|(_, _, a)| if a.len() == 1 { 1 } else { 2 })
            .sum();
        let (mut a, mut b, mut c) = (vec![0.0; q * q], vec![0.0; q * n], vec![0.0; n * q]);
        let mut at = 0;
        for (k, (input, output, block)) in blocks.iter().enumerate() {
            let size = if block.len() == 1 { 1 } else { 2 };
            for r in 0..size {
                for s in 0..size {
                    a[(at + r) * q + at + s] = block[r * size + s];
                }
                b[(at + r) * n + input] = 1.0 + 0.1 * (k + r) as f64;
                c[output * q + at + r] = 2.0 - 0.3 * (k + 2 * r) as f64;
            }
            at += size;
        }
        let fit = StateSpaceView {
            a: &a,
            b: &b,
            c: &c,
            states: q,
        };
        let mut memory = StateSpaceMemory::new(fit, &vec![0.0; n * n], 0.1, &vec![0.0; n]);
        assert_eq!(memory.block_sizes(), (blocks.len(), vec![]));
        let mut z = vec![0.0; q];
        for step in 0..50 {
            let v: Vec<f64> = (0..n)
                .map(|j| (0.7 * step as f64 + j as f64).sin())
                .collect();
            memory.push(&v);
            z = (0..q)
                .map(|r| {
                    (0..q).map(|s| a[r * q + s] * z[s]).sum::<f64>()
                        + (0..n).map(|j| b[r * n + j] * v[j]).sum::<f64>()
                })
                .collect();
            let mut got = vec![0.0; n];
            memory.history(&mut got);
            for i in 0..n {
                let want: f64 = (0..q).map(|s| c[i * q + s] * z[s]).sum();
                let scale: f64 = (0..q).map(|s| (c[i * q + s] * z[s]).abs()).sum();
                assert!(
                    (got[i] - want).abs() <= 1e-14 * scale,
                    "step {step}, output {i}"
                );
            }
        }
    }
}
