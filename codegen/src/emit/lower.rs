//! Lowering: DAG nodes to `let`s of straight-line Rust.
//!
//! Every operation becomes one `let` (two paired operations one `Pair` `let`, see
//! [`crate::lanes`]); a function body holds only the nodes its outputs reach, each after its
//! operands.

use std::collections::{HashMap, HashSet};

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use super::guards::Guard;
use crate::expr::{Expr, Graph, Node};
use crate::lanes::{Lane, LanePair, Operand, Pairing, QuadOperand, Quads};

/// A number as a literal token, its sign outside.
pub fn literal(value: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(value.abs());
    if value.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// A function body under construction: the `let`s so far and the name of each emitted node.
///
/// Nodes are emitted on demand, operands first: a node that `pairing` computes in a lane of a
/// two-lane value is emitted as that pair, and read as a scalar only where a scalar needs it.
pub struct Body<'a> {
    graph: &'a Graph,
    pairing: &'a Pairing,
    /// Pairs computed two at a time as quads (`quad`, a value of the generic `Q`, makes their
    /// operands).
    quads: &'a Quads,
    names: &'a HashMap<Expr, Ident>,
    /// Nodes that need both sin and cos of their angle, for one `sin_cos` call.
    sin_and_cos: HashSet<Expr>,
    idents: HashMap<Expr, Ident>,
    pair_idents: HashMap<usize, Ident>,
    quad_idents: HashMap<usize, Ident>,
    splats: HashMap<Expr, Ident>,
    quad_splats: HashMap<Expr, Ident>,
    /// Where to write each stored root as soon as it has a value (see [`Body::store`]).
    places: HashMap<Expr, Vec<TokenStream>>,
    pub tokens: TokenStream,
}

impl<'a> Body<'a> {
    /// The `let`s for everything `roots` need: the inputs read from `sources`, each guard's
    /// values and its check, then the rest; each of `stores` written to its place right after
    /// its value (in a long function, a value held to the end takes a register or a spill).
    pub fn new(
        graph: &'a Graph,
        sources: &HashMap<Expr, TokenStream>,
        (roots, stores): (&[Expr], &[(Expr, TokenStream)]),
        names: &'a HashMap<Expr, Ident>,
        guards: &[Guard],
        (pairing, quads): (&'a Pairing, &'a Quads),
    ) -> Body<'a> {
        let needed = graph.reachable(roots);
        let is_needed = |e: Option<Expr>| e.is_some_and(|e| needed.binary_search(&e).is_ok());
        let sin_and_cos = needed
            .iter()
            .filter_map(|&e| match graph.node(e) {
                Node::Sin(a) if is_needed(graph.find(Node::Cos(a))) => Some(a),
                _ => None,
            })
            .collect();
        let mut body = Body {
            graph,
            pairing,
            quads,
            names,
            sin_and_cos,
            idents: HashMap::new(),
            pair_idents: HashMap::new(),
            quad_idents: HashMap::new(),
            splats: HashMap::new(),
            quad_splats: HashMap::new(),
            places: HashMap::new(),
            tokens: TokenStream::new(),
        };
        for (e, place) in stores {
            body.places.entry(*e).or_default().push(place.clone());
        }
        for &e in &needed {
            if let (true, Node::Symbol(s)) = (graph.is_input(e), graph.node(e)) {
                let ident = format_ident!("{}", graph.symbol_name(s));
                let source = &sources[&e];
                body.tokens.extend(quote!(let #ident = #source;));
                body.store(e, quote!(#ident));
                body.idents.insert(e, ident);
            }
        }
        // Stage by stage: what each guard reads, its check, and at last everything else.
        for guard in guards.iter().filter_map(|g| g.within(&needed)) {
            let values: Vec<Expr> = guard.values.iter().map(|&(_, e)| e).collect();
            for e in graph.reachable(&values) {
                body.ensure(e);
            }
            let check = guard.tokens(&mut body);
            body.tokens.extend(check);
        }
        for e in needed {
            body.ensure(e);
        }
        // Constants, and nodes of a pair (or quad) no consumer picked: the pair writes its
        // lanes' places when it is emitted.
        for (e, _) in stores {
            if let (true, Some(&(pair, _))) = (body.places.contains_key(e), pairing.owner.get(e)) {
                body.pair(pair);
            }
            if body.places.contains_key(e) {
                let value = body.scalar(*e);
                body.store(*e, value);
            }
        }
        body
    }

    /// Writes `value`, the value of `e`, to `e`'s places, once.
    fn store(&mut self, e: Expr, value: TokenStream) {
        for place in self.places.remove(&e).unwrap_or_default() {
            self.tokens.extend(quote!(#place = #value;));
        }
    }

    /// The `let`s for what `roots` need beyond what is emitted already, reading the new inputs
    /// from `sources`: the second stage of a function whose later results read values the
    /// first stage's results gave (the elastic forces read q̈).
    pub fn extend(&mut self, sources: &HashMap<Expr, TokenStream>, roots: &[Expr]) {
        for e in self.graph.reachable(roots) {
            if let (true, Node::Symbol(s), false) =
                (self.graph.is_input(e), self.graph.node(e), self.idents.contains_key(&e))
            {
                let ident = format_ident!("{}", self.graph.symbol_name(s));
                let source = &sources[&e];
                self.tokens.extend(quote!(let #ident = #source;));
                self.idents.insert(e, ident);
            } else {
                self.ensure(e);
            }
        }
    }

    /// Emits `e` (as a scalar, or as the pair that computes it) if it is not emitted yet.
    fn ensure(&mut self, e: Expr) {
        match self.pairing.owner.get(&e) {
            Some(&(pair, _)) => {
                if self.quads.owner.contains_key(&pair) {
                    // A quad's pairs wait for a consumer (or a place), which picks the quad: a
                    // node may be computed in another pair too.
                } else if !self.pairing.pairs[pair].lanes.iter().any(|e| self.pairing.in_several_pairs.contains(e)) {
                    // A node in several pairs waits for a consumer to pick its pair.
                    self.pair(pair);
                }
            }
            None => {
                self.scalar(e);
            }
        }
    }

    /// The token for `e` as a scalar operand: a literal, or the name of a symbol or temporary,
    /// emitting it (or reading it out of its pair) first if needed.
    pub fn scalar(&mut self, e: Expr) -> TokenStream {
        if let Some(value) = self.graph.known_value(e) {
            return literal(value);
        }
        if let Some(ident) = self.idents.get(&e) {
            return quote!(#ident);
        }
        let ident = self.names.get(&e).cloned().unwrap_or_else(|| format_ident!("t{}", e.index()));
        if let Some(&(pair, lane)) = self.pairing.owner.get(&e) {
            let pair = self.pair(pair);
            let read = if lane == 0 { quote!(#pair.low()) } else { quote!(#pair.high()) };
            self.tokens.extend(quote!(let #ident = #read;));
        } else {
            match self.graph.node(e) {
                Node::Sin(a) | Node::Cos(a) if self.sin_and_cos.contains(&a) => return self.sin_cos(e, a),
                _ => {
                    let value = self.value(e);
                    self.tokens.extend(quote!(let #ident = #value;));
                }
            }
        }
        self.store(e, quote!(#ident));
        self.idents.insert(e, ident.clone());
        quote!(#ident)
    }

    /// sin and cos of one angle in one call of the kernel's `sin_cos`.
    fn sin_cos(&mut self, e: Expr, angle: Expr) -> TokenStream {
        let operand = self.scalar(angle);
        let (sin, cos) = (self.graph.find(Node::Sin(angle)), self.graph.find(Node::Cos(angle)));
        let (sin, cos) = (sin.expect("sin is in the graph"), cos.expect("cos is in the graph"));
        let (si, ci) = (format_ident!("sin_{}", sin.index()), format_ident!("cos_{}", cos.index()));
        self.tokens.extend(quote!(let (#si, #ci) = sin_cos(#operand);));
        self.store(sin, quote!(#si));
        self.store(cos, quote!(#ci));
        self.idents.insert(sin, si);
        self.idents.insert(cos, ci);
        let ident = &self.idents[&e];
        quote!(#ident)
    }

    /// The name of pair `id`, emitting it (operands first) if needed: as a half of its quad if
    /// it has one.
    fn pair(&mut self, id: usize) -> Ident {
        if let Some(ident) = self.pair_idents.get(&id) {
            return ident.clone();
        }
        let LanePair { lanes: [a, b], operands } = self.pairing.pairs[id].clone();
        let ident = match (self.names.get(&a), self.names.get(&b)) {
            (Some(x), Some(y)) => format_ident!("{}_{}", x, y),
            _ => format_ident!("p{}_{}", a.index(), b.index()),
        };
        if let Some(&(quad, half)) = self.quads.owner.get(&id) {
            let quad = self.quad(quad);
            // Emitting the quad reads out the pairs with places.
            if let Some(ident) = self.pair_idents.get(&id) {
                return ident.clone();
            }
            let read = if half == 0 { quote!(#quad.low()) } else { quote!(#quad.high()) };
            self.tokens.extend(quote!(let #ident = #read;));
            self.store(a, quote!(#ident.low()));
            self.store(b, quote!(#ident.high()));
            self.pair_idents.insert(id, ident.clone());
            return ident;
        }
        let operands: Vec<TokenStream> = operands
            .into_iter()
            .map(|o| match o {
                Operand::Shared(e) => self.splat(e),
                Operand::Constants(x, y) => {
                    let (x, y) = (literal(x), literal(y));
                    quote!(Pair::new(#x, #y))
                }
                Operand::Inputs(x, y) => {
                    let (x, y) = (self.scalar(x), self.scalar(y));
                    quote!(Pair::new(#x, #y))
                }
                Operand::Pair(child) => {
                    let child = self.pair(child);
                    quote!(#child)
                }
            })
            .collect();
        // Lane 0's operation; its operands may be in the other order for + and ×, which are exact
        // either way.
        let value = written(self.graph.node(a), &operands);
        self.tokens.extend(quote!(let #ident = #value;));
        self.store(a, quote!(#ident.low()));
        self.store(b, quote!(#ident.high()));
        self.pair_idents.insert(id, ident.clone());
        ident
    }

    /// The name of quad `id`, emitting it (operands first) if needed; its pairs' lanes that
    /// have places are written at once.
    fn quad(&mut self, id: usize) -> Ident {
        if let Some(ident) = self.quad_idents.get(&id) {
            return ident.clone();
        }
        let quad = self.quads.quads[id].clone();
        let operands: Vec<TokenStream> = quad
            .operands
            .iter()
            .map(|o| match *o {
                QuadOperand::Quad(child) => {
                    let child = self.quad(child);
                    quote!(#child)
                }
                QuadOperand::Lanes(lanes) => self.quad_lanes(lanes),
            })
            .collect();
        let [low, high] = quad.pairs;
        let ident = format_ident!("q{}_{}", low, high);
        let node = self.graph.node(self.pairing.pairs[low].lanes[0]);
        let value = written(node, &operands);
        self.tokens.extend(quote!(let #ident = #value;));
        self.quad_idents.insert(id, ident.clone());
        for pair in quad.pairs {
            let lanes = self.pairing.pairs[pair].lanes;
            if lanes.iter().any(|e| self.places.contains_key(e)) {
                self.pair(pair);
            }
        }
        ident
    }

    /// Four scalars as a quad: a splat, emitted once, where they are one node.
    fn quad_lanes(&mut self, lanes: [Lane; 4]) -> TokenStream {
        if let [Lane::Node(e), ..] = lanes {
            if lanes.iter().all(|l| *l == Lane::Node(e)) && self.graph.known_value(e).is_none() {
                if let Some(ident) = self.quad_splats.get(&e) {
                    return quote!(#ident);
                }
                let scalar = self.scalar(e);
                let ident = format_ident!("{}_four", scalar.to_string());
                self.tokens.extend(quote!(let #ident = quad.splat(#scalar);));
                self.quad_splats.insert(e, ident.clone());
                return quote!(#ident);
            }
        }
        let values: Vec<TokenStream> = lanes
            .iter()
            .map(|lane| match *lane {
                Lane::Node(e) => self.scalar(e),
                Lane::Constant(value) => literal(value),
            })
            .collect();
        quote!(quad.four([#(#values),*]))
    }

    /// `e` in both lanes, emitted once.
    fn splat(&mut self, e: Expr) -> TokenStream {
        if let Some(value) = self.graph.known_value(e) {
            let value = literal(value);
            return quote!(Pair::splat(#value));
        }
        if let Some(ident) = self.splats.get(&e) {
            return quote!(#ident);
        }
        let scalar = self.scalar(e);
        let ident = format_ident!("{}_both", scalar.to_string());
        self.tokens.extend(quote!(let #ident = Pair::splat(#scalar);));
        self.splats.insert(e, ident.clone());
        quote!(#ident)
    }

    /// The operation of `e` on scalar operands.
    fn value(&mut self, e: Expr) -> TokenStream {
        let node = self.graph.node(e);
        let operands: Vec<TokenStream> = node.children().map(|c| self.scalar(c)).collect();
        written(node, &operands)
    }

    /// `[a, b, …]` of the values as scalars.
    pub fn array(&mut self, values: &[Expr]) -> TokenStream {
        let items: Vec<TokenStream> = values.iter().map(|&e| self.scalar(e)).collect();
        quote!([#(#items),*])
    }
}

/// `node`'s operation written on `operands` (scalars or pairs alike); a power as repeated
/// products, exact and inline, unlike a library power.
fn written(node: Node, operands: &[TokenStream]) -> TokenStream {
    let (a, b) = (&operands[0], operands.get(1));
    match node {
        Node::Const(_) | Node::Symbol(_) => unreachable!("leaves are operands, not operations"),
        Node::Add(..) => quote!(#a + #b),
        Node::Sub(..) => quote!(#a - #b),
        Node::Mul(..) => quote!(#a * #b),
        Node::Div(..) => quote!(#a / #b),
        Node::Neg(_) => quote!(-#a),
        Node::Powi(_, n) => {
            let mut product = a.clone();
            for _ in 1..n.unsigned_abs() {
                product = quote!(#product * #a);
            }
            if n < 0 {
                quote!(1.0 / (#product))
            } else {
                product
            }
        }
        Node::Sqrt(_) => quote!(#a.sqrt()),
        Node::Sin(_) => quote!(#a.sin()),
        Node::Cos(_) => quote!(#a.cos()),
    }
}
