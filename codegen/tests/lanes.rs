//! Matching chains and pairing their operations.

use psu6_codegen::expr::{Expr, Graph, Node};
use psu6_codegen::lanes::{pair_chains, pair_equations, pair_equations_with, Operand, Pairing};
use psu6_model::Rig;

fn operands(pairing: &Pairing, id: usize) -> Vec<Operand> {
    pairing.pairs[id].operands.clone()
}

#[test]
fn isomorphic_expressions_pair_with_their_constants_per_lane() {
    let mut g = Graph::new();
    let (x, y) = (g.symbol("x"), g.symbol("y"));
    let lane = |g: &mut Graph, c: f64, d: f64| {
        let cx = g.constant(c);
        let cx = g.mul(cx, x);
        let dy = g.constant(d);
        let dy = g.mul(dy, y);
        let sum = g.add(cx, dy);
        g.sqrt(sum)
    };
    let (a, b) = (lane(&mut g, 2.0, 3.0), lane(&mut g, 5.0, 7.0));
    let pairing = pair_chains(&g, &[vec![a], vec![b]]);
    assert_eq!(pairing.matching, vec![(0, 1)]);
    assert_eq!(pairing.used.len(), 4, "two products, their sum and its root");
    let (root, lane_of_a) = pairing.owner[&a];
    assert_eq!((lane_of_a, pairing.owner[&b]), (0, (root, 1)));
    assert!(matches!(g.node(a), Node::Sqrt(_)));
    let [Operand::Pair(sum)] = operands(&pairing, root)[..] else { panic!("{:?}", pairing.pairs[root]) };
    assert!(matches!(g.node(pairing.pairs[sum].lanes[0]), Node::Add(..)));
    let [Operand::Pair(first), Operand::Pair(_)] = operands(&pairing, sum)[..] else { panic!() };
    assert!(matches!(g.node(pairing.pairs[first].lanes[0]), Node::Mul(..)));
    assert_eq!(operands(&pairing, first), [Operand::Constants(2.0, 5.0), Operand::Shared(x)]);
}

#[test]
fn commutative_operands_pair_in_either_order() {
    let mut g = Graph::new();
    let (x, y) = (g.symbol("x"), g.symbol("y"));
    let scaled = |g: &mut Graph, c: f64, v| {
        let c = g.constant(c);
        g.mul(c, v)
    };
    // 2x + 3y in one lane, 7y + 5x in the other, built so that the operands sort crosswise.
    let (two_x, three_y) = (scaled(&mut g, 2.0, x), scaled(&mut g, 3.0, y));
    let a = g.add(two_x, three_y);
    let (seven_y, five_x) = (scaled(&mut g, 7.0, y), scaled(&mut g, 5.0, x));
    let b = g.add(seven_y, five_x);
    let pairing = pair_chains(&g, &[vec![a], vec![b]]);
    let (id, _) = pairing.owner[&a];
    let [Operand::Pair(p), Operand::Pair(q)] = operands(&pairing, id)[..] else { panic!() };
    assert_eq!((pairing.pairs[p].lanes, pairing.pairs[q].lanes), ([two_x, five_x], [three_y, seven_y]));

    // A shared operand sorted crosswise: m + s in one lane, s + m' in the other.
    let m = scaled(&mut g, 2.0, y);
    let s = g.sqrt(x);
    let m2 = scaled(&mut g, 9.0, y);
    let (a, b) = (g.add(m, s), g.add(s, m2));
    let pairing = pair_chains(&g, &[vec![a], vec![b]]);
    let (id, _) = pairing.owner[&a];
    let [Operand::Pair(p), Operand::Shared(shared)] = operands(&pairing, id)[..] else { panic!() };
    assert_eq!((pairing.pairs[p].lanes, shared), ([m, m2], s));
}

#[test]
fn results_that_differ_do_not_pair_but_matching_parts_below_do() {
    let mut g = Graph::new();
    let (x, y, z) = (g.symbol("x"), g.symbol("y"), g.symbol("z"));
    let (two, five) = (g.constant(2.0), g.constant(5.0));
    let (a1, b1) = (g.mul(two, x), g.mul(five, x));
    // Different symbols cannot share a register without gathering them; the products can.
    let (a, b) = (g.add(a1, y), g.add(b1, z));
    let pairing = pair_chains(&g, &[vec![a], vec![b]]);
    assert!(!pairing.owner.contains_key(&a) && !pairing.owner.contains_key(&b));
    assert_eq!(pairing.owner.get(&a1).map(|&(_, lane)| lane), Some(0));
    assert_eq!(pairing.owner.get(&b1).map(|&(_, lane)| lane), Some(1));
    // A different operation does not pair at all, nor below.
    let c = g.mul(b1, y);
    let pairing = pair_chains(&g, &[vec![a], vec![c]]);
    assert!(pairing.used.is_empty());
}

#[test]
fn the_wind_tunnel_rig_pairs_chains_of_equal_branch() {
    // Branches +1, −1, −1, +1, −1, −1: s = d·w ± root differ in shape, so 1 and 4 must pair.
    let eq = psu6_codegen::lagrange::derive(&Rig::wind_tunnel());
    let pairing = pair_equations(&eq);
    assert_eq!(pairing.matching.len(), 3);
    assert!(pairing.matching.contains(&(0, 3)), "{:?}", pairing.matching);
    for c in &eq.chains {
        for e in [c.s, c.s_dot, c.s_ddot, c.joint_force[0], c.jacobian_row[4]] {
            assert!(pairing.owner.contains_key(&e), "every chain result is paired");
        }
    }
}

#[test]
fn the_same_input_of_two_chains_packs_into_a_pair() {
    let mut g = Graph::new();
    let (l1, l4, x) = (g.symbol("L1_dot"), g.symbol("L4_dot"), g.symbol("x"));
    let (two, five) = (g.constant(2.0), g.constant(5.0));
    let (a, b) = (g.mul(two, l1), g.mul(five, l4));
    let pairing = pair_chains(&g, &[vec![a], vec![b]]);
    let (id, _) = pairing.owner[&a];
    assert_eq!(operands(&pairing, id), [Operand::Constants(2.0, 5.0), Operand::Inputs(l1, l4)]);
    // Another quantity is not packed with it.
    let c = g.mul(five, x);
    assert!(pair_chains(&g, &[vec![a], vec![c]]).used.is_empty());
}

/// Derived for the matched chains' lanes, the chains' forces and moments are summed lane by
/// lane: each lane's sum is one paired operation with the other lane's, in the equations and in
/// their derivatives.
#[test]
fn sums_over_the_chains_are_two_lanes_added() {
    let rig = Rig::wind_tunnel();
    let matching = pair_equations(&psu6_codegen::lagrange::derive(&rig)).matching;
    let mut eq = psu6_codegen::lagrange::derive_for_lanes(&rig, &matching);
    let pairing = pair_equations(&eq);
    assert_eq!(pairing.matching, matching);
    let paired = |pairing: &Pairing, sums: &[(Expr, Expr)]| {
        sums.iter()
            .filter(|&&(low, high)| {
                pairing.owner.get(&low).is_some_and(|&(pair, lane)| {
                    lane == 0 && pairing.pairs[pair].lanes == [low, high] && pairing.used.contains(&pair)
                })
            })
            .count()
    };
    assert_eq!(eq.lane_sums.len(), 6, "three force and three moment components");
    // The vertical force's lanes differ in shape: every chain's carries the same weight term,
    // which the engine collects where two chains' forces are added.
    assert_eq!(paired(&pairing, &eq.lane_sums), 5);
    let derivatives = psu6_codegen::lagrange::InputDerivatives::of(&mut eq);
    let varying: Vec<(Expr, Expr)> =
        derivatives.lane_sums.iter().copied().filter(|&(low, _)| eq.graph.known_value(low).is_none()).collect();
    let pairing = pair_equations_with(&eq, (&derivatives.chain_results, &derivatives.lane_sums), &matching);
    // Of the 144 (six components, 24 inputs), 48 are constants (the load's among them), and
    // where the engine collects terms across two chains the lanes differ in shape again.
    assert_eq!((varying.len(), paired(&pairing, &varying)), (96, 86));
    // In chain order, without a matching, nothing is summed by lanes.
    assert!(psu6_codegen::lagrange::derive(&rig).lane_sums.is_empty());
}
