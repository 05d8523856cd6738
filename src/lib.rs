//! Co-simulation FMUs (FMI 2.0 and 3.0) of Xu, Wang, Zhang (2015), "Trajectory tracking
//! control of an underactuated unmanned underwater vehicle synchronously following mother
//! submarine without velocity measurement", Advances in Mechanical Engineering 7(7).
//!
//! - [`fmu`]: the FMU core, version-neutral: the model interface, the one declaration of a
//!   model's variables, and everything an instance does (docs/fmi-layer.md);
//! - [`fmi2`] and `fmi3` (feature `fmi3`): the two FMI versions' C APIs as thin adapters of
//!   the core; neither knows of vehicles, nor of the other;
//! - `importer` (Unix): loads a packaged FMI 2.0 FMU and drives its instances (knows no model);
//! - `cosim` (Unix): the closed loop with a Rust master, and its metrics;
//! - [`system`]: the closed loops and scenarios of examples/scenarios.json, declared once;
//!   [`wiring`]: a loop bound to its FMUs' variables, checked; [`grid`]: the one rule for a
//!   run's step and stop time;
//! - [`message`]: error and log lines made safe to print (one line, bounded);
//! - [`zip`]: the stored-entry ZIP archives that fmu-build writes and the importer reads;
//! - [`models`]: the models, plain Rust, testable without FMI;
//! - [`controller`]: the paper's guidance, backstepping and RBF law and the practical law,
//!   plain Rust on nalgebra;
//! - [`numerics`], [`gnc`]: the integrator and the guidance/navigation helpers the models share;
//! - [`hull`]: the vehicle's Table 1 parameters, shared by the plant and the controllers'
//!   nominal model.

pub mod controller;
pub mod fmi2;
// The loader dlopens a shared library: Unix only (the FMU binaries themselves also build for Windows).
#[cfg(unix)]
pub mod importer;
// The master drives FMUs through the importer.
#[cfg(unix)]
pub mod cosim;
#[cfg(feature = "fmi3")]
pub mod fmi3;
pub mod fmu;
pub mod gnc;
pub mod grid;
pub mod hull;
pub mod message;
pub mod models;
pub mod numerics;
pub mod system;
pub mod wiring;
pub mod zip;
