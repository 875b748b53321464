//! Symbolic derivatives, substitution and numeric evaluation on a [`Graph`].
//!
//! A partial derivative ∂/∂x and the total time derivative d/dt are both directional
//! derivatives: each symbol gets a tangent (1 for x, 0 otherwise; q̇ for q and q̈ for q̇) and the
//! chain rule carries it through the DAG. Results are memoized per operator, so shared
//! subexpressions are differentiated once.

use std::collections::HashMap;

use crate::expr::{Expr, Graph, Node, Symbol};

/// `(symbol, expression)` pairs keyed by symbol; panics on a pair whose first is not a symbol.
fn by_symbol(graph: &Graph, pairs: impl IntoIterator<Item = (Expr, Expr)>) -> HashMap<Symbol, Expr> {
    pairs.into_iter().map(|(symbol, e)| (graph.as_symbol(symbol).expect("keyed by a symbol"), e)).collect()
}

/// A directional-derivative operator: `seeds[s]` is the derivative of symbol `s`; a symbol
/// without a seed is constant.
pub struct Derivative {
    seeds: HashMap<Symbol, Expr>,
    memo: HashMap<Expr, Expr>,
}

impl Derivative {
    /// ∂/∂`symbol`.
    pub fn partial(graph: &mut Graph, symbol: Expr) -> Derivative {
        let one = graph.one();
        Derivative::with_seeds(graph, [(symbol, one)])
    }

    /// The total derivative with `(symbol, its derivative)` pairs, e.g. (q, q̇) and (q̇, q̈) for d/dt.
    pub fn with_seeds(graph: &Graph, seeds: impl IntoIterator<Item = (Expr, Expr)>) -> Derivative {
        Derivative { seeds: by_symbol(graph, seeds), memo: HashMap::new() }
    }

    /// Takes `derivative` as the derivative of `e` (an identity the chain rule would not find):
    /// everything that reads `e` is differentiated through it.
    pub fn know(&mut self, e: Expr, derivative: Expr) {
        self.memo.insert(e, derivative);
    }

    pub fn apply(&mut self, graph: &mut Graph, e: Expr) -> Expr {
        if let Some(&d) = self.memo.get(&e) {
            return d;
        }
        let d = match graph.node(e) {
            Node::Const(_) => graph.zero(),
            Node::Symbol(s) => match self.seeds.get(&s) {
                Some(&tangent) => tangent,
                None => graph.zero(),
            },
            Node::Add(a, b) => {
                let (da, db) = (self.apply(graph, a), self.apply(graph, b));
                graph.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (self.apply(graph, a), self.apply(graph, b));
                graph.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.apply(graph, a), self.apply(graph, b));
                let (left, right) = (graph.mul(da, b), graph.mul(a, db));
                graph.add(left, right)
            }
            Node::Div(a, b) => {
                // (a/b)' = (a' − (a/b)·b')/b reuses the quotient.
                let (da, db) = (self.apply(graph, a), self.apply(graph, b));
                let quotient_db = graph.mul(e, db);
                let numerator = graph.sub(da, quotient_db);
                graph.div(numerator, b)
            }
            Node::Neg(a) => {
                let da = self.apply(graph, a);
                graph.neg(da)
            }
            Node::Powi(a, n) => {
                let da = self.apply(graph, a);
                let lower = graph.powi(a, n - 1);
                let n = graph.constant(n as f64);
                let scaled = graph.mul(n, lower);
                graph.mul(scaled, da)
            }
            Node::Sqrt(a) => {
                // (√a)' = a'/(2√a) reuses the root.
                let da = self.apply(graph, a);
                let half = graph.constant(0.5);
                let half_da = graph.mul(half, da);
                graph.div(half_da, e)
            }
            Node::Sin(a) => {
                let da = self.apply(graph, a);
                let cos = graph.cos(a);
                graph.mul(cos, da)
            }
            Node::Cos(a) => {
                let da = self.apply(graph, a);
                let sin = graph.sin(a);
                let product = graph.mul(sin, da);
                graph.neg(product)
            }
        };
        self.memo.insert(e, d);
        d
    }
}

/// Replaces symbols by expressions, memoized.
pub struct Substitution {
    map: HashMap<Symbol, Expr>,
    memo: HashMap<Expr, Expr>,
}

impl Substitution {
    pub fn new(graph: &Graph, pairs: impl IntoIterator<Item = (Expr, Expr)>) -> Substitution {
        Substitution { map: by_symbol(graph, pairs), memo: HashMap::new() }
    }

    pub fn apply(&mut self, graph: &mut Graph, e: Expr) -> Expr {
        if let Some(&r) = self.memo.get(&e) {
            return r;
        }
        let r = match graph.node(e) {
            Node::Const(_) => e,
            Node::Symbol(s) => self.map.get(&s).copied().unwrap_or(e),
            node => {
                let substituted = node.map_children(|child| self.apply(graph, child));
                graph.make(substituted)
            }
        };
        self.memo.insert(e, r);
        r
    }
}

/// Evaluates `roots` as the emitted code would, with `value(symbol)` for every input symbol
/// (for tests and checks, not speed); lane constants have their own values.
pub fn evaluate(graph: &Graph, roots: &[Expr], value: impl Fn(Symbol) -> f64) -> Vec<f64> {
    let mut values: HashMap<Expr, f64> = HashMap::new();
    for e in graph.reachable(roots) {
        let leaf = |node: Node| match node {
            Node::Symbol(s) => Some(graph.symbol_value(s).unwrap_or_else(|| value(s))),
            _ => None,
        };
        let v = graph.node(e).compute(|x| values.get(&x).copied(), leaf, true).expect("every operand is evaluated");
        values.insert(e, v);
    }
    roots.iter().map(|r| values[r]).collect()
}

/// ∂f/∂x for every symbol x in `wrt`, by one reverse (adjoint) sweep over the DAG: the cost is
/// a small multiple of f's, however many symbols there are, and the results share f's nodes.
pub fn gradient(graph: &mut Graph, f: Expr, wrt: &[Expr]) -> Vec<Expr> {
    let order = graph.reachable(&[f]);
    // Only nodes that depend on some `wrt` symbol carry an adjoint.
    let mut active: HashMap<Expr, bool> = HashMap::new();
    for &e in &order {
        let node = graph.node(e);
        let depends = wrt.contains(&e) || node.children().any(|c| active[&c]);
        active.insert(e, depends);
    }
    let mut adjoint: HashMap<Expr, Expr> = HashMap::new();
    if active[&f] {
        adjoint.insert(f, graph.one());
    }
    for &e in order.iter().rev() {
        let Some(&a) = adjoint.get(&e) else { continue };
        let mut push = |graph: &mut Graph, child: Expr, contribution: Expr| {
            if active[&child] {
                let sum = match adjoint.get(&child) {
                    Some(&previous) => graph.add(previous, contribution),
                    None => contribution,
                };
                adjoint.insert(child, sum);
            }
        };
        match graph.node(e) {
            Node::Const(_) | Node::Symbol(_) => {}
            Node::Add(x, y) => {
                push(graph, x, a);
                push(graph, y, a);
            }
            Node::Sub(x, y) => {
                push(graph, x, a);
                let minus = graph.neg(a);
                push(graph, y, minus);
            }
            Node::Mul(x, y) => {
                let (dx, dy) = (graph.mul(a, y), graph.mul(a, x));
                push(graph, x, dx);
                push(graph, y, dy);
            }
            Node::Div(x, y) => {
                let scaled = graph.div(a, y);
                push(graph, x, scaled);
                let times_quotient = graph.mul(scaled, e);
                let minus = graph.neg(times_quotient);
                push(graph, y, minus);
            }
            Node::Neg(x) => {
                let minus = graph.neg(a);
                push(graph, x, minus);
            }
            Node::Powi(x, n) => {
                let lower = graph.powi(x, n - 1);
                let n = graph.constant(n as f64);
                let scaled = graph.mul(n, a);
                let d = graph.mul(scaled, lower);
                push(graph, x, d);
            }
            Node::Sqrt(x) => {
                let half = graph.constant(0.5);
                let scaled = graph.mul(half, a);
                let d = graph.div(scaled, e);
                push(graph, x, d);
            }
            Node::Sin(x) => {
                let cos = graph.cos(x);
                let d = graph.mul(a, cos);
                push(graph, x, d);
            }
            Node::Cos(x) => {
                let sin = graph.sin(x);
                let product = graph.mul(a, sin);
                let d = graph.neg(product);
                push(graph, x, d);
            }
        }
    }
    wrt.iter().map(|x| adjoint.get(x).copied().unwrap_or_else(|| graph.zero())).collect()
}
