//! The feed-through master of docs/closed-loop.md, call for call as examples/uuv_loop.py makes
//! them, over any loop examples/scenarios.json declares ([`crate::system`]): the same
//! initialisation order, the same exchange at each t_k = start + k h (the units whose outputs
//! are states at t_k read first, then each unit with direct feed-through given its inputs and
//! read, then the others given theirs), the same `fmi2DoStep(t_k, h, true)` on target, plant,
//! controller, and terminate + free in the same order, also after a failure. So both masters
//! give the same numbers, to the bit.
//!
//! [`run`] loads the three packaged FMUs (or a hull of one's own in the plant's place, its
//! variables under their own names: [`Setup::plant_names`]) and runs the whole grid, recording
//! every row. [`ClosedLoop`] is the loop itself, step by step, over any [`Instantiate`]: the
//! packaged FMUs ([`Fmu`]), or the models linked into this process ([`super::linked`]).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::fmi2::types::Fmi2ValueReference;
use crate::fmu::{Causality, VarType};
use crate::importer::{Fmu, ImportError, ModelDescription, Start};
use crate::system::{Role, ROLES};
use crate::wiring::{self, Bound};

pub use super::setup::Setup;
pub use super::slave::{Instantiate, Slave};

/// The submarine's outputs, and their names in a row.
pub const TARGET_OUTPUTS: [&str; 5] = ["x", "y", "psi", "U", "r"];
pub const TARGET_COLUMNS: [&str; 5] = ["x_r", "y_r", "psi_r", "U_r", "r_r"];
/// The plant's outputs a row records (those it has), under UuvPlant's names.
pub const PLANT_OUTPUTS: [&str; 9] = ["x", "y", "psi", "u", "v", "r", "tau_d1", "tau_d2", "tau_d3"];
/// The controller's forces, recorded first of its outputs.
pub const TAU: [&str; 2] = ["tau_u", "tau_r"];

/// The three units, in the order of [`ROLES`]: uuv_loop instantiates, initialises, steps and
/// closes them in this order.
pub const TARGET: usize = 0;
pub const PLANT: usize = 1;
pub const CONTROLLER: usize = 2;

/// One FMU instance with its label for messages and the time of the call in progress.
struct Unit<S: Slave> {
    label: String,
    instance: S,
    t: f64,
    initialized: bool,
    /// The loop's name of a variable and the FMU's own, where they differ.
    names: Vec<(String, String)>,
}

impl<S: Slave> Unit<S> {
    /// "UuvPlant: fmi2DoStep(3, 0.5) at t = 3 s: UuvPlant (UuvPlant#1): fmi2DoStep returned ..."
    fn fail(&self, what: &str, e: ImportError) -> String {
        format!("{}: {what} at t = {} s: {e}", self.label, self.t)
    }

    /// The FMU's own name of the loop's variable `name`.
    fn own<'a>(&'a self, name: &'a str) -> &'a str {
        wiring::own(&self.names, name)
    }

    fn has(&self, name: &str) -> bool {
        self.instance.description().variable(self.own(name)).is_ok()
    }

    fn vrs<N: AsRef<str>>(&self, names: &[N], causality: Option<Causality>) -> Result<Vec<Fmi2ValueReference>, String> {
        let md = self.instance.description();
        names
            .iter()
            .map(|n| {
                let v = md.variable(self.own(n.as_ref())).map_err(|e| format!("{}: {e}", self.label))?;
                match causality {
                    Some(c) if v.causality != c => Err(format!("{}: {} is not an {c:?}", self.label, n.as_ref())),
                    // Every value the loop reads or sets goes through fmi2GetReal and fmi2SetReal.
                    _ if v.ty != VarType::Real => Err(format!("{}: {} is {}, not Real", self.label, n.as_ref(), v.ty.name())),
                    _ => Ok(v.value_reference),
                }
            })
            .collect()
    }

    /// Reads Reals into `out` and checks that every one is finite.
    fn read<N: AsRef<str>>(&mut self, vrs: &[Fmi2ValueReference], names: &[N], out: &mut [f64]) -> Result<(), String> {
        self.instance.get_real(vrs, out).map_err(|e| self.fail("fmi2GetReal", e))?;
        if out.iter().all(|x| x.is_finite()) {
            return Ok(());
        }
        let bad: Vec<&str> = names.iter().zip(out.iter()).filter(|(_, x)| !x.is_finite()).map(|(n, _)| n.as_ref()).collect();
        Err(format!("{}: fmi2GetReal at t = {} s: non-finite output {bad:?}", self.label, self.t))
    }

    fn write(&mut self, vrs: &[Fmi2ValueReference], values: &[f64]) -> Result<(), String> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.instance.set_real(vrs, values).map_err(|e| self.fail("fmi2SetReal", e))
    }

    /// The overrides, each by its declared type.
    fn set_start_values(&mut self, overrides: &[(String, String)]) -> Result<(), String> {
        for (name, text) in overrides {
            let md = self.instance.description();
            let v = md
                .variable(self.own(name))
                .map_err(|_| format!("{} ({}) has no variable {name:?} (--set or --scenario)", self.label, md.model_name))?;
            let vr = [v.value_reference];
            let value = Start::parse(v.ty, text)
                .filter(|s| match s {
                    Start::Boolean(_) => text == "true" || text == "false",
                    Start::Real(x) => x.is_finite(),
                    Start::Integer(_) => true,
                })
                .ok_or_else(|| format!("{}.{name} is {}, and {text:?} is not one", self.label, v.ty.name()))?;
            let what = format!("fmi2Set{}({name})", v.ty.name());
            let result = match value {
                Start::Real(x) => self.instance.set_real(&vr, &[x]),
                Start::Integer(i) => self.instance.set_integer(&vr, &[i]),
                Start::Boolean(b) => self.instance.set_boolean(&vr, &[b]),
            };
            result.map_err(|e| self.fail(&what, e))?;
        }
        Ok(())
    }

    /// As uuv_loop's `finally`: terminate what was initialised (a failure there changes nothing
    /// now); the instance is freed when the unit is dropped.
    fn close(&mut self) {
        if self.initialized {
            let _ = self.instance.terminate();
            self.initialized = false;
        }
    }
}

impl<S: Slave> Drop for Unit<S> {
    fn drop(&mut self) {
        self.close();
    }
}

/// Adds the time `$call` takes to `$spent[$unit][$kind]` when profiling.
macro_rules! timed {
    ($profile:expr, $spent:expr, $unit:expr, $kind:expr, $call:expr) => {{
        let t0 = $profile.then(Instant::now);
        let result = $call;
        if let Some(t0) = t0 {
            $spent[$unit][$kind] += t0.elapsed();
        }
        result
    }};
}

/// One unit's side of the wiring: what it reads (the outputs a row records, then those only
/// the loop needs), what it is given (its fed inputs and where each comes from), and buffers
/// for both, allocated once.
struct Port {
    read_names: Vec<String>,
    read_vrs: Vec<Fmi2ValueReference>,
    values: Vec<f64>,
    /// How many of the values a row records.
    recorded: usize,
    input_vrs: Vec<Fmi2ValueReference>,
    /// Each fed input's source: (unit, index into its values).
    sources: Vec<(usize, usize)>,
    inputs: Vec<f64>,
    /// Its outputs depend on its inputs within a communication point (its ModelStructure says
    /// so): it is read after its inputs are set.
    through: bool,
}

/// The three units after initialisation, and the wiring between them.
pub struct ClosedLoop<S: Slave> {
    units: Vec<Unit<S>>,
    ports: Vec<Port>,
    start: f64,
    h: f64,
    diverge_at: Option<f64>,
    profile: bool,
    /// The time in each unit's calls: [unit][get/set, doStep].
    spent: [[Duration; 2]; 3],
    /// The names of a row's values: time, the submarine's outputs, the plant's, the controller's.
    columns: Vec<String>,
    /// Where the target's and the plant's x, y are among their values (the distance).
    xy: [(usize, usize); 2],
    /// The communication point the loop has reached (the state units' outputs read).
    reached: Option<f64>,
}

/// Does an output of this FMU depend on an input within a communication point?
fn has_feedthrough(md: &ModelDescription) -> bool {
    md.variables.iter().any(|v| v.causality == Causality::Output && v.depends_on_inputs)
}

/// The checks of fmu-build's system files, before anything is instantiated: a hull's name map
/// ([`wiring::check_hull`]) and each connection from an output to an input of its type
/// ([`crate::system::Loop::wires`]).
fn check_wiring<F: Instantiate>(fmus: &[F; 3], setup: &Setup, labels: &[String; 3]) -> Result<(), String> {
    let ports = fmus.each_ref().map(|f| {
        f.description().variables.iter().map(|v| wiring::Port { name: v.name.clone(), ty: v.ty, causality: v.causality }).collect::<Vec<_>>()
    });
    let bound: [Bound; 3] = std::array::from_fn(|i| Bound {
        name: &labels[i],
        ports: &ports[i],
        names: if i == PLANT { &setup.plant_names } else { &[] },
    });
    wiring::check_hull(&setup.lp, &bound[PLANT])?;
    setup.lp.wires(&bound).map(|_| ())
}

impl<S: Slave> ClosedLoop<S> {
    /// Instantiates the three units from `fmus` ([`ROLES`]' order) and initialises them (docs/closed-loop.md):
    /// instantiate, setup and enter on each; the overrides; the inputs of the units with direct
    /// feed-through from the others' initial outputs; exit on each.
    pub fn initialise<F: Instantiate<Slave = S>>(fmus: &[F; 3], setup: &Setup) -> Result<ClosedLoop<S>, String> {
        let lp = &setup.lp;
        let start = 0.0f64;
        let labels = ROLES.map(|role| match role {
            Role::Plant if !setup.plant_names.is_empty() => fmus[PLANT].description().model_name.clone(),
            _ => lp.unit(role).to_string(),
        });
        check_wiring(fmus, setup, &labels)?;
        let mut units: Vec<Unit<S>> = Vec::with_capacity(3);
        for (i, ((role, fmu), label)) in ROLES.iter().zip(fmus).zip(labels).enumerate() {
            let instance = fmu.instantiate(&format!("{label}#{i}")).map_err(|e| format!("{label}: fmi2Instantiate at t = {start} s: {e}"))?;
            let names = if *role == Role::Plant { setup.plant_names.clone() } else { Vec::new() };
            units.push(Unit { label, instance, t: start, initialized: false, names });
            let u = units.last_mut().ok_or("no unit")?;
            u.instance.setup_experiment(None, start, None).map_err(|e| u.fail("fmi2SetupExperiment", e))?;
            u.instance.enter_initialization_mode().map_err(|e| u.fail("fmi2EnterInitializationMode", e))?;
        }
        for (u, overrides) in units.iter_mut().zip(&setup.overrides) {
            u.set_start_values(overrides)?;
        }

        // What each unit records.
        let mut ctrl_outputs: Vec<String> = fmus[CONTROLLER]
            .description()
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == crate::fmu::VarType::Real)
            .map(|v| v.name.clone())
            .collect();
        for name in TAU {
            if !ctrl_outputs.iter().any(|n| n == name) {
                return Err(format!("{} has no output {name:?} (outputs: {ctrl_outputs:?})", lp.unit(Role::Controller)));
            }
        }
        ctrl_outputs.retain(|n| !TAU.contains(&n.as_str()));
        ctrl_outputs.splice(0..0, TAU.map(String::from));
        let mut plant_outputs: Vec<String> = PLANT_OUTPUTS.iter().filter(|n| units[PLANT].has(n)).map(|s| s.to_string()).collect();
        // With Setup::only, the columns not asked for are neither recorded nor read (unless the loop feeds on them).
        let kept = |column: &str| setup.only.as_ref().is_none_or(|only| only.iter().any(|n| n == column));
        let target: Vec<(&str, &str)> = TARGET_OUTPUTS.into_iter().zip(TARGET_COLUMNS).filter(|(_, column)| kept(column)).collect();
        plant_outputs.retain(|n| kept(n));
        ctrl_outputs.retain(|n| kept(n));
        let recorded: [Vec<String>; 3] = [target.iter().map(|(output, _)| output.to_string()).collect(), plant_outputs, ctrl_outputs];
        let mut columns: Vec<String> = vec!["time".into()];
        columns.extend(target.iter().map(|(_, column)| column.to_string()));
        columns.extend(recorded[PLANT].iter().cloned());
        columns.extend(recorded[CONTROLLER].iter().cloned());

        // What each unit reads: its recorded outputs, then the loop's sources not among them.
        let mut read_names = recorded.clone();
        for c in &lp.connections {
            let list = &mut read_names[c.from.0 as usize];
            if !list.contains(&c.from.1) {
                list.push(c.from.1.clone());
            }
        }
        let mut ports = Vec::with_capacity(3);
        for (i, role) in ROLES.into_iter().enumerate() {
            let fed: Vec<_> = lp.feeding(role).collect();
            let sources = fed
                .iter()
                .map(|c| {
                    let from = c.from.0 as usize;
                    (from, read_names[from].iter().position(|n| *n == c.from.1).unwrap_or_default())
                })
                .collect();
            let input_names: Vec<&str> = fed.iter().map(|c| c.to.1.as_str()).collect();
            ports.push(Port {
                read_vrs: units[i].vrs(&read_names[i], None)?,
                values: vec![0.0; read_names[i].len()],
                recorded: recorded[i].len(),
                read_names: read_names[i].clone(),
                input_vrs: units[i].vrs(&input_names, Some(Causality::Input))?,
                inputs: vec![0.0; input_names.len()],
                sources,
                through: has_feedthrough(units[i].instance.description()),
            });
        }
        let at = |unit: usize, name: &str| read_names[unit].iter().position(|n| n == name).ok_or(format!("the loop reads no {name} of {}", units[unit].label));
        let xy = [(at(TARGET, "x")?, at(TARGET, "y")?), (at(PLANT, "x")?, at(PLANT, "y")?)];
        let mut lp = ClosedLoop { units, ports, start, h: setup.step, diverge_at: setup.diverge_at, profile: setup.profile, spent: [[Duration::ZERO; 2]; 3], columns, xy, reached: None };

        // The units with direct feed-through get their inputs from the others' initial outputs
        // (the controller's guidance starts on the target this way).
        lp.read_states()?;
        for i in 0..3 {
            if lp.ports[i].through {
                lp.feed(i)?;
            }
        }
        for u in lp.units.iter_mut() {
            u.instance.exit_initialization_mode().map_err(|e| u.fail("fmi2ExitInitializationMode", e))?;
            u.initialized = true;
        }
        Ok(lp)
    }

    /// The outputs of the units without direct feed-through (states at this point).
    fn read_states(&mut self) -> Result<(), String> {
        let ClosedLoop { units, ports, profile, spent, .. } = self;
        for (i, (u, p)) in units.iter_mut().zip(ports.iter_mut()).enumerate() {
            if !p.through {
                timed!(*profile, spent, i, 0, u.read(&p.read_vrs, &p.read_names, &mut p.values))?;
            }
        }
        Ok(())
    }

    /// Unit `i`'s inputs from its sources' values.
    fn feed(&mut self, i: usize) -> Result<(), String> {
        for j in 0..self.ports[i].sources.len() {
            let (from, at) = self.ports[i].sources[j];
            self.ports[i].inputs[j] = self.ports[from].values[at];
        }
        let ClosedLoop { units, ports, profile, spent, .. } = self;
        timed!(*profile, spent, i, 0, units[i].write(&ports[i].input_vrs, &ports[i].inputs))
    }

    /// The names of a row's values.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Steps 1-5 at t_k: the state units' outputs read, each unit with direct feed-through
    /// given its inputs and read (the controller's law on the measurements of t_k), the others
    /// given theirs (the plant's tau); `row` gets t_k and every value recorded, in
    /// [`ClosedLoop::columns`]' order.
    pub fn exchange(&mut self, k: usize, row: &mut [f64]) -> Result<(), String> {
        if row.len() != self.columns.len() {
            return Err(format!("a row holds {} values, not {}", self.columns.len(), row.len()));
        }
        let t = self.start + k as f64 * self.h;
        self.read_states()?;
        self.reached = Some(t);
        if let Some(d_max) = self.diverge_at {
            let [(tx, ty), (px, py)] = self.xy;
            let (target, plant) = (&self.ports[TARGET].values, &self.ports[PLANT].values);
            let d = (plant[px] - target[tx]).hypot(plant[py] - target[ty]);
            if !(d <= d_max) {
                return Err(format!("the UUV-submarine distance {d} m exceeds --diverge-at {d_max} m at t = {t} s"));
            }
        }
        for i in 0..3 {
            if self.ports[i].through {
                self.feed(i)?;
                let ClosedLoop { units, ports, profile, spent, .. } = self;
                let p = &mut ports[i];
                timed!(*profile, spent, i, 0, units[i].read(&p.read_vrs, &p.read_names, &mut p.values))?;
            }
        }
        for i in 0..3 {
            if !self.ports[i].through {
                self.feed(i)?;
            }
        }
        row[0] = t;
        let mut at = 1;
        for p in &self.ports {
            row[at..at + p.recorded].copy_from_slice(&p.values[..p.recorded]);
            at += p.recorded;
        }
        Ok(())
    }

    /// Step 6 at t_k: `fmi2DoStep(t_k, h)` on the three, in order.
    pub fn step(&mut self, k: usize) -> Result<(), String> {
        let (t, h) = (self.start + k as f64 * self.h, self.h);
        for (i, u) in self.units.iter_mut().enumerate() {
            u.t = t;
            timed!(self.profile, self.spent, i, 1, u.instance.do_step(t, h)).map_err(|e| u.fail(&format!("fmi2DoStep({t}, {h})"), e))?;
        }
        for u in self.units.iter_mut() {
            u.t = self.start + (k + 1) as f64 * h;
        }
        Ok(())
    }

    /// Unit `i`'s fed inputs as the last exchange set them, in the loop's order of its connections.
    pub fn inputs(&self, i: usize) -> &[f64] {
        &self.ports[i].inputs
    }

    /// With [`Setup::profile`], the time in each unit's calls so far: [unit][get/set, doStep].
    pub fn spent(&self) -> Option<[[Duration; 2]; 3]> {
        self.profile.then_some(self.spent)
    }

    /// The last communication point whose state units' outputs were read.
    pub fn reached(&self) -> Option<f64> {
        self.reached
    }

    /// Unit `i`'s instance ([`ROLES`]' order).
    pub fn instance(&mut self, i: usize) -> Option<&mut S> {
        self.units.get_mut(i).map(|u| &mut u.instance)
    }

    /// Each unit's label (its model, or a hull's own name).
    pub fn labels(&self) -> Vec<&str> {
        self.units.iter().map(|u| u.label.as_str()).collect()
    }

    /// Terminates and frees every unit, in order; returns what they logged, each message
    /// prefixed with its model.
    pub fn finish(self) -> Vec<String> {
        let mut warnings = Vec::new();
        for mut u in self.units {
            u.close();
            warnings.extend(u.instance.take_log().into_iter().map(|m| format!("{}: {m}", u.label)));
        }
        warnings
    }
}

/// What a run gives: the rows, their column names, the loop's wall time and per-FMU call times.
pub struct Run {
    pub columns: Vec<String>,
    /// Row after row, each of `columns.len()` values; none when a [`Sink`] took them.
    pub rows: Vec<f64>,
    pub n_steps: usize,
    /// The loop alone, k = 0..N, without loading and initialisation.
    pub loop_time: Duration,
    /// With [`Setup::profile`]: the time in each FMU's get/set and doStep calls.
    pub spent: Option<[[Duration; 2]; 3]>,
    /// What the FMUs logged, each message prefixed with its model.
    pub warnings: Vec<String>,
    /// The time and message of a failure after initialisation; the rows are then not kept.
    pub diverged: Option<(f64, String)>,
}

impl Run {
    /// The index of the column called `name`.
    pub fn column(&self, name: &str) -> Result<usize, String> {
        self.columns.iter().position(|n| n == name).ok_or_else(|| format!("no column {name}"))
    }

    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.rows.chunks_exact(self.columns.len())
    }

    /// The rows as CSV ([`super::csv`]).
    pub fn write_csv(&self, path: &Path) -> Result<(), String> {
        let mut csv = super::csv::CsvFile::create(path)?;
        csv.columns(&self.columns);
        for row in self.rows() {
            csv.row(row);
        }
        csv.commit()
    }
}

/// The FMUs a process has loaded, each archive once (extracted and opened on first use): the
/// runs of a batch share them, each on fresh instances.
#[derive(Default)]
pub struct Fmus {
    loaded: Vec<(PathBuf, Fmu)>,
}

impl Fmus {
    /// The FMU of each unit, in [`ROLES`]' order, loaded if it is not yet.
    pub fn get(&mut self, paths: &[PathBuf; 3]) -> Result<[Fmu; 3], String> {
        let mut get = |i: usize| {
            let path = &paths[i];
            if let Some((_, fmu)) = self.loaded.iter().find(|(p, _)| p == path) {
                return Ok(fmu.clone());
            }
            if !path.is_file() {
                return Err(format!("{} is missing: run `cargo run --release -p fmu-build` first (or give --dist)", path.display()));
            }
            let fmu = Fmu::load(path).map_err(|e| e.to_string())?;
            self.loaded.push((path.clone(), fmu.clone()));
            Ok(fmu)
        };
        Ok([get(TARGET)?, get(PLANT)?, get(CONTROLLER)?])
    }
}

/// Loads the FMU of each unit, in [`ROLES`]' order.
pub fn load(paths: &[PathBuf; 3]) -> Result<[Fmu; 3], String> {
    Fmus::default().get(paths)
}

/// What a run does with its rows as the loop records them.
pub enum Record<'a> {
    /// Keeps every row ([`Run::rows`]), in this buffer of an earlier run, reused: every value
    /// is written before it is read.
    Rows(Vec<f64>),
    /// Hands each row to the sink as it comes and keeps none ([`super::metrics::Measure`]): a
    /// run that only reports what it measured writes and reads no 30000-row buffer.
    Each(&'a mut dyn Sink),
}

/// Takes a run's rows one by one, in order.
pub trait Sink {
    /// The names of a row's values ([`ClosedLoop::columns`]), before the first row.
    fn columns(&mut self, columns: &[String]) -> Result<(), String>;
    fn row(&mut self, row: &[f64]);
}

/// The closed loop of the FMUs at `paths` ([`Setup::fmu_paths`]) over N = `n_steps` steps of
/// `setup.step` from t = 0, every row recorded. A failure after initialisation ends the run as
/// [`Run::diverged`]; one before it is an error.
pub fn run(paths: &[PathBuf; 3], n_steps: usize, setup: &Setup) -> Result<Run, String> {
    run_on(&load(paths)?, n_steps, setup, Record::Rows(Vec::new()))
}

/// [`run`] on fresh instances of `fmus`, its rows kept or handed on as `record` says.
pub fn run_on<F: Instantiate>(fmus: &[F; 3], n_steps: usize, setup: &Setup, record: Record) -> Result<Run, String> {
    let mut lp = ClosedLoop::initialise(fmus, setup)?;
    let columns = lp.columns().to_vec();
    let width = columns.len();
    let (mut rows, mut sink) = match record {
        Record::Rows(mut rows) => {
            let len = n_steps.checked_add(1).and_then(|n| n.checked_mul(width));
            let len = len.filter(|&len| rows.try_reserve_exact(len.saturating_sub(rows.len())).is_ok());
            let len = len.ok_or_else(|| format!("{} rows of {width} values: more than this process can hold", n_steps as f64 + 1.0))?;
            rows.resize(len, 0.0);
            (rows, None)
        }
        Record::Each(sink) => {
            sink.columns(&columns)?;
            (vec![0.0; width], Some(sink))
        }
    };
    let clock = Instant::now();
    let result = (|| {
        for k in 0..=n_steps {
            let at = if sink.is_some() { 0 } else { k * width };
            let row = &mut rows[at..at + width];
            lp.exchange(k, row)?;
            if let Some(sink) = sink.as_mut() {
                sink.row(row);
            }
            if k == n_steps {
                break;
            }
            lp.step(k)?;
        }
        Ok::<(), String>(())
    })();
    let loop_time = clock.elapsed();
    let (reached, spent) = (lp.reached(), lp.spent());
    let warnings = lp.finish();
    if sink.is_some() {
        rows = Vec::new();
    }
    match result {
        Ok(()) => Ok(Run { columns, rows, n_steps, loop_time, spent, warnings, diverged: None }),
        Err(message) => match reached {
            Some(t) => Ok(Run { columns, rows: Vec::new(), n_steps, loop_time: Duration::ZERO, spent: None, warnings, diverged: Some((t, message)) }),
            None => Err(message),
        },
    }
}
