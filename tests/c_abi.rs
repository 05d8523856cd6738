//! The built FMU binaries, loaded with dlopen like an importer would: every function in every
//! state standard calls reach, every bad argument, state round trips, time without drift,
//! threads; and what the shared library exports and links against.
//!
//! Needs the release binaries: `cargo run --release -p fmu-build` first (run.sh does it).
//! UUV_FMU_LIB_DIR overrides where they are looked for (default $CARGO_TARGET_DIR/release, or
//! target/release).

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::Subject;
use uuv_fmi::models::{FmuInfo, FMUS};

fn lib_path(fmu: &FmuInfo) -> PathBuf {
    let target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    let dir = std::env::var("UUV_FMU_LIB_DIR").map(PathBuf::from).unwrap_or_else(|_| target.join("release"));
    let path = dir.join(format!("lib{}.so", fmu.crate_name));
    assert!(path.exists(), "{} is missing: run `cargo run --release -p fmu-build` first", path.display());
    path
}

fn subjects() -> Vec<Subject> {
    FMUS.iter()
        .map(|fmu| Subject {
            api: common::load(&lib_path(fmu)),
            name: fmu.name,
            guid: fmu.guid,
            variables: fmu.variables,
            knob: match fmu.name {
                "MotherSubmarine" => "A_x",
                "UuvPlant" => "m",
                "UuvController" => "k6",
                other => panic!("name a parameter of {other} that shows in its outputs"),
            },
        })
        .collect()
}

#[test]
fn every_function_in_every_state() {
    for s in subjects() {
        common::check_state_table(&s);
    }
}

#[test]
fn instantiate_refuses_wrong_guid_model_exchange_and_nulls() {
    for s in subjects() {
        common::check_instantiate_refusals(&s);
    }
}

#[test]
fn bad_arguments_are_refused_and_change_nothing() {
    for s in subjects() {
        common::check_bad_arguments(&s);
    }
}

#[test]
fn logging_goes_through_the_callback_by_category() {
    for s in subjects() {
        common::check_logging(&s);
    }
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    for s in subjects() {
        common::check_state_round_trip(&s, &|_, _| {});
    }
}

#[test]
fn a_million_steps_end_exactly_at_start_plus_1000() {
    for s in subjects() {
        common::check_no_drift(&s, 0.0);
        common::check_no_drift(&s, 12.5);
    }
}

#[test]
fn instances_on_threads_do_not_interfere() {
    for s in subjects() {
        common::check_threads(&s);
    }
}

#[test]
fn reset_restores_the_start() {
    for s in subjects() {
        common::check_reset(&s);
    }
}

fn objdump(args: &[&str], path: &PathBuf) -> String {
    let out = Command::new("objdump").args(args).arg(path).output().expect("objdump (binutils) is needed for this test");
    assert!(out.status.success(), "objdump {args:?} failed");
    String::from_utf8(out.stdout).unwrap()
}

/// The binary needs the C runtime only: glibc's libc, libm and loader, and libgcc_s (GCC's
/// unwinder, part of every Linux C runtime; it is what lets a panic be caught at the boundary).
#[test]
fn binaries_link_only_the_c_runtime() {
    const ALLOWED: &[&str] =
        &["libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2", "libpthread.so.0", "libdl.so.2", "librt.so.1"];
    for fmu in FMUS {
        let path = lib_path(fmu);
        let needed: Vec<String> = objdump(&["-p"], &path)
            .lines()
            .filter_map(|l| l.trim().strip_prefix("NEEDED").map(|n| n.trim().to_string()))
            .collect();
        assert!(!needed.is_empty());
        for lib in &needed {
            assert!(ALLOWED.contains(&lib.as_str()), "{} needs {lib}", path.display());
        }
    }
}

/// It exports the 34 FMI functions and nothing else.
#[test]
fn binaries_export_only_the_fmi_functions() {
    for fmu in FMUS {
        let path = lib_path(fmu);
        let mut exported: Vec<String> = objdump(&["-T"], &path)
            .lines()
            .filter(|l| l.contains(" g ") && !l.contains("*UND*"))
            .filter_map(|l| l.split_whitespace().last().map(str::to_string))
            .collect();
        exported.sort();
        let mut expected: Vec<String> = uuv_fmi::fmi2::import::FUNCTION_NAMES.iter().map(|s| s.to_string()).collect();
        expected.sort();
        assert_eq!(exported, expected, "{}", path.display());
    }
}
