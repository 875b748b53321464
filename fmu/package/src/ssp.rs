//! The rig as an SSP 1.0 package (System Structure and Parameterization): its FMI 2 FMUs as
//! components of one system, with their inputs and outputs as connectors with units, and one
//! parameter set (`.ssv`) per payload, so that choosing an aircraft model in an engine means
//! choosing a set.
//!
//! How a set is chosen differs between engines, so the package serves each way:
//! - `SystemStructure.ssd`, the default variant, binds every set to each component, the rig's
//!   own payload first and again last. Ecos chooses a binding by its set's name
//!   (`init(parameter_set=...)`); libcosim applies the first by default; a tool that applies
//!   the bindings in order, as SSP reads them, ends with the rig's own, so every default agrees.
//! - `<payload>.ssd`, one variant per payload, binds that set alone: what libcosim's C API
//!   (`cosim_ssp_execution_create` on the `.ssd`) and any SSP tool loads as that payload.
//!
//! The connectors are the components' own. libcosim 0.0.6 and Ecos 0.7.2 both reject a
//! connection that ends at a connector of the system ("No such node (<xmlattr>.startElement)",
//! "No element named: "), so the variants they load have none; `Subsystem.ssd` has them, for
//! tools that nest the package.

use serde::Serialize;

use crate::description::{real, serialize, START_TIME, STEP_SIZE, STOP_TIME};
use crate::variables::{self, Causality, Kind, Model, Quantity, Unit};

const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// The name of the default variant, the one engines load from an `.ssp`.
pub const DEFAULT_VARIANT: &str = "SystemStructure.ssd";
/// The default variant with the system's own connectors, for a tool that nests the package in
/// a larger system: the inputs once (to every component), each component's outputs (the
/// elastic ones prefixed `elastic_`), all with units.
pub const SUBSYSTEM_VARIANT: &str = "Subsystem.ssd";

/// An FMU in the package: the component's name and the FMU's file name in `resources/`.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub name: String,
    pub fmu: String,
    pub model: Model,
}

/// A named payload: the platform parameters' values in the models' order (`PlatformInertia::values`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub platform: [f64; 10],
}

impl ParameterSet {
    /// Its file in the package.
    pub fn file(&self) -> String {
        format!("resources/{}.ssv", self.name)
    }
}

#[derive(Serialize)]
#[serde(rename = "ssd:SystemStructureDescription")]
struct Description {
    #[serde(rename = "@xmlns:ssd")]
    ssd: &'static str,
    #[serde(rename = "@xmlns:ssc")]
    ssc: &'static str,
    #[serde(rename = "@xmlns:osp")]
    osp: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "ssd:System")]
    system: System,
    #[serde(rename = "ssd:Units")]
    units: Units,
    #[serde(rename = "ssd:DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Serialize)]
struct System {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "ssd:Connectors", skip_serializing_if = "Option::is_none")]
    connectors: Option<Connectors>,
    #[serde(rename = "ssd:Elements")]
    elements: Elements,
    #[serde(rename = "ssd:Connections", skip_serializing_if = "Option::is_none")]
    connections: Option<Connections>,
}

#[derive(Serialize)]
struct Connections {
    #[serde(rename = "ssd:Connection")]
    connections: Vec<Connection>,
}

/// An end without an element is the system's own connector.
#[derive(Serialize)]
struct Connection {
    #[serde(rename = "@startElement", skip_serializing_if = "Option::is_none")]
    start_element: Option<String>,
    #[serde(rename = "@startConnector")]
    start_connector: String,
    #[serde(rename = "@endElement", skip_serializing_if = "Option::is_none")]
    end_element: Option<String>,
    #[serde(rename = "@endConnector")]
    end_connector: String,
}

#[derive(Serialize)]
struct Elements {
    #[serde(rename = "ssd:Component")]
    components: Vec<ComponentXml>,
}

#[derive(Serialize)]
struct ComponentXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@type")]
    mime_type: &'static str,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "ssd:Connectors")]
    connectors: Connectors,
    #[serde(rename = "ssd:ParameterBindings")]
    bindings: ParameterBindings,
}

#[derive(Serialize)]
struct Connectors {
    #[serde(rename = "ssd:Connector")]
    connectors: Vec<Connector>,
}

#[derive(Serialize)]
struct Connector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind")]
    kind: &'static str,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "#content")]
    value: ConnectorType,
}

#[derive(Serialize)]
enum ConnectorType {
    #[serde(rename = "ssc:Real")]
    Real(RealType),
    #[serde(rename = "ssc:Boolean")]
    Boolean(BooleanType),
}

#[derive(Serialize)]
struct RealType {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
}

#[derive(Serialize)]
struct BooleanType {}

#[derive(Serialize)]
struct ParameterBindings {
    #[serde(rename = "ssd:ParameterBinding")]
    bindings: Vec<ParameterBinding>,
}

#[derive(Serialize)]
struct ParameterBinding {
    #[serde(rename = "@type")]
    mime_type: &'static str,
    #[serde(rename = "@source")]
    source: String,
}

#[derive(Serialize)]
struct Units {
    #[serde(rename = "ssc:Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssc:BaseUnit")]
    base: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "ssd:Annotations")]
    annotations: Annotations,
}

/// libcosim's step size, so that `from_ssp_file` needs none (its own annotation type).
#[derive(Serialize)]
struct Annotations {
    #[serde(rename = "ssc:Annotation")]
    annotation: OspAnnotation,
}

#[derive(Serialize)]
struct OspAnnotation {
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "osp:Algorithm")]
    algorithm: OspAlgorithm,
}

#[derive(Serialize)]
struct OspAlgorithm {
    #[serde(rename = "osp:FixedStepAlgorithm")]
    fixed_step: FixedStep,
}

#[derive(Serialize)]
struct FixedStep {
    #[serde(rename = "@baseStepSize")]
    base_step_size: String,
}

#[derive(Serialize)]
#[serde(rename = "ssv:ParameterSet")]
struct ParameterValues {
    #[serde(rename = "@xmlns:ssv")]
    ssv: &'static str,
    #[serde(rename = "@xmlns:ssc")]
    ssc: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "ssv:Parameters")]
    parameters: Parameters,
    #[serde(rename = "ssv:Units")]
    units: Units,
}

#[derive(Serialize)]
struct Parameters {
    #[serde(rename = "ssv:Parameter")]
    parameters: Vec<Parameter>,
}

#[derive(Serialize)]
struct Parameter {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "ssv:Real")]
    value: RealValue,
}

#[derive(Serialize)]
struct RealValue {
    #[serde(rename = "@value")]
    value: String,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
}

/// The units of `quantities`, each once, in the order of [`Quantity::WITH_UNITS`].
fn units(quantities: impl IntoIterator<Item = Quantity>) -> Units {
    let used: Vec<Quantity> = quantities.into_iter().collect();
    let exponent = |e: i32| (e != 0).then_some(e);
    let mut units: Vec<UnitXml> = Vec::new();
    for unit in Quantity::WITH_UNITS.iter().filter(|q| used.contains(q)).filter_map(|q| q.unit()) {
        let Unit { name, kg, m, s, rad, .. } = unit;
        if units.iter().all(|u| u.name != name) {
            units.push(UnitXml {
                name,
                base: BaseUnit { kg: exponent(kg), m: exponent(m), s: exponent(s), rad: exponent(rad) },
            });
        }
    }
    Units { units }
}

/// The inputs and outputs of `model` as SSP connectors.
fn connectors(model: Model) -> Vec<(Connector, Quantity)> {
    variables::table(model)
        .into_iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                _ => return None,
            };
            let value = match v.kind {
                Kind::Real => ConnectorType::Real(RealType { unit: v.quantity.unit().map(|u| u.name) }),
                Kind::Boolean => ConnectorType::Boolean(BooleanType {}),
            };
            Some((Connector { name: v.name, kind, description: v.description, value }, v.quantity))
        })
        .collect()
}

/// The name a component's output has among the system's connectors: the rig's its own, the
/// others' prefixed with the component (`elastic_F1`).
fn exposed_name(components: &[Component], component: &Component, name: &str) -> String {
    if std::ptr::eq(component, &components[0]) {
        name.to_string()
    } else {
        format!("{}_{name}", component.name)
    }
}

/// The system's connectors: the inputs once (every component takes them), each component's
/// outputs.
fn system_connectors(components: &[Component]) -> Vec<Connector> {
    let mut all: Vec<Connector> =
        connectors(components[0].model).into_iter().map(|(c, _)| c).filter(|c| c.kind == "input").collect();
    for component in components {
        for (mut connector, _) in connectors(component.model).into_iter().filter(|(c, _)| c.kind == "output") {
            connector.name = exposed_name(components, component, &connector.name);
            all.push(connector);
        }
    }
    all
}

/// Each system input to every component's input of that name, each output to its system
/// connector.
fn system_connections(components: &[Component]) -> Vec<Connection> {
    let mut all = Vec::new();
    for component in components {
        for (connector, _) in connectors(component.model) {
            let element = Some(component.name.clone());
            let exposed = exposed_name(components, component, &connector.name);
            all.push(match connector.kind {
                "input" => Connection {
                    start_element: None,
                    start_connector: connector.name.clone(),
                    end_element: element,
                    end_connector: connector.name,
                },
                _ => Connection {
                    start_element: element,
                    start_connector: connector.name,
                    end_element: None,
                    end_connector: exposed,
                },
            });
        }
    }
    all
}

/// A variant of the system `name` of `components` that binds `sets`, in order, to each of them;
/// `exposed`: with the system's own connectors (see [`SUBSYSTEM_VARIANT`]).
pub fn system_structure(name: &str, components: &[Component], sets: &[&ParameterSet], exposed: bool) -> String {
    let mut quantities = Vec::new();
    let elements = components
        .iter()
        .map(|c| {
            let (connectors, used): (Vec<Connector>, Vec<Quantity>) = connectors(c.model).into_iter().unzip();
            quantities.extend(used);
            ComponentXml {
                name: c.name.clone(),
                mime_type: "application/x-fmu-sharedlibrary",
                source: format!("resources/{}", c.fmu),
                connectors: Connectors { connectors },
                bindings: ParameterBindings {
                    bindings: sets
                        .iter()
                        .map(|set| ParameterBinding {
                            mime_type: "application/x-ssp-parameter-set",
                            source: set.file(),
                        })
                        .collect(),
                },
            }
        })
        .collect();
    serialize(&Description {
        ssd: SSD,
        ssc: SSC,
        osp: OSP,
        version: "1.0",
        name: name.to_string(),
        description: format!("6-PSU wind-tunnel manipulator {name} with payload {}", sets[sets.len() - 1].name),
        system: System {
            name: name.to_string(),
            connectors: exposed.then(|| Connectors { connectors: system_connectors(components) }),
            elements: Elements { components: elements },
            connections: exposed.then(|| Connections { connections: system_connections(components) }),
        },
        units: units(quantities),
        default_experiment: DefaultExperiment {
            start_time: real(START_TIME),
            stop_time: real(STOP_TIME),
            annotations: Annotations {
                annotation: OspAnnotation {
                    kind: "com.opensimulationplatform",
                    algorithm: OspAlgorithm { fixed_step: FixedStep { base_step_size: real(STEP_SIZE) } },
                },
            },
        },
    })
}

/// The parameter set's `.ssv`: the platform parameters by their FMU names.
pub fn parameter_values(set: &ParameterSet) -> String {
    let table = variables::table(Model::Rigid);
    let platform: Vec<_> = table.iter().filter(|v| v.name.starts_with("platform_")).collect();
    assert_eq!(platform.len(), set.platform.len(), "the ten platform parameters");
    let parameters = platform
        .iter()
        .zip(set.platform)
        .map(|(v, value)| Parameter {
            name: v.name.clone(),
            value: RealValue { value: real(value), unit: v.quantity.unit().map(|u| u.name) },
        })
        .collect();
    serialize(&ParameterValues {
        ssv: SSV,
        ssc: SSC,
        version: "1.0",
        name: set.name.clone(),
        parameters: Parameters { parameters },
        units: units(platform.iter().map(|v| v.quantity)),
    })
}

/// The files of the `.ssp` archive besides the FMUs: the default variant (binding every set,
/// the first, the rig's own, first and last), one variant per other set, and the sets' `.ssv`.
pub fn entries(name: &str, components: &[Component], sets: &[ParameterSet]) -> Vec<(String, Vec<u8>)> {
    let (own, payloads) = sets.split_first().expect("the rig's own parameter set");
    let mut default: Vec<&ParameterSet> = sets.iter().collect();
    if !payloads.is_empty() {
        default.push(own);
    }
    let mut entries = vec![
        (DEFAULT_VARIANT.to_string(), system_structure(name, components, &default, false).into_bytes()),
        (SUBSYSTEM_VARIANT.to_string(), system_structure(name, components, &default, true).into_bytes()),
    ];
    for set in payloads {
        entries.push((format!("{}.ssd", set.name), system_structure(name, components, &[set], false).into_bytes()));
    }
    for set in sets {
        entries.push((set.file(), parameter_values(set).into_bytes()));
    }
    entries
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sets() -> Vec<ParameterSet> {
        let heavy = [34.5, 0.12, 0.0, -0.05, 0.9, 3.6, 4.1, 0.0, -0.15, 0.0];
        vec![
            ParameterSet {
                name: "wind_tunnel".into(),
                platform: [20.0, 0.05, 0.0, -0.03, 0.5, 2.0, 2.3, 0.0, -0.08, 0.0],
            },
            ParameterSet { name: "heavy_transport".into(), platform: heavy },
        ]
    }

    fn components() -> Vec<Component> {
        vec![
            Component { name: "rig".into(), fmu: "wind_tunnel.fmu".into(), model: Model::Rigid },
            Component { name: "elastic".into(), fmu: "wind_tunnel_elastic.fmu".into(), model: Model::Elastic },
        ]
    }

    #[test]
    fn each_set_has_its_variant_and_file() {
        let written = entries("wind_tunnel", &components(), &sets());
        let names: Vec<&str> = written.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "Subsystem.ssd",
                "heavy_transport.ssd",
                "resources/wind_tunnel.ssv",
                "resources/heavy_transport.ssv"
            ]
        );
        let default = String::from_utf8(written[0].1.clone()).unwrap();
        let variant = String::from_utf8(written[2].1.clone()).unwrap();
        // The default binds the rig's own set first and last, the payload in between; the
        // payload's variant binds it alone, to each component.
        let bindings = |text: &str| -> Vec<String> {
            text.lines()
                .filter_map(|l| l.split("source=\"resources/").nth(1))
                .map(|s| s.split('"').next().unwrap().to_string())
                .collect()
        };
        let own = ["wind_tunnel.ssv", "heavy_transport.ssv", "wind_tunnel.ssv"];
        assert_eq!(bindings(&default).iter().filter(|b| b.ends_with(".ssv")).collect::<Vec<_>>(), [own, own].concat());
        assert_eq!(
            bindings(&variant).iter().filter(|b| b.ends_with(".ssv")).collect::<Vec<_>>(),
            ["heavy_transport.ssv"; 2]
        );
        // Without payloads, one binding.
        let alone = String::from_utf8(entries("wind_tunnel", &components()[..1], &sets()[..1])[0].1.clone()).unwrap();
        assert_eq!(alone.matches("<ssd:ParameterBinding ").count(), 1);
    }

    #[test]
    fn the_subsystem_variant_exposes_the_inputs_once_and_each_components_outputs() {
        let written = entries("wind_tunnel", &components(), &sets());
        let (default, exposed) =
            (String::from_utf8(written[0].1.clone()).unwrap(), String::from_utf8(written[1].1.clone()).unwrap());
        assert!(!default.contains("<ssd:Connection "), "the engines' variant has no system connections");
        let (rigid, elastic) = (variables::table(Model::Rigid), variables::table(Model::Elastic));
        let count = |table: &[variables::Variable], c: Causality| table.iter().filter(|v| v.causality == c).count();
        let (inputs, outputs) = (count(&rigid, Causality::Input), count(&rigid, Causality::Output));
        let elastic_outputs = count(&elastic, Causality::Output);
        // Components' connectors, then the system's: inputs once, both components' outputs.
        assert_eq!(exposed.matches("kind=\"input\"").count(), 3 * inputs);
        assert_eq!(exposed.matches("kind=\"output\"").count(), 2 * (outputs + elastic_outputs));
        // One connection per component connector: a system input feeds both components.
        assert_eq!(exposed.matches("<ssd:Connection ").count(), 2 * inputs + outputs + elastic_outputs);
        assert!(
            exposed.contains(r#"<ssd:Connection startConnector="pitch" endElement="elastic" endConnector="pitch" />"#)
        );
        assert!(exposed.contains(r#"<ssd:Connection startElement="rig" startConnector="F1" endConnector="F1" />"#));
        assert!(exposed
            .contains(r#"<ssd:Connection startElement="elastic" startConnector="F1" endConnector="elastic_F1" />"#));
        assert!(exposed.contains(r#"<ssd:Connector name="elastic_pose_error_pitch" kind="output""#));
    }

    #[test]
    fn connectors_are_the_inputs_and_outputs_with_units() {
        let text = system_structure("wind_tunnel", &components()[..1], &[&sets()[0]], false);
        let rigid = variables::table(Model::Rigid);
        let count = |c: Causality| rigid.iter().filter(|v| v.causality == c).count();
        assert_eq!(text.matches("kind=\"input\"").count(), count(Causality::Input));
        assert_eq!(text.matches("kind=\"output\"").count(), count(Causality::Output));
        assert!(text.contains(r#"<ssd:Connector name="F1" kind="output""#), "{text}");
        assert!(text.contains(r#"<ssc:Real unit="N" />"#));
        assert!(text.contains("<ssc:Boolean />"), "reachable");
        // Every unit a connector names is defined once.
        for unit in ["N", "m", "rad", "N.m"] {
            assert_eq!(text.matches(&format!("<ssc:Unit name=\"{unit}\">")).count(), 1, "{unit}");
        }
        assert!(!text.contains("platform_mass"), "parameters are set by the binding, not connected");
    }

    #[test]
    fn a_set_holds_the_ten_values_exactly() {
        let set = ParameterSet {
            name: "odd".into(),
            platform: [0.1 + 0.2, 1e-300, -0.0, 3.0, 1.0, 2.0, 2.5, 0.1, -0.2, 0.3],
        };
        let text = parameter_values(&set);
        assert!(text.contains(r#"<ssv:Real value="0.30000000000000004" unit="kg" />"#), "{text}");
        assert!(text.contains(r#"name="platform_Iyz""#));
        assert!(text.contains(r#"value="1e-300""#));
        assert_eq!(text.matches("<ssv:Parameter ").count(), 10);
        assert!(text
            .contains(r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues""#));
        assert!(text.contains(r#"name="odd""#));
    }
}
