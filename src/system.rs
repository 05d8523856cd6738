//! The closed loops and scenarios as examples/scenarios.json declares them, once, for every
//! reader: the Rust master, fmu-build (the SSP and OSP configurations) and the tests; the fmpy
//! master reads the same file (examples/uuv_loop.py).
//!
//! A loop names the FMU of each role (target, plant, controller), which output feeds which
//! input (`"role.output"` -> `"role.input"`), and the start values its wiring implies. A
//! scenario names a loop, its grid, and start-value overrides by variable name per role.
//!
//! A loop bound to its FMUs ([`Loop::wires`], [`check_hull`]) is checked the same way by every
//! Rust reader that binds it, the Rust master and fmu-build's SSP and OSP files: each connection
//! from an output to an input of the same type, and a hull of one's own in the plant's place
//! named by a map from the loop's names to its own (`--connect THEIRS=OURS`) that names each
//! variable of either side at most once, and only variables that exist.

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::fmu::{Causality, VarType};

/// The three roles of the loop, in the order the masters instantiate, step and free them.
pub const ROLES: [Role; 3] = [Role::Target, Role::Plant, Role::Controller];

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Target,
    Plant,
    Controller,
}

impl Role {
    pub const fn name(self) -> &'static str {
        match self {
            Role::Target => "target",
            Role::Plant => "plant",
            Role::Controller => "controller",
        }
    }

    fn parse(s: &str) -> Result<Role, String> {
        ROLES.into_iter().find(|r| r.name() == s).ok_or_else(|| format!("{s:?} is not a role (target, plant, controller)"))
    }
}

/// Start values by variable name, as JSON gives them (a number or a Boolean).
pub type Starts = BTreeMap<String, serde_json::Value>;

/// One connection: an output of one role feeds an input of another.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    pub from: (Role, String),
    pub to: (Role, String),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LoopSpec {
    #[serde(default)]
    description: String,
    units: BTreeMap<Role, String>,
    connections: Vec<(String, String)>,
    #[serde(default)]
    start: BTreeMap<Role, Starts>,
}

/// A closed loop.
#[derive(Clone, Debug)]
pub struct Loop {
    pub name: String,
    pub description: String,
    /// The FMU (model identifier) of each role.
    pub units: BTreeMap<Role, String>,
    pub connections: Vec<Connection>,
    /// What the wiring implies (e.g. the controller told its inputs are acoustic fixes).
    pub start: BTreeMap<Role, Starts>,
}

impl Loop {
    pub fn unit(&self, role: Role) -> &str {
        &self.units[&role]
    }

    /// The connections that feed `role`.
    pub fn feeding(&self, role: Role) -> impl Iterator<Item = &Connection> {
        self.connections.iter().filter(move |c| c.to.0 == role)
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(skip)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(rename = "loop")]
    pub loop_name: String,
    pub stop_time: f64,
    pub step: f64,
    #[serde(default)]
    target: Starts,
    #[serde(default)]
    plant: Starts,
    #[serde(default)]
    controller: Starts,
}

impl Scenario {
    /// The scenario's own overrides for `role`.
    pub fn overrides(&self, role: Role) -> &Starts {
        match role {
            Role::Target => &self.target,
            Role::Plant => &self.plant,
            Role::Controller => &self.controller,
        }
    }
}

#[derive(Deserialize)]
struct File {
    loops: BTreeMap<String, LoopSpec>,
    scenarios: BTreeMap<String, Scenario>,
}

/// Everything examples/scenarios.json declares, checked: every role has its FMU, every
/// connection names roles, no input is fed twice, every scenario names a loop and has a grid
/// ([`crate::grid::steps`]).
#[derive(Clone, Debug)]
pub struct Declaration {
    pub loops: BTreeMap<String, Loop>,
    pub scenarios: BTreeMap<String, Scenario>,
}

impl Declaration {
    pub fn parse(json: &str) -> Result<Declaration, String> {
        let file: File = serde_json::from_str(json).map_err(|e| format!("examples/scenarios.json: {e}"))?;
        let mut loops = BTreeMap::new();
        for (name, spec) in file.loops {
            if ROLES.iter().any(|r| !spec.units.contains_key(r)) {
                return Err(format!("loop {name}: every role (target, plant, controller) needs its FMU"));
            }
            let mut connections = Vec::new();
            for (from, to) in &spec.connections {
                let end = |s: &str| -> Result<(Role, String), String> {
                    let (role, var) = s.split_once('.').ok_or_else(|| format!("loop {name}: {s:?} is not role.variable"))?;
                    Ok((Role::parse(role).map_err(|e| format!("loop {name}: {e}"))?, var.to_string()))
                };
                connections.push(Connection { from: end(from)?, to: end(to)? });
            }
            for (i, c) in connections.iter().enumerate() {
                if connections[..i].iter().any(|d| d.to == c.to) {
                    return Err(format!("loop {name}: {}.{} is fed twice", c.to.0.name(), c.to.1));
                }
            }
            loops.insert(name.clone(), Loop { name, description: spec.description, units: spec.units, connections, start: spec.start });
        }
        let mut scenarios = BTreeMap::new();
        for (name, mut sc) in file.scenarios {
            if !loops.contains_key(&sc.loop_name) {
                return Err(format!("scenario {name} names no loop of {:?}", loops.keys().collect::<Vec<_>>()));
            }
            crate::grid::steps(sc.stop_time, sc.step).map_err(|e| format!("scenario {name}: {e}"))?;
            sc.name = name.clone();
            scenarios.insert(name, sc);
        }
        Ok(Declaration { loops, scenarios })
    }

    /// The file of this repository (for the benchmarks and tests built from it).
    pub fn repository() -> Result<Declaration, String> {
        Declaration::read(std::path::Path::new(env!("CARGO_MANIFEST_DIR")))
    }

    /// The file of the repository at `root`.
    pub fn read(root: &std::path::Path) -> Result<Declaration, String> {
        let path = root.join("examples").join("scenarios.json");
        Declaration::parse(&std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?)
    }

    /// The scenario called `name`; the error quotes the name as given, escaped, so that the
    /// message stays one line whatever the name holds.
    pub fn scenario(&self, name: &str) -> Result<&Scenario, String> {
        self.scenarios.get(name).ok_or_else(|| format!("examples/scenarios.json has no scenario {name:?}"))
    }

    pub fn loop_of(&self, sc: &Scenario) -> &Loop {
        &self.loops[&sc.loop_name]
    }

    /// The start values of `role` in `sc`: what its loop implies, then the scenario's overrides.
    pub fn starts(&self, sc: &Scenario, role: Role) -> Starts {
        let mut all = self.loop_of(sc).start.get(&role).cloned().unwrap_or_default();
        all.extend(sc.overrides(role).clone());
        all
    }
}

/// One variable of an FMU, under the FMU's own name, as the wiring sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Port {
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
}

/// One `--connect THEIRS=OURS` as (ours, theirs). It is split at its last "=": the loop's names
/// (UuvPlant's) never hold one, a hull's may (`--connect a=b=x`: the hull's `a=b` is UuvPlant's x).
pub fn connect(pair: &str) -> Result<(String, String), String> {
    pair.rsplit_once('=')
        .filter(|(theirs, ours)| !theirs.is_empty() && !ours.is_empty())
        .map(|(theirs, ours)| (ours.to_string(), theirs.to_string()))
        .ok_or_else(|| format!("--connect {pair:?}: expected THEIRS=OURS (e.g. north=x)"))
}

/// One unit of a loop as the wiring sees it: its name in messages, its variables and, for a
/// hull of one's own, the name map (ours, theirs); a name not in it is the same in both.
#[derive(Clone, Copy, Debug)]
pub struct Bound<'a> {
    pub name: &'a str,
    pub ports: &'a [Port],
    pub names: &'a [(String, String)],
}

impl<'a> Bound<'a> {
    /// The FMU's own name of the loop's variable `ours`.
    pub fn own<'b>(&'b self, ours: &'b str) -> &'b str {
        own(self.names, ours)
    }

    /// The loop's variable `ours` in this FMU.
    pub fn variable(&self, ours: &str) -> Result<&'a Port, String> {
        let own = self.own(ours);
        self.ports.iter().find(|p| p.name == own).ok_or_else(|| {
            if own == ours && !self.names.is_empty() {
                format!("{} has no variable {ours:?}: name its own with --connect THEIRS={ours}", self.name)
            } else {
                format!("{} has no variable {own:?}", self.name)
            }
        })
    }
}

/// The FMU's own name of the loop's variable `ours` under the map `names` (ours, theirs).
pub fn own<'a>(names: &'a [(String, String)], ours: &'a str) -> &'a str {
    names.iter().find(|(o, _)| o == ours).map_or(ours, |(_, theirs)| theirs.as_str())
}

/// The name map of `hull`, a hull of one's own in the plant's place of `lp`, checked: each of
/// its names (theirs) a variable of the hull, each of the loop's (ours) a variable of the loop's
/// plant, and neither named twice (two of the hull's variables for one of the plant's would
/// leave one unused; one for two would read it twice).
pub fn check_hull(lp: &Loop, hull: &Bound) -> Result<(), String> {
    let plant = lp.unit(Role::Plant);
    let declared = crate::models::declared(plant).ok_or_else(|| format!("the loop's plant {plant} is no model of this project"))?;
    for (i, (ours, theirs)) in hull.names.iter().enumerate() {
        let pair = format!("--connect {theirs}={ours}");
        if !hull.ports.iter().any(|p| p.name == *theirs) {
            return Err(format!("{} has no variable {theirs:?} ({pair})", hull.name));
        }
        if !declared.iter().any(|v| v.name == ours) {
            return Err(format!("{pair}: {plant} has no variable {ours:?} for the hull's {theirs:?} to stand for"));
        }
        if let Some((_, other)) = hull.names[..i].iter().find(|(o, _)| o == ours) {
            return Err(format!("--connect {other}={ours} and {pair}: two of {}'s variables for {plant}'s {ours:?}", hull.name));
        }
        if let Some((other, _)) = hull.names[..i].iter().find(|(_, t)| t == theirs) {
            return Err(format!("--connect {theirs}={other} and {pair}: {}'s {theirs:?} for two of {plant}'s variables", hull.name));
        }
    }
    Ok(())
}

impl Loop {
    /// The loop's connections in the FMUs' own variables, `units` in [`ROLES`]' order: each
    /// (output, input), from an output to an input of the same type.
    pub fn wires<'a>(&self, units: &[Bound<'a>; 3]) -> Result<Vec<(&'a Port, &'a Port)>, String> {
        let unit = |role: Role| &units[ROLES.iter().position(|&r| r == role).unwrap_or_default()];
        let mut out = Vec::with_capacity(self.connections.len());
        for c in &self.connections {
            let (a, b) = (unit(c.from.0), unit(c.to.0));
            let (from, to) = (a.variable(&c.from.1)?, b.variable(&c.to.1)?);
            let what = format!("{}.{} -> {}.{}", a.name, from.name, b.name, to.name);
            if from.causality != Causality::Output || to.causality != Causality::Input {
                return Err(format!("{what} must go from an output to an input"));
            }
            if from.ty != to.ty {
                return Err(format!("{what} connects a {} to a {}", from.ty.name(), to.ty.name()));
            }
            out.push((from, to));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_repositorys_file_reads_and_every_scenario_has_its_loop() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let d = Declaration::read(root).expect("examples/scenarios.json reads");
        let paper = d.scenario("paper").unwrap();
        assert_eq!(d.loop_of(paper).unit(Role::Controller), "UuvController");
        let fixes = d.scenario("practical_acoustic").unwrap();
        assert_eq!(d.starts(fixes, Role::Controller)["target_input"], 1);
        assert!(d.loop_of(fixes).feeding(Role::Controller).any(|c| c.from == (Role::Target, "t_fix".to_string())));
    }

    #[test]
    fn malformed_declarations_are_refused_with_what_is_wrong() {
        let loops = |conn: &str| {
            format!(r#"{{"loops": {{"l": {{"units": {{"target": "A", "plant": "B", "controller": "C"}}, "connections": [{conn}]}}}}, "scenarios": {{}}}}"#)
        };
        assert!(Declaration::parse(&loops(r#"["target.x", "controller.a"]"#)).is_ok());
        assert!(Declaration::parse(&loops(r#"["target.x", "controller.a"], ["plant.y", "controller.a"]"#)).unwrap_err().contains("fed twice"));
        assert!(Declaration::parse(&loops(r#"["boat.x", "controller.a"]"#)).unwrap_err().contains("not a role"));
        assert!(Declaration::parse(&loops(r#"["x", "controller.a"]"#)).unwrap_err().contains("role.variable"));
        let bad_grid = r#"{"loops": {}, "scenarios": {"s": {"loop": "nope", "stop_time": 1.0, "step": 0.3}}}"#;
        assert!(Declaration::parse(bad_grid).unwrap_err().contains("names no loop"));
    }

    /// UuvPlant's connected variables under a hull's names: north (x) a parameter, count (y)
    /// an Integer output, the others as UuvPlant has them.
    fn hull_ports() -> Vec<Port> {
        let port = |name: &str, ty, causality| Port { name: name.into(), ty, causality };
        let mut ports = vec![port("north", VarType::Real, Causality::Parameter), port("count", VarType::Integer, Causality::Output)];
        ports.extend(["psi", "u", "v", "r"].map(|n| port(n, VarType::Real, Causality::Output)));
        ports.extend(["tau_u", "tau_r", "a=b"].map(|n| port(n, VarType::Real, Causality::Input)));
        ports
    }

    fn model_ports(name: &str) -> Vec<Port> {
        let declared = crate::models::declared(name).expect("a model of this project");
        declared.iter().map(|v| Port { name: v.name.into(), ty: v.ty, causality: v.causality }).collect()
    }

    #[test]
    fn a_hulls_map_names_each_variable_once_and_only_variables_that_exist() {
        let d = Declaration::repository().unwrap();
        let lp = &d.loops["paper"];
        let ports = hull_ports();
        let check = |pairs: &[&str]| {
            let names: Vec<(String, String)> = pairs.iter().map(|p| connect(p).unwrap()).collect();
            check_hull(lp, &Bound { name: "Hull", ports: &ports, names: &names })
        };
        assert_eq!(check(&["north=x", "count=y", "a=b=tau_u"]), Ok(()));
        let refused = [
            (&["NOSUCH=x"][..], r#"Hull has no variable "NOSUCH" (--connect NOSUCH=x)"#),
            (&["north=NOSUCH"], r#"--connect north=NOSUCH: UuvPlant has no variable "NOSUCH" for the hull's "north" to stand for"#),
            (&["north=x", "count=x"], r#"--connect north=x and --connect count=x: two of Hull's variables for UuvPlant's "x""#),
            (&["north=x", "north=y"], r#"--connect north=x and --connect north=y: Hull's "north" for two of UuvPlant's variables"#),
        ];
        for (pairs, message) in refused {
            assert_eq!(check(pairs), Err(message.to_string()), "{pairs:?}");
        }
    }

    #[test]
    fn every_connection_goes_from_an_output_to_an_input_of_its_type() {
        let d = Declaration::repository().unwrap();
        let lp = &d.loops["paper"];
        let (target, controller) = (model_ports("MotherSubmarine"), model_ports("UuvController"));
        let wires = |plant: &str, ports: &[Port], pairs: &[&str]| {
            let names: Vec<(String, String)> = pairs.iter().map(|p| connect(p).unwrap()).collect();
            let units = [
                Bound { name: "MotherSubmarine", ports: &target, names: &[] },
                Bound { name: plant, ports, names: &names },
                Bound { name: "UuvController", ports: &controller, names: &[] },
            ];
            lp.wires(&units).map(|w| w.len())
        };
        let mut hull = hull_ports();
        assert_eq!(wires("Hull", &hull, &["north=x", "count=y"]), Err("Hull.north -> UuvController.x must go from an output to an input".into()));
        hull[0].causality = Causality::Output;
        assert_eq!(wires("Hull", &hull, &["north=x", "count=y"]), Err("Hull.count -> UuvController.y connects a Integer to a Real".into()));
        assert_eq!(wires("Hull", &hull, &["north=x"]), Err(r#"Hull has no variable "y": name its own with --connect THEIRS=y"#.into()));
        assert_eq!(wires("UuvPlant", &model_ports("UuvPlant"), &[]), Ok(lp.connections.len()));
    }

    #[test]
    fn an_unknown_scenario_is_named_on_one_line() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        assert_eq!(d.scenario("nope").unwrap_err(), r#"examples/scenarios.json has no scenario "nope""#);
        let odd = d.scenario("pa\nper\u{1b}[2J").unwrap_err();
        assert!(!odd.contains('\n') && !odd.contains('\u{1b}'), "{odd:?}");
        assert!(odd.ends_with(r#"no scenario "pa\nper\u{1b}[2J""#), "{odd}");
    }
}
