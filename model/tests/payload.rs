//! Payload files (`psu6 fmu --payload`): what loads, and what each mistake says.

use std::path::Path;

use psu6_model::{Payload, Rig};

const SHIPPED: &str = include_str!("../geometry/payloads/heavy_transport.toml");

fn error(text: &str) -> String {
    Payload::from_toml_str(text, "aircraft/glider.toml").unwrap_err().to_string()
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{message:?} should mention {part:?}");
    }
}

#[test]
fn the_shipped_payload_loads_with_its_numbers() {
    let payload = Payload::from_toml_str(SHIPPED, "heavy_transport.toml").unwrap();
    assert_eq!(payload.name, "heavy_transport");
    assert_eq!(payload.platform.mass, 34.5);
    assert_eq!(payload.platform.com.x, 0.12);
    assert_eq!(payload.platform.inertia[(0, 2)], -0.15);
    assert_eq!(payload.platform.inertia[(2, 0)], -0.15);
    assert_ne!(payload.platform, Rig::wind_tunnel().platform);
}

#[test]
fn the_name_defaults_to_the_file_stem() {
    let text = SHIPPED.replace("name = \"heavy_transport\"", "");
    let payload = Payload::from_toml_str(&text, Path::new("models/light_jet.toml")).unwrap();
    assert_eq!(payload.name, "light_jet");
    // A stem that is no identifier is named in the message.
    assert_mentions(
        &Payload::from_toml_str(&text, "light jet.toml").unwrap_err().to_string(),
        &["`name`", "light jet"],
    );
}

#[test]
fn a_payload_is_checked_like_the_geometry_platform() {
    let body = "[platform]\nmass = 10.0\ncom = [0.0, 0.0, 0.0]\n";
    let inertia = |rows: &str| format!("{body}inertia = {rows}\n");
    assert_mentions(
        &error(&inertia("[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]")),
        &["glider.toml", "`platform.inertia`", "triangle"],
    );
    assert_mentions(
        &error(&inertia("[[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")),
        &["`platform.inertia`", "symmetric"],
    );
    assert_mentions(&error(&inertia("[[1.0, 0.0], [0.0, 1.0]]")), &["`platform.inertia`", "3 rows of 3"]);
    let unit = "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]";
    assert!(Payload::from_toml_str(&inertia(unit), "glider.toml").is_ok());
    assert_mentions(&error(&inertia(unit).replace("mass = 10.0", "mass = -1.0")), &["`platform.mass`", "positive"]);
    assert_mentions(
        &error(&inertia(unit).replace("com = [0.0, 0.0, 0.0]", "com = [0.0, 0.0]")),
        &["`platform.com`", "3 numbers"],
    );
    assert_mentions(
        &error(&inertia(unit).replace("com = [0.0, 0.0, 0.0]", "com = [0.0, nan, 0.0]")),
        &["`platform.com`", "finite"],
    );
    assert_mentions(&error(&format!("wingspan = 3.0\n{}", inertia(unit))), &["glider.toml", "wingspan"]);
    assert_mentions(&error("name = \"glider\"\n"), &["glider.toml", "platform"]);
    assert_mentions(&error(&format!("name = \"my glider\"\n{}", inertia(unit))), &["`name`", "C identifier"]);
    assert_mentions(&error("[platform\nmass = 1"), &["glider.toml", "line 1"]);
}

#[test]
fn a_missing_file_is_named() {
    let message = Payload::from_file("no/such/payload.toml").unwrap_err().to_string();
    assert_mentions(&message, &["no/such/payload.toml", "cannot read"]);
}
