//! The importer's side of FMI 2.0 co-simulation: load a packaged FMU and drive its instances.
//!
//! [`Fmu::load`] reads the archive as a hostile one (`archive.rs`, [`crate::zip`]: bounded
//! inflation, no overlapping entries, no duplicate names, no path outside the archive), parses
//! `modelDescription.xml` ([`description`]) before anything else is inflated, extracts what the
//! import needs (the model description, `binaries/linux64/`, `resources/`) into a fresh
//! directory, `dlopen`s `binaries/linux64/<modelIdentifier>.so` and resolves the 34 FMI 2.0
//! co-simulation functions into a [`Functions`] table ([`library`]).
//! [`Fmu::instantiate`] gives an [`Instance`] ([`instance`]) whose calls return `Result`: an FMU
//! status other than OK or Warning is an [`ImportError::Call`] with the messages the FMU logged.
//!
//! Drop order: an [`Instance`] frees its component first, then its logger; the shared library
//! is closed, and the extracted directory removed, when the [`Fmu`] and its last instance are
//! gone (both hold the library through an `Rc`); at exit, or on SIGINT, SIGTERM or SIGHUP, if
//! they are still there ([`cleanup`]).

mod archive;
mod cleanup;
pub mod description;
pub mod instance;
pub mod library;

use std::fmt;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::fmi2::types::*;
use archive::UnpackDir;

pub use archive::{read_model_description, MAX_DESCRIPTION_SIZE};
pub use description::{ModelDescription, ScalarVariable, Start};
pub use instance::{callbacks, check_status, same_length, Instance, Log, LogMessage};
pub use library::{Functions, Library, FUNCTION_NAMES};

/// Where an FMU keeps the binary this loader opens.
const PLATFORM: &str = "linux64";

// ---------------------------------------------------------------------------------------------
// Errors

/// Everything that can go wrong while loading an FMU or calling it.
#[derive(Debug)]
pub enum ImportError {
    /// Reading the FMU file, or writing its extracted entries.
    Io { path: PathBuf, error: std::io::Error },
    /// The FMU file is not a ZIP archive this loader reads (other methods, corrupt or hostile
    /// entries: over a bound, overlapping, duplicate, outside the archive).
    Archive { path: PathBuf, message: String },
    /// `modelDescription.xml` is missing, malformed, or describes what this loader cannot drive.
    ModelDescription { path: PathBuf, message: String },
    /// `dlopen` failed, or the binary does not export every FMI 2.0 co-simulation function.
    Library { path: PathBuf, message: String },
    /// No variable of that name in the model description.
    UnknownVariable { model: String, name: String },
    /// A call the wrapper refused before reaching the FMU (e.g. slices of different lengths).
    Argument { function: &'static str, message: String },
    /// `fmi2Instantiate` returned null.
    Instantiate { model: String, instance: String, messages: Vec<LogMessage> },
    /// A call returned fmi2Discard, fmi2Error, fmi2Fatal (or fmi2Pending).
    Call { model: String, instance: String, function: &'static str, status: Fmi2Status, messages: Vec<LogMessage> },
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn log(f: &mut fmt::Formatter<'_>, messages: &[LogMessage]) -> fmt::Result {
            if messages.is_empty() {
                return write!(f, " (no log message)");
            }
            write!(f, ". FMU log:")?;
            for m in messages {
                write!(f, " {m}")?;
            }
            Ok(())
        }
        match self {
            ImportError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            ImportError::Archive { path, message }
            | ImportError::ModelDescription { path, message }
            | ImportError::Library { path, message } => write!(f, "{}: {message}", path.display()),
            ImportError::UnknownVariable { model, name } => write!(f, "{model} has no variable {name:?}"),
            ImportError::Argument { function, message } => write!(f, "{function}: {message}"),
            ImportError::Instantiate { model, instance, messages } => {
                write!(f, "{model}: fmi2Instantiate of {instance:?} returned null")?;
                log(f, messages)
            }
            ImportError::Call { model, instance, function, status, messages } => {
                write!(f, "{model} ({instance}): {function} returned {}", status_name(*status))?;
                log(f, messages)
            }
        }
    }
}

impl std::error::Error for ImportError {}

/// "fmi2OK", "fmi2Discard", ...
pub fn status_name(status: Fmi2Status) -> String {
    match status {
        FMI2_OK => "fmi2OK".into(),
        FMI2_WARNING => "fmi2Warning".into(),
        FMI2_DISCARD => "fmi2Discard".into(),
        FMI2_ERROR => "fmi2Error".into(),
        FMI2_FATAL => "fmi2Fatal".into(),
        FMI2_PENDING => "fmi2Pending".into(),
        other => format!("status {other} (not an fmi2Status)"),
    }
}

// ---------------------------------------------------------------------------------------------
// The FMU and its instances

/// What an FMU and its instances share. Fields drop in order: the library is closed before
/// its directory is removed.
struct Loaded {
    library: Library,
    description: ModelDescription,
    dir: UnpackDir,
}

/// A loaded FMU: its extracted files, its model description and its shared library. A clone is
/// another handle on the same loaded FMU (one extraction, one `dlopen`).
#[derive(Clone)]
pub struct Fmu {
    loaded: Rc<Loaded>,
}

impl Fmu {
    /// Loads the FMU at `path`, extracting it into a fresh temporary directory (removed when
    /// the FMU and its instances are dropped, at exit, or on SIGINT, SIGTERM, SIGHUP).
    pub fn load(path: &Path) -> Result<Fmu, ImportError> {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let stem: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
        Self::load_with(path, || UnpackDir::fresh(&stem))
    }

    /// Loads the FMU at `path`, extracting it into `dir` (created if missing, kept afterwards).
    pub fn load_into(path: &Path, dir: &Path) -> Result<Fmu, ImportError> {
        Self::load_with(path, || UnpackDir::kept(dir))
    }

    /// The archive and its model description checked first; the directory made only then.
    fn load_with(path: &Path, dir: impl FnOnce() -> Result<UnpackDir, ImportError>) -> Result<Fmu, ImportError> {
        let bytes = archive::read_file(path)?;
        let zip = archive::parse(path, &bytes)?;
        let description = archive::description(path, &zip)?;
        let binary = format!("binaries/{PLATFORM}/{}.so", description.model_identifier);
        let Some(binary) = zip.find(&binary).map(|e| e.path.clone()) else {
            let message = format!("no {binary} in the archive (modelIdentifier {:?})", description.model_identifier);
            return Err(ImportError::Archive { path: path.to_path_buf(), message });
        };
        let dir = {
            let _writing = cleanup::writing();
            let dir = dir()?;
            archive::extract(path, &zip, &dir.path)?;
            dir
        };
        let library = Library::open(&dir.path.join(&binary))?;
        Ok(Fmu { loaded: Rc::new(Loaded { library, description, dir }) })
    }

    pub fn description(&self) -> &ModelDescription {
        &self.loaded.description
    }

    /// The value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> Result<Fmi2ValueReference, ImportError> {
        self.loaded.description.vr(name)
    }

    /// The directory the archive was extracted into.
    pub fn unpack_dir(&self) -> &Path {
        &self.loaded.dir.path
    }

    pub fn functions(&self) -> &Functions {
        self.loaded.library.functions()
    }

    /// `fmi2Instantiate` as a co-simulation slave (not visible, debug logging off; the status
    /// categories log anyway), with a logger that collects the messages.
    pub fn instantiate(&self, instance_name: &str) -> Result<Instance, ImportError> {
        Instance::instantiate(&self.loaded, instance_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zip;

    #[test]
    fn extracts_what_the_import_needs_into_a_directory_removed_on_drop() {
        let a = zip::write(&[
            ("modelDescription.xml".into(), b"<x/>".to_vec()),
            ("binaries/linux64/M.so".into(), b"\x7fELF".to_vec()),
            ("binaries/linux64_other/N.so".into(), b"\x7fELF".to_vec()),
            ("binaries/win64/M.dll".into(), b"MZ".to_vec()),
            ("resources/".into(), Vec::new()),
            ("./resources//table.csv".into(), b"1,2".to_vec()),
            ("documentation/index.html".into(), b"<p/>".to_vec()),
        ]);
        let dir = UnpackDir::fresh("unit_test").expect("a temporary directory");
        let path = dir.path.clone();
        archive::extract(Path::new("unit.fmu"), &zip::Archive::parse(&a).expect("valid"), &path).expect("extracts");
        for (name, extracted) in [
            ("modelDescription.xml", true),
            ("binaries/linux64/M.so", true),
            ("resources/table.csv", true),
            ("binaries/linux64_other/N.so", false),
            ("binaries/win64/M.dll", false),
            ("documentation/index.html", false),
        ] {
            assert_eq!(path.join(name).is_file(), extracted, "{name}");
        }
        drop(dir);
        assert!(!path.exists());
    }
}
