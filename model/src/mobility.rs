//! Mobility: the paper's modified Kutzbach–Grübler count and its numeric check by screw theory.

use nalgebra::{DMatrix, Vector3, Vector6};

use crate::geometry::Rig;
use crate::kinematics::{ChainPosition, KinematicsError};

/// Counts of the modified Kutzbach–Grübler criterion `M = d(n − g − 1) + Σf − ν`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GrueblerCount {
    /// Order of the mechanism (6 − common constraints).
    pub order: i32,
    /// Bodies, base included.
    pub bodies: i32,
    pub joints: i32,
    pub joint_freedoms: i32,
    pub redundant_constraints: i32,
    pub mobility: i32,
}

/// The 6-PSU count: base, platform, six sliders, six struts; joints P (1), S (3), U (2) per chain.
/// The chains' reciprocal screws differ, so there is no common constraint (d = 6) and ν = 0.
pub fn gruebler_count() -> GrueblerCount {
    let (order, chains) = (6, 6);
    let bodies = 2 + 2 * chains;
    let joints = 3 * chains;
    let joint_freedoms = chains * (1 + 3 + 2);
    let redundant_constraints = 0;
    GrueblerCount {
        order,
        bodies,
        joints,
        joint_freedoms,
        redundant_constraints,
        mobility: order * (bodies - joints - 1) + joint_freedoms - redundant_constraints,
    }
}

/// A unit twist (ω; v at the base origin) of a revolute axis `w` through `p`.
fn revolute(w: Vector3<f64>, p: &Vector3<f64>) -> Vector6<f64> {
    let v = p.cross(&w);
    Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

/// Dimension of the null space of the loop-closure constraint Jacobian at pose q.
///
/// Unknowns: the six joint rates of every chain (P, S as three revolutes at B, U as two
/// revolutes ⊥ the strut at U) and the platform twist: 42. Constraints: each chain's end twist
/// equals the platform twist: 36. The null-space dimension is the mobility at that pose.
pub fn numeric_mobility(rig: &Rig, q: &Vector6<f64>) -> Result<usize, KinematicsError> {
    let (o0, rot) = rig.placement(q);
    let mut constraints = DMatrix::<f64>::zeros(36, 42);
    for (i, chain) in rig.chains.iter().enumerate() {
        let (b, u) = match crate::kinematics::chain_position(chain, rig.strut.length, &o0, &rot) {
            ChainPosition::Reached { b, u, .. } => (b, u),
            ChainPosition::Unreachable { short_by } => {
                return Err(KinematicsError::Unreachable { chain: i + 1, short_by })
            }
        };
        let axis = (u - b).normalize();
        let across = axis.cross(&chain.rail_direction).try_normalize(1e-12).unwrap_or_else(|| {
            let helper = if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
            axis.cross(&helper).normalize()
        });
        let d = chain.rail_direction;
        let twists = [
            Vector6::new(0.0, 0.0, 0.0, d.x, d.y, d.z),
            revolute(Vector3::x(), &b),
            revolute(Vector3::y(), &b),
            revolute(Vector3::z(), &b),
            revolute(across, &u),
            revolute(axis.cross(&across), &u),
        ];
        for (k, twist) in twists.iter().enumerate() {
            constraints.fixed_view_mut::<6, 1>(6 * i, 6 * i + k).copy_from(twist);
        }
        constraints.fixed_view_mut::<6, 6>(6 * i, 36).fill_with_identity();
        constraints.fixed_view_mut::<6, 6>(6 * i, 36).scale_mut(-1.0);
    }
    // An iteration limit: no hang on any input; a non-converging SVD counts as singular.
    let Some(svd) = constraints.try_svd(false, false, 5.0 * f64::EPSILON, 10_000) else {
        return Err(KinematicsError::SingularJacobian);
    };
    let singular_values = svd.singular_values;
    let tolerance = 1e-10 * singular_values.max();
    let rank = singular_values.iter().filter(|&&v| v > tolerance).count();
    Ok(42 - rank)
}
