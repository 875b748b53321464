//! The 2-norm condition number σ_max/σ_min of the 6×6 Jacobian without a general SVD.
//!
//! κ² = λ_max(JᵀJ)·λ_max(J⁻¹J⁻ᵀ). Working on J⁻¹ keeps the accuracy of σ_min that of J's own
//! rounding (ε·κ), not that of JᵀJ (ε·κ²). [`condition_number`] reduces each matrix to a
//! tridiagonal one by Householder reflections (backward stable: its eigenvalues are those of a
//! matrix within a few ε of the original), finds the largest eigenvalue by Laguerre's method
//! from above (monotone and cubic for a polynomial with real roots), and proves it to
//! [`CERTIFIED`] by the signs of T − λ·I's leading minors (Sylvester) at a bound just above
//! and one just below. [`condition_number_with_vectors`] also needs the singular
//! vectors: from the proven eigenvalue, a few steps of inverse iteration on the tridiagonal
//! matrix with a shift just above it (σ·I − T is then positive definite: LDLᵀ, no pivoting),
//! carried back to the matrix by the reflections. Without a proof the caller falls
//! back to an SVD.

use crate::avx_dispatched;
use crate::solve::inverse_transposed;

type Matrix = [[f64; 6]; 6];

/// The relative accuracy each largest eigenvalue is proven to.
pub const CERTIFIED: f64 = 1e-13;

/// How far below the largest eigenvalue the second must be, relative, for its vector (and so
/// the condition number's derivative) to be determined.
const SEPARATION: f64 = 1e-6;

/// The residual, relative to the eigenvalue, that an eigenvector must meet.
const RESIDUAL: f64 = 1e-11;

/// Inverse iteration steps (the first in closed form): each gains at least
/// SEPARATION/(3·CERTIFIED) ≈ 3·10⁶ on the other eigenvectors, so two leave them below 10⁻¹¹
/// of the top one (within [`RESIDUAL`]) from a start with a hundredth of it along the top one,
/// even at the closest separation. A poorer start fails the residual check: no vector, and the
/// caller falls back to an SVD. A third step would lengthen every call's chain by half.
const INVERSE_STEPS: usize = 2;

/// Laguerre steps before giving up: a simple top eigenvalue takes a handful, a double one
/// gains a factor of about 3.5 a step.
const LAGUERRE_STEPS: usize = 40;

avx_dispatched! {
/// σ_max/σ_min of `j` to [`CERTIFIED`] + 16ε·κ relative (the second term J⁻¹'s own
/// rounding); None when a certificate fails or J is singular (numerically: 16ε·κ ≥ 1) or not
/// finite: use a general SVD then.
pub fn condition_number / condition_number_baseline, condition_number_sse2, condition_number_avx
(j: &Matrix) -> Option<f64> {
    number_from_baseline(j, &inverse_transposed(j)?)
}
}

avx_dispatched! {
/// [`condition_number`] for a caller that has J⁻ᵀ already (the force solve's elimination
/// gives it): the kernel's own J⁻ᵀ of `j`, for the same bits.
pub fn condition_number_from / number_from_baseline, number_from_sse2, number_from_avx
(j: &Matrix, inverse_transposed: &Matrix) -> Option<f64> {
    // λ_max of JᵀJ and of J⁻¹J⁻ᵀ side by side: their latencies overlap.
    let [largest, inverse_largest] = largest_eigenvalues([gram(j), gram(inverse_transposed)], &mut ())?;
    condition_from(largest, inverse_largest)
}
}

/// κ = √(λ_max(JᵀJ)·λ_max(J⁻¹J⁻ᵀ)), None where J⁻¹'s own rounding (16ε·κ) reaches 1.
#[inline(always)]
fn condition_from(largest: f64, inverse_largest: f64) -> Option<f64> {
    Some((largest * inverse_largest).sqrt()).filter(|c| 16.0 * f64::EPSILON * c < 1.0)
}

/// [`condition_number`] with the unit right singular vectors v of σ_max and σ_min, for the
/// derivative dκ/κ = (J·v_max)ᵀ·dJ·v_max/σ_max² − (J·v_min)ᵀ·dJ·v_min/σ_min²: the top
/// eigenvectors of JᵀJ and of J⁻¹J⁻ᵀ = (JᵀJ)⁻¹. None also where either top eigenvalue is not
/// [`SEPARATION`] above the next: there the vector, and the derivative, are not determined.
#[inline]
pub fn condition_number_with_vectors(j: &Matrix) -> Option<Extremes> {
    condition_number_with_vectors_from(j, &inverse_transposed(j)?)
}

avx_dispatched! {
/// [`condition_number_with_vectors`] for a caller that has J⁻ᵀ already (`Derivatives` does):
/// the kernel's own J⁻ᵀ of `j`, for the same bits.
pub fn condition_number_with_vectors_from / vectors_baseline, vectors_sse2, vectors_avx
(j: &Matrix, inverse_transposed: &Matrix) -> Option<Extremes> {
    let mut reduction = Reduction::default();
    let [largest, inverse_largest] = largest_eigenvalues([gram(j), gram(inverse_transposed)], &mut reduction)?;
    let condition = condition_from(largest, inverse_largest)?;
    // Both tests as values, one branch at the end: a branch between them would let the
    // compiler move the vectors' code behind it, one lane at a time.
    let ([top, bottom], within) = reduction.top_eigenvectors();
    (reduction.separated() & within)
        .then_some(Extremes { condition, largest: (largest, top), smallest: (1.0 / inverse_largest, bottom) })
}
}

/// κ and the extreme singular values' squares, each with its unit right singular vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes {
    pub condition: f64,
    /// σ_max² and v_max.
    pub largest: (f64, [f64; 6]),
    /// σ_min² and v_min.
    pub smallest: (f64, [f64; 6]),
}

/// λ_max of each symmetric positive semidefinite matrix, proven to [`CERTIFIED`]; None
/// without a proof or for a non-finite matrix. `reduced` gets what the eigenvectors need.
#[inline(always)]
fn largest_eigenvalues(matrices: [Matrix; 2], reduced: &mut impl Reduced) -> Option<[f64; 2]> {
    let trace = matrices.map(|a| (0..6).fold(0.0, |sum, i| sum + a[i][i]));
    if !trace.iter().all(|t| *t > 0.0 && t.is_finite()) {
        return None;
    }
    // Scaled so that λ_max lies in [1/6, 1]: nothing in the recurrences overflows.
    let mut scaled = [[[0.0; 2]; 6]; 6];
    for (l, (a, trace)) in matrices.iter().zip(trace).enumerate() {
        let scale = 1.0 / trace;
        for r in 0..6 {
            for c in 0..6 {
                scaled[r][c][l] = a[r][c] * scale;
            }
        }
    }
    let tridiagonal = tridiagonal(scaled, reduced);
    // Laguerre converges cubically: after a step of 1e-4 the error is about its cube (here
    // 1e-13 or less) and usually proven; if not, the steps go on until they stop shrinking.
    let mut estimate = upper_bound(&tridiagonal);
    for until in [1e-4, 2.0 * f64::EPSILON] {
        estimate = laguerre_from_above(&tridiagonal, estimate, until);
        let above = all_below(&tridiagonal, lanes(|l| estimate[l] * (1.0 + CERTIFIED)));
        let below = all_below(&tridiagonal, lanes(|l| estimate[l] * (1.0 - CERTIFIED)));
        if above == [true; 2] && below == [false; 2] {
            reduced.record_spectrum(&tridiagonal, estimate);
            return Some([estimate[0] * trace[0], estimate[1] * trace[1]]);
        }
    }
    None
}

/// Symmetric tridiagonal matrices in two lanes: the diagonal and the off-diagonal's squares.
#[derive(Clone, Copy, Default)]
struct Tridiagonal {
    diagonal: [[f64; 2]; 6],
    squares: [[f64; 2]; 5],
}

/// What the eigenvectors need of the reduction: the reflections H_K = I − β·v·vᵀ as (v, β),
/// `[K]`, both lanes side by side (T = H₃H₂H₁H₀·A·H₀H₁H₂H₃), T's off-diagonal itself (its signs matter),
/// and once proven T with its largest eigenvalues.
#[derive(Default)]
struct Reduction {
    reflections: [([[f64; 2]; 6], [f64; 2]); 4],
    off_diagonal: [[f64; 2]; 5],
    tridiagonal: Tridiagonal,
    /// λ_max of each lane of T (a fraction of the original matrix's trace).
    largest: [f64; 2],
}

/// Where the reduction hands its pieces: kept for the eigenvectors ([`Reduction`]), dropped
/// for the eigenvalues alone (`()`, and then nothing is stored).
trait Reduced {
    fn record(&mut self, k: usize, reflection: ([[f64; 2]; 6], [f64; 2]), off_diagonal: [f64; 2]);
    fn record_last(&mut self, off_diagonal: [f64; 2]);
    fn record_spectrum(&mut self, t: &Tridiagonal, largest: [f64; 2]);
}

impl Reduced for () {
    #[inline(always)]
    fn record(&mut self, _: usize, _: ([[f64; 2]; 6], [f64; 2]), _: [f64; 2]) {}
    #[inline(always)]
    fn record_last(&mut self, _: [f64; 2]) {}
    #[inline(always)]
    fn record_spectrum(&mut self, _: &Tridiagonal, _: [f64; 2]) {}
}

impl Reduced for Reduction {
    #[inline(always)]
    fn record(&mut self, k: usize, reflection: ([[f64; 2]; 6], [f64; 2]), off_diagonal: [f64; 2]) {
        self.reflections[k] = reflection;
        self.off_diagonal[k] = off_diagonal;
    }
    #[inline(always)]
    fn record_last(&mut self, off_diagonal: [f64; 2]) {
        self.off_diagonal[4] = off_diagonal;
    }
    #[inline(always)]
    fn record_spectrum(&mut self, t: &Tridiagonal, largest: [f64; 2]) {
        (self.tridiagonal, self.largest) = (*t, largest);
    }
}

impl Reduction {
    /// Whether each lane's largest eigenvalue is the only one above [`SEPARATION`] below it.
    #[inline(always)]
    fn separated(&self) -> bool {
        let above = eigenvalues_above(&self.tridiagonal, lanes(|l| self.largest[l] * (1.0 - SEPARATION)));
        (above[0] == 1) & (above[1] == 1)
    }

    /// The unit eigenvector of each lane's matrix A for its largest eigenvalue λ: inverse
    /// iteration on T with the shift σ = λ·(1 + 2·CERTIFIED), above every eigenvalue, so that
    /// σ·I − T = L·D·Lᵀ needs no pivoting, then the reflections back to A. With whether both
    /// residuals |T·y − λ·y| are at most [`RESIDUAL`]·λ·|y|, which bounds each vector's error
    /// by RESIDUAL over the relative gap to the next eigenvalue. Both lanes side by side.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // rows by index
    fn top_eigenvectors(&self) -> ([[f64; 6]; 2], bool) {
        let Tridiagonal { diagonal, squares } = &self.tridiagonal;
        let (off, largest) = (&self.off_diagonal, self.largest);
        let shift = lanes(|l| largest[l] * (1.0 + 2.0 * CERTIFIED));
        // σ·I − T's leading minors (`leading[m]` of rows ..m) and trailing ones (`trailing[m]` of
        // rows m..), two chains of products side by side. The minors lie in (10⁻⁸³, 1]: each
        // is a product of factors σ − μ, μ an eigenvalue of a diagonal block, so at most λ_max
        // (interlacing): at least CERTIFIED·λ ≥ CERTIFIED/6, and at most σ ≤ 1.
        let (mut leading, mut trailing) = ([[1.0; 2]; 7], [[1.0; 2]; 7]);
        leading[1] = lanes(|l| shift[l] - diagonal[0][l]);
        trailing[5] = lanes(|l| shift[l] - diagonal[5][l]);
        for i in 1..6 {
            leading[i + 1] =
                lanes(|l| (shift[l] - diagonal[i][l]) * leading[i][l] - squares[i - 1][l] * leading[i - 1][l]);
            let k = 5 - i;
            trailing[k] =
                lanes(|l| (shift[l] - diagonal[k][l]) * trailing[k + 1][l] - squares[k][l] * trailing[k + 2][l]);
        }
        // The first step of inverse iteration, from e₀ + e₅, in closed form: (σ·I − T)⁻¹'s first
        // and last columns are Π_{k<i} e_k·trailing[i + 1] and Π_{i≤k<5} e_k·leading[i] over
        // det(σ·I − T) (e the off-diagonal), with no division and no chain beyond the minors'.
        let mut before = [[1.0; 2]; 6];
        let mut after = [[1.0; 2]; 6];
        for i in 1..6 {
            before[i] = lanes(|l| before[i - 1][l] * off[i - 1][l]);
            after[5 - i] = lanes(|l| after[6 - i][l] * off[5 - i][l]);
        }
        let first = six(|i| lanes(|l| before[i][l] * trailing[i + 1][l] + after[i][l] * leading[i][l]));
        // The pivots are ratios of the leading minors: six divisions side by side, not a chain.
        let inverse_pivots = six(|i| lanes(|l| leading[i][l] / leading[i + 1][l]));
        let mut multipliers = [[0.0; 2]; 5];
        for i in 0..5 {
            multipliers[i] = lanes(|l| -off[i][l] * inverse_pivots[i][l]);
        }
        let factors = Factors { multipliers, inverse_pivots };
        // The other steps by the LDLᵀ.
        let mut y = first;
        for _ in 1..INVERSE_STEPS {
            y = factors.solve(y);
        }
        let within = self.residual_within(&y);
        // The reflections keep the length: it need not wait for them.
        let length = lanes(|l| dot_lane(&y, &y, l).sqrt());
        // A·(H₀H₁H₂H₃·y) = λ·(H₀H₁H₂H₃·y).
        let r = &self.reflections;
        let x = reflected::<0>(&r[0], reflected::<1>(&r[1], reflected::<2>(&r[2], reflected::<3>(&r[3], y))));
        let units = six(|k| lanes(|l| x[k][l] / length[l]));
        ([six(|k| units[k][0]), six(|k| units[k][1])], within[0] & within[1])
    }

    /// Whether each lane's |T·y − λ·y| is at most [`RESIDUAL`]·λ·|y| (false for NaN).
    #[inline(always)]
    fn residual_within(&self, y: &[[f64; 2]; 6]) -> [bool; 2] {
        let Tridiagonal { diagonal, .. } = &self.tridiagonal;
        let (off, largest) = (&self.off_diagonal, self.largest);
        let residual = six(|i| {
            lanes(|l| {
                let below = if i > 0 { off[i - 1][l] * y[i - 1][l] } else { 0.0 };
                let above = if i < 5 { off[i][l] * y[i + 1][l] } else { 0.0 };
                below + (diagonal[i][l] - largest[l]) * y[i][l] + above
            })
        });
        let within =
            |l: usize| dot_lane(&residual, &residual, l) <= (RESIDUAL * largest[l]).powi(2) * dot_lane(y, y, l);
        [within(0), within(1)]
    }
}

/// σ·I − T = L·D·Lᵀ of each lane: L's subdiagonal negated, D's inverse.
struct Factors {
    multipliers: [[f64; 2]; 5],
    inverse_pivots: [[f64; 2]; 6],
}

impl Factors {
    /// (σ·I − T)⁻¹·y: one step of inverse iteration.
    #[inline(always)]
    fn solve(&self, mut y: [[f64; 2]; 6]) -> [[f64; 2]; 6] {
        let Factors { multipliers, inverse_pivots } = self;
        for i in 1..6 {
            y[i] = lanes(|l| y[i][l] - multipliers[i - 1][l] * y[i - 1][l]);
        }
        for i in 0..6 {
            y[i] = lanes(|l| y[i][l] * inverse_pivots[i][l]);
        }
        for i in (0..5).rev() {
            y[i] = lanes(|l| y[i][l] - multipliers[i][l] * y[i + 1][l]);
        }
        y
    }
}

/// H_K·y = y − β·(vᵀy)·v: v is zero above K + 1, so the sum and the update skip those rows.
#[inline(always)]
fn reflected<const K: usize>((v, beta): &([[f64; 2]; 6], [f64; 2]), mut y: [[f64; 2]; 6]) -> [[f64; 2]; 6] {
    let along = times(*beta, pairs_from(K + 1, six(|r| times(v[r], y[r]))));
    for r in K + 1..6 {
        y[r] = lanes(|l| y[r][l] - along[l] * v[r][l]);
    }
    y
}

/// Q·A·Qᵀ, tridiagonal, of each lane's symmetric matrix by Householder reflections; one call
/// per column with the column as a constant, so that the loops unroll into straight-line code.
#[inline(always)]
fn tridiagonal(mut a: [[[f64; 2]; 6]; 6], reduced: &mut impl Reduced) -> Tridiagonal {
    let mut t = Tridiagonal { diagonal: [[0.0; 2]; 6], squares: [[0.0; 2]; 5] };
    reflect::<0>(&mut a, &mut t, reduced);
    reflect::<1>(&mut a, &mut t, reduced);
    reflect::<2>(&mut a, &mut t, reduced);
    reflect::<3>(&mut a, &mut t, reduced);
    t.diagonal[4] = a[4][4];
    t.diagonal[5] = a[5][5];
    t.squares[4] = [a[5][4][0] * a[5][4][0], a[5][4][1] * a[5][4][1]];
    reduced.record_last(a[5][4]);
    t
}

/// The reflection H = I − β·v·vᵀ that maps column `K` below the diagonal (x) onto its first
/// element, applied as A ← H·A·H = A − v·wᵀ − w·vᵀ, w = p − (β/2)(vᵀp)·v, p = β·A·v, to the
/// trailing block's lower triangle (the rest is not read again). With v = x − α·e, A·v and vᵀA·v
/// come from A·x and xᵀA·x, which need not wait for ‖x‖: the dependency chain is half as long.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // rows and columns by index
fn reflect<const K: usize>(a: &mut [[[f64; 2]; 6]; 6], t: &mut Tridiagonal, reduced: &mut impl Reduced) {
    let first = K + 1;
    // The trailing block, symmetric from its lower triangle.
    let block = |a: &[[[f64; 2]; 6]; 6], r: usize, c: usize| a[r.max(c)][r.min(c)];
    let mut x = [[0.0; 2]; 6];
    for r in first..6 {
        x[r] = a[r][K];
    }
    // Sums over the trailing block's rows only: x is zero above it.
    let norm_squared = pairs_from(first, six(|r| times(x[r], x[r])));
    let mut ax = [[0.0; 2]; 6];
    for r in first..6 {
        ax[r] = pairs_from(first, six(|c| times(block(a, r, c), x[c])));
    }
    let xax = pairs_from(first, six(|r| times(x[r], ax[r])));
    let norm = lanes(|l| f64::sqrt(norm_squared[l]));
    // v = x + sign(x₀)·‖x‖·e, so |v|² = 2‖x‖(‖x‖ + |x₀|): no cancellation.
    let minus_alpha = lanes(|l| norm[l].copysign(x[first][l]));
    let alpha = lanes(|l| -minus_alpha[l]);
    // A select of a quotient always computed (infinite for a zero column), not a division in a
    // branch: both lanes in one operation.
    let quotient = lanes(|l| 1.0 / (norm[l] * (norm[l] + x[first][l].abs())));
    let beta = lanes(|l| if norm[l] > 0.0 { quotient[l] } else { 0.0 });
    t.diagonal[K] = a[K][K];
    t.squares[K] = norm_squared;
    let mut v = x;
    // x + (−α), not x − α (the same bits): an AVX build pads a subtraction of α with zeros to
    // four lanes by a `vmovq` that valgrind 3.19 cannot decode; an addition it pads with −0.
    v[first] = lanes(|l| v[first][l] + minus_alpha[l]);
    reduced.record(K, (v, beta), alpha);
    // vᵀA·v = xᵀA·x − 2α·(A·x)ₑ + α²·Aₑₑ.
    let vav = lanes(|l| xax[l] - alpha[l] * (2.0 * ax[first][l] - alpha[l] * block(a, first, first)[l]));
    let half = lanes(|l| 0.5 * beta[l] * beta[l] * vav[l]);
    let mut w = [[0.0; 2]; 6];
    for r in first..6 {
        // p = β·(A·x − α·A·e).
        w[r] = lanes(|l| beta[l] * (ax[r][l] - alpha[l] * block(a, r, first)[l]) - half[l] * v[r][l]);
    }
    for r in first..6 {
        for c in first..=r {
            a[r][c] = lanes(|l| a[r][c][l] - (v[r][l] * w[c][l] + w[r][l] * v[c][l]));
        }
    }
}

/// Both lanes of a quantity, each by the same expression: side by side in one block of code,
/// where they vectorize.
#[inline(always)]
fn lanes(lane: impl Fn(usize) -> f64) -> [f64; 2] {
    [lane(0), lane(1)]
}

/// `core::array::from_fn` for six entries, always inlined (`from_fn` is not inlined into the
/// AVX build).
#[inline(always)]
fn six<T>(entry: impl Fn(usize) -> T) -> [T; 6] {
    [entry(0), entry(1), entry(2), entry(3), entry(4), entry(5)]
}

/// Σ values as a balanced tree: three additions deep instead of five.
#[inline(always)]
fn tree_sum(v: [f64; 6]) -> f64 {
    ((v[0] + v[1]) + (v[2] + v[3])) + (v[4] + v[5])
}

/// Lane by lane a·b.
#[inline(always)]
fn times(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    lanes(|l| a[l] * b[l])
}

/// Σ v[first..] of both lanes as a balanced tree, pairs added as pairs (one operation for
/// both): the entries before `first` are not added (zeros that would cost an operation and a
/// level each).
#[inline(always)]
fn pairs_from(first: usize, v: [[f64; 2]; 6]) -> [f64; 2] {
    let add = |a: [f64; 2], b: [f64; 2]| lanes(|l| a[l] + b[l]);
    match first {
        0 => add(add(add(v[0], v[1]), add(v[2], v[3])), add(v[4], v[5])),
        1 => add(add(add(v[1], v[2]), add(v[3], v[4])), v[5]),
        2 => add(add(v[2], v[3]), add(v[4], v[5])),
        3 => add(add(v[3], v[4]), v[5]),
        4 => add(v[4], v[5]),
        _ => v[5],
    }
}

/// An upper bound on λ_max to start Laguerre from: the smaller of Samuelson's bound
/// λ_max ≤ S₁/6 + √(5/6·(S₂ − S₁²/6)) (Laguerre's step from infinity; exact for one dominant
/// or six equal eigenvalues) and S₄^¼ (the other eigenvalues enter only by their fourth
/// powers: for the wind-tunnel rig's JᵀJ it is 1–4% above, Samuelson's 6–17%, which saves a
/// Laguerre step), Sₖ = tr Tᵏ; nudged up: at an eigenvalue the minors vanish.
#[inline(always)]
fn upper_bound(t: &Tridiagonal) -> [f64; 2] {
    lanes(|l| {
        let (d, b) = (six(|i| t.diagonal[i][l]), t.squares.map(|b| b[l]));
        // T² has the diagonal dᵢ² + bᵢ₋₁ + bᵢ, the first off-diagonal's squares bᵢ·(dᵢ + dᵢ₊₁)²
        // and the second's bᵢ·bᵢ₊₁ (b the off-diagonal's squares): S₂ is its trace, S₄ = ‖T²‖_F².
        let square_diagonal =
            six(|i| d[i] * d[i] + (if i > 0 { b[i - 1] } else { 0.0 }) + (if i < 5 { b[i] } else { 0.0 }));
        let (s1, s2) = (tree_sum(d), tree_sum(square_diagonal));
        let samuelson = s1 / 6.0 + (5.0 / 6.0 * (s2 - s1 * s1 / 6.0)).max(0.0).sqrt();
        let first_band = six(|i| if i < 5 { b[i] * ((d[i] + d[i + 1]) * (d[i] + d[i + 1])) } else { 0.0 });
        let second_band = six(|i| if i < 4 { b[i] * b[i + 1] } else { 0.0 });
        let s4 = tree_sum(six(|i| square_diagonal[i] * square_diagonal[i]))
            + 2.0 * (tree_sum(first_band) + tree_sum(second_band));
        samuelson.min(s4.sqrt().sqrt()) * (1.0 + 1e-9)
    })
}

/// The largest eigenvalue of each lane's tridiagonal matrix by Laguerre's method from `x`
/// above it (each step stays above, and converges cubically) until a step is at most `until`
/// of x, on the three-term recurrence of the leading minors: no division in the loop over rows.
#[inline(always)]
fn laguerre_from_above(t: &Tridiagonal, mut x: [f64; 2], until: f64) -> [f64; 2] {
    let mut converged = [false; 2];
    for _ in 0..LAGUERRE_STEPS {
        // p = det(T − x·I) by pᵢ = (dᵢ − x)·pᵢ₋₁ − eᵢ₋₁²·pᵢ₋₂, with p′ and p″;
        // g = p′/p = Σ 1/(x − λ), h = g² − p″/p = Σ 1/(x − λ)².
        let shifted = |i: usize| [t.diagonal[i][0] - x[0], t.diagonal[i][1] - x[1]];
        let (mut p, mut p_before) = (shifted(0), [1.0; 2]);
        let (mut d1, mut d1_before) = ([-1.0; 2], [0.0; 2]);
        let (mut d2, mut d2_before) = ([0.0; 2], [0.0; 2]);
        for i in 1..6 {
            let s = shifted(i);
            let b = t.squares[i - 1];
            for l in 0..2 {
                let next = s[l] * p[l] - b[l] * p_before[l];
                let next1 = s[l] * d1[l] - p[l] - b[l] * d1_before[l];
                let next2 = s[l] * d2[l] - 2.0 * d1[l] - b[l] * d2_before[l];
                (p_before[l], d1_before[l], d2_before[l]) = (p[l], d1[l], d2[l]);
                (p[l], d1[l], d2[l]) = (next, next1, next2);
            }
        }
        for l in 0..2 {
            // 6/(g + √(5·(6h − g²))) multiplied through by p: one division, not two in a chain.
            let root = (5.0 * (5.0 * (d1[l] * d1[l]) - 6.0 * (d2[l] * p[l]))).max(0.0).sqrt();
            let step = 6.0 * p[l] / (d1[l] + root.copysign(p[l]));
            // A NaN or zero step: x is an eigenvalue.
            if !converged[l] && step > 0.0 {
                x[l] -= step;
            }
            converged[l] |= step.is_nan() || step <= until * x[l];
        }
        if converged == [true; 2] {
            break;
        }
    }
    x
}

/// The pivots of each lane's T − bound·I for the tridiagonal T: by Sylvester's law of inertia,
/// as many are negative as T has eigenvalues below `bound`.
#[inline(always)]
fn sturm_pivots(t: &Tridiagonal, bound: [f64; 2]) -> [[f64; 2]; 6] {
    let mut pivots = [lanes(|l| t.diagonal[0][l] - bound[l]); 6];
    for i in 1..6 {
        pivots[i] = lanes(|l| t.diagonal[i][l] - bound[l] - t.squares[i - 1][l] / pivots[i - 1][l]);
    }
    pivots
}

/// Whether every eigenvalue of each lane's tridiagonal matrix is below `bound` (false for NaN):
/// whether bound·I − T is positive definite, its leading minors qᵢ all positive (Sylvester).
/// Their three-term recurrence has no division, so its chain is half as long as the pivots'
/// (qᵢ/qᵢ₋₁); like the pivots it is backward stable: the computed signs are exact for a T
/// within a few ε of each entry (of bound·I − T). At a zero minor, interlacing puts an
/// eigenvalue at or above `bound`.
#[inline(always)]
fn all_below(t: &Tridiagonal, bound: [f64; 2]) -> [bool; 2] {
    let (mut minor, mut minor_before) = (lanes(|l| bound[l] - t.diagonal[0][l]), [1.0; 2]);
    // The smallest minor, as a select that keeps a NaN (the recurrence carries one to the end).
    let mut smallest = minor;
    for i in 1..6 {
        let next = lanes(|l| (bound[l] - t.diagonal[i][l]) * minor[l] - t.squares[i - 1][l] * minor_before[l]);
        (minor_before, minor) = (minor, next);
        smallest = lanes(|l| if smallest[l] < minor[l] { smallest[l] } else { minor[l] });
    }
    [smallest[0] > 0.0, smallest[1] > 0.0]
}

/// How many eigenvalues of each lane's tridiagonal matrix are above `bound`.
#[inline(always)]
fn eigenvalues_above(t: &Tridiagonal, bound: [f64; 2]) -> [usize; 2] {
    let pivots = sturm_pivots(t, bound);
    let positive = |l: usize| pivots.iter().filter(|d| d[l] > 0.0).count();
    [positive(0), positive(1)]
}

avx_dispatched! {
/// An upper bound on σ_max/σ_min from J and |det J| (the forces' solve has it), at least 1.93
/// times the condition number: with G = JᵀJ, λ_max ≤ tr G and the other five eigenvalues'
/// product is at most (tr G/5)⁵ (the mean bounds the geometric mean), so
/// λ_min ≥ det G/(tr G/5)⁵ and κ ≤ ‖J‖_F⁶/(5^(5/2)·|det J|). Infinite for a singular or
/// non-finite J.
pub fn condition_bound / condition_bound_baseline, condition_bound_sse2, condition_bound_avx
(j: &Matrix, determinant: f64) -> f64 {
    const FIVE_TO_FIVE_HALVES: f64 = 55.90169943749474;
    // Four sums side by side: a chain of 9 additions, not 36, on the step's path.
    let sums = j.as_flattened().chunks_exact(4).fold([0.0; 4], |mut sums, entries| {
        for (sum, v) in sums.iter_mut().zip(entries) {
            *sum += v * v;
        }
        sums
    });
    let frobenius_squared = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    let bound = frobenius_squared * frobenius_squared * frobenius_squared / (FIVE_TO_FIVE_HALVES * determinant);
    if bound.is_finite() {
        bound
    } else {
        f64::INFINITY
    }
}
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

/// x·y of lane `l` of two vectors of lanes, summed in order.
#[inline(always)]
fn dot_lane(x: &[[f64; 2]; 6], y: &[[f64; 2]; 6], l: usize) -> f64 {
    (0..6).fold(0.0, |sum, k| sum + x[k][l] * y[k][l])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L·diag(σ)·R, L and R products of plane rotations.
    fn with_singular_values(sigma: [f64; 6], angle: f64) -> Matrix {
        with_singular_vectors(sigma, angle).0
    }

    /// [`with_singular_values`] and R, whose row k is the unit right singular vector of σ_k.
    #[allow(clippy::needless_range_loop)] // rows by index on both sides
    fn with_singular_vectors(sigma: [f64; 6], angle: f64) -> (Matrix, Matrix) {
        let mut m: Matrix = core::array::from_fn(|r| core::array::from_fn(|c| if r == c { sigma[r] } else { 0.0 }));
        let mut right: Matrix = core::array::from_fn(|r| core::array::from_fn(|c| f64::from(r == c)));
        for (p, q) in [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (0, 5), (1, 4)] {
            let (s, c) = (angle * (1 + p + q) as f64).sin_cos();
            // Left and right rotations in the (p, q) plane keep the singular values.
            for row in m.iter_mut().chain(right.iter_mut()) {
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
        (m, right)
    }

    fn determinant(j: &Matrix) -> f64 {
        crate::solve_transposed(j, &[0.0; 6]).expect("regular").1
    }

    #[test]
    fn the_minors_certificate_agrees_with_the_pivots_count() {
        // Random tridiagonal matrices (the second lane diagonal), bounds 1e-9 and 1e-13 above
        // and below the largest eigenvalue (located by bisection on the pivots' count), and at
        // half of it: "all below" exactly when the pivots count no eigenvalue above; a NaN
        // anywhere is never "all below".
        let mut uniform = crate::uniform_from(7);
        for _ in 0..200 {
            let mut t = Tridiagonal::default();
            for i in 0..6 {
                t.diagonal[i] = [uniform(), uniform()];
            }
            for i in 0..5 {
                t.squares[i] = [uniform() * 0.1, 0.0];
            }
            let largest = lanes(|l| {
                let (mut low, mut high) = (-1.0, 2.0);
                for _ in 0..80 {
                    let middle = 0.5 * (low + high);
                    let above = eigenvalues_above(&t, [middle; 2]);
                    if above[l] > 0 {
                        low = middle
                    } else {
                        high = middle
                    }
                }
                high
            });
            for factor in [1.0 + 1e-9, 1.0 + 1e-13, 1.0 - 1e-13, 1.0 - 1e-9, 0.5] {
                let bound = lanes(|l| largest[l] * factor);
                let expected = eigenvalues_above(&t, bound).map(|n| n == 0);
                assert_eq!(all_below(&t, bound), expected, "{factor}: {:?}", t.diagonal);
            }
            let mut nan = t;
            nan.diagonal[2][1] = f64::NAN;
            assert!(!all_below(&nan, [10.0; 2])[1]);
        }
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
    fn proves_repeated_and_clustered_extreme_singular_values() {
        // Laguerre converges only linearly to a double eigenvalue: the second round proves it.
        for sigma in [
            [3.0, 3.0, 1.0, 1.0, 0.5, 0.5],
            [2.0, 2.0, 2.0, 1e-2, 1e-2, 1e-2],
            [5.0, 5.0 - 1e-9, 1.0, 0.7, 0.2, 0.2 + 1e-9],
        ] {
            for angle in [0.2, 0.9] {
                let j = with_singular_values(sigma, angle);
                let expected = sigma[0] / sigma.iter().fold(f64::INFINITY, |a, b| a.min(*b));
                let got = condition_number(&j).unwrap_or_else(|| panic!("{sigma:?} {angle}"));
                assert!((got / expected - 1.0).abs() < 1e-13 + 16.0 * f64::EPSILON * expected, "{sigma:?}: {got}");
            }
        }
    }

    /// Each vector within `tolerance` of ± the expected unit vector.
    fn assert_near(got: &[f64; 6], expected: &[f64; 6], tolerance: f64) {
        let sign = (0..6).map(|k| got[k] * expected[k]).sum::<f64>().signum();
        let error = (0..6).map(|k| (got[k] - sign * expected[k]).powi(2)).sum::<f64>().sqrt();
        assert!(error < tolerance, "{got:?} against {expected:?}: {error:e}");
    }

    #[test]
    fn gives_the_singular_vectors_of_the_extreme_singular_values() {
        for (sigma, angle) in [([3.5, 2.4, 2.3, 0.9, 0.67, 0.32], 0.7), ([8.0, 1.0, 1.0, 1.0, 1.0, 1e-4], 0.3)] {
            let (j, right) = with_singular_vectors(sigma, angle);
            let Extremes { condition, largest: (largest_squared, largest), smallest: (smallest_squared, smallest) } =
                condition_number_with_vectors(&j).unwrap();
            assert!((largest_squared / (sigma[0] * sigma[0]) - 1.0).abs() < 1e-13, "{largest_squared}");
            let error = smallest_squared / (sigma[5] * sigma[5]) - 1.0;
            assert!(error.abs() < 1e-13 + 16.0 * f64::EPSILON * condition, "{smallest_squared}");
            assert!((condition / condition_number(&j).unwrap() - 1.0).abs() < 2e-13, "{condition}");
            // σ_min's vector comes from J⁻¹, accurate to about ε·κ.
            assert_near(&largest, &right[0], 1e-13);
            assert_near(&smallest, &right[5], 1e-13 + 16.0 * f64::EPSILON * condition);
        }
    }

    #[test]
    fn separates_close_extreme_singular_values_but_not_equal_ones() {
        // σ₁ and σ₂ within 0.05 %, σ₅ and σ₆ within 5e-6: inverse iteration still tells them
        // apart, each vector to about 1e-13 over the gap.
        let (close, right) = with_singular_vectors([3.0, 2.9985, 1.0, 1.0, 0.4 + 2e-6, 0.4], 0.4);
        let Extremes { condition, largest: (_, largest), smallest: (_, smallest) } =
            condition_number_with_vectors(&close).unwrap();
        assert!((condition / (3.0 / 0.4) - 1.0).abs() < 1e-13, "{condition}");
        assert_near(&largest, &right[0], 1e-10);
        assert_near(&smallest, &right[5], 1e-8);
        // A double σ_max or σ_min has no single vector, and κ no derivative.
        for sigma in [[3.0, 3.0, 1.0, 1.0, 0.5, 0.4], [3.0, 2.0, 1.0, 1.0, 0.4, 0.4]] {
            let double = with_singular_values(sigma, 0.4);
            assert_eq!(condition_number_with_vectors(&double), None, "{sigma:?}");
            assert!(condition_number(&double).is_some());
        }
    }

    #[test]
    fn gives_up_without_a_proof_or_a_regular_matrix() {
        let mut singular = with_singular_values([3.0, 2.0, 1.0, 1.0, 0.5, 0.4], 0.4);
        singular[5] = singular[4];
        assert_eq!(condition_number(&singular), None);
        assert_eq!(condition_number_with_vectors(&singular), None);
        assert_eq!(condition_bound(&singular, 0.0), f64::INFINITY);
        let mut nan = singular;
        nan[0][0] = f64::NAN;
        assert_eq!(condition_number(&nan), None);
        assert_eq!(condition_bound(&nan, 1.0), f64::INFINITY);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_and_baseline_builds_agree_bit_for_bit() {
        if !crate::avx() {
            eprintln!("no AVX on this CPU: only the baseline build runs here");
            return;
        }
        // Singular values over ten decades, some repeated, and matrices of random entries.
        let mut uniform = crate::uniform_from(0x2545_f491_4f6c_dd1d);
        let bits = |result: Option<Extremes>| {
            result.map(|Extremes { condition, largest: (a, top), smallest: (b, bottom) }| {
                (condition.to_bits(), a.to_bits(), b.to_bits(), top.map(f64::to_bits), bottom.map(f64::to_bits))
            })
        };
        let (mut proven, mut with_vectors_found) = (0, 0);
        for k in 0..3000 {
            let j = if k % 3 == 0 {
                core::array::from_fn(|_| core::array::from_fn(|_| 2.0 * uniform() - 1.0))
            } else {
                let mut sigma: [f64; 6] = core::array::from_fn(|_| 10f64.powf(5.0 * (2.0 * uniform() - 1.0)));
                if k % 3 == 2 {
                    sigma[1] = sigma[0];
                }
                with_singular_values(sigma, 3.0 * uniform())
            };
            let condition = unsafe { condition_number_avx(&j) };
            assert_eq!(condition.map(f64::to_bits), condition_number_baseline(&j).map(f64::to_bits), "matrix {k}");
            let determinant = uniform();
            let bound = unsafe { condition_bound_avx(&j, determinant) };
            assert_eq!(bound.to_bits(), condition_bound_baseline(&j, determinant).to_bits(), "matrix {k}");
            proven += usize::from(condition.is_some());
            // From the inverse a caller has, the same bits.
            let from = inverse_transposed(&j).and_then(|inverse| unsafe { number_from_avx(&j, &inverse) });
            assert_eq!(from.map(f64::to_bits), condition.map(f64::to_bits), "matrix {k} from its inverse");
            let with_vectors = inverse_transposed(&j).and_then(|inverse| unsafe { vectors_avx(&j, &inverse) });
            let baseline = inverse_transposed(&j).and_then(|inverse| vectors_baseline(&j, &inverse));
            assert_eq!(bits(with_vectors), bits(baseline), "matrix {k} with vectors");
            // With its vectors, the condition number is the one without them, to the bit (the
            // rigid FMU reports the one its derivatives computed).
            if let Some(Extremes { condition: with, .. }) = with_vectors {
                assert_eq!(Some(with.to_bits()), condition.map(f64::to_bits), "matrix {k}: κ with its vectors");
            }
            with_vectors_found += usize::from(with_vectors.is_some());
        }
        // Most are proven, so the comparison covers the whole method, not only its refusals.
        assert!(proven > 2500, "{proven} proven");
        assert!(with_vectors_found > 1500, "{with_vectors_found} with vectors");
    }
}
