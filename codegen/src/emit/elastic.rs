//! The elastic model's generated API: `elastic_evaluate` (q̈, slider forces, tensions and the
//! mass matrix at a state) and `strut_length_gradients` (for the natural frequencies).

use std::collections::HashMap;

use proc_macro2::TokenStream;
use psu6_model::Rig;
use quote::{format_ident, quote};

use super::guards::{Guard, GuardKind};
use super::lower::Body;
use super::{input_sources, named, Emitter, FunctionSpec};
use crate::elastic::{ElasticEquations, ElasticPartials};
use crate::expr::Expr;
use crate::lanes::Pairing;

/// The elastic functions; with `pair_chains`, matched chains two at a time.
pub fn functions(rig: &Rig, eq: &ElasticEquations, partials: &ElasticPartials, pair_chains: bool) -> TokenStream {
    let graph = &eq.graph;
    let mut names = HashMap::new();
    for j in 0..6 {
        for k in j..6 {
            named(&mut names, graph, eq.mass_matrix[j][k], format_ident!("mass_{}_{}", j + 1, k + 1));
        }
        named(&mut names, graph, eq.generalized_force[j], format_ident!("generalized_force_{}", j + 1));
        named(&mut names, graph, eq.tensions[j], format_ident!("tension_{}", j + 1));
        named(&mut names, graph, eq.forces[j], format_ident!("force_{}", j + 1));
        named(&mut names, graph, eq.length_squared[j], format_ident!("length_squared_{}", j + 1));
    }
    let groups: Vec<_> = eq
        .inputs
        .groups()
        .into_iter()
        .map(|(path, symbols)| (path.parse::<TokenStream>().expect("a Rust path"), symbols))
        .collect();
    let (sources, labels) = input_sources(graph, groups);
    // A strut shorter than a millionth of its length is no strut.
    let epsilon = (1e-6 * rig.strut.length).powi(2);
    let values = eq.length_squared.iter().enumerate().map(|(i, &e)| ((i + 1) as u8, e)).collect();
    let guards = vec![Guard { values, kind: GuardKind::StrutLength { epsilon } }];
    let pairing = if pair_chains { crate::lanes::pair_chains(graph, &eq.chain_results) } else { Pairing::default() };
    let mut first_sources = sources.clone();
    for e in eq.inputs.q_ddot {
        first_sources.remove(&e);
    }
    let no_quads = crate::lanes::Quads::default();
    let quads =
        if pair_chains { crate::lanes::pair_pairs(graph, &pairing, &eq.chain_results) } else { Default::default() };
    let quad_emitter =
        Emitter { graph, sources: first_sources, labels, names, guards, pairing: &pairing, quads: &quads };

    let first = eq.first_stage();
    let evaluate = quad_emitter.dispatched_function(
        &FunctionSpec {
            signature: signature("elastic_evaluate", quote!(Result<ElasticSolution, PoseError>)),
            doc: " The elastic-strut model at a state: the actual pose q and its rate, the sliders' commanded motion and the load. Lagrange's M·q̈ = −R(0), then the slider forces F from the sliders' Euler–Lagrange equations with q̈. `spring` is (k, c).",
            roots: first.clone(),
            ..Default::default()
        },
        |body| {
            let (mass_matrix, rhs) = mass_matrix_and_rhs(body, eq);
            let tensions = body.array(&eq.tensions);
            let (stage_two, forces) = after_the_solve(body, &sources, &eq.forces, |body| body.array(&eq.forces));
            quote! {
                #mass_matrix
                let Some(q_ddot) = solve_symmetric(&mass_matrix, &#rhs) else {
                    return Err(PoseError::SingularMassMatrix);
                };
                #stage_two
                Ok(ElasticSolution { q_ddot, forces: #forces, tensions: #tensions, mass_matrix })
            }
        },
    );
    let acceleration = quad_emitter.dispatched_function(
        &FunctionSpec {
            signature: signature("elastic_acceleration", quote!(Result<[f64; 6], PoseError>)),
            doc: " The actual acceleration q̈ alone, as `elastic_evaluate` computes it (for integrators: neither the slider forces nor the tensions).",
            roots: eq.acceleration_roots(),
            ..Default::default()
        },
        |body| {
            let (mass_matrix, rhs) = mass_matrix_and_rhs(body, eq);
            quote! {
                #mass_matrix
                solve_symmetric(&mass_matrix, &#rhs).ok_or(PoseError::SingularMassMatrix)
            }
        },
    );
    let emitter = Emitter { quads: &no_quads, ..quad_emitter };
    let gradients: Vec<Expr> = eq.length_gradients.iter().flatten().copied().collect();
    let gradients_fn = emitter.function(
        &FunctionSpec {
            signature: quote!(fn strut_length_gradients(q: &[f64; 6], sliders: &SliderMotion) -> Result<[[f64; 6]; 6], PoseError>),
            doc: " Row i: the gradient of strut i's length in the actual pose q, the sliders at `sliders.s` (K_e = k·Σ∇l_i·∇l_iᵀ).",
            roots: gradients.clone(),
            ..Default::default()
        },
        |body| {
            let rows = gradients.chunks(6).map(|row| body.array(row));
            quote!(Ok([#(#rows),*]))
        },
    );
    let derivative_roots: Vec<Expr> =
        eq.acceleration_roots().into_iter().chain(gradients.iter().copied()).chain(partials.first_stage()).collect();
    let derivatives_fn = emitter.function(
        &FunctionSpec {
            signature: signature("elastic_derivatives", quote!(Result<ElasticDerivatives, PoseError>)),
            doc: " The derivatives of q̈, the slider forces and the tensions with respect to q, q̇, the slider motion and the load, by forward mode on the equations' DAG and the solve for q̈ (see `ElasticDerivatives`); with M and the length gradients' partials for the natural frequencies.",
            roots: derivative_roots,
            ..Default::default()
        },
        |body| {
            let (mass_matrix, rhs) = mass_matrix_and_rhs(body, eq);
            let arrays = |body: &mut Body, rows: &[[Expr; 36]]| -> TokenStream {
                let rows = rows.iter().map(|row| body.array(row));
                quote!([#(#rows),*])
            };
            let (dm, dr, dn, dg) = (
                arrays(body, &partials.mass_matrix),
                arrays(body, &partials.generalized_force),
                arrays(body, &partials.tensions),
                arrays(body, &partials.length_gradients),
            );
            let gradient_rows = gradients.chunks(6).map(|row| body.array(row)).collect::<Vec<_>>();
            let force_roots: Vec<Expr> = partials.forces.iter().flatten().copied().collect();
            let (stage_two, df) = after_the_solve(body, &sources, &force_roots, |body| {
                partials.forces.iter().map(|row| body.array(row)).collect::<Vec<_>>()
            });
            quote! {
                #mass_matrix
                let Some(q_ddot) = solve_symmetric(&mass_matrix, &#rhs) else {
                    return Err(PoseError::SingularMassMatrix);
                };
                #stage_two
                let partials = ElasticPartials {
                    mass_matrix: #dm,
                    generalized_force: #dr,
                    tensions: #dn,
                    forces: [#(#df),*],
                    length_gradients: #dg,
                };
                ElasticDerivatives::new(mass_matrix, q_ddot, [#(#gradient_rows),*], &partials)
                    .ok_or(PoseError::SingularMassMatrix)
            }
        },
    );
    quote! {
        #evaluate
        #acceleration
        #gradients_fn
        #derivatives_fn
    }
}

/// `fn name(...) -> output` with the arguments every elastic function of the state takes.
fn signature(name: &str, output: TokenStream) -> TokenStream {
    let name = format_ident!("{name}");
    quote!(fn #name(
        q: &[f64; 6],
        q_dot: &[f64; 6],
        sliders: &SliderMotion,
        load: &[f64; 6],
        platform: &[f64; 10],
        spring: &[f64; 2],
    ) -> #output)
}

/// The `let`s of `roots`, which read q̈ and so come after the solve for it, apart from the first
/// stage's (the body keeps those), and what `read` makes of them.
fn after_the_solve<T>(
    body: &mut Body,
    sources: &HashMap<Expr, TokenStream>,
    roots: &[Expr],
    read: impl FnOnce(&mut Body) -> T,
) -> (TokenStream, T) {
    let first = std::mem::take(&mut body.tokens);
    body.extend(sources, roots);
    let value = read(body);
    (std::mem::replace(&mut body.tokens, first), value)
}

/// `let mass_matrix = [...];` (the upper triangle mirrored) and the right-hand side −R(0).
fn mass_matrix_and_rhs(body: &mut Body, eq: &ElasticEquations) -> (TokenStream, TokenStream) {
    let rows: Vec<TokenStream> = (0..6)
        .map(|j| {
            let row: Vec<Expr> = (0..6).map(|k| eq.mass_matrix[j.min(k)][j.max(k)]).collect();
            body.array(&row)
        })
        .collect();
    (quote!(let mass_matrix = [#(#rows),*];), body.array(&eq.generalized_force))
}
