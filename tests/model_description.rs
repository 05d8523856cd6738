//! The checked-in modelDescription/<Model>.xml files are exactly what the code generates, and
//! the GUID follows the content.

use uuv_fmi::models::FMUS;

#[test]
fn checked_in_descriptions_match_the_code() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription");
    for fmu in FMUS {
        let path = dir.join(format!("{}.xml", fmu.name));
        let on_disk = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let generated = (fmu.model_description)();
        assert!(
            on_disk == generated,
            "{} differs from what the code generates: run `cargo run -p fmu-build -- descriptions` and commit the result",
            path.display()
        );
    }
}

#[test]
fn guid_is_in_the_description_and_differs_between_models() {
    let mut guids = Vec::new();
    for fmu in FMUS {
        let guid = (fmu.guid)();
        assert!((fmu.model_description)().contains(&format!("guid=\"{guid}\"")));
        assert_eq!(guid.len(), 38);
        guids.push(guid);
    }
    guids.sort();
    guids.dedup();
    assert_eq!(guids.len(), FMUS.len());
}

#[test]
fn every_variable_has_a_description() {
    for fmu in FMUS {
        for v in (fmu.variables)() {
            assert!(!v.description.is_empty(), "{}.{} has no description", fmu.name, v.name);
        }
    }
}
