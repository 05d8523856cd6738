//! The FMI 3.0 flavour: builds the `fmi3_*` cdylibs (uuv-fmi with feature `fmi3`, in a cargo
//! run of their own so the FMI 2.0 binaries keep their feature set) and packages
//! dist/fmi3/<Model>.fmu; keeps modelDescription/fmi3/<Model>.xml.

use std::path::{Path, PathBuf};

use fmu_build::{Fmu, FMUS};

fn description_path(root: &Path, fmu: &Fmu) -> PathBuf {
    root.join("modelDescription").join("fmi3").join(format!("{}.xml", fmu.name))
}

/// The stale checked-in descriptions, as paths.
pub fn stale_descriptions(root: &Path) -> Vec<String> {
    FMUS.iter()
        .map(|fmu| description_path(root, fmu))
        .zip(FMUS)
        .filter(|(path, fmu)| std::fs::read_to_string(path).unwrap_or_default() != (fmu.model_description3)())
        .map(|(path, _)| path.display().to_string())
        .collect()
}

pub fn write_descriptions(root: &Path) -> Result<(), String> {
    for fmu in FMUS {
        let path = description_path(root, fmu);
        crate::files::write(&path, (fmu.model_description3)().as_bytes())?;
    }
    Ok(())
}

/// Builds the FMI 3.0 cdylibs for the host; returns each one's path, in the order of [`FMUS`].
pub fn build(root: &Path, release: &Path) -> Result<Vec<PathBuf>, String> {
    crate::cargo_build(root, FMUS.iter().map(Fmu::crate_name3), "the FMI 3.0 binaries")?;
    Ok(FMUS.iter().map(|fmu| release.join(format!("lib{}.so", fmu.crate_name3()))).collect())
}

/// Packages `out/fmi3/<Model>.fmu` with one binary per (FMI 3.0 platform tuple, bytes), e.g.
/// `("x86_64-linux", so)`, as `binaries/<tuple>/<Model>.<so|dll>`.
pub fn package(out: &Path, fmu: &Fmu, binaries: &[(&str, Vec<u8>)]) -> Result<PathBuf, String> {
    let mut files = vec![("modelDescription.xml".to_string(), (fmu.model_description3)().into_bytes())];
    for (platform, bytes) in binaries {
        let ext = if platform.ends_with("-windows") { "dll" } else { "so" };
        files.push((format!("binaries/{platform}/{}.{ext}", fmu.name), bytes.clone()));
    }
    files.push(("documentation/index.html".to_string(), fmu.documentation().into_bytes()));
    let path = out.join("fmi3").join(format!("{}.fmu", fmu.name));
    crate::files::write(&path, &uuv_fmi::zip::write(&files))?;
    Ok(path)
}

/// Builds and packages every FMI 3.0 FMU into `out/fmi3/`; returns the paths written.
pub fn build_and_package(root: &Path, release: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
    let libs = build(root, release)?;
    let crates: Vec<String> = FMUS.iter().map(Fmu::crate_name3).collect();
    let dlls = crate::windows::build_dlls(root, &crate::target_dir(root), &crates)?;
    let mut written = Vec::new();
    for ((fmu, lib), dll) in FMUS.iter().zip(&libs).zip(&dlls) {
        let so = std::fs::read(lib).map_err(|e| format!("{}: {e}", lib.display()))?;
        let dll = std::fs::read(dll).map_err(|e| format!("{}: {e}", dll.display()))?;
        written.push(package(out, fmu, &[("x86_64-linux", so), ("x86_64-windows", dll)])?);
    }
    Ok(written)
}
