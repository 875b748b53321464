//! Operation counts of emitted code.

use std::fmt;

use crate::expr::{Expr, Graph, Node};
use crate::lanes::Pairing;

/// Flops of the emitted `solve_transposed`: 6 divisions, 155 in the elimination, 36 in the back substitution
/// (the singularity test on the six pivots' magnitudes is comparisons, not counted).
pub const SOLVE_FLOPS: usize = 6 + 155 + 36;

/// Counts of the operations that `roots` need, each shared node once.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    pub adds: usize,
    pub muls: usize,
    pub negs: usize,
    pub divs: usize,
    pub sqrts: usize,
    /// sin and cos of one angle count once: they are emitted as one `sin_cos`.
    pub sin_cos: usize,
}

impl OpCounts {
    pub fn of(graph: &Graph, roots: &[Expr]) -> OpCounts {
        let mut counts = OpCounts::default();
        let order = graph.reachable(roots);
        for &e in &order {
            if graph.known_value(e).is_some() {
                continue; // emitted as a literal
            }
            match graph.node(e) {
                Node::Const(_) | Node::Symbol(_) => {}
                Node::Add(..) | Node::Sub(..) => counts.adds += 1,
                Node::Mul(..) => counts.muls += 1,
                Node::Powi(_, n) => counts.muls += n.unsigned_abs() as usize - 1,
                Node::Neg(_) => counts.negs += 1,
                Node::Div(..) => counts.divs += 1,
                Node::Sqrt(_) => counts.sqrts += 1,
                Node::Sin(a) => counts.sin_cos += 1 - usize::from(order.iter().any(|&x| graph.node(x) == Node::Cos(a))),
                Node::Cos(_) => counts.sin_cos += 1,
            }
        }
        counts
    }

    /// Arithmetic flops (negations are sign flips and not counted); sqrt, sin/cos count one each.
    pub fn flops(&self) -> usize {
        self.adds + self.muls + self.divs + self.sqrts + self.sin_cos
    }
}

/// What the two-lane code does in pairs.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LaneCounts {
    /// Matched chains, 1-based.
    pub matching: Vec<(usize, usize)>,
    /// Two-lane operations, and the flops they do (two per operation and lane pair).
    pub operations: usize,
    pub flops: usize,
}

impl LaneCounts {
    pub fn of(graph: &Graph, pairing: &Pairing) -> LaneCounts {
        // Counted as `OpCounts` counts the scalar operation.
        let flops_per_lane: usize = pairing
            .used
            .iter()
            .map(|&id| match graph.node(pairing.pairs[id].lanes[0]) {
                Node::Neg(_) => 0,
                Node::Powi(_, n) => n.unsigned_abs() as usize - 1,
                _ => 1,
            })
            .sum();
        LaneCounts {
            matching: pairing.matching.iter().map(|&(a, b)| (a + 1, b + 1)).collect(),
            operations: pairing.used.len(),
            flops: 2 * flops_per_lane,
        }
    }
}

/// What `psu6-codegen` reports for one geometry.
#[derive(Clone, Debug)]
pub struct Report {
    pub rig: String,
    /// Everything `evaluate` needs, before the 6×6 solve.
    pub evaluate: OpCounts,
    pub positions: OpCounts,
    pub lanes: LaneCounts,
    pub graph_nodes: usize,
    pub lines: usize,
    pub generation_seconds: f64,
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = &self.evaluate;
        writeln!(
            f,
            "rig `{}`: generated in {:.3} s, {} lines, {} DAG nodes",
            self.rig, self.generation_seconds, self.lines, self.graph_nodes
        )?;
        writeln!(
            f,
            "evaluate (s, ṡ, s̈, J, F): {} adds, {} muls, {} divs, {} sqrt, {} sin_cos, {} negations",
            e.adds, e.muls, e.divs, e.sqrts, e.sin_cos, e.negs
        )?;
        writeln!(f, "  flops: {} + {} in the 6×6 solve = {}", e.flops(), SOLVE_FLOPS, e.flops() + SOLVE_FLOPS)?;
        let lanes = &self.lanes;
        if lanes.operations > 0 {
            let chains: Vec<String> = lanes.matching.iter().map(|(a, b)| format!("{a}+{b}")).collect();
            writeln!(
                f,
                "  two lanes (chains {}): {} of the flops in {} paired operations",
                chains.join(", "),
                lanes.flops,
                lanes.operations
            )?;
        }
        write!(f, "slider_positions: {} flops", self.positions.flops())
    }
}
