//! What the FMU binary and its modelDescription must agree on.

/// Log categories, in both versions.
pub const LOG_CATEGORIES: [(&str, &str); 3] = [
    ("logStatusWarning", "a result could not be computed: the inputs or chain are named"),
    ("logStatusError", "a call failed: wrong arguments or call sequence"),
    ("logEvents", "calls and state changes"),
];

/// `{8-4-4-4-12}` GUID / instantiation token from a rig fingerprint (`psu6_model::fingerprint`).
pub fn guid(fingerprint: u128) -> String {
    let hex = format!("{fingerprint:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The elastic-strut FMU's GUID / instantiation token: another model of the same rig.
pub fn elastic_guid(fingerprint: u128) -> String {
    guid(fingerprint ^ 0xe1a5_71c0_57a7_0000_0000_0000_0000_0000)
}

/// The elastic FMU's default `integrator_tolerance`: at it a co-simulation step of 1 ms costs a
/// few evaluations and the slider forces stay within 1e-4 of a tight integration.
pub const DEFAULT_INTEGRATOR_TOLERANCE: f64 = 1e-5;
