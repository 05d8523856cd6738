//! How the master runs a loop, apart from its length: the step, the loop of
//! examples/scenarios.json, the start values, a hull of one's own.

use std::path::{Path, PathBuf};

use crate::system::{Declaration, Loop, Role, ROLES};

/// How the loop runs, apart from its length.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The communication step h (s); the grid starts at t_0 = 0.
    pub step: f64,
    /// The loop: each role's FMU and the wiring.
    pub lp: Loop,
    /// Start-value overrides of each unit ([`ROLES`]' order), by name, in the order they are set.
    pub overrides: [Vec<(String, String)>; 3],
    /// A plant of one's own: the name of each of its variables that the loop uses under
    /// UuvPlant's name (ours, theirs); a name not listed is the same in both. Checked
    /// ([`crate::wiring::check_hull`]) before anything is instantiated.
    pub plant_names: Vec<(String, String)>,
    /// The loop stops as diverged when the UUV-submarine distance exceeds this (m).
    pub diverge_at: Option<f64>,
    /// Time each FMU's calls ([`ClosedLoop::spent`]).
    pub profile: bool,
    /// Record only the columns of these names (time always): what a run that reports its
    /// metrics alone needs. The outputs not recorded are not read either, unless the loop feeds
    /// on them; an FMU's outputs are the same whichever of them are read. None: every output.
    pub only: Option<Vec<String>>,
}

/// A start value from examples/scenarios.json as the command line would give it.
fn text(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Setup {
    /// Every FMU of `lp` at its defaults.
    pub fn new(step: f64, lp: Loop) -> Setup {
        Setup { step, lp, overrides: Default::default(), plant_names: Vec::new(), diverge_at: None, profile: false, only: None }
    }

    /// A scenario of the declaration: its loop, its step, its start values (its loop's, then
    /// its own).
    pub fn scenario(d: &Declaration, name: &str) -> Result<Setup, String> {
        let sc = d.scenario(name)?;
        let mut setup = Setup::new(sc.step, d.loop_of(sc).clone());
        for (i, role) in ROLES.into_iter().enumerate() {
            setup.overrides[i] = d.starts(sc, role).iter().map(|(n, v)| (n.clone(), text(v))).collect();
        }
        Ok(setup)
    }

    /// An override of `unit`'s `name`: it replaces the value of an earlier one in place, as a
    /// Python dict update would, or comes last.
    pub fn set(&mut self, unit: usize, name: &str, value: &str) -> Result<(), String> {
        let list = self.overrides.get_mut(unit).ok_or_else(|| format!("no unit {unit}: the units are {:?}", ROLES.map(Role::name)))?;
        match list.iter_mut().find(|(n, _)| n == name) {
            Some(entry) => entry.1 = value.to_string(),
            None => list.push((name.to_string(), value.to_string())),
        }
        Ok(())
    }

    /// The FMU of each unit: the loop's, from `dist`, or `plant` in the plant's place.
    pub fn fmu_paths(&self, dist: &Path, plant: Option<&Path>) -> [PathBuf; 3] {
        ROLES.map(|role| match (role, plant) {
            (Role::Plant, Some(p)) => p.to_path_buf(),
            _ => dist.join(format!("{}.fmu", self.lp.unit(role))),
        })
    }
}
