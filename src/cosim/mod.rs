//! The paper's closed loop, MotherSubmarine -> UuvController -> UuvPlant, with a Rust master:
//! the second importer of the FMUs, beside fmpy (examples/uuv_loop.py), and the engine of
//! examples/cosim.rs (docs/closed-loop.md, "The Rust master").
//!
//! - [`master`]: the master algorithm, on the packaged FMUs through [`crate::importer`] or on
//!   the models linked into this process; [`setup`]: how it runs a loop; [`slave`]: the calls it
//!   makes on a unit;
//! - [`metrics`]: what a run measured (RMS and envelope of the UUV-submarine distance, the
//!   forces' peaks), as a JSON line; [`csv`]: every row, as a CSV file;
//! - [`linked`]: the models as units of the master without an FMU archive (benchmarks, tests);
//! - [`cli`]: the command line of examples/cosim.rs and what one run prints; [`batch`]: many
//!   runs in one process, the FMUs loaded once.

pub mod batch;
pub mod cli;
pub mod csv;
pub mod linked;
pub mod master;
pub mod metrics;
pub mod setup;
pub mod slave;
