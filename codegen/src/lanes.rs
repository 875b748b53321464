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

/// Per matched pair of chains, the pairs their results can share.
type Gains = HashMap<(usize, usize), HashSet<usize>>;

struct Matcher<'g> {
    graph: &'g Graph,
    memo: HashMap<(Expr, Expr), Option<Operand>>,
    pairs: Vec<LanePair>,
    /// While the sums over the chains are matched: what new pairs may be made of.
    sums: Option<SumsMode>,
}

/// The sums over the chains pair only their own nodes, reading the chains' values out of the
/// pairs the chains already have: pairing a sum of lane 0's chains with one of lane 1's in
/// another order would pair the chains of other matched pairs.
struct SumsMode {
    /// The sums' nodes that no chain result reaches.
    nodes: HashSet<Expr>,
    /// The chains' pairs.
    used: HashSet<usize>,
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
        if let Some(mode) = &self.sums {
            let known = self.memo.get(&(a, b)).copied().flatten();
            if let Some(Operand::Pair(id)) = known.filter(|o| matches!(o, Operand::Pair(id) if mode.used.contains(id)))
            {
                return Some(Operand::Pair(id));
            }
            if !(mode.nodes.contains(&a) && mode.nodes.contains(&b)) {
                return None;
            }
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
    let mut matcher = Matcher { graph: &eq.graph, memo: HashMap::new(), pairs: Vec::new(), sums: None };
    let gains: Gains = matching.iter().map(|&(i, j)| ((i, j), matcher.shared(&results[i], &results[j]))).collect();
    let sums: Vec<(Expr, Expr)> = eq.lane_sums.iter().chain(extra_sums).copied().collect();
    let summed = matcher.shared_sums(&sums, &results, (matching, &gains));
    matcher.pairing(matching.to_vec(), &gains, summed)
}

/// The quads of the derivatives' `pairing` (see [`pair_pairs`]), over the chains' results and
/// their derivatives' (`extra`) as [`pair_equations_with`] pairs them.
pub fn quad_equations_with(eq: &Equations, extra: &[Vec<Expr>], pairing: &Pairing) -> Quads {
    let results: Vec<Vec<Expr>> = chain_results(eq)
        .into_iter()
        .zip(extra)
        .map(|(own, extra)| own.into_iter().chain(extra.iter().copied()).collect())
        .collect();
    pair_pairs(&eq.graph, pairing, &results)
}

/// Pairs the chains whose `results` (one list per chain, same order) match best, and finds the
/// operations they can share. Chains are matched so as to pair the most operations.
pub fn pair_chains(graph: &Graph, results: &[Vec<Expr>]) -> Pairing {
    pair_chains_and_sums(graph, results, &[])
}

/// [`pair_chains`], and the operations of `lane_sums` (sums over the chains of each lane, lane 0
/// and lane 1) that two lanes can compute.
fn pair_chains_and_sums(graph: &Graph, results: &[Vec<Expr>], lane_sums: &[(Expr, Expr)]) -> Pairing {
    let mut matcher = Matcher { graph, memo: HashMap::new(), pairs: Vec::new(), sums: None };
    let n = results.len();
    let mut gains = HashMap::new();
    for i in 0..n {
        for j in i + 1..n {
            gains.insert((i, j), matcher.shared(&results[i], &results[j]));
        }
    }
    let matching = best_matching(&(0..n).collect::<Vec<_>>(), &|i, j| gains[&(i, j)].len()).1;
    let summed = matcher.shared_sums(lane_sums, results, (&matching, &gains));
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

    /// The pairs the lanes' sums over the chains can share, the chains' `results` paired by
    /// `matching` with their `gains` (see [`SumsMode`]).
    fn shared_sums(
        &mut self,
        lane_sums: &[(Expr, Expr)],
        results: &[Vec<Expr>],
        (matching, gains): (&[(usize, usize)], &Gains),
    ) -> HashSet<usize> {
        let (lows, highs): (Vec<Expr>, Vec<Expr>) = lane_sums.iter().copied().unzip();
        let sums: Vec<Expr> = lows.iter().chain(&highs).copied().collect();
        let chains: Vec<Expr> = results.iter().flatten().copied().collect();
        let below: HashSet<Expr> = self.graph.reachable(&chains).into_iter().collect();
        let nodes = self.graph.reachable(&sums).into_iter().filter(|e| !below.contains(e)).collect();
        let used = matching.iter().flat_map(|pair| gains[pair].iter().copied()).collect();
        self.sums = Some(SumsMode { nodes, used });
        let shared = self.shared(&lows, &highs);
        self.sums = None;
        shared
    }

    /// The pairing of the chains as `matching` pairs them, from each pair's `gains`, with the
    /// pairs of the lanes' sums.
    fn pairing(self, matching: Vec<(usize, usize)>, gains: &Gains, summed: HashSet<usize>) -> Pairing {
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

/// An operand of a four-lane operation that is not another quad: four scalars, each a node or
/// a constant (lanes 0 and 1 of the low pair's operand, then the high pair's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lane {
    Node(Expr),
    Constant(f64),
}

/// An operand of a four-lane operation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuadOperand {
    /// Another quad.
    Quad(usize),
    /// Four scalars put together (a splat where they are one node).
    Lanes([Lane; 4]),
}

/// Two pairs computed together: `pairs[0]` in lanes 0 and 1, `pairs[1]` in lanes 2 and 3, the
/// same operation (the low pair's) on `operands`.
#[derive(Clone, Debug)]
pub struct QuadPair {
    pub pairs: [usize; 2],
    pub operands: Vec<QuadOperand>,
}

/// Which pairs are computed four lanes at a time: of two matched pairs of chains whose shapes
/// agree (the wind-tunnel rig's chains 2, 3, 5 and 6), each pair of isomorphic pair operations.
#[derive(Default)]
pub struct Quads {
    /// Children before parents.
    pub quads: Vec<QuadPair>,
    /// The quad and half (0 low, 1 high) that computes a pair.
    pub owner: HashMap<usize, (usize, usize)>,
}

impl Quads {
    pub fn is_empty(&self) -> bool {
        self.quads.is_empty()
    }
}

struct QuadMatcher<'a> {
    graph: &'a Graph,
    pairing: &'a Pairing,
    memo: HashMap<(usize, usize), Option<usize>>,
    quads: Vec<QuadPair>,
}

impl QuadMatcher<'_> {
    /// The quad of pairs `a` (low) and `b` (high), if their operations agree all the way down
    /// to operands that are quads or scalars.
    fn quad(&mut self, a: usize, b: usize) -> Option<usize> {
        if let Some(&known) = self.memo.get(&(a, b)) {
            return known;
        }
        let (pa, pb) = (&self.pairing.pairs[a], &self.pairing.pairs[b]);
        let several = |p: &LanePair| p.lanes.iter().any(|e| self.pairing.in_several_pairs.contains(e));
        let (na, nb) = (self.graph.node(pa.lanes[0]), self.graph.node(pb.lanes[0]));
        let operands = if several(pa) || several(pb) || !same_operation(na, nb) {
            None
        } else {
            let (oa, ob) = (pa.operands.clone(), pb.operands.clone());
            let direct = self.operands(&oa, &ob);
            match (direct, na) {
                (None, Node::Add(..) | Node::Mul(..)) => self.operands(&oa, &[ob[1], ob[0]]),
                (direct, _) => direct,
            }
        };
        let result = operands.map(|operands| {
            self.quads.push(QuadPair { pairs: [a, b], operands });
            self.quads.len() - 1
        });
        self.memo.insert((a, b), result);
        result
    }

    fn operands(&mut self, a: &[Operand], b: &[Operand]) -> Option<Vec<QuadOperand>> {
        a.iter().zip(b).map(|(&x, &y)| self.operand(x, y)).collect()
    }

    fn operand(&mut self, a: Operand, b: Operand) -> Option<QuadOperand> {
        let lanes = |o: Operand| -> Option<[Lane; 2]> {
            match o {
                Operand::Shared(e) => Some([Lane::Node(e); 2]),
                Operand::Constants(x, y) => Some([Lane::Constant(x), Lane::Constant(y)]),
                Operand::Inputs(x, y) => Some([Lane::Node(x), Lane::Node(y)]),
                Operand::Pair(_) => None,
            }
        };
        match (a, b) {
            (Operand::Pair(x), Operand::Pair(y)) => self.quad(x, y).map(QuadOperand::Quad),
            _ => {
                let (low, high) = (lanes(a)?, lanes(b)?);
                Some(QuadOperand::Lanes([low[0], low[1], high[0], high[1]]))
            }
        }
    }

    /// The quads that quading `a` with `b` needs; where the two differ somewhere below, the
    /// quads below that still match.
    fn collect(&mut self, a: usize, b: usize, used: &mut HashSet<usize>, seen: &mut HashSet<(usize, usize)>) {
        if !seen.insert((a, b)) {
            return;
        }
        if let Some(q) = self.quad(a, b) {
            self.mark(q, used);
            return;
        }
        let (pa, pb) = (&self.pairing.pairs[a], &self.pairing.pairs[b]);
        if !same_operation(self.graph.node(pa.lanes[0]), self.graph.node(pb.lanes[0])) {
            return;
        }
        let children: Vec<(usize, usize)> = pa
            .operands
            .iter()
            .zip(&pb.operands)
            .filter_map(|(x, y)| match (*x, *y) {
                (Operand::Pair(x), Operand::Pair(y)) => Some((x, y)),
                _ => None,
            })
            .collect();
        for (x, y) in children {
            self.collect(x, y, used, seen);
        }
    }

    fn mark(&self, id: usize, used: &mut HashSet<usize>) {
        if used.insert(id) {
            for operand in &self.quads[id].operands {
                if let QuadOperand::Quad(child) = *operand {
                    self.mark(child, used);
                }
            }
        }
    }
}

/// The quads of `pairing` for two of its matched pairs of chains, those (of every two) whose
/// `results` (one list per chain, the same order) give the most: the pairs of the low matched
/// pair in lanes 0 and 1, the high one's in 2 and 3.
pub fn pair_pairs(graph: &Graph, pairing: &Pairing, results: &[Vec<Expr>]) -> Quads {
    let m = &pairing.matching;
    let mut best: Option<(Vec<QuadPair>, HashSet<usize>)> = None;
    for (i, j) in (0..m.len()).flat_map(|i| (i + 1..m.len()).map(move |j| (i, j))) {
        let mut matcher = QuadMatcher { graph, pairing, memo: HashMap::new(), quads: Vec::new() };
        let (mut used, mut seen) = (HashSet::new(), HashSet::new());
        let ((a, b), (c, d)) = (m[i], m[j]);
        let pair_of = |x: Expr, y: Expr| {
            let pair = pairing.owner.get(&x).map(|&(p, _)| p);
            pair.filter(|&p| pairing.used.contains(&p) && pairing.pairs[p].lanes == [x, y])
        };
        let rows = results[a].iter().zip(&results[b]).zip(results[c].iter().zip(&results[d]));
        for ((&ea, &eb), (&ec, &ed)) in rows {
            if let (Some(low), Some(high)) = (pair_of(ea, eb), pair_of(ec, ed)) {
                matcher.collect(low, high, &mut used, &mut seen);
            }
        }
        if best.as_ref().is_none_or(|(_, u)| used.len() > u.len()) {
            best = Some((matcher.quads, used));
        }
    }
    let Some((all, used)) = best else { return Quads::default() };
    // Renumbered: the used ones only, children before parents as found.
    let mut ids: Vec<usize> = used.into_iter().collect();
    ids.sort_unstable();
    let renumber: HashMap<usize, usize> = ids.iter().enumerate().map(|(new, &old)| (old, new)).collect();
    let quads: Vec<QuadPair> = ids
        .iter()
        .map(|&id| {
            let q = &all[id];
            let operands = q
                .operands
                .iter()
                .map(|o| match *o {
                    QuadOperand::Quad(child) => QuadOperand::Quad(renumber[&child]),
                    lanes => lanes,
                })
                .collect();
            QuadPair { pairs: q.pairs, operands }
        })
        .collect();
    let mut owner = HashMap::new();
    for (id, q) in quads.iter().enumerate() {
        for (half, &pair) in q.pairs.iter().enumerate() {
            owner.entry(pair).or_insert((id, half));
        }
    }
    Quads { quads, owner }
}
