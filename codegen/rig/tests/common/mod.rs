//! Shared by the tests that run generated rigs against psu6-model.

/// `$module::PlatformParams` of a `psu6_model::PlatformInertia` (inertia about the CoM).
macro_rules! platform_params {
    ($module:ident, $inertia:expr) => {{
        let p: &psu6_model::PlatformInertia = $inertia;
        let i = &p.inertia;
        $module::PlatformParams {
            mass: p.mass,
            com_x: p.com.x,
            com_y: p.com.y,
            com_z: p.com.z,
            ixx: i[(0, 0)],
            iyy: i[(1, 1)],
            izz: i[(2, 2)],
            ixy: i[(0, 1)],
            ixz: i[(0, 2)],
            iyz: i[(1, 2)],
        }
    }};
}
