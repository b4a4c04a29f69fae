//! 7x7 dense linear algebra for Gaussian densities in joint space: a Cholesky factorisation and
//! the two quantities every log-density needs (log-determinant and squared Mahalanobis norm).
//! Hand-written because the matrices are tiny and fixed-size; going through ndarray/linfa-linalg
//! for each of the 40x40 overlap pairs would allocate for nothing.

/// Dimension of the joint space (Franka Panda: 7 revolute joints).
pub const DIM: usize = 7;

/// A 7x7 matrix, row-major: `m[row][col]`.
pub type Mat7 = [[f64; DIM]; DIM];

/// ln(2 pi).
pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A pivot of the Cholesky factorisation that was not strictly positive (or not finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NotPositiveDefinite {
    pub pivot: usize,
    pub value: f64,
}

/// Lower-triangular `L` with `L L^T = a`. Reads only the lower triangle of `a` (callers pass
/// symmetric matrices). Fails if a pivot is `<= 0` or not finite, i.e. `a` is not (numerically)
/// positive definite.
pub(crate) fn cholesky(a: &Mat7) -> Result<Mat7, NotPositiveDefinite> {
    let mut l = [[0.0; DIM]; DIM];
    for j in 0..DIM {
        let d = a[j][j] - l[j][..j].iter().map(|x| x * x).sum::<f64>();
        // `d > 0.0` is false for NaN, which a plain `d <= 0.0` test would let through.
        let positive = d > 0.0 && d.is_finite();
        if !positive {
            return Err(NotPositiveDefinite { pivot: j, value: d });
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in (j + 1)..DIM {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = s / ljj;
        }
    }
    Ok(l)
}

/// sum_k ln L_kk = 0.5 ln det(L L^T).
pub(crate) fn half_log_det(l: &Mat7) -> f64 {
    (0..DIM).map(|k| l[k][k].ln()).sum()
}

/// ||L^{-1} r||^2 = r^T (L L^T)^{-1} r, by forward substitution.
pub(crate) fn mahalanobis_sq(l: &Mat7, r: &[f64; DIM]) -> f64 {
    let mut y = [0.0; DIM];
    let mut sq = 0.0;
    for i in 0..DIM {
        let mut s = r[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
        sq += y[i] * y[i];
    }
    sq
}

/// ln sum_i exp(v_i), stable (max subtracted first); `-inf` for an empty or all `-inf` slice.
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd() -> Mat7 {
        // A = B B^T + I for a fixed B: symmetric positive definite with off-diagonal terms.
        let mut b = [[0.0; DIM]; DIM];
        for (i, row) in b.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.5;
            }
        }
        let mut a = [[0.0; DIM]; DIM];
        for i in 0..DIM {
            for j in 0..DIM {
                a[i][j] = (0..DIM).map(|k| b[i][k] * b[j][k]).sum::<f64>();
            }
            a[i][i] += 1.0;
        }
        a
    }

    #[test]
    fn cholesky_reconstructs_the_matrix() {
        let a = spd();
        let l = cholesky(&a).unwrap();
        for i in 0..DIM {
            for j in 0..DIM {
                let v: f64 = (0..DIM).map(|k| l[i][k] * l[j][k]).sum();
                assert!((v - a[i][j]).abs() < 1e-12, "({i},{j}): {v} vs {}", a[i][j]);
            }
            assert!(l[i][(i + 1)..].iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        let mut a = spd();
        a[3][3] = -1.0;
        assert_eq!(cholesky(&a).unwrap_err().pivot, 3);
        let mut b = spd();
        b[0][0] = f64::NAN;
        assert_eq!(cholesky(&b).unwrap_err().pivot, 0);
    }

    #[test]
    fn log_sum_exp_is_stable() {
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
    }
}
