//! psu6-fmu: the rig as an FMU. One model core (`model`) over the generated Lagrange code,
//! shared by thin FMI 2.0 (`fmi2`: co-simulation and model exchange) and FMI 3.0 (`fmi3`:
//! co-simulation) shims. Values are addressed by the model's signal table
//! (`psu6_model::signals`); the modelDescription is written by `psu6-fmu-package`. The core is
//! public so that the `psu6` command line runs exactly what the FMUs run.

#[cfg(test)]
mod elastic_cosimulation;
pub mod facts;
mod fmi2;
mod fmi3;
mod instance;
#[cfg(test)]
mod jacobian_columns;
pub mod model;
#[cfg(test)]
mod no_allocation;
