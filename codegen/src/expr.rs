//! A hash-consed DAG of f64 scalar expressions.
//!
//! Every node is stored once: building the same expression twice gives the same [`Expr`], so
//! common subexpressions are shared by construction. Constructors fold constants and propagate
//! structural zeros and ones, so a geometry with `rail_direction = [1, 0, 0]` never carries its
//! zeros into the emitted code. Children are always older than their parents: index order is a
//! topological order.

use std::collections::HashMap;

/// How deep [`Graph::add`] and [`Graph::sub`] look into their operands' sums for terms that
/// cancel, and how many terms they look at.
const COLLECT_DEPTH: usize = 4;
const COLLECT_TERMS: usize = 12;

/// A node of a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Expr(u32);

impl Expr {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol: an input of the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol(u32);

impl Symbol {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// The bits of a finite f64 (−0 stored as +0).
    Const(u64),
    Symbol(Symbol),
    Add(Expr, Expr),
    Sub(Expr, Expr),
    Mul(Expr, Expr),
    Div(Expr, Expr),
    Neg(Expr),
    Powi(Expr, i32),
    Sqrt(Expr),
    Sin(Expr),
    Cos(Expr),
}

impl Node {
    /// The same operation on the operands `f` maps each one to.
    pub fn map_children(self, mut f: impl FnMut(Expr) -> Expr) -> Node {
        match self {
            Node::Const(_) | Node::Symbol(_) => self,
            Node::Add(a, b) => Node::Add(f(a), f(b)),
            Node::Sub(a, b) => Node::Sub(f(a), f(b)),
            Node::Mul(a, b) => Node::Mul(f(a), f(b)),
            Node::Div(a, b) => Node::Div(f(a), f(b)),
            Node::Neg(a) => Node::Neg(f(a)),
            Node::Powi(a, n) => Node::Powi(f(a), n),
            Node::Sqrt(a) => Node::Sqrt(f(a)),
            Node::Sin(a) => Node::Sin(f(a)),
            Node::Cos(a) => Node::Cos(f(a)),
        }
    }

    /// The operation's value from its operands' values, as the emitted code computes it (a
    /// power as repeated products); a leaf's value comes from `leaf`. None where an operand or
    /// leaf has none, and for sin and cos unless `transcendental` (their library results may
    /// differ between the build machine and the target).
    pub fn compute(
        self,
        operand: impl Fn(Expr) -> Option<f64>,
        leaf: impl Fn(Node) -> Option<f64>,
        transcendental: bool,
    ) -> Option<f64> {
        Some(match self {
            Node::Const(bits) => f64::from_bits(bits),
            Node::Symbol(_) => leaf(self)?,
            Node::Add(a, b) => operand(a)? + operand(b)?,
            Node::Sub(a, b) => operand(a)? - operand(b)?,
            Node::Mul(a, b) => operand(a)? * operand(b)?,
            Node::Div(a, b) => operand(a)? / operand(b)?,
            Node::Neg(a) => -operand(a)?,
            Node::Powi(a, n) => {
                let a = operand(a)?;
                let product = (1..n.unsigned_abs()).fold(a, |p, _| p * a);
                if n < 0 {
                    1.0 / product
                } else {
                    product
                }
            }
            Node::Sqrt(a) => operand(a)?.sqrt(),
            Node::Sin(a) if transcendental => operand(a)?.sin(),
            Node::Cos(a) if transcendental => operand(a)?.cos(),
            Node::Sin(_) | Node::Cos(_) => return None,
        })
    }

    /// The operands, in order.
    pub fn children(&self) -> impl Iterator<Item = Expr> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Symbol(_) => (None, None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => (Some(a), Some(b)),
            Node::Neg(a) | Node::Powi(a, _) | Node::Sqrt(a) | Node::Sin(a) | Node::Cos(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }
}

/// The expression arena.
#[derive(Default)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, Expr>,
    symbol_names: Vec<String>,
    /// Values of the symbols that stand for a known number (see [`Graph::lane_constant`]).
    symbol_values: HashMap<Symbol, f64>,
    /// Per node, its [`Graph::known_value`], found when it is interned.
    known: Vec<Option<f64>>,
}

impl Graph {
    pub fn new() -> Graph {
        Graph::default()
    }

    pub fn node(&self, e: Expr) -> Node {
        self.nodes[e.index()]
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn symbol_name(&self, s: Symbol) -> &str {
        &self.symbol_names[s.index()]
    }

    pub fn symbol_count(&self) -> usize {
        self.symbol_names.len()
    }

    fn intern(&mut self, node: Node) -> Expr {
        if let Some(&e) = self.index.get(&node) {
            return e;
        }
        let e = Expr(u32::try_from(self.nodes.len()).expect("fewer than 2³² nodes"));
        // Children are interned first, so their facts are known; a new symbol is not known
        // (a lane constant's value is set right after).
        let known = node.compute(|c| self.known[c.index()], |_| None, false);
        self.nodes.push(node);
        self.known.push(known);
        self.index.insert(node, e);
        e
    }

    /// `node` built through the folding constructors (what [`Node::map_children`] gives back).
    pub fn make(&mut self, node: Node) -> Expr {
        match node {
            Node::Const(bits) => self.constant(f64::from_bits(bits)),
            Node::Symbol(_) => self.intern(node),
            Node::Add(a, b) => self.add(a, b),
            Node::Sub(a, b) => self.sub(a, b),
            Node::Mul(a, b) => self.mul(a, b),
            Node::Div(a, b) => self.div(a, b),
            Node::Neg(a) => self.neg(a),
            Node::Powi(a, n) => self.powi(a, n),
            Node::Sqrt(a) => self.sqrt(a),
            Node::Sin(a) => self.sin(a),
            Node::Cos(a) => self.cos(a),
        }
    }

    /// A new symbol named `name` (the name is used in emitted code and must be an identifier).
    pub fn symbol(&mut self, name: &str) -> Expr {
        let s = Symbol(self.symbol_names.len() as u32);
        self.symbol_names.push(name.to_string());
        self.intern(Node::Symbol(s))
    }

    /// The node `node`, if the graph has it.
    pub fn find(&self, node: Node) -> Option<Expr> {
        self.index.get(&node).copied()
    }

    /// A known number kept as a symbol, so that expressions with different numbers in this place
    /// keep the same shape (two chains computed side by side); emitted as its literal.
    pub fn lane_constant(&mut self, name: &str, value: f64) -> Expr {
        assert!(value.is_finite(), "constants are finite, got {value}");
        let e = self.symbol(name);
        let s = self.as_symbol(e).expect("a symbol");
        self.symbol_values.insert(s, value);
        self.known[e.index()] = Some(value);
        e
    }

    /// The number a [`Graph::lane_constant`] stands for; None for inputs.
    pub fn symbol_value(&self, s: Symbol) -> Option<f64> {
        self.symbol_values.get(&s).copied()
    }

    /// The number `e` stands for when it is made of constants and lane constants alone, by the
    /// same correctly rounded operations the emitted code would do (no sin or cos, whose
    /// library results may differ between build and target).
    pub fn known_value(&self, e: Expr) -> Option<f64> {
        self.known[e.index()]
    }

    /// Whether `e` is an input: a symbol that is not a lane constant.
    pub fn is_input(&self, e: Expr) -> bool {
        self.as_symbol(e).is_some_and(|s| self.symbol_value(s).is_none())
    }

    pub fn as_symbol(&self, e: Expr) -> Option<Symbol> {
        match self.node(e) {
            Node::Symbol(s) => Some(s),
            _ => None,
        }
    }

    pub fn constant(&mut self, value: f64) -> Expr {
        assert!(value.is_finite(), "constants are finite, got {value}");
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    pub fn as_const(&self, e: Expr) -> Option<f64> {
        match self.node(e) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    pub fn zero(&mut self) -> Expr {
        self.constant(0.0)
    }

    pub fn one(&mut self) -> Expr {
        self.constant(1.0)
    }

    pub fn is_const(&self, e: Expr, value: f64) -> bool {
        self.as_const(e) == Some(value)
    }

    fn negated(&self, e: Expr) -> Option<Expr> {
        match self.node(e) {
            Node::Neg(a) => Some(a),
            _ => None,
        }
    }

    /// a + b; terms of the two sums that cancel or combine are collected first (see
    /// [`Graph::collected`]).
    pub fn add(&mut self, a: Expr, b: Expr) -> Expr {
        match self.collected(a, b, 1.0) {
            Some(sum) => sum,
            None => self.add_folded(a, b),
        }
    }

    /// a − b, terms collected as in [`Graph::add`].
    pub fn sub(&mut self, a: Expr, b: Expr) -> Expr {
        match self.collected(a, b, -1.0) {
            Some(difference) => difference,
            None => self.sub_folded(a, b),
        }
    }

    /// a ± b (`sign` ±1) rebuilt from its terms when two of them are the same expression (they
    /// cancel, as w_x² − (w_x² + w_y²), or combine); None when nothing collects, so that the
    /// sum keeps the shape it was built in. Sums are flattened a few levels deep and up to a
    /// few terms, which bounds the work per node.
    fn collected(&mut self, a: Expr, b: Expr, sign: f64) -> Option<Expr> {
        if self.as_const(a).is_some() && self.as_const(b).is_some() {
            return None;
        }
        let mut terms = Vec::new();
        if !self.linear_terms(a, 1.0, COLLECT_DEPTH, &mut terms)
            || !self.linear_terms(b, sign, COLLECT_DEPTH, &mut terms)
        {
            return None;
        }
        terms.sort_by_key(|&(e, _)| e);
        let before = terms.len();
        terms.dedup_by(|(e, c), (kept, total)| {
            let same = e == kept;
            if same {
                *total += *c;
            }
            same
        });
        if terms.len() == before {
            return None;
        }
        let zero = self.zero();
        Some(terms.into_iter().filter(|&(_, c)| c != 0.0).fold(zero, |sum, (e, c)| {
            // The magnitude times the term, added or subtracted by the sign.
            let term = if c.abs() == 1.0 {
                e
            } else {
                let magnitude = self.constant(c.abs());
                self.mul(magnitude, e)
            };
            if c < 0.0 {
                self.sub_folded(sum, term)
            } else {
                self.add_folded(sum, term)
            }
        }))
    }

    /// Pushes `e`'s terms, each times `coefficient`: through sums, differences, negations and
    /// products with a constant, `depth` levels down; false past [`COLLECT_TERMS`] terms.
    fn linear_terms(&self, e: Expr, coefficient: f64, depth: usize, terms: &mut Vec<(Expr, f64)>) -> bool {
        if terms.len() >= COLLECT_TERMS {
            return false;
        }
        match self.node(e) {
            Node::Add(x, y) if depth > 0 => {
                self.linear_terms(x, coefficient, depth - 1, terms)
                    && self.linear_terms(y, coefficient, depth - 1, terms)
            }
            Node::Sub(x, y) if depth > 0 => {
                self.linear_terms(x, coefficient, depth - 1, terms)
                    && self.linear_terms(y, -coefficient, depth - 1, terms)
            }
            Node::Neg(x) if depth > 0 => self.linear_terms(x, -coefficient, depth - 1, terms),
            Node::Mul(k, x) if self.as_const(k).is_some() => {
                terms.push((x, coefficient * self.as_const(k).unwrap()));
                true
            }
            Node::Const(bits) if f64::from_bits(bits) == 0.0 => true,
            _ => {
                terms.push((e, coefficient));
                true
            }
        }
    }

    /// a + b with constants folded and structural zeros dropped, terms not collected.
    fn add_folded(&mut self, a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x + y);
        }
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if a == b {
            let two = self.constant(2.0);
            return self.mul(two, a);
        }
        match (self.negated(a), self.negated(b)) {
            (Some(x), Some(y)) => {
                let sum = self.add(x, y);
                self.neg(sum)
            }
            (Some(x), None) => self.sub(b, x),
            (None, Some(y)) => self.sub(a, y),
            (None, None) => self.intern(Node::Add(a.min(b), a.max(b))),
        }
    }

    /// a − b with constants folded and structural zeros dropped, terms not collected.
    fn sub_folded(&mut self, a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x - y);
        }
        if a == b {
            return self.zero();
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return self.neg(b);
        }
        if let Some(y) = self.negated(b) {
            return self.add(a, y);
        }
        if let Some(x) = self.negated(a) {
            let sum = self.add(x, b);
            return self.neg(sum);
        }
        self.intern(Node::Sub(a, b))
    }

    pub fn neg(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(bits) => self.constant(-f64::from_bits(bits)),
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            Node::Mul(x, y) if self.as_const(x).is_some() => {
                let c = self.constant(-self.as_const(x).unwrap());
                self.mul(c, y)
            }
            _ => self.intern(Node::Neg(a)),
        }
    }

    pub fn mul(&mut self, a: Expr, b: Expr) -> Expr {
        let (a, b) = if self.as_const(b).is_some() { (b, a) } else { (a, b) };
        if let Some(x) = self.as_const(a) {
            if let Some(y) = self.as_const(b) {
                return self.constant(x * y);
            }
            if x == 0.0 {
                return a;
            }
            if x == 1.0 {
                return b;
            }
            if x == -1.0 {
                return self.neg(b);
            }
            match self.node(b) {
                // c1·(c2·y) = (c1·c2)·y keeps one constant per product.
                Node::Mul(inner, y) if self.as_const(inner).is_some() => {
                    let c = self.constant(x * self.as_const(inner).unwrap());
                    return self.mul(c, y);
                }
                Node::Neg(y) => {
                    let c = self.constant(-x);
                    return self.mul(c, y);
                }
                _ => return self.intern(Node::Mul(a, b)),
            }
        }
        match (self.negated(a), self.negated(b)) {
            (Some(x), Some(y)) => return self.mul(x, y),
            (Some(x), None) => {
                let p = self.mul(x, b);
                return self.neg(p);
            }
            (None, Some(y)) => {
                let p = self.mul(a, y);
                return self.neg(p);
            }
            (None, None) => {}
        }
        if a == b {
            return self.powi(a, 2);
        }
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    pub fn div(&mut self, a: Expr, b: Expr) -> Expr {
        if let Some(y) = self.as_const(b) {
            assert!(y != 0.0, "division by the constant zero");
            // A product is cheaper than a division; the reciprocal differs by at most an ulp.
            let reciprocal = self.constant(1.0 / y);
            return self.mul(reciprocal, a);
        }
        if self.is_const(a, 0.0) {
            return a;
        }
        if a == b {
            return self.one();
        }
        if let Some(x) = self.negated(a) {
            let q = self.div(x, b);
            return self.neg(q);
        }
        // One division per distinct denominator: a/b = a·(1/b), the reciprocal shared.
        let reciprocal = if self.is_const(a, 1.0) {
            self.intern(Node::Div(a, b))
        } else {
            let one = self.one();
            self.intern(Node::Div(one, b))
        };
        if self.is_const(a, 1.0) {
            reciprocal
        } else {
            self.mul(a, reciprocal)
        }
    }

    pub fn powi(&mut self, a: Expr, n: i32) -> Expr {
        match n {
            0 => return self.one(),
            1 => return a,
            -1 => {
                let one = self.one();
                return self.div(one, a);
            }
            _ => {}
        }
        if let Some(x) = self.as_const(a) {
            return self.constant(x.powi(n));
        }
        if let Some(x) = self.negated(a) {
            let p = self.powi(x, n);
            return if n % 2 == 0 { p } else { self.neg(p) };
        }
        self.intern(Node::Powi(a, n))
    }

    pub fn sqrt(&mut self, a: Expr) -> Expr {
        match self.as_const(a) {
            Some(x) => self.constant(x.sqrt()),
            None => self.intern(Node::Sqrt(a)),
        }
    }

    pub fn sin(&mut self, a: Expr) -> Expr {
        match self.as_const(a) {
            Some(x) => self.constant(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    pub fn cos(&mut self, a: Expr) -> Expr {
        match self.as_const(a) {
            Some(x) => self.constant(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// Σ terms (0 for none).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = Expr>) -> Expr {
        let zero = self.zero();
        terms.into_iter().fold(zero, |acc, t| self.add(acc, t))
    }

    /// Every node that `roots` depend on, themselves included, in topological (index) order.
    pub fn reachable(&self, roots: &[Expr]) -> Vec<Expr> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Expr> = roots.to_vec();
        while let Some(e) = stack.pop() {
            if std::mem::replace(&mut seen[e.index()], true) {
                continue;
            }
            stack.extend(self.node(e).children());
        }
        (0..self.nodes.len()).filter(|&i| seen[i]).map(|i| Expr(i as u32)).collect()
    }
}
