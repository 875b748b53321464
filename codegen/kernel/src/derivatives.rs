//! The rigid model's derivatives with respect to its 24 inputs, completed from what the
//! generated code derives symbolically: the slider motion's, J's and Q's. The forces follow
//! from Jᵀ·F = Q by the implicit function theorem, ∂F = J⁻ᵀ·(∂Q − ∂Jᵀ·F), with J⁻ᵀ formed
//! once for all 24 right-hand sides.

/// ∂/∂u of the rigid results, u the pose, rate, acceleration and load inputs in signal order,
/// with the results themselves: the same bits as `evaluate`'s, so that a caller that needs both
/// evaluates once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    pub solution: crate::Solution,
    /// J⁻ᵀ, which the forces' derivatives are solved with (the condition number's vectors
    /// need it too).
    pub jacobian_inverse_transposed: [[f64; 6]; 6],
    /// `[k][i][j]`: ∂J_ij/∂q_k (J reads the pose only).
    pub jacobian_derivatives: [[[f64; 6]; 6]; 6],
    /// `[u][r]`: ∂/∂u of r = s₁…s₆, ṡ₁…ṡ₆, s̈₁…s̈₆ (by input, as the FMUs' tables).
    pub motion: [[f64; 18]; 24],
    /// `[u][i]`: ∂F_i/∂u.
    pub force_derivatives: [[f64; 6]; 24],
}

impl Derivatives {
    /// From the slider motion, J, Q and their derivatives (`generalized_force_derivatives[i][u]`
    /// = ∂Q_i/∂u), solving Jᵀ·F = Q as `evaluate` does; Err(`singular`) if J is singular.
    /// Inlined, so that the generated arrays are built in place, and a Result, not an Option to
    /// convert: each move of these 7 kB is a memcpy.
    #[inline(always)]
    pub fn new<E>(
        terms: crate::Terms,
        motion: [[f64; 18]; 24],
        jacobian_derivatives: [[[f64; 6]; 6]; 6],
        generalized_force_derivatives: [[f64; 24]; 6],
        singular: E,
    ) -> Result<Derivatives, E> {
        // One elimination gives the forces with `evaluate`'s bits and the inverse that serves
        // all 24 right-hand sides: a product each, no solve.
        let Ok((solution, Some(inverse))) = crate::Solution::solve_with_inverse(terms) else {
            return Err(singular);
        };
        let columns: [[f64; 6]; 6] = core::array::from_fn(|c| core::array::from_fn(|r| inverse[r][c]));
        // A loop, not `array::from_fn`: its closure would not be inlined into an AVX build.
        let mut force_derivatives = [[0.0; 6]; 24];
        for (u, derivative) in force_derivatives.iter_mut().enumerate() {
            let mut rhs: [f64; 6] = core::array::from_fn(|i| generalized_force_derivatives[i][u]);
            if u < 6 {
                let through_jacobian = combination(&jacobian_derivatives[u], &solution.forces);
                for (r, t) in rhs.iter_mut().zip(through_jacobian) {
                    *r -= t;
                }
            }
            *derivative = combination(&columns, &rhs);
        }
        Ok(Derivatives {
            solution,
            jacobian_inverse_transposed: inverse,
            jacobian_derivatives,
            motion,
            force_derivatives,
        })
    }
}

/// Σ_k weights_k·vectors_k, summed in k's order: whole rows at a time, which vectorize.
#[inline(always)]
fn combination(vectors: &[[f64; 6]; 6], weights: &[f64; 6]) -> [f64; 6] {
    let mut sum = [0.0; 6];
    for (vector, &weight) in vectors.iter().zip(weights) {
        for (s, v) in sum.iter_mut().zip(vector) {
            *s += v * weight;
        }
    }
    sum
}

/// ∂/∂ of the elastic results with respect to the knowns of `elastic_evaluate` (q, q̇, the
/// slider motion s, ṡ, s̈ and the load: 36 columns in that order), completed from the generated
/// partials: M·q̈ = r gives ∂q̈ = M⁻¹·(∂r − ∂M·q̈), M factorised once, and the slider forces
/// carry ∂q̈ through their q̈ terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticDerivatives {
    pub q_ddot: [[f64; 36]; 6],
    pub forces: [[f64; 36]; 6],
    pub tensions: [[f64; 36]; 6],
    /// For the natural frequencies: M, its upper triangle's partials (row order), the strut
    /// length gradients (row i: ∇l_i in q) and their partials (row 6i + k: ∂(∇l_i)_k).
    pub mass_matrix: [[f64; 6]; 6],
    pub mass_matrix_partials: [[f64; 36]; 21],
    pub length_gradients: [[f64; 6]; 6],
    pub length_gradient_partials: [[f64; 36]; 36],
}

/// The generated partials [`ElasticDerivatives::new`] completes.
pub struct ElasticPartials {
    pub mass_matrix: [[f64; 36]; 21],
    pub generalized_force: [[f64; 36]; 6],
    pub tensions: [[f64; 36]; 6],
    /// With the six columns of q̈ after the 36 knowns.
    pub forces: [[f64; 42]; 6],
    pub length_gradients: [[f64; 36]; 36],
}

impl ElasticDerivatives {
    /// From M (full), the solved q̈, the length gradients and the partials; None if M is not
    /// positive definite.
    #[allow(clippy::needless_range_loop)] // columns of several tables by one index
    pub fn new(
        mass_matrix: [[f64; 6]; 6],
        q_ddot: [f64; 6],
        length_gradients: [[f64; 6]; 6],
        partials: &ElasticPartials,
    ) -> Option<ElasticDerivatives> {
        let factor = crate::SymmetricFactor::new(&mass_matrix);
        if !factor.is_positive_definite(&mass_matrix) {
            return None;
        }
        let mut acceleration = [[0.0; 36]; 6];
        for c in 0..36 {
            // ∂r − ∂M·q̈, ∂M from its upper triangle.
            let mut rhs: [f64; 6] = core::array::from_fn(|i| partials.generalized_force[i][c]);
            let mut k = 0;
            for row in 0..6 {
                for column in row..6 {
                    let dm = partials.mass_matrix[k][c];
                    rhs[row] -= dm * q_ddot[column];
                    if column != row {
                        rhs[column] -= dm * q_ddot[row];
                    }
                    k += 1;
                }
            }
            let dq = factor.solve(&rhs);
            for (row, v) in dq.iter().enumerate() {
                acceleration[row][c] = *v;
            }
        }
        let forces = core::array::from_fn(|i| {
            let f = &partials.forces[i];
            core::array::from_fn(|c| f[c] + (0..6).fold(0.0, |sum, k| sum + f[36 + k] * acceleration[k][c]))
        });
        Some(ElasticDerivatives {
            q_ddot: acceleration,
            forces,
            tensions: partials.tensions,
            mass_matrix,
            mass_matrix_partials: partials.mass_matrix,
            length_gradients,
            length_gradient_partials: partials.length_gradients,
        })
    }
}
