//! Jᵀ·x = b for the 6×6 Jacobian, and J⁻ᵀ, by Gaussian elimination with partial pivoting.
//!
//! Generic over [`Real`] so that the generator can count its operations by running it on a
//! counting number type; for f64 every loop has constant bounds and unrolls into straight-line
//! code whose rows stay in registers.

use core::ops::{Add, Div, Mul, Sub};

/// What the solve needs of a number.
pub trait Real:
    Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    fn from_f64(value: f64) -> Self;
    fn abs(self) -> Self;
    fn max(self, other: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn from_f64(value: f64) -> f64 {
        value
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        f64::max(self, other)
    }
}

/// Solves Jᵀ·x = b, and gives |det J| (the pivots' product, for a cheap bound on the condition
/// number); None if J is singular: a pivot at most 1e-12 of the largest (each pivot is its
/// column's largest entry left). No early exit: a zero pivot only yields non-finite values,
/// which the one final check discards, so the elimination has no data-dependent exits.
#[inline(always)]
pub fn solve_transposed<T: Real>(jacobian: &[[T; 6]; 6], b: &[T; 6]) -> Option<([T; 6], T)> {
    // Row i of the augmented matrix [Jᵀ | b].
    let mut rows: [[T; 7]; 6] =
        core::array::from_fn(|i| core::array::from_fn(|j| if j < 6 { jacobian[j][i] } else { b[i] }));
    let inverse_pivots = eliminate_columns(&mut rows);
    let x = back_substitute(&rows, &inverse_pivots);
    regular(&rows).then(|| (x, pivots_product(&rows)))
}

/// J⁻ᵀ, None if J is singular or not finite (as in [`solve_transposed`]): the elimination of
/// [Jᵀ | I] and six back substitutions, straight-line code like the solve.
#[inline(always)]
pub fn inverse_transposed(jacobian: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut rows: [[f64; 12]; 6] =
        core::array::from_fn(|i| core::array::from_fn(|j| if j < 6 { jacobian[j][i] } else { f64::from(j - 6 == i) }));
    let inverse_pivots = eliminate_columns(&mut rows);
    let x = back_substitute_rows::<6, 12>(&rows, &inverse_pivots);
    (regular(&rows) && x.as_flattened().iter().all(|v| v.is_finite())).then_some(x)
}

/// [`solve_transposed`] and [`inverse_transposed`] from one elimination of [Jᵀ | b | I]: each
/// column gets the same operations as in its own, so the bits are theirs, and the pivots are
/// found once. None where the solve would be; the inverse None where it alone would be (a
/// regular J whose inverse overflows).
#[inline(always)]
#[allow(clippy::type_complexity)] // the solve's pair and the inverse
pub fn solve_and_inverse_transposed(
    jacobian: &[[f64; 6]; 6],
    b: &[f64; 6],
) -> Option<([f64; 6], f64, Option<[[f64; 6]; 6]>)> {
    // And a column of zeros: rows of 14 split into whole pairs, where 13 had an AVX build pad
    // a pair with a `vmovq` that valgrind 3.19 cannot decode. The identity's zeros are a value
    // the compiler cannot see: as constants, the pivots' swaps became branches that padded
    // pairs with that `vmovq` again. The same operations either way.
    let zero = core::hint::black_box(0.0);
    let mut rows: [[f64; 14]; 6] = core::array::from_fn(|i| {
        core::array::from_fn(|j| match j {
            0..6 => jacobian[j][i],
            6 => b[i],
            7..13 if j - 7 == i => 1.0,
            _ => zero,
        })
    });
    let inverse_pivots = eliminate_columns(&mut rows);
    let x = back_substitute(&rows, &inverse_pivots);
    let inverse = back_substitute_rows::<7, 14>(&rows, &inverse_pivots);
    let inverse = inverse.as_flattened().iter().all(|v| v.is_finite()).then_some(inverse);
    regular(&rows).then(|| (x, pivots_product(&rows), inverse))
}

/// |det J|: the product of the eliminated matrix's pivots.
#[inline(always)]
fn pivots_product<T: Real, const W: usize>(rows: &[[T; W]; 6]) -> T {
    let magnitude = |k: usize| rows[k][k].abs();
    (magnitude(0) * magnitude(1)) * (magnitude(2) * magnitude(3)) * (magnitude(4) * magnitude(5))
}

/// The solution for the right-hand side in column 6 of the eliminated rows, the last unknown
/// first.
#[inline(always)]
fn back_substitute<T: Real, const W: usize>(rows: &[[T; W]; 6], inverse_pivots: &[T; 6]) -> [T; 6] {
    let mut x = [T::from_f64(0.0); 6];
    substitute::<T, 5, W>(rows, inverse_pivots, &mut x);
    substitute::<T, 4, W>(rows, inverse_pivots, &mut x);
    substitute::<T, 3, W>(rows, inverse_pivots, &mut x);
    substitute::<T, 2, W>(rows, inverse_pivots, &mut x);
    substitute::<T, 1, W>(rows, inverse_pivots, &mut x);
    substitute::<T, 0, W>(rows, inverse_pivots, &mut x);
    x
}

/// The solutions for the six right-hand sides from column `FIRST`, the last row first.
#[inline(always)]
fn back_substitute_rows<const FIRST: usize, const W: usize>(
    rows: &[[f64; W]; 6],
    inverse_pivots: &[f64; 6],
) -> [[f64; 6]; 6] {
    let mut x = [[0.0; 6]; 6];
    substitute_rows::<5, FIRST, W>(rows, inverse_pivots, &mut x);
    substitute_rows::<4, FIRST, W>(rows, inverse_pivots, &mut x);
    substitute_rows::<3, FIRST, W>(rows, inverse_pivots, &mut x);
    substitute_rows::<2, FIRST, W>(rows, inverse_pivots, &mut x);
    substitute_rows::<1, FIRST, W>(rows, inverse_pivots, &mut x);
    substitute_rows::<0, FIRST, W>(rows, inverse_pivots, &mut x);
    x
}

/// Whether the eliminated matrix is regular: every pivot above 1e-12 of the largest (false for
/// NaN).
#[inline(always)]
fn regular<T: Real, const W: usize>(rows: &[[T; W]; 6]) -> bool {
    let magnitude = |k: usize| rows[k][k].abs();
    // A balanced tree: three levels instead of a chain of five.
    let largest =
        magnitude(0).max(magnitude(1).max(magnitude(2))).max(magnitude(3).max(magnitude(4).max(magnitude(5))));
    let tolerance = T::from_f64(1e-12) * largest;
    (0..6).all(|k| magnitude(k) > tolerance)
}

/// Row `K` of the solution of U·X = (the eliminated right-hand sides, six columns from
/// `FIRST`), the later rows known.
#[inline(always)]
fn substitute_rows<const K: usize, const FIRST: usize, const W: usize>(
    rows: &[[f64; W]; 6],
    inverse_pivots: &[f64; 6],
    x: &mut [[f64; 6]; 6],
) {
    let mut sum: [f64; 6] = rows[K][FIRST..FIRST + 6].try_into().expect("six right-hand sides");
    for j in K + 1..6 {
        for c in 0..6 {
            sum[c] -= rows[K][j] * x[j][c];
        }
    }
    x[K] = sum.map(|v| v * inverse_pivots[K]);
}

/// Gaussian elimination of the six columns, one call per column with the column as a constant,
/// so that every index is known at compile time and the matrix lives in registers (a loop over
/// columns is too large to unroll). Returns the inverse pivots.
#[inline(always)]
fn eliminate_columns<T: Real, const W: usize>(rows: &mut [[T; W]; 6]) -> [T; 6] {
    [
        eliminate::<T, 0, W>(rows),
        eliminate::<T, 1, W>(rows),
        eliminate::<T, 2, W>(rows),
        eliminate::<T, 3, W>(rows),
        eliminate::<T, 4, W>(rows),
        eliminate::<T, 5, W>(rows),
    ]
}

/// Column `K`: the largest remaining entry to the pivot row `K`, then eliminated from the rows
/// below (all `W` columns: the matrix and the right-hand sides). Returns 1/pivot.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // two rows by one index
fn eliminate<T: Real, const K: usize, const W: usize>(rows: &mut [[T; W]; 6]) -> T {
    // A knockout tournament of the remaining rows, the larger of each pair moved up: three
    // rounds deep instead of a chain of five (the other rows' order does not matter).
    let mut stride = 1;
    while K + stride < 6 {
        for upper in (K..6 - stride).step_by(2 * stride) {
            let lower = upper + stride;
            // A swap of the live columns as selects: no branch.
            let swap = rows[lower][K].abs() > rows[upper][K].abs();
            for j in K..W {
                let (kept, other) = (rows[upper][j], rows[lower][j]);
                rows[upper][j] = if swap { other } else { kept };
                rows[lower][j] = if swap { kept } else { other };
            }
        }
        stride *= 2;
    }
    let inverse_pivot = T::from_f64(1.0) / rows[K][K];
    for row in K + 1..6 {
        let factor = rows[row][K] * inverse_pivot;
        for j in K + 1..W {
            rows[row][j] = rows[row][j] - factor * rows[K][j];
        }
    }
    inverse_pivot
}

/// Back substitution for unknown `K`, the later ones known; the right-hand side is column 6.
#[inline(always)]
fn substitute<T: Real, const K: usize, const W: usize>(rows: &[[T; W]; 6], inverse_pivots: &[T; 6], x: &mut [T; 6]) {
    let mut sum = rows[K][6];
    for j in K + 1..6 {
        sum = sum - rows[K][j] * x[j];
    }
    x[K] = sum * inverse_pivots[K];
}

#[cfg(test)]
mod tests {
    use super::solve_transposed;

    fn transpose_times(j: &[[f64; 6]; 6], x: &[f64; 6]) -> [f64; 6] {
        core::array::from_fn(|i| (0..6).map(|k| j[k][i] * x[k]).sum())
    }

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // Zero diagonal: every column needs a swap.
        let j: [[f64; 6]; 6] = core::array::from_fn(|i| {
            core::array::from_fn(|k| if k == (i + 1) % 6 { 2.0 + i as f64 } else { 0.1 * (i + k) as f64 })
        });
        let x_true = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
        let b = transpose_times(&j, &x_true);
        let (x, determinant) = solve_transposed(&j, &b).expect("regular");
        // The pivots' product is |det J|: here 2·3·4·5·6·7 nearly (the 0.1 entries perturb it).
        assert!((determinant / 5040.0 - 1.0).abs() < 0.2, "{determinant}");
        for (a, e) in x.iter().zip(x_true) {
            assert!((a - e).abs() < 1e-12, "{x:?}");
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // rows and columns by index
    fn inverts_the_transpose_of_a_matrix_that_needs_pivoting() {
        let j: [[f64; 6]; 6] = core::array::from_fn(|i| {
            core::array::from_fn(|k| if k == (i + 2) % 6 { 1.5 + i as f64 } else { 0.2 * (i as f64 - k as f64).sin() })
        });
        let x = super::inverse_transposed(&j).expect("regular");
        // X = J⁻ᵀ: Jᵀ·X = I.
        for r in 0..6 {
            for c in 0..6 {
                let product: f64 = (0..6).map(|k| j[k][r] * x[k][c]).sum();
                assert!((product - f64::from(r == c)).abs() < 1e-14, "({r}, {c}): {product}");
            }
        }
        let mut singular = j;
        singular[3] = singular[1];
        assert_eq!(super::inverse_transposed(&singular), None);
        singular[3][0] = f64::INFINITY;
        assert_eq!(super::inverse_transposed(&singular), None);
    }

    #[test]
    fn the_joint_elimination_gives_the_bits_of_the_solve_and_of_the_inverse() {
        let mut unit = crate::uniform_from(0x9e37_79b9_7f4a_7c15);
        let mut uniform = move || unit() * 2.0 - 1.0;
        let (mut regular, mut overflowing) = (0, 0);
        for k in 0..3_000 {
            let mut j: [[f64; 6]; 6] = core::array::from_fn(|_| core::array::from_fn(|_| uniform()));
            // Some nearly or exactly singular, some not finite, and some regular but so small
            // that the inverse overflows.
            match k % 10 {
                0 => j[4] = j[1],
                1 => j[4] = j[1].map(|v| v * (1.0 + 1e-13)),
                2 => j[2][3] = f64::NAN,
                3 => j = j.map(|row| row.map(|v| v * 1e-308)),
                _ => {}
            }
            let b: [f64; 6] = core::array::from_fn(|_| 100.0 * uniform());
            let joint = super::solve_and_inverse_transposed(&j, &b);
            let apart = solve_transposed(&j, &b).map(|(x, d)| (x, d, super::inverse_transposed(&j)));
            let bits = |(x, d, inverse): ([f64; 6], f64, Option<[[f64; 6]; 6]>)| {
                (x.map(f64::to_bits), d.to_bits(), inverse.map(|inverse| inverse.map(|row| row.map(f64::to_bits))))
            };
            assert_eq!(joint.map(bits), apart.map(bits), "{j:?}");
            regular += usize::from(joint.is_some());
            overflowing += usize::from(joint.is_some_and(|(_, _, inverse)| inverse.is_none()));
        }
        assert!((1_900..2_100).contains(&regular), "{regular}");
        assert!((50..300).contains(&overflowing), "{overflowing}");
    }

    #[test]
    fn a_singular_or_non_finite_matrix_has_no_solution() {
        let mut j = [[0.0; 6]; 6];
        for (i, row) in j.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        assert!(solve_transposed(&j, &[1.0; 6]).is_some());
        let mut singular = j;
        singular[5] = singular[4];
        assert_eq!(solve_transposed(&singular, &[1.0; 6]), None);
        let mut nearly = j;
        nearly[5][5] = 1e-13;
        assert_eq!(solve_transposed(&nearly, &[1.0; 6]), None);
        nearly[5][5] = 1e-11;
        assert!(solve_transposed(&nearly, &[1.0; 6]).is_some());
        let mut nan = j;
        nan[2][3] = f64::NAN;
        assert_eq!(solve_transposed(&nan, &[1.0; 6]), None);
    }
}
