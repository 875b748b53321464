//! Numeric inverse dynamics by Newton–Euler per body, combined by virtual work.
//!
//! Each body's inertia and gravity wrench is projected on the generalized velocities with its
//! first-order influence coefficients: `Jᵀ·F = Σ_bodies Gᵀ·(inertia wrench − gravity) − G_O0ᵀ·load`.
//! Independent of the Lagrange derivation in `psu6-codegen`, which is checked against it.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::geometry::{PlatformInertia, Rig};
use crate::kinematics::{KinematicsError, Motion, RigKinematics};

/// External wrench on the platform (the aerodynamic load): force and moment at O0, platform axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// (Fx, Fy, Fz, Mx, My, Mz): the order of the models' `Key::Load` signals.
    pub fn values(&self) -> [f64; 6] {
        let (f, m) = (&self.force, &self.moment);
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }

    pub fn from_values(values: &[f64; 6]) -> Wrench {
        let [fx, fy, fz, mx, my, mz] = *values;
        Wrench { force: Vector3::new(fx, fy, fz), moment: Vector3::new(mx, my, mz) }
    }
}

/// Kinetic and potential energy of the whole rig, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energies {
    pub kinetic: f64,
    pub potential: f64,
}

impl Energies {
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

impl Rig {
    /// Slider driving forces F (N, on slider i along +d_i) for a motion state.
    pub fn slider_forces(
        &self,
        platform: &PlatformInertia,
        motion: &Motion,
        load: &Wrench,
    ) -> Result<Vector6<f64>, KinematicsError> {
        self.inverse_dynamics(platform, &self.kinematics(motion)?, load)
    }

    /// Slider forces from already computed kinematics.
    pub fn inverse_dynamics(
        &self,
        platform: &PlatformInertia,
        kin: &RigKinematics,
        load: &Wrench,
    ) -> Result<Vector6<f64>, KinematicsError> {
        let g = self.gravity;
        let rot = kin.rotation;
        let omega_influence = kin.omega_influence();

        // Platform: Newton at the CoM, Euler about the CoM.
        let r_com = rot * platform.com;
        let com_acc = kin.o0_acc + kin.alpha.cross(&r_com) + kin.omega.cross(&kin.omega.cross(&r_com));
        let inertia_base = rot * platform.inertia * rot.transpose();
        let platform_force = platform.mass * (com_acc - g);
        let platform_moment = inertia_base * kin.alpha + kin.omega.cross(&(inertia_base * kin.omega));
        let mut q =
            kin.point_influence(&r_com).transpose() * platform_force + omega_influence.transpose() * platform_moment;

        // The load does work on the platform at O0.
        q -= kin.point_influence(&Vector3::zeros()).transpose() * (rot * load.force)
            + omega_influence.transpose() * (rot * load.moment);

        let strut = &self.strut;
        for (chain, ck) in self.chains.iter().zip(&kin.chains) {
            let d = chain.rail_direction;
            let slider_force = self.slider_mass * (ck.s_ddot - d.dot(&g));
            q += ck.jacobian_row.transpose() * slider_force;
            let strut_force = strut.mass * (ck.strut_com_acc - g);
            // Slender strut: angular momentum I_t·ω⊥, so the moment is I_t·ω̇⊥.
            let strut_moment = strut.transverse_inertia * ck.strut_alpha;
            q += ck.strut_com_influence.transpose() * strut_force + ck.strut_omega_influence.transpose() * strut_moment;
        }
        kin.jacobian.transpose().lu().solve(&q).ok_or(KinematicsError::SingularJacobian)
    }

    /// Kinetic and potential energy at a motion state (accelerations unused).
    pub fn energies(&self, platform: &PlatformInertia, motion: &Motion) -> Result<Energies, KinematicsError> {
        let kin = self.kinematics(motion)?;
        let g = self.gravity;
        let r_com = kin.rotation * platform.com;
        let inertia_base: Matrix3<f64> = kin.rotation * platform.inertia * kin.rotation.transpose();
        let com_vel = kin.o0_vel + kin.omega.cross(&r_com);
        let mut kinetic =
            0.5 * platform.mass * com_vel.norm_squared() + 0.5 * kin.omega.dot(&(inertia_base * kin.omega));
        let mut potential = -platform.mass * g.dot(&(kin.o0 + r_com));
        let strut = &self.strut;
        for ck in &kin.chains {
            kinetic += 0.5 * self.slider_mass * ck.s_dot * ck.s_dot
                + 0.5 * strut.mass * ck.strut_com_vel.norm_squared()
                + 0.5 * strut.transverse_inertia * ck.strut_omega.norm_squared();
            let strut_com = ck.b + strut.com_fraction * ck.strut;
            potential -= self.slider_mass * g.dot(&ck.b) + strut.mass * g.dot(&strut_com);
        }
        Ok(Energies { kinetic, potential })
    }

    /// Power the load delivers to the platform, W.
    pub fn load_power(&self, motion: &Motion, load: &Wrench) -> Result<f64, KinematicsError> {
        let kin = self.kinematics(motion)?;
        Ok((kin.rotation * load.force).dot(&kin.o0_vel) + (kin.rotation * load.moment).dot(&kin.omega))
    }
}
