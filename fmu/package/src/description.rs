//! modelDescription.xml for FMI 2.0 and FMI 3.0 (each co-simulation + model exchange), built
//! from the variable table and serialized with serde_xml_rs.

use serde::{Deserialize, Serialize};

pub use psu6_fmu::facts::LOG_CATEGORIES;

use crate::variables::{self, Causality, Dependencies, Kind, Model, Quantity, Variable, DEGREES_PER_RADIAN};

/// What differs between rigs and models.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// The model name and model identifier: the geometry's name, `_elastic` added for the
    /// elastic model.
    pub name: String,
    pub model: Model,
    /// From `psu6_fmu::facts::guid`.
    pub guid: String,
    /// Start values of the parameters, in table order.
    pub parameter_starts: Vec<f64>,
    pub description: String,
    pub generation_tool: String,
    /// xs:dateTime of the build, only where it is reproducible (from SOURCE_DATE_EPOCH).
    pub generation_date_and_time: Option<String>,
    /// What each output and state derivative depends on, by name, as the generator read it off
    /// the equations (`psu6_codegen::structure`); an unknown without an entry (the Booleans)
    /// depends on the groups its signal table names.
    pub dependencies: Dependencies,
}

impl Rig {
    /// The start value of parameter `v`.
    pub fn parameter_start(&self, v: &Variable) -> f64 {
        self.parameter_starts[(v.value_reference - self.model.first_parameter()) as usize]
    }

    pub fn variables(&self) -> Vec<Variable> {
        variables::table(self.model)
    }
}

/// Default experiment: 0 to 2 s with 1 ms steps (the paper's pitch case).
pub const START_TIME: f64 = 0.0;
pub const STOP_TIME: f64 = 2.0;
pub const STEP_SIZE: f64 = 1e-3;

/// Exact, shortest text of a double (Rust's `{:?}` round-trips and is a valid xs:double).
pub(crate) fn real(value: f64) -> String {
    format!("{value:?}")
}

fn ints(values: &[u32]) -> String {
    values.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit")]
    pub units: Vec<UnitXml>,
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct UnitXml {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "BaseUnit")]
    pub base: BaseUnit,
    #[serde(rename = "DisplayUnit", default, skip_serializing_if = "Vec::is_empty")]
    pub display: Vec<DisplayUnit>,
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default, skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    #[serde(rename = "@m", default, skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    #[serde(rename = "@s", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
    #[serde(rename = "@rad", default, skip_serializing_if = "Option::is_none")]
    pub rad: Option<i32>,
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@factor")]
    pub factor: String,
}

fn unit_definitions() -> UnitDefinitions {
    let exponent = |e: i32| (e != 0).then_some(e);
    UnitDefinitions {
        units: Quantity::WITH_UNITS
            .iter()
            .filter_map(|q| q.unit())
            .map(|u| UnitXml {
                name: u.name.to_string(),
                base: BaseUnit { kg: exponent(u.kg), m: exponent(u.m), s: exponent(u.s), rad: exponent(u.rad) },
                display: u
                    .display
                    .map(|name| DisplayUnit { name: name.to_string(), factor: real(DEGREES_PER_RADIAN) })
                    .into_iter()
                    .collect(),
            })
            .collect(),
    }
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@description")]
    pub description: String,
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct LogCategories {
    #[serde(rename = "Category")]
    pub categories: Vec<Category>,
}

fn log_categories() -> LogCategories {
    LogCategories {
        categories: LOG_CATEGORIES
            .iter()
            .map(|(name, description)| Category { name: name.to_string(), description: description.to_string() })
            .collect(),
    }
}

#[derive(Serialize, Deserialize, Debug, PartialEq)]
pub struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    pub start_time: String,
    #[serde(rename = "@stopTime")]
    pub stop_time: String,
    #[serde(rename = "@stepSize")]
    pub step_size: String,
}

fn default_experiment() -> DefaultExperiment {
    DefaultExperiment { start_time: real(START_TIME), stop_time: real(STOP_TIME), step_size: real(STEP_SIZE) }
}

fn variability(v: &Variable) -> &'static str {
    match (v.causality, v.kind) {
        (Causality::Parameter, _) => "fixed",
        (_, Kind::Boolean) => "discrete",
        _ => "continuous",
    }
}

/// Start value: 0 for inputs, the rig's value for parameters, none for the rest.
fn start(v: &Variable, rig: &Rig) -> Option<String> {
    match v.causality {
        Causality::Input => Some(real(0.0)),
        Causality::Parameter => Some(real(rig.parameter_start(v))),
        _ => None,
    }
}

fn initial(v: &Variable) -> Option<String> {
    (v.causality == Causality::Parameter).then(|| "exact".to_string())
}

fn declared_type(v: &Variable) -> Option<String> {
    v.quantity.name().map(str::to_string)
}

/// Parses XML text back into `T` (for tests and tools).
pub fn parse<T: for<'de> Deserialize<'de>>(xml: &str) -> Result<T, String> {
    serde_xml_rs::from_str(xml).map_err(|e| e.to_string())
}

/// Indented, one element a line: importers report errors by line.
pub(crate) fn serialize<T: Serialize>(value: &T) -> String {
    let emitter = xml::EmitterConfig::new().perform_indent(true).indent_string("  ");
    let mut text =
        serde_xml_rs::SerdeXml::new().emitter(emitter).to_string(value).expect("the modelDescription types serialize");
    text.push('\n');
    text
}

/// `seconds` since 1970 as xs:dateTime in UTC (days to a civil date: H. Hinnant's algorithm).
pub fn date_and_time(seconds: u64) -> String {
    let (days, second_of_day) = ((seconds / 86_400) as i64, seconds % 86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z - era * 146_097;
    let year_of_era = (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let mp = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    let (hour, minute, second) = (second_of_day / 3600, second_of_day / 60 % 60, second_of_day % 60);
    format!("{year:04}-{month:02}-{day:02}T{hour:02}:{minute:02}:{second:02}Z")
}

pub mod fmi2 {
    //! FMI 2.0: one modelDescription for co-simulation and model exchange.

    use super::*;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(rename = "fmiModelDescription")]
    pub struct ModelDescription {
        #[serde(rename = "@fmiVersion")]
        pub fmi_version: String,
        #[serde(rename = "@modelName")]
        pub model_name: String,
        #[serde(rename = "@guid")]
        pub guid: String,
        #[serde(rename = "@description")]
        pub description: String,
        #[serde(rename = "@generationTool")]
        pub generation_tool: String,
        #[serde(rename = "@generationDateAndTime", default, skip_serializing_if = "Option::is_none")]
        pub generation_date_and_time: Option<String>,
        #[serde(rename = "@variableNamingConvention")]
        pub variable_naming_convention: String,
        #[serde(rename = "@numberOfEventIndicators")]
        pub number_of_event_indicators: u32,
        #[serde(rename = "ModelExchange")]
        pub model_exchange: ModelExchange,
        #[serde(rename = "CoSimulation")]
        pub co_simulation: CoSimulation,
        #[serde(rename = "UnitDefinitions")]
        pub unit_definitions: UnitDefinitions,
        #[serde(rename = "TypeDefinitions")]
        pub type_definitions: TypeDefinitions,
        #[serde(rename = "LogCategories")]
        pub log_categories: LogCategories,
        #[serde(rename = "DefaultExperiment")]
        pub default_experiment: DefaultExperiment,
        #[serde(rename = "ModelVariables")]
        pub model_variables: ModelVariables,
        #[serde(rename = "ModelStructure")]
        pub model_structure: ModelStructure,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelExchange {
        #[serde(rename = "@modelIdentifier")]
        pub model_identifier: String,
        #[serde(rename = "@completedIntegratorStepNotNeeded")]
        pub completed_integrator_step_not_needed: bool,
        #[serde(rename = "@canGetAndSetFMUstate")]
        pub can_get_and_set_fmu_state: bool,
        #[serde(rename = "@canSerializeFMUstate")]
        pub can_serialize_fmu_state: bool,
        #[serde(rename = "@canNotUseMemoryManagementFunctions")]
        pub can_not_use_memory_management_functions: bool,
        #[serde(rename = "@providesDirectionalDerivative")]
        pub provides_directional_derivative: bool,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct CoSimulation {
        #[serde(rename = "@modelIdentifier")]
        pub model_identifier: String,
        #[serde(rename = "@canHandleVariableCommunicationStepSize")]
        pub can_handle_variable_communication_step_size: bool,
        #[serde(rename = "@canGetAndSetFMUstate")]
        pub can_get_and_set_fmu_state: bool,
        #[serde(rename = "@canSerializeFMUstate")]
        pub can_serialize_fmu_state: bool,
        #[serde(rename = "@canNotUseMemoryManagementFunctions")]
        pub can_not_use_memory_management_functions: bool,
        #[serde(rename = "@providesDirectionalDerivative")]
        pub provides_directional_derivative: bool,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct TypeDefinitions {
        #[serde(rename = "SimpleType")]
        pub types: Vec<SimpleType>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct SimpleType {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "Real")]
        pub real: RealType,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct RealType {
        #[serde(rename = "@quantity")]
        pub quantity: String,
        #[serde(rename = "@unit")]
        pub unit: String,
        #[serde(rename = "@displayUnit", default, skip_serializing_if = "Option::is_none")]
        pub display_unit: Option<String>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelVariables {
        #[serde(rename = "ScalarVariable")]
        pub variables: Vec<ScalarVariable>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ScalarVariable {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@valueReference")]
        pub value_reference: u32,
        #[serde(rename = "@description")]
        pub description: String,
        #[serde(rename = "@causality")]
        pub causality: String,
        #[serde(rename = "@variability")]
        pub variability: String,
        #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
        pub initial: Option<String>,
        #[serde(rename = "#content")]
        pub value: Value,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub enum Value {
        Real(Real),
        Boolean(Boolean),
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Real {
        #[serde(rename = "@declaredType", default, skip_serializing_if = "Option::is_none")]
        pub declared_type: Option<String>,
        #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
        pub start: Option<String>,
        #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
        pub min: Option<String>,
        /// 1-based index of the state this is the derivative of.
        #[serde(rename = "@derivative", default, skip_serializing_if = "Option::is_none")]
        pub derivative: Option<u32>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Boolean {}

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelStructure {
        #[serde(rename = "Outputs")]
        pub outputs: Unknowns,
        #[serde(rename = "Derivatives", default, skip_serializing_if = "Option::is_none")]
        pub derivatives: Option<Unknowns>,
        #[serde(rename = "InitialUnknowns")]
        pub initial_unknowns: Unknowns,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Unknowns {
        #[serde(rename = "Unknown")]
        pub unknowns: Vec<Unknown>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Unknown {
        /// 1-based index into ModelVariables.
        #[serde(rename = "@index")]
        pub index: u32,
        #[serde(rename = "@dependencies")]
        pub dependencies: String,
        #[serde(rename = "@dependenciesKind")]
        pub dependencies_kind: String,
    }

    pub fn model_description(rig: &Rig) -> ModelDescription {
        let table = rig.variables();
        // Index = value reference + 1: the table is in value-reference order from 0.
        let index = |vr: u32| vr + 1;
        let unknown = |v: &Variable, at_initialization: bool| Unknown {
            index: index(v.value_reference),
            dependencies: ints(
                &variables::dependencies(rig.model, v, at_initialization, &rig.dependencies)
                    .into_iter()
                    .map(index)
                    .collect::<Vec<_>>(),
            ),
            dependencies_kind: variables::dependency_kinds(rig.model, v, at_initialization, &rig.dependencies)
                .join(" "),
        };
        let outputs = Unknowns {
            unknowns: table.iter().filter(|v| v.causality == Causality::Output).map(|v| unknown(v, false)).collect(),
        };
        // In the order of the states they are the derivatives of: that is the state vector.
        let mut derivatives: Vec<&Variable> = table.iter().filter(|v| v.derivative_of.is_some()).collect();
        derivatives.sort_by_key(|v| v.derivative_of);
        let derivatives = (!derivatives.is_empty())
            .then(|| Unknowns { unknowns: derivatives.iter().map(|v| unknown(v, false)).collect() });
        // Outputs, states and derivatives, in index order.
        let initial_unknowns = Unknowns {
            unknowns: table
                .iter()
                .filter(|v| v.causality == Causality::Output || v.is_state || v.derivative_of.is_some())
                .map(|v| unknown(v, true))
                .collect(),
        };
        ModelDescription {
            fmi_version: "2.0".into(),
            model_name: rig.name.clone(),
            guid: rig.guid.clone(),
            description: rig.description.clone(),
            generation_tool: rig.generation_tool.clone(),
            generation_date_and_time: rig.generation_date_and_time.clone(),
            variable_naming_convention: "flat".into(),
            number_of_event_indicators: 0,
            model_exchange: ModelExchange {
                model_identifier: rig.name.clone(),
                completed_integrator_step_not_needed: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                can_not_use_memory_management_functions: true,
                provides_directional_derivative: true,
            },
            co_simulation: CoSimulation {
                model_identifier: rig.name.clone(),
                can_handle_variable_communication_step_size: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                can_not_use_memory_management_functions: true,
                provides_directional_derivative: true,
            },
            unit_definitions: unit_definitions(),
            type_definitions: TypeDefinitions {
                types: Quantity::WITH_UNITS
                    .iter()
                    .map(|q| {
                        let unit = q.unit().expect("quantities with units");
                        SimpleType {
                            name: q.name().expect("named").to_string(),
                            real: RealType {
                                quantity: q.name().expect("named").to_string(),
                                unit: unit.name.to_string(),
                                display_unit: unit.display.map(str::to_string),
                            },
                        }
                    })
                    .collect(),
            },
            log_categories: log_categories(),
            default_experiment: default_experiment(),
            model_variables: ModelVariables {
                variables: table
                    .iter()
                    .map(|v| ScalarVariable {
                        name: v.name.clone(),
                        value_reference: v.value_reference,
                        description: v.description.clone(),
                        causality: v.causality.name().into(),
                        variability: variability(v).into(),
                        initial: initial(v),
                        value: match v.kind {
                            Kind::Real => Value::Real(Real {
                                declared_type: declared_type(v),
                                start: start(v, rig),
                                min: v.min.map(real),
                                derivative: v.derivative_of.map(index),
                            }),
                            Kind::Boolean => Value::Boolean(Boolean {}),
                        },
                    })
                    .collect(),
            },
            model_structure: ModelStructure { outputs, derivatives, initial_unknowns },
        }
    }

    pub fn xml(rig: &Rig) -> String {
        serialize(&model_description(rig))
    }
}

pub mod fmi3 {
    //! FMI 3.0 model exchange and co-simulation.

    use super::*;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(rename = "fmiModelDescription")]
    pub struct ModelDescription {
        #[serde(rename = "@fmiVersion")]
        pub fmi_version: String,
        #[serde(rename = "@modelName")]
        pub model_name: String,
        #[serde(rename = "@instantiationToken")]
        pub instantiation_token: String,
        #[serde(rename = "@description")]
        pub description: String,
        #[serde(rename = "@generationTool")]
        pub generation_tool: String,
        #[serde(rename = "@generationDateAndTime", default, skip_serializing_if = "Option::is_none")]
        pub generation_date_and_time: Option<String>,
        #[serde(rename = "@variableNamingConvention")]
        pub variable_naming_convention: String,
        #[serde(rename = "ModelExchange")]
        pub model_exchange: ModelExchange,
        #[serde(rename = "CoSimulation")]
        pub co_simulation: CoSimulation,
        #[serde(rename = "UnitDefinitions")]
        pub unit_definitions: UnitDefinitions,
        #[serde(rename = "TypeDefinitions")]
        pub type_definitions: TypeDefinitions,
        #[serde(rename = "LogCategories")]
        pub log_categories: LogCategories,
        #[serde(rename = "DefaultExperiment")]
        pub default_experiment: DefaultExperiment,
        #[serde(rename = "ModelVariables")]
        pub model_variables: ModelVariables,
        #[serde(rename = "ModelStructure")]
        pub model_structure: ModelStructure,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelExchange {
        #[serde(rename = "@modelIdentifier")]
        pub model_identifier: String,
        #[serde(rename = "@needsCompletedIntegratorStep")]
        pub needs_completed_integrator_step: bool,
        #[serde(rename = "@canGetAndSetFMUState")]
        pub can_get_and_set_fmu_state: bool,
        #[serde(rename = "@canSerializeFMUState")]
        pub can_serialize_fmu_state: bool,
        #[serde(rename = "@providesDirectionalDerivatives")]
        pub provides_directional_derivatives: bool,
        #[serde(rename = "@providesAdjointDerivatives")]
        pub provides_adjoint_derivatives: bool,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct CoSimulation {
        #[serde(rename = "@modelIdentifier")]
        pub model_identifier: String,
        #[serde(rename = "@canHandleVariableCommunicationStepSize")]
        pub can_handle_variable_communication_step_size: bool,
        #[serde(rename = "@canGetAndSetFMUState")]
        pub can_get_and_set_fmu_state: bool,
        #[serde(rename = "@canSerializeFMUState")]
        pub can_serialize_fmu_state: bool,
        #[serde(rename = "@providesDirectionalDerivatives")]
        pub provides_directional_derivatives: bool,
        #[serde(rename = "@providesAdjointDerivatives")]
        pub provides_adjoint_derivatives: bool,
        #[serde(rename = "@hasEventMode")]
        pub has_event_mode: bool,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct TypeDefinitions {
        #[serde(rename = "Float64Type")]
        pub types: Vec<Float64Type>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Float64Type {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@quantity")]
        pub quantity: String,
        #[serde(rename = "@unit")]
        pub unit: String,
        #[serde(rename = "@displayUnit", default, skip_serializing_if = "Option::is_none")]
        pub display_unit: Option<String>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelVariables {
        #[serde(rename = "#content")]
        pub variables: Vec<Variable3>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub enum Variable3 {
        Float64(Float64),
        Boolean(Boolean),
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Float64 {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@valueReference")]
        pub value_reference: u32,
        #[serde(rename = "@description")]
        pub description: String,
        #[serde(rename = "@causality")]
        pub causality: String,
        #[serde(rename = "@variability")]
        pub variability: String,
        #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
        pub initial: Option<String>,
        #[serde(rename = "@declaredType", default, skip_serializing_if = "Option::is_none")]
        pub declared_type: Option<String>,
        #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
        pub start: Option<String>,
        #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
        pub min: Option<String>,
        /// Value reference of the state this is the derivative of.
        #[serde(rename = "@derivative", default, skip_serializing_if = "Option::is_none")]
        pub derivative: Option<u32>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Boolean {
        #[serde(rename = "@name")]
        pub name: String,
        #[serde(rename = "@valueReference")]
        pub value_reference: u32,
        #[serde(rename = "@description")]
        pub description: String,
        #[serde(rename = "@causality")]
        pub causality: String,
        #[serde(rename = "@variability")]
        pub variability: String,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct ModelStructure {
        #[serde(rename = "#content")]
        pub unknowns: Vec<Unknown>,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub enum Unknown {
        Output(Dependency),
        ContinuousStateDerivative(Dependency),
        InitialUnknown(Dependency),
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    pub struct Dependency {
        #[serde(rename = "@valueReference")]
        pub value_reference: u32,
        #[serde(rename = "@dependencies")]
        pub dependencies: String,
        #[serde(rename = "@dependenciesKind")]
        pub dependencies_kind: String,
    }

    pub fn model_description(rig: &Rig) -> ModelDescription {
        let table = rig.variables();
        let outputs = || table.iter().filter(|v| v.causality == Causality::Output);
        let dependency = |v: &Variable, at_initialization| Dependency {
            value_reference: v.value_reference,
            dependencies: ints(&variables::dependencies(rig.model, v, at_initialization, &rig.dependencies)),
            dependencies_kind: variables::dependency_kinds(rig.model, v, at_initialization, &rig.dependencies)
                .join(" "),
        };
        let mut unknowns: Vec<Unknown> = outputs().map(|v| Unknown::Output(dependency(v, false))).collect();
        let mut derivatives: Vec<&Variable> = table.iter().filter(|v| v.derivative_of.is_some()).collect();
        derivatives.sort_by_key(|v| v.derivative_of);
        unknowns.extend(derivatives.iter().map(|v| Unknown::ContinuousStateDerivative(dependency(v, false))));
        let initial_unknowns =
            table.iter().filter(|v| v.causality == Causality::Output || v.is_state || v.derivative_of.is_some());
        unknowns.extend(initial_unknowns.map(|v| Unknown::InitialUnknown(dependency(v, true))));
        ModelDescription {
            fmi_version: "3.0".into(),
            model_name: rig.name.clone(),
            instantiation_token: rig.guid.clone(),
            description: rig.description.clone(),
            generation_tool: rig.generation_tool.clone(),
            generation_date_and_time: rig.generation_date_and_time.clone(),
            variable_naming_convention: "flat".into(),
            model_exchange: ModelExchange {
                model_identifier: rig.name.clone(),
                needs_completed_integrator_step: false,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivatives: true,
                provides_adjoint_derivatives: true,
            },
            co_simulation: CoSimulation {
                model_identifier: rig.name.clone(),
                can_handle_variable_communication_step_size: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivatives: true,
                provides_adjoint_derivatives: true,
                has_event_mode: false,
            },
            unit_definitions: unit_definitions(),
            type_definitions: TypeDefinitions {
                types: Quantity::WITH_UNITS
                    .iter()
                    .map(|q| {
                        let unit = q.unit().expect("quantities with units");
                        Float64Type {
                            name: q.name().expect("named").to_string(),
                            quantity: q.name().expect("named").to_string(),
                            unit: unit.name.to_string(),
                            display_unit: unit.display.map(str::to_string),
                        }
                    })
                    .collect(),
            },
            log_categories: log_categories(),
            default_experiment: default_experiment(),
            model_variables: ModelVariables {
                variables: table
                    .iter()
                    .map(|v| match v.kind {
                        Kind::Real => Variable3::Float64(Float64 {
                            name: v.name.clone(),
                            value_reference: v.value_reference,
                            description: v.description.clone(),
                            causality: v.causality.name().into(),
                            variability: variability(v).into(),
                            initial: initial(v),
                            declared_type: declared_type(v),
                            start: start(v, rig),
                            min: v.min.map(real),
                            derivative: v.derivative_of,
                        }),
                        Kind::Boolean => Variable3::Boolean(Boolean {
                            name: v.name.clone(),
                            value_reference: v.value_reference,
                            description: v.description.clone(),
                            causality: v.causality.name().into(),
                            variability: variability(v).into(),
                        }),
                    })
                    .collect(),
            },
            model_structure: ModelStructure { unknowns },
        }
    }

    pub fn xml(rig: &Rig) -> String {
        serialize(&model_description(rig))
    }
}
