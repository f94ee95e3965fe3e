//! The memory integral's history as a discrete state-space model fitted to the
//! kernel (see `vlfs.hydro.statespace`): `h_{n+1} = C z_n`,
//! `z_n = A z_{n-1} + B v_n`, with `C A^(k-1) B ~ dt K_k`.
//!
//! A fit is usually block-diagonal (one realisation per kernel entry or DOF
//! group, often in modal form with 1 x 1 and 2 x 2 blocks), so `A` is split
//! into the connected components of its nonzero pattern and each block keeps
//! only the inputs its rows of `B` read and the outputs its columns of `C`
//! feed. Blocks of one or two states with one input and one output (the modal
//! form of a per-entry fit) are grouped by channel (input, output), one channel
//! a lane in groups of [`LANES`], and stepped in the widest SIMD the processor
//! has, each lane summing its channel's history; others on their own. A step costs the
//! nonzeros of the blocks, whatever the memory length.
//!
//! A lock-step seed group ([`crate::lockstep`]) has the same modes with lanes
//! across its seeds instead ([`SeedStateSpace`]): a mode's coefficients are
//! broadcast once for all the seeds' states, and the damped rotations, nearly
//! all of a fit, are stepped a pass of several steps at a time
//! ([`SeedRotations`]), so a lane equals the one-seed memory to round-off.

use std::collections::HashMap;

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

/// Connected components of the nonzero pattern of the `q x q` matrix `a`,
/// each sorted, in order of their first state: one pass over `a` in memory
/// order (union-find), so a fit of thousands of states splits in milliseconds.
fn diagonal_blocks(a: &[f64], q: usize) -> Vec<Vec<usize>> {
    fn root(parent: &mut [usize], mut r: usize) -> usize {
        while parent[r] != r {
            parent[r] = parent[parent[r]];
            r = parent[r];
        }
        r
    }
    let mut parent: Vec<usize> = (0..q).collect();
    for (r, row) in a.chunks_exact(q.max(1)).enumerate() {
        for (s, &value) in row.iter().enumerate() {
            if value != 0.0 {
                let (x, y) = (root(&mut parent, r), root(&mut parent, s));
                // The smaller state is the root, so a block's root is its first state.
                parent[x.max(y)] = x.min(y);
            }
        }
    }
    let mut index = vec![usize::MAX; q];
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    for r in 0..q {
        let top = root(&mut parent, r);
        if index[top] == usize::MAX {
            index[top] = blocks.len();
            blocks.push(Vec::new());
        }
        blocks[index[top]].push(r);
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

    /// `[a11, a21, b1, c1, c2]` if the mode is a damped rotation,
    /// `a = [[a11, -a21], [a21, a11]]`, `b2 = 0` (the modal form of a complex
    /// pole pair, and a one-state mode: its second state stays zero).
    fn rotation(&self) -> Option<[f64; 5]> {
        let [a11, a12, a21, a22, b1, b2, c1, c2] = self.coefficients;
        let one_state = a12 == 0.0 && a21 == 0.0 && a22 == 0.0 && c2 == 0.0;
        let turning = a11 == a22 && a12 == -a21;
        (b2 == 0.0 && (one_state || turning)).then_some([a11, a21, b1, c1, c2])
    }
}

/// Modes of `K` coefficients (the last two `c1, c2`) stepped [`LANES`] at a
/// time. Modes with the same input and output form a channel; the channels,
/// most modes first, are dealt into groups of [`LANES`], one a lane, and a
/// group stores its channels' modes row by row (a channel short of modes
/// padded with zero ones, which stay zero). A row is then one vector
/// operation per coefficient, the input is one gathered vector per group, and
/// each lane sums its channel's history in a register while the states are
/// updated; only the channel sums are scattered to the outputs. A step reads
/// the coefficients once, in order.
#[derive(Debug, Clone)]
struct Groups<const K: usize> {
    /// Per group: its number of rows (the modes of its first channel).
    rows: Vec<usize>,
    /// Per group and row, lane-wise.
    coefficients: Vec<[Lanes; K]>,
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

/// The modes of each channel (same input and output), channels in order of
/// first appearance, then those with most modes first (a stable sort).
fn channels<const K: usize>(modes: &[Coefficients<K>]) -> Vec<Channel<K>> {
    let mut channels: Vec<Channel<K>> = Vec::new();
    for &(coefficients, input, output) in modes {
        match channels
            .iter_mut()
            .find(|c| (c.input, c.output) == (input, output))
        {
            Some(channel) => channel.modes.push(coefficients),
            None => channels.push(Channel {
                input,
                output,
                modes: vec![coefficients],
            }),
        }
    }
    channels.sort_by_key(|c| std::cmp::Reverse(c.modes.len()));
    channels
}

/// The modes of one input and one output.
struct Channel<const K: usize> {
    input: usize,
    output: usize,
    modes: Vec<[f64; K]>,
}

impl<const K: usize> Groups<K> {
    /// From `(coefficients, input, output)` per mode.
    fn new(modes: &[Coefficients<K>]) -> Self {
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
                let mut row = [Lanes::ZERO; K];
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

    /// `z <- update(coefficients, z, u)` (`u` the inputs), and each channel's
    /// history from the new states.
    #[inline(always)]
    fn push(&mut self, v: &[f64], update: impl Fn(&[Lanes; K], [Lanes; 2], Lanes) -> [Lanes; 2]) {
        let mut at = 0;
        let lanes = self
            .input
            .chunks_exact(LANES)
            .zip(self.history.chunks_exact_mut(LANES));
        for (&rows, (input, history)) in self.rows.iter().zip(lanes) {
            let u = Lanes(std::array::from_fn(|l| v[input[l]]));
            let mut sum = Lanes::ZERO;
            let states = &mut self.state[at..at + rows];
            for (row, z) in self.coefficients[at..at + rows].iter().zip(states) {
                let [z1, z2] = update(row, *z, u);
                sum = sum + (row[K - 2] * z1 + row[K - 1] * z2);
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

/// A damped rotation's step, `z <- [[a11, -a21], [a21, a11]] z + [b1, 0] u`
/// from its `[a11, a21, b1, c1, c2]`: the same operations as [`general`]'s
/// (`-a21 x2` is `a12 x2`, and `b2 u` is zero).
#[inline(always)]
fn rotate<const W: usize>(
    &[a11, a21, b1, _, _]: &[Lanes<W>; 5],
    [x1, x2]: [Lanes<W>; 2],
    u: Lanes<W>,
) -> [Lanes<W>; 2] {
    [a11 * x1 - a21 * x2 + b1 * u, a21 * x1 + a11 * x2]
}

/// A two-state mode's step, `z <- [[a11, a12], [a21, a22]] z + [b1, b2] u`
/// from its `[a11, a12, a21, a22, b1, b2, c1, c2]`.
#[inline(always)]
fn general<const W: usize>(
    &[a11, a12, a21, a22, b1, b2, _, _]: &[Lanes<W>; 8],
    [x1, x2]: [Lanes<W>; 2],
    u: Lanes<W>,
) -> [Lanes<W>; 2] {
    [a11 * x1 + a12 * x2 + b1 * u, a21 * x1 + a22 * x2 + b2 * u]
}

/// The modes: damped rotations with 5 coefficients a mode (the modal form of
/// a per-entry fit), any other with 8.
#[derive(Debug, Clone)]
struct Modes {
    count: usize,
    rotations: Groups<5>,
    general: Groups<8>,
}

/// A mode's coefficients, input and output.
type Coefficients<const K: usize> = ([f64; K], usize, usize);

/// `modes` as damped rotations and the others, each in order.
fn by_kind(modes: &[Mode]) -> (Vec<Coefficients<5>>, Vec<Coefficients<8>>) {
    let (mut rotations, mut general) = (Vec::new(), Vec::new());
    for mode in modes {
        match mode.rotation() {
            Some(rotation) => rotations.push((rotation, mode.input, mode.output)),
            None => general.push((mode.coefficients, mode.input, mode.output)),
        }
    }
    (rotations, general)
}

/// The diagonal blocks of `fit`'s `A` on `n` inputs: the modes, and the others.
fn split(fit: &StateSpaceView<'_>, n: usize) -> (Vec<Mode>, Vec<Block>) {
    let mut modes = Vec::new();
    let blocks = diagonal_blocks(fit.a, fit.states)
        .iter()
        .map(|rows| Block::new(fit, n, rows))
        .filter(|block| match Mode::of(block) {
            Some(mode) => {
                modes.push(mode);
                false
            }
            None => true,
        })
        .collect();
    (modes, blocks)
}

impl Modes {
    fn new(modes: &[Mode]) -> Self {
        let (rotations, general) = by_kind(modes);
        Self {
            count: modes.len(),
            rotations: Groups::new(&rotations),
            general: Groups::new(&general),
        }
    }

    /// `z <- A z + B v`, and each channel's history from the new states.
    fn push(&mut self, v: &[f64]) {
        crate::simd::widest(
            #[inline(always)]
            || {
                self.rotations.push(v, rotate);
                self.general.push(v, general);
            },
        );
    }

    fn add_history(&self, out: &mut [f64]) {
        self.rotations.add_history(out);
        self.general.add_history(out);
    }
}

#[derive(Debug, Clone)]
pub struct StateSpaceMemory {
    modes: Modes,
    blocks: Vec<Block>,
}

impl StateSpaceMemory {
    /// From `fit` (`A`, `B`, `C` row-major; the kernel's current-step term
    /// `dt K_0 / 2` is the stepper's), starting from `v0`.
    pub fn new(fit: StateSpaceView<'_>, v0: &[f64]) -> Self {
        let (modes, blocks) = split(&fit, v0.len());
        let mut memory = Self {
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

/// One kind of modes of a lock-step group of `W` seeds ([`crate::lockstep`]),
/// lanes across the seeds: channel by channel (in the order of [`Groups`]),
/// each mode's `K` coefficients are broadcast once for all the seeds, and each
/// lane sums its seed's channel history over the channel's modes in order, so
/// a lane is bitwise the one-seed [`Groups`] (whose padding modes add zeros).
#[derive(Debug, Clone)]
struct SeedGroups<const K: usize, const W: usize> {
    /// Per channel: input, output and number of modes.
    channels: Vec<(usize, usize, usize)>,
    /// The modes' coefficients, channel after channel.
    coefficients: Vec<[f64; K]>,
    /// Per mode: `z1` and `z2`, a seed a lane (apart: together as pairs, LLVM
    /// mixes the two states' lanes in shuffles).
    first: Vec<Lanes<W>>,
    second: Vec<Lanes<W>>,
    /// Per channel: `sum c1 z1 + c2 z2` after the last push.
    history: Vec<Lanes<W>>,
}

impl<const K: usize, const W: usize> SeedGroups<K, W> {
    fn new(modes: &[Coefficients<K>]) -> Self {
        let channels = channels(modes);
        Self {
            history: vec![Lanes::ZERO; channels.len()],
            first: vec![Lanes::ZERO; modes.len()],
            second: vec![Lanes::ZERO; modes.len()],
            coefficients: channels.iter().flat_map(|c| c.modes.clone()).collect(),
            channels: channels
                .iter()
                .map(|c| (c.input, c.output, c.modes.len()))
                .collect(),
        }
    }

    /// As [`Groups::push`], `v` a seed a lane.
    #[inline(always)]
    fn push(
        &mut self,
        v: &[Lanes<W>],
        update: impl Fn(&[Lanes<W>; K], [Lanes<W>; 2], Lanes<W>) -> [Lanes<W>; 2],
    ) {
        let mut at = 0;
        for (&(input, _, count), history) in self.channels.iter().zip(&mut self.history) {
            let u = v[input];
            let mut sum = Lanes::ZERO;
            let modes = self.coefficients[at..at + count].iter();
            let states = self.first[at..at + count]
                .iter_mut()
                .zip(&mut self.second[at..at + count]);
            for (row, (x1, x2)) in modes.zip(states) {
                let row: [Lanes<W>; K] = std::array::from_fn(|k| {
                    // SAFETY: a read of a valid `f64`. Read one by one, the
                    // coefficients are broadcast; loaded together, LLVM pairs
                    // neighbours across the two states' lanes in shuffles.
                    Lanes::splat(unsafe { std::ptr::read_volatile(&row[k]) })
                });
                let [z1, z2] = update(&row, [*x1, *x2], u);
                sum = sum + (row[K - 2] * z1 + row[K - 1] * z2);
                (*x1, *x2) = (z1, z2);
            }
            *history = sum;
            at += count;
        }
    }

    #[inline(always)]
    fn add_history(&self, out: &mut [Lanes<W>]) {
        for (&(_, output, _), &h) in self.channels.iter().zip(&self.history) {
            out[output] = out[output] + h;
        }
    }
}

/// Steps between two passes over a group's damped rotations ([`SeedRotations`]).
const PASS: usize = 8;
/// A blocked rotation's coefficients: `A^PASS` as `[p11, p21, -p21]`, the
/// input columns `A^m e1` for `m = 1 .. PASS` (first rows, then second rows),
/// then `b1 c A^j` for `j = 0 .. PASS` (two each).
const BLOCKED: usize = 3 + 2 * (PASS - 1) + 2 * PASS;
/// Where the input columns' first rows, their second rows and the outputs start.
const FIRST_ROWS: usize = 3;
const SECOND_ROWS: usize = FIRST_ROWS + PASS - 1;
const OUTPUTS: usize = SECOND_ROWS + PASS - 1;

/// The damped rotations of a lock-step group of `W` seeds, a seed a lane,
/// advanced [`PASS`] steps at a time. `z_n` is kept at every `PASS`-th push;
/// a pass moves each mode across the velocities pushed since in one go,
/// `z_{n+P} = A^P z_n + sum_m A^m e1 u_{n+P-m}`, and leaves each channel's
/// `s_j = C A^j z_{n+P}`, `j < PASS`, so `p` pushes later the history is
/// `C z = s_p + sum_{i=1}^{p} M_{p-i+1} u_i`, `M_k = C A^(k-1) b` the
/// channel's Markov parameters. Each mode's state is kept divided by its `b1`
/// (`b1 c` its output), so the input enters as it is. The states and
/// coefficients, too many for the L1 cache, are read once a pass instead of
/// once a step, and a mode costs `4 + 2 / PASS` fused multiply-adds a step.
/// Channels with bitwise the same modes (an entry of identical modules, next
/// to each other in the channels' order) share one copy of the coefficients,
/// which the later ones then read from the L1 cache.
/// The same algebra as the one-seed [`Groups`], to round-off (fused
/// multiply-adds, another order); each lane its seed's arithmetic alone, in a
/// fixed order.
#[derive(Debug, Clone)]
struct SeedRotations<const W: usize> {
    /// Per channel: input, output, number of modes and where its modes'
    /// coefficients start.
    channels: Vec<(usize, usize, usize, usize)>,
    /// Per channel: `M_1 .. M_{PASS-1}`.
    markov: Vec<[f64; PASS - 1]>,
    /// The modes' blocked coefficients, stored once for channels with the same
    /// modes (e.g. an entry of identical modules).
    coefficients: Vec<[f64; BLOCKED]>,
    /// Per mode, `[z1, z2] / b1` at the last pass, a seed a lane.
    state: Vec<[Lanes<W>; 2]>,
    /// Per channel: `s_j`, `j < PASS`.
    sums: Vec<[Lanes<W>; PASS]>,
    /// Each channel's input at the pushes since the last pass.
    recent: Vec<[Lanes<W>; PASS]>,
    /// Pushes since the last pass.
    pending: usize,
}

/// `A [x1, x2]` for the damped rotation `A = [[a11, -a21], [a21, a11]]`.
fn turn([a11, a21]: [f64; 2], [x1, x2]: [f64; 2]) -> [f64; 2] {
    [a11 * x1 - a21 * x2, a21 * x1 + a11 * x2]
}

impl<const W: usize> SeedRotations<W> {
    /// From the rotations' `[a11, a21, b1, c1, c2]`, input and output.
    fn new(modes: &[Coefficients<5>]) -> Self {
        let channels = channels(modes);
        let mut coefficients = Vec::new();
        let mut markov = Vec::new();
        let mut starts = Vec::new();
        // Channels with bitwise the same modes, and where their rows start.
        let mut stored: HashMap<Vec<[u64; 5]>, usize> = HashMap::new();
        let mut states = 0;
        for channel in &channels {
            let bits = channel.modes.iter().map(|m| m.map(f64::to_bits)).collect();
            let at = coefficients.len();
            let start = *stored.entry(bits).or_insert(at);
            let mut channel_markov = [0.0; PASS - 1];
            for &[a11, a21, b1, c1, c2] in &channel.modes {
                let mut row = [0.0; BLOCKED];
                // A^m e1, m = 1 .. PASS (the last one the first column of A^PASS).
                let mut column = [1.0, 0.0];
                for m in 1..=PASS {
                    column = turn([a11, a21], column);
                    if m < PASS {
                        row[FIRST_ROWS + m - 1] = column[0];
                        row[SECOND_ROWS + m - 1] = column[1];
                    }
                }
                row[..FIRST_ROWS].copy_from_slice(&[column[0], column[1], -column[1]]);
                // b1 c A^j, a row vector (A^T applied to its transpose), for
                // j = 0 .. PASS; M_k = b1 c A^(k-1) [1, 0].
                let mut d = [b1 * c1, b1 * c2];
                for j in 0..PASS {
                    row[OUTPUTS + 2 * j..OUTPUTS + 2 * j + 2].copy_from_slice(&d);
                    if j + 1 < PASS {
                        channel_markov[j] += d[0];
                    }
                    d = turn([a11, -a21], d);
                }
                if start == at {
                    coefficients.push(row);
                }
            }
            markov.push(channel_markov);
            starts.push(start);
            states += channel.modes.len();
        }
        Self {
            markov,
            coefficients,
            state: vec![[Lanes::ZERO; 2]; states],
            sums: vec![[Lanes::ZERO; PASS]; channels.len()],
            recent: vec![[Lanes::ZERO; PASS]; channels.len()],
            channels: channels
                .iter()
                .zip(starts)
                .map(|(c, start)| (c.input, c.output, c.modes.len(), start))
                .collect(),
            pending: 0,
        }
    }

    /// Records `v` (a seed a lane); every [`PASS`]-th push, the pass.
    #[inline(always)]
    fn push(&mut self, v: &[Lanes<W>]) {
        for (recent, &(input, ..)) in self.recent.iter_mut().zip(&self.channels) {
            recent[self.pending] = v[input];
        }
        self.pending += 1;
        if self.pending == PASS {
            self.pass();
            self.pending = 0;
        }
    }

    /// Moves every mode across its channel's recent inputs and sums `s_j`
    /// over the channel's modes in order.
    #[inline(always)]
    fn pass(&mut self) {
        let mut at = 0;
        let per_channel = self.channels.iter().zip(&self.recent).zip(&mut self.sums);
        for ((&(_, _, count, start), recent), sums) in per_channel {
            // A copy, so the inputs stay in registers through the modes.
            let (u, mut s) = (*recent, [Lanes::ZERO; PASS]);
            let modes = self.coefficients[start..start + count]
                .iter()
                .zip(&mut self.state[at..at + count]);
            for (row, z) in modes {
                rotation_pass(row, z, &u, &mut s);
            }
            *sums = s;
            at += count;
        }
    }

    /// `out[output] += C z` of each channel at the last push.
    #[inline(always)]
    fn add_history(&self, out: &mut [Lanes<W>]) {
        const { assert!(PASS == 8, "one arm a phase of the pass") };
        match self.pending {
            0 => self.add_history_after::<0>(out),
            1 => self.add_history_after::<1>(out),
            2 => self.add_history_after::<2>(out),
            3 => self.add_history_after::<3>(out),
            4 => self.add_history_after::<4>(out),
            5 => self.add_history_after::<5>(out),
            6 => self.add_history_after::<6>(out),
            _ => self.add_history_after::<7>(out),
        }
    }

    /// [`SeedRotations::add_history`] `p` pushes after a pass (the Markov
    /// terms' loop of a known length).
    #[inline(always)]
    fn add_history_after<const P: usize>(&self, out: &mut [Lanes<W>]) {
        let per_channel = self.channels.iter().zip(&self.markov);
        for ((&(_, output, ..), markov), (sums, recent)) in
            per_channel.zip(self.sums.iter().zip(&self.recent))
        {
            let mut h = sums[P];
            for i in 1..=P {
                h = Lanes::splat(markov[P - i]).mul_add(recent[i - 1], h);
            }
            out[output] = out[output] + h;
        }
    }
}

/// One damped rotation of [`SeedRotations`] across the [`PASS`] inputs `u`
/// (oldest first) from its `z = [x1, x2]`, and `sums[j] += b1 c A^j z` of its
/// new state.
#[inline(always)]
fn rotation_pass<const W: usize>(
    row: &[f64; BLOCKED],
    z: &mut [Lanes<W>; 2],
    u: &[Lanes<W>; PASS],
    sums: &mut [Lanes<W>; PASS],
) {
    // SAFETY: a read of a valid `f64` (broadcast one by one, as in
    // `SeedGroups::push`).
    let at = |k: usize| Lanes::splat(unsafe { std::ptr::read_volatile(&row[k]) });
    // The inputs' part, newest first: A^0 e1 = e1, then A^m e1 u_{P-1-m}.
    let mut z1 = u[PASS - 1];
    let mut z2 = at(SECOND_ROWS) * u[PASS - 2];
    for m in 1..PASS {
        z1 = at(FIRST_ROWS + m - 1).mul_add(u[PASS - 1 - m], z1);
        if m > 1 {
            z2 = at(SECOND_ROWS + m - 1).mul_add(u[PASS - 1 - m], z2);
        }
    }
    let (p11, p21, minus_p21) = (at(0), at(1), at(2));
    let [x1, x2] = *z;
    z1 = p11.mul_add(x1, minus_p21.mul_add(x2, z1));
    z2 = p21.mul_add(x1, p11.mul_add(x2, z2));
    *z = [z1, z2];
    for (j, sum) in sums.iter_mut().enumerate() {
        *sum = at(OUTPUTS + 2 * j).mul_add(z1, at(OUTPUTS + 2 * j + 1).mul_add(z2, *sum));
    }
}

/// The state-space memory of a lock-step group of `W` seeds, a seed a lane,
/// from rest: lane `l` is a [`StateSpaceMemory`] of seed `l`, to round-off
/// (the damped rotations in [`SeedRotations`], the other modes bitwise in
/// [`SeedGroups`], the other diagonal blocks, rare, one copy a lane).
#[derive(Debug, Clone)]
pub(crate) struct SeedStateSpace<const W: usize> {
    rotations: SeedRotations<W>,
    general: SeedGroups<8, W>,
    /// Per lane, the blocks that are not modes, and that lane's `v` and `h`.
    blocks: Vec<Vec<Block>>,
    lane: Vec<f64>,
}

impl<const W: usize> SeedStateSpace<W> {
    /// From `fit` on `n` inputs, at rest.
    pub(crate) fn new(fit: &StateSpaceView<'_>, n: usize) -> Self {
        let (modes, blocks) = split(fit, n);
        let (rotations, general) = by_kind(&modes);
        let mut memory = Self {
            rotations: SeedRotations::new(&rotations),
            general: SeedGroups::new(&general),
            blocks: if blocks.is_empty() {
                Vec::new()
            } else {
                vec![blocks; W]
            },
            lane: vec![0.0; n],
        };
        // As `StateSpaceMemory::new` from rest: half of v_0 = 0.
        crate::simd::widest(|| memory.push(&vec![Lanes::ZERO; n]));
        memory
    }

    /// `z <- A z + B v`. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn push(&mut self, v: &[Lanes<W>]) {
        self.rotations.push(v);
        self.general.push(v, general);
        for (l, blocks) in self.blocks.iter_mut().enumerate() {
            for (x, v) in self.lane.iter_mut().zip(v) {
                *x = v.0[l];
            }
            blocks.iter_mut().for_each(|b| b.push(&self.lane));
        }
    }

    /// `out = C z`. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn history(&mut self, out: &mut [Lanes<W>]) {
        out.fill(Lanes::ZERO);
        self.rotations.add_history(out);
        self.general.add_history(out);
        for (l, blocks) in self.blocks.iter().enumerate() {
            for (h, out) in self.lane.iter_mut().zip(out.iter()) {
                *h = out.0[l];
            }
            blocks.iter().for_each(|b| b.add_history(&mut self.lane));
            for (h, out) in self.lane.iter().zip(out.iter_mut()) {
                out.0[l] = *h;
            }
        }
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
            let mut memory = StateSpaceMemory::new(fit, &[0.0, 0.0]);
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
}

#[cfg(test)]
mod mode_layout_tests {
    use super::*;

    /// A dense fit of 1x1 / 2x2 blocks (input, output, a, b-rows) on `n`
    /// DOFs, and its plain products as the reference.
    #[derive(Clone)]
    struct Dense {
        a: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
        q: usize,
        n: usize,
    }

    impl Dense {
        fn new(n: usize, blocks: &[(usize, usize, Vec<f64>, Vec<f64>)]) -> Self {
            let q: usize = blocks
                .iter()
                .map(|(_, _, a, _)| if a.len() == 1 { 1 } else { 2 })
                .sum();
            let (mut a, mut b, mut c) = (vec![0.0; q * q], vec![0.0; q * n], vec![0.0; n * q]);
            let mut at = 0;
            for (k, (input, output, block, bs)) in blocks.iter().enumerate() {
                let size = if block.len() == 1 { 1 } else { 2 };
                for r in 0..size {
                    for s in 0..size {
                        a[(at + r) * q + at + s] = block[r * size + s];
                    }
                    b[(at + r) * n + input] = bs[r];
                    c[output * q + at + r] = 2.0 - 0.3 * (k + 2 * r) as f64;
                }
                at += size;
            }
            Self { a, b, c, q, n }
        }

        fn view(&self) -> StateSpaceView<'_> {
            StateSpaceView {
                a: &self.a,
                b: &self.b,
                c: &self.c,
                states: self.q,
            }
        }

        /// `A z + B v`.
        fn step(&self, z: &[f64], v: &[f64]) -> Vec<f64> {
            let (q, n) = (self.q, self.n);
            (0..q)
                .map(|r| {
                    (0..q).map(|t| self.a[r * q + t] * z[t]).sum::<f64>()
                        + (0..n).map(|j| self.b[r * n + j] * v[j]).sum::<f64>()
                })
                .collect()
        }

        /// `|A| m + |B| |v|`, entry by entry: from `m = 0`, the bound the
        /// state's round-off scales with (the sizes of the terms it sums).
        fn magnitude(&self, m: &[f64], v: &[f64]) -> Vec<f64> {
            let abs = Self {
                a: self.a.iter().map(|a| a.abs()).collect(),
                b: self.b.iter().map(|b| b.abs()).collect(),
                ..self.clone()
            };
            abs.step(m, &v.iter().map(|v| v.abs()).collect::<Vec<_>>())
        }

        /// Asserts `got = C z` within `tolerance` of `sum_t |c_t| m_t`.
        fn assert_output(&self, got: &[f64], z: &[f64], m: &[f64], tolerance: f64, context: &str) {
            let q = self.q;
            for (i, &got) in got.iter().enumerate() {
                let want = (0..q).map(|t| self.c[i * q + t] * z[t]).sum::<f64>();
                let scale = (0..q).map(|t| self.c[i * q + t].abs() * m[t]).sum::<f64>();
                assert!(
                    (got - want).abs() <= tolerance * scale.max(1e-300),
                    "{context} out {i}: {got} vs {want}"
                );
            }
        }
    }

    /// The one-seed memory of `blocks` against the dense reference.
    fn check(n: usize, blocks: &[(usize, usize, Vec<f64>, Vec<f64>)], rotations_expected: bool) {
        let dense = Dense::new(n, blocks);
        let mut memory = StateSpaceMemory::new(dense.view(), &vec![0.0; n]);
        assert_eq!(memory.block_sizes(), (blocks.len(), vec![]));
        let rot_modes: usize = memory.modes.rotations.rows.len();
        assert_eq!(
            rot_modes > 0,
            rotations_expected,
            "rotation group rows: {rot_modes}"
        );
        let mut z = vec![0.0; dense.q];
        for step in 0..60 {
            let v: Vec<f64> = (0..n)
                .map(|j| (0.7 * step as f64 + j as f64).sin())
                .collect();
            memory.push(&v);
            z = dense.step(&z, &v);
            let mut got = vec![0.0; n];
            memory.history(&mut got);
            let m: Vec<f64> = z.iter().map(|z| z.abs()).collect();
            dense.assert_output(&got, &z, &m, 1e-14, &format!("step {step}"));
        }
    }

    /// As [`check`], for a lock-step group of 8 seeds, each lane with its own
    /// velocities, checked after every push (every phase of the rotations' pass);
    /// and the group stepped in the widest vector extension (hardware FMA) is
    /// bitwise the group stepped without it (libm's `fma`).
    fn check_seeds(n: usize, blocks: &[(usize, usize, Vec<f64>, Vec<f64>)]) {
        let dense = Dense::new(n, blocks);
        let mut memory = SeedStateSpace::<8>::new(&dense.view(), n);
        let mut baseline = memory.clone();
        let mut z = vec![vec![0.0; dense.q]; 8];
        let mut m = z.clone();
        for step in 0..61 {
            let v: Vec<Lanes<8>> = (0..n)
                .map(|j| {
                    Lanes(std::array::from_fn(|s| {
                        (0.7 * step as f64 + j as f64 + 0.3 * s as f64).sin()
                    }))
                })
                .collect();
            let mut got = vec![Lanes::ZERO; n];
            crate::simd::widest(
                #[inline(always)]
                || {
                    memory.push(&v);
                    memory.history(&mut got);
                },
            );
            let mut plain = vec![Lanes::ZERO; n];
            baseline.push(&v);
            baseline.history(&mut plain);
            assert_eq!(got, plain, "step {step}: the widest path and the baseline");
            for (s, (z, m)) in z.iter_mut().zip(&mut m).enumerate() {
                let lane: Vec<f64> = v.iter().map(|v| v.0[s]).collect();
                *z = dense.step(z, &lane);
                *m = dense.magnitude(m, &lane);
                let got: Vec<f64> = got.iter().map(|g| g.0[s]).collect();
                dense.assert_output(&got, z, m, 1e-14, &format!("step {step} seed {s}"));
            }
        }
    }

    #[test]
    fn damped_rotations_with_b2_zero_take_the_two_state_rotation_path() {
        // 2x2 damped rotations with b2 = 0 (the Groups<5> 2-state path), 11 channels.
        let n = 5;
        let mut blocks = Vec::new();
        for ch in 0..11 {
            for m in 0..1 + ch % 4 {
                let (r, t) = (0.95 - 0.01 * m as f64, 0.2 + 0.1 * (ch + m) as f64);
                blocks.push((
                    ch % n,
                    (ch * 3) % n,
                    vec![r * t.cos(), -r * t.sin(), r * t.sin(), r * t.cos()],
                    vec![1.0 + 0.1 * m as f64, 0.0],
                ));
            }
        }
        check(n, &blocks, true);
        check_seeds(n, &blocks);
    }

    #[test]
    fn channels_with_the_same_modes_share_their_coefficients_not_their_states() {
        // Channels 0 -> 0 and 1 -> 1 with bitwise the same three modes (an entry
        // of two identical modules), and 2 -> 2 with its own two.
        let rotation = |r: f64, t: f64, c: f64| [r * t.cos(), r * t.sin(), 1.3, c, 0.4 - c];
        let same: Vec<[f64; 5]> = (0..3)
            .map(|m| rotation(0.97 - 0.02 * m as f64, 0.3 + 0.2 * m as f64, 0.5 + m as f64))
            .collect();
        let other = [rotation(0.9, 0.7, -1.0), rotation(0.8, 1.1, 2.0)];
        let channel = |modes: &[[f64; 5]], i: usize| -> Vec<Coefficients<5>> {
            modes.iter().map(|&m| (m, i, i)).collect()
        };
        let parts = [channel(&same, 0), channel(&same, 1), channel(&other, 2)];
        let mut together = SeedRotations::<8>::new(&parts.concat());
        assert_eq!(
            together.coefficients.len(),
            5,
            "the shared modes stored once"
        );
        let mut apart: Vec<_> = parts.iter().map(|p| SeedRotations::<8>::new(p)).collect();
        for step in 0..29 {
            let v: Vec<Lanes<8>> = (0..3)
                .map(|j| {
                    Lanes(std::array::from_fn(|s| {
                        (0.9 * step as f64 + j as f64 + s as f64).cos()
                    }))
                })
                .collect();
            let (mut got, mut want) = (vec![Lanes::ZERO; 3], vec![Lanes::ZERO; 3]);
            together.push(&v);
            together.add_history(&mut got);
            for part in &mut apart {
                part.push(&v);
                part.add_history(&mut want);
            }
            assert_eq!(got, want, "step {step}");
        }
    }

    #[test]
    fn a_single_channel_of_one_real_mode() {
        check(1, &[(0, 0, vec![0.9], vec![1.5, 0.0])], true);
        check_seeds(1, &[(0, 0, vec![0.9], vec![1.5, 0.0])]);
    }

    #[test]
    fn general_two_state_modes_read_through_their_second_state() {
        // b1 = 0, b2 != 0: input read through the second state only.
        check(
            2,
            &[
                (1, 0, vec![0.5, 0.2, -0.3, 0.7], vec![0.0, 1.0]),
                (0, 1, vec![0.5, -0.2, 0.2, 0.5], vec![0.0, 1.0]),
            ],
            false,
        );
    }

    #[test]
    fn modes_in_lane_groups_give_the_dense_products() {
        // 13 channels of 1 to 6 modes (one-state, rotations, general 2 x 2: two
        // groups of eight lanes of each kind), on 4 inputs and outputs, dealt
        // in no particular order; b2 != 0, so the rotations go to the general group.
        let n = 4;
        let mut blocks = Vec::new();
        for channel in 0..13 {
            for mode in 0..1 + (channel * 5) % 6 {
                let r = 0.9 - 0.01 * (channel + mode) as f64;
                let t = 0.1 + 0.05 * mode as f64;
                let a = match (channel + mode) % 3 {
                    0 => vec![r],
                    1 => vec![r * t.cos(), -r * t.sin(), r * t.sin(), r * t.cos()],
                    _ => vec![r, 0.1 * t, -0.2 * t, 0.9 * r],
                };
                blocks.push((channel % n, (channel / n) % n, a));
            }
        }
        blocks.reverse();
        let blocks: Vec<_> = blocks
            .into_iter()
            .enumerate()
            .map(|(k, (input, output, a))| {
                let b = (0..if a.len() == 1 { 1 } else { 2 })
                    .map(|r| 1.0 + 0.1 * (k + r) as f64)
                    .collect();
                (input, output, a, b)
            })
            .collect();
        check(n, &blocks, true);
        check_seeds(n, &blocks);
    }
}
