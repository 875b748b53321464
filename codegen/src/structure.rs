//! Which signals each result depends on, read off the DAG: an output depends on an input when
//! the input's symbol is reachable from the output's expression. The engine cancels terms as it
//! builds (a + b − a is b), so an input that cancels out is not reached.
//!
//! Signals are named as in the models' tables (`psu6_model::signals`): the symbols of the
//! generated code carry those names.

use std::collections::{BTreeMap, BTreeSet};

use psu6_model::signals::{elastic as elastic_signals, rigid as rigid_signals, Key};
use psu6_model::Rig;

use crate::elastic::ElasticEquations;
use crate::expr::{Expr, Graph, Node};
use crate::lagrange::Equations;

/// Per output (or state derivative) name, the names of the inputs and states it depends on.
pub type Dependencies = BTreeMap<String, BTreeSet<String>>;

/// The inputs (symbols that are not lane constants) each of `roots` reaches.
pub fn reached_inputs(graph: &Graph, roots: &[Expr]) -> Vec<BTreeSet<String>> {
    // One bit per input symbol, propagated in index order (children come first).
    let reachable = graph.reachable(roots);
    let inputs: Vec<Expr> = reachable.iter().copied().filter(|&e| graph.is_input(e)).collect();
    let words = inputs.len().div_ceil(64).max(1);
    let mut bit = vec![usize::MAX; graph.len()];
    for (k, &e) in inputs.iter().enumerate() {
        bit[e.index()] = k;
    }
    let mut masks: BTreeMap<usize, Vec<u64>> = BTreeMap::new();
    for &e in &reachable {
        let mut mask = vec![0u64; words];
        if bit[e.index()] != usize::MAX {
            mask[bit[e.index()] / 64] |= 1 << (bit[e.index()] % 64);
        }
        for child in graph.node(e).children() {
            for (m, c) in mask.iter_mut().zip(&masks[&child.index()]) {
                *m |= c;
            }
        }
        masks.insert(e.index(), mask);
    }
    roots
        .iter()
        .map(|root| {
            let mask = &masks[&root.index()];
            inputs
                .iter()
                .enumerate()
                .filter(|(k, _)| mask[k / 64] & (1 << (k % 64)) != 0)
                .map(|(_, &e)| match graph.node(e) {
                    Node::Symbol(s) => graph.symbol_name(s).to_string(),
                    _ => unreachable!("inputs are symbols"),
                })
                .collect()
        })
        .collect()
}

/// The rigid model's outputs: slider motion from the chains, the forces from J and the
/// generalized force they solve from (the solve mixes them all), `jacobian_condition` from J.
pub fn rigid(equations: &Equations) -> Dependencies {
    let g = &equations.graph;
    let names = |key| rigid_signals::TABLE.names(key);
    let mut dependencies = Dependencies::new();
    let chains = &equations.chains;
    for (key, roots) in [
        (Key::SliderPosition, chains.iter().map(|c| c.s).collect::<Vec<_>>()),
        (Key::SliderVelocity, chains.iter().map(|c| c.s_dot).collect()),
        (Key::SliderAcceleration, chains.iter().map(|c| c.s_ddot).collect()),
    ] {
        for (name, reached) in names(key).into_iter().zip(reached_inputs(g, &roots)) {
            dependencies.insert(name, reached);
        }
    }
    let jacobian: Vec<Expr> = chains.iter().flat_map(|c| c.jacobian_row).collect();
    let of_jacobian: BTreeSet<String> = reached_inputs(g, &jacobian).into_iter().flatten().collect();
    let of_force: BTreeSet<String> = reached_inputs(g, &equations.generalized_force).into_iter().flatten().collect();
    for name in names(Key::SliderForce) {
        dependencies.insert(name, of_jacobian.union(&of_force).cloned().collect());
    }
    for name in names(Key::JacobianCondition) {
        dependencies.insert(name, of_jacobian.clone());
    }
    dependencies
}

/// The elastic model's outputs and state derivatives. Its slider symbols (named as the rigid
/// outputs `L1`, `L1_dot`, …) stand for the rigid inverse kinematics of the commanded pose, so
/// they are replaced by what those depend on; q̈ by what the solve for it reads (M and −R(0)).
pub fn elastic(equations: &ElasticEquations, rigid: &Dependencies) -> Dependencies {
    let g = &equations.graph;
    let names = |key| elastic_signals::TABLE.names(key);
    let through_sliders = |reached: BTreeSet<String>| -> BTreeSet<String> {
        reached
            .into_iter()
            .flat_map(|name| rigid.get(&name).cloned().unwrap_or_else(|| BTreeSet::from([name])))
            .collect()
    };
    let acceleration: BTreeSet<String> =
        through_sliders(reached_inputs(g, &equations.acceleration_roots()).into_iter().flatten().collect());
    let accelerations = names(Key::ActualPoseAcceleration);
    let through_acceleration = |reached: BTreeSet<String>| -> BTreeSet<String> {
        let mut all = through_sliders(reached.iter().filter(|n| !accelerations.contains(n)).cloned().collect());
        if reached.iter().any(|n| accelerations.contains(n)) {
            all.extend(acceleration.iter().cloned());
        }
        all
    };
    let mut dependencies = Dependencies::new();
    for name in &accelerations {
        dependencies.insert(name.clone(), acceleration.clone());
    }
    for (key, roots) in [(Key::SliderForce, equations.forces), (Key::StrutTension, equations.tensions)] {
        for (name, reached) in names(key).into_iter().zip(reached_inputs(g, &roots)) {
            dependencies.insert(name, through_acceleration(reached));
        }
    }
    for name in names(Key::SliderPosition) {
        dependencies.insert(name.clone(), rigid[&name].clone());
    }
    // actual − commanded, axis by axis.
    for ((error, actual), commanded) in
        names(Key::PoseError).into_iter().zip(names(Key::ActualPose)).zip(names(Key::Pose))
    {
        dependencies.insert(error, BTreeSet::from([actual, commanded]));
    }
    // From M(q, s) and K_e = k·Σ∇l_i·∇l_iᵀ, whose gradients read q and s.
    let mut frequencies: Vec<Expr> = crate::elastic::upper(&equations.mass_matrix).collect();
    frequencies.extend(equations.length_gradients.iter().flatten());
    let mut of_frequencies: BTreeSet<String> =
        through_sliders(reached_inputs(g, &frequencies).into_iter().flatten().collect());
    of_frequencies.extend(names(Key::Spring).into_iter().take(1));
    for name in names(Key::NaturalFrequency) {
        dependencies.insert(name, of_frequencies.clone());
    }
    dependencies
}

/// Both models' dependencies for `rig` (the elastic one when the rig has strut elasticity).
pub fn of(rig: &Rig) -> (Dependencies, Option<Dependencies>) {
    let rigid = self::rigid(&crate::lagrange::derive(rig));
    let elastic = rig.strut.elasticity.is_some().then(|| self::elastic(&crate::elastic::derive_elastic(rig), &rigid));
    (rigid, elastic)
}
