//! The FMU's variables: a model's signals as FMI sees them. A signal's index in the model's
//! table (`psu6_model::signals`) is its value reference (and its place in ModelVariables).

use std::collections::{BTreeMap, BTreeSet};

use psu6_model::signals::{elastic, rigid, Key, Role, Table};
pub use psu6_model::signals::{Kind, Quantity, Unit, DEGREES_PER_RADIAN};

/// Which model an FMU packages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    Rigid,
    /// With continuous states: the actual pose and its rate.
    Elastic,
}

impl Model {
    pub fn table(self) -> Table {
        match self {
            Model::Rigid => rigid::TABLE,
            Model::Elastic => elastic::TABLE,
        }
    }

    /// The first parameter's value reference (parameters are last and contiguous).
    pub fn first_parameter(self) -> u32 {
        match self {
            Model::Rigid => rigid::PLATFORM_PARAMETERS.start as u32,
            Model::Elastic => elastic::PLATFORM_PARAMETERS.start as u32,
        }
    }
}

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
    /// For outputs and state derivatives: the groups they depend on.
    pub depends_on: &'static [Key],
    /// The smallest physical value, where there is one.
    pub min: Option<f64>,
    /// A continuous state.
    pub is_state: bool,
    /// For a state's derivative: the state's value reference.
    pub derivative_of: Option<u32>,
}

/// Every variable of `model`, in value-reference order (which is also modelDescription order).
pub fn table(model: Model) -> Vec<Variable> {
    let table = model.table();
    // Which group each group is the derivative of.
    let states: Vec<Key> = table.0.iter().filter(|g| g.role == Role::State).map(|g| g.key).collect();
    table
        .signals()
        .into_iter()
        .map(|s| {
            let derivative_of = states
                .iter()
                .find(|&&state| elastic::derivative(state) == Some(s.key))
                .map(|&state| (table.range(state).start + s.member) as u32);
            Variable {
                value_reference: s.index as u32,
                causality: match s.role {
                    Role::Time => Causality::Independent,
                    Role::Input => Causality::Input,
                    Role::Output => Causality::Output,
                    Role::Parameter => Causality::Parameter,
                    Role::State | Role::Local => Causality::Local,
                },
                is_state: s.role == Role::State,
                derivative_of,
                name: s.name,
                kind: s.kind,
                quantity: s.quantity,
                description: s.description,
                depends_on: s.depends_on,
                min: s.min,
            }
        })
        .collect()
}

/// Whether `v` is listed in ModelStructure: outputs and state derivatives.
pub fn is_unknown(v: &Variable) -> bool {
    v.causality == Causality::Output || v.derivative_of.is_some()
}

/// How an unknown depends on each of its [`dependencies`] (ModelStructure's `dependenciesKind`):
/// "constant" where the factor is a constant (a pose error on its actual and commanded pose, a
/// state's derivative that is itself a state), "dependent" otherwise.
pub fn dependency_kinds(
    model: Model,
    v: &Variable,
    at_initialization: bool,
    exact: &Dependencies,
) -> Vec<&'static str> {
    let linear = !at_initialization && (v.is_state || v.name.starts_with("pose_error_"));
    dependencies(model, v, at_initialization, exact)
        .iter()
        .map(|_| if linear { "constant" } else { "dependent" })
        .collect()
}

/// Per unknown's name, the names of the signals (inputs, states, parameters) it depends on.
pub type Dependencies = BTreeMap<String, BTreeSet<String>>;

/// Value references of what an unknown depends on: inputs and continuous states (in `Outputs`
/// and `Derivatives`), and with `at_initialization` inputs and parameters (in
/// `InitialUnknowns`), where the states are themselves computed from the inputs and parameters.
/// `exact` gives the signals of each unknown it lists; the others depend on their table groups.
pub fn dependencies(model: Model, v: &Variable, at_initialization: bool, exact: &Dependencies) -> Vec<u32> {
    let table = model.table();
    // A state that is another state's derivative (a rate) is known: it depends on itself.
    if v.is_state && !at_initialization {
        return vec![v.value_reference];
    }
    let everything_known: Vec<usize> = table
        .0
        .iter()
        .filter(|g| g.role == Role::Input || g.role == Role::Parameter)
        .flat_map(|g| table.range(g.key))
        .collect();
    let signals: Vec<usize> = match exact.get(&v.name) {
        Some(names) => {
            names.iter().map(|name| table.find(name).unwrap_or_else(|| panic!("{name} is a signal"))).collect()
        }
        None => v.depends_on.iter().flat_map(|&key| table.range(key)).collect(),
    };
    let mut refs: Vec<usize> = if v.is_state { everything_known.clone() } else { Vec::new() };
    for index in signals {
        let role = table.locate(index).expect("a signal").0.role;
        match role {
            Role::Input => refs.push(index),
            Role::Parameter if at_initialization => refs.push(index),
            Role::State if at_initialization => refs.extend(&everything_known),
            Role::State => refs.push(index),
            _ => {}
        }
    }
    let mut refs: Vec<u32> = refs.into_iter().map(|i| i as u32).collect();
    refs.sort_unstable();
    refs.dedup();
    refs
}
