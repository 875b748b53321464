//! The 2-norm condition number σ_max/σ_min of the 6×6 Jacobian without a general SVD.
//!
//! κ² = λ_max(JᵀJ)·λ_max(J⁻¹J⁻ᵀ), and the largest eigenvalue of a symmetric positive definite
//! matrix A is found by powers of A (A⁴ by two squarings, then products of it with a vector)
//! and a Rayleigh quotient ρ ≤ λ_max. An LDLᵀ factorisation of ρ·(1 + δ)·I − A that has only positive
//! pivots proves λ_max < ρ·(1 + δ); without that proof (the top eigenvalues too close for the
//! powers to separate) the caller falls back to an SVD. δ is [`CERTIFIED`], and for J⁻¹J⁻ᵀ also
//! the accuracy J⁻¹ is computed to (16ε·κ, which splits eigenvalues that are equal in exact
//! arithmetic). Working on J⁻¹ keeps the accuracy of σ_min that of J's own rounding (ε·κ), not
//! that of JᵀJ (ε·κ²).

type Matrix = [[f64; 6]; 6];

/// The relative accuracy each largest eigenvalue is proven to.
pub const CERTIFIED: f64 = 1e-13;

/// Products with a vector before giving up: A⁴ raised to the 24th power separates top
/// eigenvalues as close as λ₂/λ₁ ≈ 0.85.
const PRODUCTS: usize = 24;

/// σ_max/σ_min of `j` to [`CERTIFIED`] + 16ε·κ relative; None when a certificate fails or J is
/// singular or not finite: use a general SVD then.
pub fn condition_number(j: &Matrix) -> Option<f64> {
    certified(j, 0).map(|(condition, _, _)| condition)
}

/// [`condition_number`] with the unit right singular vectors v of σ_max and σ_min, for the
/// derivative dκ/κ = (J·v_max)ᵀ·dJ·v_max/σ_max² − (J·v_min)ᵀ·dJ·v_min/σ_min² (where both are
/// simple singular values). The vectors get a few more products after the proof: the
/// eigenvalue is proven to 1e-13, its vector (whose error enters the derivative to first
/// order) to about 1e-11.
pub fn condition_number_with_vectors(j: &Matrix) -> Option<(f64, [f64; 6], [f64; 6])> {
    certified(j, 4)
}

fn certified(j: &Matrix, refinements: usize) -> Option<(f64, [f64; 6], [f64; 6])> {
    let inverse_transposed = inverse_transposed(j)?;
    // Both iterations advance side by side: their latencies overlap.
    let mut largest = PowerIteration::new(gram(j));
    let mut smallest_inverse = PowerIteration::new(gram(&inverse_transposed));
    for _ in 0..PRODUCTS {
        if largest.proven.is_none() {
            largest.advance(CERTIFIED);
        }
        if smallest_inverse.proven.is_none() {
            // J⁻¹ is accurate to about 16ε·κ, which may split eigenvalues of J⁻¹J⁻ᵀ that are equal.
            let condition = (largest.estimate * smallest_inverse.estimate).sqrt();
            smallest_inverse.advance(CERTIFIED + 16.0 * f64::EPSILON * condition);
        }
        if let (Some(largest_value), Some(inverse_value)) = (largest.proven, smallest_inverse.proven) {
            let condition = (largest_value * inverse_value).sqrt();
            if !condition.is_finite() {
                return None;
            }
            for _ in 0..refinements {
                largest.refine();
                smallest_inverse.refine();
            }
            return Some((condition, largest.unit_vector(), smallest_inverse.unit_vector()));
        }
    }
    None
}

/// An upper bound on σ_max/σ_min from J and |det J| (the forces' solve has it), at least 1.93
/// times the condition number: with G = JᵀJ, λ_max ≤ tr G and the other five eigenvalues'
/// product is at most (tr G/5)⁵ (the mean bounds the geometric mean), so
/// λ_min ≥ det G/(tr G/5)⁵ and κ ≤ ‖J‖_F⁶/(5^(5/2)·|det J|). Infinite for a singular or
/// non-finite J.
pub fn condition_bound(j: &Matrix, determinant: f64) -> f64 {
    const FIVE_TO_FIVE_HALVES: f64 = 55.90169943749474;
    let frobenius_squared = j.as_flattened().iter().fold(0.0, |sum, v| sum + v * v);
    let bound = frobenius_squared * frobenius_squared * frobenius_squared / (FIVE_TO_FIVE_HALVES * determinant);
    if bound.is_finite() {
        bound
    } else {
        f64::INFINITY
    }
}

/// X = J⁻ᵀ by Gauss–Jordan elimination in place with partial pivoting (the row swaps undone on
/// the columns at the end); None if J is singular or not finite.
#[allow(clippy::needless_range_loop)] // rows by index
fn inverse_transposed(j: &Matrix) -> Option<Matrix> {
    let mut a: Matrix = core::array::from_fn(|r| core::array::from_fn(|c| j[c][r]));
    let mut swaps = [0; 6];
    for k in 0..6 {
        let pivot_row = (k + 1..6).fold(k, |best, r| if a[r][k].abs() > a[best][k].abs() { r } else { best });
        a.swap(k, pivot_row);
        swaps[k] = pivot_row;
        let inverse = 1.0 / a[k][k];
        a[k][k] = 1.0;
        let pivot = a[k].map(|v| v * inverse);
        a[k] = pivot;
        for r in 0..6 {
            if r != k {
                let factor = a[r][k];
                a[r][k] = 0.0;
                for c in 0..6 {
                    a[r][c] -= factor * pivot[c];
                }
            }
        }
    }
    for k in (0..6).rev() {
        if swaps[k] != k {
            for row in a.iter_mut() {
                row.swap(k, swaps[k]);
            }
        }
    }
    a.as_flattened().iter().all(|v| v.is_finite()).then_some(a)
}

/// MᵀM: for a symmetric M, M².
#[inline(always)]
fn gram(m: &Matrix) -> Matrix {
    [gram_row(m, 0), gram_row(m, 1), gram_row(m, 2), gram_row(m, 3), gram_row(m, 4), gram_row(m, 5)]
}

/// Row r of MᵀM: Σ_k M[k][r]·(row k), summed in registers.
#[inline(always)]
fn gram_row(m: &Matrix, r: usize) -> [f64; 6] {
    let mut sum = [0.0; 6];
    for m_k in m {
        let factor = m_k[r];
        for c in 0..6 {
            sum[c] += factor * m_k[c];
        }
    }
    sum
}

/// A·x for a symmetric A, as Σ_k x_k·(row k): whole rows, which vectorize, summed as a tree.
#[inline(always)]
fn times(a: &Matrix, x: &[f64; 6]) -> [f64; 6] {
    let term = |k: usize| a[k].map(|v| v * x[k]);
    let sum = |p: [f64; 6], q: [f64; 6]| core::array::from_fn(|c| p[c] + q[c]);
    sum(sum(term(0), term(1)), sum(sum(term(2), term(3)), sum(term(4), term(5))))
}

#[inline(always)]
fn dot(x: &[f64; 6], y: &[f64; 6]) -> f64 {
    (0..6).fold(0.0, |sum, k| sum + x[k] * y[k])
}

/// The power iteration for λ_max of a symmetric positive definite A: P = (A/tr A)⁴ (its
/// largest eigenvalue lies in [1/6⁴, 1], so nothing overflows), then x ← P·x.
struct PowerIteration {
    a: Matrix,
    trace: f64,
    power: Matrix,
    x: [f64; 6],
    /// The Rayleigh quotient of P at x, as λ of A: it rises towards λ_max.
    estimate: f64,
    proven: Option<f64>,
}

impl PowerIteration {
    #[inline(always)]
    fn new(a: Matrix) -> PowerIteration {
        let trace: f64 = (0..6).map(|i| a[i][i]).sum();
        let scale = 1.0 / trace;
        let mut scaled = a;
        for row in scaled.iter_mut() {
            for v in row.iter_mut() {
                *v *= scale;
            }
        }
        let power = gram(&gram(&scaled));
        // The column of P with the largest diagonal entry has a component along the top
        // eigenvector of at least 1/√6 of its length.
        let start = (1..6).fold(0, |best, i| if power[i][i] > power[best][best] { i } else { best });
        PowerIteration { a, trace, power, x: power[start], estimate: 0.0, proven: None }
    }

    /// One product; once the estimate has stopped rising, the attempt to prove it to the
    /// relative `tolerance`.
    #[inline(always)]
    fn advance(&mut self, tolerance: f64) {
        let next = times(&self.power, &self.x);
        let estimate = self.trace * (dot(&self.x, &next) / dot(&self.x, &self.x)).sqrt().sqrt();
        if estimate - self.estimate <= 0.1 * tolerance * estimate
            && is_upper_bound(&self.a, estimate * (1.0 + tolerance))
        {
            self.proven = Some(estimate);
        }
        self.estimate = estimate;
        self.x = next;
    }

    /// One more product, for the vector only.
    #[inline(always)]
    fn refine(&mut self) {
        self.x = times(&self.power, &self.x);
    }

    fn unit_vector(&self) -> [f64; 6] {
        let scale = 1.0 / dot(&self.x, &self.x).sqrt();
        self.x.map(|v| v * scale)
    }
}

/// Whether every eigenvalue of the symmetric `a` is below `bound`: bound·I − A has an LDLᵀ
/// factorisation with positive pivots.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // rows and columns by index
fn is_upper_bound(a: &Matrix, bound: f64) -> bool {
    let mut m: Matrix = core::array::from_fn(|r| core::array::from_fn(|c| f64::from(r == c) * bound - a[r][c]));
    let mut positive = true;
    for k in 0..6 {
        let pivot = m[k][k];
        positive &= pivot > 0.0;
        let inverse = 1.0 / pivot;
        for r in k + 1..6 {
            let factor = m[r][k] * inverse;
            for c in k + 1..6 {
                m[r][c] -= factor * m[k][c];
            }
        }
    }
    positive
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q·diag(σ)·Qᵀ-like test matrices: a product of plane rotations.
    #[allow(clippy::needless_range_loop)] // rows by index on both sides
    fn with_singular_values(sigma: [f64; 6], angle: f64) -> Matrix {
        let mut m: Matrix = core::array::from_fn(|r| core::array::from_fn(|c| if r == c { sigma[r] } else { 0.0 }));
        for (p, q) in [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (0, 5), (1, 4)] {
            let (s, c) = (angle * (1 + p + q) as f64).sin_cos();
            // Left and right rotations in the (p, q) plane keep the singular values.
            for row in m.iter_mut() {
                let (a, b) = (row[p], row[q]);
                row[p] = c * a - s * b;
                row[q] = s * a + c * b;
            }
            let (s, c) = (0.7 * angle * (2 + p) as f64).sin_cos();
            for k in 0..6 {
                let (a, b) = (m[p][k], m[q][k]);
                m[p][k] = c * a + s * b;
                m[q][k] = -s * a + c * b;
            }
        }
        m
    }

    fn determinant(j: &Matrix) -> f64 {
        crate::solve_transposed(j, &[0.0; 6]).expect("regular").1
    }

    #[test]
    fn finds_the_condition_number_of_known_singular_values() {
        for (sigma, expected) in
            [([3.5, 2.4, 2.3, 0.9, 0.67, 0.32], 3.5 / 0.32), ([1.0; 6], 1.0), ([40.0, 40.0, 3.0, 2.0, 1e-3, 1e-3], 4e4)]
        {
            for angle in [0.0, 0.3, 1.1] {
                let j = with_singular_values(sigma, angle);
                let got = condition_number(&j).unwrap_or_else(|| panic!("{sigma:?} {angle}"));
                assert!((got / expected - 1.0).abs() < 1e-12 * expected.max(1.0), "{sigma:?} {angle}: {got}");
                // Loose where several singular values are small, never below 1.93κ.
                let bound = condition_bound(&j, determinant(&j));
                assert!(bound >= 1.93 * got, "{bound}");
                assert!(sigma[4] < 0.1 || bound < 10.0 * got, "{bound}");
            }
        }
    }

    #[test]
    fn gives_the_singular_vectors_of_the_extreme_singular_values() {
        let j = with_singular_values([3.5, 2.4, 2.3, 0.9, 0.67, 0.32], 0.7);
        let (condition, largest, smallest) = condition_number_with_vectors(&j).unwrap();
        assert_eq!(Some(condition), condition_number(&j));
        // |J·v| is σ for a unit right singular vector v.
        let norm = |v: &[f64; 6]| (0..6).map(|r| dot(&j[r], v).powi(2)).sum::<f64>().sqrt();
        assert!((norm(&largest) / 3.5 - 1.0).abs() < 1e-13 && (norm(&smallest) / 0.32 - 1.0).abs() < 1e-13);
        // Jᵀ·J·v = σ²·v, componentwise.
        for (v, sigma) in [(largest, 3.5f64), (smallest, 0.32)] {
            let jv: [f64; 6] = core::array::from_fn(|r| dot(&j[r], &v));
            for (c, vc) in v.iter().enumerate() {
                let back = (0..6).map(|r| j[r][c] * jv[r]).sum::<f64>();
                assert!((back - sigma * sigma * vc).abs() < 1e-11 * sigma * sigma, "{back} {vc}");
            }
        }
    }

    #[test]
    fn gives_up_without_a_proof_or_a_regular_matrix() {
        // σ₁ and σ₂ within 0.05 %: A⁹⁶ cannot separate them, so no certificate.
        let close = with_singular_values([3.0, 2.9985, 1.0, 1.0, 0.5, 0.4], 0.4);
        assert_eq!(condition_number(&close), None);
        let mut singular = with_singular_values([3.0, 2.0, 1.0, 1.0, 0.5, 0.4], 0.4);
        singular[5] = singular[4];
        assert_eq!(condition_number(&singular), None);
        assert_eq!(condition_bound(&singular, 0.0), f64::INFINITY);
        let mut nan = singular;
        nan[0][0] = f64::NAN;
        assert_eq!(condition_number(&nan), None);
        assert_eq!(condition_bound(&nan, 1.0), f64::INFINITY);
    }
}
