//! The files fmu-build writes: under plain names that stay in their folder on every system the
//! packages go to, never onto one of the run's inputs, each complete or not at all
//! (docs/using-your-own-hull.md, "File names").

use std::collections::BTreeMap;
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// What a plain name cannot hold: the path separators, the rest of what Windows refuses in a
/// file name, and `#` and `%`, which the URI references of SSP's and OSP's `source` attributes
/// would read as a fragment or an escape. The control characters neither.
const FORBIDDEN: &str = "/\\:*?\"<>|#%";

/// The names Windows keeps for its devices: a file so named, whatever its extension, is the device.
const DEVICES: [&str; 4] = ["CON", "PRN", "AUX", "NUL"];
const NUMBERED_DEVICES: [&str; 2] = ["COM", "LPT"];

/// `name` is a plain file name: one that stays in the folder it is written to, under Linux and
/// Windows alike, and means itself in a URI reference. Refused: an empty name, `.` and `..`, a
/// character of [`FORBIDDEN`] or a control character (so no path, no drive letter, no NUL), a
/// final dot or space (Windows drops them), a device name (`CON`, `NUL`, `COM1`, `lpt9.txt`, ...).
pub fn plain(name: &str) -> Result<(), String> {
    let why = if name.is_empty() || name == "." || name == ".." {
        Some("it names no file".to_string())
    } else if let Some(c) = name.chars().find(|&c| c.is_control() || FORBIDDEN.contains(c)) {
        Some(format!("it holds {c:?}, and a file name here holds none of {FORBIDDEN} nor a control character"))
    } else if name.ends_with(['.', ' ']) {
        Some("it ends in a dot or a space, which Windows drops".to_string())
    } else {
        let stem = name.split('.').next().unwrap_or_default().trim_end().to_ascii_uppercase();
        let numbered = |d: &str| stem.strip_prefix(d).is_some_and(|n| matches!(n, "0" | "1" | "2" | "3" | "4" | "5" | "6" | "7" | "8" | "9" | "¹" | "²" | "³"));
        (DEVICES.contains(&stem.as_str()) || NUMBERED_DEVICES.into_iter().any(numbered))
            .then(|| format!("Windows keeps the name {stem} for a device"))
    };
    match why {
        Some(why) => Err(format!("{name:?} cannot name a file in the package: {why}")),
        None => Ok(()),
    }
}

/// `name` is a plain name (see [`plain`]) ending in `.fmu` (in any case) with something before it.
pub fn fmu_file_name(name: &str) -> Result<(), String> {
    plain(name)?;
    let stem = name.len().checked_sub(4).filter(|&at| name.is_char_boundary(at) && name[at..].eq_ignore_ascii_case(".fmu"));
    match stem {
        Some(at) if at > 0 => Ok(()),
        _ => Err(format!("{name:?} cannot name the FMU in the package: an FMU's file name ends in .fmu, with a name before it")),
    }
}

/// The file `path` is, whatever the name it is reached by (another spelling, a link): its
/// device and inode; `None` when there is no such file.
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// A file to write: its name in the folder, its bytes.
pub type File = (String, Vec<u8>);

/// Writes `files` into `dir` (created if need be) and returns their paths. Nothing is written
/// when `dir` is a file, two of the names are one for Windows (they differ only in case), a
/// name is not [`plain`] or is a folder's, or a file would land on one of `inputs` (the same
/// file by device and inode: another spelling of its path, a link to it or to its folder).
pub fn write_all(dir: &Path, files: &[File], inputs: &[&Path]) -> Result<Vec<PathBuf>, String> {
    let inputs: Vec<_> = inputs.iter().filter_map(|p| identity(p).map(|id| (id, *p))).collect();
    let input_at = |path: &Path| identity(path).and_then(|id| inputs.iter().find(|(i, _)| *i == id)).map(|(_, p)| *p);
    if let Some(input) = input_at(dir) {
        return Err(format!("{} is not a folder but {}, an input of this run: fmu-build never writes onto its inputs", dir.display(), input.display()));
    }
    if dir.exists() && !dir.is_dir() {
        return Err(format!("{} is not a folder", dir.display()));
    }
    let mut seen = BTreeMap::new();
    for (name, _) in files {
        plain(name)?;
        if let Some(other) = seen.insert(name.to_lowercase(), name) {
            return Err(format!("{other:?} and {name:?} would be one file on Windows: the names must differ in more than case"));
        }
        let path = dir.join(name);
        if let Some(input) = input_at(&path) {
            return Err(format!(
                "{} would overwrite {}, an input of this run: fmu-build never writes onto its inputs (choose another folder)",
                path.display(),
                input.display()
            ));
        }
        if path.is_dir() {
            return Err(format!("{} is a folder", path.display()));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut written = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(name);
        write(&path, bytes)?;
        written.push(path);
    }
    Ok(written)
}

/// Writes `bytes` at `path` (its folder created if need be) under a temporary name in the same
/// folder, then renames it into place: a failure leaves the old file, or none, never part of
/// one, and a link at `path` is replaced, not written through.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let name = path.file_name().ok_or_else(|| format!("{}: not a file name", path.display()))?.to_string_lossy();
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut attempt = 0;
    let (tmp, mut file) = loop {
        let tmp = dir.join(format!(".{name}.{}-{attempt}.tmp", std::process::id()));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => break (tmp, file),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => attempt += 1,
            Err(e) => return Err(format!("{}: {e}", tmp.display())),
        }
    };
    let done = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = done.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("{}: {e}", path.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::osp::tests::Scratch;

    #[test]
    fn plain_names_stay_in_their_folder_everywhere() {
        for ok in ["ThirdPartyHull.fmu", "R&D 'v2'.fmu", "Rumpf ø.fmu", ".hidden.fmu", "CONSOLE.fmu", "COM10.fmu", "a..b.fmu"] {
            fmu_file_name(ok).unwrap_or_else(|e| panic!("{e}"));
        }
        for (bad, why) in [
            (r"..\..\..\evil.fmu", "holds '\\\\'"),
            ("../evil.fmu", "holds '/'"),
            ("C:evil.fmu", "holds ':'"),
            ("nul\u{0}.fmu", "control"),
            ("R&D <v2>.fmu", "holds '<'"),
            ("hull#2.fmu", "holds '#'"),
            ("CON.fmu", "CON for a device"),
            ("con .fmu", "CON for a device"),
            ("Com1.fmu", "COM1 for a device"),
            ("LPT¹.fmu", "for a device"),
            ("aux.tar.fmu", "AUX for a device"),
            ("hull.fmu.", "ends in a dot"),
            ("hull.fmu ", "ends in a dot or a space"),
            ("..", "names no file"),
            ("hull.zip", "ends in .fmu"),
            (".fmu", "ends in .fmu"),
            ("ü.fm", "ends in .fmu"),
        ] {
            let err = fmu_file_name(bad).unwrap_err();
            assert!(err.contains(&format!("{bad:?}")) && err.contains(why), "{bad}: {err}");
        }
    }

    #[test]
    fn nothing_is_written_onto_an_input_or_under_a_name_windows_merges() {
        let s = Scratch::new("write-all");
        let input = s.0.join("in").join("Hull.fmu");
        write(&input, b"the hull").unwrap();
        std::os::unix::fs::symlink(s.0.join("in"), s.0.join("link")).unwrap();
        let files = |name: &str| vec![("a.xml".to_string(), b"a".to_vec()), (name.to_string(), b"copy".to_vec())];
        for (dir, name, why) in [
            (s.0.join("in"), "Hull.fmu", "would overwrite"),
            (s.0.join("link"), "Hull.fmu", "would overwrite"),
            (s.0.join("in").join("..").join("in"), "Hull.fmu", "would overwrite"),
            (input.clone(), "Hull.fmu", "an input of this run"),
            (s.0.join("out"), "A.XML", "one file on Windows"),
            (s.0.join("out"), "../a.fmu", "holds '/'"),
        ] {
            let err = write_all(&dir, &files(name), &[&input]).unwrap_err();
            assert!(err.contains(why), "{}: {err}", dir.display());
            assert_eq!(std::fs::read(&input).unwrap(), b"the hull");
            assert_eq!(std::fs::read_dir(s.0.join("in")).unwrap().count(), 1, "nothing beside the input");
            assert!(!s.0.join("out").exists());
        }
        let written = write_all(&s.0.join("out"), &files("Hull.fmu"), &[&input]).unwrap();
        assert_eq!(written, [s.0.join("out").join("a.xml"), s.0.join("out").join("Hull.fmu")]);
        assert_eq!(std::fs::read(&written[1]).unwrap(), b"copy");
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_other() {
        let s = Scratch::new("write");
        let path = s.0.join("OspSystemStructure.xml");
        write(&path, b"old").unwrap();
        write(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        // A folder in the way: the rename fails, the temporary file goes.
        std::fs::create_dir(s.0.join("UuvTracking.ssp")).unwrap();
        std::fs::write(s.0.join("UuvTracking.ssp").join("x"), b"").unwrap();
        assert!(write(&s.0.join("UuvTracking.ssp"), b"zip").is_err());
        let mut names: Vec<_> = std::fs::read_dir(&s.0).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        assert_eq!(names, ["OspSystemStructure.xml", "UuvTracking.ssp"]);
        // A link at the target is replaced, not written through.
        let elsewhere = s.0.join("elsewhere.txt");
        std::fs::write(&elsewhere, b"keep").unwrap();
        std::os::unix::fs::symlink(&elsewhere, s.0.join("linked.xml")).unwrap();
        write(&s.0.join("linked.xml"), b"new").unwrap();
        assert_eq!(std::fs::read(&elsewhere).unwrap(), b"keep");
        assert_eq!(std::fs::read(s.0.join("linked.xml")).unwrap(), b"new");
    }
}
