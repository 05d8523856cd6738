//! A loop of examples/scenarios.json bound to its three FMUs, as the system files (SSP, OSP)
//! write it: each unit's element name, FMU file and variables, the connections and the start
//! values in the FMUs' own names, every one checked against the FMUs' variables.
//!
//! A unit is one of this project's FMUs (its variables from the model's declaration) or, in the
//! plant's place, a hull FMU of one's own (its variables from its modelDescription.xml, and a
//! map from the loop's names, UuvPlant's, to its own: docs/using-your-own-hull.md).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use fmu_build::{Fmu, FMUS};
use uuv_fmi::fmu::structure::number;
use uuv_fmi::fmu::{Causality, VarType};
use uuv_fmi::system::{Declaration, Loop, Role, Scenario, ROLES};
pub use uuv_fmi::wiring::Port;
use uuv_fmi::wiring::{check_hull, Bound};

use crate::files;


/// One FMU of the loop.
#[derive(Clone, Debug)]
pub struct Unit {
    /// The element (SSP component, OSP simulator) name: the model name.
    pub name: String,
    /// Where the FMU is.
    pub path: PathBuf,
    /// Its file name in the packages: a plain name ending in `.fmu` ([`files::fmu_file_name`]).
    pub file: String,
    /// Its variables in their order.
    pub ports: Vec<Port>,
    /// The FMU of this project it is, by model name and variables (a foreign FMU may be one:
    /// `--plant dist/UuvPlant.fmu`): its OSP model description is this project's.
    pub fmu: Option<&'static Fmu>,
    /// (the loop's name, the FMU's own) where they differ.
    names: Vec<(String, String)>,
}

fn ports(fmu: &Fmu) -> Vec<Port> {
    (fmu.variables)().iter().map(|v| Port { name: v.name.to_string(), ty: v.ty, causality: v.causality }).collect()
}

impl Unit {
    /// One of this project's FMUs, `dist/<name>.fmu`.
    pub fn ours(fmu: &'static Fmu, dist: &Path) -> Unit {
        let file = format!("{}.fmu", fmu.name);
        Unit { name: fmu.name.to_string(), path: dist.join(&file), file, ports: ports(fmu), fmu: Some(fmu), names: Vec::new() }
    }

    /// A foreign FMU at `path`; `names` maps the loop's names to its own. Its file name must be
    /// a plain one, as the packages hold it.
    pub fn foreign(path: &Path, names: Vec<(String, String)>) -> Result<Unit, String> {
        let file = path.file_name().and_then(|f| f.to_str()).ok_or_else(|| format!("{}: not the path of a file with a UTF-8 name", path.display()))?;
        files::fmu_file_name(file).map_err(|e| format!("{}: {e}; rename the file", path.display()))?;
        // The importer's reader: the archive checked as the Rust master checks it.
        let md = uuv_fmi::importer::read_model_description(path).map_err(|e| e.to_string())?;
        let ports = md.variables.iter().map(|v| Port { name: v.name.clone(), ty: v.ty, causality: v.causality }).collect();
        let fmu = FMUS.iter().find(|f| f.name == md.model_name && ports == self::ports(f));
        Ok(Unit { name: md.model_name, path: path.to_path_buf(), file: file.to_string(), ports, fmu, names })
    }

    /// The unit as the library's checks of a loop's wiring see it.
    pub fn bound(&self) -> Bound<'_> {
        Bound { name: &self.name, ports: &self.ports, names: &self.names }
    }

    /// The loop's variable `ours`, in this FMU.
    pub fn variable(&self, ours: &str) -> Result<&Port, String> {
        self.bound().variable(ours)
    }

    pub fn inputs(&self) -> impl Iterator<Item = &Port> {
        self.ports.iter().filter(|p| p.causality == Causality::Input)
    }
}

/// A connection in the FMUs' own names: (unit index, output) -> (unit index, input).
pub type Wire = ((usize, String), (usize, String));

/// A start value: unit index, the variable, its value as the system files write it.
pub struct Start<'a> {
    pub unit: usize,
    pub port: &'a Port,
    pub value: Value,
}

/// A start value, typed as its variable.
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

impl Value {
    /// The element name (SSV, OSP: `Real`, `Integer`, `Boolean`) and the attribute text.
    pub fn xml(&self) -> (&'static str, String) {
        match self {
            Value::Real(x) => ("Real", number(*x)),
            Value::Integer(i) => ("Integer", i.to_string()),
            Value::Boolean(b) => ("Boolean", b.to_string()),
        }
    }
}

/// A scenario's loop with its three units, in [`ROLES`]' order.
pub struct Wiring<'a> {
    pub lp: &'a Loop,
    pub sc: &'a Scenario,
    pub units: [Unit; 3],
    d: &'a Declaration,
}

impl<'a> Wiring<'a> {
    /// `sc`'s loop with this project's FMUs of `dist`, or `plant` in the plant's place.
    pub fn new(d: &'a Declaration, sc: &'a Scenario, dist: &Path, plant: Option<Unit>) -> Result<Wiring<'a>, String> {
        let lp = d.loop_of(sc);
        let mut plant = plant;
        let mut units = Vec::with_capacity(3);
        for role in ROLES {
            let own = if role == Role::Plant { plant.take() } else { None };
            units.push(match own {
                Some(p) => p,
                None => Unit::ours(Fmu::by_name(lp.unit(role))?, dist),
            });
        }
        let units: [Unit; 3] = units.try_into().map_err(|_| "three units")?;
        let names: BTreeSet<&str> = units.iter().map(|u| u.name.as_str()).collect();
        if names.len() != 3 {
            return Err(format!("the three units need distinct model names, not {:?}", units.iter().map(|u| &u.name).collect::<Vec<_>>()));
        }
        // The plant may have the file name of the FMU it replaces, not another of this project's:
        // the package would hold two FMUs of one name (one for Windows when they differ in case).
        let plant = &units[Self::index(Role::Plant)];
        let replaced = lp.unit(Role::Plant);
        if let Some(taken) = FMUS.iter().find(|f| f.name != replaced && format!("{}.fmu", f.name).eq_ignore_ascii_case(&plant.file)) {
            return Err(format!(
                "{}: the file name {:?} is that of this project's {} (in any case: Windows makes one name of them), which the packages \
would then hold beside or in place of it; rename the file",
                plant.path.display(),
                plant.file,
                taken.name
            ));
        }
        check_hull(lp, &plant.bound())?;
        let w = Wiring { lp, sc, units, d };
        w.wires()?;
        w.starts()?;
        Ok(w)
    }

    fn index(role: Role) -> usize {
        ROLES.iter().position(|&r| r == role).unwrap_or_default()
    }

    /// The loop's connections in the FMUs' names, each from an output to an input of the same
    /// type ([`Loop::wires`]).
    pub fn wires(&self) -> Result<Vec<Wire>, String> {
        let wires = self.lp.wires(&self.units.each_ref().map(Unit::bound))?;
        let ends = self.lp.connections.iter().zip(wires);
        Ok(ends.map(|(c, (from, to))| ((Self::index(c.from.0), from.name.clone()), (Self::index(c.to.0), to.name.clone()))).collect())
    }

    /// The FMU inputs no connection feeds (UuvPlant's extra disturbance F_x, F_y, M_z, ...).
    pub fn free_inputs(&self) -> Result<Vec<(usize, &Port)>, String> {
        let fed: BTreeSet<(usize, String)> = self.wires()?.into_iter().map(|(_, to)| to).collect();
        let mut free = Vec::new();
        for (i, u) in self.units.iter().enumerate() {
            free.extend(u.inputs().filter(|p| !fed.contains(&(i, p.name.clone()))).map(|p| (i, p)));
        }
        Ok(free)
    }

    /// The scenario's start values (its loop's, then its own), each checked: a parameter of
    /// the FMU, of the value's type.
    pub fn starts(&self) -> Result<Vec<Start<'_>>, String> {
        let mut out = Vec::new();
        for (i, role) in ROLES.into_iter().enumerate() {
            let u = &self.units[i];
            for (name, value) in self.d.starts(self.sc, role) {
                let port = u.variable(&name)?;
                if port.causality == Causality::Input || port.causality == Causality::Output {
                    return Err(format!("the scenario sets {}.{}, which is not a parameter", u.name, port.name));
                }
                let bad = || format!("the scenario's {}.{} is a {}, not {value}", u.name, port.name, port.ty.name());
                let value = match port.ty {
                    VarType::Real => Value::Real(value.as_f64().ok_or_else(bad)?),
                    VarType::Integer => Value::Integer(value.as_i64().ok_or_else(bad)?),
                    VarType::Boolean => Value::Boolean(value.as_bool().ok_or_else(bad)?),
                };
                out.push(Start { unit: i, port, value });
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Rust master refuses these too: the checks are the library's ([`check_hull`]).
    #[test]
    fn a_hulls_map_names_only_variables_that_exist_each_once() {
        let d = Declaration::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap();
        let sc = d.scenario("practical").unwrap();
        let plant = Unit::ours(Fmu::by_name("UuvPlant").unwrap(), Path::new("dist"));
        let hull = |pairs: &[&str]| Unit {
            name: "MyHull".into(),
            names: pairs.iter().map(|p| uuv_fmi::wiring::connect(p).unwrap()).collect(),
            ..plant.clone()
        };
        let refused = |pairs: &[&str]| Wiring::new(&d, sc, Path::new("dist"), Some(hull(pairs))).err();
        assert_eq!(refused(&["NOSUCH=x2"]).as_deref(), Some(r#"MyHull has no variable "NOSUCH" (--connect NOSUCH=x2)"#));
        assert_eq!(refused(&["x=NOSUCH"]).as_deref(), Some(r#"--connect x=NOSUCH: UuvPlant has no variable "NOSUCH" for the hull's "x" to stand for"#));
        assert_eq!(refused(&["x=x", "y=x"]).as_deref(), Some(r#"--connect x=x and --connect y=x: two of MyHull's variables for UuvPlant's "x""#));
        assert_eq!(refused(&["x=x", "y=y", "scale=scale"]), None);
    }
}
