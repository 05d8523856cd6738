//! The FMUs this project ships, and what the packaging, the checks and the tests need to know
//! of each: its model, its two model descriptions, its documentation and the cdylib crates
//! that export it (by convention `fmu-build/cdylibs/<model in snake case>` for FMI 2.0 and
//! `fmi3_<...>` for FMI 3.0, each one line: `export_fmi2!(Model)` or `export_fmi3!(Model)`).

use uuv_fmi::fmu::{documentation::documentation_html, Model, Variable};
use uuv_fmi::models::{MotherSubmarine, UuvController, UuvFollowController, UuvPlant};
use uuv_fmi::{fmi2, fmi3};

/// One FMU, in both FMI versions.
#[derive(Clone, Copy, Debug)]
pub struct Fmu {
    /// modelIdentifier: the FMU is `dist/<name>.fmu` (`dist/fmi3/<name>.fmu`).
    pub name: &'static str,
    pub variables: fn() -> &'static [Variable],
    pub guid: fn() -> String,
    pub model_description: fn() -> String,
    pub instantiation_token: fn() -> String,
    pub model_description3: fn() -> String,
    documentation: fn(&str) -> String,
}

impl Fmu {
    const fn of<M: Model>() -> Self {
        Fmu {
            name: M::MODEL_NAME,
            variables: M::variables,
            guid: fmi2::description::guid::<M>,
            model_description: fmi2::description::model_description::<M>,
            instantiation_token: fmi3::instantiation_token::<M>,
            model_description3: fmi3::model_description::<M>,
            documentation: documentation_html::<M>,
        }
    }

    /// documentation/index.html, the same in both FMI versions.
    pub fn documentation(&self) -> String {
        let identity = format!("FMI 2.0 GUID {}, FMI 3.0 instantiation token {}", (self.guid)(), (self.instantiation_token)());
        (self.documentation)(&identity)
    }

    /// The cdylib crate that exports the FMI 2.0 binary: the identifier in snake case.
    pub fn crate_name(&self) -> String {
        let mut out = String::new();
        for (i, c) in self.name.char_indices() {
            if c.is_ascii_uppercase() && i > 0 {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        }
        out
    }

    /// The cdylib crate that exports the FMI 3.0 binary.
    pub fn crate_name3(&self) -> String {
        format!("fmi3_{}", self.crate_name())
    }

    pub fn by_name(name: &str) -> Result<&'static Fmu, String> {
        FMUS.iter().find(|f| f.name == name).ok_or_else(|| format!("no FMU named {name}"))
    }
}

/// Every FMU this project ships.
pub const FMUS: &[Fmu] =
    &[Fmu::of::<MotherSubmarine>(), Fmu::of::<UuvPlant>(), Fmu::of::<UuvController>(), Fmu::of::<UuvFollowController>()];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crate_names_follow_the_cdylib_folders() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cdylibs");
        for fmu in FMUS {
            for krate in [fmu.crate_name(), fmu.crate_name3()] {
                assert!(root.join(&krate).join("Cargo.toml").is_file(), "{}: no fmu-build/cdylibs/{krate}", fmu.name);
            }
        }
        assert_eq!(FMUS[0].crate_name(), "mother_submarine");
    }
}
