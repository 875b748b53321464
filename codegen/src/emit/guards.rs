//! The checks emitted before results are used: every input finite, every chain reachable and
//! away from the strut-perpendicular singularity.

use proc_macro2::TokenStream;
use quote::quote;

use super::lower::{literal, Body};
use crate::expr::Expr;

/// A test on one value per chain, emitted as one branch once all six values are known, so the
/// body stays one basic block for the scheduler; the cold path names the first failing chain.
#[derive(Clone)]
pub struct Guard {
    /// `(chain, value)` in chain order, chains 1-based.
    pub values: Vec<(u8, Expr)>,
    pub kind: GuardKind,
}

#[derive(Clone, Copy)]
pub enum GuardKind {
    /// `discriminant >= 0`, else the chain is unreachable.
    Reach,
    /// `root > epsilon`, else the strut is perpendicular to the rail of the chain.
    Transversal { epsilon: f64 },
    /// `length² > epsilon`, else the elastic strut has collapsed.
    StrutLength { epsilon: f64 },
}

impl Guard {
    /// The guard restricted to the values in `needed` (sorted), if any are.
    pub fn within(&self, needed: &[Expr]) -> Option<Guard> {
        let values: Vec<(u8, Expr)> =
            self.values.iter().copied().filter(|(_, e)| needed.binary_search(e).is_ok()).collect();
        (!values.is_empty()).then_some(Guard { values, kind: self.kind })
    }

    /// The check; the values are emitted first.
    pub fn tokens(&self, body: &mut Body) -> TokenStream {
        let passes: Vec<TokenStream> = self
            .values
            .iter()
            .map(|&(_, e)| {
                let operand = body.scalar(e);
                match self.kind {
                    GuardKind::Reach => quote!((#operand >= 0.0)),
                    GuardKind::Transversal { epsilon } | GuardKind::StrutLength { epsilon } => {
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
            GuardKind::StrutLength { .. } => quote!(PoseError::CollapsedStrut { chain }),
        };
        quote! {
            if !(#(#passes)&*) {
                let chain = #(if !#first_passes { #first } else)* { #last };
                return Err(#error);
            }
        }
    }
}

/// The finiteness check of the inputs `reads` (labelled as users know them): one branch on the
/// hot path.
pub fn finiteness_check(reads: &[TokenStream], labels: &[String]) -> TokenStream {
    finiteness_check_naming(reads, first_non_finite(reads, labels))
}

/// The finiteness check of `reads` with `variable`, an `Option<&str>` expression, naming the
/// first non-finite one where the probe trips. The sum of finite values is finite or overflows
/// to ±∞, a non-finite value makes it ±∞ or NaN, so sum − sum ≠ 0 catches every non-finite
/// input with one compare (and, rarely, an overflowing sum, which `variable` lets through).
pub fn finiteness_check_naming(reads: &[TokenStream], variable: TokenStream) -> TokenStream {
    let probe = balanced(reads, &|a, b, single| if single { quote!(#a + #b) } else { quote!(#a + (#b)) });
    quote! {
        let finite_probe = #probe;
        if finite_probe - finite_probe != 0.0 {
            if let Some(variable) = #variable {
                return Err(PoseError::NonFinite { variable });
            }
        }
    }
}

/// `Some(label)` of the first of `reads` that is not finite, or None.
pub fn first_non_finite(reads: &[TokenStream], labels: &[String]) -> TokenStream {
    let (last_label, first_labels) = labels.split_last().expect("every function reads an input");
    let (last_read, first_reads) = reads.split_last().expect("every function reads an input");
    quote! {
        #(if !#first_reads.is_finite() { Some(#first_labels) } else)*
            if !#last_read.is_finite() { Some(#last_label) } else { None }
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
