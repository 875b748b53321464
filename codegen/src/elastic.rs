//! The elastic-strut model's Lagrange equations, built symbolically.
//!
//! The platform's actual pose q is the coordinate; the sliders are rheonomic (s, ṡ, s̈ given).
//! As in the rigid model, each part of `L = K − P` depends on the platform through one carried
//! point (its CoM, or a chain's universal joint U) or through its orientation alone, so each
//! part's Euler–Lagrange expressions are derived once in its point's coordinates and pulled
//! back with `∂p/∂q = [1, e_k × r]`. A chain's Lagrangian in U, with the slider position σ as a
//! given function of time:
//!
//! - strut CoM G = S + f·l0·n, n = (U − S)/l, l = |U − S|: `½m_t|Ġ|² + ½I_t|ṅ|²`;
//! - slider `½m_s·σ̇²` (it matters only for the slider force);
//! - gravity on both, the spring `½k(l − l0)²`, and Rayleigh's `D = ½c·l̇²`.
//!
//! The residual `R(q̈) = E_q[L] + ∂D/∂q̇ − Q_load` is linear in q̈, `M·q̈ = −R(0)` with M the
//! kinetic energy's Hessian in q̇. That Hessian is assembled as L is: each point's 3×3 Hessian in
//! its own rate, `A_p = ∂²K_p/∂ṗ²`, pulled back as `B_pᵀ·A_p·B_p` with `B_p = [1 | e_k × r]`,
//! plus the rotational energy's Hessian in θ̇; far fewer operations than differentiating R.
//! The slider forces `F_i = E_σi[L] + ∂D/∂σ̇_i` read q̈ and are computed after the solve.

use nalgebra::Vector3;
use psu6_model::signals::{elastic::TABLE, rigid, Key};
use psu6_model::Rig;

use crate::calculus::{self, Derivative, Substitution};
use crate::expr::{Expr, Graph};
use crate::lagrange::{
    euler_lagrange, generalized_load, rotation_equations, rotational_kinetic, symbols, Placement, PointSpace,
};
use crate::vector::{self, Vec3};

/// The symbols the generated elastic code reads.
pub struct ElasticInputs {
    /// The actual pose and its rate (the state).
    pub q: [Expr; 6],
    pub q_dot: [Expr; 6],
    /// The actual acceleration: read only after the solve, by the slider forces.
    pub q_ddot: [Expr; 6],
    /// The sliders' commanded motion.
    pub s: [Expr; 6],
    pub s_dot: [Expr; 6],
    pub s_ddot: [Expr; 6],
    pub load: [Expr; 6],
    pub platform: [Expr; 10],
    /// Stiffness k and damping c.
    pub spring: [Expr; 2],
}

impl ElasticInputs {
    fn new(g: &mut Graph) -> ElasticInputs {
        let mut named = |names: Vec<String>| -> Vec<Expr> { names.iter().map(|name| g.symbol(name)).collect() };
        let six = |v: Vec<Expr>| -> [Expr; 6] { v.try_into().expect("six members") };
        ElasticInputs {
            q: six(named(TABLE.names(Key::ActualPose))),
            q_dot: six(named(TABLE.names(Key::ActualPoseRate))),
            q_ddot: six(named(TABLE.names(Key::ActualPoseAcceleration))),
            s: six(named(rigid::TABLE.names(Key::SliderPosition))),
            s_dot: six(named(rigid::TABLE.names(Key::SliderVelocity))),
            s_ddot: six(named(rigid::TABLE.names(Key::SliderAcceleration))),
            load: six(named(TABLE.names(Key::Load))),
            platform: named(TABLE.names(Key::Platform)).try_into().expect("ten platform values"),
            spring: named(TABLE.names(Key::Spring)).try_into().expect("two spring values"),
        }
    }

    /// Where the generated code reads each group (an argument or a field of one), and its
    /// symbols; q̈ last.
    pub fn groups(&self) -> Vec<(&'static str, &[Expr])> {
        vec![
            ("q", &self.q[..]),
            ("q_dot", &self.q_dot[..]),
            ("sliders.s", &self.s[..]),
            ("sliders.s_dot", &self.s_dot[..]),
            ("sliders.s_ddot", &self.s_ddot[..]),
            ("load", &self.load[..]),
            ("platform", &self.platform[..]),
            ("spring", &self.spring[..]),
            ("q_ddot", &self.q_ddot[..]),
        ]
    }
}

/// Everything the emitter needs.
pub struct ElasticEquations {
    pub graph: Graph,
    pub inputs: ElasticInputs,
    /// `M[j][k] = ∂²K/∂q̇_j∂q̇_k`, for j ≤ k (the lower triangle mirrors it).
    pub mass_matrix: [[Expr; 6]; 6],
    /// `−R(q̈ = 0)`: M·q̈ equals it.
    pub generalized_force: [Expr; 6],
    /// Slider forces, in terms of q̈ among the rest.
    pub forces: [Expr; 6],
    pub tensions: [Expr; 6],
    /// Squared strut lengths, for the guard against a collapsed strut.
    pub length_squared: [Expr; 6],
    /// Row i: ∇l_i in q.
    pub length_gradients: [[Expr; 6]; 6],
    /// Each chain's results of its own (its parts of −R(0) and M, tension, length, force and
    /// length gradient), in the same order for every chain: what pairs of chains can share.
    pub chain_results: Vec<Vec<Expr>>,
}

impl ElasticEquations {
    /// The results computed before the solve.
    pub fn first_stage(&self) -> Vec<Expr> {
        let mut roots = self.acceleration_roots();
        roots.extend(self.tensions);
        roots
    }

    /// What q̈ is solved from: M's upper triangle in row order, then −R(0).
    pub fn acceleration_roots(&self) -> Vec<Expr> {
        upper(&self.mass_matrix).chain(self.generalized_force).collect()
    }
}

/// One chain's results in U coordinates, σ the slider position.
struct ChainLocal {
    /// `∂²K_i/∂U̇²`, rows and columns in U.
    joint_mass: [[Expr; 3]; 3],
    length_squared: Expr,
    n: Vec3,
    tension: Expr,
    /// `E_U[L_i] + ∂D/∂U̇`: the force the chain needs at U.
    joint_force: Vec3,
    /// `E_σ[L_i] + ∂D/∂σ̇`.
    slider_force: Expr,
}

struct SliderSymbols {
    sigma: Expr,
    sigma_dot: Expr,
    sigma_ddot: Expr,
}

/// Chain `k`'s number `value`: a constant if every chain has it, else (if `uniform`) a lane
/// constant, so that all six chains keep one shape and two matched pairs go four lanes at once
/// (folded, a −0.3 where another chain has 0.3 becomes a subtraction where the other adds).
fn chain_number(
    g: &mut Graph,
    (rig, k, uniform): (&Rig, usize, bool),
    name: &str,
    value: impl Fn(usize) -> f64,
) -> Expr {
    let own = value(k);
    if uniform && (0..rig.chains.len()).any(|c| value(c) != own) {
        g.lane_constant(&format!("chain_{}_{name}", k + 1), own)
    } else {
        g.constant(own)
    }
}

/// [`chain_number`] of each component of a chain's vector.
fn chain_vector(g: &mut Graph, chain: (&Rig, usize, bool), name: &str, value: impl Fn(usize) -> Vector3<f64>) -> Vec3 {
    [("x", 0), ("y", 1), ("z", 2)].map(|(axis, i)| chain_number(g, chain, &format!("{name}_{axis}"), |c| value(c)[i]))
}

fn chain_local(
    g: &mut Graph,
    (rig, k, uniform): (&Rig, usize, bool),
    space: &PointSpace,
    slider: &SliderSymbols,
    spring: [Expr; 2],
) -> ChainLocal {
    let strut = &rig.strut;
    let (l0, f, m_t, i_t, m_s) =
        (strut.length, strut.com_fraction, strut.mass, strut.transverse_inertia, rig.slider_mass);
    let SliderSymbols { sigma, sigma_dot, sigma_ddot } = *slider;
    let [stiffness, damping] = spring;
    let chain = (rig, k, uniform);
    let direction = chain_vector(g, chain, "rail_direction", |c| rig.chains[c].rail_direction);
    let rail_point = chain_vector(g, chain, "rail_point", |c| rig.chains[c].rail_point);

    // w = U − S, S = P + σ·d.
    let along = vector::scale(g, sigma, &direction);
    let slider_point = vector::add(g, &rail_point, &along);
    let w = vector::sub(g, &space.p, &slider_point);
    let slide = vector::scale(g, sigma_dot, &direction);
    let w_dot = vector::sub(g, &space.p_dot, &slide);
    let length_squared = vector::dot(g, &w, &w);
    let length = g.sqrt(length_squared);
    let one = g.one();
    let inverse_length = g.div(one, length);
    let n = vector::scale(g, inverse_length, &w);
    let length_rate = vector::dot(g, &n, &w_dot);

    // K = ½m_s·σ̇² + ½m_t·|σ̇·d + f·l0·ṅ|² + ½I_t·|ṅ|², expanded. With ṅ = (ẇ − l̇·n)/l and
    // |n| ≡ 1: |ṅ|² = (|ẇ|² − l̇²)/l² and d·ṅ = (d·ẇ − l̇·(d·n))/l, scalars whose derivatives
    // (and the Hessian in U̇) cost far less than the vector's.
    let inverse_length2 = g.powi(inverse_length, 2);
    let w_dot2 = vector::dot(g, &w_dot, &w_dot);
    let length_rate2 = g.powi(length_rate, 2);
    let across2 = g.sub(w_dot2, length_rate2);
    let n_dot2 = g.mul(across2, inverse_length2);
    let d_w_dot = vector::dot(g, &direction, &w_dot);
    let d_n = vector::dot(g, &direction, &n);
    let radial_part = g.mul(length_rate, d_n);
    let d_across = g.sub(d_w_dot, radial_part);
    let d_n_dot = g.mul(d_across, inverse_length);
    let sigma_dot2 = g.powi(sigma_dot, 2);
    let reach = f * l0;
    let a = g.constant(0.5 * (m_s + m_t));
    let b = g.constant(m_t * reach);
    let c = g.constant(0.5 * (m_t * reach * reach + i_t));
    let cross_term = g.mul(sigma_dot, d_n_dot);
    let kinetic_terms = [g.mul(a, sigma_dot2), g.mul(b, cross_term), g.mul(c, n_dot2)];
    let kinetic = g.sum(kinetic_terms);
    let joint_mass = hessian(g, kinetic, &space.p_dot);
    // P = −(m_s + m_t)(g·d)·σ − m_t·f·l0·(g·n) + ½k(l − l0)², constants dropped.
    let gravity = rig.gravity;
    let rail_weight =
        chain_number(g, chain, "rail_weight", |c| -(m_s + m_t) * gravity.dot(&rig.chains[c].rail_direction));
    let swing_weight = vector::constant(g, &(-m_t * reach * gravity));
    let rail_term = g.mul(rail_weight, sigma);
    let swing_term = vector::dot(g, &swing_weight, &n);
    let rest = g.constant(l0);
    let stretch = g.sub(length, rest);
    let half = g.constant(0.5);
    let half_k = g.mul(half, stiffness);
    let stretch2 = g.powi(stretch, 2);
    let spring_energy = g.mul(half_k, stretch2);
    let potential_terms = [rail_term, swing_term, spring_energy];
    let potential = g.sum(potential_terms);
    let lagrangian = g.sub(kinetic, potential);

    // Rayleigh: D = ½c·l̇², its rate gradients by the same reverse sweep as L's.
    let half_c = g.mul(half, damping);
    let rate2 = g.powi(length_rate, 2);
    let dissipation = g.mul(half_c, rate2);
    let rates: Vec<Expr> = space.p_dot.iter().copied().chain([sigma_dot]).collect();
    let dissipation_gradient = calculus::gradient(g, dissipation, &rates);

    let mut d_dt = space.d_dt(g, [(sigma, sigma_dot), (sigma_dot, sigma_ddot)]);
    let direct = euler_lagrange(g, lagrangian, &space.p, &space.p_dot, &mut d_dt);
    let joint_force = std::array::from_fn(|i| g.add(direct[i], dissipation_gradient[i]));
    let [along_rail] = euler_lagrange(g, lagrangian, &[sigma], &[sigma_dot], &mut d_dt);
    let slider_force = g.add(along_rail, dissipation_gradient[3]);
    let spring_force = g.mul(stiffness, stretch);
    let damper_force = g.mul(damping, length_rate);
    let tension = g.add(spring_force, damper_force);
    ChainLocal { joint_mass, length_squared, n, tension, joint_force, slider_force }
}

/// ∂²K/∂v_a∂v_b of a kinetic energy quadratic in the rates `v`: two reverse sweeps.
fn hessian<const N: usize>(g: &mut Graph, kinetic: Expr, rates: &[Expr; N]) -> [[Expr; N]; N] {
    let gradient = calculus::gradient(g, kinetic, rates);
    let rows: Vec<Vec<Expr>> = gradient.iter().map(|&e| calculus::gradient(g, e, rates)).collect();
    std::array::from_fn(|a| std::array::from_fn(|b| rows[a.min(b)][a.max(b)]))
}

/// `B_pᵀ·A·B_p` (upper triangle) for a point at `offset` from O0 whose rate is `ṗ = B_p·q̇`,
/// `B_p = [1 | e_k × r]`.
fn point_mass(g: &mut Graph, a: &[[Expr; 3]; 3], offset: &Vec3, euler_axes: &[Vec3; 3]) -> [[Expr; 6]; 6] {
    let zero = g.zero();
    let mut mass = [[zero; 6]; 6];
    let columns: [Vec3; 3] = std::array::from_fn(|k| vector::cross(g, &euler_axes[k], offset));
    let a_columns: [Vec3; 3] = std::array::from_fn(|k| {
        std::array::from_fn(|row| {
            let terms: Vec<Expr> = (0..3).map(|b| g.mul(a[row][b], columns[k][b])).collect();
            g.sum(terms)
        })
    });
    for i in 0..3 {
        mass[i][i..3].copy_from_slice(&a[i][i..3]);
        for k in 0..3 {
            mass[i][3 + k] = a_columns[k][i];
        }
    }
    for j in 0..3 {
        for k in j..3 {
            mass[3 + j][3 + k] = vector::dot(g, &columns[j], &a_columns[k]);
        }
    }
    mass
}

/// The upper triangle's entries in row order.
pub(crate) fn upper(matrix: &[[Expr; 6]; 6]) -> impl Iterator<Item = Expr> + '_ {
    (0..6).flat_map(move |j| (j..6).map(move |k| matrix[j][k]))
}

fn add_upper(g: &mut Graph, sum: &mut [[Expr; 6]; 6], term: &[[Expr; 6]; 6]) {
    for j in 0..6 {
        for k in j..6 {
            sum[j][k] = g.add(sum[j][k], term[j][k]);
        }
    }
}

/// Builds the elastic equations of `rig`, every geometric number folded in; the platform's
/// inertial values, k and c stay symbols.
pub fn derive_elastic(rig: &Rig) -> ElasticEquations {
    derive_elastic_with(rig, false)
}

/// [`derive_elastic`] with every chain of one shape: the numbers that differ between chains kept
/// as lane constants (see [`chain_number`]).
pub fn derive_elastic_for_lanes(rig: &Rig) -> ElasticEquations {
    derive_elastic_with(rig, true)
}

fn derive_elastic_with(rig: &Rig, uniform: bool) -> ElasticEquations {
    let mut g = Graph::new();
    let inputs = ElasticInputs::new(&mut g);
    let (q, q_dot, q_ddot) = (inputs.q, inputs.q_dot, inputs.q_ddot);
    let seeds = q.into_iter().zip(q_dot).chain(q_dot.into_iter().zip(q_ddot));
    let sliders = inputs.s.into_iter().zip(inputs.s_dot).chain(inputs.s_dot.into_iter().zip(inputs.s_ddot));
    let mut d_dt_q = Derivative::with_seeds(&g, seeds.chain(sliders));
    let Placement { o0, axes, euler_axes, motion } = Placement::new(&mut g, rig, (&q, &q_dot, &q_ddot), &mut d_dt_q);
    let gravity = vector::constant(&mut g, &rig.gravity);
    let residual = rotation_equations(&mut g, (&q, &q_dot, &inputs.platform), &axes, &mut d_dt_q);
    let zero = g.zero();
    let mut mass_matrix = [[zero; 6]; 6];
    let rotational = rotational_kinetic(&mut g, &q_dot, &inputs.platform, &axes);
    let angle_rates = [q_dot[3], q_dot[4], q_dot[5]];
    let rotational_mass = hessian(&mut g, rotational, &angle_rates);
    for j in 0..3 {
        for k in j..3 {
            mass_matrix[3 + j][3 + k] = rotational_mass[j][k];
        }
    }

    let (mut point_forces, mut point_moments) = ([zero; 3], [zero; 3]);
    let space = PointSpace::new(&mut g);
    let [mass, cx, cy, cz, ..] = inputs.platform;
    let com = motion.carry(&mut g, &o0, &[cx, cy, cz]);
    let com_force = space.com_force(&mut g, mass, &gravity);
    let mut at_com = space.at(&g, &com);
    let com_force = com_force.map(|e| at_com.apply(&mut g, e));
    let com_mass = std::array::from_fn(|a| std::array::from_fn(|b| if a == b { mass } else { zero }));
    let contribution = point_mass(&mut g, &com_mass, &com.offset, &euler_axes);
    add_upper(&mut g, &mut mass_matrix, &contribution);
    // The residual at q̈ = 0, part by part: each chain's part is then a result of its own.
    let mut at_rest = Substitution::new(&g, q_ddot.map(|e| (e, zero)));
    let com_force = com_force.map(|e| at_rest.apply(&mut g, e));
    let com_moment = vector::cross(&mut g, &com.offset, &com_force);
    point_forces = vector::add(&mut g, &point_forces, &com_force);
    point_moments = vector::add(&mut g, &point_moments, &com_moment);

    let [sigma, sigma_dot, sigma_ddot] = symbols(&mut g, ["slider_s", "slider_s_dot", "slider_s_ddot"], "");
    let slider = SliderSymbols { sigma, sigma_dot, sigma_ddot };
    let mut forces = [zero; 6];
    let mut tensions = [zero; 6];
    let mut length_squared = [zero; 6];
    let mut length_gradients = [[zero; 6]; 6];
    let mut chain_results = Vec::with_capacity(6);
    for k in 0..6 {
        let joint = chain_vector(&mut g, (rig, k, uniform), "joint", |c| rig.chains[c].joint);
        let point = motion.carry(&mut g, &o0, &joint);
        let local = chain_local(&mut g, (rig, k, uniform), &space, &slider, inputs.spring);
        let slider_pairs = [(sigma, inputs.s[k]), (sigma_dot, inputs.s_dot[k]), (sigma_ddot, inputs.s_ddot[k])];
        let mut bind = Substitution::new(&g, space.pairs(&point).chain(slider_pairs));
        let joint_force = local.joint_force.map(|e| bind.apply(&mut g, e));
        let joint_force = joint_force.map(|e| at_rest.apply(&mut g, e));
        let joint_mass = local.joint_mass.map(|row| row.map(|e| bind.apply(&mut g, e)));
        let contribution = point_mass(&mut g, &joint_mass, &point.offset, &euler_axes);
        add_upper(&mut g, &mut mass_matrix, &contribution);
        let n = local.n.map(|e| bind.apply(&mut g, e));
        forces[k] = bind.apply(&mut g, local.slider_force);
        tensions[k] = bind.apply(&mut g, local.tension);
        length_squared[k] = bind.apply(&mut g, local.length_squared);
        let moment = vector::cross(&mut g, &point.offset, &joint_force);
        point_forces = vector::add(&mut g, &point_forces, &joint_force);
        point_moments = vector::add(&mut g, &point_moments, &moment);
        // ∇l = (∂U/∂q)ᵀ·n: n, then e_k·(r × n).
        let lever = vector::cross(&mut g, &point.offset, &n);
        length_gradients[k] =
            std::array::from_fn(|j| if j < 3 { n[j] } else { vector::dot(&mut g, &euler_axes[j - 3], &lever) });
        let mut results: Vec<Expr> = joint_force.into_iter().chain(moment).chain(upper(&contribution)).collect();
        results.extend([tensions[k], length_squared[k], forces[k]]);
        results.extend(length_gradients[k]);
        chain_results.push(results);
    }
    let mut residual = residual.map(|e| at_rest.apply(&mut g, e));
    for k in 0..3 {
        residual[k] = g.add(residual[k], point_forces[k]);
        let projected = vector::dot(&mut g, &euler_axes[k], &point_moments);
        residual[3 + k] = g.add(residual[3 + k], projected);
    }
    let load = generalized_load(&mut g, (&q_dot, &inputs.load), &motion, &axes);
    // M·q̈ = −R(0).
    let generalized_force = std::array::from_fn(|k| g.sub(load[k], residual[k]));
    ElasticEquations {
        graph: g,
        inputs,
        mass_matrix,
        generalized_force,
        forces,
        tensions,
        length_squared,
        length_gradients,
        chain_results,
    }
}

/// The elastic equations' partial derivatives with respect to the knowns of `elastic_evaluate`:
/// q, q̇, the slider motion s, ṡ, s̈ and the load, in that order (36 columns); the forces also
/// with respect to q̈ (6 more columns after them), which the solve for q̈ then carries.
pub struct ElasticPartials {
    /// Rows: M's upper triangle in row order (21).
    pub mass_matrix: Vec<[Expr; 36]>,
    /// Rows: −R(0).
    pub generalized_force: [[Expr; 36]; 6],
    pub tensions: [[Expr; 36]; 6],
    pub forces: [[Expr; 42]; 6],
    /// Rows: the length gradients' entries, ∇l_i's k-th in row 6i + k (36).
    pub length_gradients: Vec<[Expr; 36]>,
}

/// How many knowns the elastic partials have (q, q̇, s, ṡ, s̈, load).
pub const ELASTIC_KNOWNS: usize = 36;

impl ElasticPartials {
    pub fn of(eq: &mut ElasticEquations) -> ElasticPartials {
        let i = &eq.inputs;
        let knowns: Vec<Expr> =
            [i.q, i.q_dot, i.s, i.s_dot, i.s_ddot, i.load].iter().flatten().chain(&i.q_ddot).copied().collect();
        let mass: Vec<Expr> = upper(&eq.mass_matrix).collect();
        let gradients: Vec<Expr> = eq.length_gradients.iter().flatten().copied().collect();
        let g = &mut eq.graph;
        let zero = g.zero();
        let mut partials = ElasticPartials {
            mass_matrix: vec![[zero; 36]; mass.len()],
            generalized_force: [[zero; 36]; 6],
            tensions: [[zero; 36]; 6],
            forces: [[zero; 42]; 6],
            length_gradients: vec![[zero; 36]; gradients.len()],
        };
        for (c, &known) in knowns.iter().enumerate() {
            let mut d = Derivative::partial(g, known);
            for (row, &e) in eq.forces.iter().enumerate() {
                partials.forces[row][c] = d.apply(g, e);
            }
            if c >= ELASTIC_KNOWNS {
                continue;
            }
            for (row, &e) in mass.iter().enumerate() {
                partials.mass_matrix[row][c] = d.apply(g, e);
            }
            for (row, &e) in eq.generalized_force.iter().enumerate() {
                partials.generalized_force[row][c] = d.apply(g, e);
            }
            for (row, &e) in eq.tensions.iter().enumerate() {
                partials.tensions[row][c] = d.apply(g, e);
            }
            for (row, &e) in gradients.iter().enumerate() {
                partials.length_gradients[row][c] = d.apply(g, e);
            }
        }
        partials
    }

    /// What is computed before the solve for q̈ (the forces' partials read q̈).
    pub fn first_stage(&self) -> Vec<Expr> {
        let rows =
            self.mass_matrix.iter().chain(&self.generalized_force).chain(&self.tensions).chain(&self.length_gradients);
        rows.flatten().copied().collect()
    }
}
