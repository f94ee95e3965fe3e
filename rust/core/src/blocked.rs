//! The history sum `h_t = sum_{k=1}^{L} W_k v_{t-k}` of one dense group of
//! DOFs, evaluated exactly with the kernel read once per block of steps.
//!
//! Layout: lags `k = 1 .. L` are stored as one row-major `n x (L n)` matrix in
//! *reversed* lag order (column block `L - k` holds `W_k`), and the past
//! velocities oldest-first in a flat buffer, so the history of a step is one
//! matrix-vector product of the kernel with the last `L` velocities.
//!
//! Streaming the whole kernel every step is bound by memory bandwidth, so the
//! steps are taken in blocks of `b`. At the start of a block, the part of the
//! next `b` histories that uses velocities already known is one matrix-matrix
//! product (the `b` windows are overlapping columns of the buffer, with the
//! not-yet-known slots zeroed): the kernel is read once per block, not once
//! per step. Within the block, each step adds the few lags that reach into the
//! block's own new velocities. The sum is the same, exact to round-off; only
//! the order of the additions differs. `b = 1` is the plain direct sum.
//!
//! Several inputs with the same kernel (identical modules, and the seeds of a
//! lock-step group) are its columns: the kernel is stored once and read for
//! all of them, a block's known part one product per column and a step's
//! lags into its own block one product for all the columns. A column's sums
//! depend on the number of columns (the products' shapes), not on the others'
//! values.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

#[derive(Debug, Clone)]
pub(crate) struct BlockedSum {
    n: usize,
    cols: usize,
    lags: usize,
    block: usize,
    /// `W_k` in reversed lag order, row-major `n x (lags n)`.
    weighted: Vec<f64>,
    /// Per column, `capacity` velocities oldest-first; slot `newest` holds the latest one.
    buffer: Vec<f64>,
    capacity: usize,
    newest: usize,
    /// Known-velocity part of the current block's histories, column-major
    /// `n x (cols block)`, column `c`'s from column `c block` on.
    known: Vec<f64>,
    /// Position of the next step within the block.
    in_block: usize,
}

impl BlockedSum {
    /// From `weighted`, the lags `W_1 .. W_lags` row-major `(lags, n, n)`, for
    /// `cols` inputs with `v0` (`[c n + j]`) as their first samples (earlier
    /// ones are zero), in blocks of `block` steps.
    pub(crate) fn new(
        weighted: &[f64],
        lags: usize,
        n: usize,
        cols: usize,
        block: usize,
        v0: &[f64],
    ) -> Self {
        assert!(lags >= 1 && weighted.len() == lags * n * n && v0.len() == cols * n);
        let block = block.clamp(1, lags);
        let mut reversed = vec![0.0; n * lags * n];
        for k in 1..=lags {
            let lag = &weighted[(k - 1) * n * n..k * n * n];
            for i in 0..n {
                reversed[i * lags * n + (lags - k) * n..][..n]
                    .copy_from_slice(&lag[i * n..(i + 1) * n]);
            }
        }
        let capacity = 3 * lags + 2 * block;
        let mut sum = Self {
            n,
            cols,
            lags,
            block,
            weighted: reversed,
            buffer: vec![0.0; cols * capacity * n],
            capacity,
            newest: lags - 1,
            known: vec![0.0; n * cols * block],
            in_block: 0,
        };
        for (c, v0) in v0.chunks_exact(n).enumerate() {
            sum.column_mut(c)[(lags - 1) * n..lags * n].copy_from_slice(v0);
        }
        sum
    }

    fn column_mut(&mut self, c: usize) -> &mut [f64] {
        let size = self.capacity * self.n;
        &mut self.buffer[c * size..(c + 1) * size]
    }

    /// Records the newest velocities, `v[c n + j]` for column `c` (the buffer
    /// is compacted when full).
    pub(crate) fn push(&mut self, v: &[f64]) {
        let (n, lags, newest) = (self.n, self.lags, self.newest);
        let full = newest + 1 + self.block >= self.capacity;
        for (c, v) in v.chunks_exact(n).enumerate() {
            let column = self.column_mut(c);
            let mut at = newest + 1;
            if full {
                // Keep the last `lags` velocities, at the front; a block in
                // progress needs only the last `block <= lags` of them.
                column.copy_within((newest + 1 - lags) * n..(newest + 1) * n, 0);
                at = lags;
            }
            column[at * n..(at + 1) * n].copy_from_slice(v);
        }
        self.newest = if full { lags } else { newest + 1 };
    }

    /// The kernel's last `count` column blocks: lags `count` down to 1.
    fn newest_lags(&self, count: usize) -> MatRef<'_, f64> {
        let n = self.n;
        let all = MatRef::from_row_major_slice(&self.weighted, n, self.lags * n);
        all.subcols((self.lags - count) * n, count * n)
    }

    /// Starts a block: the histories of its steps from the velocities known now.
    fn start_block(&mut self) {
        let (n, lags, block, newest) = (self.n, self.lags, self.block, self.newest);
        let size = self.capacity * n;
        for c in 0..self.cols {
            // `push` keeps `block` free slots after the newest velocity.
            let column = &mut self.buffer[c * size..(c + 1) * size];
            column[(newest + 1) * n..(newest + block) * n].fill(0.0);
            let windows = MatRef::from_column_major_slice_with_stride(
                &column[(newest + 1 - lags) * n..],
                lags * n,
                block,
                n,
            );
            let kernel = MatRef::from_row_major_slice(&self.weighted, n, lags * n);
            matmul(
                MatMut::from_column_major_slice_mut(
                    &mut self.known[c * block * n..(c + 1) * block * n],
                    n,
                    block,
                ),
                Accum::Replace,
                kernel,
                windows,
                1.0,
                Par::Seq,
            );
        }
    }

    /// Writes the histories `h_t` into `out[c n + i]`, `t` the number of
    /// velocities pushed (`v0` included); call once per step, before the next push.
    pub(crate) fn history(&mut self, out: &mut [f64]) {
        let (n, newest) = (self.n, self.newest);
        if self.in_block == 0 {
            self.start_block();
        }
        let s = self.in_block;
        for (c, out) in out.chunks_exact_mut(n).enumerate() {
            let at = (c * self.block + s) * n;
            out.copy_from_slice(&self.known[at..at + n]);
        }
        if s > 0 {
            // The lags into this block's own velocities, all columns at once:
            // their last `s` velocities are a column a `capacity n` apart.
            let stride = self.capacity * n;
            let recent = MatRef::from_column_major_slice_with_stride(
                &self.buffer[(newest + 1 - s) * n..],
                s * n,
                self.cols,
                stride,
            );
            matmul(
                MatMut::from_column_major_slice_mut(out, n, self.cols),
                Accum::Add,
                self.newest_lags(s),
                recent,
                1.0,
                Par::Seq,
            );
        }
        self.in_block = (s + 1) % self.block;
    }
}
