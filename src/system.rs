//! The closed loops and scenarios as examples/scenarios.json declares them, once, for every
//! reader: the Rust master, fmu-build (the SSP and OSP configurations) and the tests; the fmpy
//! master reads the same file (examples/uuv_loop.py).
//!
//! A loop names the FMU of each role (target, plant, controller), which output feeds which
//! input (`"role.output"` -> `"role.input"`), and the start values its wiring implies. A
//! scenario names a loop, its grid, and start-value overrides by variable name per role.
//!
//! How a loop is bound to its FMUs' variables, and checked, is [`crate::wiring`]'s.

use std::collections::BTreeMap;

use serde::Deserialize;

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

    #[test]
    fn an_unknown_scenario_is_named_on_one_line() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        assert_eq!(d.scenario("nope").unwrap_err(), r#"examples/scenarios.json has no scenario "nope""#);
        let odd = d.scenario("pa\nper\u{1b}[2J").unwrap_err();
        assert!(!odd.contains('\n') && !odd.contains('\u{1b}'), "{odd:?}");
        assert!(odd.ends_with(r#"no scenario "pa\nper\u{1b}[2J""#), "{odd}");
    }
}
