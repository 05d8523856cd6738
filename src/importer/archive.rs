//! The FMU's archive, read as a hostile one ([`crate::zip`]): the file read only within
//! [`zip::MAX_TOTAL_SIZE`], the central directory and local headers checked, the model
//! description read and parsed before any other entry is inflated, then only what the import
//! needs extracted ([`needed`]) into a directory removed with the FMU ([`UnpackDir`],
//! [`cleanup`](super::cleanup)).

use std::io::Read;
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::cleanup;
use super::description::ModelDescription;
use super::{ImportError, PLATFORM};
use crate::zip::{self, Archive, CopyError};

/// The FMU file's bytes; a file larger than [`zip::MAX_TOTAL_SIZE`] is refused unread.
pub(super) fn read_file(path: &Path) -> Result<Vec<u8>, ImportError> {
    let io = |error| ImportError::Io { path: path.to_path_buf(), error };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let too_large = |len: u64| ImportError::Archive {
        path: path.to_path_buf(),
        message: format!("{len} bytes, above the bound of {} bytes per archive (zip::MAX_TOTAL_SIZE)", zip::MAX_TOTAL_SIZE),
    };
    if len > zip::MAX_TOTAL_SIZE {
        return Err(too_large(len));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // A file that grows while it is read is held to the bound too.
    file.take(zip::MAX_TOTAL_SIZE + 1).read_to_end(&mut bytes).map_err(io)?;
    match bytes.len() as u64 {
        n if n > zip::MAX_TOTAL_SIZE => Err(too_large(n)),
        _ => Ok(bytes),
    }
}

/// The archive in `bytes` (of the file at `path`), checked.
pub(super) fn parse<'a>(path: &Path, bytes: &'a [u8]) -> Result<Archive<'a>, ImportError> {
    Archive::parse(bytes).map_err(|message| ImportError::Archive { path: path.to_path_buf(), message })
}

/// The most bytes a `modelDescription.xml` may have: 64 MiB, room for a few hundred thousand
/// variables (this project's are 7-40 kB). A larger one is refused before it is inflated, so
/// that neither its inflation nor its extraction costs more than that.
pub const MAX_DESCRIPTION_SIZE: u64 = 64 << 20;

/// The archive's `modelDescription.xml`, parsed.
pub(super) fn description(path: &Path, archive: &Archive) -> Result<ModelDescription, ImportError> {
    let md_error = |message: String| ImportError::ModelDescription { path: path.to_path_buf(), message };
    let entry = archive.find("modelDescription.xml").ok_or_else(|| md_error("no modelDescription.xml in the archive".into()))?;
    if entry.size() > MAX_DESCRIPTION_SIZE {
        return Err(md_error(format!(
            "modelDescription.xml: {} bytes, above the bound of {MAX_DESCRIPTION_SIZE} bytes for a model description (importer::MAX_DESCRIPTION_SIZE)",
            entry.size()
        )));
    }
    let xml = archive.read(entry).map_err(|message| ImportError::Archive { path: path.to_path_buf(), message })?;
    let xml = std::str::from_utf8(&xml).map_err(|_| md_error("modelDescription.xml is not UTF-8".into()))?;
    ModelDescription::parse(xml).map_err(md_error)
}

/// The model description of the FMU at `path`, the archive checked as [`super::Fmu::load`]
/// checks it; nothing is extracted.
pub fn read_model_description(path: &Path) -> Result<ModelDescription, ImportError> {
    let bytes = read_file(path)?;
    description(path, &parse(path, &bytes)?)
}

/// Whether the import needs the entry on disk: the model description, the folder of this
/// platform's binaries (the binary and any library beside it) and the resources (the
/// `fmuResourceLocation` of fmi2Instantiate). Documentation, sources and the binaries of other
/// platforms stay in the archive (checked, never inflated).
pub(super) fn needed(path: &str) -> bool {
    let mut parts = path.split('/');
    match (parts.next(), parts.next()) {
        (Some("modelDescription.xml"), None) | (Some("resources"), _) => true,
        (Some("binaries"), Some(platform)) => platform == PLATFORM,
        _ => false,
    }
}

/// Writes the entries of `archive` (the FMU at `path`) that the import needs below `dir`; an
/// entry that fails is removed.
pub(super) fn extract(path: &Path, archive: &Archive, dir: &Path) -> Result<(), ImportError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| ImportError::Io { path, error }
    };
    for e in archive.entries().iter().filter(|e| needed(&e.path)) {
        // Archive::parse refused every name that is not a relative path inside the archive.
        let target = dir.join(&e.path);
        if e.is_dir() {
            std::fs::create_dir_all(&target).map_err(io(&target))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        let mut file = std::fs::File::create(&target).map_err(io(&target))?;
        if let Err(err) = archive.copy_to(e, &mut file) {
            drop(file);
            let _ = std::fs::remove_file(&target);
            return Err(match err {
                CopyError::Archive(message) => ImportError::Archive { path: path.to_path_buf(), message },
                CopyError::Write(error) => ImportError::Io { path: target, error },
            });
        }
    }
    Ok(())
}

/// Where the archive was extracted; removed on drop if we made it.
pub(super) struct UnpackDir {
    pub(super) path: PathBuf,
    /// Ours to remove (registered with [`cleanup`]), or one we were given.
    remove: bool,
    /// Our lock on it ([`cleanup::hold`]).
    _lock: Option<OwnedFd>,
}

impl UnpackDir {
    /// A new directory under the system's temporary directory, removed on drop, at exit or on
    /// a signal ([`cleanup`]); one that an ended process left there is removed first.
    pub(super) fn fresh(stem: &str) -> Result<UnpackDir, ImportError> {
        static SEQ: AtomicUsize = AtomicUsize::new(0);
        let base = std::env::temp_dir();
        cleanup::reap(&base);
        loop {
            let n = SEQ.fetch_add(1, Ordering::Relaxed);
            let path = base.join(format!("{}{stem}-{}-{n}", cleanup::PREFIX, std::process::id()));
            match std::fs::create_dir(&path) {
                Ok(()) => {
                    cleanup::register(&path);
                    let lock = cleanup::hold(&path);
                    return Ok(UnpackDir { path, remove: true, _lock: lock });
                }
                // Left behind by an earlier process with our pid: take the next number.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1_000_000 => continue,
                Err(error) => return Err(ImportError::Io { path, error }),
            }
        }
    }

    /// `path`, created if missing and kept afterwards.
    pub(super) fn kept(path: &Path) -> Result<UnpackDir, ImportError> {
        std::fs::create_dir_all(path).map_err(|error| ImportError::Io { path: path.to_path_buf(), error })?;
        Ok(UnpackDir { path: path.to_path_buf(), remove: false, _lock: None })
    }
}

impl Drop for UnpackDir {
    fn drop(&mut self) {
        if self.remove {
            cleanup::remove(&self.path);
        }
    }
}
