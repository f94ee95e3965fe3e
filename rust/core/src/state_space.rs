//! The memory integral's history as a discrete state-space model fitted to the
//! kernel (see `vlfs.hydro.statespace`): `h_{n+1} = C z_n`,
//! `z_n = A z_{n-1} + B v_n`, with `C A^(k-1) B ~ dt K_k`, in real modal form
//! ([`ModalFit`]): each mode one real pole or one damped rotation (a complex
//! pole pair), driven by one input DOF and read by one output DOF. Modes with
//! the same input and output form a channel.
//!
//! A lock-step group of `W` seeds of a campaign ([`crate::lockstep`]) steps
//! them with lanes across its seeds ([`SeedStateSpace`]): a mode's
//! coefficients are broadcast once for all the runs' states, and the rotations
//! are stepped a pass of several steps at a time ([`SeedRotations`]), each
//! lane its seed's arithmetic alone, in a fixed order: bitwise the same
//! whatever `W` and the other lanes; a single run is a group of width 1.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::simd::{Aligned, Lanes, Width};

/// A state-space fit of the memory's history on `dofs` DOFs, as its modes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalFit {
    dofs: usize,
    modes: Vec<Mode>,
}

/// One mode of a [`ModalFit`]: the real pole `re` (`im = 0`, one state) or the
/// pair `re +/- i im` (two states, `z <- [[re, -im], [im, re]] z`), its input
/// DOF's velocity added to its first state, `z_1 += v_input`, and its output
/// DOF's history reading `residue[0] z_1 + residue[1] z_2` (a real pole's
/// second state stays zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub re: f64,
    pub im: f64,
    pub residue: [f64; 2],
    pub input: usize,
    pub output: usize,
}

impl ModalFit {
    /// Checks that every mode is finite and its DOFs below `dofs`, naming the first that is not.
    pub fn new(dofs: usize, modes: Vec<Mode>) -> Result<Self> {
        for (k, mode) in modes.iter().enumerate() {
            let values = [mode.re, mode.im, mode.residue[0], mode.residue[1]];
            if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    argument: "state_space",
                    index: vec![k],
                    value,
                });
            }
            if let Some(&dof) = [mode.input, mode.output].iter().find(|&&d| d >= dofs) {
                return Err(Error::Parameter {
                    argument: "state_space",
                    expected: "modes whose input and output DOFs are DOFs of the fit",
                    value: dof as f64,
                });
            }
        }
        Ok(Self { dofs, modes })
    }

    /// Number of DOFs (the columns of the fit's `B`, the rows of its `C`).
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// Number of states: one a real pole, two a pair.
    pub fn states(&self) -> usize {
        self.modes
            .iter()
            .map(|m| if m.im == 0.0 { 1 } else { 2 })
            .sum()
    }
}

/// Coefficients of a mode as it is stepped, `[re, im, residue_1, residue_2]`
/// (the rotation `[[a11, -a21], [a21, a11]]`, then the output row).
const ROTATION: usize = 4;

/// The modes of one input and one output.
struct Channel {
    input: usize,
    output: usize,
    modes: Vec<[f64; ROTATION]>,
}

/// The modes of each channel (same input and output), channels in order of
/// first appearance, then those with most modes first (a stable sort).
fn channels(modes: &[Mode]) -> Vec<Channel> {
    let mut channels: Vec<Channel> = Vec::new();
    for mode in modes {
        let coefficients = [mode.re, mode.im, mode.residue[0], mode.residue[1]];
        match channels
            .iter_mut()
            .find(|c| (c.input, c.output) == (mode.input, mode.output))
        {
            Some(channel) => channel.modes.push(coefficients),
            None => channels.push(Channel {
                input: mode.input,
                output: mode.output,
                modes: vec![coefficients],
            }),
        }
    }
    channels.sort_by_key(|c| std::cmp::Reverse(c.modes.len()));
    channels
}

/// Steps between two passes over a group's damped rotations ([`SeedRotations`]).
const PASS: usize = 8;
/// A blocked rotation's coefficients: `A^PASS` as `[p11, p21, -p21]`, the
/// input columns `A^m e1` for `m = 1 .. PASS` (first rows, then second rows),
/// then `c A^j` for `j = 0 .. PASS` (two each).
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
/// channel's Markov parameters. The states and coefficients, too many for the L1 cache, are read once a pass instead of
/// once a step, and a mode costs `4 + 2 / PASS` fused multiply-adds a step.
/// Channels with bitwise the same modes (an entry of identical modules, next
/// to each other in the channels' order) share one copy of the coefficients,
/// which the later ones then read from the L1 cache.
/// Each lane its seed's arithmetic alone, in a fixed order.
#[derive(Debug, Clone)]
struct SeedRotations<const W: usize>
where
    Width<W>: Aligned,
{
    channels: Vec<SeedChannel>,
    /// Per channel: `M_1 .. M_{PASS-1}`.
    markov: Vec<[f64; PASS - 1]>,
    /// The modes' blocked coefficients, stored once for channels with the same
    /// modes (e.g. an entry of identical modules).
    coefficients: Vec<[f64; BLOCKED]>,
    /// Per mode, `[z1, z2]` at the last pass, a seed a lane.
    state: Vec<[Lanes<W>; 2]>,
    /// Per channel: `s_j`, `j < PASS`.
    sums: Vec<[Lanes<W>; PASS]>,
    /// Each channel's input at the pushes since the last pass.
    recent: Vec<[Lanes<W>; PASS]>,
    /// Pushes since the last pass.
    pending: usize,
}

/// A channel of [`SeedRotations`].
#[derive(Debug, Clone, Copy)]
struct SeedChannel {
    input: usize,
    output: usize,
    /// Number of modes.
    count: usize,
    /// Where its modes' coefficients start.
    start: usize,
}

/// `A [x1, x2]` for the damped rotation `A = [[a11, -a21], [a21, a11]]`.
fn turn([a11, a21]: [f64; 2], [x1, x2]: [f64; 2]) -> [f64; 2] {
    [a11 * x1 - a21 * x2, a21 * x1 + a11 * x2]
}

impl<const W: usize> SeedRotations<W>
where
    Width<W>: Aligned,
{
    fn new(modes: &[Mode]) -> Self {
        let channels = channels(modes);
        let mut coefficients = Vec::new();
        let mut markov = Vec::new();
        let mut starts = Vec::new();
        // Channels with bitwise the same modes, and where their rows start.
        let mut stored: HashMap<Vec<[u64; ROTATION]>, usize> = HashMap::new();
        let mut states = 0;
        for channel in &channels {
            let bits = channel.modes.iter().map(|m| m.map(f64::to_bits)).collect();
            let at = coefficients.len();
            let start = *stored.entry(bits).or_insert(at);
            let mut channel_markov = [0.0; PASS - 1];
            for &[a11, a21, c1, c2] in &channel.modes {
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
                // c A^j, a row vector (A^T applied to its transpose), for
                // j = 0 .. PASS; M_k = c A^(k-1) [1, 0].
                let mut d = [c1, c2];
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
                .map(|(c, start)| SeedChannel {
                    input: c.input,
                    output: c.output,
                    count: c.modes.len(),
                    start,
                })
                .collect(),
            pending: 0,
        }
    }

    /// Records `v` (a seed a lane); every [`PASS`]-th push, the pass.
    #[inline(always)]
    fn push(&mut self, v: &[Lanes<W>]) {
        for (recent, channel) in self.recent.iter_mut().zip(&self.channels) {
            recent[self.pending] = v[channel.input];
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
        crate::simd::widest(
            #[inline(always)]
            |path| {
                // A mode's inputs, sums and state, 18 lane arrays, in the
                // path's registers: lanes a register wide at most.
                let width = path.register_width();
                if W <= width {
                    self.pass_in::<W>();
                } else if width == 4 {
                    self.pass_in::<4>();
                } else {
                    self.pass_in::<2>();
                }
            },
        );
    }

    /// [`SeedRotations::pass`] on the lanes `H` at a time (`H` divides `W`),
    /// each channel's coefficients read from the L1 cache after its first `H`.
    #[inline(always)]
    fn pass_in<const H: usize>(&mut self)
    where
        Width<H>: Aligned,
    {
        let mut at = 0;
        let per_channel = self.channels.iter().zip(&self.recent).zip(&mut self.sums);
        for ((&SeedChannel { count, start, .. }, recent), sums) in per_channel {
            let rows = &self.coefficients[start..start + count];
            let states = &mut self.state[at..at + count];
            for part in 0..W / H {
                // A copy, so the inputs stay in registers through the modes.
                let (mut u, mut s) = ([Lanes::<H>::ZERO; PASS], [Lanes::<H>::ZERO; PASS]);
                for (u, recent) in u.iter_mut().zip(recent) {
                    *u = recent.part(part);
                }
                // The modes' new states, then their outputs: each loop's
                // eight lane arrays (the inputs, or the sums) stay in
                // registers on every path, where one loop over both spills.
                for (row, z) in rows.iter().zip(states.iter_mut()) {
                    let mut x = [z[0].part(part), z[1].part(part)];
                    advance(row, &mut x, &u);
                    z[0].set_part(part, x[0]);
                    z[1].set_part(part, x[1]);
                }
                for (row, z) in rows.iter().zip(states.iter()) {
                    let x = [z[0].part(part), z[1].part(part)];
                    add_outputs(row, &x, &mut s);
                }
                for (sum, s) in sums.iter_mut().zip(s) {
                    sum.set_part(part, s);
                }
            }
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
        for ((&SeedChannel { output, .. }, markov), (sums, recent)) in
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
/// (oldest first) from its `z = [x1, x2]`.
///
/// Each new state is two chains of fused multiply-adds added at the end: the
/// newer half of the inputs then the state's first component, and the older
/// half then its second. A single chain of ten would wait on its latency.
#[inline(always)]
fn advance<const W: usize>(row: &[f64; BLOCKED], z: &mut [Lanes<W>; 2], u: &[Lanes<W>; PASS])
where
    Width<W>: Aligned,
{
    const HALF: usize = PASS / 2;
    let at = |k: usize| Lanes::splat(row[k]);
    // A^m e1 u_{P-1-m}, newest first (A^0 e1 = e1): m < HALF, then m >= HALF.
    let (mut new1, mut new2) = (u[PASS - 1], at(SECOND_ROWS) * u[PASS - 2]);
    let (mut old1, mut old2) = (
        at(FIRST_ROWS + HALF - 1) * u[PASS - 1 - HALF],
        at(SECOND_ROWS + HALF - 1) * u[PASS - 1 - HALF],
    );
    for m in 1..HALF {
        new1 = at(FIRST_ROWS + m - 1).mul_add(u[PASS - 1 - m], new1);
        if m > 1 {
            new2 = at(SECOND_ROWS + m - 1).mul_add(u[PASS - 1 - m], new2);
        }
        let m = m + HALF;
        old1 = at(FIRST_ROWS + m - 1).mul_add(u[PASS - 1 - m], old1);
        old2 = at(SECOND_ROWS + m - 1).mul_add(u[PASS - 1 - m], old2);
    }
    let (p11, p21, minus_p21) = (at(0), at(1), at(2));
    let [x1, x2] = *z;
    *z = [
        p11.mul_add(x1, new1) + minus_p21.mul_add(x2, old1),
        p21.mul_add(x1, new2) + p11.mul_add(x2, old2),
    ];
}

/// `sums[j] += c A^j z` of a damped rotation of [`SeedRotations`] at its
/// state `z`, `j < PASS`.
#[inline(always)]
fn add_outputs<const W: usize>(row: &[f64; BLOCKED], z: &[Lanes<W>; 2], sums: &mut [Lanes<W>; PASS])
where
    Width<W>: Aligned,
{
    let [z1, z2] = *z;
    for (j, sum) in sums.iter_mut().enumerate() {
        let (c1, c2) = (row[OUTPUTS + 2 * j], row[OUTPUTS + 2 * j + 1]);
        *sum = Lanes::splat(c1).mul_add(z1, Lanes::splat(c2).mul_add(z2, *sum));
    }
}

/// The state-space memory of a lock-step group of `W` seeds, a seed a lane.
#[derive(Debug, Clone)]
pub(crate) struct SeedStateSpace<const W: usize>
where
    Width<W>: Aligned,
{
    rotations: SeedRotations<W>,
}

impl<const W: usize> SeedStateSpace<W>
where
    Width<W>: Aligned,
{
    /// From `fit` (the kernel's current-step term `dt K_0 / 2` is the
    /// stepper's), its first input `first` (half the initial velocities: the
    /// trapezoid's weight at the integral's lower end).
    pub(crate) fn new(fit: &ModalFit, first: &[Lanes<W>]) -> Self {
        let mut memory = Self {
            rotations: SeedRotations::new(fit.modes()),
        };
        crate::simd::widest(|_| memory.push(first));
        memory
    }

    /// Number of modes.
    #[cfg(test)]
    fn mode_count(&self) -> usize {
        self.rotations.channels.iter().map(|c| c.count).sum()
    }

    /// `z <- A z + B v`. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn push(&mut self, v: &[Lanes<W>]) {
        self.rotations.push(v);
    }

    /// `out = C z`. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn history(&mut self, out: &mut [Lanes<W>]) {
        out.fill(Lanes::ZERO);
        self.rotations.add_history(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mode of pole `re + i im` (real if `im = 0`) from `input` to `output`.
    fn mode(re: f64, im: f64, residue: [f64; 2], input: usize, output: usize) -> Mode {
        Mode {
            re,
            im,
            residue,
            input,
            output,
        }
    }

    /// The dense realisation of a fit's modes, and its plain products as the reference.
    #[derive(Clone)]
    struct Dense {
        a: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
        q: usize,
        n: usize,
    }

    impl Dense {
        fn new(fit: &ModalFit) -> Self {
            let (n, q) = (fit.dofs(), fit.states());
            let (mut a, mut b, mut c) = (vec![0.0; q * q], vec![0.0; q * n], vec![0.0; n * q]);
            let mut at = 0;
            for m in fit.modes() {
                a[at * q + at] = m.re;
                b[at * n + m.input] = 1.0;
                c[m.output * q + at] = m.residue[0];
                if m.im != 0.0 {
                    a[at * q + at + 1] = -m.im;
                    a[(at + 1) * q + at] = m.im;
                    a[(at + 1) * q + at + 1] = m.re;
                    c[m.output * q + at + 1] = m.residue[1];
                    at += 1;
                }
                at += 1;
            }
            Self { a, b, c, q, n }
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

    /// Seed `s`'s velocity on DOF `j` at `step`.
    fn velocity(step: usize, j: usize, s: usize) -> f64 {
        (0.7 * step as f64 + j as f64 + 0.3 * s as f64).sin()
    }

    /// The memory of `modes` on `n` DOFs for the seeds `0..W`, a seed a lane,
    /// its histories after each of `steps` pushes, on every vector path
    /// (lanes passed a register wide), checked bitwise the same on each.
    fn histories<const W: usize>(n: usize, modes: &[Mode], steps: usize) -> Vec<Vec<Lanes<W>>>
    where
        Width<W>: Aligned,
    {
        let fit = ModalFit::new(n, modes.to_vec()).unwrap();
        let run = || {
            let mut memory = SeedStateSpace::<W>::new(&fit, &vec![Lanes::ZERO; n]);
            assert_eq!(memory.mode_count(), modes.len());
            (0..steps)
                .map(|step| {
                    let v: Vec<Lanes<W>> = (0..n)
                        .map(|j| Lanes::new(std::array::from_fn(|s| velocity(step, j, s))))
                        .collect();
                    let mut got = vec![Lanes::ZERO; n];
                    crate::simd::widest(
                        #[inline(always)]
                        |_| {
                            memory.push(&v);
                            memory.history(&mut got);
                        },
                    );
                    got
                })
                .collect::<Vec<_>>()
        };
        let mut paths = crate::simd::on_every_path(run).into_iter();
        let (first, want) = paths.next().unwrap();
        for (path, got) in paths {
            assert!(got == want, "the {path} path differs from the {first} path");
        }
        want
    }

    /// The memory of `modes` on `n` DOFs for a lock-step group of 8 seeds,
    /// each lane with its own velocities, against the dense reference after
    /// every push (every phase of the rotations' pass); and each seed's
    /// histories bitwise the same in groups of 1, 2 and 4.
    fn check(n: usize, modes: &[Mode]) {
        let fit = ModalFit::new(n, modes.to_vec()).unwrap();
        let dense = Dense::new(&fit);
        let steps = 61;
        let eight = histories::<8>(n, modes, steps);
        let mut z = vec![vec![0.0; dense.q]; 8];
        let mut m = z.clone();
        for (step, got) in eight.iter().enumerate() {
            for (s, (z, m)) in z.iter_mut().zip(&mut m).enumerate() {
                let lane: Vec<f64> = (0..n).map(|j| velocity(step, j, s)).collect();
                *z = dense.step(z, &lane);
                *m = dense.magnitude(m, &lane);
                let got: Vec<f64> = got.iter().map(|g| g.0[s]).collect();
                dense.assert_output(&got, z, m, 1e-14, &format!("step {step} seed {s}"));
            }
        }
        let lanes = |histories: Vec<Vec<Vec<f64>>>| {
            for (step, (narrow, wide)) in histories.iter().zip(&eight).enumerate() {
                for (j, (narrow, wide)) in narrow.iter().zip(wide).enumerate() {
                    assert_eq!(narrow[..], wide.0[..narrow.len()], "step {step} DOF {j}");
                }
            }
        };
        lanes(plain(histories::<1>(n, modes, steps)));
        lanes(plain(histories::<2>(n, modes, steps)));
        lanes(plain(histories::<4>(n, modes, steps)));
    }

    /// Histories as plain vectors, lane by lane.
    fn plain<const W: usize>(histories: Vec<Vec<Lanes<W>>>) -> Vec<Vec<Vec<f64>>>
    where
        Width<W>: Aligned,
    {
        histories
            .into_iter()
            .map(|step| step.into_iter().map(|l| l.0.to_vec()).collect())
            .collect()
    }

    #[test]
    fn damped_rotations_on_many_channels_give_the_dense_products() {
        // 11 channels of 1 to 4 damped rotations on 5 DOFs (two lane groups).
        let n = 5;
        let mut modes = Vec::new();
        for ch in 0..11 {
            for m in 0..1 + ch % 4 {
                let (r, t) = (0.95 - 0.01 * m as f64, 0.2 + 0.1 * (ch + m) as f64);
                let residue = [1.0 + 0.1 * m as f64, -0.4 + 0.05 * ch as f64];
                modes.push(mode(
                    r * t.cos(),
                    r * t.sin(),
                    residue,
                    ch % n,
                    (ch * 3) % n,
                ));
            }
        }
        check(n, &modes);
    }

    #[test]
    fn channels_with_the_same_modes_share_their_coefficients_not_their_states() {
        // Channels 0 -> 0 and 1 -> 1 with bitwise the same three modes (an entry
        // of two identical modules), and 2 -> 2 with its own two.
        let rotation = |r: f64, t: f64, c: f64, i: usize| {
            mode(r * t.cos(), r * t.sin(), [1.3 * c, (0.4 - c) * 1.3], i, i)
        };
        let same = |i: usize| -> Vec<Mode> {
            (0..3)
                .map(|m| {
                    rotation(
                        0.97 - 0.02 * m as f64,
                        0.3 + 0.2 * m as f64,
                        0.5 + m as f64,
                        i,
                    )
                })
                .collect()
        };
        let other = vec![rotation(0.9, 0.7, -1.0, 2), rotation(0.8, 1.1, 2.0, 2)];
        let parts = [same(0), same(1), other];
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
                    Lanes::new(std::array::from_fn(|s| {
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
        check(1, &[mode(0.9, 0.0, [1.5, 0.0], 0, 0)]);
    }

    #[test]
    fn real_poles_and_pairs_in_lane_groups_give_the_dense_products() {
        // 13 channels of 1 to 6 modes (real poles and pairs mixed, two groups
        // of eight lanes), on 4 inputs and outputs, dealt in no particular order.
        let n = 4;
        let mut modes = Vec::new();
        for channel in 0..13 {
            for m in 0..1 + (channel * 5) % 6 {
                let (r, t) = (0.9 - 0.01 * (channel + m) as f64, 0.1 + 0.05 * m as f64);
                let k = modes.len();
                let residue = [2.0 - 0.3 * k as f64, 1.7 - 0.3 * k as f64];
                let (input, output) = (channel % n, (channel / n) % n);
                modes.push(match (channel + m) % 2 {
                    0 => mode(r, 0.0, [residue[0], 0.0], input, output),
                    _ => mode(r * t.cos(), r * t.sin(), residue, input, output),
                });
            }
        }
        modes.reverse();
        check(n, &modes);
    }

    #[test]
    fn a_mode_off_the_fit_or_not_finite_is_refused() {
        let err = ModalFit::new(2, vec![mode(0.5, 0.0, [1.0, 0.0], 0, 2)]).unwrap_err();
        assert!(
            matches!(err, Error::Parameter { argument: "state_space", value, .. } if value == 2.0)
        );
        let err = ModalFit::new(2, vec![mode(0.5, f64::NAN, [1.0, 0.0], 0, 1)]).unwrap_err();
        assert!(
            matches!(err, Error::NonFinite { argument: "state_space", ref index, .. } if index == &[0])
        );
    }
}
