//! The kernel's certified condition number and its extreme singular vectors against nalgebra's
//! SVD, and its cheap bound, on the generated Jacobians of random states of the built rig and
//! the skew rig; and the J⁻ᵀ that `evaluate_with_inverse` forms for it.

use nalgebra::Matrix6;
use psu6_equations::kernel::condition::{condition_bound, condition_number};
use psu6_model::sample::{random_motion, SplitMix64};

mod common;

use common::bits;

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

/// The generated `evaluate_with_inverse` (and its baseline build).
type EvaluateWithInverse = fn(
    &[f64; 6],
    &[f64; 6],
    &[f64; 6],
    &[f64; 6],
    &[f64; 10],
) -> Result<psu6_equations::SolutionWithInverse, psu6_equations::PoseError>;

/// The bits of every number of a solution.
fn solution_bits(solution: &psu6_equations::Solution) -> Vec<u64> {
    let mut all = [solution.s, solution.s_dot, solution.s_ddot, solution.forces].concat();
    all.extend(solution.jacobian.as_flattened());
    all.push(solution.determinant);
    bits(&all)
}

/// What a comparison reads of `evaluate_with_inverse`: the solution's bits and the inverse's,
/// or the error's text.
type Outcome = Result<(Vec<u64>, Option<Vec<u64>>), String>;

fn outcome(result: &Result<psu6_equations::SolutionWithInverse, psu6_equations::PoseError>) -> Outcome {
    match result {
        Ok((solution, inverse)) => Ok((solution_bits(solution), inverse.map(|m| bits(m.as_flattened())))),
        Err(e) => Err(e.to_string()),
    }
}

/// `evaluate_with_inverse` gives `evaluate`'s solution bit for bit (or its error) and J⁻ᵀ, from
/// which the condition number has the bits of the one computed from J alone; its AVX build
/// gives the baseline's bits. On both rigs, every tenth state outside the workspace.
#[test]
#[allow(clippy::needless_range_loop)] // rows and columns by index
fn the_solve_with_its_inverse_gives_the_solution_and_the_condition_numbers_bits() {
    use psu6_equations::kernel::condition::condition_number_from;
    let rigs: [(common::Generated, EvaluateWithInverse, EvaluateWithInverse); 2] = [
        (common::built(), psu6_equations::evaluate_with_inverse, psu6_equations::evaluate_with_inverse_baseline),
        (common::skew(), common::skew_rig::evaluate_with_inverse, common::skew_rig::evaluate_with_inverse_baseline),
    ];
    for (generated, with_inverse, baseline) in rigs {
        let (platform, mut rng) = (generated.rig.platform.values(), SplitMix64::new(17));
        let (mut inverted, mut failed) = (0, 0);
        for k in 0..2_000 {
            let motion = random_motion(&generated.rig, &mut rng);
            let (mut q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) =
                (motion.q.into(), motion.qd.into(), motion.qdd.into());
            if k % 10 == 0 {
                q[2] += 0.5 * (1.0 + rng.symmetric());
            }
            let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
            let with = with_inverse(&q, &q_dot, &q_ddot, &load, &platform);
            let joint = outcome(&with);
            assert_eq!(joint, outcome(&baseline(&q, &q_dot, &q_ddot, &load, &platform)), "state {k}: the builds");
            let alone = (generated.evaluate)(&q, &q_dot, &q_ddot, &load, &platform);
            let solution_alone = alone.as_ref().map(solution_bits).map_err(|e| e.to_string());
            assert_eq!(joint.map(|(solution, _)| solution), solution_alone, "state {k}");
            let Ok((solution, Some(inverse))) = with else {
                failed += 1;
                continue;
            };
            inverted += 1;
            let j = solution.jacobian;
            for r in 0..6 {
                for c in 0..6 {
                    // Relative to the terms' size: J's columns differ in units (m/m, m/rad).
                    let product: f64 = (0..6).map(|i| j[i][r] * inverse[i][c]).sum();
                    let size: f64 = (0..6).map(|i| (j[i][r] * inverse[i][c]).abs()).sum();
                    let error = (product - f64::from(r == c)).abs();
                    assert!(error <= 1e-12 * size, "state {k}: (Jᵀ·J⁻ᵀ)[{r}][{c}] = {product}");
                }
            }
            let from_inverse = condition_number_from(&j, &inverse).map(f64::to_bits);
            assert_eq!(from_inverse, condition_number(&j).map(f64::to_bits), "state {k}: κ");
        }
        assert!(inverted > 1_600 && failed > 20, "{inverted} inverted, {failed} unreachable");
    }
}

/// On 10,000 random states of each rig, the kernel's extreme singular vectors (its two steps of
/// inverse iteration) against nalgebra's SVD, with σ_max² and σ_min²; and no state without
/// them (the FMU's κ gradient would fall back to an SVD there).
#[test]
fn the_extreme_singular_vectors_are_the_svds_on_both_rigs() {
    use psu6_equations::kernel::condition::{condition_number_with_vectors, Extremes};
    for (name, generated) in [("built", common::built()), ("skew", common::skew())] {
        let mut rng = SplitMix64::new(12);
        let (mut worst_vector, mut worst_square, mut missing) = (0.0f64, 0.0f64, 0);
        for _ in 0..10_000 {
            let motion = random_motion(&generated.rig, &mut rng);
            let j = generated.solve(&motion, &Default::default(), &generated.rig.platform).unwrap().jacobian;
            let svd = nalgebra::SVD::new(Matrix6::from_fn(|r, c| j[r][c]), false, true);
            let (values, v_t) = (svd.singular_values, svd.v_t.unwrap());
            let mut sorted: Vec<f64> = values.iter().copied().collect();
            sorted.sort_by(f64::total_cmp);
            let Some(Extremes { largest: (largest_squared, top), smallest: (smallest_squared, bottom), .. }) =
                condition_number_with_vectors(&j)
            else {
                missing += 1;
                continue;
            };
            for (got, index, squared) in
                [(top, values.imax(), largest_squared), (bottom, values.imin(), smallest_squared)]
            {
                let expected: [f64; 6] = std::array::from_fn(|k| v_t[(index, k)]);
                let sign = (0..6).map(|k| got[k] * expected[k]).sum::<f64>().signum();
                let error = (0..6).map(|k| (got[k] - sign * expected[k]).powi(2)).sum::<f64>().sqrt();
                // A vector's error grows as the gap to the next singular value closes.
                let gap = if index == values.imax() {
                    1.0 - (sorted[4] / sorted[5]).powi(2)
                } else {
                    1.0 - (sorted[0] / sorted[1]).powi(2)
                };
                worst_vector = worst_vector.max(error * gap);
                // As in `compare`, doubled for a square: beyond κ = 1000, σ_min's own rounding.
                let allowance = 2e-12 * (values.max() / values.min() / 1e3).max(1.0);
                worst_square = worst_square.max((squared / values[index].powi(2) - 1.0).abs() / allowance);
            }
        }
        eprintln!("{name}: worst vector error × gap {worst_vector:.2e}, worst σ² {worst_square:.2e} of the allowance, missing {missing}");
        assert_eq!(missing, 0, "{name}");
        assert!(worst_vector < 1e-13, "{name}: {worst_vector:e}");
        assert!(worst_square <= 1.0, "{name}: {worst_square:e}");
    }
}
