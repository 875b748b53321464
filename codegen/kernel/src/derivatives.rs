//! The rigid model's derivatives with respect to its 24 inputs, completed from what the
//! generated code derives symbolically: the slider motion's, J's and Q's. The forces follow
//! from Jᵀ·F = Q by the implicit function theorem, ∂F = J⁻ᵀ·(∂Q − ∂Jᵀ·F), with J factorised
//! once for all 25 right-hand sides.

/// ∂/∂u of the rigid results, u the pose, rate, acceleration and load inputs in signal order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    pub jacobian: [[f64; 6]; 6],
    /// `[k][i][j]`: ∂J_ij/∂q_k (J reads the pose only).
    pub jacobian_derivatives: [[[f64; 6]; 6]; 6],
    /// Rows s₁…s₆, ṡ₁…ṡ₆, s̈₁…s̈₆; columns the inputs.
    pub motion: [[f64; 24]; 18],
    pub forces: [f64; 6],
    /// `[u][i]`: ∂F_i/∂u.
    pub force_derivatives: [[f64; 6]; 24],
}

impl Derivatives {
    /// From J, Q and their derivatives (`generalized_force_derivatives[i][u]` = ∂Q_i/∂u);
    /// None if J is singular.
    pub fn new(
        jacobian: [[f64; 6]; 6],
        generalized_force: [f64; 6],
        motion: [[f64; 24]; 18],
        jacobian_derivatives: [[[f64; 6]; 6]; 6],
        generalized_force_derivatives: [[f64; 24]; 6],
    ) -> Option<Derivatives> {
        let lu = TransposedLu::new(&jacobian)?;
        let forces = lu.solve(&generalized_force);
        let force_derivatives = core::array::from_fn(|u| {
            let mut rhs: [f64; 6] = core::array::from_fn(|i| generalized_force_derivatives[i][u]);
            if u < 6 {
                let dj = &jacobian_derivatives[u];
                for (j, r) in rhs.iter_mut().enumerate() {
                    *r -= (0..6).fold(0.0, |sum, i| sum + dj[i][j] * forces[i]);
                }
            }
            lu.solve(&rhs)
        });
        Some(Derivatives { jacobian, jacobian_derivatives, motion, forces, force_derivatives })
    }
}

/// P·Jᵀ = L·U with partial pivoting, for many solves of Jᵀ·x = b.
struct TransposedLu {
    /// L below the diagonal (unit diagonal implied), U on and above it.
    lu: [[f64; 6]; 6],
    inverse_pivots: [f64; 6],
    /// Row k of P·Jᵀ is row `rows[k]` of Jᵀ.
    rows: [usize; 6],
}

impl TransposedLu {
    fn new(jacobian: &[[f64; 6]; 6]) -> Option<TransposedLu> {
        let mut lu: [[f64; 6]; 6] = core::array::from_fn(|r| core::array::from_fn(|c| jacobian[c][r]));
        let mut rows: [usize; 6] = core::array::from_fn(|k| k);
        let mut inverse_pivots = [0.0; 6];
        let largest = lu.as_flattened().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..6 {
            let pivot = (k + 1..6).fold(k, |best, r| if lu[r][k].abs() > lu[best][k].abs() { r } else { best });
            lu.swap(k, pivot);
            rows.swap(k, pivot);
            // Singular: a pivot at most 1e-12 of J's largest entry (NaN fails the test too).
            if lu[k][k].abs().partial_cmp(&(1e-12 * largest)) != Some(core::cmp::Ordering::Greater) {
                return None;
            }
            inverse_pivots[k] = 1.0 / lu[k][k];
            let pivot_row = lu[k];
            for row in lu.iter_mut().skip(k + 1) {
                let factor = row[k] * inverse_pivots[k];
                row[k] = factor;
                for c in k + 1..6 {
                    row[c] -= factor * pivot_row[c];
                }
            }
        }
        Some(TransposedLu { lu, inverse_pivots, rows })
    }

    fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut x: [f64; 6] = core::array::from_fn(|k| b[self.rows[k]]);
        for r in 1..6 {
            x[r] -= (0..r).fold(0.0, |sum, c| sum + self.lu[r][c] * x[c]);
        }
        for r in (0..6).rev() {
            let known = (r + 1..6).fold(0.0, |sum, c| sum + self.lu[r][c] * x[c]);
            x[r] = (x[r] - known) * self.inverse_pivots[r];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::TransposedLu;

    #[test]
    fn solves_like_the_forces_solve() {
        let j: [[f64; 6]; 6] = core::array::from_fn(|i| {
            core::array::from_fn(|k| if k == (i + 1) % 6 { 2.0 + i as f64 } else { 0.1 * (i + k) as f64 })
        });
        let b = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
        let (expected, _) = crate::solve_transposed(&j, &b).unwrap();
        let got = TransposedLu::new(&j).unwrap().solve(&b);
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 1e-13 * e.abs().max(1.0), "{got:?} {expected:?}");
        }
        let mut singular = j;
        singular[5] = singular[4];
        assert!(TransposedLu::new(&singular).is_none());
    }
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
