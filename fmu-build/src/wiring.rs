//! A loop of examples/scenarios.json bound to its three FMUs, as the system files (SSP, OSP)
//! write it: each unit's element name, FMU file and variables, the connections and the start
//! values in the FMUs' own names, every one checked against the FMUs' variables.
//!
//! A unit is one of this project's FMUs (its variables from the model's declaration) or, in the
//! plant's place, a hull FMU of one's own (its variables from its modelDescription.xml, and a
//! map from the loop's names, UuvPlant's, to its own: docs/using-your-own-hull.md).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use fmu_build::Fmu;
use uuv_fmi::fmu::structure::number;
use uuv_fmi::fmu::{Causality, VarType};
use uuv_fmi::system::{Declaration, Loop, Role, Scenario, ROLES};

/// One variable of a unit, under the FMU's own name.
#[derive(Clone, Debug)]
pub struct Port {
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
}

/// One FMU of the loop.
#[derive(Clone, Debug)]
pub struct Unit {
    /// The element (SSP component, OSP simulator) name: the model name.
    pub name: String,
    /// Where the FMU is.
    pub path: PathBuf,
    /// Its variables in their order.
    pub ports: Vec<Port>,
    /// (the loop's name, the FMU's own) where they differ.
    names: Vec<(String, String)>,
}

impl Unit {
    /// One of this project's FMUs, `dist/<name>.fmu`.
    pub fn ours(fmu: &Fmu, dist: &Path) -> Unit {
        let ports = (fmu.variables)()
            .iter()
            .map(|v| Port { name: v.name.to_string(), ty: v.ty, causality: v.causality })
            .collect();
        Unit { name: fmu.name.to_string(), path: dist.join(format!("{}.fmu", fmu.name)), ports, names: Vec::new() }
    }

    /// A foreign FMU at `path`; `names` maps the loop's names to its own.
    pub fn foreign(path: &Path, names: Vec<(String, String)>) -> Result<Unit, String> {
        // The importer's reader: the archive checked as the Rust master checks it.
        let md = uuv_fmi::importer::read_model_description(path).map_err(|e| e.to_string())?;
        let ports = md.variables.iter().map(|v| Port { name: v.name.clone(), ty: v.ty, causality: v.causality }).collect();
        let unit = Unit { name: md.model_name, path: path.to_path_buf(), ports, names };
        for (ours, theirs) in &unit.names {
            if unit.port(theirs).is_none() {
                return Err(format!("{} has no variable {theirs:?} (--connect {theirs}={ours})", unit.name));
            }
        }
        Ok(unit)
    }

    /// The FMU's file name.
    pub fn file_name(&self) -> String {
        self.path.file_name().map_or_else(|| format!("{}.fmu", self.name), |f| f.to_string_lossy().into_owned())
    }

    /// The FMU's own name of the loop's variable `ours`.
    pub fn own<'a>(&'a self, ours: &'a str) -> &'a str {
        self.names.iter().find(|(o, _)| o == ours).map_or(ours, |(_, theirs)| theirs.as_str())
    }

    fn port(&self, own: &str) -> Option<&Port> {
        self.ports.iter().find(|p| p.name == own)
    }

    /// The loop's variable `ours`, in this FMU.
    pub fn variable(&self, ours: &str) -> Result<&Port, String> {
        let own = self.own(ours);
        self.port(own).ok_or_else(|| {
            if own == ours && !self.names.is_empty() {
                format!("{} has no variable {ours:?}: name its own with --connect THEIRS={ours}", self.name)
            } else {
                format!("{} has no variable {own:?}", self.name)
            }
        })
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
        let w = Wiring { lp, sc, units, d };
        w.wires()?;
        w.starts()?;
        Ok(w)
    }

    fn index(role: Role) -> usize {
        ROLES.iter().position(|&r| r == role).unwrap_or_default()
    }

    /// The loop's connections in the FMUs' names, each from an output to an input of the same type.
    pub fn wires(&self) -> Result<Vec<Wire>, String> {
        let mut out = Vec::new();
        for c in &self.lp.connections {
            let (a, b) = (Self::index(c.from.0), Self::index(c.to.0));
            let (from, to) = (self.units[a].variable(&c.from.1)?, self.units[b].variable(&c.to.1)?);
            let what = format!("{}.{} -> {}.{}", self.units[a].name, from.name, self.units[b].name, to.name);
            if from.causality != Causality::Output || to.causality != Causality::Input {
                return Err(format!("{what} must go from an output to an input"));
            }
            if from.ty != to.ty {
                return Err(format!("{what} connects a {} to a {}", from.ty.name(), to.ty.name()));
            }
            out.push(((a, from.name.clone()), (b, to.name.clone())));
        }
        Ok(out)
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
