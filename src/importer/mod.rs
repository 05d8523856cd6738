//! The importer's side of FMI 2.0 co-simulation: load a packaged FMU and drive its instances.
//!
//! [`Fmu::load`] reads the archive's central directory, extracts its entries (stored ones only,
//! as `fmu-build` writes them; [`crate::zip`]) into a fresh directory, parses
//! `modelDescription.xml` ([`description`]), `dlopen`s `binaries/linux64/<modelIdentifier>.so` and
//! resolves the 34 FMI 2.0 co-simulation functions into a [`Functions`] table ([`library`]).
//! [`Fmu::instantiate`] gives an [`Instance`] ([`instance`]) whose calls return `Result`: an FMU
//! status other than OK or Warning is an [`ImportError::Call`] with the messages the FMU logged.
//!
//! Drop order: an [`Instance`] frees its component first, then its logger; the shared library
//! is closed, and the extracted directory removed, when the [`Fmu`] and its last instance are
//! gone (both hold the library through an `Rc`).

pub mod description;
pub mod instance;
pub mod library;

use std::fmt;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::fmi2::types::*;
use crate::zip;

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
    /// The FMU file is not a ZIP archive this loader reads (compressed or corrupt entries).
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
// Extraction

/// The entry's path below the extraction directory; refuses absolute paths and `..`.
fn relative_path(name: &str) -> Result<PathBuf, String> {
    let path = Path::new(name);
    if name.is_empty() || name.contains('\\') || !path.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)) {
        return Err(format!("entry {name:?}: not a relative path inside the archive"));
    }
    Ok(path.to_path_buf())
}

/// Writes every entry of `archive` below `dir`.
fn extract(archive: &[u8], entries: &[zip::Entry], dir: &Path) -> Result<(), ImportError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| ImportError::Io { path, error }
    };
    for e in entries {
        let rel = relative_path(&e.name).map_err(|message| ImportError::Archive { path: dir.to_path_buf(), message })?;
        let target = dir.join(rel);
        if e.name.ends_with('/') {
            std::fs::create_dir_all(&target).map_err(io(&target))?;
            continue;
        }
        let data = zip::entry_data(archive, e).map_err(|message| ImportError::Archive { path: dir.to_path_buf(), message })?;
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        std::fs::write(&target, &data).map_err(io(&target))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The FMU and its instances

/// Where the archive was extracted; removed on drop if we made it.
struct UnpackDir {
    path: PathBuf,
    remove: bool,
}

impl UnpackDir {
    /// A new directory under the system's temporary directory.
    fn fresh(stem: &str) -> Result<UnpackDir, ImportError> {
        static SEQ: AtomicUsize = AtomicUsize::new(0);
        let base = std::env::temp_dir();
        loop {
            let n = SEQ.fetch_add(1, Ordering::Relaxed);
            let path = base.join(format!("uuv-fmi-{stem}-{}-{n}", std::process::id()));
            match std::fs::create_dir(&path) {
                Ok(()) => return Ok(UnpackDir { path, remove: true }),
                // Left behind by an earlier process with our pid: take the next number.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1_000_000 => continue,
                Err(error) => return Err(ImportError::Io { path, error }),
            }
        }
    }
}

impl Drop for UnpackDir {
    fn drop(&mut self) {
        if self.remove {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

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
    /// the FMU and its instances are dropped).
    pub fn load(path: &Path) -> Result<Fmu, ImportError> {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let stem: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
        Self::load_in(path, UnpackDir::fresh(&stem)?)
    }

    /// Loads the FMU at `path`, extracting it into `dir` (created if missing, kept afterwards).
    pub fn load_into(path: &Path, dir: &Path) -> Result<Fmu, ImportError> {
        std::fs::create_dir_all(dir).map_err(|error| ImportError::Io { path: dir.to_path_buf(), error })?;
        Self::load_in(path, UnpackDir { path: dir.to_path_buf(), remove: false })
    }

    fn load_in(path: &Path, dir: UnpackDir) -> Result<Fmu, ImportError> {
        let bytes = std::fs::read(path).map_err(|error| ImportError::Io { path: path.to_path_buf(), error })?;
        let archive = |message: String| ImportError::Archive { path: path.to_path_buf(), message };
        let entries = zip::central_directory(&bytes).map_err(archive)?;
        extract(&bytes, &entries, &dir.path).map_err(|e| match e {
            ImportError::Archive { message, .. } => archive(message),
            other => other,
        })?;
        let md_error = |message: String| ImportError::ModelDescription { path: path.to_path_buf(), message };
        let md_entry = entries
            .iter()
            .find(|e| e.name == "modelDescription.xml")
            .ok_or_else(|| md_error("no modelDescription.xml in the archive".into()))?;
        let xml = zip::entry_data(&bytes, md_entry).map_err(archive)?;
        let xml = std::str::from_utf8(&xml).map_err(|_| md_error("modelDescription.xml is not UTF-8".into()))?;
        let description = ModelDescription::parse(xml).map_err(md_error)?;
        let binary = format!("binaries/{PLATFORM}/{}.so", description.model_identifier);
        if relative_path(&binary).is_err() || !entries.iter().any(|e| e.name == binary) {
            return Err(archive(format!("no {binary} in the archive (modelIdentifier {:?})", description.model_identifier)));
        }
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

    #[test]
    fn refuses_paths_outside_the_directory() {
        for name in ["../evil", "/etc/passwd", "a/../../b", "a\\b", ""] {
            assert!(relative_path(name).is_err(), "{name:?}");
        }
        assert_eq!(relative_path("binaries/linux64/M.so"), Ok(PathBuf::from("binaries/linux64/M.so")));
    }

    #[test]
    fn extracts_into_a_directory_removed_on_drop() {
        let a = zip::write(&[("modelDescription.xml".into(), b"<x/>".to_vec()), ("documentation/index.html".into(), b"<p/>".to_vec())]);
        let dir = UnpackDir::fresh("unit_test").expect("a temporary directory");
        let path = dir.path.clone();
        extract(&a, &zip::central_directory(&a).expect("valid"), &path).expect("extracts");
        assert_eq!(std::fs::read(path.join("documentation/index.html")).expect("written"), b"<p/>");
        drop(dir);
        assert!(!path.exists());
    }
}
