//! Closed-form inverse position and the first-order influence coefficients (velocities and
//! accelerations of every body) of the 6-PSU manipulator.

use std::fmt;

use nalgebra::{Matrix3, Matrix3x6, Matrix6, RowVector6, Vector3, Vector6};

use crate::geometry::{Chain, Rig};
use crate::signals::{rigid, Key};

/// Below this strut-to-rail angle (rad from perpendicular) J is treated as singular.
const SINGULAR_ANGLE: f64 = 1e-9;

/// Pose, pose rates and pose accelerations: `q = (x, y, z, roll, pitch, yaw)` and its time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    pub qdd: Vector6<f64>,
}

impl Motion {
    /// A pose at rest.
    pub fn at_rest(q: Vector6<f64>) -> Motion {
        Motion { q, ..Motion::default() }
    }
}

/// Why a pose has no valid kinematics.
#[derive(Clone, Debug, PartialEq)]
pub enum KinematicsError {
    /// An input is NaN or infinite; `variable` is e.g. `pitch_dot`.
    NonFinite { variable: String },
    /// The strut of `chain` (1-based) cannot reach its rail.
    Unreachable { chain: usize, short_by: f64 },
    /// The strut of `chain` is perpendicular to its rail: J is singular.
    Singular { chain: usize },
    /// J is singular although every strut meets its rail at an angle (a parallel singularity).
    SingularJacobian,
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KinematicsError::NonFinite { variable } => write!(f, "input `{variable}` is not finite"),
            KinematicsError::Unreachable { chain, short_by } => write!(
                f,
                "chain {chain}: unreachable, the strut is {:.1} mm too short to reach the rail",
                short_by * 1e3
            ),
            KinematicsError::Singular { chain } => {
                write!(f, "chain {chain}: strut perpendicular to its rail, the Jacobian is singular")
            }
            KinematicsError::SingularJacobian => {
                write!(f, "the Jacobian is singular (parallel singularity): the slider forces are undetermined")
            }
        }
    }
}

impl std::error::Error for KinematicsError {}

/// `R = Rz(γ)·Ry(β)·Rx(α)`: platform axes to base axes.
pub fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), pitch);
    let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    (rz * ry * rx).into_inner()
}

/// E with `ω = E·(α̇, β̇, γ̇)`, ω in base axes: the columns are the three rotation axes as they
/// stand after the rotations that follow them (α about Rz·Ry·Xb, β about Rz·Yb, γ about Zb).
pub fn euler_rate_matrix(pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sb, cb) = pitch.sin_cos();
    let (sg, cg) = yaw.sin_cos();
    Matrix3::new(
        cg * cb,
        -sg,
        0.0, //
        sg * cb,
        cg,
        0.0, //
        -sb,
        0.0,
        1.0,
    )
}

/// Inverse position of one chain for a given platform placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChainPosition {
    Reached {
        /// Slider position along the rail, m.
        s: f64,
        /// Spherical joint B, base axes.
        b: Vector3<f64>,
        /// Universal joint U, base axes.
        u: Vector3<f64>,
        /// Angle of the strut away from the plane perpendicular to the rail, rad.
        strut_rail_angle: f64,
    },
    Unreachable {
        /// Distance from U to the rail line minus the strut length, m.
        short_by: f64,
    },
}

/// `U = O0 + R·u`, `w = U − P`, `s = d·w + branch·√((d·w)² − |w|² + l²)`.
pub fn chain_position(chain: &Chain, length: f64, o0: &Vector3<f64>, rot: &Matrix3<f64>) -> ChainPosition {
    let u = o0 + rot * chain.joint;
    let w = u - chain.rail_point;
    let along = chain.rail_direction.dot(&w);
    let discriminant = along * along - w.norm_squared() + length * length;
    if discriminant < 0.0 {
        let distance_to_rail = (w.norm_squared() - along * along).max(0.0).sqrt();
        return ChainPosition::Unreachable { short_by: distance_to_rail - length };
    }
    let root = discriminant.sqrt();
    let s = along + chain.branch * root;
    ChainPosition::Reached {
        s,
        b: chain.rail_point + s * chain.rail_direction,
        u,
        // |n·d| = root for n = U − B, so sin(angle) = root / l.
        strut_rail_angle: (root / length).min(1.0).asin(),
    }
}

/// Everything kinematic about one chain at a motion state; base axes throughout.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainKinematics {
    pub s: f64,
    pub s_dot: f64,
    pub s_ddot: f64,
    pub b: Vector3<f64>,
    pub u: Vector3<f64>,
    /// Strut vector U − B (length l).
    pub strut: Vector3<f64>,
    pub strut_rail_angle: f64,
    /// Row i of J: `ṡ_i = J_i·q̇`.
    pub jacobian_row: RowVector6<f64>,
    /// First-order influence coefficients of U: `U̇ = G_U·q̇`.
    pub joint_influence: Matrix3x6<f64>,
    pub u_vel: Vector3<f64>,
    pub u_acc: Vector3<f64>,
    /// Strut CoM influence coefficients: `v_c = G_c·q̇`.
    pub strut_com_influence: Matrix3x6<f64>,
    /// Strut angular-velocity influence coefficients: `ω_s = G_ω·q̇` (the part ⊥ the axis).
    pub strut_omega_influence: Matrix3x6<f64>,
    pub strut_com_vel: Vector3<f64>,
    pub strut_com_acc: Vector3<f64>,
    /// Strut angular velocity perpendicular to its axis (the axial spin carries no energy).
    pub strut_omega: Vector3<f64>,
    pub strut_alpha: Vector3<f64>,
}

/// Kinematics of the whole rig at a motion state.
#[derive(Clone, Debug, PartialEq)]
pub struct RigKinematics {
    pub o0: Vector3<f64>,
    pub o0_vel: Vector3<f64>,
    pub o0_acc: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    /// Euler-rate matrix E, `ω = E·(α̇, β̇, γ̇)`.
    pub euler_rates: Matrix3<f64>,
    /// Platform angular velocity and acceleration, base axes.
    pub omega: Vector3<f64>,
    pub alpha: Vector3<f64>,
    pub chains: [ChainKinematics; 6],
    /// J with `ṡ = J·q̇`.
    pub jacobian: Matrix6<f64>,
}

impl RigKinematics {
    pub fn slider_positions(&self) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.chains[i].s)
    }
    pub fn slider_velocities(&self) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.chains[i].s_dot)
    }
    pub fn slider_accelerations(&self) -> Vector6<f64> {
        Vector6::from_fn(|i, _| self.chains[i].s_ddot)
    }

    /// Influence coefficients of a platform point at `r` from O0 (base axes).
    pub fn point_influence(&self, r: &Vector3<f64>) -> Matrix3x6<f64> {
        point_influence(&self.euler_rates, r)
    }

    /// Influence coefficients of the platform angular velocity: `ω = [0 E]·q̇`.
    pub fn omega_influence(&self) -> Matrix3x6<f64> {
        let mut g = Matrix3x6::zeros();
        g.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.euler_rates);
        g
    }
}

/// 2-norm condition number σ_max/σ_min of a Jacobian (infinite when singular).
/// The default largest Jacobian condition number the FMUs accept (parameter
/// `max_jacobian_condition`). Over 20,000 sampled poses of the default rig's workspace the
/// condition stays below 21 (11.2 at home); 1e6 lets through every pose a test would use and
/// stops the ones so near a singularity that the forces mean nothing (|F| ~ 1e6 × nominal).
pub const DEFAULT_MAX_JACOBIAN_CONDITION: f64 = 1e6;

/// The 2-norm condition number; infinite for a matrix that is singular, not finite or whose
/// SVD does not converge (a bounded number of iterations: no hang on any input).
pub fn condition_number(jacobian: &Matrix6<f64>) -> f64 {
    if !jacobian.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    // nalgebra's own tolerance for `singular_values`, with an iteration limit.
    match nalgebra::SVD::try_new(*jacobian, false, false, 5.0 * f64::EPSILON, 1000) {
        Some(svd) => svd.singular_values.max() / svd.singular_values.min(),
        None => f64::INFINITY,
    }
}

/// Influence coefficients of a point fixed to the platform at `r` = R·(body vector) from O0:
/// `v = [I  −[r]×·E]·q̇`.
pub fn point_influence(euler_rates: &Matrix3<f64>, r: &Vector3<f64>) -> Matrix3x6<f64> {
    let mut g = Matrix3x6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-r.cross_matrix() * euler_rates));
    g
}

/// E, ω and ω̇ (base axes) of a motion.
pub fn angular_motion(motion: &Motion) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
    let e = euler_rate_matrix(motion.q[4], motion.q[5]);
    let angle_rates = motion.qd.fixed_rows::<3>(3).into_owned();
    let omega = e * angle_rates;
    // ω̇ = E·θ̈ + Ė·θ̇, Ė from the rotating axes of the Euler factors.
    let (sg, cg) = motion.q[5].sin_cos();
    let yaw_axis = Vector3::z();
    let pitch_axis = Vector3::new(-sg, cg, 0.0);
    let roll_axis = e.column(0).into_owned();
    let e_dot_theta = angle_rates[1] * (angle_rates[2] * yaw_axis).cross(&pitch_axis)
        + angle_rates[0] * (angle_rates[2] * yaw_axis + angle_rates[1] * pitch_axis).cross(&roll_axis);
    let alpha = e * motion.qdd.fixed_rows::<3>(3) + e_dot_theta;
    (e, omega, alpha)
}

fn check_finite(motion: &Motion) -> Result<(), KinematicsError> {
    let groups = [(&motion.q, Key::Pose), (&motion.qd, Key::PoseRate), (&motion.qdd, Key::PoseAcceleration)];
    for (values, key) in groups {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            let variable = rigid::TABLE.names(key).swap_remove(i);
            return Err(KinematicsError::NonFinite { variable });
        }
    }
    Ok(())
}

impl Rig {
    /// O0 and R at pose q.
    pub fn placement(&self, q: &Vector6<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        (self.home + q.fixed_rows::<3>(0), rotation(q[3], q[4], q[5]))
    }

    /// Slider positions s (m) at pose q.
    pub fn slider_positions(&self, q: &Vector6<f64>) -> Result<Vector6<f64>, KinematicsError> {
        Ok(self.kinematics(&Motion::at_rest(*q))?.slider_positions())
    }

    /// The 6×6 Jacobian J at pose q, `ṡ = J·q̇`.
    pub fn jacobian(&self, q: &Vector6<f64>) -> Result<Matrix6<f64>, KinematicsError> {
        Ok(self.kinematics(&Motion::at_rest(*q))?.jacobian)
    }

    /// Positions, velocities and accelerations of every body, by first-order influence
    /// coefficients; accelerations by differentiating the strut-length constraint twice.
    pub fn kinematics(&self, motion: &Motion) -> Result<RigKinematics, KinematicsError> {
        check_finite(motion)?;
        let (o0, rot) = self.placement(&motion.q);
        let (e, omega, alpha) = angular_motion(motion);
        let linear_vel = motion.qd.fixed_rows::<3>(0).into_owned();
        let linear_acc = motion.qdd.fixed_rows::<3>(0).into_owned();

        let l = self.strut.length;
        let f = self.strut.com_fraction;
        let mut chains = Vec::with_capacity(6);
        let mut jacobian = Matrix6::zeros();
        for (i, chain) in self.chains.iter().enumerate() {
            let number = i + 1;
            let (s, b, u, strut_rail_angle) = match chain_position(chain, l, &o0, &rot) {
                ChainPosition::Unreachable { short_by } => {
                    return Err(KinematicsError::Unreachable { chain: number, short_by })
                }
                ChainPosition::Reached { s, b, u, strut_rail_angle } => (s, b, u, strut_rail_angle),
            };
            if strut_rail_angle < SINGULAR_ANGLE {
                return Err(KinematicsError::Singular { chain: number });
            }
            let d = chain.rail_direction;
            let n = u - b;
            let r = rot * chain.joint;
            let n_dot_d = n.dot(&d);
            let g_u = point_influence(&e, &r);
            // |U − B|² = l² differentiated: n·(U̇ − ṡ d) = 0.
            let jacobian_row = (n.transpose() * g_u) / n_dot_d;
            let u_vel = linear_vel + omega.cross(&r);
            let u_acc = linear_acc + alpha.cross(&r) + omega.cross(&omega.cross(&r));
            let s_dot = (jacobian_row * motion.qd)[0];
            let n_dot = u_vel - s_dot * d;
            // Differentiated again: n·(Ü − s̈ d) + |ṅ|² = 0.
            let s_ddot = (n.dot(&u_acc) + n_dot.norm_squared()) / n_dot_d;
            let n_ddot = u_acc - s_ddot * d;
            let slider_influence = d * jacobian_row;
            let l2 = l * l;
            jacobian.set_row(i, &jacobian_row);
            chains.push(ChainKinematics {
                s,
                s_dot,
                s_ddot,
                b,
                u,
                strut: n,
                strut_rail_angle,
                jacobian_row,
                joint_influence: g_u,
                u_vel,
                u_acc,
                strut_com_influence: slider_influence * (1.0 - f) + g_u * f,
                strut_omega_influence: n.cross_matrix() * (g_u - slider_influence) / l2,
                strut_com_vel: (1.0 - f) * s_dot * d + f * u_vel,
                strut_com_acc: (1.0 - f) * s_ddot * d + f * u_acc,
                strut_omega: n.cross(&n_dot) / l2,
                strut_alpha: n.cross(&n_ddot) / l2,
            });
        }
        Ok(RigKinematics {
            o0,
            o0_vel: linear_vel,
            o0_acc: linear_acc,
            rotation: rot,
            euler_rates: e,
            omega,
            alpha,
            chains: chains.try_into().expect("one entry per chain"),
            jacobian,
        })
    }
}
