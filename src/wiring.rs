//! A loop of [`crate::system`] bound to its FMUs' variables, checked the same way by every Rust
//! reader that binds it, the Rust master and fmu-build's SSP and OSP files ([`Loop::wires`],
//! [`check_hull`]): each connection from an output to an input of the same type, and a hull of
//! one's own in the plant's place named by a map from the loop's names to its own
//! (`--connect THEIRS=OURS`) that names each variable of either side at most once, and only
//! variables that exist.

use crate::fmu::{Causality, VarType};
use crate::system::{Loop, Role, ROLES};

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
/// leave one unused; one for two would read it twice), also by a name left out of the map,
/// which stands for itself (`--connect u=x` alone makes the hull's u both x and u).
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
        // A name the map leaves out stands for itself: the hull's `theirs` would be both.
        if theirs != ours && declared.iter().any(|v| v.name == theirs) && !hull.names.iter().any(|(o, _)| o == theirs) {
            return Err(format!(
                "{pair}: {}'s {theirs:?} for {plant}'s {ours:?} and, left out of the map, for its {theirs:?} too; map {theirs} as well (--connect THEIRS={theirs})",
                hull.name
            ));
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
    use crate::system::Declaration;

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
        assert_eq!(check(&["north=x", "psi=y", "count=psi"]), Ok(()), "psi mapped too");
        let refused = [
            (&["NOSUCH=x"][..], r#"Hull has no variable "NOSUCH" (--connect NOSUCH=x)"#),
            (&["north=NOSUCH"], r#"--connect north=NOSUCH: UuvPlant has no variable "NOSUCH" for the hull's "north" to stand for"#),
            (&["north=x", "count=x"], r#"--connect north=x and --connect count=x: two of Hull's variables for UuvPlant's "x""#),
            (&["north=x", "north=y"], r#"--connect north=x and --connect north=y: Hull's "north" for two of UuvPlant's variables"#),
            (&["north=x", "psi=y"], r#"--connect psi=y: Hull's "psi" for UuvPlant's "y" and, left out of the map, for its "psi" too; map psi as well (--connect THEIRS=psi)"#),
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
}
