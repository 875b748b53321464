//! The rigid model's derivatives with respect to its 24 inputs, completed from what the
//! generated code derives symbolically: the slider motion's, J's and Q's. The forces follow
//! from Jᵀ·F = Q by the implicit function theorem, ∂F = J⁻ᵀ·(∂Q − ∂Jᵀ·F), with J⁻ᵀ formed
//! once for all 24 right-hand sides.

/// ∂/∂u of the rigid results, u the pose, rate, acceleration and load inputs in signal order,
/// with the results themselves: the same bits as `evaluate`'s, so that a caller that needs both
/// evaluates once. The generated `evaluate_derivatives` writes the symbolic ones into a caller's
/// `Derivatives` as it computes each (a value stored is not live until the end of that long
/// function, in a register or a spill), then [`Derivatives::solve`] completes them.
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
    /// `[i][u]`: ∂Q_i/∂u, which the forces' derivatives are solved from.
    pub generalized_force_derivatives: [[f64; 24]; 6],
    /// `[i][u]`: ∂F_i/∂u.
    pub force_derivatives: [[f64; 24]; 6],
}

impl Derivatives {
    /// Every value zero: a buffer for `evaluate_derivatives` to write into (it leaves the
    /// derivatives that are zero for every input as they are).
    pub const ZERO: Derivatives = Derivatives {
        solution: crate::Solution {
            s: [0.0; 6],
            s_dot: [0.0; 6],
            s_ddot: [0.0; 6],
            jacobian: [[0.0; 6]; 6],
            determinant: 0.0,
            forces: [0.0; 6],
        },
        jacobian_inverse_transposed: [[0.0; 6]; 6],
        jacobian_derivatives: [[[0.0; 6]; 6]; 6],
        motion: [[0.0; 18]; 24],
        generalized_force_derivatives: [[0.0; 24]; 6],
        force_derivatives: [[0.0; 24]; 6],
    };

    /// Completes the derivatives from the slider motion, J and Q once the generated code has
    /// written the motion's, J's and Q's: solves Jᵀ·F = Q as `evaluate` does and gives the
    /// forces' derivatives; Err(`singular`) if J is singular.
    #[inline(always)]
    pub fn solve<E>(&mut self, terms: crate::Terms, singular: E) -> Result<(), E> {
        // One elimination gives the forces with `evaluate`'s bits and the inverse that serves
        // all 24 right-hand sides: a product each, no solve.
        // Field by field: a `Solution` built and then moved in was two calls of memcpy.
        let (crate::SliderMotion { s, s_dot, s_ddot }, jacobian, generalized_force) = terms;
        let Some((forces, determinant, Some(inverse))) =
            crate::solve::solve_and_inverse_transposed(&jacobian, &generalized_force)
        else {
            return Err(singular);
        };
        let solution = &mut self.solution;
        (solution.s, solution.s_dot, solution.s_ddot) = (s, s_dot, s_ddot);
        (solution.jacobian, solution.determinant, solution.forces) = (jacobian, determinant, forces);
        self.jacobian_inverse_transposed = inverse;
        force_derivatives(
            &self.jacobian_inverse_transposed,
            &self.solution.forces,
            &self.jacobian_derivatives,
            &self.generalized_force_derivatives,
            &mut self.force_derivatives,
        );
        Ok(())
    }
}

crate::avx_dispatched! {
/// ∂F = J⁻ᵀ·(∂Q − ∂Jᵀ·F) into `force_derivatives` by force row (`[i][u]`), each row's 24
/// columns side by side, which vectorize. Out of line: inlined into the generated function, its
/// rows competed for registers with the generated values (as many instructions as a loop over
/// the columns).
pub fn force_derivatives / force_derivatives_baseline, force_derivatives_sse2, force_derivatives_avx
(
    inverse: &[[f64; 6]; 6],
    forces: &[f64; 6],
    jacobian_derivatives: &[[[f64; 6]; 6]; 6],
    generalized_force_derivatives: &[[f64; 24]; 6],
    force_derivatives: &mut [[f64; 24]; 6]
) {
    // (∂Jᵀ/∂q_u·F)_k = Σ_m F_m·∂J_mk/∂q_u, and ∂J_mk/∂q_u = ∂J_mu/∂q_k (J = ∂s/∂q, the same
    // expressions): row k's six pose columns are one combination.
    let mut rhs = *generalized_force_derivatives;
    for (row, derivatives) in rhs.iter_mut().zip(jacobian_derivatives) {
        let through_jacobian = combination(derivatives, forces);
        for (r, t) in row.iter_mut().zip(through_jacobian) {
            *r -= t;
        }
    }
    // ∂F_i = Σ_k (J⁻ᵀ)_ik·rhs_k, summed in k's order as a solve for each column would.
    for (out, weights) in force_derivatives.iter_mut().zip(inverse) {
        let mut sum = [0.0; 24];
        for (row, &weight) in rhs.iter().zip(weights) {
            for (s, v) in sum.iter_mut().zip(row) {
                *s += v * weight;
            }
        }
        *out = sum;
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// ∂F column by column, as a solve for each input would sum: rhs = ∂Q/∂u − ∂Jᵀ/∂u·F from
    /// ∂J/∂q_u itself, then J⁻ᵀ·rhs.
    #[allow(clippy::needless_range_loop)] // columns by index
    fn by_column(
        inverse: &[[f64; 6]; 6],
        forces: &[f64; 6],
        jacobian_derivatives: &[[[f64; 6]; 6]; 6],
        generalized_force_derivatives: &[[f64; 24]; 6],
    ) -> [[f64; 24]; 6] {
        let mut result = [[0.0; 24]; 6];
        for u in 0..24 {
            let mut rhs: [f64; 6] = core::array::from_fn(|k| generalized_force_derivatives[k][u]);
            if u < 6 {
                let through_jacobian = combination(&jacobian_derivatives[u], forces);
                for (r, t) in rhs.iter_mut().zip(through_jacobian) {
                    *r -= t;
                }
            }
            let columns: [[f64; 6]; 6] = core::array::from_fn(|c| core::array::from_fn(|r| inverse[r][c]));
            for (i, v) in combination(&columns, &rhs).into_iter().enumerate() {
                result[i][u] = v;
            }
        }
        result
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // a symmetric fill by index
    fn the_force_rows_have_the_bits_of_a_solve_per_column_in_both_builds() {
        let mut unit = crate::uniform_from(0x5851_f42d_4c95_7f2d);
        let mut uniform = move || unit() * 2.0 - 1.0;
        for _ in 0..500 {
            let inverse: [[f64; 6]; 6] = core::array::from_fn(|_| core::array::from_fn(|_| uniform()));
            let forces: [f64; 6] = core::array::from_fn(|_| 1e4 * uniform());
            // ∂J_mk/∂q_u = ∂J_mu/∂q_k, as for any J = ∂s/∂q.
            let mut jacobian_derivatives = [[[0.0; 6]; 6]; 6];
            for u in 0..6 {
                for m in 0..6 {
                    for k in u..6 {
                        let v = uniform();
                        jacobian_derivatives[u][m][k] = v;
                        jacobian_derivatives[k][m][u] = v;
                    }
                }
            }
            let generalized_force_derivatives: [[f64; 24]; 6] =
                core::array::from_fn(|_| core::array::from_fn(|_| 1e3 * uniform()));
            let arguments = (&inverse, &forces, &jacobian_derivatives, &generalized_force_derivatives);
            let expected = by_column(arguments.0, arguments.1, arguments.2, arguments.3);
            let bits = |m: &[[f64; 24]; 6]| m.as_flattened().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let mut baseline = [[f64::NAN; 24]; 6];
            force_derivatives_baseline(arguments.0, arguments.1, arguments.2, arguments.3, &mut baseline);
            assert_eq!(bits(&baseline), bits(&expected));
            let mut dispatched = [[f64::NAN; 24]; 6];
            force_derivatives(arguments.0, arguments.1, arguments.2, arguments.3, &mut dispatched);
            assert_eq!(bits(&dispatched), bits(&expected));
        }
    }
}
