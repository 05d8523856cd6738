//! The importer (src/importer/) on the packaged FMUs: loading, calls and their errors,
//! instances and drop order, and archives it must refuse: corrupt ones, and hostile ones built
//! from a packaged FMU (zip bombs, overlapping entries, duplicate names, lying headers), refused
//! with a message naming the archive, the entry and the bound, before anything is written.
//!
//! Needs dist/<Model>.fmu: `cargo run --release -p fmu-build` first (run.sh does it).
//! UUV_DIST overrides where they are looked for.

use std::path::{Path, PathBuf};

use uuv_fmi::fmi2::types::*;
use uuv_fmi::fmu::{Causality, VarType};
use uuv_fmi::importer::{Fmu, ImportError, Start, MAX_DESCRIPTION_SIZE};
use fmu_build::FMUS;
use uuv_fmi::zip::{self, crc32, Header};

fn fmu_path(name: &str) -> PathBuf {
    let dist = std::env::var("UUV_DIST").map(PathBuf::from).unwrap_or_else(|_| Path::new(env!("CARGO_MANIFEST_DIR")).join("dist"));
    let path = dist.join(format!("{name}.fmu"));
    assert!(path.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first", path.display());
    path
}

/// A scratch directory of this test process, emptied first.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("uuv-import-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

#[test]
fn every_fmu_loads_with_the_description_it_was_built_from() {
    for info in FMUS {
        let fmu = Fmu::load(&fmu_path(info.name)).unwrap_or_else(|e| panic!("{e}"));
        let md = fmu.description();
        assert_eq!((md.model_name.as_str(), md.model_identifier.as_str()), (info.name, info.name));
        assert_eq!(md.guid, (info.guid)(), "dist/{}.fmu is stale: rebuild with fmu-build", info.name);
        let declared = (info.variables)();
        assert_eq!(md.variables.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), declared.iter().map(|v| v.name).collect::<Vec<_>>());
        for d in declared {
            assert_eq!(fmu.vr(d.name).expect("declared"), md.variable(d.name).expect("declared").value_reference);
        }
        // What the import needs is extracted; the rest stays in the archive.
        let dir = fmu.unpack_dir();
        assert!(dir.join("modelDescription.xml").is_file() && dir.join(format!("binaries/linux64/{}.so", info.name)).is_file());
        assert!(!dir.join("documentation").exists() && !dir.join("binaries/win64").exists());
    }
}

#[test]
fn calls_run_and_errors_carry_the_fmu_log() {
    let fmu = Fmu::load(&fmu_path("MotherSubmarine")).expect("loads");
    let x = fmu.vr("x").expect("x");
    let mut a = fmu.instantiate("a").expect("instantiates");
    a.setup_experiment(None, 0.0, None).expect("setup");
    a.enter_initialization_mode().expect("enter");
    a.exit_initialization_mode().expect("exit");
    a.do_step(0.0, 0.1).expect("a step");
    let mut out = [f64::NAN];
    a.get_real(&[x], &mut out).expect("get");
    assert!(out[0].is_finite());

    // A skipped communication point: fmi2Error, with the FMU's explanation.
    match a.do_step(5.0, 0.1) {
        Err(ImportError::Call { function: "fmi2DoStep", status: FMI2_ERROR, messages, instance, .. }) => {
            assert_eq!(instance, "a");
            assert!(messages.iter().any(|m| m.status == FMI2_ERROR && m.message.contains("does not match")), "{messages:?}");
        }
        other => panic!("expected a refused fmi2DoStep, got {:?}", other.err()),
    }
    let e = a.do_step(5.0, 0.1).expect_err("still refused");
    assert!(e.to_string().starts_with("MotherSubmarine (a): fmi2DoStep returned fmi2Error. FMU log: [fmi2Error logStatusError] fmi2DoStep:"), "{e}");
    // Unknown names and mismatched slices never reach the FMU.
    assert!(matches!(fmu.vr("no_such_name"), Err(ImportError::UnknownVariable { .. })));
    assert!(matches!(a.set_real(&[x, x], &[1.0]), Err(ImportError::Argument { function: "fmi2SetReal", .. })));
    // An output cannot be set: the FMU says so.
    assert!(a.set_real(&[x], &[1.0]).is_err_and(|e| e.to_string().contains("cannot be set")));
    a.do_step(0.1, 0.1).expect("the instance goes on");
    a.terminate().expect("terminate");
}

#[test]
fn typed_setters_and_independent_instances() {
    let fmu = Fmu::load(&fmu_path("UuvController")).expect("loads");
    let rbf_on = fmu.description().variable("rbf_on").expect("rbf_on");
    assert_eq!((rbf_on.ty, rbf_on.causality, rbf_on.start), (VarType::Boolean, Causality::Parameter, Some(Start::Boolean(true))));
    let hold = fmu.description().variable("target_hold").expect("target_hold");
    assert_eq!((hold.ty, hold.start), (VarType::Integer, Some(Start::Integer(1))));
    let (rbf_on, hold) = (rbf_on.value_reference, hold.value_reference);
    let mut a = fmu.instantiate("a").expect("a");
    let mut b = fmu.instantiate("b").expect("b");
    a.set_boolean(&[rbf_on], &[false]).expect("set Boolean");
    a.set_integer(&[hold], &[0]).expect("set Integer");
    for i in [&mut a, &mut b] {
        i.setup_experiment(None, 0.0, None).expect("setup");
        i.enter_initialization_mode().expect("enter");
    }
    let (mut on, mut held) = ([true], [-1]);
    a.get_boolean(&[rbf_on], &mut on).expect("get Boolean");
    a.get_integer(&[hold], &mut held).expect("get Integer");
    assert_eq!((on, held), ([false], [0]));
    b.get_boolean(&[rbf_on], &mut on).expect("get Boolean");
    b.get_integer(&[hold], &mut held).expect("get Integer");
    assert_eq!((on, held), ([true], [1]), "b keeps its defaults");
    assert!(a.set_integer(&[hold], &[7]).is_err(), "above the declared max");
}

#[test]
fn instances_outlive_their_fmu_and_the_directory_goes_last() {
    let fmu = Fmu::load(&fmu_path("MotherSubmarine")).expect("loads");
    let dir = fmu.unpack_dir().to_path_buf();
    let mut a = fmu.instantiate("a").expect("instantiates");
    drop(fmu);
    assert!(dir.is_dir(), "the instance still needs the library");
    a.setup_experiment(None, 0.0, None).expect("setup");
    a.enter_initialization_mode().expect("enter");
    a.exit_initialization_mode().expect("exit");
    a.do_step(0.0, 0.1).expect("a step after the Fmu was dropped");
    drop(a);
    assert!(!dir.exists(), "the temporary directory is removed with the last user");
}

#[test]
fn a_given_directory_is_used_and_kept() {
    let dir = scratch("given");
    let fmu = Fmu::load_into(&fmu_path("UuvPlant"), &dir).expect("loads");
    assert_eq!(fmu.unpack_dir(), dir);
    drop(fmu);
    assert!(dir.join("binaries/linux64/UuvPlant.so").is_file());
    assert!(dir.join("modelDescription.xml").is_file());
    std::fs::remove_dir_all(&dir).expect("clean up");
}

/// The offsets of fmu-build's layout: modelDescription.xml is the first entry, at byte 0.
struct Layout {
    central: usize,
    data: std::ops::Range<usize>,
}

fn layout(zip: &[u8]) -> Layout {
    let u32_at = |at: usize| u32::from_le_bytes(zip[at..at + 4].try_into().expect("4 bytes"));
    let central = u32_at(zip.len() - 6) as usize;
    let name = b"modelDescription.xml";
    assert_eq!(&zip[46 + central..46 + central + name.len()], name);
    let size = u32_at(central + 24) as usize;
    let start = 30 + name.len();
    Layout { central, data: start..start + size }
}

fn load_bytes(dir: &Path, zip: &[u8]) -> Result<Fmu, ImportError> {
    let path = dir.join("Patched.fmu");
    std::fs::write(&path, zip).expect("write");
    Fmu::load_into(&path, &dir.join("unpacked"))
}

#[test]
fn refuses_deflated_corrupt_and_foreign_archives() {
    let dir = scratch("refusals");
    let good = std::fs::read(fmu_path("MotherSubmarine")).expect("read");
    let at = layout(&good);

    let mut deflated = good.clone();
    deflated[at.central + 10] = 8;
    let e = load_bytes(&dir, &deflated).err().expect("refused");
    assert!(e.to_string().contains("entry modelDescription.xml: its local header and the central directory disagree on the method"), "{e}");
    deflated[8] = 8;
    let e = load_bytes(&dir, &deflated).err().expect("refused");
    assert!(matches!(e, ImportError::Archive { .. }));
    // Stored bytes relabelled as deflated (in both headers) are no deflate stream (real
    // deflated entries load: a_deflated_archive_with_resources_loads, tests/test_own_hull.py).
    assert!(e.to_string().contains("entry modelDescription.xml: not a valid deflate stream"), "{e}");

    let mut corrupt = good.clone();
    corrupt[at.data.start + 100] ^= 0x20;
    let e = load_bytes(&dir, &corrupt).err().expect("refused");
    assert!(e.to_string().contains("entry modelDescription.xml: CRC mismatch"), "{e}");

    // Another GUID, the CRC made to match: the archive is fine, fmi2Instantiate refuses.
    let mut foreign = good.clone();
    let xml = &mut foreign[at.data.clone()];
    let g = xml.windows(7).position(|w| w == b"guid=\"{").expect("a guid") + 7;
    xml[g] = if xml[g] == b'0' { b'1' } else { b'0' };
    let crc = crc32(&foreign[at.data.clone()]);
    foreign[at.central + 16..at.central + 20].copy_from_slice(&crc.to_le_bytes());
    foreign[14..18].copy_from_slice(&crc.to_le_bytes());
    let fmu = load_bytes(&dir, &foreign).expect("a consistent archive loads");
    match fmu.instantiate("x") {
        Err(ImportError::Instantiate { messages, .. }) => assert!(messages.iter().any(|m| m.message.contains("fmuGUID")), "{messages:?}"),
        other => panic!("expected a refused fmi2Instantiate, got {:?}", other.err()),
    }
    drop(fmu);

    let e = load_bytes(&dir, b"certainly not a zip archive").err().expect("refused");
    assert!(e.to_string().contains("not a ZIP archive"), "{e}");
    assert!(matches!(Fmu::load(&dir.join("missing.fmu")), Err(ImportError::Io { .. })));
    std::fs::remove_dir_all(&dir).expect("clean up");
}

/// The entries of the packaged FMU `name`: (name, content).
fn files_of(name: &str) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(fmu_path(name)).expect("read");
    let a = zip::Archive::parse(&bytes).expect("a packaged FMU is a valid archive");
    a.entries().iter().map(|e| (e.name.clone(), a.read(e).expect("readable").into_owned())).collect()
}

/// MotherSubmarine's entries (stored) and then `extra` (headers and data as given), with every
/// one of `shared`'s names in the central directory pointing at the first of `extra`.
fn hostile(extra: &[(Header, &[u8])], shared: &[&str]) -> Vec<u8> {
    let good = files_of("MotherSubmarine");
    let mut entries: Vec<(Header, &[u8])> = good.iter().map(|(name, data)| (Header::stored(name, data), &data[..])).collect();
    let first_extra = entries.len();
    entries.extend(extra.iter().cloned());
    let mut body = Vec::new();
    let mut central = Vec::new();
    for (h, data) in &entries {
        central.push((h.clone(), body.len() as u32));
        body.extend(h.local());
        body.extend_from_slice(data);
    }
    let (h, at) = central[first_extra].clone();
    central.extend(shared.iter().map(|name| (Header { name: name.to_string(), ..h.clone() }, at)));
    zip::finish(body, &central)
}

/// The bytes of every file below `dir` (0 if it does not exist).
fn bytes_below(dir: &Path) -> u64 {
    let Ok(list) = std::fs::read_dir(dir) else { return 0 };
    list.flatten().map(|e| if e.path().is_dir() { bytes_below(&e.path()) } else { e.metadata().map_or(0, |m| m.len()) }).sum()
}

/// Loads `zip` into a fresh dir/unpacked; asserts that it is refused with a message that names
/// the archive and contains each of `words`, and that at most `written` bytes were extracted.
fn assert_refused(dir: &Path, zip: &[u8], words: &[&str], written: u64) {
    let _ = std::fs::remove_dir_all(dir.join("unpacked"));
    let e = load_bytes(dir, zip).err().expect("refused").to_string();
    assert!(e.starts_with(&dir.join("Patched.fmu").display().to_string()), "{e}");
    assert!(words.iter().all(|w| e.contains(w)), "{e}");
    let n = bytes_below(&dir.join("unpacked"));
    assert!(n <= written, "{n} bytes extracted: {e}");
}

#[test]
fn refuses_zip_bombs_before_inflating_them() {
    let dir = scratch("bombs");
    // Ten entries sharing one deflated stream of 8 MiB of zeros: 80 MiB if inflated.
    let (kernel, packed) = Header::zeros("resources/bomb0", 8 << 20);
    let names: Vec<String> = (1..10).map(|i| format!("resources/bomb{i}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let bomb = hostile(&[(kernel, &packed)], &names);
    assert!(bomb.len() < 4 << 20);
    assert_refused(&dir, &bomb, &["entries resources/bomb0", "and resources/bomb1", "overlap"], 0);
    // One entry of a thousand to one, above the bound per entry.
    let (big, packed) = Header::zeros("resources/big.bin", zip::MAX_ENTRY_SIZE + 1);
    assert_refused(&dir, &hostile(&[(big, &packed)], &[]), &["entry resources/big.bin", "above the bound of 134217728 bytes per entry"], 0);
    // Four such entries at the bound, each its own copy: above the bound per archive with the
    // FMU's own entries.
    let (full, packed) = Header::zeros("resources/0.bin", zip::MAX_ENTRY_SIZE);
    let four: Vec<(Header, &[u8])> = (0..4).map(|i| (Header { name: format!("resources/{i}.bin"), ..full.clone() }, &packed[..])).collect();
    assert_refused(&dir, &hostile(&four, &[]), &["entry resources/3.bin", "above the bound of 536870912 bytes per archive"], 0);
    std::fs::remove_dir_all(&dir).expect("clean up");
}

/// A model description above its bound (a valid one padded with blanks) is refused before it is
/// inflated or extracted; one of a few MiB loads.
#[test]
fn refuses_a_model_description_above_its_bound() {
    let dir = scratch("huge-description");
    let with_padding = |pad: usize| {
        let mut files = files_of("MotherSubmarine");
        let md = files.iter_mut().find(|(n, _)| n == "modelDescription.xml").expect("a model description");
        md.1.resize(md.1.len() + pad, b' ');
        zip::write(&files)
    };
    let pad = MAX_DESCRIPTION_SIZE as usize;
    assert_refused(&dir, &with_padding(pad), &["modelDescription", "above the bound of 67108864 bytes for a model description"], 0);
    let _ = std::fs::remove_dir_all(dir.join("unpacked"));
    load_bytes(&dir, &with_padding(4 << 20)).expect("a model description of 4 MiB loads");
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn refuses_duplicate_names_and_overlapping_entries() {
    let dir = scratch("duplicates");
    let good = files_of("MotherSubmarine");
    let with = |extra: &[(&str, &[u8])]| {
        let mut files = good.clone();
        files.extend(extra.iter().map(|(n, d)| (n.to_string(), d.to_vec())));
        zip::write(&files)
    };
    // A second model description: readers that take the first and readers that take the last
    // would load two different models.
    let other = String::from_utf8(good[0].1.clone()).expect("UTF-8").replace("MotherSubmarine", "Other");
    assert_refused(&dir, &with(&[("modelDescription.xml", other.as_bytes())]), &["entries \"modelDescription.xml\" and \"modelDescription.xml\"", "duplicate"], 0);
    // A second binary, or one that differs only in case.
    let so = "binaries/linux64/MotherSubmarine.so";
    assert_refused(&dir, &with(&[(so, b"\x7fELF not this one")]), &[&format!("entries {so:?} and {so:?}"), "duplicate"], 0);
    assert_refused(&dir, &with(&[("binaries/linux64/mothersubmarine.SO", b"\x7fELF")]), &["the same path", "duplicate"], 0);
    // Paths outside the archive.
    assert_refused(&dir, &with(&[("resources/../../evil", b"x")]), &["not a relative path inside the archive"], 0);
    // The binary's data also under another name, at the same offset.
    let so_at = good.iter().position(|(n, _)| n == so).expect("the binary");
    let (name, data) = &good[so_at];
    let shared = hostile(&[(Header { name: "resources/copy.so".into(), ..Header::stored(name, data) }, &data[..])], &["resources/other.so"]);
    assert_refused(&dir, &shared, &["entries resources/copy.so", "and resources/other.so", "overlap"], 0);
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn refuses_headers_that_lie_about_sizes() {
    let dir = scratch("liars");
    let good = std::fs::read(fmu_path("MotherSubmarine")).expect("read");
    // The local header of modelDescription.xml says one byte less than the central directory
    // (the reader that goes by the local header reads another document).
    let mut local = good.clone();
    let size = u32::from_le_bytes(local[22..26].try_into().expect("4 bytes"));
    for field in [18, 22] {
        local[field..field + 4].copy_from_slice(&(size - 1).to_le_bytes());
    }
    assert_refused(&dir, &local, &["entry modelDescription.xml", "local header and the central directory disagree on the CRC or the sizes"], 0);
    // Both headers of an extra entry say 1 MiB; its stream inflates to 64 MiB: inflation stops
    // after the first 1 MiB, and the file is removed.
    let (real, packed) = Header::zeros("resources/liar.bin", 64 << 20);
    let liar = Header { size: 1 << 20, ..real };
    assert_refused(&dir, &hostile(&[(liar, &packed)], &[]), &["entry resources/liar.bin: inflates to more than the 1048576 bytes its headers declare"], 4 << 20);
    assert!(!dir.join("unpacked/resources/liar.bin").exists());
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn a_deflated_archive_with_resources_loads() {
    // As zipfile (PythonFMU, a hull of one's own) writes it: every entry deflated, with a folder entry and a resource the
    // import needs.
    let dir = scratch("deflated");
    let mut files = files_of("MotherSubmarine");
    files.push(("resources/".into(), Vec::new()));
    files.push(("resources/table.csv".into(), b"t,x\n0,1\n".to_vec()));
    let deflated: Vec<(Header, Vec<u8>)> = files.iter().map(|(n, d)| Header::deflated(n, d)).collect();
    let entries: Vec<(Header, &[u8])> = deflated.iter().map(|(h, d)| (h.clone(), &d[..])).collect();
    let fmu = load_bytes(&dir, &zip::assemble(&entries)).expect("loads");
    assert_eq!(std::fs::read(fmu.unpack_dir().join("resources/table.csv")).expect("extracted"), b"t,x\n0,1\n");
    assert!(!fmu.unpack_dir().join("documentation").exists());
    let mut a = fmu.instantiate("a").expect("instantiates");
    a.setup_experiment(None, 0.0, None).expect("setup");
    drop((a, fmu));
    std::fs::remove_dir_all(&dir).expect("clean up");
}
