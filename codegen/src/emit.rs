//! Emission: the equations as straight-line Rust, built with `quote!` and printed once by
//! prettyplease.
//!
//! Every operation of the DAG becomes one `let` (two paired operations one `Pair` `let`, see
//! [`crate::lanes`]); a function holds only the nodes its outputs reach, each after its
//! operands. Guards follow the values they test, so an unreachable pose or a strut
//! perpendicular to its rail returns an error naming the chain before any result is used.

use std::collections::{HashMap, HashSet};

use proc_macro2::{Ident, Literal, TokenStream};
use psu6_model::Rig;
use quote::{format_ident, quote};

use crate::expr::{Expr, Graph, Node};
use crate::lagrange::{Equations, PLATFORM_PARAMS, POSE};
use crate::lanes::{LanePair, Operand, Pairing};

/// A test on one value per chain, emitted as one branch once all six values are known, so the
/// body stays one basic block for the scheduler; the cold path names the first failing chain.
#[derive(Clone)]
struct Guard {
    /// `(chain, value)` in chain order.
    values: Vec<(u8, Expr)>,
    kind: GuardKind,
}

#[derive(Clone, Copy)]
enum GuardKind {
    /// `discriminant >= 0`, else the chain is unreachable.
    Reach,
    /// `root > epsilon`, else the strut is perpendicular to the rail of the chain.
    Transversal { epsilon: f64 },
}

impl Guard {
    fn tokens(&self, body: &mut Body) -> TokenStream {
        let passes: Vec<TokenStream> = self
            .values
            .iter()
            .map(|&(_, e)| {
                let operand = body.scalar(e);
                match self.kind {
                    GuardKind::Reach => quote!((#operand >= 0.0)),
                    GuardKind::Transversal { epsilon } => {
                        let epsilon = literal(epsilon);
                        quote!((#operand > #epsilon))
                    }
                }
            })
            .collect();
        let chains: Vec<u8> = self.values.iter().map(|&(c, _)| c).collect();
        let (last, first) = chains.split_last().expect("a guard tests at least one chain");
        let first_passes = &passes[..passes.len() - 1];
        let error = match self.kind {
            GuardKind::Reach => quote!(PoseError::Unreachable { chain }),
            GuardKind::Transversal { .. } => quote!(PoseError::Singular { chain }),
        };
        quote! {
            if !(#(#passes)&*) {
                let chain = #(if !#first_passes { #first } else)* { #last };
                return Err(#error);
            }
        }
    }
}

fn literal(value: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(value.abs());
    if value.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// How each symbol is read in a function body.
fn symbol_sources(eq: &Equations) -> HashMap<Expr, TokenStream> {
    let mut sources = HashMap::new();
    let inputs = &eq.inputs;
    for k in 0..6 {
        let index = Literal::usize_unsuffixed(k);
        sources.insert(inputs.q[k], quote!(q[#index]));
        sources.insert(inputs.q_dot[k], quote!(q_dot[#index]));
        sources.insert(inputs.q_ddot[k], quote!(q_ddot[#index]));
        sources.insert(inputs.load[k], quote!(load[#index]));
    }
    for (k, name) in PLATFORM_PARAMS.iter().enumerate() {
        let field = format_ident!("{}", name);
        sources.insert(inputs.platform[k], quote!(platform.#field));
    }
    sources
}

/// A function body under construction: the `let`s so far and the name of each emitted node.
///
/// Nodes are emitted on demand, operands first: a node that `pairing` computes in a lane of a
/// two-lane value is emitted as that pair, and read as a scalar only where a scalar needs it.
struct Body<'a> {
    graph: &'a Graph,
    pairing: &'a Pairing,
    names: &'a HashMap<Expr, Ident>,
    /// Nodes that need both sin and cos of their angle, for one `sin_cos` call.
    sin_and_cos: HashSet<Expr>,
    idents: HashMap<Expr, Ident>,
    pair_idents: HashMap<usize, Ident>,
    splats: HashMap<Expr, Ident>,
    tokens: TokenStream,
}

impl<'a> Body<'a> {
    /// The `let`s for everything `roots` need: each guard's values and its check, then the rest.
    fn new(
        graph: &'a Graph,
        sources: &HashMap<Expr, TokenStream>,
        roots: &[Expr],
        names: &'a HashMap<Expr, Ident>,
        guards: &[Guard],
        pairing: &'a Pairing,
    ) -> Body<'a> {
        let needed = graph.reachable(roots);
        let guards: Vec<Guard> = guards
            .iter()
            .map(|g| Guard {
                values: g.values.iter().copied().filter(|(_, e)| needed.binary_search(e).is_ok()).collect(),
                kind: g.kind,
            })
            .filter(|g| !g.values.is_empty())
            .collect();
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
            names,
            sin_and_cos,
            idents: HashMap::new(),
            pair_idents: HashMap::new(),
            splats: HashMap::new(),
            tokens: TokenStream::new(),
        };
        for &e in &needed {
            if let (true, Node::Symbol(s)) = (graph.is_input(e), graph.node(e)) {
                let ident = format_ident!("{}", graph.symbol_name(s));
                let source = &sources[&e];
                body.tokens.extend(quote!(let #ident = #source;));
                body.idents.insert(e, ident);
            }
        }
        // Stage by stage: what each guard reads, its check, and at last everything else.
        for guard in &guards {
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
        body
    }

    /// Emits `e` (as a scalar, or as the pair that computes it) if it is not emitted yet.
    fn ensure(&mut self, e: Expr) {
        match self.pairing.owner.get(&e) {
            Some(&(pair, _)) => {
                self.pair(pair);
            }
            None => {
                self.scalar(e);
            }
        }
    }

    /// The token for `e` as a scalar operand: a literal, or the name of a symbol or temporary,
    /// emitting it (or reading it out of its pair) first if needed.
    fn scalar(&mut self, e: Expr) -> TokenStream {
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
        self.idents.insert(e, ident.clone());
        quote!(#ident)
    }

    /// sin and cos of one angle in one `sin_cos` call.
    fn sin_cos(&mut self, e: Expr, angle: Expr) -> TokenStream {
        let operand = self.scalar(angle);
        let (sin, cos) = (self.graph.find(Node::Sin(angle)), self.graph.find(Node::Cos(angle)));
        let (sin, cos) = (sin.expect("sin is in the graph"), cos.expect("cos is in the graph"));
        let (si, ci) = (format_ident!("sin_{}", sin.index()), format_ident!("cos_{}", cos.index()));
        self.tokens.extend(quote!(let (#si, #ci) = #operand.sin_cos();));
        self.idents.insert(sin, si);
        self.idents.insert(cos, ci);
        let ident = &self.idents[&e];
        quote!(#ident)
    }

    /// The name of pair `id`, emitting it (operands first) if needed.
    fn pair(&mut self, id: usize) -> Ident {
        if let Some(ident) = self.pair_idents.get(&id) {
            return ident.clone();
        }
        let LanePair { lanes: [a, b], operands } = self.pairing.pairs[id].clone();
        let ident = match (self.names.get(&a), self.names.get(&b)) {
            (Some(x), Some(y)) => format_ident!("{}_{}", x, y),
            _ => format_ident!("p{}_{}", a.index(), b.index()),
        };
        let operands: Vec<TokenStream> = operands
            .into_iter()
            .map(|o| match o {
                Operand::Shared(e) => self.splat(e),
                Operand::Constants(x, y) => {
                    let (x, y) = (literal(x), literal(y));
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
        self.pair_idents.insert(id, ident.clone());
        ident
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

    fn array(&mut self, values: &[Expr]) -> TokenStream {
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

const LOAD_LABELS: [&str; 6] = ["load_Fx", "load_Fy", "load_Fz", "load_Mx", "load_My", "load_Mz"];

/// Names of the inputs as users know them, for `PoseError::NonFinite`.
fn input_labels(eq: &Equations) -> HashMap<Expr, String> {
    let inputs = &eq.inputs;
    let mut labels = HashMap::new();
    for k in 0..6 {
        labels.insert(inputs.q[k], POSE[k].to_string());
        labels.insert(inputs.q_dot[k], format!("{}_dot", POSE[k]));
        labels.insert(inputs.q_ddot[k], format!("{}_ddot", POSE[k]));
        labels.insert(inputs.load[k], LOAD_LABELS[k].to_string());
    }
    // As the FMU names them: platform_mass, platform_com_x, …, platform_Ixx, ….
    for (k, name) in PLATFORM_PARAMS.iter().enumerate() {
        let name = match name.strip_prefix('i') {
            Some(axes) => format!("I{axes}"),
            None => name.to_string(),
        };
        labels.insert(inputs.platform[k], format!("platform_{name}"));
    }
    labels
}

/// One emitted function: what it reads and the roots it returns.
struct FunctionSpec {
    signature: TokenStream,
    doc: &'static str,
    roots: Vec<Expr>,
}

struct Emitter<'a> {
    eq: &'a Equations,
    sources: HashMap<Expr, TokenStream>,
    labels: HashMap<Expr, String>,
    names: HashMap<Expr, Ident>,
    guards: Vec<Guard>,
    pairing: &'a Pairing,
}

impl Emitter<'_> {
    /// The finiteness check of every input the roots read: one branch on the hot path.
    fn finiteness_check(&self, roots: &[Expr]) -> TokenStream {
        let graph = &self.eq.graph;
        let symbols: Vec<Expr> = graph.reachable(roots).into_iter().filter(|&e| graph.is_input(e)).collect();
        let reads: Vec<TokenStream> = symbols.iter().map(|e| self.sources[e].clone()).collect();
        let labels: Vec<&String> = symbols.iter().map(|e| &self.labels[e]).collect();
        let (last_label, first_labels) = labels.split_last().expect("every function reads an input");
        let (last_read, first_reads) = reads.split_last().expect("every function reads an input");
        // The sum of finite values is finite or overflows to ±∞; a non-finite value makes it ±∞
        // or NaN. So sum − sum ≠ 0 catches every non-finite input with one compare (and, rarely,
        // an overflowing sum, which the cold path lets through).
        let probe = balanced(&reads, &|a, b, single| if single { quote!(#a + #b) } else { quote!(#a + (#b)) });
        quote! {
            let finite_probe = #probe;
            if finite_probe - finite_probe != 0.0 {
                let variable = #(if !#first_reads.is_finite() { Some(#first_labels) } else)*
                    if !#last_read.is_finite() { Some(#last_label) } else { None };
                if let Some(variable) = variable {
                    return Err(PoseError::NonFinite { variable });
                }
            }
        }
    }

    fn function(&self, spec: &FunctionSpec, tail: impl FnOnce(&mut Body) -> TokenStream) -> TokenStream {
        let mut body = Body::new(&self.eq.graph, &self.sources, &spec.roots, &self.names, &self.guards, self.pairing);
        let check = self.finiteness_check(&spec.roots);
        let tail = tail(&mut body);
        let lets = &body.tokens;
        let signature = &spec.signature;
        let doc = spec.doc;
        quote! {
            #[doc = #doc]
            pub #signature {
                #check
                #lets
                #tail
            }
        }
    }
}

fn named(names: &mut HashMap<Expr, Ident>, graph: &Graph, e: Expr, name: Ident) {
    if graph.as_const(e).is_none() && graph.as_symbol(e).is_none() {
        names.entry(e).or_insert(name);
    }
}

/// Generates the module text for `rig`, computing `pairing`'s pairs two at a time; `source`
/// names the geometry file in the header.
pub fn emit(rig: &Rig, eq: &Equations, pairing: &Pairing, source: &str) -> String {
    let graph = &eq.graph;
    let mut names = HashMap::new();
    for (i, c) in eq.chains.iter().enumerate() {
        let n = i + 1;
        named(&mut names, graph, c.discriminant, format_ident!("discriminant_{n}"));
        named(&mut names, graph, c.root, format_ident!("root_{n}"));
        named(&mut names, graph, c.s, format_ident!("s_{n}"));
        named(&mut names, graph, c.s_dot, format_ident!("s_dot_{n}"));
        named(&mut names, graph, c.s_ddot, format_ident!("s_ddot_{n}"));
        for (j, &e) in c.jacobian_row.iter().enumerate() {
            named(&mut names, graph, e, format_ident!("jacobian_{n}_{}", j + 1));
        }
    }
    let chain_values = |pick: fn(&crate::lagrange::ChainEquations) -> Expr| -> Vec<(u8, Expr)> {
        eq.chains.iter().enumerate().map(|(i, c)| ((i + 1) as u8, pick(c))).collect()
    };
    let guards = vec![
        Guard { values: chain_values(|c| c.discriminant), kind: GuardKind::Reach },
        Guard { values: chain_values(|c| c.root), kind: GuardKind::Transversal { epsilon: 1e-9 * rig.strut.length } },
    ];
    for (j, &e) in eq.generalized_force.iter().enumerate() {
        named(&mut names, graph, e, format_ident!("generalized_force_{}", j + 1));
    }
    let emitter = Emitter { eq, sources: symbol_sources(eq), labels: input_labels(eq), names, guards, pairing };

    let s: Vec<Expr> = eq.chains.iter().map(|c| c.s).collect();
    let s_dot: Vec<Expr> = eq.chains.iter().map(|c| c.s_dot).collect();
    let s_ddot: Vec<Expr> = eq.chains.iter().map(|c| c.s_ddot).collect();
    let jacobian: Vec<Expr> = eq.chains.iter().flat_map(|c| c.jacobian_row).collect();
    let jacobian_tokens = |body: &mut Body| {
        let rows = jacobian.chunks(6).map(|row| body.array(row));
        quote!([#(#rows),*])
    };

    let positions = emitter.function(
        &FunctionSpec {
            signature: quote!(fn slider_positions(q: &[f64; 6]) -> Result<[f64; 6], PoseError>),
            doc: " Slider positions s (m) at pose q.",
            roots: s.clone(),
        },
        |body| {
            let s = body.array(&s);
            quote!(Ok(#s))
        },
    );
    let jacobian_fn = emitter.function(
        &FunctionSpec {
            signature: quote!(fn jacobian(q: &[f64; 6]) -> Result<[[f64; 6]; 6], PoseError>),
            doc: " The Jacobian J = ∂s/∂q at pose q (ṡ = J·q̇).",
            roots: jacobian.clone(),
        },
        |body| {
            let j = jacobian_tokens(body);
            quote!(Ok(#j))
        },
    );
    let motion_roots: Vec<Expr> = s.iter().chain(&s_dot).chain(&s_ddot).copied().collect();
    let motion = emitter.function(
        &FunctionSpec {
            signature: quote!(fn slider_motion(q: &[f64; 6], q_dot: &[f64; 6], q_ddot: &[f64; 6]) -> Result<SliderMotion, PoseError>),
            doc: " Slider positions, velocities and accelerations.",
            roots: motion_roots.clone(),
        },
        |body| {
            let (a, b, c) = (body.array(&s), body.array(&s_dot), body.array(&s_ddot));
            quote!(Ok(SliderMotion { s: #a, s_dot: #b, s_ddot: #c }))
        },
    );
    let mut all_roots = motion_roots;
    all_roots.extend(&jacobian);
    all_roots.extend(eq.generalized_force);
    let evaluate = emitter.function(
        &FunctionSpec {
            signature: quote!(fn evaluate(
                q: &[f64; 6],
                q_dot: &[f64; 6],
                q_ddot: &[f64; 6],
                load: &[f64; 6],
                platform: &PlatformParams,
            ) -> Result<Solution, PoseError>),
            doc: " Slider motion, the Jacobian and the slider driving forces F from the Lagrange equations: Jᵀ·F = d/dt(∂L/∂q̇) − ∂L/∂q − Q_load. `load` is (Fx, Fy, Fz, Mx, My, Mz) at O0 in platform axes.",
            roots: all_roots,
        },
        |body| {
            let (a, b, c) = (body.array(&s), body.array(&s_dot), body.array(&s_ddot));
            let j = jacobian_tokens(body);
            let q = body.array(&eq.generalized_force);
            quote! {
                let jacobian = #j;
                let Some(forces) = solve_transposed(&jacobian, &#q) else {
                    return Err(PoseError::SingularJacobian);
                };
                Ok(Solution { s: #a, s_dot: #b, s_ddot: #c, jacobian, forces })
            }
        },
    );

    let preamble = preamble(rig, source, !pairing.used.is_empty());
    let file = quote! {
        #preamble
        #positions
        #jacobian_fn
        #motion
        #evaluate
    };
    let syntax: syn::File = syn::parse2(file).expect("the emitted tokens are a Rust file");
    let header = format!(
        "// Generated by psu6-codegen {} from {source} (rig `{}`). Do not edit: change the geometry file and rebuild.\n",
        env!("CARGO_PKG_VERSION"),
        rig.name
    );
    header + &prettyplease::unparse(&syntax)
}

/// Types and the 6×6 solve shared by every generated rig.
fn preamble(rig: &Rig, source: &str, paired: bool) -> TokenStream {
    let p = &rig.platform;
    let i = &p.inertia;
    let defaults =
        [p.mass, p.com.x, p.com.y, p.com.z, i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]]
            .map(literal);
    let fields: Vec<Ident> = PLATFORM_PARAMS.iter().map(|n| format_ident!("{}", n)).collect();
    let name = &rig.name;
    let fingerprint = Literal::u128_unsuffixed(crate::fingerprint(rig));
    let solve = solve_transposed();
    let pair = if paired { pair_type() } else { TokenStream::new() };
    quote! {
        /// The rig's name in its geometry file.
        pub const RIG_NAME: &str = #name;
        /// The geometry file this code was generated from.
        pub const GEOMETRY_SOURCE: &str = #source;
        /// Fingerprint of the rig's numbers and the generator version (`psu6_codegen::fingerprint`).
        pub const FINGERPRINT: u128 = #fingerprint;

        /// The platform's inertial values (platform + aircraft model), replaceable at run time:
        /// mass (kg), CoM from O0 in platform axes (m), inertia about the CoM in platform axes (kg m²).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct PlatformParams {
            #(pub #fields: f64,)*
        }

        impl PlatformParams {
            /// The values of the geometry file.
            pub const DEFAULT: PlatformParams = PlatformParams { #(#fields: #defaults,)* };
        }

        impl Default for PlatformParams {
            fn default() -> Self {
                Self::DEFAULT
            }
        }

        /// Why a state has no valid result; chains are 1-based.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum PoseError {
            NonFinite { variable: &'static str },
            Unreachable { chain: u8 },
            Singular { chain: u8 },
            SingularJacobian,
        }

        impl core::fmt::Display for PoseError {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                match self {
                    PoseError::NonFinite { variable } => write!(f, "input `{variable}` is not finite"),
                    PoseError::Unreachable { chain } => write!(f, "chain {chain}: unreachable, the strut cannot reach its rail"),
                    PoseError::Singular { chain } => write!(f, "chain {chain}: strut perpendicular to its rail, the Jacobian is singular"),
                    PoseError::SingularJacobian => write!(f, "the Jacobian is singular (parallel singularity)"),
                }
            }
        }

        /// Slider positions (m), velocities (m/s) and accelerations (m/s²).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct SliderMotion {
            pub s: [f64; 6],
            pub s_dot: [f64; 6],
            pub s_ddot: [f64; 6],
        }

        /// Everything `evaluate` computes; `forces[i]` acts on slider i+1 along its rail direction (N).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Solution {
            pub s: [f64; 6],
            pub s_dot: [f64; 6],
            pub s_ddot: [f64; 6],
            pub jacobian: [[f64; 6]; 6],
            pub forces: [f64; 6],
        }

        #solve

        #pair
    }
}

/// `Pair`: two f64 lanes for two chains computed side by side (see `psu6_codegen::lanes`), one
/// SSE2 register on x86-64 and a plain array elsewhere. Every operation is the exact IEEE one of
/// each lane, so the results equal one-lane code bit for bit.
fn pair_type() -> TokenStream {
    let ops = [
        (quote!(Add), quote!(add), quote!(_mm_add_pd), quote!(+)),
        (quote!(Sub), quote!(sub), quote!(_mm_sub_pd), quote!(-)),
        (quote!(Mul), quote!(mul), quote!(_mm_mul_pd), quote!(*)),
        (quote!(Div), quote!(div), quote!(_mm_div_pd), quote!(/)),
    ];
    let simd_ops = ops.iter().map(|(name, method, intrinsic, _)| {
        quote! {
            impl core::ops::#name for Pair {
                type Output = Pair;
                #[inline(always)]
                fn #method(self, other: Pair) -> Pair {
                    // SAFETY: SSE2 is enabled (cfg above).
                    Pair(unsafe { #intrinsic(self.0, other.0) })
                }
            }
        }
    });
    let array_ops = ops.iter().map(|(name, method, _, op)| {
        quote! {
            impl core::ops::#name for Pair {
                type Output = Pair;
                #[inline(always)]
                fn #method(self, other: Pair) -> Pair {
                    Pair([self.0[0] #op other.0[0], self.0[1] #op other.0[1]])
                }
            }
        }
    });
    quote! {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        mod pair {
            use core::arch::x86_64::*;

            /// Two f64 lanes in one SSE2 register.
            #[derive(Clone, Copy)]
            pub struct Pair(__m128d);

            impl Pair {
                #[inline(always)]
                pub fn new(low: f64, high: f64) -> Pair {
                    // SAFETY (here and below): SSE2 is enabled (cfg above).
                    Pair(unsafe { _mm_set_pd(high, low) })
                }
                #[inline(always)]
                pub fn splat(value: f64) -> Pair {
                    Pair(unsafe { _mm_set1_pd(value) })
                }
                #[inline(always)]
                pub fn low(self) -> f64 {
                    unsafe { _mm_cvtsd_f64(self.0) }
                }
                #[inline(always)]
                pub fn high(self) -> f64 {
                    unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
                }
                #[inline(always)]
                pub fn sqrt(self) -> Pair {
                    Pair(unsafe { _mm_sqrt_pd(self.0) })
                }
            }

            impl core::ops::Neg for Pair {
                type Output = Pair;
                #[inline(always)]
                fn neg(self) -> Pair {
                    // Flip the sign bits: exactly −x, zeros and NaNs included.
                    Pair(unsafe { _mm_xor_pd(self.0, _mm_set1_pd(-0.0)) })
                }
            }

            #(#simd_ops)*
        }

        #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
        mod pair {
            /// Two f64 lanes.
            #[derive(Clone, Copy)]
            pub struct Pair([f64; 2]);

            impl Pair {
                #[inline(always)]
                pub fn new(low: f64, high: f64) -> Pair {
                    Pair([low, high])
                }
                #[inline(always)]
                pub fn splat(value: f64) -> Pair {
                    Pair([value, value])
                }
                #[inline(always)]
                pub fn low(self) -> f64 {
                    self.0[0]
                }
                #[inline(always)]
                pub fn high(self) -> f64 {
                    self.0[1]
                }
                #[inline(always)]
                pub fn sqrt(self) -> Pair {
                    Pair([self.0[0].sqrt(), self.0[1].sqrt()])
                }
            }

            impl core::ops::Neg for Pair {
                type Output = Pair;
                #[inline(always)]
                fn neg(self) -> Pair {
                    Pair([-self.0[0], -self.0[1]])
                }
            }

            #(#array_ops)*
        }

        use pair::Pair;
    }
}

/// `combine(…combine(a, b)…)` over `terms` as a balanced tree: short dependency chains.
/// `combine` is told whether its right operand is a single term (a sum needs parentheses only
/// around a compound right operand, `+` being left-associative).
fn balanced(terms: &[TokenStream], combine: &dyn Fn(TokenStream, TokenStream, bool) -> TokenStream) -> TokenStream {
    match terms {
        [one] => one.clone(),
        _ => {
            let (left, right) = terms.split_at(terms.len() / 2);
            combine(balanced(left, combine), balanced(right, combine), right.len() == 1)
        }
    }
}

/// `solve_transposed(J, b)`: Jᵀ·x = b by Gaussian elimination with partial pivoting, unrolled.
/// Rows of the augmented matrix are `[f64; 7]` locals with constant indices, so they live in
/// registers and a pivot swap is a swap of locals.
fn solve_transposed() -> TokenStream {
    let rows: Vec<Ident> = (0..6usize).map(|i| format_ident!("row_{}", i)).collect();
    let inverse: Vec<Ident> = (0..6usize).map(|k| format_ident!("inverse_pivot_{}", k)).collect();
    let pivots: Vec<Ident> = (0..6usize).map(|k| format_ident!("pivot_{}", k)).collect();
    let mut body = TokenStream::new();
    for (i, row) in rows.iter().enumerate() {
        let i = Literal::usize_unsuffixed(i);
        let entries = (0..6).map(|j| {
            let j = Literal::usize_unsuffixed(j);
            quote!(jacobian[#j][#i])
        });
        body.extend(quote!(let mut #row = [#(#entries,)* b[#i]];));
    }
    for k in 0..6 {
        let pivot_row = &rows[k];
        let kk = Literal::usize_unsuffixed(k);
        for candidate in &rows[k + 1..] {
            body.extend(quote! {
                if #candidate[#kk].abs() > #pivot_row[#kk].abs() {
                    core::mem::swap(&mut #pivot_row, &mut #candidate);
                }
            });
        }
        let (inv, pivot) = (&inverse[k], &pivots[k]);
        body.extend(quote! {
            let #pivot = #pivot_row[#kk];
            let #inv = 1.0 / #pivot;
        });
        for row in &rows[k + 1..] {
            let updates = (k + 1..7).map(|j| {
                let j = Literal::usize_unsuffixed(j);
                quote!(#row[#j] -= factor * #pivot_row[#j];)
            });
            body.extend(quote! {
                let factor = #row[#kk] * #inv;
                #(#updates)*
            });
        }
    }
    let solution: Vec<Ident> = (0..6usize).map(|k| format_ident!("x_{}", k)).collect();
    for k in (0..6).rev() {
        let (row, inv, x) = (&rows[k], &inverse[k], &solution[k]);
        let terms = (k + 1..6).map(|j| {
            let (xj, jj) = (&solution[j], Literal::usize_unsuffixed(j));
            quote!(- #row[#jj] * #xj)
        });
        body.extend(quote!(let #x = (#row[6] #(#terms)*) * #inv;));
    }
    let magnitudes: Vec<TokenStream> = pivots.iter().map(|p| quote!(#p.abs())).collect();
    let largest = balanced(&magnitudes, &|a, b, _| quote!(#a.max(#b)));
    quote! {
        /// Solves Jᵀ·x = b by Gaussian elimination with partial pivoting; None if J is singular:
        /// a pivot below 1e-12 of the largest (each pivot is its column's largest entry left).
        /// No early exit: a zero pivot only yields non-finite values, which the one final
        /// check discards, so the elimination stays one block without data-dependent exits.
        #[inline(always)]
        fn solve_transposed(jacobian: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
            #body
            let tolerance = 1e-12 * #largest;
            if !(#((#pivots.abs() > tolerance))&*) {
                return None;
            }
            Some([#(#solution),*])
        }
    }
}
