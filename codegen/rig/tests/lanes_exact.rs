//! Chains computed two at a time give the same numbers as one at a time, bit for bit: the same
//! rig emitted without pairing, on states inside and outside the workspace.

use psu6_model::sample::{random_motion, SplitMix64};
use psu6_model::Rig;

#[allow(
    clippy::excessive_precision,
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    clippy::eq_op,
    dead_code
)]
mod one_lane {
    include!(concat!(env!("OUT_DIR"), "/rig_one_lane.rs"));
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn paired_and_one_lane_code_agree_bit_for_bit() {
    let rig = Rig::from_file(psu6_rig::GEOMETRY_SOURCE).unwrap();
    let mut rng = SplitMix64::new(7);
    let params = psu6_rig::PlatformParams::DEFAULT;
    let one_lane_params = one_lane::PlatformParams::DEFAULT;
    let (mut compared, mut failed) = (0, 0);
    for k in 0..10_000 {
        let motion = random_motion(&rig, &mut rng);
        let (mut q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) =
            (motion.q.into(), motion.qd.into(), motion.qdd.into());
        if k % 10 == 0 {
            // Well outside the workspace: unreachable chains must be named alike.
            q[2] += 0.5 * (1.0 + rng.symmetric());
        }
        let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
        let paired = psu6_rig::evaluate(&q, &q_dot, &q_ddot, &load, &params);
        let single = one_lane::evaluate(&q, &q_dot, &q_ddot, &load, &one_lane_params);
        match (paired, single) {
            (Ok(a), Ok(b)) => {
                compared += 1;
                assert_eq!(bits(&a.s), bits(&b.s), "s at state {k}");
                assert_eq!(bits(&a.s_dot), bits(&b.s_dot), "s_dot at state {k}");
                assert_eq!(bits(&a.s_ddot), bits(&b.s_ddot), "s_ddot at state {k}");
                assert_eq!(bits(a.jacobian.as_flattened()), bits(b.jacobian.as_flattened()), "J at state {k}");
                assert_eq!(bits(&a.forces), bits(&b.forces), "forces at state {k}");
            }
            (Err(a), Err(b)) => {
                failed += 1;
                assert_eq!(a.to_string(), b.to_string(), "state {k}");
            }
            (a, b) => panic!("state {k}: paired {a:?}, one lane {b:?}"),
        }
        assert_eq!(
            psu6_rig::slider_positions(&q).map(|s| bits(&s)).map_err(|e| e.to_string()),
            one_lane::slider_positions(&q).map(|s| bits(&s)).map_err(|e| e.to_string()),
            "positions at state {k}"
        );
    }
    assert!(compared > 8_000 && failed > 100, "{compared} valid, {failed} unreachable states");
}
