//! The rig's closed-form Lagrange equations, built symbolically.
//!
//! `L = K − P` is a sum of parts that each depend on the platform in one of two ways:
//!
//! - through a point the platform carries: the platform's CoM `C(q)` (its translational energy
//!   ½m|Ċ|² and its weight), and each chain's universal joint `U_i(q)` (the slider and the strut
//!   are placed by `U_i` alone). The Euler–Lagrange operator commutes with such a point
//!   transformation, so each part's equations are derived once in the three coordinates of its
//!   point and pulled back exactly with `∂p/∂q = [1, e_k × r]` (r the point's offset from O0);
//! - through the orientation alone: the platform's rotational energy ½ω_bᵀ·I·ω_b about its CoM,
//!   derived in the Euler angles directly.
//!
//! `d/dt ∂L/∂q̇ − ∂L/∂q = E_q[L_rotation] + Σ_points (∂p/∂q)ᵀ·E_p[L_p] = Q_load + Jᵀ·F`.
//!
//! Within a chain, L depends on U also through the slider position s(U), the same kind of
//! transformation again: `E_U[L_i] = E_U[L̃_i] + E_s[L̃_i]·∂s/∂U` with s and ṡ as symbols of L̃_i.
//! Both gradients of each Lagrangian come from one reverse sweep, d/dt from one forward pass.
//!
//! The rig's numbers are folded in as constants; the platform's inertial values stay symbols.

use psu6_model::signals::{rigid::TABLE, Key};
use psu6_model::Rig;

use crate::calculus::{self, Derivative, Substitution};
use crate::expr::{Expr, Graph};
use crate::vector::{self, Mat3, Vec3};

/// The symbols the generated code reads: the rigid model's input and parameter groups.
pub struct Inputs {
    pub q: [Expr; 6],
    pub q_dot: [Expr; 6],
    pub q_ddot: [Expr; 6],
    pub load: [Expr; 6],
    /// In `PlatformInertia::values` order.
    pub platform: [Expr; 10],
}

impl Inputs {
    /// One symbol per signal, named as the signal.
    fn new(g: &mut Graph) -> Inputs {
        let mut group = |key| -> Vec<Expr> { TABLE.names(key).iter().map(|name| g.symbol(name)).collect() };
        let six = |v: Vec<Expr>| -> [Expr; 6] { v.try_into().expect("six members") };
        Inputs {
            q: six(group(Key::Pose)),
            q_dot: six(group(Key::PoseRate)),
            q_ddot: six(group(Key::PoseAcceleration)),
            load: six(group(Key::Load)),
            platform: group(Key::Platform).try_into().expect("ten platform values"),
        }
    }

    /// Each group's key and symbols, in member order.
    pub fn groups(&self) -> [(Key, &[Expr]); 5] {
        [
            (Key::Pose, &self.q),
            (Key::PoseRate, &self.q_dot),
            (Key::PoseAcceleration, &self.q_ddot),
            (Key::Load, &self.load),
            (Key::Platform, &self.platform),
        ]
    }
}

/// One chain's closed-form results, in terms of the inputs.
pub struct ChainEquations {
    /// `(d·w)² − |w|² + l²`: negative means unreachable.
    pub discriminant: Expr,
    /// `√discriminant = |n·d|`: zero means the strut is perpendicular to its rail.
    pub root: Expr,
    pub s: Expr,
    pub s_dot: Expr,
    pub s_ddot: Expr,
    pub jacobian_row: [Expr; 6],
    /// The force the chain needs at its joint, and its moment about O0 (base axes).
    pub joint_force: Vec3,
    pub joint_moment: Vec3,
}

/// Everything the emitter needs.
pub struct Equations {
    pub graph: Graph,
    pub inputs: Inputs,
    pub chains: Vec<ChainEquations>,
    /// `Q = E_q[L] − Q_load`, so that `Jᵀ·F = Q`.
    pub generalized_force: [Expr; 6],
    /// The chains' joint forces and moments summed over each lane of the matching `derive_*`
    /// was given (see [`chain_sums`]), lane 0's sum and lane 1's: for two lanes to add them.
    pub lane_sums: Vec<(Expr, Expr)>,
}

impl Equations {
    /// Everything `evaluate` returns but the forces, and the generalized forces they solve from.
    pub fn results(&self) -> Vec<Expr> {
        let mut roots: Vec<Expr> = self.chains.iter().flat_map(|c| [c.s, c.s_dot, c.s_ddot]).collect();
        roots.extend(self.chains.iter().flat_map(|c| c.jacobian_row));
        roots.extend(self.generalized_force);
        roots
    }
}

pub(crate) fn symbols<const N: usize>(g: &mut Graph, names: [&str; N], suffix: &str) -> [Expr; N] {
    names.map(|name| g.symbol(&format!("{name}{suffix}")))
}

/// The Euler–Lagrange expressions `d/dt ∂L/∂ṗ − ∂L/∂p` for coordinates `p` with rates `ṗ`;
/// `d_dt` is the total time derivative. Both gradients come from one reverse sweep.
pub(crate) fn euler_lagrange<const N: usize>(
    g: &mut Graph,
    lagrangian: Expr,
    p: &[Expr; N],
    p_dot: &[Expr; N],
    d_dt: &mut Derivative,
) -> [Expr; N] {
    let wrt: Vec<Expr> = p.iter().chain(p_dot).copied().collect();
    let gradient = calculus::gradient(g, lagrangian, &wrt);
    std::array::from_fn(|k| {
        let momentum_rate = d_dt.apply(g, gradient[N + k]);
        g.sub(momentum_rate, gradient[k])
    })
}

/// Builds the equations of `rig`, every number folded in.
pub fn derive(rig: &Rig) -> Equations {
    derive_with(rig, &[], false)
}

/// [`derive`] with the chains' forces and moments summed lane by lane of `matching` (0-based
/// pairs of chains), as [`chain_sums`] says.
pub fn derive_summed_for(rig: &Rig, matching: &[(usize, usize)]) -> Equations {
    derive_with(rig, matching, false)
}

/// Builds the equations of `rig` so that the chains of each pair in `matching` (0-based) have
/// the same shape: a number that differs between the two stays a [`Graph::lane_constant`]
/// instead of being folded in. Numbers equal in both, zeros and ones among them, still fold.
/// The sums over the chains as [`derive_summed_for`].
pub fn derive_for_lanes(rig: &Rig, matching: &[(usize, usize)]) -> Equations {
    derive_with(rig, matching, true)
}

fn derive_with(rig: &Rig, matching: &[(usize, usize)], lane_constants: bool) -> Equations {
    let mut g = Graph::new();
    let inputs = Inputs::new(&mut g);
    let q = inputs.q;
    let mut d_dt_q =
        Derivative::with_seeds(&g, q.into_iter().zip(inputs.q_dot).chain(inputs.q_dot.into_iter().zip(inputs.q_ddot)));

    let Placement { o0, axes, euler_axes, motion, .. } =
        Placement::new(&mut g, rig, (&inputs.q, &inputs.q_dot, &inputs.q_ddot), &mut d_dt_q);
    let gravity = vector::constant(&mut g, &rig.gravity);
    let mut generalized_force =
        rotation_equations(&mut g, (&inputs.q, &inputs.q_dot, &inputs.platform), &axes, &mut d_dt_q);
    // Forces the carried points need, and their moments about O0, summed and projected once.
    let pull_back = |g: &mut Graph, point: &CarriedPoint, force: &Vec3| vector::cross(g, &point.offset, force);
    let point_space = PointSpace::new(&mut g);

    // The platform's CoM: L_C = ½m|Ċ|² + m·g·C.
    let [mass, cx, cy, cz, ..] = inputs.platform;
    let com = motion.carry(&mut g, &o0, &[cx, cy, cz]);
    let com_force = point_space.com_force(&mut g, mass, &gravity);
    let mut at_com = point_space.at(&g, &com);
    let com_force = com_force.map(|e| at_com.apply(&mut g, e));
    let com_moment = pull_back(&mut g, &com, &com_force);

    let mut chains = Vec::with_capacity(6);
    for k in 0..rig.chains.len() {
        let partner = matching.iter().filter(|_| lane_constants).find_map(|&(a, b)| {
            if a == k {
                Some(b)
            } else if b == k {
                Some(a)
            } else {
                None
            }
        });
        let numbers = ChainNumbers::new(&mut g, rig, k, partner);
        let point = motion.carry(&mut g, &o0, &numbers.joint);
        let local = point_space.chain(&mut g, rig, &numbers);
        let mut at_joint = point_space.at(&g, &point);
        let mut bind = |e: Expr| at_joint.apply(&mut g, e);
        let (discriminant, root, s, s_dot, s_ddot) =
            (bind(local.discriminant), bind(local.root), bind(local.s), bind(local.s_dot), bind(local.s_ddot));
        let gradient = local.s_gradient.map(&mut bind);
        let joint_force = local.joint_force.map(&mut bind);
        // J_i = ∂s/∂U·∂U/∂q with ∂U/∂x = 1 and ∂U/∂θ_k = e_k × r: (e_k × r)·∇s = e_k·(r × ∇s).
        let lever = vector::cross(&mut g, &point.offset, &gradient);
        let jacobian_row =
            std::array::from_fn(|j| if j < 3 { gradient[j] } else { vector::dot(&mut g, &euler_axes[j - 3], &lever) });
        let joint_moment = pull_back(&mut g, &point, &joint_force);
        chains.push(ChainEquations { discriminant, root, s, s_dot, s_ddot, jacobian_row, joint_force, joint_moment });
    }
    let (forces, moments): (Vec<Vec3>, Vec<Vec3>) = chains.iter().map(|c| (c.joint_force, c.joint_moment)).unzip();
    let (chain_forces, mut lane_sums) = chain_sums(&mut g, &forces, matching);
    let (chain_moments, moment_lanes) = chain_sums(&mut g, &moments, matching);
    lane_sums.extend(moment_lanes);
    let point_forces = vector::add(&mut g, &com_force, &chain_forces);
    let point_moments = vector::add(&mut g, &com_moment, &chain_moments);
    // (∂p/∂q)ᵀ·F: ∂p/∂x = 1 and ∂p/∂θ_k = e_k × r, so (e_k × r)·F = e_k·(r × F).
    for k in 0..3 {
        generalized_force[k] = g.add(generalized_force[k], point_forces[k]);
        let projected = vector::dot(&mut g, &euler_axes[k], &point_moments);
        generalized_force[3 + k] = g.add(generalized_force[3 + k], projected);
    }
    let generalized_load = generalized_load(&mut g, (&inputs.q_dot, &inputs.load), &motion, &axes);
    let generalized_force = std::array::from_fn(|k| g.sub(generalized_force[k], generalized_load[k]));
    Equations { graph: g, inputs, chains, generalized_force, lane_sums }
}

/// Σ of the chains' `values`: with a `matching` of every chain, each lane's chains summed in
/// the matching's order, then the two lanes (`(a₀ + a₁) + a₂` and `(b₀ + b₁) + b₂`, then their
/// sum), so that two lanes add the pairs the chains computed and only the last addition reads
/// lane 1 out; without one, in chain order. With the lanes' sums, per component.
fn chain_sums(g: &mut Graph, values: &[Vec3], matching: &[(usize, usize)]) -> (Vec3, Vec<(Expr, Expr)>) {
    let zero = g.zero();
    if matching.len() * 2 != values.len() {
        let sum = values.iter().fold([zero; 3], |sum, v| vector::add(g, &sum, v));
        return (sum, Vec::new());
    }
    let lane = |g: &mut Graph, side: fn(&(usize, usize)) -> usize| {
        let first = values[side(&matching[0])];
        matching[1..].iter().fold(first, |sum, pair| vector::add(g, &sum, &values[side(pair)]))
    };
    let (low, high) = (lane(g, |p| p.0), lane(g, |p| p.1));
    (vector::add(g, &low, &high), (0..3).map(|k| (low[k], high[k])).collect())
}

/// The platform's placement and motion in terms of q, q̇ and q̈.
pub(crate) struct Placement {
    /// O0 = home + (x, y, z).
    pub(crate) o0: Vec3,
    /// Rx(α), Ry(β), Rz(γ); R = Rz·Ry·Rx.
    pub(crate) axes: Vec<Mat3>,
    /// The columns of E in ω = E·θ̇.
    pub(crate) euler_axes: [Vec3; 3],
    pub(crate) motion: PlatformMotion,
}

impl Placement {
    pub(crate) fn new(
        g: &mut Graph,
        rig: &Rig,
        (q, q_dot, q_ddot): (&[Expr; 6], &[Expr; 6], &[Expr; 6]),
        d_dt: &mut Derivative,
    ) -> Placement {
        let home = vector::constant(g, &rig.home);
        let o0 = vector::add(g, &home, &[q[0], q[1], q[2]]);
        let axes: Vec<Mat3> = (0..3)
            .map(|k| {
                let (sin, cos) = (g.sin(q[3 + k]), g.cos(q[3 + k]));
                vector::axis_rotation(g, k, sin, cos)
            })
            .collect();
        let rz_ry = vector::mat_mul(g, &axes[2], &axes[1]);
        let rotation = vector::mat_mul(g, &rz_ry, &axes[0]);
        let euler_axes = base_euler_axes(g, &axes);
        // ω = E·θ̇ in base axes, and ω̇ by the time derivative.
        let omega: Vec3 = std::array::from_fn(|i| {
            let parts: Vec<Expr> = (0..3).map(|k| g.mul(euler_axes[k][i], q_dot[3 + k])).collect();
            g.sum(parts)
        });
        let omega_dot = omega.map(|c| d_dt.apply(g, c));
        let motion = PlatformMotion::new(g, rotation, q_dot, q_ddot, omega, omega_dot);
        Placement { o0, axes, euler_axes, motion }
    }
}

/// The platform's rotation and rates (base axes).
pub(crate) struct PlatformMotion {
    rotation: Mat3,
    linear_velocity: Vec3,
    linear_acceleration: Vec3,
    omega: Vec3,
    /// [ω̇]× + [ω]×[ω]× = [ω̇]× + ω·ωᵀ − |ω|²·1: a carried point's acceleration relative to O0 is
    /// this matrix times its offset, one product per point instead of two cross products.
    relative_acceleration: Mat3,
}

impl PlatformMotion {
    pub(crate) fn new(
        g: &mut Graph,
        rotation: Mat3,
        q_dot: &[Expr; 6],
        q_ddot: &[Expr; 6],
        omega: Vec3,
        omega_dot: Vec3,
    ) -> Self {
        let squares = omega.map(|w| g.powi(w, 2));
        let speed2 = g.sum(squares);
        let relative_acceleration = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if i == j {
                    return g.sub(squares[i], speed2);
                }
                let product = g.mul(omega[i], omega[j]);
                // [ω̇]× has −ω̇_k at (i, i+1) and +ω̇_k at (i+1, i), k the third index.
                let k = 3 - i - j;
                if j == (i + 1) % 3 {
                    g.sub(product, omega_dot[k])
                } else {
                    g.add(product, omega_dot[k])
                }
            })
        });
        PlatformMotion {
            rotation,
            linear_velocity: [q_dot[0], q_dot[1], q_dot[2]],
            linear_acceleration: [q_ddot[0], q_ddot[1], q_ddot[2]],
            omega,
            relative_acceleration,
        }
    }

    /// The point at `p` (platform axes): ṗ = ẋ + ω×r, p̈ = ẍ + ω̇×r + ω×(ω×r).
    pub(crate) fn carry(&self, g: &mut Graph, o0: &Vec3, p: &Vec3) -> CarriedPoint {
        let offset = vector::mat_vec(g, &self.rotation, p);
        let position = vector::add(g, o0, &offset);
        let swirl = vector::cross(g, &self.omega, &offset);
        let velocity = vector::add(g, &self.linear_velocity, &swirl);
        let relative = vector::mat_vec(g, &self.relative_acceleration, &offset);
        let acceleration = vector::add(g, &self.linear_acceleration, &relative);
        CarriedPoint { offset, position, velocity, acceleration }
    }
}

/// A point the platform carries: its offset r = R·p from O0 (base axes), position, velocity and
/// acceleration.
pub(crate) struct CarriedPoint {
    pub(crate) offset: Vec3,
    pub(crate) position: Vec3,
    pub(crate) velocity: Vec3,
    pub(crate) acceleration: Vec3,
}

/// The base-axis directions of the three Euler rotations, the columns of E in ω = E·θ̇:
/// Rz·Ry·x for roll, Rz·y for pitch, z for yaw.
pub(crate) fn base_euler_axes(g: &mut Graph, axes: &[Mat3]) -> [Vec3; 3] {
    let (zero, one) = (g.zero(), g.one());
    let rz_ry = vector::mat_mul(g, &axes[2], &axes[1]);
    [[rz_ry[0][0], rz_ry[1][0], rz_ry[2][0]], [axes[2][0][1], axes[2][1][1], zero], [zero, zero, one]]
}

/// ω_b = E_b·θ̇ (body axes), E_b's columns x, Rxᵀ·y, Rxᵀ·Ryᵀ·z; R·E_b = E.
fn body_omega(g: &mut Graph, axes: &[Mat3], angle_rates: [Expr; 3]) -> Vec3 {
    let (zero, one) = (g.zero(), g.one());
    let roll_t = vector::transpose(&axes[0]);
    let pitch_axis_body = vector::mat_vec(g, &roll_t, &[zero, one, zero]);
    let yaw_in_roll = vector::mat_vec(g, &vector::transpose(&axes[1]), &[zero, zero, one]);
    let yaw_axis_body = vector::mat_vec(g, &roll_t, &yaw_in_roll);
    let body_axes = [[one, zero, zero], pitch_axis_body, yaw_axis_body];
    std::array::from_fn(|i| {
        let parts: Vec<Expr> = (0..3).map(|k| g.mul(body_axes[k][i], angle_rates[k])).collect();
        g.sum(parts)
    })
}

/// `E_q` of the platform's rotational energy about its CoM, ½ω_bᵀ·I·ω_b (I in platform axes).
pub(crate) fn rotation_equations(
    g: &mut Graph,
    (q, qd, platform): (&[Expr; 6], &[Expr; 6], &[Expr; 10]),
    axes: &[Mat3],
    d_dt: &mut Derivative,
) -> [Expr; 6] {
    let kinetic = rotational_kinetic(g, qd, platform, axes);
    euler_lagrange(g, kinetic, q, qd, d_dt)
}

/// The platform's rotational energy about its CoM, ½ω_bᵀ·I·ω_b (I in platform axes).
pub(crate) fn rotational_kinetic(g: &mut Graph, qd: &[Expr; 6], platform: &[Expr; 10], axes: &[Mat3]) -> Expr {
    let [_, _, _, _, ixx, iyy, izz, ixy, ixz, iyz] = *platform;
    let inertia = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
    let omega_body = body_omega(g, axes, [qd[3], qd[4], qd[5]]);
    // Term by term: each product of two rates once.
    let half = g.constant(0.5);
    let mut terms = Vec::new();
    for i in 0..3 {
        for j in i..3 {
            let rates = g.mul(omega_body[i], omega_body[j]);
            let weight = if i == j { g.mul(half, inertia[i][i]) } else { inertia[i][j] };
            terms.push(g.mul(weight, rates));
        }
    }
    g.sum(terms)
}

/// The generalized load: the q̇-gradient of the load's power (R·f)·ẋ + m·ω_b.
pub(crate) fn generalized_load(
    g: &mut Graph,
    (qd, load): (&[Expr; 6], &[Expr; 6]),
    motion: &PlatformMotion,
    axes: &[Mat3],
) -> [Expr; 6] {
    let qd = *qd;
    let force = [load[0], load[1], load[2]];
    let moment = [load[3], load[4], load[5]];
    let force_base = vector::mat_vec(g, &motion.rotation, &force);
    let force_power = vector::dot(g, &force_base, &motion.linear_velocity);
    let omega_body = body_omega(g, axes, [qd[3], qd[4], qd[5]]);
    let moment_power = vector::dot(g, &moment, &omega_body);
    let power = g.add(force_power, moment_power);
    std::array::from_fn(|j| Derivative::partial(g, qd[j]).apply(g, power))
}

/// A chain's numbers as its equations see them.
#[derive(Clone, Copy)]
struct ChainNumbers {
    rail_point: Vec3,
    direction: Vec3,
    /// U in platform axes.
    joint: Vec3,
    branch: Expr,
    minus_branch: Expr,
    /// −(m_slider + (1−f)·m_strut)·(g·d): the slider's and strut's weight along the rail.
    rail_weight: Expr,
}

impl ChainNumbers {
    /// Chain `k`'s numbers; where `partner`'s differ, lane constants named after chain and key.
    fn new(g: &mut Graph, rig: &Rig, k: usize, partner: Option<usize>) -> ChainNumbers {
        let values = |c: usize| {
            let chain = &rig.chains[c];
            let (m_slider, m_strut, f) = (rig.slider_mass, rig.strut.mass, rig.strut.com_fraction);
            let rail_weight = -(m_slider + (1.0 - f) * m_strut) * rig.gravity.dot(&chain.rail_direction);
            let (p, d, j) = (&chain.rail_point, &chain.rail_direction, &chain.joint);
            [p.x, p.y, p.z, d.x, d.y, d.z, j.x, j.y, j.z, chain.branch, -chain.branch, rail_weight]
        };
        const NAMES: [&str; 12] = [
            "rail_point_x",
            "rail_point_y",
            "rail_point_z",
            "rail_direction_x",
            "rail_direction_y",
            "rail_direction_z",
            "joint_x",
            "joint_y",
            "joint_z",
            "branch",
            "minus_branch",
            "rail_weight",
        ];
        let own = values(k);
        let other = partner.map(values).unwrap_or(own);
        let n: [Expr; 12] = std::array::from_fn(|i| {
            if own[i] == other[i] {
                g.constant(own[i])
            } else {
                g.lane_constant(&format!("chain_{}_{}", k + 1, NAMES[i]), own[i])
            }
        });
        ChainNumbers {
            rail_point: [n[0], n[1], n[2]],
            direction: [n[3], n[4], n[5]],
            joint: [n[6], n[7], n[8]],
            branch: n[9],
            minus_branch: n[10],
            rail_weight: n[11],
        }
    }
}

/// Symbols of a point's own coordinates: p, its rate and acceleration.
pub(crate) struct PointSpace {
    pub(crate) p: Vec3,
    pub(crate) p_dot: Vec3,
    pub(crate) p_ddot: Vec3,
}

/// One chain's results in `U` coordinates.
struct ChainLocal {
    discriminant: Expr,
    root: Expr,
    s: Expr,
    s_dot: Expr,
    s_ddot: Expr,
    /// ∂s/∂U.
    s_gradient: Vec3,
    /// `E_U[L_i]`: the force the chain needs at U.
    joint_force: Vec3,
}

impl PointSpace {
    pub(crate) fn new(g: &mut Graph) -> PointSpace {
        PointSpace {
            p: symbols(g, ["point_x", "point_y", "point_z"], ""),
            p_dot: symbols(g, ["point_x", "point_y", "point_z"], "_dot"),
            p_ddot: symbols(g, ["point_x", "point_y", "point_z"], "_ddot"),
        }
    }

    /// d/dt in point coordinates, with `extra` seeds.
    pub(crate) fn d_dt(&self, g: &Graph, extra: impl IntoIterator<Item = (Expr, Expr)>) -> Derivative {
        let seeds = self.p.into_iter().zip(self.p_dot).chain(self.p_dot.into_iter().zip(self.p_ddot));
        Derivative::with_seeds(g, seeds.chain(extra))
    }

    /// The substitution of the carried point `point` for the point symbols.
    pub(crate) fn at(&self, g: &Graph, point: &CarriedPoint) -> Substitution {
        Substitution::new(g, self.pairs(point))
    }

    /// The point symbols and what `point` puts in their place.
    pub(crate) fn pairs(&self, point: &CarriedPoint) -> impl Iterator<Item = (Expr, Expr)> {
        let pairs = self.p.into_iter().zip(point.position);
        let pairs = pairs.chain(self.p_dot.into_iter().zip(point.velocity));
        pairs.chain(self.p_ddot.into_iter().zip(point.acceleration))
    }

    /// `E_C` of the CoM's Lagrangian ½m|Ċ|² + m·g·C: the force the platform's mass needs at C.
    pub(crate) fn com_force(&self, g: &mut Graph, mass: Expr, gravity: &Vec3) -> Vec3 {
        let speed2 = vector::dot(g, &self.p_dot, &self.p_dot);
        let half_mass = g.constant(0.5);
        let half_mass = g.mul(half_mass, mass);
        let kinetic = g.mul(half_mass, speed2);
        let height = vector::dot(g, gravity, &self.p);
        let potential = g.mul(mass, height);
        let potential = g.neg(potential);
        let lagrangian = g.sub(kinetic, potential);
        let mut d_dt = self.d_dt(g, []);
        euler_lagrange(g, lagrangian, &self.p, &self.p_dot, &mut d_dt)
    }

    /// One chain's equations in the coordinates of its universal joint U.
    fn chain(&self, g: &mut Graph, rig: &Rig, numbers: &ChainNumbers) -> ChainLocal {
        let strut = &rig.strut;
        let ChainNumbers { rail_point, direction, branch, minus_branch, rail_weight, .. } = *numbers;

        // Inverse position: w = U − P, s = d·w + branch·√((d·w)² − |w|² + l²).
        let w = vector::sub(g, &self.p, &rail_point);
        let along = vector::dot(g, &direction, &w);
        // (d·w)² − |w|² = −|d × w|² for unit d: fewer operations, no cancellation.
        let across = vector::cross(g, &direction, &w);
        let distance2 = vector::dot(g, &across, &across);
        let length2 = g.constant(strut.length * strut.length);
        let discriminant = g.sub(length2, distance2);
        let root = g.sqrt(discriminant);
        let signed_root = g.mul(branch, root);
        let s = g.add(along, signed_root);
        let s_gradient: Vec3 = calculus::gradient(g, s, &self.p).try_into().expect("three partials");
        let s_dot = vector::dot(g, &s_gradient, &self.p_dot);
        // |n|² = l² differentiated twice, n = U − B = w − s·d: n·(Ü − s̈d) + |ṅ|² = 0, and
        // n·d = d·w − s = −branch·root.
        let along_rail = vector::scale(g, s, &direction);
        let n = vector::sub(g, &w, &along_rail);
        let slide = vector::scale(g, s_dot, &direction);
        let n_dot = vector::sub(g, &self.p_dot, &slide);
        let n_u_ddot = vector::dot(g, &n, &self.p_ddot);
        let n_dot2 = vector::dot(g, &n_dot, &n_dot);
        let numerator = g.add(n_u_ddot, n_dot2);
        let one = g.one();
        let inverse_root = g.div(one, root);
        let scaled = g.mul(minus_branch, numerator);
        let s_ddot = g.mul(scaled, inverse_root);

        // Slider at B = P + s·d; strut from B to U with CoM C = B + f·n, |n| = l.
        // Its swing ω⊥ = n×ṅ/l² has |ω⊥|² = |ṅ|²/l² because n·ṅ = 0 (|n| ≡ l), and ṅ = U̇ − ṡd,
        // v_C = (1−f)ṡd + fU̇. So K = a·ṡ² + b·ṡ(d·U̇) + c·|U̇|² exactly, for every (U, U̇).
        // L depends on U also through s(U): a point transformation again, so with s and ṡ as
        // symbols of L̃(s, ṡ, U, U̇), E_U[L] = E_U[L̃] + E_s[L̃]·∂s/∂U (the Hessian terms of s
        // cancel exactly and are never formed).
        let [sigma, sigma_dot] = symbols(g, ["slider_s", "slider_s_dot"], "");
        let (m_slider, m_strut, f) = (rig.slider_mass, strut.mass, strut.com_fraction);
        let swing = strut.transverse_inertia / (strut.length * strut.length);
        let a = g.constant(0.5 * (m_slider + m_strut * (1.0 - f) * (1.0 - f) + swing));
        let b = g.constant(m_strut * f * (1.0 - f) - swing);
        let c = g.constant(0.5 * (m_strut * f * f + swing));
        let sigma_dot2 = g.powi(sigma_dot, 2);
        let rail_speed = vector::dot(g, &direction, &self.p_dot);
        let sigma_dot_rail_speed = g.mul(sigma_dot, rail_speed);
        let joint_speed2 = vector::dot(g, &self.p_dot, &self.p_dot);
        let kinetic_terms = [g.mul(a, sigma_dot2), g.mul(b, sigma_dot_rail_speed), g.mul(c, joint_speed2)];
        let kinetic = g.sum(kinetic_terms);
        // P = −m_slider·g·B − m_strut·g·C = −(m_slider + (1−f)m_strut)(g·d)·s − f·m_strut·g·U + const.
        let joint_weight = vector::constant(g, &(-f * m_strut * rig.gravity));
        let rail_term = g.mul(rail_weight, sigma);
        let joint_term = vector::dot(g, &joint_weight, &self.p);
        let potential = g.add(rail_term, joint_term);
        let lagrangian = g.sub(kinetic, potential);
        let mut d_dt = self.d_dt(g, [(sigma, sigma_dot), (sigma_dot, s_ddot)]);
        let direct = euler_lagrange(g, lagrangian, &self.p, &self.p_dot, &mut d_dt);
        let [along_s] = euler_lagrange(g, lagrangian, &[sigma], &[sigma_dot], &mut d_dt);
        let through_s = vector::scale(g, along_s, &s_gradient);
        let joint_force = vector::add(g, &direct, &through_s);
        let mut bind_s = Substitution::new(g, [(sigma, s), (sigma_dot, s_dot)]);
        let joint_force = joint_force.map(|e| bind_s.apply(g, e));
        ChainLocal { discriminant, root, s, s_dot, s_ddot, s_gradient, joint_force }
    }
}

/// ∂/∂u of the rigid model's results for each of the 24 inputs u (pose, rate, acceleration,
/// load, in signal order), by forward mode on the DAG, one seed per input. J reads only the
/// pose, so its derivatives are kept for the six pose inputs.
pub struct InputDerivatives {
    /// Rows: s, ṡ, s̈ of each chain in order (18); columns: the inputs.
    pub motion: [[Expr; 24]; 18],
    /// `[k][i][j]`: ∂J_ij/∂q_k.
    pub jacobian: [[[Expr; 6]; 6]; 6],
    /// Rows: the generalized forces Q; columns: the inputs.
    pub generalized_force: [[Expr; 24]; 6],
    /// Per chain, the derivatives of what it computes on its own (its motion, Jacobian row,
    /// joint force and moment), input by input: the same list for every chain, so that
    /// matched chains can compute them in two lanes.
    pub chain_results: Vec<Vec<Expr>>,
    /// The derivatives of [`Equations::lane_sums`], input by input.
    pub lane_sums: Vec<(Expr, Expr)>,
}

impl InputDerivatives {
    pub fn of(eq: &mut Equations) -> InputDerivatives {
        let inputs: Vec<Expr> = eq
            .inputs
            .q
            .iter()
            .chain(&eq.inputs.q_dot)
            .chain(&eq.inputs.q_ddot)
            .chain(&eq.inputs.load)
            .copied()
            .collect();
        let motion_roots: Vec<Expr> =
            (0..3).flat_map(|k| eq.chains.iter().map(move |c| [c.s, c.s_dot, c.s_ddot][k])).collect();
        let g = &mut eq.graph;
        let (zero, two) = (g.zero(), g.constant(2.0));
        let mut derivatives = InputDerivatives {
            motion: [[zero; 24]; 18],
            jacobian: [[[zero; 6]; 6]; 6],
            generalized_force: [[zero; 24]; 6],
            chain_results: vec![Vec::new(); eq.chains.len()],
            lane_sums: Vec::new(),
        };
        for (u, &input) in inputs.iter().enumerate() {
            let mut d = Derivative::partial(g, input);
            for (row, &e) in motion_roots.iter().enumerate() {
                // ṡ = J·q̇ and s̈ = J·q̈ + q̇ᵀ·(∂J/∂q)·q̇, ∂J/∂q symmetric: J is ∂s/∂q, ∂ṡ/∂q̇ and
                // ∂s̈/∂q̈, and ∂s̈/∂q̇ = 2·∂ṡ/∂q. Known before the sweep reaches them, so that Q's
                // derivatives read them too (the default rig's 7,048 flops become 6,755).
                let (order, chain) = (row / 6, row % 6);
                match (order, u / 6) {
                    (0, 0) | (1, 1) | (2, 2) => d.know(e, eq.chains[chain].jacobian_row[u % 6]),
                    (2, 1) => d.know(e, g.mul(two, derivatives.motion[row - 6][u - 6])),
                    _ => {}
                }
                derivatives.motion[row][u] = d.apply(g, e);
            }
            for (row, &e) in eq.generalized_force.iter().enumerate() {
                // ∂Q/∂q̈ is the mass matrix, symmetric: its lower triangle is the upper one's.
                derivatives.generalized_force[row][u] = match u.checked_sub(12) {
                    Some(j) if j < 6 && row < j => derivatives.generalized_force[j][12 + row],
                    _ => d.apply(g, e),
                };
            }
            if u < 6 {
                for (i, chain) in eq.chains.iter().enumerate() {
                    for (j, &e) in chain.jacobian_row.iter().enumerate() {
                        // J = ∂s/∂q: ∂J_ij/∂q_k = ∂²s_i/∂q_j∂q_k, symmetric in j and k.
                        derivatives.jacobian[u][i][j] =
                            if j < u { derivatives.jacobian[j][i][u] } else { d.apply(g, e) };
                    }
                }
            }
            for (chain, results) in eq.chains.iter().zip(&mut derivatives.chain_results) {
                let own = [chain.s, chain.s_dot, chain.s_ddot].into_iter();
                let row = chain.jacobian_row.into_iter().enumerate().filter(|&(j, _)| u < 6 && j >= u).map(|(_, e)| e);
                let joint = chain.joint_force.into_iter().chain(chain.joint_moment);
                for e in own.chain(row).chain(joint) {
                    results.push(d.apply(g, e));
                }
            }
            for &(low, high) in &eq.lane_sums {
                derivatives.lane_sums.push((d.apply(g, low), d.apply(g, high)));
            }
        }
        derivatives
    }

    /// Every expression, in the order above.
    pub fn roots(&self) -> Vec<Expr> {
        let motion = self.motion.iter().flatten();
        motion
            .chain(self.jacobian.iter().flatten().flatten())
            .chain(self.generalized_force.iter().flatten())
            .copied()
            .collect()
    }
}
