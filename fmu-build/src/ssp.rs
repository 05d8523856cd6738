//! dist/UuvTracking.ssp: an SSP 1.0 system structure package of the paper's closed loop
//! (docs/using-ssp.md).
//!
//! The package holds `SystemStructure.ssd`, `resources/<Model>.fmu` (the FMI 2.0 FMUs of the
//! loop, just packaged into dist/) and `resources/<scenario>.ssv`, the scenario's start values.
//! Everything is generated from a [`Wiring`]: the components and connections from the loop of
//! the "paper" scenario in examples/scenarios.json ([`uuv_fmi::system`]), the connectors from the
//! models' declarations (or a hull of one's own's modelDescription.xml, `fmu-build hull`),
//! checked against them (an unknown name or a wrong causality is an error, and an FMU input that
//! nothing feeds becomes an input of the system). The root system carries OMSimulator's vendor
//! annotation, which it needs to load the package (legal SSP 1.0: other tools ignore it).

use std::collections::BTreeSet;
use std::path::Path;

use uuv_fmi::fmu::structure::number;
use uuv_fmi::fmu::{Causality, VarType};
use uuv_fmi::system::Declaration;

use crate::files;
use crate::wiring::Wiring;
use crate::xml::escape;

/// The system's name: the package is `<SYSTEM>.ssp`.
pub const SYSTEM: &str = "UuvTracking";

/// The scenario of examples/scenarios.json the package binds.
const SCENARIO: &str = "paper";

const NS: &str = "xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"";

fn kind(c: Causality) -> Option<&'static str> {
    match c {
        Causality::Input => Some("input"),
        Causality::Output => Some("output"),
        _ => None,
    }
}

fn connector(name: &str, kind: &str, ty: VarType, indent: &str) -> Result<String, String> {
    // No unit attribute: SSP 1.0 then takes the unit of the FMU variable, so the unit
    // definitions stay in the FMUs' model descriptions alone.
    Ok(format!("{indent}<ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>\n", escape(name)?, ty.name()))
}

/// OMSimulator decides a root system's kind from this annotation (a fixed-step master, the
/// scenario's step); without it OMSimulator stops with "[NewSystem] internal error".
fn omsimulator_annotation(step: f64) -> String {
    format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        \
<oms:Annotations xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\">\n          \
<oms:SimulationInformation>\n            \
<oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{}\" absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\n          \
</oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>\n",
        number(step)
    )
}

/// The SystemStructure.ssd text of the wiring's loop. The FMU inputs nothing feeds (the plant's
/// extra disturbance F_x, F_y, M_z) become inputs of the system, so that every FMU input is connected.
pub fn system_structure(w: &Wiring) -> Result<String, String> {
    let wires = w.wires()?;
    let free = w.free_inputs()?;
    let free_names: BTreeSet<&str> = free.iter().map(|(_, p)| p.name.as_str()).collect();
    if free_names.len() != free.len() {
        return Err("ssp: two unconnected FMU inputs share a name; the system inputs need distinct names".into());
    }
    let names = w.units.iter().map(|u| escape(&u.name)).collect::<Result<Vec<_>, _>>()?;
    let (lp, sc) = (w.lp, w.sc);
    let scenario = escape(&sc.name)?;
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"{SYSTEM}\" generationTool=\"fmu-build\" \
description=\"The closed loop of Xu, Wang, Zhang (2015): {} -&gt; {} -&gt; {} -&gt; {}\">\n",
        names[0], names[2], names[1], names[2]
    ));
    s.push_str(&format!(
        "  <ssd:System name=\"{SYSTEM}\" description=\"{}; the {scenario} scenario's start values in resources/{scenario}.ssv\">\n",
        escape(&lp.description)?
    ));
    // SSP 1.0 wants at least one connector in a Connectors element: none when every input is fed.
    if !free.is_empty() {
        s.push_str("    <ssd:Connectors>\n");
        for (_, p) in &free {
            s.push_str(&connector(&p.name, "input", p.ty, "      ")?);
        }
        s.push_str("    </ssd:Connectors>\n");
    }
    s.push_str(&format!(
        "    <ssd:ParameterBindings>\n      <ssd:ParameterBinding source=\"resources/{scenario}.ssv\"/>\n    </ssd:ParameterBindings>\n"
    ));
    s.push_str("    <ssd:Elements>\n");
    for (u, name) in w.units.iter().zip(&names) {
        s.push_str(&format!(
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}\" implementation=\"CoSimulation\">\n",
            escape(&u.file)?
        ));
        s.push_str("        <ssd:Connectors>\n");
        for p in &u.ports {
            if let Some(k) = kind(p.causality) {
                s.push_str(&connector(&p.name, k, p.ty, "          ")?);
            }
        }
        s.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for ((a, out), (b, inp)) in &wires {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
            names[*a],
            escape(out)?,
            names[*b],
            escape(inp)?
        ));
    }
    for (i, p) in &free {
        s.push_str(&format!("      <ssd:Connection startConnector=\"{0}\" endElement=\"{1}\" endConnector=\"{0}\"/>\n", escape(&p.name)?, names[*i]));
    }
    s.push_str("    </ssd:Connections>\n");
    s.push_str(&omsimulator_annotation(sc.step));
    s.push_str("  </ssd:System>\n");
    s.push_str(&format!("  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\"/>\n", number(sc.stop_time)));
    s.push_str("</ssd:SystemStructureDescription>\n");
    Ok(s)
}

/// resources/<scenario>.ssv: the scenario's start values (its loop's, then its own), by
/// hierarchical name `<Component>.<variable>`, bound at the system level.
pub fn parameter_set(w: &Wiring) -> Result<String, String> {
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet {NS} version=\"1.0\" name=\"{}\">\n  <ssv:Parameters>\n",
        escape(&w.sc.name)?
    );
    for start in w.starts()? {
        let (ty, value) = start.value.xml();
        s.push_str(&format!(
            "    <ssv:Parameter name=\"{}\"><ssv:{ty} value=\"{}\"/></ssv:Parameter>\n",
            escape(&format!("{}.{}", w.units[start.unit].name, start.port.name))?,
            escape(&value)?
        ));
    }
    s.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    Ok(s)
}

/// The package of `w`, with `fmus` the bytes of its three units: the SSD, the parameter set and
/// the FMUs. Its entries are plain names in `resources/`, no two of them one for Windows.
pub fn archive(w: &Wiring, fmus: &[Vec<u8>]) -> Result<Vec<u8>, String> {
    let mut entries = vec![(format!("{}.ssv", w.sc.name), parameter_set(w)?.into_bytes())];
    entries.extend(w.units.iter().zip(fmus).map(|(u, bytes)| (u.file.clone(), bytes.clone())));
    let mut seen = BTreeSet::new();
    for (name, _) in &entries {
        files::plain(name)?;
        if !seen.insert(name.to_lowercase()) {
            return Err(format!("two entries of the package would be resources/{name} (in any case)"));
        }
    }
    let mut zip = vec![("SystemStructure.ssd".to_string(), system_structure(w)?.into_bytes())];
    zip.extend(entries.into_iter().map(|(name, bytes)| (format!("resources/{name}"), bytes)));
    Ok(uuv_fmi::zip::write(&zip))
}

/// The bytes of `w`'s three FMUs, in its units' order.
pub fn read_fmus(w: &Wiring) -> Result<Vec<Vec<u8>>, String> {
    w.units.iter().map(|u| std::fs::read(&u.path).map_err(|e| format!("{}: {e}", u.path.display()))).collect()
}

/// Writes `<out>/UuvTracking.ssp` from the FMUs already in `out` and returns its path.
pub fn package(root: &Path, out: &Path) -> Result<std::path::PathBuf, String> {
    let d = Declaration::read(root).map_err(|e| format!("ssp: {e}"))?;
    let sc = d.scenario(SCENARIO).map_err(|e| format!("ssp: {e}"))?;
    let w = Wiring::new(&d, sc, out, None).map_err(|e| format!("ssp: {e}"))?;
    let path = out.join(format!("{SYSTEM}.ssp"));
    let zip = read_fmus(&w).and_then(|fmus| archive(&w, &fmus)).map_err(|e| format!("ssp: {e}"))?;
    files::write(&path, &zip)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use uuv_fmi::system::Scenario;

    /// The repository's loops, with a "paper" scenario whose plant overrides are `plant`.
    fn declaration(plant: &str) -> Declaration {
        let mut d = Declaration::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
        let mut sc: Scenario = serde_json::from_str(&format!(r#"{{"loop": "paper", "stop_time": 300.0, "step": 0.01, "plant": {plant}}}"#)).unwrap();
        sc.name = "paper".into();
        d.scenarios.insert("paper".into(), sc);
        d
    }

    #[test]
    fn the_parameter_set_refuses_what_the_declaration_does_not_allow() {
        for (plant, why) in [
            (r#"{"tau_u": 1.0}"#, "not a parameter"),
            (r#"{"scale": true}"#, "is a Real"),
            (r#"{"fc_on": 1}"#, "is a Boolean"),
            (r#"{"no_such": 1.0}"#, "has no variable \"no_such\""),
        ] {
            let d = declaration(plant);
            let err = Wiring::new(&d, &d.scenarios["paper"], Path::new("dist"), None).err().unwrap();
            assert!(err.contains(why), "{plant}: {err}");
        }
        let d = declaration(r#"{"scale": 1.1, "fc_on": false}"#);
        let w = Wiring::new(&d, &d.scenarios["paper"], Path::new("dist"), None).unwrap();
        let ssv = parameter_set(&w).unwrap();
        assert!(ssv.contains(r#"<ssv:Parameter name="UuvPlant.scale"><ssv:Real value="1.1"/></ssv:Parameter>"#), "{ssv}");
        assert!(ssv.contains(r#"<ssv:Parameter name="UuvPlant.fc_on"><ssv:Boolean value="false"/></ssv:Parameter>"#), "{ssv}");
    }

    #[test]
    fn every_fmu_input_is_fed_exactly_once_and_omsimulator_finds_its_master() {
        let d = declaration("{}");
        let w = Wiring::new(&d, &d.scenarios["paper"], Path::new("dist"), None).unwrap();
        let ssd = system_structure(&w).unwrap();
        for u in &w.units {
            for p in u.inputs() {
                let end = format!("endElement=\"{}\" endConnector=\"{}\"", u.name, p.name);
                assert_eq!(ssd.matches(&end).count(), 1, "{}.{}", u.name, p.name);
            }
        }
        assert!(ssd.contains(r#"<oms:FixedStepMaster description="oms-ma" stepSize="0.01""#), "{ssd}");
        assert!(ssd.find("</ssd:Connections>") < ssd.find("<ssd:Annotations>"), "the annotation comes after the connections");
    }
}
