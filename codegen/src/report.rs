//! Operation counts of emitted code.

use std::fmt;

use crate::expr::{Expr, Graph, Node};
use crate::lanes::Pairing;

/// Flops of the kernel's `solve_transposed`, counted by running it on numbers that count
/// (comparisons, `abs` and `max` are not flops; the tolerance's one product is).
pub fn solve_flops() -> usize {
    use std::cell::Cell;
    use std::ops::{Add, Div, Mul, Sub};

    thread_local!(static FLOPS: Cell<usize> = const { Cell::new(0) });
    #[derive(Clone, Copy, PartialEq, PartialOrd)]
    struct Counted(f64);
    fn counted(value: f64) -> Counted {
        FLOPS.with(|f| f.set(f.get() + 1));
        Counted(value)
    }
    impl Add for Counted {
        type Output = Counted;
        fn add(self, other: Counted) -> Counted {
            counted(self.0 + other.0)
        }
    }
    impl Sub for Counted {
        type Output = Counted;
        fn sub(self, other: Counted) -> Counted {
            counted(self.0 - other.0)
        }
    }
    impl Mul for Counted {
        type Output = Counted;
        fn mul(self, other: Counted) -> Counted {
            counted(self.0 * other.0)
        }
    }
    impl Div for Counted {
        type Output = Counted;
        fn div(self, other: Counted) -> Counted {
            counted(self.0 / other.0)
        }
    }
    impl psu6_kernel::Real for Counted {
        fn from_f64(value: f64) -> Counted {
            Counted(value)
        }
        fn abs(self) -> Counted {
            Counted(self.0.abs())
        }
        fn max(self, other: Counted) -> Counted {
            Counted(self.0.max(other.0))
        }
    }
    // A regular matrix: every operation runs whatever the values (no data-dependent exits).
    let jacobian = std::array::from_fn(|i| std::array::from_fn(|j| Counted(if i == j { 2.0 } else { 0.1 })));
    FLOPS.with(|f| f.set(0));
    let solved = psu6_kernel::solve_transposed(&jacobian, &[Counted(1.0); 6]);
    assert!(solved.is_some(), "the counting matrix is regular");
    FLOPS.with(Cell::get)
}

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

impl fmt::Display for LaneCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let chains: Vec<String> = self.matching.iter().map(|(a, b)| format!("{a}+{b}")).collect();
        write!(
            f,
            "two lanes (chains {}): {} of the flops in {} paired operations",
            chains.join(", "),
            self.flops,
            self.operations
        )
    }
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
    /// `evaluate_derivatives`, before the 6×6 solve and J⁻ᵀ applied to its 24 right-hand sides.
    pub derivatives: OpCounts,
    pub derivative_lanes: LaneCounts,
    pub positions: OpCounts,
    /// `elastic_evaluate`: before the LDLᵀ solve, and the slider forces after it.
    pub elastic: OpCounts,
    pub elastic_forces: OpCounts,
    pub elastic_lanes: LaneCounts,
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
        let solve = solve_flops();
        writeln!(f, "  flops: {} + {} in the 6×6 solve = {}", e.flops(), solve, e.flops() + solve)?;
        if self.lanes.operations > 0 {
            writeln!(f, "  {}", self.lanes)?;
        }
        writeln!(
            f,
            "evaluate_derivatives (s, ṡ, s̈, J, Q and their ∂/∂ for the 24 inputs): {} flops, then the 6×6 solve and J⁻ᵀ applied to 24 right-hand sides",
            self.derivatives.flops()
        )?;
        if self.derivative_lanes.operations > 0 {
            writeln!(f, "  {}", self.derivative_lanes)?;
        }
        writeln!(f, "slider_positions: {} flops", self.positions.flops())?;
        write!(
            f,
            "elastic_evaluate (M, −R(0), N; then F): {} + {} flops, and the 6×6 LDLᵀ solve",
            self.elastic.flops(),
            self.elastic_forces.flops().saturating_sub(self.elastic.flops())
        )?;
        if self.elastic_lanes.operations > 0 {
            write!(f, "\n  {}", self.elastic_lanes)?;
        }
        Ok(())
    }
}
