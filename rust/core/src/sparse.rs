//! A matrix kept as its nonzeros row by row (compressed sparse rows), for
//! products with few nonzeros a row: a connector load reads the 12 DOF of the
//! two modules it joins, and the output matrices of a chain of modules are
//! mostly zeros.

/// The nonzeros of a row-major `rows x cols` matrix, row by row, in column order.
#[derive(Debug, Clone)]
pub(crate) struct SparseRows {
    /// Row `i`'s nonzeros are `columns[starts[i]..starts[i + 1]]` and the same of `values`.
    starts: Vec<usize>,
    columns: Vec<usize>,
    values: Vec<f64>,
}

impl SparseRows {
    /// From `data`, row-major with rows of `cols` entries.
    pub(crate) fn new(data: &[f64], cols: usize) -> Self {
        let mut sparse = Self {
            starts: vec![0],
            columns: Vec::new(),
            values: Vec::new(),
        };
        for row in data.chunks_exact(cols.max(1)) {
            for (k, &value) in row.iter().enumerate().filter(|(_, value)| **value != 0.0) {
                sparse.columns.push(k);
                sparse.values.push(value);
            }
            sparse.starts.push(sparse.columns.len());
        }
        sparse
    }

    /// `y += A x`, each row's terms added to `y_i` in column order.
    pub(crate) fn add_product(&self, x: &[f64], y: &mut [f64]) {
        for (i, y) in y.iter_mut().enumerate() {
            let range = self.starts[i]..self.starts[i + 1];
            let terms = self.columns[range.clone()].iter().zip(&self.values[range]);
            let mut sum = *y;
            for (&k, &a) in terms {
                sum += a * x[k];
            }
            *y = sum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_match_the_dense_sums() {
        // Every other entry zero, an empty row, and exact integer sums.
        let (rows, cols) = (5, 7);
        let dense: Vec<f64> = (0..rows * cols)
            .map(|k| {
                let (i, j) = (k / cols, k % cols);
                if i == 2 || (i + j) % 2 == 0 {
                    0.0
                } else {
                    (k % 9) as f64 - 4.0
                }
            })
            .collect();
        let x: Vec<f64> = (0..cols).map(|j| j as f64 - 3.0).collect();
        let mut y = vec![1.0; rows];
        SparseRows::new(&dense, cols).add_product(&x, &mut y);
        for i in 0..rows {
            let want: f64 = 1.0 + (0..cols).map(|j| dense[i * cols + j] * x[j]).sum::<f64>();
            assert_eq!(y[i], want, "row {i}");
        }
        assert_eq!(y[2], 1.0);
    }
}
