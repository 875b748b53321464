//! M·x = b for the elastic model's 6×6 symmetric positive definite mass matrix, by LDLᵀ.

/// Solves M·x = b, M given by its upper triangle (`m[j][k]` for j ≤ k; the rest is not read).
/// None unless M is finite and positive definite with every pivot above 1e-12 of the largest
/// diagonal entry. A b too large for x gives an x that is not finite, for the caller to report
/// as the overflow it is (not as a singular M). LDLᵀ needs no square roots and, M being
/// positive definite, no pivoting: the loops have constant bounds and unroll.
#[inline(always)]
pub fn solve_symmetric(m: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
    let factor = SymmetricFactor::new(m);
    factor.is_positive_definite(m).then(|| factor.solve(b))
}

/// M = L·D·Lᵀ of a symmetric 6×6 M, for solves with many right-hand sides.
#[derive(Clone, Copy, Debug)]
pub struct SymmetricFactor {
    l: [[f64; 6]; 6],
    d: [f64; 6],
    /// 1/d, for the solves: products instead of divisions on their dependency chain.
    d_inverse: [f64; 6],
}

impl SymmetricFactor {
    /// From M's upper triangle; check [`SymmetricFactor::is_positive_definite`] before use.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // triangular index pairs
    pub fn new(m: &[[f64; 6]; 6]) -> SymmetricFactor {
        let mut l = [[0.0; 6]; 6];
        let mut d = [0.0; 6];
        let mut d_inverse = [0.0; 6];
        for j in 0..6 {
            let mut pivot = m[j][j];
            for k in 0..j {
                pivot -= l[j][k] * l[j][k] * d[k];
            }
            d[j] = pivot;
            let inverse = 1.0 / pivot;
            d_inverse[j] = inverse;
            for i in j + 1..6 {
                let mut sum = m[j][i];
                for k in 0..j {
                    sum -= l[i][k] * l[j][k] * d[k];
                }
                l[i][j] = sum * inverse;
            }
        }
        SymmetricFactor { l, d, d_inverse }
    }

    /// Every pivot above 1e-12 of M's largest diagonal entry (false for NaN).
    #[inline(always)]
    pub fn is_positive_definite(&self, m: &[[f64; 6]; 6]) -> bool {
        let largest = (0..6).map(|i| m[i][i].abs()).fold(0.0, f64::max);
        self.d.iter().all(|&p| p > 1e-12 * largest)
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // triangular index pairs
    pub fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let (l, d_inverse) = (&self.l, &self.d_inverse);
        let mut x = *b;
        for i in 1..6 {
            for k in 0..i {
                x[i] -= l[i][k] * x[k];
            }
        }
        for i in 0..6 {
            x[i] *= d_inverse[i];
        }
        for i in (0..5).rev() {
            for k in i + 1..6 {
                x[i] -= l[k][i] * x[k];
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::solve_symmetric;

    fn spd() -> [[f64; 6]; 6] {
        // AᵀA + I for a fixed A.
        let a: [[f64; 6]; 6] = core::array::from_fn(|i| core::array::from_fn(|k| ((i * 7 + k * 3) % 5) as f64 - 2.0));
        core::array::from_fn(|i| {
            core::array::from_fn(|k| (0..6).map(|r| a[r][i] * a[r][k]).sum::<f64>() + if i == k { 1.0 } else { 0.0 })
        })
    }

    #[test]
    fn solves_a_positive_definite_system() {
        let m = spd();
        let x_true = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
        let b: [f64; 6] = core::array::from_fn(|i| (0..6).map(|k| m[i][k] * x_true[k]).sum());
        let x = solve_symmetric(&m, &b).expect("positive definite");
        for (a, e) in x.iter().zip(x_true) {
            assert!((a - e).abs() < 1e-11, "{x:?}");
        }
        // Only the upper triangle is read.
        let mut upper = m;
        for (i, row) in upper.iter_mut().enumerate() {
            for below in &mut row[..i] {
                *below = f64::NAN;
            }
        }
        assert_eq!(solve_symmetric(&upper, &b), Some(x));
    }

    #[test]
    fn an_indefinite_or_non_finite_matrix_has_no_solution() {
        let mut m = spd();
        m[3][3] = -50.0;
        assert_eq!(solve_symmetric(&m, &[1.0; 6]), None);
        let mut nan = spd();
        nan[1][4] = f64::NAN;
        assert_eq!(solve_symmetric(&nan, &[1.0; 6]), None);
        let zero = [[0.0; 6]; 6];
        assert_eq!(solve_symmetric(&zero, &[1.0; 6]), None);
        let mut infinite = spd();
        infinite[2][2] = f64::INFINITY;
        assert_eq!(solve_symmetric(&infinite, &[1.0; 6]), None);
    }

    #[test]
    fn a_right_hand_side_too_large_overflows_the_solution_not_the_matrix() {
        // M's eigenvalues lie in [1e-3, 0.15] (AᵀA + I, trace at most 150, scaled): some
        // component of x is at least |b|/(0.15·√6), beyond the largest double.
        let small = spd().map(|row| row.map(|v| 1e-3 * v));
        let x = solve_symmetric(&small, &[1.7e308; 6]).expect("M is fine");
        assert!(x.iter().any(|v| !v.is_finite()), "{x:?}");
    }
}
