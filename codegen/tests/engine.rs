//! The symbolic engine: sharing, folding, and derivatives against finite differences.

use psu6_codegen::calculus::{evaluate, gradient, Derivative, Substitution};
use psu6_codegen::expr::{Expr, Graph, Node};

/// f(x, y) = sin(x)·√(y² + 1)/(x + 3) + cos(x·y)³ − y/x
fn sample(g: &mut Graph, x: Expr, y: Expr) -> Expr {
    let one = g.one();
    let three = g.constant(3.0);
    let y2 = g.powi(y, 2);
    let under = g.add(y2, one);
    let root = g.sqrt(under);
    let sin = g.sin(x);
    let numerator = g.mul(sin, root);
    let shifted = g.add(x, three);
    let first = g.div(numerator, shifted);
    let xy = g.mul(x, y);
    let cos = g.cos(xy);
    let cubed = g.powi(cos, 3);
    let ratio = g.div(y, x);
    let sum = g.add(first, cubed);
    g.sub(sum, ratio)
}

fn eval2(g: &Graph, e: Expr, x: f64, y: f64) -> f64 {
    evaluate(g, &[e], |s| if s.index() == 0 { x } else { y })[0]
}

#[test]
fn equal_expressions_are_one_node() {
    let mut g = Graph::new();
    let (x, y) = (g.symbol("x"), g.symbol("y"));
    let a = sample(&mut g, x, y);
    let nodes = g.len();
    let b = sample(&mut g, x, y);
    assert_eq!(a, b);
    assert_eq!(g.len(), nodes, "building it again adds nothing");
    assert_eq!(g.mul(x, y), g.mul(y, x));
    assert_eq!(g.add(x, y), g.add(y, x));
}

#[test]
fn constants_fold_and_structural_zeros_vanish() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let (two, three, zero, one) = (g.constant(2.0), g.constant(3.0), g.zero(), g.one());
    let sum = g.add(two, three);
    assert_eq!(g.as_const(sum), Some(5.0));
    let product = g.mul(two, three);
    assert_eq!(g.as_const(product), Some(6.0));
    assert_eq!(g.mul(x, zero), zero);
    assert_eq!(g.add(x, zero), x);
    assert_eq!(g.mul(one, x), x);
    assert_eq!(g.sub(x, x), zero);
    let minus_x = g.neg(x);
    assert_eq!(g.neg(minus_x), x);
    // c1·(c2·x) keeps one constant.
    let inner = g.mul(two, x);
    let outer = g.mul(three, inner);
    let six = g.constant(6.0);
    assert_eq!(g.node(outer), Node::Mul(six, x));
    // x/2 is a product with 0.5, no division.
    let half = g.div(x, two);
    let point_five = g.constant(0.5);
    assert_eq!(g.node(half), Node::Mul(point_five, x));
}

#[test]
fn a_derivative_of_what_does_not_depend_is_the_zero_constant() {
    let mut g = Graph::new();
    let (x, y) = (g.symbol("x"), g.symbol("y"));
    let seven = g.constant(7.0);
    let sin = g.sin(y);
    let f = g.mul(seven, sin);
    let d = Derivative::partial(&mut g, x).apply(&mut g, f);
    assert_eq!(g.as_const(d), Some(0.0));
}

#[test]
fn partials_and_gradient_match_central_differences() {
    let mut g = Graph::new();
    let (x, y) = (g.symbol("x"), g.symbol("y"));
    let f = sample(&mut g, x, y);
    let dx = Derivative::partial(&mut g, x).apply(&mut g, f);
    let dy = Derivative::partial(&mut g, y).apply(&mut g, f);
    let grad = gradient(&mut g, f, &[x, y]);
    let h = 1e-6;
    for &(px, py) in &[(0.7, -0.3), (1.9, 2.2), (-2.5, 0.4)] {
        let fd_x = (eval2(&g, f, px + h, py) - eval2(&g, f, px - h, py)) / (2.0 * h);
        let fd_y = (eval2(&g, f, px, py + h) - eval2(&g, f, px, py - h)) / (2.0 * h);
        for (symbolic, reverse, fd) in [(dx, grad[0], fd_x), (dy, grad[1], fd_y)] {
            let (s, r) = (eval2(&g, symbolic, px, py), eval2(&g, reverse, px, py));
            assert!((s - fd).abs() < 1e-7 * fd.abs().max(1.0), "forward {s} vs differences {fd}");
            assert!((r - s).abs() < 1e-13 * s.abs().max(1.0), "reverse {r} vs forward {s}");
        }
    }
}

#[test]
fn the_time_derivative_follows_a_path() {
    // x(t) = sin t, y(t) = t²: d/dt f(x, y) with seeds x → ẋ, y → ẏ, then ẋ → ẍ for the second.
    let mut g = Graph::new();
    let (x, y, xd, yd, xdd, ydd) =
        (g.symbol("x"), g.symbol("y"), g.symbol("xd"), g.symbol("yd"), g.symbol("xdd"), g.symbol("ydd"));
    let f = sample(&mut g, x, y);
    let mut d_dt = Derivative::with_seeds(&g, [(x, xd), (y, yd), (xd, xdd), (yd, ydd)]);
    let rate = d_dt.apply(&mut g, f);
    let acceleration = d_dt.apply(&mut g, rate);
    let at = |g: &Graph, e: Expr, t: f64| {
        let values = [t.sin(), t * t, t.cos(), 2.0 * t, -t.sin(), 2.0];
        evaluate(g, &[e], |s| values[s.index()])[0]
    };
    let h = 1e-4;
    for t in [0.4, 1.1, 1.7] {
        let fd1 = (at(&g, f, t + h) - at(&g, f, t - h)) / (2.0 * h);
        let fd2 = (at(&g, f, t + h) - 2.0 * at(&g, f, t) + at(&g, f, t - h)) / (h * h);
        assert!((at(&g, rate, t) - fd1).abs() < 1e-7 * fd1.abs().max(1.0));
        assert!((at(&g, acceleration, t) - fd2).abs() < 1e-5 * fd2.abs().max(1.0));
    }
}

#[test]
fn substitution_replaces_symbols_by_expressions() {
    let mut g = Graph::new();
    let (x, y, z) = (g.symbol("x"), g.symbol("y"), g.symbol("z"));
    let f = sample(&mut g, x, y);
    let z2 = g.powi(z, 2);
    let bound = Substitution::new(&g, [(y, z2)]).apply(&mut g, f);
    let got = evaluate(&g, &[bound], |s| [0.8, f64::NAN, 1.3][s.index()])[0];
    let want = eval2(&g, f, 0.8, 1.3 * 1.3);
    assert!((got - want).abs() < 1e-15 * want.abs(), "{got} vs {want}");
}

#[test]
fn lane_constants_keep_their_place_but_evaluate_to_their_numbers() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let (c, d) = (g.lane_constant("c", 0.25), g.lane_constant("d", 0.25));
    assert_ne!(c, d, "two lane constants of equal value stay two places");
    assert!(!g.is_input(c) && g.is_input(x));
    let cx = g.mul(c, x);
    let e = g.add(cx, d);
    assert_eq!(evaluate(&g, &[e], |_| 2.0)[0], 0.75);
    // Not an input: no derivative, and no finiteness check in emitted code.
    let dc = Derivative::partial(&mut g, x).apply(&mut g, c);
    assert!(g.is_const(dc, 0.0));
    let dx = Derivative::partial(&mut g, x).apply(&mut g, e);
    assert_eq!(dx, c);
}

#[test]
fn known_values_fold_exactly_and_stop_at_inputs_and_trigonometry() {
    let mut g = Graph::new();
    let x = g.symbol("x");
    let (c, three) = (g.lane_constant("c", 0.1), g.constant(3.0));
    let product = g.mul(c, three);
    let root = g.sqrt(product);
    let inverse_square = g.powi(root, -2);
    assert_eq!(g.known_value(product), Some(0.1 * 3.0));
    assert_eq!(g.known_value(root), Some((0.1f64 * 3.0).sqrt()));
    let r = (0.1f64 * 3.0).sqrt();
    assert_eq!(g.known_value(inverse_square), Some(1.0 / (r * r)));
    let with_input = g.add(product, x);
    assert_eq!(g.known_value(with_input), None);
    let sine = g.sin(c);
    assert_eq!(g.known_value(sine), None);
}

#[test]
fn terms_that_cancel_or_combine_are_collected() {
    let mut g = Graph::new();
    let (x, y, z) = (g.symbol("x"), g.symbol("y"), g.symbol("z"));
    // x² − (x² + y² + z²) = −(y² + z²): x is no longer reached.
    let (x2, y2, z2) = (g.powi(x, 2), g.powi(y, 2), g.powi(z, 2));
    let partial = g.add(x2, y2);
    let norm = g.add(partial, z2);
    let difference = g.sub(x2, norm);
    assert!(!g.reachable(&[difference]).contains(&x));
    let (a, b) = (2.0, -0.5);
    let value = |s: psu6_codegen::expr::Symbol| [a, b, 3.0][s.index()];
    assert_eq!(evaluate(&g, &[difference], value)[0], -(b * b + 9.0));
    // 3y − (x + 5y) = −x − 2y, with the coefficients' signs kept.
    let (three, five) = (g.constant(3.0), g.constant(5.0));
    let (three_y, five_y) = (g.mul(three, y), g.mul(five, y));
    let sum = g.add(x, five_y);
    let combined = g.sub(three_y, sum);
    assert_eq!(evaluate(&g, &[combined], value)[0], -a - 2.0 * b);
    assert!(g.reachable(&[combined]).len() <= 6, "−(x + 2y): x, y, 2, 2y, the sum and its negation");
}
