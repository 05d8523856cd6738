//! The Rust master's command line (examples/cosim.rs): its options ([`Options::parse`]) and what
//! one run prints ([`run`]), the same for a run on its own and for each run of a batch
//! ([`super::batch`]).

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use super::master::{self, Fmus, Record, Run, Setup};
use super::metrics::{self, Diverged, Measure, Settings};
use crate::system::{Declaration, ROLES};

pub const USAGE: &str = "usage: cosim [--scenario NAME] [--loop NAME] [--set target|plant|controller.NAME=VALUE]... \
[--plant PATH [--connect THEIRS=OURS]...] [--stop S] [--step H] [--dist DIR] [--csv PATH] [--quiet] [--profile] [--metrics] \
[--diverge-at D] [--rms-window A,B] [--tau-r-limit X] [--envelope-bin S] [--rms-distance XCOL,YCOL]... [--max-abs-after COL,T]... \
[--batch FILE|-]";

/// The summary line's RMS window (s).
const SUMMARY_WINDOW: (f64, f64) = (100.0, 300.0);

/// One run's options.
pub struct Options {
    pub dist: PathBuf,
    /// A plant FMU of one's own, in UuvPlant's place.
    pub plant: Option<PathBuf>,
    pub stop: f64,
    pub setup: Setup,
    pub csv: Option<PathBuf>,
    pub quiet: bool,
    pub metrics: Option<Settings>,
    /// `--batch FILE|-`: many runs, one per line of FILE (or standard input), on top of these
    /// options ([`super::batch`]).
    pub batch: Option<String>,
}

impl Options {
    /// The options of `args` (the command line without the program's name), on the loops and
    /// scenarios of `declaration`, the FMUs in `dist` unless `--dist` says otherwise.
    pub fn parse(args: &[String], declaration: &Declaration, dist: PathBuf) -> Result<Options, String> {
        let mut o = Options {
            dist,
            plant: None,
            stop: 300.0,
            setup: Setup::new(0.01, declaration.loops.get("paper").cloned().ok_or("examples/scenarios.json has no loop paper")?),
            csv: None,
            quiet: false,
            metrics: None,
            batch: None,
        };
        let (mut scenario, mut loop_name, mut step, mut stop) = (None, None, None, None);
        let (mut profile, mut diverge_at) = (false, None);
        let mut metrics = false;
        let mut connect = Vec::new();
        let (mut rms_window, mut tau_r_limit, mut envelope_bin) = ((100.0, 300.0), None, 1.0);
        let (mut rms_distances, mut max_abs_after) = (Vec::new(), Vec::new());
        let mut sets = Vec::new();
        let mut it = args.iter();
        while let Some(arg) = it.next() {
            let (flag, inline) = match arg.split_once('=') {
                Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
                _ => (arg.as_str(), None),
            };
            let mut value = |name: &str| inline.clone().or_else(|| it.next().cloned()).ok_or_else(|| format!("{name} needs a value"));
            let number = |name: &str, text: String| text.parse::<f64>().map_err(|_| format!("{name}: {text:?} is not a number"));
            match flag {
                "--dist" => o.dist = PathBuf::from(value("--dist")?),
                "--stop" => stop = Some(number("--stop", value("--stop")?)?),
                "--step" => step = Some(number("--step", value("--step")?)?),
                "--csv" => o.csv = Some(PathBuf::from(value("--csv")?)),
                "--set" => sets.push(value("--set")?),
                "--scenario" => scenario = Some(value("--scenario")?),
                "--loop" => loop_name = Some(value("--loop")?),
                "--plant" => o.plant = Some(PathBuf::from(value("--plant")?)),
                "--connect" => connect.push(value("--connect")?),
                "--quiet" => o.quiet = true,
                "--profile" => profile = true,
                "--metrics" => metrics = true,
                "--batch" => o.batch = Some(value("--batch")?),
                "--diverge-at" => diverge_at = Some(number("--diverge-at", value("--diverge-at")?)?),
                "--rms-window" => {
                    let text = value("--rms-window")?;
                    let (a, b) = text.split_once(',').ok_or_else(|| format!("--rms-window {text:?}: expected A,B (s)"))?;
                    rms_window = (number("--rms-window", a.to_string())?, number("--rms-window", b.to_string())?);
                    if !(rms_window.0 <= rms_window.1) {
                        return Err(format!("--rms-window {text:?}: A must not exceed B"));
                    }
                }
                "--tau-r-limit" => tau_r_limit = Some(number("--tau-r-limit", value("--tau-r-limit")?)?),
                "--envelope-bin" => {
                    envelope_bin = number("--envelope-bin", value("--envelope-bin")?)?;
                    if !(envelope_bin > 0.0 && envelope_bin.is_finite()) {
                        return Err(format!("--envelope-bin {envelope_bin}: must be positive"));
                    }
                }
                "--rms-distance" => {
                    let text = value("--rms-distance")?;
                    let (x, y) = text
                        .split_once(',')
                        .filter(|(x, y)| !x.is_empty() && !y.is_empty())
                        .ok_or_else(|| format!("--rms-distance {text:?}: expected XCOL,YCOL (e.g. x_t,y_t)"))?;
                    rms_distances.push((x.to_string(), y.to_string()));
                }
                "--max-abs-after" => {
                    let text = value("--max-abs-after")?;
                    let (col, after) = text.split_once(',').filter(|(c, _)| !c.is_empty()).ok_or_else(|| format!("--max-abs-after {text:?}: expected COL,T (e.g. r,30)"))?;
                    max_abs_after.push((col.to_string(), number("--max-abs-after", after.to_string())?));
                }
                other => return Err(format!("unknown option {other:?}\n{USAGE}")),
            }
        }
        if metrics {
            o.metrics = Some(Settings { rms_distances, max_abs_after, ..Settings::new(rms_window, tau_r_limit, envelope_bin) });
        }
        if let Some(name) = &scenario {
            o.setup = Setup::scenario(declaration, name)?;
            o.stop = declaration.scenario(name)?.stop_time;
        }
        if let Some(s) = stop {
            o.stop = s;
        }
        if let Some(name) = &loop_name {
            o.setup.lp = declaration.loops.get(name).cloned().ok_or_else(|| format!("--loop {name:?}: examples/scenarios.json has no such loop"))?;
        }
        if let Some(h) = step {
            o.setup.step = h;
        }
        (o.setup.profile, o.setup.diverge_at) = (profile, diverge_at);
        o.setup.only = o.measured_only().map(Settings::columns);
        if !connect.is_empty() && o.plant.is_none() {
            return Err("--connect names the variables of a --plant of one's own".into());
        }
        for pair in connect {
            let (theirs, ours) = pair.split_once('=').filter(|(t, o)| !t.is_empty() && !o.is_empty()).ok_or_else(|| format!("--connect {pair:?}: expected THEIRS=OURS (e.g. north=x)"))?;
            o.setup.plant_names.push((ours.to_string(), theirs.to_string()));
        }
        for set in sets {
            let (target, v) = set.split_once('=').ok_or_else(|| format!("--set {set:?}: expected UNIT.NAME=VALUE"))?;
            let (unit, name) = target.split_once('.').ok_or_else(|| format!("--set {set:?}: expected UNIT.NAME=VALUE"))?;
            let unit = ROLES
                .iter()
                .position(|r| r.name() == unit)
                .ok_or_else(|| format!("--set {set:?}: the unit is one of target, plant, controller"))?;
            o.setup.set(unit, name, v)?;
        }
        Ok(o)
    }
}

impl Options {
    /// `--metrics` without `--csv`: the run needs no row but for its metrics, which it then
    /// takes as the rows come, recording and reading only what they use ([`Setup::only`]).
    pub fn measured_only(&self) -> Option<&Settings> {
        self.metrics.as_ref().filter(|_| self.csv.is_none())
    }
}

/// The line a run without `--metrics` prints: the loop's wall time, the final distance and its
/// RMS over 100-300 s; with `--profile`, a second line with the time in each FMU's calls.
fn summary(run: &Run, o: &Options) -> Result<String, String> {
    let (final_d, rms) = metrics::distance_summary(run, SUMMARY_WINDOW)?;
    let wall = run.loop_time.as_secs_f64();
    let mut line = format!(
        "cosim: {} s at h = {} s, {} steps in {:.1} ms wall (loop only): {:.0} steps/s, {:.0}x real time; \
         final distance {:.4} m, RMS distance 100-300 s {:.4} m",
        o.stop,
        o.setup.step,
        run.n_steps,
        wall * 1e3,
        run.n_steps as f64 / wall,
        o.stop / wall,
        final_d,
        rms
    );
    if let Some(spent) = run.spent {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let models = ROLES.map(|r| o.setup.lp.unit(r).to_string());
        let calls: Vec<String> =
            models.iter().zip(spent).map(|(m, [io, step])| format!("{m} {:.1} ms doStep + {:.1} ms get/set", ms(step), ms(io))).collect();
        let master = wall - spent.iter().flatten().map(Duration::as_secs_f64).sum::<f64>();
        line.push_str(&format!("\ncosim: in FMU calls: {}; the master itself (copies, recording, timers) {:.1} ms", calls.join(", "), master * 1e3));
    }
    Ok(line)
}

/// One run of `o` on the FMUs of `fmus` (each loaded on first use), its rows in `rows` (a
/// buffer a batch hands from run to run) unless only its `--metrics` are asked for
/// ([`Options::measured_only`]); what it prints on standard output: the `--metrics` JSON line
/// or the summary. What it says besides (the FMUs and overrides, the FMUs' log) goes
/// to `log`, each line after `prefix`. An error is the message a run on its own exits with.
pub fn run(o: &Options, fmus: &mut Fmus, rows: &mut Vec<f64>, log: &mut dyn Write, prefix: &str) -> Result<String, String> {
    let paths = o.setup.fmu_paths(&o.dist, o.plant.as_deref());
    if !o.quiet {
        for ((role, path), overrides) in ROLES.iter().zip(&paths).zip(&o.setup.overrides) {
            let set: Vec<String> = overrides.iter().map(|(n, v)| format!("{n}={v}")).collect();
            let _ = writeln!(log, "{prefix}{} {}: {}", role.name(), path.display(), if set.is_empty() { "defaults".into() } else { set.join(" ") });
        }
    }
    let n_steps = master::steps(o.stop, o.setup.step).ok_or_else(|| format!("--stop {} is not a positive multiple of --step {}", o.stop, o.setup.step))?;
    let mut streamed = o.measured_only().map(Measure::new);
    let record = match streamed.as_mut() {
        Some(measure) => Record::Each(measure),
        None => Record::Rows(std::mem::take(rows)),
    };
    let mut run = master::run_on(&fmus.get(&paths)?, n_steps, &o.setup, record)?;
    // Without --metrics, a failure in the loop is an error like any other.
    if let (None, Some((_, message))) = (&o.metrics, &run.diverged) {
        return Err(message.clone());
    }
    if !o.quiet {
        for w in &run.warnings {
            let _ = writeln!(log, "{prefix}{w}");
        }
    }
    if let Some(path) = o.csv.as_ref().filter(|_| run.diverged.is_none()) {
        run.write_csv(path)?;
    }
    let line = match (&o.metrics, &run.diverged) {
        (Some(_), Some((t, reason))) => metrics::json_line(&Diverged { diverged: true, t: *t, reason: reason.clone() })?,
        (Some(m), None) => metrics::json_line(&match streamed {
            Some(measure) => measure.finish(run.loop_time)?,
            None => metrics::measure(&run, m)?,
        })?,
        (None, _) => summary(&run, o)?,
    };
    if !run.rows.is_empty() {
        *rows = std::mem::take(&mut run.rows);
    }
    Ok(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_alone_record_only_what_they_read() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        let parse = |a: &[&str]| Options::parse(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>(), &d, PathBuf::from("dist")).unwrap();
        let o = parse(&["--scenario", "practical", "--metrics", "--rms-distance", "x_t,y_t", "--max-abs-after", "r,30"]);
        assert_eq!(o.setup.only, Some(["x", "y", "x_r", "y_r", "tau_u", "tau_r", "x_t", "y_t", "r"].map(String::from).to_vec()));
        assert_eq!(parse(&["--metrics", "--csv", "out/a.csv"]).setup.only, None, "a CSV has every column");
        assert_eq!(parse(&["--scenario", "paper"]).setup.only, None, "the summary");
    }
}
