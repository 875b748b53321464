//! Two chains side by side. The six chains' equations have the same shape with other numbers,
//! so the chains are matched in pairs and each pair of isomorphic operations becomes one
//! two-lane operation on a `Pair` (one SSE2 register on x86-64): half the instructions and half
//! the live registers for everything a chain computes on its own. Lanes are exact IEEE
//! operations, so the results equal the one-lane code bit for bit.

use std::collections::{HashMap, HashSet};

use crate::expr::{Expr, Graph, Node};
use crate::lagrange::Equations;

/// An operand of a two-lane operation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// The same scalar in both lanes.
    Shared(Expr),
    /// A constant per lane.
    Constants(f64, f64),
    /// An input per lane, packed into one pair: the same input of two chains (their slider
    /// commands `L1` and `L4`, say), never two different quantities.
    Inputs(Expr, Expr),
    /// Another two-lane value.
    Pair(usize),
}

/// A two-lane operation: lane 0 computes `lanes[0]`, lane 1 `lanes[1]`, both the same
/// operation (lane 0's node says which) on `operands`.
#[derive(Clone, Debug)]
pub struct LanePair {
    pub lanes: [Expr; 2],
    pub operands: Vec<Operand>,
}

/// Which nodes are computed two at a time.
#[derive(Default)]
pub struct Pairing {
    /// Every pair found; children before parents.
    pub pairs: Vec<LanePair>,
    /// The pairs worth emitting: those the chains' results reach.
    pub used: HashSet<usize>,
    /// The pair and lane that compute a node.
    pub owner: HashMap<Expr, (usize, usize)>,
    /// The matched chains (0-based), lane 0 first.
    pub matching: Vec<(usize, usize)>,
    /// Nodes in more than one used pair: matched with other partners in other results (a
    /// derivative's, say).
    pub in_several_pairs: HashSet<Expr>,
}

struct Matcher<'g> {
    graph: &'g Graph,
    memo: HashMap<(Expr, Expr), Option<Operand>>,
    pairs: Vec<LanePair>,
}

impl Matcher<'_> {
    /// How `a` (lane 0) and `b` (lane 1) can be computed together, if they can.
    fn operand(&mut self, a: Expr, b: Expr) -> Option<Operand> {
        if a == b {
            return Some(Operand::Shared(a));
        }
        if let (Some(x), Some(y)) = (self.graph.known_value(a), self.graph.known_value(b)) {
            return Some(Operand::Constants(x, y));
        }
        if self.same_input_of_two_chains(a, b) {
            return Some(Operand::Inputs(a, b));
        }
        if let Some(&known) = self.memo.get(&(a, b)) {
            return known;
        }
        let (na, nb) = (self.graph.node(a), self.graph.node(b));
        let operands = if !same_operation(na, nb) {
            None
        } else {
            let (ca, cb): (Vec<Expr>, Vec<Expr>) = (na.children().collect(), nb.children().collect());
            match na {
                Node::Add(..) | Node::Mul(..) => self.commutative(ca[0], ca[1], cb[0], cb[1]).map(|(x, y)| vec![x, y]),
                _ => ca.iter().zip(&cb).map(|(&x, &y)| self.operand(x, y)).collect(),
            }
        };
        let result = operands.map(|operands| {
            self.pairs.push(LanePair { lanes: [a, b], operands });
            Operand::Pair(self.pairs.len() - 1)
        });
        self.memo.insert((a, b), result);
        result
    }

    /// Inputs whose names differ only in the chain number (`L1_dot`, `L4_dot`).
    fn same_input_of_two_chains(&self, a: Expr, b: Expr) -> bool {
        let name = |e: Expr| {
            let symbol = self.graph.as_symbol(e).filter(|_| self.graph.is_input(e))?;
            Some(self.graph.symbol_name(symbol).replace(|c: char| c.is_ascii_digit(), ""))
        };
        matches!((name(a), name(b)), (Some(x), Some(y)) if x == y)
    }

    fn both(&mut self, a1: Expr, b1: Expr, a2: Expr, b2: Expr) -> Option<(Operand, Operand)> {
        let first = self.operand(a1, b1)?;
        Some((first, self.operand(a2, b2)?))
    }

    /// Operands of `+` or `×` in either order; a shared operand decides the order first.
    fn commutative(&mut self, a1: Expr, a2: Expr, b1: Expr, b2: Expr) -> Option<(Operand, Operand)> {
        let crossed_share = a1 == b2 || a2 == b1;
        if crossed_share {
            self.both(a1, b2, a2, b1).or_else(|| self.both(a1, b1, a2, b2))
        } else {
            self.both(a1, b1, a2, b2).or_else(|| self.both(a1, b2, a2, b1))
        }
    }

    /// The pairs that pairing `a` with `b` needs; where the two differ in shape, the pairs
    /// below that still match.
    fn collect(&mut self, a: Expr, b: Expr, used: &mut HashSet<usize>, seen: &mut HashSet<(Expr, Expr)>) {
        if !seen.insert((a, b)) {
            return;
        }
        match self.operand(a, b) {
            Some(Operand::Pair(id)) => self.mark(id, used),
            Some(_) => {}
            None => {
                let (na, nb) = (self.graph.node(a), self.graph.node(b));
                if same_operation(na, nb) {
                    let children: Vec<(Expr, Expr)> = na.children().zip(nb.children()).collect();
                    for (x, y) in children {
                        self.collect(x, y, used, seen);
                    }
                }
            }
        }
    }

    fn mark(&self, id: usize, used: &mut HashSet<usize>) {
        if used.insert(id) {
            for &operand in &self.pairs[id].operands {
                if let Operand::Pair(child) = operand {
                    self.mark(child, used);
                }
            }
        }
    }
}

/// The pairs for `eq`: every result a chain has on its own (guards, motion, Jacobian row, and
/// the force and moment it needs at its joint).
pub fn pair_equations(eq: &Equations) -> Pairing {
    pair_chains_and_sums(&eq.graph, &chain_results(eq), &eq.lane_sums)
}

fn chain_results(eq: &Equations) -> Vec<Vec<Expr>> {
    eq.chains
        .iter()
        .map(|c| {
            let scalars = [c.discriminant, c.root, c.s, c.s_dot, c.s_ddot];
            scalars.into_iter().chain(c.jacobian_row).chain(c.joint_force).chain(c.joint_moment).collect()
        })
        .collect()
}

impl Pairing {
    /// Whether every chain result of `eq` is computed in a pair.
    pub fn pairs_every_result(&self, eq: &Equations) -> bool {
        chain_results(eq).iter().flatten().all(|e| self.owner.contains_key(e) || eq.graph.known_value(*e).is_some())
    }
}

/// Whether `a` and `b` are one operation that a pair can compute: arithmetic of the same kind
/// (and power). Leaves are operands, not operations; sin and cos have no two-lane form.
fn same_operation(a: Node, b: Node) -> bool {
    match (a, b) {
        (Node::Powi(_, n), Node::Powi(_, m)) => n == m,
        (Node::Const(_) | Node::Symbol(_) | Node::Sin(_) | Node::Cos(_), _) => false,
        _ => std::mem::discriminant(&a) == std::mem::discriminant(&b),
    }
}

/// The pairs for `eq`'s chains as `matching` pairs them, with each chain's `extra` results
/// after its own (the derivatives' per-chain results, say).
/// `extra_sums` the derivatives' own [`Equations::lane_sums`].
pub fn pair_equations_with(
    eq: &Equations,
    (extra, extra_sums): (&[Vec<Expr>], &[(Expr, Expr)]),
    matching: &[(usize, usize)],
) -> Pairing {
    let results: Vec<Vec<Expr>> = chain_results(eq)
        .into_iter()
        .zip(extra)
        .map(|(own, extra)| own.into_iter().chain(extra.iter().copied()).collect())
        .collect();
    let mut matcher = Matcher { graph: &eq.graph, memo: HashMap::new(), pairs: Vec::new() };
    let gains: HashMap<(usize, usize), HashSet<usize>> =
        matching.iter().map(|&(i, j)| ((i, j), matcher.shared(&results[i], &results[j]))).collect();
    let sums: Vec<(Expr, Expr)> = eq.lane_sums.iter().chain(extra_sums).copied().collect();
    let summed = matcher.shared_sums(&sums);
    matcher.pairing(matching.to_vec(), &gains, summed)
}

/// Pairs the chains whose `results` (one list per chain, same order) match best, and finds the
/// operations they can share. Chains are matched so as to pair the most operations.
pub fn pair_chains(graph: &Graph, results: &[Vec<Expr>]) -> Pairing {
    pair_chains_and_sums(graph, results, &[])
}

/// [`pair_chains`], and the operations of `lane_sums` (sums over the chains of each lane, lane 0
/// and lane 1) that two lanes can compute.
fn pair_chains_and_sums(graph: &Graph, results: &[Vec<Expr>], lane_sums: &[(Expr, Expr)]) -> Pairing {
    let mut matcher = Matcher { graph, memo: HashMap::new(), pairs: Vec::new() };
    let n = results.len();
    let mut gains = HashMap::new();
    for i in 0..n {
        for j in i + 1..n {
            gains.insert((i, j), matcher.shared(&results[i], &results[j]));
        }
    }
    let matching = best_matching(&(0..n).collect::<Vec<_>>(), &|i, j| gains[&(i, j)].len()).1;
    let summed = matcher.shared_sums(lane_sums);
    matcher.pairing(matching, &gains, summed)
}

impl Matcher<'_> {
    /// The pairs two chains' results (in the same order) can share.
    fn shared(&mut self, a: &[Expr], b: &[Expr]) -> HashSet<usize> {
        let (mut used, mut seen) = (HashSet::new(), HashSet::new());
        for (&a, &b) in a.iter().zip(b) {
            self.collect(a, b, &mut used, &mut seen);
        }
        used
    }

    /// The pairs the lanes' sums over the chains can share.
    fn shared_sums(&mut self, lane_sums: &[(Expr, Expr)]) -> HashSet<usize> {
        let (lows, highs): (Vec<Expr>, Vec<Expr>) = lane_sums.iter().copied().unzip();
        self.shared(&lows, &highs)
    }

    /// The pairing of the chains as `matching` pairs them, from each pair's `gains`, with the
    /// pairs of the lanes' sums.
    fn pairing(
        self,
        matching: Vec<(usize, usize)>,
        gains: &HashMap<(usize, usize), HashSet<usize>>,
        summed: HashSet<usize>,
    ) -> Pairing {
        let mut used = summed;
        for pair in &matching {
            used.extend(&gains[pair]);
        }
        let mut owner = HashMap::new();
        let mut ids: Vec<usize> = used.iter().copied().collect();
        ids.sort_unstable();
        for id in ids {
            for (lane, &e) in self.pairs[id].lanes.iter().enumerate() {
                owner.entry(e).or_insert((id, lane));
            }
        }
        let mut pairs_of = HashMap::new();
        for &id in &used {
            for e in self.pairs[id].lanes {
                *pairs_of.entry(e).or_insert(0) += 1;
            }
        }
        let in_several_pairs = pairs_of.into_iter().filter(|&(_, n)| n > 1).map(|(e, _)| e).collect();
        Pairing { pairs: self.pairs, used, owner, matching, in_several_pairs }
    }
}

/// The perfect matching of `items` (an even number) with the largest total `gain`.
fn best_matching(items: &[usize], gain: &dyn Fn(usize, usize) -> usize) -> (usize, Vec<(usize, usize)>) {
    let Some((&first, rest)) = items.split_first() else {
        return (0, Vec::new());
    };
    let mut best = (0, Vec::new());
    for (k, &partner) in rest.iter().enumerate() {
        let others: Vec<usize> = rest.iter().enumerate().filter(|&(m, _)| m != k).map(|(_, &x)| x).collect();
        let (total, mut pairs) = best_matching(&others, gain);
        let total = total + gain(first, partner);
        if total > best.0 || best.1.is_empty() {
            pairs.insert(0, (first, partner));
            best = (total, pairs);
        }
    }
    best
}
