//! The models. Each one declares its variables once and implements [`crate::fmi2::Model`].

pub mod mother_submarine;
pub mod uuv_controller;
pub mod uuv_plant;

pub use mother_submarine::MotherSubmarine;
pub use uuv_controller::UuvController;
pub use uuv_plant::UuvPlant;

use crate::fmi2::{description, Model, Variable};

/// What the packaging tool and the tests need to know of one FMU.
#[derive(Clone, Copy)]
pub struct FmuInfo {
    /// modelIdentifier: the FMU is `dist/<name>.fmu`, its binary `<name>.so`.
    pub name: &'static str,
    /// The cdylib crate under fmu-build/cdylibs/ that exports this model.
    pub crate_name: &'static str,
    pub variables: fn() -> &'static [Variable],
    pub model_description: fn() -> String,
    pub documentation: fn() -> String,
    pub guid: fn() -> String,
}

impl FmuInfo {
    const fn of<M: Model>(crate_name: &'static str) -> Self {
        FmuInfo {
            name: M::MODEL_NAME,
            crate_name,
            variables: M::variables,
            model_description: description::model_description::<M>,
            documentation: description::documentation_html::<M>,
            guid: description::guid::<M>,
        }
    }
}

/// Every FMU this project ships.
pub const FMUS: &[FmuInfo] = &[
    FmuInfo::of::<MotherSubmarine>("mother_submarine"),
    FmuInfo::of::<UuvPlant>("uuv_plant"),
    FmuInfo::of::<UuvController>("uuv_controller"),
];
