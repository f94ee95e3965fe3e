//! Products summed in a fixed order, bitwise the same on every processor and
//! vector path: the set-up's matrix products that fix a realisation (the
//! radiation kernel's Fourier integrals, a wave force, the connectors'
//! stretch), where a BLAS product sums in the order of the kernel the library
//! picks for the processor.

use crate::array::ArrayView;
use crate::error::Result;

/// `weights values` for a `(m, k)` and a `(k, n)` row-major matrix, row-major
/// `(m, n)`: each entry `sum_k weights[i, k] values[k, j]` summed in order of
/// `k` from zero, a correctly rounded product and sum a term (no fused
/// multiply-add, which Rust never forms by itself).
pub fn weighted_sum(weights: ArrayView<'_>, values: ArrayView<'_>) -> Result<Vec<f64>> {
    weights.check("weights", &[None, None], "(m, k)")?;
    let (m, k) = (weights.shape[0], weights.shape[1]);
    values.check(
        "values",
        &[Some(k), None],
        "(k, n), k the columns of `weights`",
    )?;
    let n = values.shape[1];
    let mut total = vec![0.0; m * n];
    if n == 0 || k == 0 {
        return Ok(total);
    }
    for (sum, weight) in total.chunks_exact_mut(n).zip(weights.data.chunks_exact(k)) {
        for (&w, row) in weight.iter().zip(values.data.chunks_exact(n)) {
            for (s, &v) in sum.iter_mut().zip(row) {
                *s += w * v;
            }
        }
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_are_added_in_order() {
        // 1e16 + 1 - 1e16 is 0 in order, 1 in another.
        let weights = [1e16, 1.0, -1e16];
        let values = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0];
        let got = weighted_sum(
            ArrayView::new(&weights, &[1, 3]),
            ArrayView::new(&values, &[3, 2]),
        )
        .unwrap();
        assert_eq!(got, [0.0, 0.0]);
    }

    #[test]
    fn shapes_that_do_not_meet_are_refused() {
        let err = weighted_sum(
            ArrayView::new(&[1.0; 6], &[2, 3]),
            ArrayView::new(&[1.0; 4], &[4, 1]),
        )
        .unwrap_err();
        assert!(err.to_string().contains("values"), "{err}");
        let err = weighted_sum(
            ArrayView::new(&[1.0; 6], &[6]),
            ArrayView::new(&[1.0; 6], &[6, 1]),
        )
        .unwrap_err();
        assert!(err.to_string().contains("weights"), "{err}");
    }
}
