//! The kernel's certified condition number against nalgebra's SVD, and its cheap bound, on the
//! generated Jacobians of random states of the built rig and the skew rig.

use nalgebra::Matrix6;
use psu6_equations::kernel::condition::{condition_bound, condition_number};
use psu6_model::sample::{random_motion, SplitMix64};

mod common;

/// The worst relative difference from the SVD's σ_max/σ_min as a fraction of what is allowed:
/// 1e-12, and beyond κ = 1000 (the SVD's own rounding is about ε·κ) 1e-15·κ; the largest κ met,
/// the states without a certificate, and the smallest bound/κ.
fn compare(generated: &common::Generated, samples: usize) -> (f64, f64, usize, f64) {
    let mut rng = SplitMix64::new(11);
    let (mut worst, mut largest, mut uncertified, mut tightest) = (0.0f64, 0.0f64, 0, f64::INFINITY);
    for _ in 0..samples {
        let motion = random_motion(&generated.rig, &mut rng);
        let solution = generated.solve(&motion, &Default::default(), &generated.rig.platform).unwrap();
        let j = solution.jacobian;
        let svd = nalgebra::SVD::new(Matrix6::from_fn(|r, c| j[r][c]), false, false).singular_values;
        let reference = svd.max() / svd.min();
        largest = largest.max(reference);
        let allowance = 1e-12 * (reference / 1e3).max(1.0);
        match condition_number(&j) {
            Some(kappa) => worst = worst.max((kappa / reference - 1.0).abs() / allowance),
            None => uncertified += 1,
        }
        let determinant: f64 = svd.iter().product();
        assert!((solution.determinant / determinant - 1.0).abs() < 1e-10 * reference, "|det J|");
        tightest = tightest.min(condition_bound(&j, solution.determinant) / reference);
    }
    (worst, largest, uncertified, tightest)
}

#[test]
fn the_certified_condition_number_is_the_svds_on_both_rigs() {
    for (name, generated) in [("built", common::built()), ("skew", common::skew())] {
        let (worst, largest, uncertified, tightest) = compare(&generated, 10_000);
        eprintln!(
            "{name}: worst {worst:.2e} of the allowance, largest κ {largest:.3e}, uncertified {uncertified}, bound ≥ {tightest:.2}κ"
        );
        assert!(worst <= 1.0, "{name}: {worst:e}");
        // The bound never falls below 1.93κ, and neither rig needs the SVD fallback.
        assert!(tightest >= 1.93, "{name}: {tightest}");
        assert_eq!(uncertified, 0, "{name}");
    }
}
