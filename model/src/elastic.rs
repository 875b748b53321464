//! The elastic-strut model (the paper's "simplified flexible dynamics"), numerically.
//!
//! The sliders follow their commands exactly (rheonomic). Each strut is a rigid body on its
//! slider's spherical joint S, pointing along n = (U − S)/l to the platform's universal joint U,
//! with its mass at S + f·l0·n and transverse inertia I_t; between S and U acts an axial spring
//! and damper, tension N = k·(l − l0) + c·l̇. The platform is a free rigid body, its actual pose
//! q in the rigid model's convention.
//!
//! Newton–Euler per body and a numeric solve for q̈: independent of the Lagrange derivation in
//! psu6-codegen, which is checked against it.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3, Vector6};

use crate::dynamics::{Energies, Wrench};
use crate::geometry::{PlatformInertia, Rig};
use crate::kinematics::{angular_motion, point_influence, KinematicsError, Motion};

/// The struts' axial spring and damper, run-time parameters of the elastic model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// N/m
    pub stiffness: f64,
    /// N·s/m
    pub damping: f64,
}

impl Spring {
    /// The geometry file's strut elasticity, if it has one.
    pub fn of(rig: &Rig) -> Option<Spring> {
        let elasticity = rig.strut.elasticity?;
        Some(Spring { stiffness: rig.strut.stiffness()?, damping: elasticity.axial_damping })
    }
}

/// The sliders' prescribed positions, velocities and accelerations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SliderMotion {
    pub s: Vector6<f64>,
    pub s_dot: Vector6<f64>,
    pub s_ddot: Vector6<f64>,
}

/// The platform's actual pose and its rate: the elastic model's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    pub q: Vector6<f64>,
    pub q_dot: Vector6<f64>,
}

/// What the model gives at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Response {
    pub q_ddot: Vector6<f64>,
    /// Actuator force on slider i along +d_i, N.
    pub forces: Vector6<f64>,
    /// Strut tension k·(l − l0) + c·l̇, N (positive when stretched).
    pub tensions: Vector6<f64>,
}

/// Why the elastic model has no answer.
#[derive(Clone, Debug, PartialEq)]
pub enum ElasticError {
    Kinematics(KinematicsError),
    /// The mass matrix is singular (a degenerate strut, say).
    SingularMassMatrix,
    /// No quasi-static pose: the iteration did not converge.
    NoEquilibrium {
        residual: f64,
    },
}

impl std::fmt::Display for ElasticError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ElasticError::Kinematics(e) => e.fmt(f),
            ElasticError::SingularMassMatrix => write!(f, "the elastic model's mass matrix is singular"),
            ElasticError::NoEquilibrium { residual } => write!(
                f,
                "no elastic equilibrium supplies the commanded acceleration (the iteration stopped at a residual of {residual:.3e} N)"
            ),
        }
    }
}

impl std::error::Error for ElasticError {}

impl From<KinematicsError> for ElasticError {
    fn from(e: KinematicsError) -> Self {
        ElasticError::Kinematics(e)
    }
}

/// One chain's bodies at a state and trial q̈, base axes.
struct ChainDynamics {
    /// U − C: the joint's offset from the platform's CoM.
    offset: Vector3<f64>,
    /// Force the strut exerts on the platform at U.
    on_platform: Vector3<f64>,
}

/// The platform's Newton–Euler residual (force, moment about its CoM; base axes) and each
/// chain's forces, at a trial q̈.
struct Balance {
    residual: Vector6<f64>,
    forces: Vector6<f64>,
    tensions: Vector6<f64>,
}

impl Rig {
    /// The sliders' commands: the rigid inverse kinematics of the commanded motion.
    pub fn slider_command(&self, commanded: &Motion) -> Result<SliderMotion, KinematicsError> {
        let kin = self.kinematics(commanded)?;
        Ok(SliderMotion {
            s: kin.slider_positions(),
            s_dot: kin.slider_velocities(),
            s_ddot: kin.slider_accelerations(),
        })
    }

    fn balance(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        q_ddot: &Vector6<f64>,
        sliders: &SliderMotion,
        load: &Wrench,
    ) -> Balance {
        let motion = Motion { q: state.q, qd: state.q_dot, qdd: *q_ddot };
        let (o0, rot) = self.placement(&state.q);
        let (_, omega, alpha) = angular_motion(&motion);
        let (v0, a0) = (state.q_dot.fixed_rows::<3>(0).into_owned(), q_ddot.fixed_rows::<3>(0).into_owned());
        let carried =
            |r: &Vector3<f64>| (o0 + r, v0 + omega.cross(r), a0 + alpha.cross(r) + omega.cross(&omega.cross(r)));
        let g = self.gravity;
        let strut = &self.strut;
        let (l0, f, m_t, i_t) = (strut.length, strut.com_fraction, strut.mass, strut.transverse_inertia);

        let r_com = rot * platform.com;
        let (com, _, com_acc) = carried(&r_com);
        let mut forces = Vector6::zeros();
        let mut tensions = Vector6::zeros();
        let mut chains = Vec::with_capacity(6);
        for (i, chain) in self.chains.iter().enumerate() {
            let d = chain.rail_direction;
            let (u, u_vel, u_acc) = carried(&(rot * chain.joint));
            let slider = chain.rail_point + sliders.s[i] * d;
            let (w, w_dot, w_ddot) = (u - slider, u_vel - sliders.s_dot[i] * d, u_acc - sliders.s_ddot[i] * d);
            let l = w.norm();
            let n = w / l;
            let l_dot = n.dot(&w_dot);
            let n_dot = (w_dot - l_dot * n) / l;
            // w = l·n twice differentiated, projected across n; n·n̈ = −|ṅ|².
            let across = |v: Vector3<f64>| v - n * n.dot(&v);
            let n_ddot = (across(w_ddot) - 2.0 * l_dot * n_dot) / l - n_dot.norm_squared() * n;
            let com_strut_acc = sliders.s_ddot[i] * d + f * l0 * n_ddot;
            let tension = spring.stiffness * (l - l0) + spring.damping * l_dot;
            // The platform's pull on the strut's tip: the tension along n, and across n what
            // turns the strut about S (moments about S: l·n × F = I_t·n × n̈ + f·l0·n × m(a − g)).
            let at_tip = tension * n + across(i_t * n_ddot + f * l0 * m_t * (com_strut_acc - g)) / l;
            // The slider's pull on the strut at S.
            let at_slider = m_t * (com_strut_acc - g) - at_tip;
            forces[i] = self.slider_mass * (sliders.s_ddot[i] - g.dot(&d)) + at_slider.dot(&d);
            tensions[i] = tension;
            chains.push(ChainDynamics { offset: u - com, on_platform: -at_tip });
        }
        let inertia = rot * platform.inertia * rot.transpose();
        let load_force = rot * load.force;
        let mut force = platform.mass * (com_acc - g) - load_force;
        let mut moment =
            inertia * alpha + omega.cross(&(inertia * omega)) - rot * load.moment - (o0 - com).cross(&load_force);
        for c in &chains {
            force -= c.on_platform;
            moment -= c.offset.cross(&c.on_platform);
        }
        let mut residual = Vector6::zeros();
        residual.fixed_rows_mut::<3>(0).copy_from(&force);
        residual.fixed_rows_mut::<3>(3).copy_from(&moment);
        Balance { residual, forces, tensions }
    }

    /// The residual's affine map q̈ ↦ A·q̈ + r0, from seven evaluations (exact but for rounding).
    fn residual_map(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        sliders: &SliderMotion,
        load: &Wrench,
    ) -> (Matrix6<f64>, Vector6<f64>) {
        let r0 = self.balance(platform, spring, state, &Vector6::zeros(), sliders, load).residual;
        let mut a = Matrix6::zeros();
        for j in 0..6 {
            let unit = Vector6::from_fn(|k, _| if k == j { 1.0 } else { 0.0 });
            let rj = self.balance(platform, spring, state, &unit, sliders, load).residual;
            a.set_column(j, &(rj - r0));
        }
        (a, r0)
    }

    /// q̈, the slider forces and the strut tensions at a state.
    pub fn elastic_response(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        sliders: &SliderMotion,
        load: &Wrench,
    ) -> Result<Response, ElasticError> {
        let (a, r0) = self.residual_map(platform, spring, state, sliders, load);
        let q_ddot = a.lu().solve(&(-r0)).ok_or(ElasticError::SingularMassMatrix)?;
        let balance = self.balance(platform, spring, state, &q_ddot, sliders, load);
        Ok(Response { q_ddot, forces: balance.forces, tensions: balance.tensions })
    }

    /// T with (v_C, ω) = T·q̇: the platform's CoM velocity and angular velocity (base axes).
    fn com_twist_map(&self, platform: &PlatformInertia, q: &Vector6<f64>) -> Matrix6<f64> {
        let (_, rot) = self.placement(q);
        let e = crate::kinematics::euler_rate_matrix(q[4], q[5]);
        let mut t = Matrix6::zeros();
        t.fixed_view_mut::<3, 6>(0, 0).copy_from(&point_influence(&e, &(rot * platform.com)));
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
        t
    }

    /// The mass matrix in q, ∂²K/∂q̇² (from the Newton–Euler map: M = Tᵀ·A).
    pub fn elastic_mass_matrix(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        sliders: &SliderMotion,
    ) -> Matrix6<f64> {
        let (a, _) = self.residual_map(platform, spring, state, sliders, &Wrench::default());
        self.com_twist_map(platform, &state.q).transpose() * a
    }

    /// The struts' lengths l_i and their gradients ∇l_i in q (rows).
    pub fn strut_lengths(&self, q: &Vector6<f64>, s: &Vector6<f64>) -> (Vector6<f64>, Matrix6<f64>) {
        let (o0, rot) = self.placement(q);
        let e = crate::kinematics::euler_rate_matrix(q[4], q[5]);
        let mut lengths = Vector6::zeros();
        let mut gradients = Matrix6::zeros();
        for (i, chain) in self.chains.iter().enumerate() {
            let r = rot * chain.joint;
            let w = o0 + r - chain.rail_point - s[i] * chain.rail_direction;
            lengths[i] = w.norm();
            gradients.set_row(i, &((w / lengths[i]).transpose() * point_influence(&e, &r)));
        }
        (lengths, gradients)
    }

    /// Natural frequencies (Hz, ascending): √eig(M⁻¹·K_e)/2π with K_e = k·Σ∇l_i·∇l_iᵀ.
    pub fn natural_frequencies(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        sliders: &SliderMotion,
    ) -> Result<[f64; 6], ElasticError> {
        let mass = self.elastic_mass_matrix(platform, spring, state, sliders);
        let (_, gradients) = self.strut_lengths(&state.q, &sliders.s);
        let stiffness = spring.stiffness * gradients.transpose() * gradients;
        generalized_frequencies(&mass, &stiffness)
    }

    /// Kinetic and potential (gravity and spring) energy at a state.
    pub fn elastic_energies(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        state: &State,
        sliders: &SliderMotion,
    ) -> Energies {
        let motion = Motion { q: state.q, qd: state.q_dot, qdd: Vector6::zeros() };
        let (o0, rot) = self.placement(&state.q);
        let (_, omega, _) = angular_motion(&motion);
        let v0 = state.q_dot.fixed_rows::<3>(0).into_owned();
        let g = self.gravity;
        let strut = &self.strut;
        let (l0, f) = (strut.length, strut.com_fraction);
        let r_com = rot * platform.com;
        let inertia = rot * platform.inertia * rot.transpose();
        let com_vel = v0 + omega.cross(&r_com);
        let mut kinetic = 0.5 * platform.mass * com_vel.norm_squared() + 0.5 * omega.dot(&(inertia * omega));
        let mut potential = -platform.mass * g.dot(&(o0 + r_com));
        for (i, chain) in self.chains.iter().enumerate() {
            let d = chain.rail_direction;
            let r = rot * chain.joint;
            let slider = chain.rail_point + sliders.s[i] * d;
            let w = o0 + r - slider;
            let w_dot = v0 + omega.cross(&r) - sliders.s_dot[i] * d;
            let l = w.norm();
            let n = w / l;
            let n_dot = (w_dot - n.dot(&w_dot) * n) / l;
            let com_vel = sliders.s_dot[i] * d + f * l0 * n_dot;
            kinetic += 0.5 * self.slider_mass * sliders.s_dot[i].powi(2)
                + 0.5 * strut.mass * com_vel.norm_squared()
                + 0.5 * strut.transverse_inertia * n_dot.norm_squared();
            potential += -self.slider_mass * g.dot(&slider) - strut.mass * g.dot(&(slider + f * l0 * n))
                + 0.5 * spring.stiffness * (l - l0).powi(2);
        }
        Energies { kinetic, potential }
    }

    /// The pose at which the elastic model, moving at the commanded rate, has exactly the
    /// commanded acceleration: the quasi-static start. Newton's method from the commanded pose
    /// with a central-difference Jacobian.
    pub fn quasi_static_pose(
        &self,
        platform: &PlatformInertia,
        spring: &Spring,
        commanded: &Motion,
        load: &Wrench,
    ) -> Result<Vector6<f64>, ElasticError> {
        let sliders = self.slider_command(commanded)?;
        let residual = |q: &Vector6<f64>| {
            let state = State { q: *q, q_dot: commanded.qd };
            self.balance(platform, spring, &state, &commanded.qdd, &sliders, load).residual
        };
        let weight = self.weight(platform);
        let mut q = commanded.q;
        let mut r = residual(&q);
        for _ in 0..50 {
            if r.amax() <= 1e-11 * weight {
                return Ok(q);
            }
            let h = 1e-7;
            let mut jacobian = Matrix6::zeros();
            for j in 0..6 {
                let mut step = Vector6::zeros();
                step[j] = h;
                jacobian.set_column(j, &((residual(&(q + step)) - residual(&(q - step))) / (2.0 * h)));
            }
            let dq = jacobian.lu().solve(&(-r)).ok_or(ElasticError::NoEquilibrium { residual: r.amax() })?;
            q += dq;
            let next = residual(&q);
            let improved = next.amax() < r.amax();
            if !improved && dq.amax() < 1e-15 {
                break;
            }
            r = next;
        }
        if r.amax() <= 1e-9 * weight {
            Ok(q)
        } else {
            Err(ElasticError::NoEquilibrium { residual: r.amax() })
        }
    }

    /// The rig's weight (platform, sliders and struts), N.
    pub fn weight(&self, platform: &PlatformInertia) -> f64 {
        (platform.mass + 6.0 * (self.slider_mass + self.strut.mass)) * self.gravity.norm()
    }

    /// The load's power on the platform at a state, W.
    pub fn elastic_load_power(&self, state: &State, load: &Wrench) -> f64 {
        let motion = Motion { q: state.q, qd: state.q_dot, qdd: Vector6::zeros() };
        let (_, rot) = self.placement(&state.q);
        let (_, omega, _) = angular_motion(&motion);
        (rot * load.force).dot(&state.q_dot.fixed_rows::<3>(0)) + (rot * load.moment).dot(&omega)
    }
}

/// √λ/2π of the generalized symmetric eigenproblem K·v = λ·M·v, ascending.
pub fn generalized_frequencies(mass: &Matrix6<f64>, stiffness: &Matrix6<f64>) -> Result<[f64; 6], ElasticError> {
    let symmetric = 0.5 * (mass + mass.transpose());
    let cholesky = symmetric.cholesky().ok_or(ElasticError::SingularMassMatrix)?;
    let l_inv = cholesky.l().try_inverse().ok_or(ElasticError::SingularMassMatrix)?;
    let reduced = l_inv * stiffness * l_inv.transpose();
    let eigen = SymmetricEigen::new(0.5 * (reduced + reduced.transpose()));
    let mut values: [f64; 6] = eigen.eigenvalues.into();
    values.sort_by(f64::total_cmp);
    Ok(values.map(|lambda| lambda.max(0.0).sqrt() / (2.0 * PI)))
}

/// A sample of an elastic run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub state: State,
    pub commanded: Motion,
    pub response: Response,
}

/// A reference integration: classic Runge–Kutta with the fixed step `dt`, from the quasi-static
/// start, sampled every `every` steps. `commanded(step_start, t)` and `load(t)` drive it; the
/// step's start lets a command defined piecewise (per co-simulation step, say) keep one piece
/// over each step.
pub fn integrate(
    rig: &Rig,
    platform: &PlatformInertia,
    spring: &Spring,
    commanded: impl Fn(f64, f64) -> Motion,
    load: impl Fn(f64) -> Wrench,
    (t_end, dt, every): (f64, f64, usize),
) -> Result<Vec<Sample>, ElasticError> {
    let derivative = |start: f64, t: f64, state: &State| -> Result<(State, Response, Motion), ElasticError> {
        let motion = commanded(start, t);
        let sliders = rig.slider_command(&motion)?;
        let response = rig.elastic_response(platform, spring, state, &sliders, &load(t))?;
        Ok((State { q: state.q_dot, q_dot: response.q_ddot }, response, motion))
    };
    let axpy = |s: &State, h: f64, k: &State| State { q: s.q + h * k.q, q_dot: s.q_dot + h * k.q_dot };
    let start = commanded(0.0, 0.0);
    let mut state = State { q: rig.quasi_static_pose(platform, spring, &start, &load(0.0))?, q_dot: start.qd };
    let steps = (t_end / dt).round() as usize;
    let mut samples = Vec::with_capacity(steps / every + 1);
    for step in 0..=steps {
        let t = step as f64 * dt;
        let (k1, response, motion) = derivative(t, t, &state)?;
        if step % every == 0 {
            samples.push(Sample { t, state, commanded: motion, response });
        }
        if step == steps {
            break;
        }
        let (k2, ..) = derivative(t, t + 0.5 * dt, &axpy(&state, 0.5 * dt, &k1))?;
        let (k3, ..) = derivative(t, t + 0.5 * dt, &axpy(&state, 0.5 * dt, &k2))?;
        let (k4, ..) = derivative(t, t + dt, &axpy(&state, dt, &k3))?;
        let sum = State {
            q: k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q,
            q_dot: k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot,
        };
        state = axpy(&state, dt / 6.0, &sum);
    }
    Ok(samples)
}

/// The inertia of a strut's swing about S seen at U: the 3×3 matrix m_U with K_strut =
/// ½·U̇ᵀ·m_U·U̇ for a fixed slider (hand-derived, for checks).
pub fn strut_mass_at_joint(rig: &Rig, n: &Vector3<f64>, l: f64) -> Matrix3<f64> {
    let strut = &rig.strut;
    let reach = strut.mass * (strut.com_fraction * strut.length).powi(2) + strut.transverse_inertia;
    (Matrix3::identity() - n * n.transpose()) * (reach / (l * l))
}
