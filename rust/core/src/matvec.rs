//! Small dense matrix-vector products for the per-step work (the stepper's
//! `S^{-1}` or gain, [`crate::iteration::Gain`]), in a fixed summation order whatever the vector extension.
//!
//! The matrix is stored column by column, each column as lane arrays (rows
//! padded with zeros to a multiple of [`LANES`]). `y = A x` takes up to four
//! lane arrays of rows at a time (32 rows, in registers) through all the
//! columns in order, summing the even and the odd columns apart (two chains,
//! half the latency) by fused multiply-adds ([`Lanes::mul_add`], one rounding
//! a term) and then together: `y_i = sum_even + sum_odd`.
//!
//! [`LaneMatrix::apply_across`] multiplies `W` vectors at once, lanes across
//! the vectors (a lock-step seed group's states, [`crate::lockstep`]): each
//! entry of `A` is broadcast once for all of them (as many rows at a time as
//! the vector path's registers hold, so each column's vector is loaded once
//! for that many broadcasts), and each lane
//! sums in the order above, so lane `l` is bitwise `apply` of the `l`-th
//! vector (and one lane is `apply` itself).

use faer::MatRef;

use crate::simd::{Aligned, LANES, Lanes, Width, flat, flat_mut};

/// Lane arrays of rows summed together in registers.
const CHUNK: usize = 4;

/// A dense `rows x cols` matrix laid out for [`LaneMatrix::apply`].
#[derive(Debug, Clone)]
pub(crate) struct LaneMatrix {
    rows: usize,
    cols: usize,
    /// Chunk by chunk of `CHUNK * LANES` rows (the last one maybe fewer,
    /// padded with zeros to a multiple of [`LANES`]), column by column.
    data: Vec<f64>,
}

impl LaneMatrix {
    pub(crate) fn new(a: MatRef<'_, f64>) -> Self {
        let (rows, cols) = (a.nrows(), a.ncols());
        let mut data = Vec::with_capacity(rows.next_multiple_of(LANES) * cols);
        for first in (0..rows).step_by(CHUNK * LANES) {
            let height = (CHUNK * LANES).min(rows.next_multiple_of(LANES) - first);
            for k in 0..cols {
                data.extend(
                    (first..first + height).map(|i| if i < rows { a[(i, k)] } else { 0.0 }),
                );
            }
        }
        Self { rows, cols, data }
    }

    /// Number of columns.
    pub(crate) fn cols(&self) -> usize {
        self.cols
    }

    /// `y = A x` (`x` of `cols`, `y` of `rows` entries).
    pub(crate) fn apply(&self, x: &[f64], y: &mut [f64]) {
        crate::simd::widest(
            #[inline(always)]
            |_| self.apply_down(x, y),
        );
    }

    /// [`LaneMatrix::apply`], vectorised down the rows: call it inside
    /// [`crate::simd::widest`].
    #[inline(always)]
    fn apply_down(&self, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.cols, "x has one entry a column");
        assert_eq!(y.len(), self.rows, "y has one entry a row");
        let mut at = 0;
        for first in (0..self.rows).step_by(CHUNK * LANES) {
            let data = &self.data[at..];
            let y = &mut y[first..self.rows.min(first + CHUNK * LANES)];
            at += self.cols
                * match y.len().div_ceil(LANES) {
                    1 => chunk::<LANES>(data, x, y),
                    2 => chunk::<{ 2 * LANES }>(data, x, y),
                    3 => chunk::<{ 3 * LANES }>(data, x, y),
                    _ => chunk::<{ CHUNK * LANES }>(data, x, y),
                };
        }
    }

    /// `y[i] = sum_k A_ik x[k]` lane by lane (`x` of `cols`, `y` of `rows`
    /// entries): lane `l` is bitwise [`LaneMatrix::apply`] of the vector of
    /// the `l`-th lanes. One lane (`W = 1`) is vectorised down the rows
    /// instead, as [`LaneMatrix::apply`]. Call it inside
    /// [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn apply_across<const W: usize>(&self, x: &[Lanes<W>], y: &mut [Lanes<W>])
    where
        Width<W>: Aligned,
    {
        if W == 1 {
            return self.apply_down(flat(x), flat_mut(y));
        }
        assert_eq!(x.len(), self.cols, "x has one entry a column");
        assert_eq!(y.len(), self.rows, "y has one entry a row");
        crate::simd::widest(
            #[inline(always)]
            |path| {
                // Each row's even and odd sums, a pair of columns' vectors and
                // two broadcasts in the path's registers.
                let fits = |rows: usize| path.holds(2 * rows + 2, W, 2);
                if fits(8) {
                    self.tiles_across::<W, 8>(x, y);
                } else if fits(4) {
                    self.tiles_across::<W, 4>(x, y);
                } else {
                    self.tiles_across::<W, 2>(x, y);
                }
            },
        );
    }

    /// [`LaneMatrix::apply_across`] in tiles of `R` rows (`R` divides
    /// [`LANES`]).
    #[inline(always)]
    fn tiles_across<const W: usize, const R: usize>(&self, x: &[Lanes<W>], y: &mut [Lanes<W>])
    where
        Width<W>: Aligned,
    {
        let mut at = 0;
        for first in (0..self.rows).step_by(CHUNK * LANES) {
            let height = (CHUNK * LANES).min(self.rows.next_multiple_of(LANES) - first);
            let data = &self.data[at..at + height * self.cols];
            for top in (0..height.min(self.rows - first)).step_by(R) {
                let end = self.rows.min(first + top + R);
                rows_across::<W, R>(data, height, top, x, &mut y[first + top..end]);
            }
            at += height * self.cols;
        }
    }
}

/// Rows `top..top + R` of a chunk `height` rows high (`data`, column by
/// column) times `W` vectors, into `y` (up to `R` of them), each row's even
/// and odd sums kept in registers; each column's vector is loaded once for
/// the `R` rows.
#[inline(always)]
fn rows_across<const W: usize, const R: usize>(
    data: &[f64],
    height: usize,
    top: usize,
    x: &[Lanes<W>],
    y: &mut [Lanes<W>],
) where
    Width<W>: Aligned,
{
    let rows = |column: &[f64]| -> [Lanes<W>; R] {
        let mut out = [Lanes::ZERO; R];
        for (out, &a) in out.iter_mut().zip(&column[top..top + R]) {
            *out = Lanes::splat(a);
        }
        out
    };
    let (mut even, mut odd) = ([Lanes::ZERO; R], [Lanes::ZERO; R]);
    for (xs, pair) in x.chunks_exact(2).zip(data.chunks_exact(2 * height)) {
        let (a, b) = pair.split_at(height);
        let (a, b) = (rows(a), rows(b));
        for (e, a) in even.iter_mut().zip(a) {
            *e = a.mul_add(xs[0], *e);
        }
        for (o, b) in odd.iter_mut().zip(b) {
            *o = b.mul_add(xs[1], *o);
        }
    }
    if let ([s], Some(column)) = (
        x.chunks_exact(2).remainder(),
        data.chunks_exact(height).last(),
    ) {
        for (e, a) in even.iter_mut().zip(rows(column)) {
            *e = a.mul_add(*s, *e);
        }
    }
    for ((y, e), o) in y.iter_mut().zip(even).zip(odd) {
        *y = e + o;
    }
}

/// `y = A x` for the `W` rows of a chunk (the first `y.len()`), from `data`
/// on; returns `W`.
#[inline(always)]
fn chunk<const W: usize>(data: &[f64], x: &[f64], y: &mut [f64]) -> usize
where
    Width<W>: Aligned,
{
    let (columns, _) = data[..W * x.len()].as_chunks::<W>();
    let mut even = Lanes::<W>::ZERO;
    let mut odd = Lanes::<W>::ZERO;
    let pairs = columns.chunks_exact(2);
    let last = pairs.remainder();
    for (pair, scales) in pairs.zip(x.chunks_exact(2)) {
        even = Lanes::new(pair[0]).mul_add(Lanes::splat(scales[0]), even);
        odd = Lanes::new(pair[1]).mul_add(Lanes::splat(scales[1]), odd);
    }
    if let ([column], Some(&s)) = (last, x.last()) {
        even = Lanes::new(*column).mul_add(Lanes::splat(s), even);
    }
    let sum = even + odd;
    y.copy_from_slice(&sum.0[..y.len()]);
    W
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn products_are_the_sums_of_even_and_odd_columns() {
        // Every shape up to past two chunks of rows, against the sum written
        // out in the documented order (so bitwise equal), and, with integer
        // entries (exact sums), against the plain product.
        for rows in [1, 5, 8, 9, 24, 30, 32, 33, 40, 64, 70] {
            for cols in [1, 2, 3, 7, 120] {
                let a = Mat::from_fn(rows, cols, |i, k| {
                    ((i * 7 + k * 13) % 17) as f64 - 8.0 + 0.1 * (i as f64 + 1.0).sqrt()
                });
                let x: Vec<f64> = (0..cols).map(|k| (k as f64 * 0.7).sin()).collect();
                let mut y = vec![f64::NAN; rows];
                LaneMatrix::new(a.as_ref()).apply(&x, &mut y);
                for i in 0..rows {
                    let (mut even, mut odd) = (0.0, 0.0);
                    for k in 0..cols {
                        let s = if k % 2 == 0 { &mut even } else { &mut odd };
                        *s = a[(i, k)].mul_add(x[k], *s);
                    }
                    assert_eq!(y[i], even + odd, "row {i} of {rows} x {cols}");
                }
                let a = Mat::from_fn(rows, cols, |i, k| ((i * 3 + k * 5) % 11) as f64 - 5.0);
                let x: Vec<f64> = (0..cols).map(|k| (k % 7) as f64 - 3.0).collect();
                LaneMatrix::new(a.as_ref()).apply(&x, &mut y);
                for i in 0..rows {
                    let want: f64 = (0..cols).map(|k| a[(i, k)] * x[k]).sum();
                    assert_eq!(y[i], want);
                }
            }
        }
    }

    /// Every lane of `apply_across` on `W` lanes, bitwise `apply` of that
    /// lane's vector.
    fn check_across<const W: usize>()
    where
        Width<W>: Aligned,
    {
        for (rows, cols) in [(1, 1), (6, 3), (30, 120), (33, 7), (70, 2)] {
            let a = Mat::from_fn(rows, cols, |i, k| ((i * 7 + k * 13) % 17) as f64 - 8.3);
            let matrix = LaneMatrix::new(a.as_ref());
            let x: Vec<Lanes<W>> = (0..cols)
                .map(|k| Lanes::new(std::array::from_fn(|l| ((k * 3 + l) as f64 * 0.7).sin())))
                .collect();
            let mut y = vec![Lanes::splat(f64::NAN); rows];
            crate::simd::widest(|_| matrix.apply_across(&x, &mut y));
            for l in 0..W {
                let lane: Vec<f64> = x.iter().map(|v| v.0[l]).collect();
                let mut want = vec![0.0; rows];
                matrix.apply(&lane, &mut want);
                for i in 0..rows {
                    assert_eq!(y[i].0[l], want[i], "row {i} lane {l} of {rows} x {cols}");
                }
            }
        }
    }

    #[test]
    fn products_across_lanes_are_the_products_of_each_lane() {
        // On every vector path: tiles of rows as its registers hold them.
        crate::simd::on_every_path(|| {
            check_across::<1>();
            check_across::<2>();
            check_across::<3>();
            check_across::<4>();
            check_across::<8>();
        });
    }
}
