use std::hint::black_box;
fn main() {
    let q = [0.01, 0.02, -0.01, 0.05, 0.03, -0.02];
    let qd = [0.1, 0.0, 0.1, 0.2, 0.1, 0.0];
    let qdd = [1.0, 0.5, 0.0, 1.0, 2.0, 0.0];
    let load = [0.0; 6];
    let p = psu6_equations::PLATFORM_DEFAULT;
    let spring = psu6_equations::SPRING_DEFAULT.unwrap();
    let s = psu6_equations::slider_motion(&q, &qd, &qdd).unwrap();
    let which = std::env::args().nth(1).unwrap();
    for _ in 0..2000 {
        match which.as_str() {
            "acc" => {
                black_box(psu6_equations::elastic_acceleration(black_box(&q), &qd, &s, &load, &p, &spring).unwrap());
            }
            "ev" => {
                black_box(psu6_equations::elastic_evaluate(black_box(&q), &qd, &s, &load, &p, &spring).unwrap());
            }
            _ => {
                black_box(psu6_equations::evaluate(black_box(&q), &qd, &qdd, &load, &p).unwrap());
            }
        }
    }
}
