//! Dense kernels for the active-set KKT solves.

// Dense linear algebra reads best with row and column indices.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

/// Solves S·z = r in place for the leading `m` × `m` block of the symmetric S, whose lower
/// triangle is filled, by Cholesky; false unless S is positive definite there.
pub(crate) fn cholesky_solve<const M: usize>(
    s: &mut [[f64; M]; M],
    r: &mut [f64; M],
    m: usize,
) -> bool {
    for j in 0..m {
        let diagonal = s[j][j];
        let d = diagonal - (0..j).map(|k| s[j][k] * s[j][k]).sum::<f64>();
        // A pivot lost to rounding: the active rows are dependent.
        if d.is_nan() || d <= 1e-13 * diagonal.abs() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        s[j][j] = d;
        for i in j + 1..m {
            s[i][j] = (s[i][j] - (0..j).map(|k| s[i][k] * s[j][k]).sum::<f64>()) / d;
        }
    }
    for i in 0..m {
        r[i] = (r[i] - (0..i).map(|k| s[i][k] * r[k]).sum::<f64>()) / s[i][i];
    }
    for i in (0..m).rev() {
        r[i] = (r[i] - (i + 1..m).map(|k| s[k][i] * r[k]).sum::<f64>()) / s[i][i];
    }
    true
}

/// Solves the leading `k` × `k` system of `a`·x = `b` in place by Gaussian elimination with
/// partial pivoting; x is left in `b`. False when the system is singular. The elimination runs
/// down columns, in the matrix's own (column-major) order.
pub(crate) fn lu_solve_in_place(a: &mut DMatrix<f64>, b: &mut [f64], k: usize) -> bool {
    let ld = a.nrows();
    let m = a.as_mut_slice();
    for c in 0..k {
        let col = c * ld;
        let (mut pivot, mut best) = (c, m[col + c].abs());
        for r in c + 1..k {
            if m[col + r].abs() > best {
                pivot = r;
                best = m[col + r].abs();
            }
        }
        // NaN pivots count as singular.
        if best.is_nan() || best <= 1e-13 {
            return false;
        }
        if pivot != c {
            for j in c..k {
                m.swap(j * ld + pivot, j * ld + c);
            }
            b.swap(pivot, c);
        }
        let d = m[col + c];
        for r in c + 1..k {
            m[col + r] /= d;
        }
        for j in c + 1..k {
            let top = m[j * ld + c];
            if top != 0.0 {
                let (left, right) = m.split_at_mut(j * ld);
                let factors = &left[col + c + 1..col + k];
                for (v, f) in right[c + 1..k].iter_mut().zip(factors) {
                    *v -= f * top;
                }
            }
        }
        let bc = b[c];
        for r in c + 1..k {
            b[r] -= m[col + r] * bc;
        }
    }
    for c in (0..k).rev() {
        let mut v = b[c];
        for j in c + 1..k {
            v -= m[j * ld + c] * b[j];
        }
        b[c] = v / m[c * ld + c];
    }
    true
}
