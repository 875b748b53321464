//! psu6-codegen: the rig's closed-form Lagrange equations, derived with a small symbolic engine
//! of our own and emitted as straight-line Rust.
//!
//! - [`expr`]: the hash-consed expression DAG;
//! - [`calculus`]: partial and total time derivatives, substitution, evaluation;
//! - [`lagrange`]: the rig's equations;
//! - [`lanes`]: chains matched in pairs, computed two at a time;
//! - [`emit`]: the straight-line Rust over psu6-kernel, `quote!` tokens printed by prettyplease;
//! - [`report`]: operation counts.

pub mod calculus;
pub mod elastic;
pub mod emit;
pub mod expr;
pub mod lagrange;
pub mod lanes;
pub mod report;
pub mod structure;
pub mod vector;

use std::time::Instant;

use psu6_model::Rig;

/// Generated source and its report.
pub struct Generated {
    pub code: String,
    pub report: report::Report,
}

/// How the code is emitted.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Compute matched chains two at a time ([`lanes`]); off, every operation is a scalar one.
    /// Both give the same numbers bit for bit.
    pub pair_chains: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { pair_chains: true }
    }
}

/// The equations to emit and their pairs. With every number folded in, chains whose numbers
/// differ in where they are zero differ in shape and pair only in part; then the equations are
/// derived again with lane constants where the matched chains' numbers differ, and the cheaper
/// of the two is kept (fewer flops left scalar plus paired operations).
fn equations_for_lanes(rig: &Rig) -> (lagrange::Equations, lanes::Pairing) {
    // Derived again with the sums over the chains in the matching's order, for two lanes.
    let matching = lanes::pair_equations(&lagrange::derive(rig)).matching;
    let folded = lagrange::derive_summed_for(rig, &matching);
    let folded_pairs = lanes::pair_equations(&folded);
    if folded_pairs.pairs_every_result(&folded) {
        return (folded, folded_pairs);
    }
    let uniform = lagrange::derive_for_lanes(rig, &folded_pairs.matching);
    let uniform_pairs = lanes::pair_equations(&uniform);
    let cost = |eq: &lagrange::Equations, pairing: &lanes::Pairing| {
        let lanes = report::LaneCounts::of(&eq.graph, pairing);
        (report::OpCounts::of(&eq.graph, &eq.results()).flops() + lanes.operations).saturating_sub(lanes.flops)
    };
    if cost(&uniform, &uniform_pairs) < cost(&folded, &folded_pairs) {
        (uniform, uniform_pairs)
    } else {
        (folded, folded_pairs)
    }
}

/// Derives and emits the code for `rig`; `source` names the geometry file in the output.
pub fn generate(rig: &Rig, source: &str) -> Generated {
    generate_with(rig, source, Options::default())
}

/// [`generate`] with explicit options.
pub fn generate_with(rig: &Rig, source: &str, options: Options) -> Generated {
    let start = Instant::now();
    let (mut equations, pairing) = equations_for_lanes(rig);
    let pairing = if options.pair_chains { pairing } else { lanes::Pairing::default() };
    let derivatives = lagrange::InputDerivatives::of(&mut equations);
    // The derivatives' own pairs, for the chains as the equations pair them.
    let derivative_pairing =
        lanes::pair_equations_with(&equations, (&derivatives.chain_results, &derivatives.lane_sums), &pairing.matching);
    let mut elastic = elastic::derive_elastic(rig);
    let elastic_partials = elastic::ElasticPartials::of(&mut elastic);
    let code = emit::emit(
        rig,
        &equations,
        (&derivatives, &derivative_pairing),
        (&elastic, &elastic_partials),
        &pairing,
        source,
    );
    let graph = &equations.graph;
    let roots = equations.results();
    let positions: Vec<_> = equations.chains.iter().map(|c| c.s).collect();
    let report = report::Report {
        rig: rig.name.clone(),
        evaluate: report::OpCounts::of(graph, &roots),
        derivatives: report::OpCounts::of(graph, &roots.iter().copied().chain(derivatives.roots()).collect::<Vec<_>>()),
        derivative_lanes: report::LaneCounts::of(graph, &derivative_pairing),
        positions: report::OpCounts::of(graph, &positions),
        elastic: report::OpCounts::of(&elastic.graph, &elastic.first_stage()),
        elastic_forces: report::OpCounts::of(
            &elastic.graph,
            &elastic.first_stage().into_iter().chain(elastic.forces).collect::<Vec<_>>(),
        ),
        elastic_lanes: if options.pair_chains {
            report::LaneCounts::of(&elastic.graph, &lanes::pair_chains(&elastic.graph, &elastic.chain_results))
        } else {
            report::LaneCounts::default()
        },
        lanes: report::LaneCounts::of(graph, &pairing),
        graph_nodes: graph.len(),
        lines: code.lines().count(),
        generation_seconds: start.elapsed().as_secs_f64(),
    };
    Generated { code, report }
}
