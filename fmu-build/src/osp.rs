//! The closed loops for OSP (DNV's Open Simulation Platform, engine libcosim), docs/using-osp.md:
//!
//! - `dist/osp/<loop>/OspSystemStructure.xml` for each loop of examples/scenarios.json, bound to
//!   one scenario of it ([`SCENARIOS`]): the scenario's start time and step (StartTime,
//!   BaseStepSize, EndTime), its start values (InitialValues, in the FMUs' declared types), the
//!   loop's wiring (one VariableConnection per connection), the FMUs by relative path
//!   (`../../<Model>.fmu`), so the directory works as shipped;
//! - `dist/<Model>_OspModelDescription.xml` beside each FMU (where libcosim looks first): the
//!   OSP-IS variable groups of its ports ([`groups`]), each variable's unit its declared one.
//!
//! Both are written to the schemas: OspSystemStructure against the XSD libcosim validates it
//! with (embedded in libcosim, version 0.1.1), OspModelDescription against OSP-IS 1.0.0
//! (tests/test_osp.py validates both).

use std::path::{Path, PathBuf};

use fmu_build::{Fmu, FMUS};
use uuv_fmi::fmu::structure::number;
use uuv_fmi::fmu::Causality;
use uuv_fmi::system::Declaration;

use crate::files;
use crate::wiring::{Unit, Wiring};
use crate::xml::{comment, escape};

/// The scenario each shipped configuration binds, one per loop: the directory is the loop's name.
pub const SCENARIOS: [&str; 4] = ["paper", "practical", "paper_acoustic", "practical_acoustic"];

const NS_SYSTEM: &str = "http://opensimulationplatform.com/MSMI/OSPSystemStructure";
const NS_MODEL: &str = "https://open-simulation-platform.com/OspModelDescription/1.0.0";

/// The system file of `w`; `source` gives each unit's `source` attribute (a path relative to
/// the file, or a URI).
pub fn system_structure(w: &Wiring, source: impl Fn(&Unit) -> String) -> Result<String, String> {
    let wires = w.wires()?;
    let starts = w.starts()?;
    let names = w.units.iter().map(|u| escape(&u.name)).collect::<Result<Vec<_>, _>>()?;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<!-- {} -->\n",
        comment(&format!(
            "The loop \"{}\" of examples/scenarios.json ({}), with the start values of its scenario \"{}\"; \
written by fmu-build. libcosim's fixed-step algorithm exchanges the values after every step (Jacobi), \
which delays {}'s direct feed-through by one step: docs/using-osp.md.",
            w.lp.name, w.lp.description, w.sc.name, w.units[2].name
        ))?
    ));
    s.push_str(&format!("<OspSystemStructure xmlns=\"{NS_SYSTEM}\" version=\"0.1\">\n"));
    s.push_str("  <StartTime>0.0</StartTime>\n");
    s.push_str(&format!("  <EndTime>{}</EndTime>\n", number(w.sc.stop_time)));
    s.push_str(&format!("  <BaseStepSize>{}</BaseStepSize>\n", number(w.sc.step)));
    s.push_str("  <Algorithm>fixedStep</Algorithm>\n  <Simulators>\n");
    for (i, u) in w.units.iter().enumerate() {
        s.push_str(&format!("    <Simulator name=\"{}\" source=\"{}\">\n", names[i], escape(&source(u))?));
        let mine: Vec<_> = starts.iter().filter(|st| st.unit == i).collect();
        if !mine.is_empty() {
            s.push_str("      <InitialValues>\n");
            for st in mine {
                let (ty, value) = st.value.xml();
                s.push_str(&format!(
                    "        <InitialValue variable=\"{}\"><{ty} value=\"{}\"/></InitialValue>\n",
                    escape(&st.port.name)?,
                    escape(&value)?
                ));
            }
            s.push_str("      </InitialValues>\n");
        }
        s.push_str("    </Simulator>\n");
    }
    s.push_str("  </Simulators>\n  <Connections>\n");
    for ((a, out), (b, inp)) in &wires {
        s.push_str(&format!(
            "    <VariableConnection>\n      <Variable simulator=\"{}\" name=\"{}\"/>\n      <Variable simulator=\"{}\" name=\"{}\"/>\n    </VariableConnection>\n",
            names[*a],
            escape(out)?,
            names[*b],
            escape(inp)?
        ));
    }
    s.push_str("  </Connections>\n</OspSystemStructure>\n");
    Ok(s)
}

/// The OSP-IS variable group types used here, in the order OSP-IS 1.0's `VariableGroupsType`
/// sequence wants them, with the unit their variables must have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    Generic,
    Force,
    Torque,
    LinearVelocity,
    AngularVelocity,
    LinearDisplacement,
    AngularDisplacement,
}

impl Group {
    fn unit(self) -> Option<&'static str> {
        match self {
            Group::Generic => None,
            Group::Force => Some("N"),
            Group::Torque => Some("N.m"),
            Group::LinearVelocity => Some("m/s"),
            Group::AngularVelocity => Some("rad/s"),
            Group::LinearDisplacement => Some("m"),
            Group::AngularDisplacement => Some("rad"),
        }
    }
}

/// The ports of each FMU, grouped by what they are (x north and y east in the earth frame,
/// u, v, r and the forces in the body frame, docs/using-your-own-hull.md). The variables' units
/// and causalities come from the declarations; [`model_description`] checks each group against them.
pub fn groups(model: &str) -> &'static [(Group, &'static str, &'static [&'static str])] {
    use Group::*;
    match model {
        "MotherSubmarine" => &[
            (Generic, "fixStamp", &["t_fix", "n_fix"]),
            (LinearVelocity, "speed", &["U"]),
            (AngularVelocity, "yawRate", &["r"]),
            (LinearDisplacement, "position", &["x", "y"]),
            (LinearDisplacement, "positionFix", &["x_fix", "y_fix"]),
            (AngularDisplacement, "heading", &["psi"]),
        ],
        "UuvPlant" => &[
            (Force, "surgeForce", &["tau_u"]),
            (Force, "extraForce", &["F_x", "F_y"]),
            (Force, "disturbanceForce", &["tau_d1", "tau_d2"]),
            (Torque, "yawMoment", &["tau_r"]),
            (Torque, "extraMoment", &["M_z"]),
            (Torque, "disturbanceMoment", &["tau_d3"]),
            (LinearVelocity, "velocity", &["u", "v"]),
            (AngularVelocity, "yawRate", &["r"]),
            (LinearDisplacement, "position", &["x", "y"]),
            (AngularDisplacement, "heading", &["psi"]),
        ],
        "UuvController" => &[
            (Force, "surgeForce", &["tau_u"]),
            (Torque, "yawMoment", &["tau_r"]),
            (LinearVelocity, "velocity", &["u", "v"]),
            (AngularVelocity, "yawRate", &["r"]),
            (LinearDisplacement, "targetPosition", &["x_r", "y_r"]),
            (LinearDisplacement, "position", &["x", "y"]),
            (AngularDisplacement, "targetHeading", &["psi_r"]),
            (AngularDisplacement, "heading", &["psi"]),
        ],
        "UuvFollowController" => &[
            (Generic, "fixStamp", &["t_fix"]),
            (Force, "surgeForce", &["tau_u"]),
            (Torque, "yawMoment", &["tau_r"]),
            (LinearVelocity, "velocity", &["u", "v"]),
            (AngularVelocity, "yawRate", &["r"]),
            (LinearDisplacement, "targetPosition", &["x_r", "y_r"]),
            (LinearDisplacement, "position", &["x", "y"]),
            (AngularDisplacement, "heading", &["psi"]),
        ],
        _ => &[],
    }
}

/// `<Model>_OspModelDescription.xml`: the model's variable groups, checked against its
/// declaration (every variable an input or an output, one causality per group, the group type's unit).
pub fn model_description(fmu: &Fmu) -> Result<String, String> {
    let vars = (fmu.variables)();
    let mut groups = groups(fmu.name).to_vec();
    groups.sort_by_key(|g| g.0);
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- The OSP-IS variable groups of {}.fmu's ports, written by fmu-build from the model's declaration; \
units are the modelDescription.xml's. -->\n<OspModelDescription xmlns=\"{NS_MODEL}\" version=\"1.0\">\n  <VariableGroups>\n",
        fmu.name
    );
    for (group, name, members) in groups {
        if members.is_empty() || (group != Group::Generic && members.len() > 3) {
            return Err(format!("osp: {}'s group {name} has {} variables", fmu.name, members.len()));
        }
        let mut causality = None;
        s.push_str(&format!("    <{group:?} name=\"{}\">\n", escape(name)?));
        for member in members {
            let v = vars.iter().find(|v| v.name == *member).ok_or_else(|| format!("osp: {} has no variable {member} (group {name})", fmu.name))?;
            if !matches!(v.causality, Causality::Input | Causality::Output) || causality.is_some_and(|c| c != v.causality) {
                return Err(format!("osp: {}.{member} of group {name}: the variables of a group are all inputs or all outputs", fmu.name));
            }
            causality = Some(v.causality);
            let unit = v.unit.map(|u| u.name);
            if group.unit().is_some() && unit != group.unit() {
                return Err(format!("osp: {}.{member} is in {unit:?}, a {group:?} group's variables in {:?}", fmu.name, group.unit()));
            }
            let unit = unit.map(|u| escape(u).map(|u| format!(" unit=\"{u}\""))).transpose()?.unwrap_or_default();
            s.push_str(&format!("      <Variable ref=\"{}\"{unit}/>\n", escape(member)?));
        }
        s.push_str(&format!("    </{group:?}>\n"));
    }
    s.push_str("  </VariableGroups>\n</OspModelDescription>\n");
    Ok(s)
}

/// The OSP model description of each FMU beside it in `dist`, and `dist/osp/<loop>/` for each of
/// [`SCENARIOS`]; returns the paths written.
pub fn write_dist(root: &Path, dist: &Path) -> Result<Vec<PathBuf>, String> {
    let d = Declaration::read(root).map_err(|e| format!("osp: {e}"))?;
    let mut written = Vec::new();
    for fmu in FMUS {
        let path = dist.join(format!("{}_OspModelDescription.xml", fmu.name));
        files::write(&path, model_description(fmu)?.as_bytes())?;
        written.push(path);
    }
    let mut loops = Vec::new();
    for name in SCENARIOS {
        let sc = d.scenario(name).map_err(|e| format!("osp: {e}"))?;
        if loops.contains(&sc.loop_name) {
            return Err(format!("osp: two scenarios bind the loop {}", sc.loop_name));
        }
        loops.push(sc.loop_name.clone());
        let w = Wiring::new(&d, sc, dist, None).map_err(|e| format!("osp: {e}"))?;
        files::plain(&sc.loop_name).map_err(|e| format!("osp: the loop's folder: {e}"))?;
        let path = dist.join("osp").join(&sc.loop_name).join("OspSystemStructure.xml");
        files::write(&path, system_structure(&w, |u| format!("../../{}", u.file))?.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// `fmu-build hull`: the SSP package and the OSP configuration of `sc`'s loop with `plant` in
/// UuvPlant's place, in `out`: `UuvTracking.ssp`, and `OspSystemStructure.xml` beside copies of
/// the three FMUs (and the OSP model descriptions of those that are this project's), so `out` is
/// complete. Everything is read and generated before anything is written; nothing is written
/// onto the FMUs it reads ([`files::write_all`]).
pub fn write_hull(d: &Declaration, sc: &uuv_fmi::system::Scenario, dist: &Path, plant: Unit, out: &Path) -> Result<Vec<PathBuf>, String> {
    let w = Wiring::new(d, sc, dist, Some(plant))?;
    let fmus = crate::ssp::read_fmus(&w)?;
    let mut written = Vec::new();
    for (u, bytes) in w.units.iter().zip(&fmus) {
        written.push((u.file.clone(), bytes.clone()));
        if let Some(fmu) = u.fmu {
            written.push((format!("{}_OspModelDescription.xml", fmu.name), model_description(fmu)?.into_bytes()));
        }
    }
    written.push(("OspSystemStructure.xml".to_string(), system_structure(&w, |u| u.file.clone())?.into_bytes()));
    written.push((format!("{}.ssp", crate::ssp::SYSTEM), crate::ssp::archive(&w, &fmus)?));
    let inputs: Vec<&Path> = w.units.iter().map(|u| u.path.as_path()).collect();
    files::write_all(out, &written, &inputs)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn every_fmu_has_groups_that_match_its_declaration() {
        for fmu in FMUS {
            assert!(!groups(fmu.name).is_empty(), "{}", fmu.name);
            let xml = model_description(fmu).unwrap_or_else(|e| panic!("{e}"));
            assert!(xml.contains("<Variable ref=\"tau_u\" unit=\"N\"/>") || fmu.name == "MotherSubmarine", "{xml}");
        }
    }

    #[test]
    fn groups_come_in_the_schemas_order() {
        let fmu = Fmu::by_name("UuvPlant").unwrap();
        let xml = model_description(fmu).unwrap();
        let at = |tag: &str| xml.find(&format!("<{tag} ")).unwrap();
        assert!(at("Force") < at("Torque") && at("Torque") < at("LinearVelocity") && at("LinearVelocity") < at("AngularVelocity"));
        assert!(at("AngularVelocity") < at("LinearDisplacement") && at("LinearDisplacement") < at("AngularDisplacement"));
    }

    #[test]
    fn the_system_file_has_the_scenarios_grid_values_and_wiring() {
        let d = Declaration::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
        let sc = d.scenario("practical").unwrap();
        let w = Wiring::new(&d, sc, Path::new("dist"), None).unwrap();
        let xml = system_structure(&w, |u| format!("../../{}", u.file)).unwrap();
        assert!(xml.contains("<BaseStepSize>0.01</BaseStepSize>") && xml.contains("<EndTime>300.0</EndTime>"), "{xml}");
        assert!(xml.contains(r#"<Simulator name="UuvFollowController" source="../../UuvFollowController.fmu">"#), "{xml}");
        assert!(xml.contains(r#"<InitialValue variable="scale"><Real value="1.1"/></InitialValue>"#), "{xml}");
        assert!(xml.contains(r#"<InitialValue variable="fc_on"><Boolean value="true"/></InitialValue>"#), "{xml}");
        assert_eq!(xml.matches("<VariableConnection>").count(), d.loop_of(sc).connections.len());
        assert!(xml.contains("<Variable simulator=\"UuvFollowController\" name=\"tau_u\"/>\n      <Variable simulator=\"UuvPlant\" name=\"tau_u\"/>"), "{xml}");
    }

    /// A folder below the system's temporary one, emptied first and removed when dropped.
    pub(crate) struct Scratch(pub PathBuf);

    impl Scratch {
        pub fn new(name: &str) -> Scratch {
            let dir = std::env::temp_dir().join(format!("fmu-build-{}-{name}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A dist folder whose FMUs hold only their model descriptions (fmu-build reads no more of them).
    fn fake_dist(dir: &Path) {
        std::fs::create_dir_all(dir).unwrap();
        for fmu in FMUS {
            let files = [("modelDescription.xml".to_string(), (fmu.model_description)().into_bytes())];
            std::fs::write(dir.join(format!("{}.fmu", fmu.name)), uuv_fmi::zip::write(&files)).unwrap();
        }
    }

    /// A hull at `path`: UuvPlant's description under the model name `model` and with the
    /// variables renamed by `rename` (the loop's name, the hull's), both as XML text.
    fn hull(path: &Path, model: &str, rename: &[(&str, &str)]) -> Vec<u8> {
        let mut md = (Fmu::by_name("UuvPlant").unwrap().model_description)().replacen("modelName=\"UuvPlant\"", &format!("modelName=\"{model}\""), 1);
        for (ours, theirs) in rename {
            md = md.replacen(&format!("name=\"{ours}\""), &format!("name=\"{theirs}\""), 1);
        }
        let bytes = uuv_fmi::zip::write(&[("modelDescription.xml".to_string(), md.into_bytes())]);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, &bytes).unwrap();
        bytes
    }

    fn run_hull(plant: &Path, names: &[(&str, &str)], loop_scenario: &str, dist: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
        let d = Declaration::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
        let names = names.iter().map(|(o, t)| (o.to_string(), t.to_string())).collect();
        let unit = Unit::foreign(plant, names)?;
        write_hull(&d, d.scenario(loop_scenario).unwrap(), dist, unit, out)
    }

    /// Every element of `xml` with its attributes, unescaped: (element, [(attribute, value)]).
    fn elements(xml: &str) -> Vec<(String, Vec<(String, String)>)> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut out = Vec::new();
        loop {
            match reader.read_event().unwrap_or_else(|e| panic!("{e}: {xml}")) {
                quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                    let attrs = e
                        .attributes()
                        .map(|a| {
                            let a = a.unwrap_or_else(|e| panic!("{e}: {xml}"));
                            (a.key.into_inner().to_string(), a.normalized_value(quick_xml::XmlVersion::Explicit1_0).unwrap().into_owned())
                        })
                        .collect();
                    out.push((e.name().into_inner().to_string(), attrs));
                }
                quick_xml::events::Event::Eof => return out,
                _ => {}
            }
        }
    }

    #[test]
    fn a_plant_in_its_output_folder_is_refused_and_left_as_it_was() {
        let s = Scratch::new("same-folder");
        fake_dist(&s.0.join("dist"));
        let plant = s.0.join("same").join("MyHull.fmu");
        let bytes = hull(&plant, "MyHull", &[]);
        std::os::unix::fs::symlink(s.0.join("same"), s.0.join("link")).unwrap();
        for out in [s.0.join("same"), s.0.join("same").join("..").join("same"), s.0.join("link"), plant.clone()] {
            let err = run_hull(&plant, &[], "paper", &s.0.join("dist"), &out).expect_err(&out.display().to_string());
            assert!(err.contains("MyHull.fmu"), "{err}");
            assert_eq!(std::fs::read(&plant).unwrap(), bytes, "{}", out.display());
            assert_eq!(std::fs::read_dir(s.0.join("same")).unwrap().count(), 1, "nothing written beside the plant");
        }
        // --dist as --out: the copies would go onto the loop's own FMUs.
        let err = run_hull(&plant, &[], "paper", &s.0.join("dist"), &s.0.join("dist")).unwrap_err();
        assert!(err.contains("MotherSubmarine.fmu"), "{err}");
    }

    #[test]
    fn a_plant_named_like_one_of_the_projects_fmus_is_refused() {
        let s = Scratch::new("same-name");
        fake_dist(&s.0.join("dist"));
        for name in ["UuvFollowController.fmu", "uuvfollowcontroller.FMU", "MotherSubmarine.fmu", "UuvController.fmu"] {
            let plant = s.0.join("theirs").join(name);
            let bytes = hull(&plant, "OtherHull", &[]);
            let out = s.0.join("out");
            let err = run_hull(&plant, &[], "practical", &s.0.join("dist"), &out).expect_err(name);
            assert!(err.contains(name), "{err}");
            assert_eq!(std::fs::read(&plant).unwrap(), bytes);
            assert!(!out.join("UuvTracking.ssp").exists() && !out.join("OspSystemStructure.xml").exists(), "{name}");
            std::fs::remove_file(&plant).unwrap();
        }
        // The plant's own place may keep its name: dist/UuvPlant.fmu packages a loop as shipped.
        let out = s.0.join("as-shipped");
        run_hull(&s.0.join("dist").join("UuvPlant.fmu"), &[], "practical", &s.0.join("dist"), &out).unwrap();
        let ssp = std::fs::read(out.join("UuvTracking.ssp")).unwrap();
        let entries: Vec<String> = uuv_fmi::zip::Archive::parse(&ssp).unwrap().entries().iter().map(|e| e.name.clone()).collect();
        let unique: std::collections::BTreeSet<String> = entries.iter().map(|n| n.to_lowercase()).collect();
        assert_eq!(unique.len(), entries.len(), "{entries:?}");
        assert!(entries.contains(&"resources/UuvPlant.fmu".to_string()), "{entries:?}");
    }

    #[test]
    fn plant_file_names_that_leave_the_folder_or_that_windows_cannot_hold_are_refused() {
        let s = Scratch::new("file-names");
        fake_dist(&s.0.join("dist"));
        for name in [r"..\..\..\evil.fmu", r"C:evil.fmu", "CON.fmu", "nul.fmu", "COM1.fmu", "lpt9.x.fmu", "R&D <v2>.fmu", "a|b.fmu", "what?.fmu", "hull#2.fmu", "100%.fmu", "tab\there.fmu", "hull.zip", "hull.fmu.", ".fmu"] {
            let plant = s.0.join("theirs").join(name);
            hull(&plant, "OtherHull", &[]);
            let out = s.0.join("out");
            let err = run_hull(&plant, &[], "paper", &s.0.join("dist"), &out).expect_err(name);
            assert!(err.contains(&format!("{name:?}")), "{name}: {err}");
            assert!(!out.exists() || std::fs::read_dir(&out).unwrap().count() == 0, "{name}: nothing written");
            std::fs::remove_file(&plant).unwrap();
        }
    }

    #[test]
    fn every_name_of_the_hull_is_escaped_in_every_file() {
        let s = Scratch::new("escaped");
        fake_dist(&s.0.join("dist"));
        let (model, north) = ("Hull\" evil=\"1 & <R&D> 'v2'", "n<o>&\"r'th");
        let plant = s.0.join("theirs").join("R&D 'v2'.fmu");
        hull(&plant, &escape(model).unwrap(), &[("x", &escape(north).unwrap())]);
        let out = s.0.join("out");
        let written = run_hull(&plant, &[("x", north)], "paper", &s.0.join("dist"), &out).unwrap();
        let osp = std::fs::read_to_string(out.join("OspSystemStructure.xml")).unwrap();
        let sims: Vec<_> = elements(&osp).into_iter().filter(|(e, _)| e == "Simulator").collect();
        assert_eq!(sims[1].1, [("name".to_string(), model.to_string()), ("source".to_string(), "R&D 'v2'.fmu".to_string())]);
        let vars = elements(&osp).into_iter().filter(|(e, _)| e == "Variable");
        assert_eq!(vars.filter(|(_, a)| a.iter().any(|(k, v)| k == "name" && v == north)).count(), 1);
        let ssp = std::fs::read(out.join("UuvTracking.ssp")).unwrap();
        let archive = uuv_fmi::zip::Archive::parse(&ssp).unwrap();
        for e in archive.entries() {
            if e.name.ends_with(".ssd") || e.name.ends_with(".ssv") {
                let xml = String::from_utf8(archive.read(e).unwrap().into_owned()).unwrap();
                let all = elements(&xml);
                assert!(all.iter().all(|(_, a)| a.iter().all(|(k, _)| k != "evil")), "{xml}");
                if e.name.ends_with(".ssd") {
                    let comps: Vec<_> = all.iter().filter(|(e, _)| e == "ssd:Component").collect();
                    assert!(comps[1].1.contains(&("name".to_string(), model.to_string())), "{xml}");
                    assert!(comps[1].1.contains(&("source".to_string(), "resources/R&D 'v2'.fmu".to_string())), "{xml}");
                    let conns = all.iter().filter(|(e, a)| e == "ssd:Connector" && a.contains(&("name".to_string(), north.to_string())));
                    assert_eq!(conns.count(), 1, "{xml}");
                } else {
                    assert!(all.iter().any(|(_, a)| a.contains(&("name".to_string(), format!("{model}.scale")))), "{xml}");
                }
            }
        }
        for path in written.iter().filter(|p| p.extension().is_some_and(|e| e == "xml")) {
            elements(&std::fs::read_to_string(path).unwrap());
        }
    }

    #[test]
    fn a_name_xml_cannot_carry_is_refused() {
        let s = Scratch::new("control");
        fake_dist(&s.0.join("dist"));
        for (model, north) in [("Hull&#1;", "north"), ("Hull", "north&#27;[0m")] {
            let plant = s.0.join("theirs").join("Hull.fmu");
            hull(&plant, model, &[("x", north)]);
            let out = s.0.join("out");
            let err = run_hull(&plant, &[("x", &north.replace("&#27;", "\u{1b}"))], "paper", &s.0.join("dist"), &out).expect_err(model);
            assert!(err.contains("XML 1.0"), "{err}");
            assert!(!out.join("OspSystemStructure.xml").exists());
        }
    }
}

