//! Emission: the rig's equations as straight-line Rust functions, built with `quote!` and
//! printed once by prettyplease. Only what follows from the geometry is emitted; the types and
//! the solve the functions use are hand-written in psu6-kernel.
//!
//! - [`lower`]: DAG nodes to `let`s, scalar or paired;
//! - [`guards`]: the finiteness, reach and singularity checks;
//! - this module: the generated API (which function returns what, and where inputs are read).

mod elastic;
mod guards;
mod lower;

use std::collections::HashMap;

use proc_macro2::{Ident, Literal, TokenStream};
use psu6_model::signals::Key;
use psu6_model::Rig;
use quote::{format_ident, quote, ToTokens};

use crate::elastic::ElasticEquations;
use crate::expr::{Expr, Graph};
use crate::lagrange::{Equations, InputDerivatives};
use crate::lanes::{Pairing, Quads};
use guards::{Guard, GuardKind};
use lower::{literal, Body};

/// The argument through which the generated functions read an input group.
fn argument(key: Key) -> Ident {
    let name = match key {
        Key::Pose => "q",
        Key::PoseRate => "q_dot",
        Key::PoseAcceleration => "q_ddot",
        Key::Load => "load",
        Key::Platform => "platform",
        other => unreachable!("{other:?} is not an input of the generated code"),
    };
    format_ident!("{name}")
}

/// How each input symbol is read (`q_dot[3]`) and what users call it (`roll_dot`: the symbol's
/// name, which is its signal's), from each argument's name and symbols.
fn input_sources<'a>(
    graph: &Graph,
    groups: impl IntoIterator<Item = (TokenStream, &'a [Expr])>,
) -> (HashMap<Expr, TokenStream>, HashMap<Expr, String>) {
    let (mut sources, mut labels) = (HashMap::new(), HashMap::new());
    for (array, symbols) in groups {
        for (k, &e) in symbols.iter().enumerate() {
            let index = Literal::usize_unsuffixed(k);
            sources.insert(e, quote!(#array[#index]));
            let symbol = graph.as_symbol(e).expect("inputs are symbols");
            labels.insert(e, graph.symbol_name(symbol).to_string());
        }
    }
    (sources, labels)
}

/// One emitted function: what it reads and the roots it returns.
#[derive(Default)]
struct FunctionSpec {
    signature: TokenStream,
    doc: &'static str,
    roots: Vec<Expr>,
    /// Roots written to a place (`out.motion[3][7]`) as soon as they are computed.
    stores: Vec<(Expr, TokenStream)>,
}

#[derive(Clone)]
struct Emitter<'a> {
    graph: &'a Graph,
    sources: HashMap<Expr, TokenStream>,
    labels: HashMap<Expr, String>,
    names: HashMap<Expr, Ident>,
    guards: Vec<Guard>,
    pairing: &'a Pairing,
    /// Of `pairing`'s pairs, those computed four lanes at a time (none, for most functions).
    quads: &'a Quads,
}

impl Emitter<'_> {
    /// The finiteness check of every input the roots read.
    fn finiteness_check(&self, roots: &[Expr]) -> TokenStream {
        let (reads, labels) = self.inputs_read(roots);
        guards::finiteness_check(&reads, &labels)
    }

    /// The inputs the roots read: how the code reads each, and its label.
    fn inputs_read(&self, roots: &[Expr]) -> (Vec<TokenStream>, Vec<String>) {
        let graph = self.graph;
        let symbols: Vec<Expr> = graph
            .reachable(roots)
            .into_iter()
            .filter(|&e| graph.is_input(e) && self.sources.contains_key(&e))
            .collect();
        let reads = symbols.iter().map(|e| self.sources[e].clone()).collect();
        let labels = symbols.iter().map(|e| self.labels[e].clone()).collect();
        (reads, labels)
    }

    fn function(&self, spec: &FunctionSpec, tail: impl FnOnce(&mut Body) -> TokenStream) -> TokenStream {
        let body = self.body(spec, tail);
        let signature = &spec.signature;
        let doc = spec.doc;
        quote! {
            #[doc = #doc]
            pub #signature #body
        }
    }

    /// A function of a co-simulation step's hot path, compiled twice: for the x86-64 baseline
    /// and with AVX (three-operand instructions: a fifth fewer of them), chosen at run time.
    /// The same operations in the same order, so the same bits either way; `<name>_baseline`
    /// is public so that a test can compare them. The inputs' finiteness check is the public
    /// function's, before either build: `<name>_unchecked` skips it, for a caller whose inputs
    /// are finite by construction (an integrator's stages).
    fn dispatched_function(&self, spec: &FunctionSpec, tail: impl FnOnce(&mut Body) -> TokenStream) -> TokenStream {
        let body = self.unchecked_body(spec, tail);
        let signature: syn::Signature = syn::parse2(spec.signature.clone()).expect("a function signature");
        let name = &signature.ident;
        let (baseline, avx, sse2, unchecked, non_finite) = (
            format_ident!("{name}_baseline"),
            format_ident!("{name}_avx"),
            format_ident!("{name}_sse2"),
            format_ident!("{name}_unchecked"),
            format_ident!("{name}_non_finite"),
        );
        let (reads, labels) = self.inputs_read(&spec.roots);
        let first_non_finite = guards::first_non_finite(&reads, &labels);
        let arguments: Vec<&syn::Pat> = signature
            .inputs
            .iter()
            .map(|input| match input {
                syn::FnArg::Typed(typed) => &*typed.pat,
                syn::FnArg::Receiver(_) => unreachable!("generated functions take no self"),
            })
            .collect();
        let (inputs, output) = (&signature.inputs, &signature.output);
        // The check reads the inputs, not an output's place (`out: &mut _`).
        let checked: Vec<&syn::FnArg> = inputs.iter().filter(|input| !is_place(input)).collect();
        let checked_arguments: Vec<&syn::Pat> =
            arguments.iter().zip(inputs).filter(|(_, input)| !is_place(input)).map(|(&pattern, _)| pattern).collect();
        let (baseline_signature, avx_signature, sse2_signature, unchecked_signature) = (
            quote!(fn #baseline(#inputs) #output),
            quote!(fn #avx(#inputs) #output),
            quote!(fn #sse2(#inputs) #output),
            quote!(fn #unchecked(#inputs) #output),
        );
        let check = guards::finiteness_check_naming(&reads, quote!(#non_finite(#(#checked_arguments),*)));
        let doc = spec.doc;
        // With quads, the body is generic over them: two pairs in the baseline build, one AVX
        // register in the AVX build.
        let (baseline_item, avx_call) = if self.quads.is_empty() {
            (quote!(pub #baseline_signature #body), quote!(#baseline(#(#arguments),*)))
        } else {
            let generic = format_ident!("{name}_body");
            let parameters = inputs.iter();
            (
                quote! {
                    pub #baseline_signature {
                        #generic(#(#arguments,)* PairOfPairs::maker())
                    }

                    #[inline(always)]
                    fn #generic<Q: Quad>(#(#parameters,)* quad: Q) #output #body
                },
                // SAFETY: the CPU has AVX (this is its build).
                quote!(#generic(#(#arguments,)* unsafe { AvxQuad::maker() })),
            )
        };
        // The dispatcher inlines into its callers, which then call a build directly; each
        // build holds the one copy of the body compiled for it. The check's search for the
        // input to name is cold, out of line.
        quote! {
            #[doc = #doc]
            #[inline]
            pub #signature {
                #check
                #unchecked(#(#arguments),*)
            }

            #[cold]
            #[inline(never)]
            fn #non_finite(#(#checked),*) -> Option<&'static str> {
                #first_non_finite
            }

            #[doc(hidden)]
            #[inline]
            pub #unchecked_signature {
                #[cfg(target_arch = "x86_64")]
                if avx() {
                    // SAFETY: the CPU has AVX.
                    return unsafe { #avx(#(#arguments),*) };
                }
                #sse2(#(#arguments),*)
            }

            #[doc(hidden)]
            #[inline(always)]
            #baseline_item

            #[inline(never)]
            #sse2_signature {
                #baseline(#(#arguments),*)
            }

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx")]
            unsafe #avx_signature {
                #avx_call
            }
        }
    }

    /// The body of `spec` without its inputs' check: its `let`s, then `tail`.
    fn unchecked_body(&self, spec: &FunctionSpec, tail: impl FnOnce(&mut Body) -> TokenStream) -> TokenStream {
        self.body_with_check(None, spec, tail)
    }

    /// The body of `spec`: its inputs' check, its `let`s, then `tail`.
    fn body(&self, spec: &FunctionSpec, tail: impl FnOnce(&mut Body) -> TokenStream) -> TokenStream {
        self.body_with_check(Some(self.finiteness_check(&spec.roots)), spec, tail)
    }

    fn body_with_check(
        &self,
        check: Option<TokenStream>,
        spec: &FunctionSpec,
        tail: impl FnOnce(&mut Body) -> TokenStream,
    ) -> TokenStream {
        let mut body = Body::new(
            self.graph,
            &self.sources,
            (&spec.roots, &spec.stores),
            &self.names,
            &self.guards,
            (self.pairing, self.quads),
        );
        let tail = tail(&mut body);
        let lets = &body.tokens;
        quote! {
            {
                #check
                #lets
                #tail
            }
        }
    }
}

/// Whether a generated function's argument is a place it writes (`out: &mut _`), not an input.
fn is_place(input: &syn::FnArg) -> bool {
    let mutable_reference = |ty: &syn::Type| matches!(ty, syn::Type::Reference(r) if r.mutability.is_some());
    matches!(input, syn::FnArg::Typed(typed) if mutable_reference(&typed.ty))
}

/// `fn name(...) -> output` with the arguments of the rigid model's full evaluation, then
/// `places` (`out: &mut Derivatives,`) if any.
fn rigid_signature(name: &str, places: TokenStream, output: TokenStream) -> TokenStream {
    let name = format_ident!("{name}");
    quote!(fn #name(
        q: &[f64; 6],
        q_dot: &[f64; 6],
        q_ddot: &[f64; 6],
        load: &[f64; 6],
        platform: &[f64; 10],
        #places
    ) -> #output)
}

fn named(names: &mut HashMap<Expr, Ident>, graph: &Graph, e: Expr, name: Ident) {
    if graph.as_const(e).is_none() && graph.as_symbol(e).is_none() {
        names.entry(e).or_insert(name);
    }
}

/// Generates the module text for `rig`, computing `pairing`'s pairs two at a time (and
/// `derivative_pairing`'s in the derivatives); `source` names the geometry file in the header.
pub fn emit(
    rig: &Rig,
    eq: &Equations,
    (derivatives, derivative_pairing, derivative_quads): (&InputDerivatives, &Pairing, &Quads),
    elastic: (&ElasticEquations, &crate::elastic::ElasticPartials),
    pairing: &Pairing,
    source: &str,
) -> String {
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
    let (sources, labels) =
        input_sources(graph, eq.inputs.groups().map(|(key, symbols)| (argument(key).into_token_stream(), symbols)));
    let no_quads = Quads::default();
    let emitter = Emitter { graph, sources, labels, names, guards, pairing, quads: &no_quads };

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
            ..Default::default()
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
            ..Default::default()
        },
        |body| {
            let j = jacobian_tokens(body);
            quote!(Ok(#j))
        },
    );
    let motion_roots: Vec<Expr> = s.iter().chain(&s_dot).chain(&s_ddot).copied().collect();
    // Four lanes at a time where two matched pairs agree: the elastic step calls it at each of
    // its stages. (`evaluate` so is 3% fewer instructions and no faster: measured, not kept.)
    let motion_quads = crate::lanes::quad_equations_with(eq, &vec![Vec::new(); eq.chains.len()], pairing);
    let motion_emitter = Emitter { quads: &motion_quads, ..emitter.clone() };
    let motion = motion_emitter.dispatched_function(
        &FunctionSpec {
            signature: quote!(fn slider_motion(q: &[f64; 6], q_dot: &[f64; 6], q_ddot: &[f64; 6]) -> Result<SliderMotion, PoseError>),
            doc: " Slider positions, velocities and accelerations.",
            roots: motion_roots.clone(),
            ..Default::default()
        },
        |body| {
            let (a, b, c) = (body.array(&s), body.array(&s_dot), body.array(&s_ddot));
            quote!(Ok(SliderMotion { s: #a, s_dot: #b, s_ddot: #c }))
        },
    );
    let mut all_roots = motion_roots;
    all_roots.extend(&jacobian);
    all_roots.extend(eq.generalized_force);
    // Two functions, each with its own body (as every generated function has): an inlined
    // common one, its result taken apart by `?`, compiles `evaluate`'s guards less well.
    let evaluate_then = |name: &str, output: TokenStream, doc: &'static str, solve: TokenStream| {
        emitter.dispatched_function(
            &FunctionSpec {
                signature: rigid_signature(name, quote!(), output),
                doc,
                roots: all_roots.clone(),
                ..Default::default()
            },
            |body| {
                let (a, b, c) = (body.array(&s), body.array(&s_dot), body.array(&s_ddot));
                let j = jacobian_tokens(body);
                let q = body.array(&eq.generalized_force);
                quote!(#solve((SliderMotion { s: #a, s_dot: #b, s_ddot: #c }, #j, #q)))
            },
        )
    };
    let evaluate = evaluate_then(
        "evaluate",
        quote!(Result<Solution, PoseError>),
        " Slider motion, the Jacobian and the slider driving forces F from the Lagrange equations: Jᵀ·F = d/dt(∂L/∂q̇) − ∂L/∂q − Q_load. `load` is (Fx, Fy, Fz, Mx, My, Mz) at O0 in platform axes; `platform` the inertial values in `PlatformInertia::values` order.",
        quote!(Solution::solve),
    );
    let evaluate_with_inverse = evaluate_then(
        "evaluate_with_inverse",
        quote!(Result<SolutionWithInverse, PoseError>),
        " `evaluate`'s solution, the same bits, and J⁻ᵀ from the same elimination (for the condition number): None where it overflows.",
        quote!(Solution::solve_with_inverse),
    );

    // With the derivatives' pairs: they pair the primal nodes as before, and more.
    let emitter = Emitter { pairing: derivative_pairing, quads: derivative_quads, ..emitter };
    // The results too, for a caller that needs both (an importer's first derivative after new
    // inputs): the same nodes as `evaluate`'s, so the same bits.
    let derivative_roots: Vec<Expr> = jacobian
        .iter()
        .chain(&eq.generalized_force)
        .copied()
        .chain(derivatives.roots())
        .chain(s.iter().chain(&s_dot).chain(&s_ddot).copied())
        .collect();
    // Each derivative is written to `out` where it is computed, not held to the end; those
    // zero for every input not at all (`out` holds them: see the doc).
    let index = Literal::usize_unsuffixed;
    let mut stores = Vec::new();
    for u in 0..24 {
        for r in 0..18 {
            let (e, u, r) = (derivatives.motion[r][u], index(u), index(r));
            stores.push((e, quote!(out.motion[#u][#r])));
        }
    }
    for (k, matrix) in derivatives.jacobian.iter().enumerate() {
        for (i, row) in matrix.iter().enumerate() {
            for (j, &e) in row.iter().enumerate() {
                let (k, i, j) = (index(k), index(i), index(j));
                stores.push((e, quote!(out.jacobian_derivatives[#k][#i][#j])));
            }
        }
    }
    for (i, row) in derivatives.generalized_force.iter().enumerate() {
        for (u, &e) in row.iter().enumerate() {
            let (i, u) = (index(i), index(u));
            stores.push((e, quote!(out.generalized_force_derivatives[#i][#u])));
        }
    }
    stores.retain(|&(e, _)| graph.known_value(e).map(f64::to_bits) != Some(0));
    let derivatives_fn = emitter.dispatched_function(
        &FunctionSpec {
            signature: rigid_signature(
                "evaluate_derivatives",
                quote!(out: &mut Derivatives,),
                quote!(Result<(), PoseError>),
            ),
            doc: " `evaluate`'s results with their derivatives with respect to the 24 inputs (pose, rate, acceleration, load), by forward mode on the equations' DAG, into `out`; the forces' through the solve (see `Derivatives`). On Err, `out` holds some of them. The derivatives that are zero for every input are not written: `out` must hold zeros there (start from `Derivatives::ZERO`, and let only this function write its motion, J and Q derivatives).",
            roots: derivative_roots,
            stores,
        },
        |body| {
            let (a, b, c) = (body.array(&s), body.array(&s_dot), body.array(&s_ddot));
            let j = jacobian_tokens(body);
            let q = body.array(&eq.generalized_force);
            quote!(out.solve((SliderMotion { s: #a, s_dot: #b, s_ddot: #c }, #j, #q), PoseError::SingularJacobian))
        },
    );

    let constants = constants(rig);
    let elastic = elastic::functions(rig, elastic.0, elastic.1, !pairing.matching.is_empty());
    let file = quote! {
        #constants
        #positions
        #jacobian_fn
        #motion
        #evaluate
        #evaluate_with_inverse
        #derivatives_fn
        #elastic
    };
    let syntax: syn::File = syn::parse2(file).expect("the emitted tokens are a Rust file");
    let header = format!(
        "// Generated by psu6-codegen {} from {source} (rig `{}`). Do not edit: change the geometry file and rebuild.\n",
        env!("CARGO_PKG_VERSION"),
        rig.name
    );
    header + &prettyplease::unparse(&syntax)
}

/// What identifies the rig, and its platform's values as a default.
fn constants(rig: &Rig) -> TokenStream {
    let name = &rig.name;
    let fingerprint = Literal::u128_unsuffixed(psu6_model::fingerprint(rig));
    let platform = rig.platform.values().map(literal);
    let strokes = rig.chains.iter().map(|chain| match chain.stroke {
        Some([low, high]) => {
            let (low, high) = (literal(low), literal(high));
            quote!(Some([#low, #high]))
        }
        None => quote!(None),
    });
    let gravity = [rig.gravity.x, rig.gravity.y, rig.gravity.z].map(literal);
    let chain_mass = literal(6.0 * (rig.slider_mass + rig.strut.mass));
    let spring = match psu6_model::elastic::Spring::of(rig) {
        Some(spring) => {
            let (k, c) = (literal(spring.stiffness), literal(spring.damping));
            quote!(Some([#k, #c]))
        }
        None => quote!(None),
    };
    quote! {
        /// The rig's name in its geometry file.
        pub const RIG_NAME: &str = #name;
        /// Fingerprint of the rig's numbers and the generator version (`psu6_model::fingerprint`).
        pub const FINGERPRINT: u128 = #fingerprint;
        /// The platform's inertial values in the geometry file, in `PlatformInertia::values` order.
        pub const PLATFORM_DEFAULT: [f64; 10] = [#(#platform),*];
        /// Each slider's travel limits (m) in the geometry file, where it gives them.
        pub const STROKES: [Option<[f64; 2]>; 6] = [#(#strokes),*];
        /// The struts' stiffness k (N/m) and damping c (N·s/m) in the geometry file, if it gives
        /// them (the elastic model's parameters).
        pub const SPRING_DEFAULT: Option<[f64; 2]> = #spring;
        /// Gravity (m/s², base axes).
        pub const GRAVITY: [f64; 3] = [#(#gravity),*];
        /// The six sliders' and struts' mass (kg): the rig's weight is this and the platform's.
        pub const SLIDERS_AND_STRUTS_MASS: f64 = #chain_mass;
    }
}
