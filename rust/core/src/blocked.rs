//! The history sum `h_t = sum_{k=1}^{L} W_k v_{t-k}` of one dense group of
//! DOFs, evaluated exactly with the kernel read once per block of steps.
//!
//! Layout: lags `k = 1 .. L` are stored as one row-major `n x (L n)` matrix in
//! *reversed* lag order (column block `L - k` holds `W_k`), and the past
//! velocities oldest-first, so the history of a step is the kernel times the
//! last `L` velocities.
//!
//! Streaming the whole kernel every step is bound by memory bandwidth, so the
//! steps are taken in blocks of `b`. At the start of a block, the part of the
//! next `b` histories that uses velocities already known is one pass over the
//! kernel (the `b` windows overlap in the buffer, with the not-yet-known slots
//! zeroed): the kernel is read once per block, not once per step. Within the
//! block, each step adds the few lags that reach into the block's own new
//! velocities. The sum is the same, exact to round-off; only the order of the
//! additions differs. `b = 1` is the plain direct sum. The known part is
//! computed in tiles of steps and kernel rows sized to the vector path's
//! registers ([`Tiles`]); a tile changes which sums run together, not any
//! sum's order.
//!
//! Several inputs with the same kernel (identical modules, and the seeds of a
//! lock-step group) are its columns, [`LANES`] of them side by side in a
//! vector: each kernel entry is broadcast once for all of them. A single
//! column is vectorised down the rows instead, [`LANES`] rows a vector
//! ([`ReversedLags::down`]). A column's sums are a fixed sequence of fused
//! multiply-adds in lag order, its own and the same whatever the other
//! columns hold or how many there are, alone or among others.

use std::sync::{Arc, OnceLock};

use crate::simd::{LANES, Lanes, Path};

/// Most steps of a block whose known parts are summed together on AVX-512
/// (their windows' vectors loaded once for [`ROWS`] broadcasts).
const STEPS: usize = 8;
/// Kernel rows summed together on AVX-512.
const ROWS: usize = 2;
/// Steps of a block summed together one kernel row at a time, on the paths
/// with fewer vector registers (AVX2, NEON, the baseline), in blocks of as
/// many steps or more.
const ROW_STEPS: usize = 4;

/// The lags `W_1 .. W_L` in the layout the blocked sum reads, from the kernel
/// alone: made once per model ([`crate::memory::MemoryPlan`]) and shared by all
/// its sums.
#[derive(Debug)]
pub(crate) struct ReversedLags {
    n: usize,
    lags: usize,
    /// `n` rounded up to whole [`ROWS`].
    rows: usize,
    /// `W_k` in reversed lag order, row-major `rows x (lags n)` (the extra rows zero).
    data: Vec<f64>,
    /// The same for a single column ([`ReversedLags::down`]), made by its first sum.
    down: OnceLock<Vec<Lanes>>,
}

impl ReversedLags {
    /// From `weighted`, the lags `W_1 .. W_lags` row-major `(lags, n, n)`.
    pub(crate) fn new(weighted: &[f64], lags: usize, n: usize) -> Self {
        assert!(lags >= 1 && weighted.len() == lags * n * n);
        let rows = n.next_multiple_of(ROWS);
        let mut data = vec![0.0; rows * lags * n];
        for k in 1..=lags {
            let lag = &weighted[(k - 1) * n * n..k * n * n];
            for i in 0..n {
                data[i * lags * n + (lags - k) * n..][..n]
                    .copy_from_slice(&lag[i * n..(i + 1) * n]);
            }
        }
        Self {
            n,
            lags,
            rows,
            data,
            down: OnceLock::new(),
        }
    }

    /// The kernel [`LANES`] rows at a time, for a single column's sums
    /// vectorised down the rows: `[chunk (lags n) + q]` holds entry `q` of rows
    /// `chunk LANES ..` (the rows past `n` zero).
    fn down(&self) -> &[Lanes] {
        self.down.get_or_init(|| {
            let width = self.lags * self.n;
            let mut down = vec![Lanes::ZERO; self.n.div_ceil(LANES) * width];
            for i in 0..self.n {
                for (q, &w) in self.data[i * width..(i + 1) * width].iter().enumerate() {
                    down[(i / LANES) * width + q].0[i % LANES] = w;
                }
            }
            down
        })
    }
}

#[derive(Debug, Clone)]
pub(crate) struct BlockedSum {
    n: usize,
    cols: usize,
    lags: usize,
    block: usize,
    /// Steps summed together: [`STEPS`], or the power of two at least `block`.
    tile: usize,
    /// `block` rounded up to whole tiles (the extra steps' sums are not used).
    steps: usize,
    weighted: Arc<ReversedLags>,
    rows: usize,
    /// Per vector of [`LANES`] columns, `capacity` samples of `n` velocities,
    /// oldest-first: `[(g capacity + t) n + j]`; slot `newest` holds the latest one.
    buffer: Vec<Lanes>,
    capacity: usize,
    newest: usize,
    /// Known-velocity part of the current block's histories: `[(g steps + s) rows + i]`.
    known: Vec<Lanes>,
    /// Position of the next step within the block.
    in_block: usize,
    /// A step's histories of one vector of columns, `rows` of them (none for
    /// a single column, whose sums are [`BlockedSum::history_down`]'s).
    sums: Vec<Lanes>,
    /// A single column's velocities, `capacity` samples of `n`, oldest-first
    /// (`buffer` and `known` are then empty): its sums are vectorised down the
    /// rows ([`ReversedLags::down`]), in the same order.
    line: Vec<f64>,
    /// A single column's known parts, [`LANES`] rows a vector: `[s chunks + chunk]`.
    known_down: Vec<Lanes>,
}

impl BlockedSum {
    /// The sum of the lags `weighted` for `cols` inputs with `v0` (`[c n + j]`)
    /// as their first samples (earlier ones are zero), in blocks of `block` steps.
    pub(crate) fn new(weighted: Arc<ReversedLags>, cols: usize, block: usize, v0: &[f64]) -> Self {
        let (n, lags, rows) = (weighted.n, weighted.lags, weighted.rows);
        assert!(v0.len() == cols * n);
        let block = block.clamp(1, lags);
        let tile = block.next_power_of_two().min(STEPS);
        let steps = block.next_multiple_of(tile);
        // A block's windows reach `steps` samples past the newest.
        let capacity = 3 * lags + 2 * steps;
        let single = cols == 1;
        let vectors = if single { 0 } else { cols.div_ceil(LANES) };
        let mut sum = Self {
            n,
            cols,
            lags,
            block,
            tile,
            steps,
            weighted,
            rows,
            buffer: vec![Lanes::ZERO; vectors * capacity * n],
            capacity,
            newest: lags - 1,
            known: vec![Lanes::ZERO; vectors * steps * rows],
            in_block: 0,
            sums: vec![Lanes::ZERO; if single { 0 } else { rows }],
            line: vec![0.0; if single { capacity * n } else { 0 }],
            known_down: vec![Lanes::ZERO; if single { steps * n.div_ceil(LANES) } else { 0 }],
        };
        sum.write(lags - 1, v0);
        sum
    }

    /// `v[c n + j]` into sample slot `t` of every column.
    fn write(&mut self, t: usize, v: &[f64]) {
        let (n, capacity) = (self.n, self.capacity);
        if self.cols == 1 {
            self.line[t * n..(t + 1) * n].copy_from_slice(v);
            return;
        }
        for (c, v) in v.chunks_exact(n).enumerate() {
            let at = ((c / LANES) * capacity + t) * n;
            for (slot, &value) in self.buffer[at..at + n].iter_mut().zip(v) {
                slot.0[c % LANES] = value;
            }
        }
    }

    /// Records the newest velocities, `v[c n + j]` for column `c` (the buffer
    /// is compacted when full).
    pub(crate) fn push(&mut self, v: &[f64]) {
        let (n, lags, newest, capacity) = (self.n, self.lags, self.newest, self.capacity);
        let mut at = newest + 1;
        if newest + 1 + self.steps >= capacity {
            // Keep the last `lags` velocities, at the front; a block in
            // progress needs only the last `block <= lags` of them.
            for column in self.buffer.chunks_exact_mut(capacity * n) {
                column.copy_within((newest + 1 - lags) * n..(newest + 1) * n, 0);
            }
            if self.cols == 1 {
                self.line
                    .copy_within((newest + 1 - lags) * n..(newest + 1) * n, 0);
            }
            at = lags;
        }
        self.write(at, v);
        self.newest = at;
    }

    /// Starts a block: the histories of its steps from the velocities known now.
    fn start_block(&mut self) {
        if self.cols == 1 {
            return self.start_block_down();
        }
        let (n, lags, block, newest) = (self.n, self.lags, self.block, self.newest);
        let (capacity, steps, rows) = (self.capacity, self.steps, self.rows);
        let width = lags * n;
        for (column, known) in self
            .buffer
            .chunks_exact_mut(capacity * n)
            .zip(self.known.chunks_exact_mut(steps * rows))
        {
            // `push` keeps `steps` free slots after the newest velocity.
            column[(newest + 1) * n..(newest + block) * n].fill(Lanes::ZERO);
            let windows = &column[(newest + 1 - lags) * n..];
            let tiles = Tiles {
                kernel: &self.weighted.data,
                width,
                windows,
                n,
                steps,
                rows,
            };
            crate::simd::widest(
                #[inline(always)]
                |path| {
                    if path == Path::Avx512 || self.tile < ROW_STEPS {
                        tiles.in_row_pairs(self.tile, known);
                    } else {
                        tiles.row_by_row(known);
                    }
                },
            );
        }
    }

    /// Writes the histories `h_t` into `out[c n + i]`, `t` the number of
    /// velocities pushed (`v0` included); call once per step, before the next push.
    pub(crate) fn history(&mut self, out: &mut [f64]) {
        let (n, lags, newest, capacity) = (self.n, self.lags, self.newest, self.capacity);
        if self.in_block == 0 {
            self.start_block();
        }
        if self.cols == 1 {
            self.history_down(out);
            self.in_block = (self.in_block + 1) % self.block;
            return;
        }
        let (s, steps, rows) = (self.in_block, self.steps, self.rows);
        // The lags into this block's own velocities: the kernel's last `s`
        // column blocks (lags `s` down to 1) times the last `s` velocities.
        let (from, count) = ((lags - s) * n, s * n);
        for (g, (column, known)) in self
            .buffer
            .chunks_exact(capacity * n)
            .zip(self.known.chunks_exact(steps * rows))
            .enumerate()
        {
            let recent = &column[(newest + 1 - s) * n..(newest + 1) * n];
            let sums = &mut self.sums;
            crate::simd::widest(
                #[inline(always)]
                |_| {
                    // Two rows' chains at a time.
                    for top in (0..rows).step_by(ROWS) {
                        let at = |i: usize| &self.weighted.data[i * lags * n + from..][..count];
                        let (mut h0, mut h1) = (known[s * rows + top], known[s * rows + top + 1]);
                        for ((&w0, &w1), &v) in at(top).iter().zip(at(top + 1)).zip(recent) {
                            h0 = Lanes::splat(w0).mul_add(v, h0);
                            h1 = Lanes::splat(w1).mul_add(v, h1);
                        }
                        sums[top..top + ROWS].copy_from_slice(&[h0, h1]);
                    }
                },
            );
            for l in 0..LANES.min(self.cols - g * LANES) {
                let c = g * LANES + l;
                for (i, o) in out[c * n..(c + 1) * n].iter_mut().enumerate() {
                    *o = sums[i].0[l];
                }
            }
        }
        self.in_block = (s + 1) % self.block;
    }
}

impl BlockedSum {
    /// [`BlockedSum::start_block`] of a single column, down the rows: each
    /// row's known sums in lag order as the columns' are, `S` steps at a time
    /// (as many as the path's registers hold), [`LANES`] rows a vector.
    fn start_block_down(&mut self) {
        let (n, lags, block, newest, steps) =
            (self.n, self.lags, self.block, self.newest, self.steps);
        self.line[(newest + 1) * n..(newest + block) * n].fill(0.0);
        let windows = &self.line[(newest + 1 - lags) * n..];
        let (down, known) = (self.weighted.down(), &mut self.known_down);
        let tile = self.tile;
        crate::simd::widest(
            #[inline(always)]
            |path| {
                // `S` steps' sums, a kernel vector and a broadcast in registers.
                let fits = |s: usize| s <= tile && path.holds(s + 1, LANES, 1);
                let width = lags * n;
                if fits(8) {
                    down_known::<8>(down, width, windows, n, steps, known);
                } else if fits(4) {
                    down_known::<4>(down, width, windows, n, steps, known);
                } else if fits(2) {
                    down_known::<2>(down, width, windows, n, steps, known);
                } else {
                    down_known::<1>(down, width, windows, n, steps, known);
                }
            },
        );
    }

    /// [`BlockedSum::history`] of a single column, down the rows.
    fn history_down(&mut self, out: &mut [f64]) {
        let (n, lags, newest, s) = (self.n, self.lags, self.newest, self.in_block);
        let (from, count, width) = ((lags - s) * n, s * n, lags * n);
        let recent = &self.line[(newest + 1 - s) * n..(newest + 1) * n];
        let chunks = n.div_ceil(LANES);
        let (down, known) = (
            self.weighted.down(),
            &self.known_down[s * chunks..][..chunks],
        );
        crate::simd::widest(
            #[inline(always)]
            |_| {
                for (chunk, (&known, out)) in known.iter().zip(out.chunks_mut(LANES)).enumerate() {
                    let kernel = &down[chunk * width + from..][..count];
                    let mut h = known;
                    for (w, &v) in kernel.iter().zip(recent) {
                        h = w.mul_add(Lanes::splat(v), h);
                    }
                    out.copy_from_slice(&h.0[..out.len()]);
                }
            },
        );
    }
}

/// The known parts of a single column's `steps` histories, `S` steps at a
/// time: `known[s chunks + c] = sum_q down[c width + q] windows[s n + q]` over
/// the `width` entries in order, one fused multiply-add each. Call it inside
/// [`crate::simd::widest`].
#[inline(always)]
fn down_known<const S: usize>(
    down: &[Lanes],
    width: usize,
    windows: &[f64],
    n: usize,
    steps: usize,
    known: &mut [Lanes],
) {
    let chunks = n.div_ceil(LANES);
    for first in (0..steps).step_by(S) {
        let windows = &windows[first * n..][..width + (S - 1) * n];
        for (c, kernel) in down.chunks_exact(width).enumerate() {
            let mut sums = [Lanes::ZERO; S];
            for (q, w) in kernel.iter().enumerate() {
                for (s, sum) in sums.iter_mut().enumerate() {
                    *sum = w.mul_add(Lanes::splat(windows[s * n + q]), *sum);
                }
            }
            for (s, sum) in sums.into_iter().enumerate() {
                known[(first + s) * chunks + c] = sum;
            }
        }
    }
}

/// A block's known sums to compute: the reversed kernel (`rows` rows of
/// `width`), the velocities' windows (`n` a sample), and the `steps` of the block.
struct Tiles<'a> {
    kernel: &'a [f64],
    width: usize,
    windows: &'a [Lanes],
    n: usize,
    steps: usize,
    rows: usize,
}

impl Tiles<'_> {
    /// `known[s rows + i]`, the known part of step `s`'s history of row `i`,
    /// [`ROWS`] rows and `tile` steps at a time: sixteen vectors of sums at the
    /// most, which AVX-512's 32 registers hold. Call it inside
    /// [`crate::simd::widest`].
    #[inline(always)]
    fn in_row_pairs(&self, tile: usize, known: &mut [Lanes]) {
        let (width, n, rows) = (self.width, self.n, self.rows);
        for first in (0..self.steps).step_by(tile) {
            let windows = &self.windows[first * n..];
            for top in (0..rows).step_by(ROWS) {
                let kernel = &self.kernel[top * width..(top + ROWS) * width];
                let mut store = |sums: &[[Lanes; ROWS]]| {
                    for (s, sums) in sums.iter().enumerate() {
                        let at = (first + s) * rows + top;
                        known[at..at + ROWS].copy_from_slice(sums);
                    }
                };
                match tile {
                    8 => store(&eight_known_sums(kernel, width, windows, n)),
                    4 => store(&known_sums::<4>(kernel, width, windows, n)),
                    2 => store(&known_sums::<2>(kernel, width, windows, n)),
                    _ => store(&known_sums::<1>(kernel, width, windows, n)),
                }
            }
        }
    }

    /// [`Tiles::in_row_pairs`] one row and [`ROW_STEPS`] steps at a time (the
    /// block's steps a multiple of them): four vectors of sums, which fit AVX2's
    /// 16 registers (a vector of 8 lanes is two of them) and NEON's 32 (four),
    /// and are as many independent chains as two rows of two steps. The sums,
    /// and their order, are the same.
    #[inline(always)]
    fn row_by_row(&self, known: &mut [Lanes]) {
        let (width, n, rows) = (self.width, self.n, self.rows);
        for first in (0..self.steps).step_by(ROW_STEPS) {
            let windows = &self.windows[first * n..];
            for row in 0..rows {
                let kernel = &self.kernel[row * width..(row + 1) * width];
                let sums = row_sums::<ROW_STEPS>(kernel, windows, n);
                for (s, sum) in sums.into_iter().enumerate() {
                    known[(first + s) * rows + row] = sum;
                }
            }
        }
    }
}

/// The known parts of `S` consecutive steps for [`ROWS`] kernel rows:
/// `sums[s][r] = sum_k kernel[r][k] windows[s n + k]` over the `width` lags'
/// entries in order, one fused multiply-add each. Call it inside
/// [`crate::simd::widest`]. For short blocks; [`eight_known_sums`] is the
/// same for `S = 8` with its sixteen sums in named registers (an array of them
/// is kept on the stack, at 2.5 times the time).
#[inline(always)]
fn known_sums<const S: usize>(
    kernel: &[f64],
    width: usize,
    windows: &[Lanes],
    n: usize,
) -> [[Lanes; ROWS]; S] {
    let (top, bottom) = (&kernel[..width], &kernel[width..2 * width]);
    let windows = &windows[..width + (S - 1) * n];
    let mut sums = [[Lanes::ZERO; ROWS]; S];
    for (k, (&t, &b)) in top.iter().zip(bottom).enumerate() {
        let (t, b) = (Lanes::splat(t), Lanes::splat(b));
        for (s, [a, c]) in sums.iter_mut().enumerate() {
            let v = windows[s * n + k];
            *a = t.mul_add(v, *a);
            *c = b.mul_add(v, *c);
        }
    }
    sums
}

/// [`known_sums`] of one kernel row: `sums[s] = sum_k row[k] windows[s n + k]`.
#[inline(always)]
fn row_sums<const S: usize>(row: &[f64], windows: &[Lanes], n: usize) -> [Lanes; S] {
    let windows = &windows[..row.len() + (S - 1) * n];
    let mut sums = [Lanes::ZERO; S];
    for (k, &w) in row.iter().enumerate() {
        let w = Lanes::splat(w);
        for (s, sum) in sums.iter_mut().enumerate() {
            *sum = w.mul_add(windows[s * n + k], *sum);
        }
    }
    sums
}

/// [`known_sums`] of 8 steps.
#[inline(always)]
fn eight_known_sums(
    kernel: &[f64],
    width: usize,
    windows: &[Lanes],
    n: usize,
) -> [[Lanes; ROWS]; 8] {
    let (top, bottom) = (&kernel[..width], &kernel[width..2 * width]);
    let windows = &windows[..width + 7 * n];
    let z = Lanes::ZERO;
    let (mut a0, mut a1, mut a2, mut a3, mut a4, mut a5, mut a6, mut a7) = (z, z, z, z, z, z, z, z);
    let (mut b0, mut b1, mut b2, mut b3, mut b4, mut b5, mut b6, mut b7) = (z, z, z, z, z, z, z, z);
    for (k, (&t, &b)) in top.iter().zip(bottom).enumerate() {
        let (t, b) = (Lanes::splat(t), Lanes::splat(b));
        let v = |s: usize| windows[s * n + k];
        a0 = t.mul_add(v(0), a0);
        b0 = b.mul_add(v(0), b0);
        a1 = t.mul_add(v(1), a1);
        b1 = b.mul_add(v(1), b1);
        a2 = t.mul_add(v(2), a2);
        b2 = b.mul_add(v(2), b2);
        a3 = t.mul_add(v(3), a3);
        b3 = b.mul_add(v(3), b3);
        a4 = t.mul_add(v(4), a4);
        b4 = b.mul_add(v(4), b4);
        a5 = t.mul_add(v(5), a5);
        b5 = b.mul_add(v(5), b5);
        a6 = t.mul_add(v(6), a6);
        b6 = b.mul_add(v(6), b6);
        a7 = t.mul_add(v(7), a7);
        b7 = b.mul_add(v(7), b7);
    }
    [
        [a0, b0],
        [a1, b1],
        [a2, b2],
        [a3, b3],
        [a4, b4],
        [a5, b5],
        [a6, b6],
        [a7, b7],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared layout of the lags `weighted`, `(lags, n, n)`.
    fn lagged(weighted: &[f64], lags: usize, n: usize) -> Arc<ReversedLags> {
        Arc::new(ReversedLags::new(weighted, lags, n))
    }

    /// `(lags, n, n)` weights, `steps` velocities of `cols` columns and `v0`.
    fn case(lags: usize, n: usize, cols: usize, steps: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
        let weighted = (0..lags * n * n)
            .map(|k| ((k * 7 % 11) as f64 - 5.0) * (-0.05 * (k / (n * n)) as f64).exp())
            .collect();
        let velocities = (0..=steps)
            .map(|t| {
                (0..cols * n)
                    .map(|k| (0.3 * t as f64 + 1.7 * k as f64).sin())
                    .collect()
            })
            .collect();
        (weighted, velocities)
    }

    #[test]
    fn blocks_give_the_direct_sum_and_each_column_its_own_bits() {
        // Odd n (a padded row), a partial vector of columns, a block that is not
        // a whole number of summed steps, and compactions of the buffer.
        let (lags, n, cols, steps) = (20, 3, 11, 90);
        let (weighted, velocities) = case(lags, n, cols, steps);
        for block in [1, 2, 3, 5, 16] {
            check_blocks(&weighted, &velocities, (lags, n, cols, block));
        }
    }

    #[test]
    fn every_vector_path_gives_the_same_bits() {
        // Columns across the lanes, and a single one down the rows (11 rows:
        // a partial vector of them).
        for (n, cols) in [(5, 11), (11, 1)] {
            every_path_gives_the_same_bits(n, cols);
        }
    }

    fn every_path_gives_the_same_bits(n: usize, cols: usize) {
        let (lags, steps) = (40, 120);
        let (weighted, velocities) = case(lags, n, cols, steps);
        for block in [1, 3, 8, 32] {
            crate::simd::assert_same_bits_on_every_path(&format!("block {block}"), || {
                let mut sum =
                    BlockedSum::new(lagged(&weighted, lags, n), cols, block, &velocities[0]);
                let mut out = vec![0.0; cols * n];
                let mut all = Vec::new();
                for v in &velocities[1..] {
                    sum.history(&mut out);
                    all.extend_from_slice(&out);
                    sum.push(v);
                }
                all
            });
        }
    }

    #[test]
    fn tiles_of_row_pairs_and_of_single_rows_give_the_same_bits() {
        // The AVX-512 tiling and the others', side by side on whatever path this is.
        let (lags, n, steps): (usize, usize, usize) = (37, 5, 8);
        let rows = n.next_multiple_of(ROWS);
        let width = lags * n;
        let kernel: Vec<f64> = (0..rows * width)
            .map(|k| ((k * 13 % 17) as f64 - 8.0) / (1.0 + (k % width) as f64))
            .collect();
        let windows: Vec<Lanes> = (0..width + steps * n)
            .map(|k| Lanes::new(std::array::from_fn(|l| (0.37 * k as f64 + l as f64).cos())))
            .collect();
        let tiles = Tiles {
            kernel: &kernel,
            width,
            windows: &windows,
            n,
            steps,
            rows,
        };
        let mut pairs = vec![Lanes::ZERO; steps * rows];
        let mut singles = vec![Lanes::ZERO; steps * rows];
        for tile in [8, 4] {
            crate::simd::widest(|_| {
                tiles.in_row_pairs(tile, &mut pairs);
                tiles.row_by_row(&mut singles);
            });
            let bits = |sums: &[Lanes]| -> Vec<u64> {
                sums.iter().flat_map(|s| s.0.map(f64::to_bits)).collect()
            };
            assert_eq!(bits(&pairs), bits(&singles), "tile {tile}");
            assert!(pairs.iter().all(|s| s.0.iter().all(|v| *v != 0.0)));
        }
    }

    fn check_blocks(
        weighted: &[f64],
        velocities: &[Vec<f64>],
        (lags, n, cols, block): (usize, usize, usize, usize),
    ) {
        let steps = velocities.len() - 1;
        let mut all = BlockedSum::new(lagged(weighted, lags, n), cols, block, &velocities[0]);
        let mut alone: Vec<BlockedSum> = (0..cols)
            .map(|c| {
                BlockedSum::new(
                    lagged(weighted, lags, n),
                    1,
                    block,
                    &velocities[0][c * n..][..n],
                )
            })
            .collect();
        let mut out = vec![0.0; cols * n];
        for t in 1..=steps {
            all.history(&mut out);
            for c in 0..cols {
                for i in 0..n {
                    let mut direct = 0.0;
                    for k in 1..=lags.min(t) {
                        let v = &velocities[t - k][c * n..(c + 1) * n];
                        let row = &weighted[(k - 1) * n * n + i * n..][..n];
                        direct += row.iter().zip(v).map(|(w, v)| w * v).sum::<f64>();
                    }
                    let got = out[c * n + i];
                    assert!(
                        (got - direct).abs() <= 1e-13 * (1.0 + direct.abs()),
                        "t {t} c {c} i {i}: {got} vs {direct}"
                    );
                }
                let mut own = vec![0.0; n];
                alone[c].history(&mut own);
                assert_eq!(
                    own,
                    out[c * n..(c + 1) * n],
                    "t {t} c {c}: alone and together"
                );
                alone[c].push(&velocities[t][c * n..(c + 1) * n]);
            }
            all.push(&velocities[t]);
        }
    }
}
