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

/// The equations to emit with their derivatives, and the pairs and quads of both.
struct Lanes {
    equations: lagrange::Equations,
    pairing: lanes::Pairing,
    derivatives: lagrange::InputDerivatives,
    derivative_pairing: lanes::Pairing,
    derivative_quads: lanes::Quads,
}

impl Lanes {
    /// `equations`' derivatives, and the pairs and quads of both.
    fn of(mut equations: lagrange::Equations) -> Lanes {
        let pairing = lanes::pair_equations(&equations);
        let derivatives = lagrange::InputDerivatives::of(&mut equations);
        // The derivatives' own pairs, for the chains as the equations pair them.
        let sums = (&derivatives.chain_results[..], &derivatives.lane_sums[..]);
        let derivative_pairing = lanes::pair_equations_with(&equations, sums, &pairing.matching);
        let derivative_quads = lanes::quad_equations_with(&equations, &derivatives.chain_results, &derivative_pairing);
        Lanes { equations, pairing, derivatives, derivative_pairing, derivative_quads }
    }

    /// Operations left in `evaluate` and in its derivatives (see [`operations_left`]).
    fn cost(&self) -> usize {
        let graph = &self.equations.graph;
        let roots = self.equations.results();
        let all: Vec<expr::Expr> = roots.iter().copied().chain(self.derivatives.roots()).collect();
        operations_left(graph, &roots, &self.pairing, &lanes::Quads::default())
            + operations_left(graph, &all, &self.derivative_pairing, &self.derivative_quads)
    }
}

/// Operations left in the code for `roots`: the flops not paired plus the paired operations,
/// less one for each quad (two paired operations in one).
fn operations_left(graph: &expr::Graph, roots: &[expr::Expr], pairing: &lanes::Pairing, quads: &lanes::Quads) -> usize {
    let lanes = report::LaneCounts::of(graph, pairing);
    (report::OpCounts::of(graph, roots).flops() + lanes.operations).saturating_sub(lanes.flops + quads.quads.len())
}

/// The equations to emit, their derivatives and their pairs and quads. With every number
/// folded in, chains whose numbers differ in where they are zero differ in shape and pair (or
/// quad) only in part; so the equations are derived again with lane constants where the
/// matched chains' numbers differ, and the cheaper of the two is kept (see [`Lanes::cost`]).
/// Both sum over the chains lane by lane of the matching.
fn equations_for_lanes(rig: &Rig) -> Lanes {
    let matching = lanes::pair_equations(&lagrange::derive(rig)).matching;
    let folded = Lanes::of(lagrange::derive_summed_for(rig, &matching));
    let uniform = Lanes::of(lagrange::derive_for_lanes(rig, &folded.pairing.matching));
    if uniform.cost() < folded.cost() {
        uniform
    } else {
        folded
    }
}

/// The elastic equations to emit: folded, or with all chains of one shape (lane constants) if
/// their pairs and quads then leave fewer operations in `elastic_evaluate`.
fn elastic_for_lanes(rig: &Rig) -> elastic::ElasticEquations {
    let cost = |eq: &elastic::ElasticEquations| {
        let pairing = lanes::pair_chains(&eq.graph, &eq.chain_results);
        let quads = lanes::pair_pairs(&eq.graph, &pairing, &eq.chain_results);
        operations_left(&eq.graph, &eq.first_stage(), &pairing, &quads)
    };
    let (folded, uniform) = (elastic::derive_elastic(rig), elastic::derive_elastic_for_lanes(rig));
    if cost(&uniform) < cost(&folded) {
        uniform
    } else {
        folded
    }
}

/// Derives and emits the code for `rig`; `source` names the geometry file in the output.
pub fn generate(rig: &Rig, source: &str) -> Generated {
    generate_with(rig, source, Options::default())
}

/// [`generate`] with explicit options.
pub fn generate_with(rig: &Rig, source: &str, options: Options) -> Generated {
    let start = Instant::now();
    let chosen = equations_for_lanes(rig);
    let Lanes { equations, derivatives, .. } = &chosen;
    let (none, no_quads) = (lanes::Pairing::default(), lanes::Quads::default());
    let (pairing, derivative_pairing, derivative_quads) = if options.pair_chains {
        (&chosen.pairing, &chosen.derivative_pairing, &chosen.derivative_quads)
    } else {
        (&none, &none, &no_quads)
    };
    let mut elastic = elastic_for_lanes(rig);
    let elastic_partials = elastic::ElasticPartials::of(&mut elastic);
    let code = emit::emit(
        rig,
        equations,
        (derivatives, derivative_pairing, derivative_quads),
        (&elastic, &elastic_partials),
        pairing,
        source,
    );
    let graph = &equations.graph;
    let roots = equations.results();
    let positions: Vec<_> = equations.chains.iter().map(|c| c.s).collect();
    let report = report::Report {
        rig: rig.name.clone(),
        evaluate: report::OpCounts::of(graph, &roots),
        derivatives: report::OpCounts::of(graph, &roots.iter().copied().chain(derivatives.roots()).collect::<Vec<_>>()),
        derivative_lanes: report::LaneCounts::of(graph, derivative_pairing),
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
        lanes: report::LaneCounts::of(graph, pairing),
        graph_nodes: graph.len(),
        lines: code.lines().count(),
        generation_seconds: start.elapsed().as_secs_f64(),
    };
    Generated { code, report }
}
