//! The symbolic elastic equations, evaluated by the engine's interpreter, against the numeric
//! Newton–Euler model of psu6-model (the emitted code is checked on many more states in
//! psu6-equations).

use std::collections::HashMap;

use nalgebra::{Matrix6, Vector6};
use psu6_codegen::calculus::evaluate;
use psu6_codegen::elastic::derive_elastic;
use psu6_codegen::expr::Expr;
use psu6_model::elastic::{Spring, State};
use psu6_model::sample::{self, SplitMix64};
use psu6_model::Rig;

#[test]
fn the_symbolic_equations_match_newton_euler() {
    let rig = Rig::wind_tunnel();
    let eq = derive_elastic(&rig);
    let spring = Spring::of(&rig).unwrap();
    let mut rng = SplitMix64::new(3);
    for _ in 0..20 {
        let commanded = sample::random_motion(&rig, &mut rng);
        let platform = sample::random_platform(&rig.platform, &mut rng);
        let load = sample::random_load(&mut rng, 100.0, 20.0);
        let sliders = rig.slider_command(&commanded).unwrap();
        let state =
            State { q: commanded.q + 1e-4 * rng.vector6([1.0; 6]), q_dot: commanded.qd + 1e-2 * rng.vector6([1.0; 6]) };
        let expected = rig.elastic_response(&platform, &spring, &state, &sliders, &load).unwrap();

        let mut values: HashMap<Expr, f64> = HashMap::new();
        let i = &eq.inputs;
        let groups: [(&[Expr], Vec<f64>); 8] = [
            (&i.q, state.q.iter().copied().collect()),
            (&i.q_dot, state.q_dot.iter().copied().collect()),
            (&i.s, sliders.s.iter().copied().collect()),
            (&i.s_dot, sliders.s_dot.iter().copied().collect()),
            (&i.s_ddot, sliders.s_ddot.iter().copied().collect()),
            (&i.load, load.values().to_vec()),
            (&i.platform, platform.values().to_vec()),
            (&i.spring, vec![spring.stiffness, spring.damping]),
        ];
        for (symbols, numbers) in &groups {
            for (e, v) in symbols.iter().zip(numbers) {
                values.insert(*e, *v);
            }
        }
        let g = &eq.graph;
        let by_symbol: HashMap<usize, f64> =
            values.iter().map(|(e, v)| (g.as_symbol(*e).unwrap().index(), *v)).collect();
        let roots = eq.first_stage();
        let first = evaluate(g, &roots, |s| by_symbol[&s.index()]);
        let mut mass = Matrix6::zeros();
        let mut at = 0;
        for j in 0..6 {
            for k in j..6 {
                mass[(j, k)] = first[at];
                mass[(k, j)] = first[at];
                at += 1;
            }
        }
        let rhs = Vector6::from_column_slice(&first[at..at + 6]);
        let q_ddot = mass.lu().solve(&rhs).unwrap();
        let numeric_mass = rig.elastic_mass_matrix(&platform, &spring, &state, &sliders);
        assert!((mass - numeric_mass).amax() < 1e-10 * numeric_mass.amax(), "{mass} vs {numeric_mass}");
        assert!((q_ddot - expected.q_ddot).amax() < 1e-9 * expected.q_ddot.amax(), "{q_ddot} vs {}", expected.q_ddot);
        let tensions = Vector6::from_column_slice(&first[at + 6..at + 12]);
        assert!((tensions - expected.tensions).amax() < 1e-9 * expected.tensions.amax());
        let mut with_acceleration = by_symbol.clone();
        for (e, v) in i.q_ddot.iter().zip(q_ddot.iter()) {
            with_acceleration.insert(g.as_symbol(*e).unwrap().index(), *v);
        }
        let forces = Vector6::from_column_slice(&evaluate(g, &eq.forces, |s| with_acceleration[&s.index()]));
        assert!((forces - expected.forces).amax() < 1e-9 * expected.forces.amax(), "{forces} vs {}", expected.forces);
    }
}
