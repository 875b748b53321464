//! The generated elastic-strut equations against the numeric Newton–Euler model of psu6-model
//! (a numeric solve for q̈), on random states of the built rig and the skewed one.

use psu6_model::elastic::{Spring, State};
use psu6_model::sample::{random_load, random_motion, random_platform, SplitMix64};

mod common;

use common::Generated;

/// Worst |generated − reference| over the states, scaled by the largest |reference|, for q̈, F
/// and N.
fn compare(generated: &Generated, samples: usize, seed: u64) -> [f64; 3] {
    let rig = &generated.rig;
    let base = Spring::of(rig).expect("both test rigs have elastic struts");
    let mut rng = SplitMix64::new(seed);
    let (mut worst, mut scale) = ([0.0f64; 3], [0.0f64; 3]);
    for _ in 0..samples {
        let commanded = random_motion(rig, &mut rng);
        let platform = random_platform(&rig.platform, &mut rng);
        let load = random_load(&mut rng, 500.0, 100.0);
        let spring = Spring {
            stiffness: base.stiffness * 10f64.powf(rng.symmetric()),
            damping: base.damping * (1.0 + rng.symmetric()),
        };
        let sliders = rig.slider_command(&commanded).unwrap();
        // Deflected and moving as during a run.
        let state =
            State { q: commanded.q + 1e-4 * rng.vector6([1.0; 6]), q_dot: commanded.qd + 1e-2 * rng.vector6([1.0; 6]) };
        let want = rig.elastic_response(&platform, &spring, &state, &sliders, &load).unwrap();
        let got = generated.elastic(&state, &sliders, &load, &platform, &spring).unwrap();
        let pairs = [(&got.q_ddot, &want.q_ddot), (&got.forces, &want.forces), (&got.tensions, &want.tensions)];
        for (k, (got, want)) in pairs.into_iter().enumerate() {
            for (g, w) in got.iter().zip(want.iter()) {
                worst[k] = worst[k].max((g - w).abs());
                scale[k] = scale[k].max(w.abs());
            }
        }
    }
    std::array::from_fn(|k| worst[k] / scale[k])
}

#[test]
fn the_generated_elastic_equations_match_newton_euler() {
    for (generated, seed) in [(common::built(), 21), (common::skew(), 22)] {
        let [q_ddot, forces, tensions] = compare(&generated, 10_000, seed);
        eprintln!("{}: q̈ {q_ddot:.2e}, F {forces:.2e}, N {tensions:.2e}", generated.rig.name);
        assert!(q_ddot < 1e-9 && forces < 1e-9 && tensions < 1e-9, "{}", generated.rig.name);
    }
}
