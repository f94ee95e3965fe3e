//! A matrix kept as its nonzero columns per block of [`LANES`] rows, for
//! products with few nonzeros a row: a connector load reads the 12 DOF of the
//! two modules it joins, the output matrices of a chain of modules are
//! mostly zeros, and so are its stiffness and damping in the implicit step's
//! residual ([`crate::iteration::Gain`]).
//! [`SparseLanes::add_product_across`] takes `W` vectors at once, lanes across
//! the vectors (a lock-step seed group's states).

use crate::simd::{Aligned, LANES, Lanes, Width};

/// The nonzero columns of a row-major `rows x cols` matrix, block of
/// [`LANES`] rows by block: for each block, the columns with a nonzero in it,
/// in order, each with the block's [`LANES`] entries (zero past `rows`).
#[derive(Debug, Clone)]
pub(crate) struct SparseLanes {
    rows: usize,
    cols: usize,
    /// Block `b`'s columns are `columns[starts[b]..starts[b + 1]]`, and the same of `values`.
    starts: Vec<usize>,
    columns: Vec<usize>,
    values: Vec<Lanes>,
    /// The rows four by four (for [`SparseLanes::add_product_across`]): quad
    /// `q`'s terms are `quad_terms[quads[q]..quads[q + 1]]`, the `t`-th
    /// holding each of its rows' `t`-th nonzero `(column, value)` in column
    /// order, `(0, 0.0)` past a row's last (and for rows past `rows`).
    quads: Vec<usize>,
    quad_terms: Vec<[(usize, f64); QUAD]>,
}

/// Rows whose sums [`SparseLanes::add_product_across`] runs together (four
/// independent chains of multiply-adds, against one a row).
const QUAD: usize = 4;

impl SparseLanes {
    /// From `data`, row-major with rows of `cols` entries.
    pub(crate) fn new(data: &[f64], cols: usize) -> Self {
        let rows: Vec<&[f64]> = data.chunks_exact(cols.max(1)).collect();
        let mut sparse = Self {
            rows: rows.len(),
            cols,
            starts: vec![0],
            columns: Vec::new(),
            values: Vec::new(),
            quads: vec![0],
            quad_terms: Vec::new(),
        };
        for quad in rows.chunks(QUAD) {
            let terms: Vec<Vec<(usize, f64)>> = quad
                .iter()
                .map(|row| {
                    let nonzeros = row.iter().enumerate().filter(|&(_, &a)| a != 0.0);
                    nonzeros.map(|(k, &a)| (k, a)).collect()
                })
                .collect();
            let length = terms.iter().map(Vec::len).max().unwrap_or(0);
            sparse.quad_terms.extend((0..length).map(|t| {
                std::array::from_fn(|r| {
                    terms
                        .get(r)
                        .and_then(|row| row.get(t).copied())
                        .unwrap_or((0, 0.0))
                })
            }));
            sparse.quads.push(sparse.quad_terms.len());
        }
        for block in rows.chunks(LANES) {
            for k in 0..cols {
                let column =
                    Lanes::new(std::array::from_fn(|l| block.get(l).map_or(0.0, |r| r[k])));
                if column != Lanes::ZERO {
                    sparse.columns.push(k);
                    sparse.values.push(column);
                }
            }
            sparse.starts.push(sparse.columns.len());
        }
        sparse
    }

    /// Number of columns.
    pub(crate) fn cols(&self) -> usize {
        self.cols
    }

    /// Multiply-adds of [`SparseLanes::add_product_across`] a lane: four
    /// rows at a time, each as many as the longest of the four.
    pub(crate) fn terms(&self) -> usize {
        QUAD * self.quad_terms.len()
    }

    /// `y += A x`, each `y_i` adding its row's terms in column order by fused
    /// multiply-adds (the zeros of a column kept for the others in its block
    /// add nothing).
    pub(crate) fn add_product(&self, x: &[f64], y: &mut [f64]) {
        assert_eq!((x.len(), y.len()), (self.cols, self.rows), "product shapes");
        crate::simd::widest(
            #[inline(always)]
            |_| {
                for (b, y) in y.chunks_mut(LANES).enumerate() {
                    let mut sum = Lanes::ZERO;
                    sum.0[..y.len()].copy_from_slice(y);
                    let range = self.starts[b]..self.starts[b + 1];
                    let terms = self.columns[range.clone()].iter().zip(&self.values[range]);
                    for (&k, &a) in terms {
                        sum = a.mul_add(Lanes::splat(x[k]), sum);
                    }
                    y.copy_from_slice(&sum.0[..y.len()]);
                }
            },
        );
    }
}

impl SparseLanes {
    /// `y[i] += sum_k A_ik x[k]` lane by lane (`x` of `cols`, `y` of `rows`
    /// entries), each row adding its nonzero terms in column order, four rows
    /// at a time, the same operations in the same order whatever `W`. Lane `l`
    /// is bitwise [`SparseLanes::add_product`] of the `l`-th lanes but for the
    /// sign of a zero sum: the zero terms each adds for the other rows can turn
    /// a sum that is -0 (a -0 start, or a negative product's underflow) into
    /// +0. Call it inside [`crate::simd::widest`].
    #[inline(always)]
    pub(crate) fn add_product_across<const W: usize>(&self, x: &[Lanes<W>], y: &mut [Lanes<W>])
    where
        Width<W>: Aligned,
    {
        assert_eq!((x.len(), y.len()), (self.cols, self.rows), "product shapes");
        for (q, y) in y.chunks_mut(QUAD).enumerate() {
            let sum = |r: usize| y.get(r).copied().unwrap_or(Lanes::ZERO);
            let (mut s0, mut s1, mut s2, mut s3) = (sum(0), sum(1), sum(2), sum(3));
            for &[(k0, a0), (k1, a1), (k2, a2), (k3, a3)] in
                &self.quad_terms[self.quads[q]..self.quads[q + 1]]
            {
                s0 = Lanes::splat(a0).mul_add(x[k0], s0);
                s1 = Lanes::splat(a1).mul_add(x[k1], s1);
                s2 = Lanes::splat(a2).mul_add(x[k2], s2);
                s3 = Lanes::splat(a3).mul_add(x[k3], s3);
            }
            for (y, sum) in y.iter_mut().zip([s0, s1, s2, s3]) {
                *y = sum;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_match_the_dense_sums() {
        // Every other entry zero, an empty row, two blocks of rows (the second
        // short), and sums in column order.
        let (rows, cols) = (13, 7);
        let dense: Vec<f64> = (0..rows * cols)
            .map(|k| {
                let (i, j) = (k / cols, k % cols);
                if i == 2 || (i + j) % 2 == 0 {
                    0.0
                } else {
                    (k % 9) as f64 - 4.5 + 0.01 * k as f64
                }
            })
            .collect();
        let x: Vec<f64> = (0..cols).map(|j| (j as f64 + 0.5).sin()).collect();
        let mut y = vec![1.0; rows];
        SparseLanes::new(&dense, cols).add_product(&x, &mut y);
        for i in 0..rows {
            let mut want = 1.0;
            for j in (0..cols).filter(|&j| dense[i * cols + j] != 0.0) {
                want = dense[i * cols + j].mul_add(x[j], want);
            }
            assert_eq!(y[i], want, "row {i}");
        }
        assert_eq!(y[2], 1.0);
    }

    #[test]
    fn products_across_lanes_are_the_products_of_each_lane() {
        let (rows, cols) = (13, 7);
        let dense: Vec<f64> = (0..rows * cols)
            .map(|k| {
                if k % 3 == 0 {
                    0.0
                } else {
                    (k % 9) as f64 - 4.5
                }
            })
            .collect();
        let sparse = SparseLanes::new(&dense, cols);
        let x: Vec<Lanes<2>> = (0..cols)
            .map(|j| Lanes::new([(j as f64).sin(), (j as f64).cos() * 1e3]))
            .collect();
        let mut y = vec![Lanes::new([0.5, -2.0]); rows];
        crate::simd::widest(|_| sparse.add_product_across(&x, &mut y));
        for l in 0..2 {
            let lane: Vec<f64> = x.iter().map(|v| v.0[l]).collect();
            let mut want = vec![[0.5, -2.0][l]; rows];
            sparse.add_product(&lane, &mut want);
            for i in 0..rows {
                assert_eq!(y[i].0[l], want[i], "row {i} lane {l}");
            }
        }
    }
}
