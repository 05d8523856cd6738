//! The FMI 3.0 Co-Simulation flavour of the same models, built with fmi-export (feature `fmi3`).
//!
//! - [`adapter`]: [`adapter::Fmi3Model`] implements fmi-export's model traits for any
//!   [`crate::fmi2::Model`] from its one declaration, so fmi-export's `ModelInstance` runs it;
//! - [`description`]: modelDescription.xml from fmi-export's metadata, serialised by fmi-schema;
//! - [`abi`]: the C entry points ([`crate::export_fmi3!`]) around fmi-export's instance: they
//!   catch panics, check every argument, and add the FMU state, which fmi-export lacks.
//!
//! Value references: FMI 3.0 VR = FMI 2.0 VR + 1 (fmi-export gives VR 0 to `time`).
//! See docs/fmi3.md.

pub mod abi;
pub mod adapter;
pub mod description;

use std::fmt;
use std::str::FromStr;

use fmi_export::fmi3::ModelLoggingCategory;

pub use adapter::Fmi3Model;
pub use description::{instantiation_token, model_description, vr3};

/// The log categories of the FMI 3.0 flavour, in declaration order.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Messages that come with status fmi3Warning"),
    ("logStatusDiscard", "Messages that come with status fmi3Discard (a step the model could not complete)"),
    ("logStatusError", "Messages that come with status fmi3Error (refused calls and arguments, model failures)"),
    ("logStatusFatal", "Messages that come with status fmi3Fatal (a caught internal panic)"),
    ("logCalls", "Debug: FMI function calls"),
];

/// [`LOG_CATEGORIES`] as fmi-export's logging category type.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogCategory {
    Warning,
    Discard,
    /// fmi-export logs its own refusals (calls in the wrong state) in the default category.
    #[default]
    Error,
    Fatal,
    Calls,
}

const ALL: [LogCategory; 5] = [LogCategory::Warning, LogCategory::Discard, LogCategory::Error, LogCategory::Fatal, LogCategory::Calls];

impl fmt::Display for LogCategory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(LOG_CATEGORIES[*self as usize].0)
    }
}

impl FromStr for LogCategory {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ALL.into_iter().find(|c| c.to_string() == s).ok_or_else(|| format!("unknown log category '{s}'"))
    }
}

impl ModelLoggingCategory for LogCategory {
    fn all_categories() -> impl Iterator<Item = Self> {
        ALL.into_iter()
    }
    fn trace_category() -> Self {
        LogCategory::Calls
    }
    fn error_category() -> Self {
        LogCategory::Error
    }
}

/// The status categories: on from instantiation whatever `loggingOn` says (a refused call must
/// be explained); `logCalls` follows `loggingOn`.
pub(crate) const STATUS_CATEGORIES: [&str; 4] = ["logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal"];

/// What the packaging tool and the tests need to know of one FMI 3.0 FMU.
#[derive(Clone, Copy)]
pub struct Fmi3Fmu {
    /// modelIdentifier: the FMU is `dist/fmi3/<name>.fmu`, its binary `<name>.so`.
    pub name: &'static str,
    /// The cdylib crate under fmu-build/cdylibs/ that exports this model.
    pub crate_name: &'static str,
    pub model_description: fn() -> String,
    /// The same documentation/index.html as the FMI 2.0 FMU.
    pub documentation: fn() -> String,
    pub instantiation_token: fn() -> String,
    pub variables: fn() -> &'static [crate::fmi2::Variable],
}

impl Fmi3Fmu {
    const fn of<M: crate::fmi2::Model>(crate_name: &'static str) -> Self {
        Fmi3Fmu {
            name: M::MODEL_NAME,
            crate_name,
            model_description: description::model_description::<M>,
            documentation: crate::fmi2::description::documentation_html::<M>,
            instantiation_token: description::instantiation_token::<M>,
            variables: M::variables,
        }
    }
}

/// Every FMI 3.0 FMU, in the order of [`crate::models::FMUS`] (a test checks that).
pub const FMUS: &[Fmi3Fmu] = &[
    Fmi3Fmu::of::<crate::models::MotherSubmarine>("fmi3_mother_submarine"),
    Fmi3Fmu::of::<crate::models::UuvPlant>("fmi3_uuv_plant"),
    Fmi3Fmu::of::<crate::models::UuvController>("fmi3_uuv_controller"),
];
