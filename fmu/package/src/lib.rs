//! What an importer sees of the psu6 FMU, independent of the rig: the variables (the model's
//! signals as FMI sees them), the modelDescription.xml of both versions and the documentation
//! page. Written when the FMU is packaged; the FMU binary does not link this crate.

pub mod description;
pub mod documentation;
pub mod variables;

pub use psu6_fmu::facts;
