//! The modelDescription serializes, parses back to the same structure, and says what users
//! script against: exact names, SI units, deg display units, dependencies.

use psu6_fmu_package::description::{date_and_time, fmi2, fmi3, parse, Rig};
use psu6_fmu_package::variables::{table, Causality, Model};

const FIRST_PARAMETER: u32 = psu6_model::signals::rigid::PLATFORM_PARAMETERS.start as u32;

fn rig() -> Rig {
    Rig {
        name: "test_rig".into(),
        model: Model::Rigid,
        guid: psu6_fmu_package::facts::guid(0x0123_4567_89ab_cdef_0011_2233_4455_6677),
        parameter_starts: vec![20.0, 0.05, 0.0, -0.03, 0.5, 2.0, 2.3, 0.0, -0.08, 0.0, 1e6],
        description: "a <test> & \"rig\"".into(),
        generation_tool: "psu6 test".into(),
        generation_date_and_time: None,
        dependencies: Default::default(),
    }
}

#[test]
fn the_xml_is_one_element_a_line_and_parses_back_with_a_date() {
    let mut dated = rig();
    dated.generation_date_and_time = Some(date_and_time(1_765_664_100));
    let xml = fmi3::xml(&dated);
    assert!(xml.lines().count() > 100, "indented, one element a line");
    assert!(xml.lines().any(|l| l.trim_start().starts_with("<Float64 name=\"pitch\"")));
    assert!(xml.contains("generationDateAndTime=\"2025-12-13T22:15:00Z\""), "{}", &xml[..400]);
    let parsed: fmi3::ModelDescription = parse(&xml).unwrap();
    assert_eq!(parsed, fmi3::model_description(&dated));
    assert!(!fmi2::xml(&rig()).contains("generationDateAndTime"), "no date unless one is given");
}

#[test]
fn dates_are_utc_calendar_dates() {
    assert_eq!(date_and_time(0), "1970-01-01T00:00:00Z");
    assert_eq!(date_and_time(951_782_400), "2000-02-29T00:00:00Z");
    assert_eq!(date_and_time(4_107_542_399), "2100-02-28T23:59:59Z");
}

#[test]
fn mass_and_principal_inertias_have_a_minimum() {
    let xml = fmi2::xml(&rig());
    let element = |name: &str| xml.lines().find(|l| l.contains(&format!("name=\"{name}\""))).unwrap().to_string();
    let with_min: Vec<&str> = ["platform_mass", "platform_Ixx", "platform_Iyy", "platform_Izz"]
        .into_iter()
        .filter(|name| xml.contains(&format!("name=\"{name}\"")))
        .collect();
    assert_eq!(with_min.len(), 4);
    // The Real element follows its ScalarVariable line.
    let lines: Vec<&str> = xml.lines().collect();
    for name in with_min {
        let at = lines.iter().position(|l| l.contains(&format!("name=\"{name}\""))).unwrap();
        assert!(lines[at + 1].contains("min=\"0.0\""), "{name}: {}", lines[at + 1]);
    }
    let product = element("platform_Ixy");
    let at = lines.iter().position(|l| *l == product).unwrap();
    assert!(!lines[at + 1].contains("min="), "a product of inertia has no minimum");
}

#[test]
fn guid_has_the_registry_format() {
    assert_eq!(rig().guid, "{01234567-89ab-cdef-0011-223344556677}");
}

#[test]
fn fmi2_parses_back_to_the_same_description() {
    let xml = fmi2::xml(&rig());
    let parsed: fmi2::ModelDescription = parse(&xml).unwrap();
    assert_eq!(parsed, fmi2::model_description(&rig()));
    assert!(xml.contains("&lt;test&gt; &amp; &quot;rig&quot;"), "attribute text is escaped");
}

#[test]
fn fmi3_parses_back_to_the_same_description() {
    let parsed: fmi3::ModelDescription = parse(&fmi3::xml(&rig())).unwrap();
    assert_eq!(parsed, fmi3::model_description(&rig()));
}

#[test]
fn variable_names_are_the_documented_ones() {
    let names: Vec<String> = table(Model::Rigid).iter().map(|v| v.name.clone()).collect();
    let mut expected = vec!["time".to_string()];
    let pose = ["x", "y", "z", "roll", "pitch", "yaw"];
    for suffix in ["", "_dot", "_ddot"] {
        expected.extend(pose.iter().map(|p| format!("{p}{suffix}")));
    }
    expected.extend(["load_Fx", "load_Fy", "load_Fz", "load_Mx", "load_My", "load_Mz"].map(String::from));
    for suffix in ["", "_dot", "_ddot"] {
        expected.extend((1..=6).map(|i| format!("L{i}{suffix}")));
    }
    expected.extend((1..=6).map(|i| format!("F{i}")));
    expected.extend(["jacobian_condition", "reachable", "within_stroke"].map(String::from));
    expected.extend(
        ["mass", "com_x", "com_y", "com_z", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"].map(|p| format!("platform_{p}")),
    );
    expected.push("max_jacobian_condition".into());
    assert_eq!(names, expected);
    for (k, v) in table(Model::Rigid).iter().enumerate() {
        assert_eq!(v.value_reference as usize, k);
    }
}

#[test]
fn angles_are_radians_shown_in_degrees_and_parameters_start_at_the_rig() {
    let md = fmi3::model_description(&rig());
    let angle = md.type_definitions.types.iter().find(|t| t.name == "Angle").unwrap();
    assert_eq!((angle.unit.as_str(), angle.display_unit.as_deref()), ("rad", Some("deg")));
    let rad = md.unit_definitions.units.iter().find(|u| u.name == "rad").unwrap();
    assert_eq!(rad.display[0].factor, format!("{:?}", 180.0 / std::f64::consts::PI));
    for variable in &md.model_variables.variables {
        if let fmi3::Variable3::Float64(v) = variable {
            if v.name == "pitch_dot" {
                assert_eq!(v.declared_type.as_deref(), Some("AngularVelocity"));
                assert_eq!(v.start.as_deref(), Some("0.0"));
            }
            if v.value_reference >= FIRST_PARAMETER {
                let start: f64 = v.start.as_deref().unwrap().parse().unwrap();
                assert_eq!(start, rig().parameter_starts[(v.value_reference - FIRST_PARAMETER) as usize]);
                assert_eq!((v.causality.as_str(), v.variability.as_str()), ("parameter", "fixed"));
            }
        }
    }
}

#[test]
fn outputs_depend_on_what_they_are_computed_from() {
    let md = fmi2::model_description(&rig());
    let index_of = |name: &str| table(Model::Rigid).iter().position(|v| v.name == name).unwrap() as u32 + 1;
    let deps = |name: &str, unknowns: &fmi2::Unknowns| {
        unknowns.unknowns.iter().find(|u| u.index == index_of(name)).unwrap().dependencies.clone()
    };
    let outputs = &md.model_structure.outputs;
    assert_eq!(outputs.unknowns.len(), table(Model::Rigid).iter().filter(|v| v.causality == Causality::Output).count());
    assert_eq!(deps("L3", outputs), "2 3 4 5 6 7");
    assert_eq!(deps("F6", outputs), (2..=25).map(|i| i.to_string()).collect::<Vec<_>>().join(" "));
    let initial = deps("F1", &md.model_structure.initial_unknowns);
    assert!(initial.ends_with("53 54 55 56 57 58 59 60 61 62 63"), "{initial}");
    // Given by name, as the generator reads them off the equations: a parameter only at
    // initialization.
    let mut exact = rig();
    let names = |names: &[&str]| names.iter().map(|n| n.to_string()).collect();
    exact.dependencies.insert("L1_dot".into(), names(&["y", "z_dot", "platform_mass"]));
    let md = fmi2::model_description(&exact);
    let (y, z_dot, mass) = (index_of("y"), index_of("z_dot"), index_of("platform_mass"));
    assert_eq!(deps("L1_dot", &md.model_structure.outputs), format!("{y} {z_dot}"));
    assert_eq!(deps("L1_dot", &md.model_structure.initial_unknowns), format!("{y} {z_dot} {mass}"));
    let kinds = md.model_structure.outputs.unknowns.iter().find(|u| u.index == index_of("L1_dot")).unwrap();
    assert_eq!(kinds.dependencies_kind, "dependent dependent");
}

#[test]
fn a_pose_error_depends_on_its_poses_with_constant_factors() {
    let mut elastic = rig();
    elastic.model = Model::Elastic;
    elastic.parameter_starts = vec![20.0, 0.05, 0.0, -0.03, 0.5, 2.0, 2.3, 0.0, -0.08, 0.0, 3.45e7, 200.0, 1e-6];
    let names = |names: &[&str]| names.iter().map(|n| n.to_string()).collect();
    elastic.dependencies.insert("pose_error_x".into(), names(&["x", "actual_x"]));
    let md = fmi3::model_description(&elastic);
    let vr = |name: &str| table(Model::Elastic).iter().find(|v| v.name == name).unwrap().value_reference;
    let kinds: Vec<(&str, &str)> = md
        .model_structure
        .unknowns
        .iter()
        .filter_map(|u| match u {
            fmi3::Unknown::Output(d) if d.value_reference == vr("pose_error_x") => Some(("output", d)),
            fmi3::Unknown::InitialUnknown(d) if d.value_reference == vr("pose_error_x") => Some(("initial", d)),
            _ => None,
        })
        .map(|(what, d)| (what, d.dependencies_kind.as_str()))
        .collect();
    // At initialization the actual pose is the quasi-static start of the inputs and parameters.
    assert_eq!(kinds[0], ("output", "constant constant"));
    assert_eq!(kinds[1].0, "initial");
    assert!(kinds[1].1.split(' ').all(|k| k == "dependent"), "{kinds:?}");
}
