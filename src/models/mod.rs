//! The models. Each one declares its variables once and implements [`crate::fmu::Model`]; the
//! FMUs made of them are listed where they are built (fmu-build).

pub mod mother_submarine;
pub mod nominal;
pub mod units;
pub mod uuv_controller;
pub mod uuv_follow_controller;
pub mod uuv_plant;

pub use mother_submarine::MotherSubmarine;
pub use uuv_controller::UuvController;
pub use uuv_follow_controller::UuvFollowController;
pub use uuv_plant::UuvPlant;

/// The variables the model called `name` (its model name, as examples/scenarios.json names the
/// loops' units) declares, or None for a name that is no model of this project.
pub fn declared(name: &str) -> Option<&'static [crate::fmu::Variable]> {
    use crate::fmu::Model;
    let models: [(&str, fn() -> &'static [crate::fmu::Variable]); 4] = [
        (MotherSubmarine::MODEL_NAME, MotherSubmarine::variables),
        (UuvPlant::MODEL_NAME, UuvPlant::variables),
        (UuvController::MODEL_NAME, UuvController::variables),
        (UuvFollowController::MODEL_NAME, UuvFollowController::variables),
    ];
    models.into_iter().find(|(n, _)| *n == name).map(|(_, variables)| variables())
}
