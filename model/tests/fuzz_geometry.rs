//! Mutated geometry files (seeded, reproducible): loading never panics, never takes long,
//! and fails with one bounded, one-line message naming the file; a file that loads gives a rig
//! whose home kinematics, Jacobian condition and mobility can be computed without a panic.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use nalgebra::Vector6;
use psu6_model::sample::{mutated_geometry, SplitMix64};
use psu6_model::Rig;

const CASES: usize = 3000;

#[test]
fn mutated_geometry_files_load_or_fail_clearly() {
    let mut rng = SplitMix64::new(2026);
    let (mut loaded, mut rejected) = (0, 0);
    for case in 0..CASES {
        let text = mutated_geometry(&mut rng);
        let start = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            Rig::from_toml_str(&text, "mutated.toml").map(|rig| {
                let home = Vector6::zeros();
                let condition = rig.jacobian(&home).map(|j| psu6_model::kinematics::condition_number(&j));
                let mobility = psu6_model::mobility::numeric_mobility(&rig, &home);
                (condition.is_ok(), mobility.is_ok())
            })
        }));
        let elapsed = start.elapsed();
        let result = outcome.unwrap_or_else(|_| panic!("case {case} panicked on:\n{}", &text[..text.len().min(2000)]));
        assert!(elapsed < Duration::from_secs(2), "case {case} took {elapsed:?}");
        match result {
            Ok(_) => loaded += 1,
            Err(error) => {
                rejected += 1;
                let message = error.to_string();
                assert!(message.starts_with("mutated.toml: "), "case {case}: {message}");
                assert!(
                    message.len() <= 600 && !message.contains('\n'),
                    "case {case}: {} bytes: {message:.200}",
                    message.len()
                );
            }
        }
    }
    println!("{CASES} mutated geometry files: {loaded} loaded, {rejected} rejected with a message");
    assert!(loaded > 100 && rejected > 1000, "the mutations cover both ({loaded} loaded, {rejected} rejected)");
}
