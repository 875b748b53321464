//! Each validation rule, triggered by a broken geometry file on disk.

use psu6_model::geometry::DEFAULT_GEOMETRY;
use psu6_model::Rig;
use toml::Value;

/// Writes the default geometry, changed by `edit`, to a file and loads it.
fn load_edited(edit: impl FnOnce(&mut toml::Table)) -> String {
    let mut table: toml::Table = DEFAULT_GEOMETRY.parse().unwrap();
    edit(&mut table);
    load_text(&toml::to_string(&table).unwrap())
}

fn load_text(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken_rig.toml");
    std::fs::write(&path, text).unwrap();
    let error = Rig::from_file(&path).expect_err("the broken file must be rejected");
    let message = error.to_string();
    assert!(message.contains("broken_rig.toml"), "the message names the file: {message}");
    message
}

fn chain(table: &mut toml::Table, number: usize) -> &mut toml::Table {
    table["chain"].as_array_mut().unwrap()[number - 1].as_table_mut().unwrap()
}

fn set(table: &mut toml::Table, dotted: &str, value: Value) {
    let (section, key) = dotted.split_once('.').unwrap();
    table[section].as_table_mut().unwrap().insert(key.to_string(), value);
}

fn floats(values: &[f64]) -> Value {
    Value::Array(values.iter().map(|&v| Value::Float(v)).collect())
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "expected {part:?} in: {message}");
    }
}

#[test]
fn the_default_geometry_file_loads() {
    let rig = Rig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/geometry/wind_tunnel.toml")).unwrap();
    assert_eq!(rig, Rig::wind_tunnel());
    assert!((rig.strut.transverse_inertia - 2.5 * 1.4 * 1.4 / 12.0).abs() < 1e-15);
}

#[test]
fn optional_keys_take_their_defaults() {
    let mut table: toml::Table = DEFAULT_GEOMETRY.parse().unwrap();
    let strut = table["strut"].as_table_mut().unwrap();
    strut.remove("com_fraction");
    strut.remove("transverse_inertia");
    chain(&mut table, 1).insert("rail_direction".into(), floats(&[2.0, 0.0, 0.0]));
    let rig = Rig::from_toml_str(&toml::to_string(&table).unwrap(), "x.toml").unwrap();
    assert_eq!(rig.strut.com_fraction, 0.5);
    assert!((rig.strut.transverse_inertia - 2.5 * 1.96 / 12.0).abs() < 1e-15);
    assert_eq!(rig.chains[0].rail_direction, nalgebra::Vector3::x());
}

#[test]
fn not_six_chains() {
    let message = load_edited(|t| {
        t["chain"].as_array_mut().unwrap().pop();
    });
    assert_mentions(&message, &["`chain`", "exactly six", "found 5"]);
}

#[test]
fn zero_rail_direction() {
    let message = load_edited(|t| {
        chain(t, 2).insert("rail_direction".into(), floats(&[0.0, 0.0, 0.0]));
    });
    assert_mentions(&message, &["chain 2", "`rail_direction`", "zero"]);
}

#[test]
fn non_positive_lengths_and_masses() {
    for (key, value) in [("strut.length", 0.0), ("strut.mass", -2.5), ("platform.mass", 0.0), ("slider.mass", -6.0)] {
        let message = load_edited(|t| set(t, key, Value::Float(value)));
        assert_mentions(&message, &[&format!("`{key}`"), "positive", &format!("found {value}")]);
    }
}

#[test]
fn com_fraction_outside_the_strut() {
    let message = load_edited(|t| set(t, "strut.com_fraction", Value::Float(1.5)));
    assert_mentions(&message, &["`strut.com_fraction`", "[0, 1]", "1.5"]);
}

#[test]
fn inertia_not_symmetric() {
    let message = load_edited(|t| {
        set(
            t,
            "platform.inertia",
            Value::Array(vec![floats(&[0.5, 0.1, -0.08]), floats(&[0.0, 2.0, 0.0]), floats(&[-0.08, 0.0, 2.3])]),
        )
    });
    assert_mentions(&message, &["`platform.inertia`", "symmetric"]);
}

#[test]
fn inertia_not_positive_definite() {
    let message = load_edited(|t| {
        set(
            t,
            "platform.inertia",
            Value::Array(vec![floats(&[0.5, 0.0, 1.2]), floats(&[0.0, 2.0, 0.0]), floats(&[1.2, 0.0, 2.3])]),
        )
    });
    assert_mentions(&message, &["`platform.inertia`", "positive definite"]);
}

#[test]
fn inertia_breaking_the_triangle_inequality() {
    let message = load_edited(|t| {
        set(
            t,
            "platform.inertia",
            Value::Array(vec![floats(&[0.5, 0.0, 0.0]), floats(&[0.0, 2.0, 0.0]), floats(&[0.0, 0.0, 2.6])]),
        )
    });
    assert_mentions(&message, &["`platform.inertia`", "triangle inequality", "2.600000"]);
}

#[test]
fn branch_not_plus_or_minus_one() {
    let message = load_edited(|t| {
        chain(t, 4).insert("branch".into(), Value::Integer(2));
    });
    assert_mentions(&message, &["chain 4", "`branch`", "+1 or -1", "found 2"]);
}

#[test]
fn unreachable_chain_says_by_how_much() {
    // U3 = (0.38, 2.0, 1.0): √(1.85² + 1²) − 1.4 = 0.70297 m from the rail.
    let message = load_edited(|t| {
        chain(t, 3).insert("joint".into(), floats(&[0.38, 2.0, 0.0]));
    });
    assert_mentions(&message, &["chain 3", "unreachable", "703.0 mm"]);
}

#[test]
fn near_singular_chain_says_the_angle() {
    // Joint y chosen so that √disc = 1.4·sin 3°: the strut is 3° from perpendicular to the rail.
    let y = 0.8 - (0.96 - (1.4 * 3f64.to_radians().sin()).powi(2)).sqrt();
    let message = load_edited(|t| {
        chain(t, 1).insert("joint".into(), floats(&[0.30, y, 0.0]));
    });
    assert_mentions(&message, &["chain 1", "near-singular", "3.00°"]);
}

#[test]
fn home_slider_outside_its_stroke() {
    let message = load_edited(|t| {
        chain(t, 5).insert("stroke".into(), floats(&[0.0, 0.5]));
    });
    assert_mentions(&message, &["chain 5", "`stroke`", "s = -0.9422 m", "[0, 0.5]"]);
}

#[test]
fn name_that_cannot_be_an_identifier() {
    let message = load_edited(|t| {
        t.insert("name".into(), Value::String("wind tunnel".into()));
    });
    assert_mentions(&message, &["`name`", "C identifier"]);
}

#[test]
fn unknown_keys_are_rejected_with_their_position() {
    let text = DEFAULT_GEOMETRY.replace("mass = 6.0", "mass = 6.0\nfriction = 0.003");
    let message = load_text(&text);
    assert_mentions(&message, &["unknown field `friction`", "line 16"]);
}

#[test]
fn syntax_errors_keep_line_and_column() {
    let text = DEFAULT_GEOMETRY.replace("length = 1.4", "length = 1.4.4");
    let message = load_text(&text);
    assert_mentions(&message, &["line 18, column 13"]);
}

#[test]
fn a_missing_file_is_named() {
    let error = Rig::from_file("/nonexistent/rig.toml").unwrap_err();
    assert_mentions(&error.to_string(), &["/nonexistent/rig.toml", "cannot read"]);
}

#[test]
fn numbers_beyond_a_usable_magnitude_are_rejected_before_any_arithmetic() {
    let message = load_edited(|t| {
        chain(t, 2).insert("rail_direction".into(), floats(&[1e200, 0.0, 0.0]));
    });
    assert_mentions(&message, &["chain 2", "`rail_direction`", "at most 1e6 in magnitude", "1e200"]);
    let message = load_edited(|t| set(t, "platform.mass", Value::Float(1e308)));
    assert_mentions(&message, &["`platform.mass`", "at most 1e6"]);
    let message = load_edited(|t| {
        t.insert("gravity".into(), floats(&[0.0, 0.0, -1e308]));
    });
    assert_mentions(&message, &["`gravity`", "at most 1e6"]);
}

#[test]
fn wrong_shapes_are_errors_naming_the_key() {
    let cases: [(&str, &str, &[&str]); 3] = [
        (
            "joint = [0.30, 0.06, 0.0]",
            "joint = [0.3, 0.06, 0.0, 12345.0, \"junk\"]",
            &["chain 1", "`joint`", "3 numbers, found an array of 5"],
        ),
        (
            "position = [0.0, 0.0, 1.0]",
            "position = [[0, 0, 1], \"junk\"]",
            &["`home.position`", "3 numbers, found an array of 2"],
        ),
        ("stroke = [0.6, 1.3]", "stroke = [0.6]", &["chain 1", "`stroke`", "2 numbers, found an array of 1"]),
    ];
    for (from, to, expected) in cases {
        assert!(DEFAULT_GEOMETRY.contains(from), "{from:?} is in the default file");
        let message = load_text(&DEFAULT_GEOMETRY.replacen(from, to, 1));
        assert_mentions(&message, expected);
    }
    let message = load_edited(|t| {
        t.insert(
            "slider".into(),
            Value::Array(vec![Value::Float(1.0), Value::String("x".into()), Value::Boolean(true)]),
        );
    });
    assert_mentions(&message, &["`slider`", "must be a table", "found an array of 3"]);
}

#[test]
fn a_singular_home_pose_is_rejected() {
    // Chain 4 made equal to chain 1: two equal rows of the Jacobian everywhere.
    let message = load_edited(|t| {
        let first = chain(t, 1).clone();
        *chain(t, 4) = first;
    });
    assert_mentions(&message, &["`chain`", "home pose is singular", "two chains alike"]);
}

#[test]
fn long_names_and_long_lines_give_short_messages() {
    let message = load_edited(|t| {
        t.insert("name".into(), Value::String("r".repeat(300)));
    });
    assert_mentions(&message, &["`name`", "at most 64 characters, found 300"]);
    assert!(message.len() < 300, "{message}");
    let long_line = format!("name = \"{}\n", "x".repeat(1_000_000));
    let message = load_text(&long_line);
    assert!(message.len() < 1000 && !message.contains('\n'), "{} bytes", message.len());
    assert_mentions(&message, &["line 1, column"]);
}

#[test]
fn strut_elasticity_is_optional_and_validated() {
    let mut table: toml::Table = DEFAULT_GEOMETRY.parse().unwrap();
    let strut = table["strut"].as_table_mut().unwrap();
    for key in ["youngs_modulus", "section_area", "axial_damping"] {
        strut.remove(key);
    }
    let rigid = Rig::from_toml_str(&toml::to_string(&table).unwrap(), "x.toml").unwrap();
    assert_eq!(rigid.strut.elasticity, None);
    assert_eq!(rigid.strut.stiffness(), None);

    let message = load_edited(|t| set(t, "strut.section_area", Value::Float(-1e-4)));
    assert_mentions(&message, &["`strut.section_area`", "positive", "-0.0001"]);
    let message = load_edited(|t| set(t, "strut.axial_damping", Value::Float(-3.0)));
    assert_mentions(&message, &["`strut.axial_damping`", "negative"]);
    let message = load_edited(|t| set(t, "strut.youngs_modulus", Value::Float(f64::NAN)));
    assert_mentions(&message, &["`strut.youngs_modulus`", "finite"]);
    let message = load_edited(|t| set(t, "strut.youngs_modulus", Value::Float(1e20)));
    assert_mentions(&message, &["`strut.youngs_modulus`", "stiffness"]);
    let message = load_edited(|t| {
        t["strut"].as_table_mut().unwrap().remove("section_area");
    });
    assert_mentions(&message, &["`strut.section_area`", "is needed with strut.youngs_modulus"]);
    let message = load_edited(|t| {
        let strut = t["strut"].as_table_mut().unwrap();
        strut.remove("section_area");
        strut.remove("youngs_modulus");
    });
    assert_mentions(&message, &["`strut.axial_damping`", "needs strut.youngs_modulus"]);
}
