//! The FMU's variables: the rigid model's signals as FMI sees them. A signal's index in
//! `psu6_model::signals::rigid::TABLE` is its value reference (and its place in ModelVariables).

use psu6_model::signals::rigid::{self, TABLE};
use psu6_model::signals::{Key, Role};
pub use psu6_model::signals::{Kind, Quantity, Unit, DEGREES_PER_RADIAN};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Independent,
    Input,
    Output,
    /// Settable before initialization (variability fixed).
    Parameter,
    /// Neither input nor output: states and their derivatives.
    Local,
}

impl Causality {
    /// As the standards spell it.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Independent => "independent",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
            Causality::Local => "local",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub kind: Kind,
    pub quantity: Quantity,
    pub description: String,
    /// For outputs: the groups they depend on.
    pub depends_on: &'static [Key],
    /// The smallest physical value, where there is one.
    pub min: Option<f64>,
}

/// The ten platform parameters' value references start here.
pub const FIRST_PARAMETER: u32 = rigid::PLATFORM_PARAMETERS.start as u32;

/// Every variable, in value-reference order (which is also modelDescription order).
pub fn table() -> Vec<Variable> {
    TABLE
        .signals()
        .into_iter()
        .map(|s| Variable {
            value_reference: s.index as u32,
            causality: match s.role {
                Role::Time => Causality::Independent,
                Role::Input => Causality::Input,
                Role::Output => Causality::Output,
                Role::Parameter => Causality::Parameter,
                Role::State | Role::Local => Causality::Local,
            },
            name: s.name,
            kind: s.kind,
            quantity: s.quantity,
            description: s.description,
            depends_on: s.depends_on,
            min: s.min,
        })
        .collect()
}

/// Value references of what an output depends on: its inputs (in `Outputs`), and with
/// `at_initialization` its parameters too (in `InitialUnknowns`).
pub fn dependencies(v: &Variable, at_initialization: bool) -> Vec<u32> {
    let counted = |key: &&Key| match TABLE.locate(TABLE.range(**key).start).map(|(group, _)| group.role) {
        Some(Role::Input) => true,
        Some(Role::Parameter) => at_initialization,
        _ => false,
    };
    let mut refs: Vec<u32> =
        v.depends_on.iter().filter(counted).flat_map(|&key| TABLE.range(key)).map(|i| i as u32).collect();
    refs.sort_unstable();
    refs
}
