//! What an importer sees of the psu6 FMU, independent of the rig: the variables (the model's
//! signals as FMI sees them), the modelDescription.xml of both versions, the documentation
//! page and the SSP package's system structure and parameter sets. Written when the FMU is
//! packaged; the FMU binary does not link this crate.

pub mod description;
pub mod documentation;
pub mod ssp;
pub mod variables;

pub use psu6_fmu::facts;
