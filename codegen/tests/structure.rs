//! The dependencies read off the DAG against the numbers: at random states, every declared
//! output–input pair of the rigid model has a derivative that is not zero somewhere (the engine
//! cancelled the terms that would make it vanish), and no input outside the declared ones moves
//! an output (that holds by construction: an unreached symbol has a zero derivative).

use std::collections::BTreeMap;

use nalgebra::{Matrix6, Vector6};
use psu6_codegen::calculus::{evaluate, Derivative};
use psu6_codegen::expr::{Expr, Graph};
use psu6_codegen::{lagrange, structure};
use psu6_model::sample::{random_load, random_motion, random_platform, SplitMix64};
use psu6_model::signals::{rigid, Key};
use psu6_model::Rig;

/// Per output and input of its declared dependencies, the largest |∂output/∂input| over the
/// states, scaled by the output's largest |value| and the input's.
fn largest_derivatives(rig: &Rig, states: usize) -> BTreeMap<(String, String), f64> {
    let mut eq = lagrange::derive(rig);
    let dependencies = structure::rigid(&eq);
    let names = |key| rigid::TABLE.names(key);
    let symbols: BTreeMap<String, Expr> = eq
        .inputs
        .groups()
        .iter()
        .flat_map(|(key, symbols)| names(*key).into_iter().zip(symbols.iter().copied()))
        .collect();
    let chains: Vec<(String, Expr)> = [Key::SliderPosition, Key::SliderVelocity, Key::SliderAcceleration]
        .iter()
        .enumerate()
        .flat_map(|(k, &key)| {
            let exprs: Vec<Expr> = eq.chains.iter().map(|c| [c.s, c.s_dot, c.s_ddot][k]).collect();
            names(key).into_iter().zip(exprs)
        })
        .collect();
    let jacobian: Vec<Expr> = eq.chains.iter().flat_map(|c| c.jacobian_row).collect();
    let force = eq.generalized_force;
    // ∂/∂input of the slider motion, J and Q, for every input.
    let g: &mut Graph = &mut eq.graph;
    let mut partials: BTreeMap<String, Vec<Expr>> = BTreeMap::new();
    for (name, &symbol) in &symbols {
        let mut d = Derivative::partial(g, symbol);
        let roots: Vec<Expr> = chains.iter().map(|(_, e)| *e).chain(jacobian.iter().copied()).chain(force).collect();
        partials.insert(name.clone(), roots.iter().map(|&e| d.apply(g, e)).collect());
    }
    let mut rng = SplitMix64::new(3);
    let mut largest: BTreeMap<(String, String), f64> = BTreeMap::new();
    for _ in 0..states {
        let motion = random_motion(rig, &mut rng);
        let platform = random_platform(&rig.platform, &mut rng);
        let load = random_load(&mut rng, 500.0, 100.0);
        let inputs_and_platform: Vec<String> =
            rigid::INPUTS.chain(rigid::PLATFORM_PARAMETERS).map(|i| rigid::TABLE.name(i).unwrap()).collect();
        let values: BTreeMap<String, f64> = inputs_and_platform
            .iter()
            .cloned()
            .zip(rigid::inputs(&motion, &load).iter().chain(&platform.values()).copied())
            .collect();
        let value = |s: psu6_codegen::expr::Symbol| {
            let name = g.symbol_name(s);
            assert!(inputs_and_platform.iter().any(|n| n == name), "{name}");
            values[name]
        };
        let roots: Vec<Expr> = jacobian.iter().copied().chain(force).collect();
        let at = evaluate(g, &roots, value);
        let j = Matrix6::from_fn(|r, c| at[6 * r + c]);
        let forces = j.transpose().lu().solve(&Vector6::from_fn(|r, _| at[36 + r])).unwrap();
        for (input, d) in &partials {
            let d = evaluate(g, d, value);
            let scale = values[input].abs().max(1e-3);
            let mut record = |output: &str, derivative: f64| {
                let entry = largest.entry((output.to_string(), input.clone())).or_insert(0.0);
                *entry = entry.max(derivative.abs() * scale);
            };
            for (k, (name, _)) in chains.iter().enumerate() {
                record(name, d[k]);
            }
            // Jᵀ·F = Q: ∂F = J⁻ᵀ·(∂Q − ∂Jᵀ·F).
            let dj = Matrix6::from_fn(|r, c| d[18 + 6 * r + c]);
            let dq = Vector6::from_fn(|r, _| d[54 + r]);
            let df = j.transpose().lu().solve(&(dq - dj.transpose() * forces)).unwrap();
            for (name, value) in names(Key::SliderForce).iter().zip(df.iter()) {
                record(name, *value);
            }
        }
    }
    // Only the declared pairs, and each output scaled by its largest derivative.
    largest.retain(|(output, input), _| dependencies.get(output).is_some_and(|d| d.contains(input)));
    let mut per_output: BTreeMap<String, f64> = BTreeMap::new();
    for ((output, _), v) in &largest {
        let e = per_output.entry(output.clone()).or_insert(0.0);
        *e = e.max(*v);
    }
    largest.iter().map(|((o, i), v)| ((o.clone(), i.clone()), v / per_output[o])).collect()
}

#[test]
fn every_declared_dependency_of_the_rigid_outputs_moves_them() {
    for path in ["../model/geometry/wind_tunnel.toml", "equations/tests/skew_rig.toml"] {
        let rig = Rig::from_file(path).unwrap();
        let largest = largest_derivatives(&rig, 20);
        let zero: Vec<_> = largest.iter().filter(|(_, &v)| v < 1e-12).map(|(k, _)| k).collect();
        eprintln!(
            "{path}: {} declared output–input pairs (outputs on inputs and platform), {} numerically zero: {zero:?}",
            largest.len(),
            zero.len()
        );
        assert!(zero.is_empty(), "{path}: {zero:?}");
    }
}
