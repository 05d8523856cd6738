//! fmu-build: builds the release cdylibs (for Linux, and for Windows in `windows.rs`) and
//! packages dist/<Model>.fmu, with the model description generated from the models'
//! declarations; keeps modelDescription/<Model>.xml.
//!
//! Usage: `cargo run --release -p fmu-build -- [COMMAND] [--out DIR]`
//! - no command: build and package every FMU into dist/ (or DIR), the FMI 3.0 ones into
//!   dist/fmi3/ (`fmi3.rs`), then dist/UuvTracking.ssp;
//! - `descriptions`: write modelDescription/<Model>.xml (commit them: a test fails when the
//!   checked-in files differ from what the code generates);
//! - `check`: compare modelDescription/*.xml with what the code generates (exit 1 on a difference);
//! - `hull --plant PATH [--connect THEIRS=OURS]... [--loop NAME | --scenario NAME] [--dist DIR]
//!   --out DIR`: the SSP package and the OSP configuration of a loop with a hull FMU of one's own
//!   in UuvPlant's place, each `--connect` naming one of its variables that the loop knows as
//!   UuvPlant's OURS (docs/using-your-own-hull.md).
//!
//! The build also writes the OSP configurations (`osp.rs`): dist/<Model>_OspModelDescription.xml
//! and dist/osp/<loop>/OspSystemStructure.xml (docs/using-osp.md).

mod files;
mod fmi3;
mod osp;
mod ssp;
mod windows;
mod wiring;
mod xml;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use fmu_build::{Fmu, FMUS};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("fmu-build lives in the workspace").to_path_buf()
}

fn check_descriptions(root: &Path) -> Result<(), String> {
    let mut stale = Vec::new();
    for fmu in FMUS {
        let path = root.join("modelDescription").join(format!("{}.xml", fmu.name));
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        if on_disk != (fmu.model_description)() {
            stale.push(path.display().to_string());
        }
    }
    stale.extend(fmi3::stale_descriptions(root));
    if stale.is_empty() {
        Ok(())
    } else {
        Err(format!("out of date (run `cargo run -p fmu-build -- descriptions`): {}", stale.join(", ")))
    }
}

fn write_descriptions(root: &Path) -> Result<(), String> {
    for fmu in FMUS {
        let path = root.join("modelDescription").join(format!("{}.xml", fmu.name));
        files::write(&path, (fmu.model_description)().as_bytes())?;
    }
    fmi3::write_descriptions(root)
}

fn build(root: &Path) -> Result<PathBuf, String> {
    cargo_build(root, FMUS.iter().map(Fmu::crate_name), "the FMU binaries")?;
    Ok(target_dir(root).join("release"))
}

/// `cargo build --release -p <crate>...` in the workspace (`what` names them in an error).
fn cargo_build(root: &Path, crates: impl Iterator<Item = String>, what: &str) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root).args(["build", "--release"]);
    for name in crates {
        cmd.args(["-p", &name]);
    }
    let status = cmd.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build of {what} failed"));
    }
    Ok(())
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|_| root.join("target"))
}

fn package(out: &Path, release: &Path, dll: &Path, fmu: &Fmu) -> Result<PathBuf, String> {
    let lib = release.join(format!("lib{}.so", fmu.crate_name()));
    let binary = std::fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
    let dll = std::fs::read(dll).map_err(|e| format!("{}: {e}", dll.display()))?;
    let files = vec![
        ("modelDescription.xml".to_string(), (fmu.model_description)().into_bytes()),
        (format!("binaries/linux64/{}.so", fmu.name), binary),
        (format!("binaries/win64/{}.dll", fmu.name), dll),
        ("documentation/index.html".to_string(), fmu.documentation().into_bytes()),
    ];
    let path = out.join(format!("{}.fmu", fmu.name));
    files::write(&path, &uuv_fmi::zip::write(&files))?;
    Ok(path)
}

/// `hull`: see the module's documentation.
fn hull(root: &Path, args: &[String]) -> Result<(), String> {
    let (mut plant, mut out, mut loop_name, mut scenario) = (None, None, None, None);
    let mut dist = root.join("dist");
    let mut names = Vec::new();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().cloned().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--plant" => plant = Some(PathBuf::from(value()?)),
            "--out" => out = Some(PathBuf::from(value()?)),
            "--dist" => dist = PathBuf::from(value()?),
            "--loop" => loop_name = Some(value()?),
            "--scenario" => scenario = Some(value()?),
            "--connect" => names.push(uuv_fmi::wiring::connect(&value()?)?),
            other => return Err(format!("hull: unknown option {other:?} (--plant PATH --connect THEIRS=OURS ... --loop NAME | --scenario NAME --dist DIR --out DIR)")),
        }
    }
    let plant = plant.ok_or("hull: --plant PATH is needed")?;
    let out = out.ok_or("hull: --out DIR is needed")?;
    let d = uuv_fmi::system::Declaration::read(root)?;
    let sc = match (scenario, loop_name) {
        (Some(_), Some(_)) => return Err("hull: --loop or --scenario, not both".into()),
        (Some(name), None) => d.scenario(&name)?,
        (None, name) => {
            let name = name.unwrap_or_else(|| "paper".into());
            let bound = osp::SCENARIOS.iter().filter_map(|s| d.scenario(s).ok()).find(|s| s.loop_name == name);
            bound.ok_or_else(|| format!("hull: --loop {name:?}: no shipped configuration binds that loop (use --scenario)"))?
        }
    };
    let unit = wiring::Unit::foreign(&plant, names)?;
    for path in osp::write_hull(&d, sc, &dist, unit, &out)? {
        println!("{}", path.display());
    }
    Ok(())
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = root();
    match args.first().map(String::as_str) {
        Some("check") => return check_descriptions(&root),
        Some("descriptions") => return write_descriptions(&root),
        Some("hull") => return hull(&root, &args[1..]),
        Some("--out") | None => {}
        Some(other) => return Err(format!("unknown command '{other}' (commands: descriptions, check, hull; option: --out DIR)")),
    }
    let out = match args.iter().position(|a| a == "--out") {
        Some(i) => PathBuf::from(args.get(i + 1).ok_or("--out needs a directory")?),
        None => root.join("dist"),
    };
    let release = build(&root)?;
    let crates: Vec<String> = FMUS.iter().map(Fmu::crate_name).collect();
    let dlls = windows::build_dlls(&root, &target_dir(&root), &crates)?;
    for (fmu, dll) in FMUS.iter().zip(&dlls) {
        let path = package(&out, &release, dll, fmu)?;
        println!("{}", path.display());
    }
    for path in fmi3::build_and_package(&root, &release, &out)? {
        println!("{}", path.display());
    }
    // The SSP packs the FMUs just written, so it comes after them.
    println!("{}", ssp::package(&root, &out)?.display());
    for path in osp::write_dist(&root, &out)? {
        println!("{}", path.display());
    }
    if let Err(e) = check_descriptions(&root) {
        eprintln!("fmu-build: warning: modelDescription/ {}", uuv_fmi::message::one_line(&e));
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: {}", uuv_fmi::message::one_line(&e));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use uuv_fmi::fmu::VarType;
    use uuv_fmi::importer::{ModelDescription, Start};

    use super::FMUS;

    /// Every FMU's generated description reads back through the importer as its declaration says.
    #[test]
    fn the_importer_parses_every_generated_description() {
        for fmu in FMUS {
            let md = ModelDescription::parse(&(fmu.model_description)()).expect("our own description parses");
            assert_eq!(md.model_name, fmu.name);
            assert_eq!(md.model_identifier, fmu.name);
            assert_eq!(md.guid, (fmu.guid)());
            let declared = (fmu.variables)();
            assert_eq!(md.variables.len(), declared.len());
            for (i, (v, d)) in md.variables.iter().zip(declared).enumerate() {
                assert_eq!((v.name.as_str(), v.value_reference, v.causality, v.ty), (d.name, i as u32, d.causality, d.ty));
                let expected = d.has_start().then_some(match d.ty {
                    VarType::Real => Start::Real(d.start),
                    VarType::Integer => Start::Integer(d.start as i32),
                    VarType::Boolean => Start::Boolean(d.start != 0.0),
                });
                assert_eq!(v.start, expected, "{}.{}", fmu.name, d.name);
            }
            assert!(md.vr("no_such_variable").is_err_and(|e| e.to_string().contains("no_such_variable")));
        }
    }
}
