//! Generated Lagrange forces against the numeric Newton–Euler path, on the same inputs.
//!
//! `cargo bench -p psu6-equations`: criterion's ns per evaluation for each, then one line with the
//! ratio from an interleaved measurement in the same run.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use psu6_model::sample::{random_motion, SplitMix64};
use psu6_model::{Motion, Rig, Wrench};

struct Case {
    motion: Motion,
    q: [f64; 6],
    q_dot: [f64; 6],
    q_ddot: [f64; 6],
    load: [f64; 6],
    /// A deflected state of the elastic model and its sliders' command.
    actual: [f64; 6],
    actual_dot: [f64; 6],
    sliders: psu6_equations::SliderMotion,
}

fn cases() -> (Rig, Vec<Case>) {
    let rig = Rig::from_file(env!("PSU6_BUILT_GEOMETRY")).unwrap();
    let mut rng = SplitMix64::new(42);
    let cases = (0..1024)
        .map(|_| {
            let motion = random_motion(&rig, &mut rng);
            let load = rng.vector6([200.0, 200.0, 200.0, 50.0, 50.0, 50.0]);
            let command =
                psu6_equations::slider_motion(&motion.q.into(), &motion.qd.into(), &motion.qdd.into()).unwrap();
            Case {
                motion,
                q: motion.q.into(),
                q_dot: motion.qd.into(),
                q_ddot: motion.qdd.into(),
                load: load.into(),
                actual: (motion.q + 1e-4 * rng.vector6([1.0; 6])).into(),
                actual_dot: (motion.qd + 1e-2 * rng.vector6([1.0; 6])).into(),
                sliders: command,
            }
        })
        .collect();
    (rig, cases)
}

fn generated(cases: &[Case], params: &[f64; 10]) -> f64 {
    let mut sum = 0.0;
    for c in cases {
        let solution = psu6_equations::evaluate(
            black_box(&c.q),
            black_box(&c.q_dot),
            black_box(&c.q_ddot),
            black_box(&c.load),
            params,
        );
        sum += black_box(solution.unwrap().forces[0]);
    }
    sum
}

/// The spring of the built rig, or steel struts if its geometry has none.
const SPRING: [f64; 2] = match psu6_equations::SPRING_DEFAULT {
    Some(spring) => spring,
    None => [3.45e7, 200.0],
};

fn elastic(cases: &[Case], params: &[f64; 10]) -> f64 {
    let mut sum = 0.0;
    for c in cases {
        let solution = psu6_equations::elastic_evaluate(
            black_box(&c.actual),
            black_box(&c.actual_dot),
            black_box(&c.sliders),
            black_box(&c.load),
            params,
            &SPRING,
        );
        sum += black_box(solution.unwrap().forces[0]);
    }
    sum
}

fn numeric(rig: &Rig, cases: &[Case]) -> f64 {
    let mut sum = 0.0;
    for c in cases {
        let load = Wrench {
            force: [c.load[0], c.load[1], c.load[2]].into(),
            moment: [c.load[3], c.load[4], c.load[5]].into(),
        };
        let forces = rig.slider_forces(&rig.platform, black_box(&c.motion), &load).unwrap();
        sum += black_box(forces[0]);
    }
    sum
}

/// The certified condition number of each case's Jacobian, each call waiting for the last
/// (`j₁₁ + 0·κ`): its latency, as in an FMU step, where nothing else runs beside it.
fn condition_chain(jacobians: &[[[f64; 6]; 6]], vectors: bool) -> f64 {
    use psu6_equations::kernel::condition::{condition_number, condition_number_with_vectors};
    let mut last = 0.0;
    for j in jacobians {
        let mut j = *j;
        j[0][0] += last * 0.0;
        last = if vectors {
            condition_number_with_vectors(black_box(&j)).unwrap().condition
        } else {
            condition_number(black_box(&j)).unwrap()
        };
    }
    last
}

fn bench(c: &mut Criterion) {
    let (rig, cases) = cases();
    let params = psu6_equations::PLATFORM_DEFAULT;
    let n = cases.len() as u64;
    let mut group = c.benchmark_group("slider forces (per 1024 states)");
    group.throughput(criterion::Throughput::Elements(n));
    group.bench_function("generated Lagrange", |b| b.iter(|| generated(&cases, &params)));
    group.bench_function("numeric Newton-Euler", |b| b.iter(|| numeric(&rig, &cases)));
    group.bench_function("generated elastic (q̈, F, N)", |b| b.iter(|| elastic(&cases, &params)));
    group.finish();
    let mut group = c.benchmark_group("generated kinematics (per 1024 states)");
    group.throughput(criterion::Throughput::Elements(n));
    group.bench_function("slider_positions", |b| {
        b.iter(|| cases.iter().map(|c| psu6_equations::slider_positions(black_box(&c.q)).unwrap()[0]).sum::<f64>())
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| cases.iter().map(|c| psu6_equations::jacobian(black_box(&c.q)).unwrap()[0][0]).sum::<f64>())
    });
    let jacobians: Vec<_> = cases.iter().map(|c| psu6_equations::jacobian(&c.q).unwrap()).collect();
    group.bench_function("certified condition number, serialized", |b| b.iter(|| condition_chain(&jacobians, false)));
    group.bench_function("with the singular vectors, serialized", |b| b.iter(|| condition_chain(&jacobians, true)));
    group.finish();
}

/// Interleaved rounds, median per evaluation: both sides see the same machine load.
fn ratio() {
    let (rig, cases) = cases();
    let params = psu6_equations::PLATFORM_DEFAULT;
    let (mut fast, mut slow, mut elastic_times) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..101 {
        let start = Instant::now();
        black_box(generated(&cases, &params));
        fast.push(start.elapsed().as_secs_f64() / cases.len() as f64);
        let start = Instant::now();
        black_box(numeric(&rig, &cases));
        slow.push(start.elapsed().as_secs_f64() / cases.len() as f64);
        let start = Instant::now();
        black_box(elastic(&cases, &params));
        elastic_times.push(start.elapsed().as_secs_f64() / cases.len() as f64);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (fast, slow, elastic) = (median(&mut fast), median(&mut slow), median(&mut elastic_times));
    println!(
        "ratio: generated {:.0} ns, numeric {:.0} ns per evaluation; generated is {:.1}x faster",
        fast * 1e9,
        slow * 1e9,
        slow / fast
    );
    println!(
        "ratio: generated elastic {:.0} ns per evaluation, {:.2}x the rigid evaluate (target at most 2x)",
        elastic * 1e9,
        elastic / fast
    );
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    ratio();
}
