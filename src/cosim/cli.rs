//! The Rust master's command line (examples/cosim.rs): its options ([`Options::parse`]) and what
//! one run prints ([`run`]), the same for a run on its own and for each run of a batch
//! ([`super::batch`]).

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use super::csv::CsvFile;
use super::master::{self, Fmus, Record, Run, Setup, Sink};
use super::metrics::{self, Diverged, DistanceSummary, Measure, Settings};
use crate::grid::{self, MAX_STEPS};
use crate::message::one_line;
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
    /// The number of steps of `setup.step` to `stop` ([`grid::steps`]).
    pub n_steps: usize,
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
            n_steps: 0,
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
                "--diverge-at" => diverge_at = Some(positive("--diverge-at", number("--diverge-at", value("--diverge-at")?)?)?),
                "--rms-window" => {
                    let text = value("--rms-window")?;
                    let (a, b) = text.split_once(',').ok_or_else(|| format!("--rms-window {text:?}: expected A,B (s)"))?;
                    rms_window = (number("--rms-window", a.to_string())?, number("--rms-window", b.to_string())?);
                    if !(rms_window.0.is_finite() && rms_window.1.is_finite()) {
                        return Err(format!("--rms-window {text:?}: A and B must be finite"));
                    }
                    if !(rms_window.0 <= rms_window.1) {
                        return Err(format!("--rms-window {text:?}: A must not exceed B"));
                    }
                }
                "--tau-r-limit" => tau_r_limit = Some(positive("--tau-r-limit", number("--tau-r-limit", value("--tau-r-limit")?)?)?),
                "--envelope-bin" => envelope_bin = positive("--envelope-bin", number("--envelope-bin", value("--envelope-bin")?)?)?,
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
                    // At the last comma: a time never holds one, a column's name may.
                    let (col, after) = text.rsplit_once(',').filter(|(c, _)| !c.is_empty()).ok_or_else(|| format!("--max-abs-after {text:?}: expected COL,T (e.g. r,30)"))?;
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
        o.n_steps = grid::steps(o.stop, o.setup.step)?;
        if let Some(m) = &o.metrics {
            o.check_metrics(m)?;
        }
        (o.setup.profile, o.setup.diverge_at) = (profile, diverge_at);
        o.setup.only = o.measured_only().map(Settings::columns);
        if !connect.is_empty() && o.plant.is_none() {
            return Err("--connect names the variables of a --plant of one's own".into());
        }
        for pair in connect {
            o.setup.plant_names.push(crate::wiring::connect(&pair)?);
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

/// `x` of option `name` if it is finite and positive.
fn positive(name: &str, x: f64) -> Result<f64, String> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{name} {x:?}: must be finite and positive"))
    }
}

impl Options {
    /// The options of `--metrics` against the grid: an envelope of at most [`MAX_STEPS`] bins,
    /// the times of `--max-abs-after` within the run. (A window without a communication point
    /// is an error only for a run that completes: one that diverges before it is a verdict.)
    fn check_metrics(&self, m: &Settings) -> Result<(), String> {
        let bin = m.envelope_bin;
        if !((self.stop / bin).ceil() <= MAX_STEPS as f64) {
            return Err(format!("--envelope-bin {bin:?}: {:?} s in bins of {bin:?} s is more than the {MAX_STEPS} bins an envelope may have", self.stop));
        }
        for (col, after) in &m.max_abs_after {
            if !(*after >= 0.0 && *after <= self.stop) {
                return Err(format!("--max-abs-after {col},{after:?}: T must be within the run, 0 to {:?} s", self.stop));
            }
        }
        Ok(())
    }

    /// `--metrics` without `--csv`: the run needs no row but for its metrics, which it then
    /// takes as the rows come, recording and reading only what they use ([`Setup::only`]).
    pub fn measured_only(&self) -> Option<&Settings> {
        self.metrics.as_ref().filter(|_| self.csv.is_none())
    }
}

/// The line a run without `--metrics` prints: the loop's wall time, the final distance and its
/// RMS over 100-300 s (or that the window holds no communication point, of which `--metrics`
/// makes an error); with `--profile`, a second line with the time in each FMU's calls.
fn summary(run: &Run, o: &Options, distance: &DistanceSummary) -> Result<String, String> {
    let (final_d, rms) = distance.finish();
    let final_d = final_d.ok_or("the run recorded no row")?;
    let (a, b) = SUMMARY_WINDOW;
    let rms = match rms {
        Some(rms) => format!(" {rms:.4} m"),
        None => ": none, the window holds no communication point".to_string(),
    };
    let wall = run.loop_time.as_secs_f64();
    let mut line = format!(
        "cosim: {} s at h = {} s, {} steps in {:.1} ms wall (loop only): {:.0} steps/s, {:.0}x real time; \
         final distance {:.4} m, RMS distance {a}-{b} s{rms}",
        o.stop,
        o.setup.step,
        run.n_steps,
        wall * 1e3,
        run.n_steps as f64 / wall,
        o.stop / wall,
        final_d,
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

/// What a run does with each row as the loop records it, keeping none: its CSV, its metrics,
/// or the figures of its summary line.
struct Taken {
    csv: Option<CsvFile>,
    measure: Option<Measure>,
    summary: Option<DistanceSummary>,
}

impl Sink for Taken {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        if let Some(csv) = self.csv.as_mut() {
            csv.columns(columns);
        }
        if let Some(measure) = self.measure.as_mut() {
            measure.columns(columns)?;
        }
        if let Some(summary) = self.summary.as_mut() {
            summary.columns(columns)?;
        }
        Ok(())
    }

    fn row(&mut self, row: &[f64]) {
        if let Some(csv) = self.csv.as_mut() {
            csv.row(row);
        }
        if let Some(measure) = self.measure.as_mut() {
            measure.row(row);
        }
        if let Some(summary) = self.summary.as_mut() {
            summary.row(row);
        }
    }
}

/// One run of `o` on the FMUs of `fmus` (each loaded on first use); what it prints on standard
/// output: the `--metrics` JSON line or the summary. It keeps no row: each goes to its CSV, its
/// metrics or its summary as the loop records it, and without `--csv` a `--metrics` run reads
/// only what they use ([`Options::measured_only`]). What it says besides (the FMUs and
/// overrides, the FMUs' log) goes to `log`, each line after `prefix`. An error is the message a
/// run on its own exits with.
pub fn run(o: &Options, fmus: &mut Fmus, log: &mut dyn Write, prefix: &str) -> Result<String, String> {
    let paths = o.setup.fmu_paths(&o.dist, o.plant.as_deref());
    if !o.quiet {
        for ((role, path), overrides) in ROLES.iter().zip(&paths).zip(&o.setup.overrides) {
            let set: Vec<String> = overrides.iter().map(|(n, v)| format!("{n}={v}")).collect();
            let set = if set.is_empty() { "defaults".into() } else { set.join(" ") };
            let _ = writeln!(log, "{prefix}{}", one_line(&format!("{} {}: {set}", role.name(), path.display())));
        }
    }
    let loaded = fmus.get(&paths)?;
    let mut taken = Taken {
        csv: o.csv.as_deref().map(CsvFile::create).transpose()?,
        measure: o.metrics.as_ref().map(Measure::new),
        summary: o.metrics.is_none().then(|| DistanceSummary::new(SUMMARY_WINDOW)),
    };
    let run = master::run_on(&loaded, o.n_steps, &o.setup, Record::Each(&mut taken))?;
    // Without --metrics, a failure in the loop is an error like any other.
    if let (None, Some((_, message))) = (&o.metrics, &run.diverged) {
        return Err(message.clone());
    }
    if !o.quiet {
        for w in &run.warnings {
            let _ = writeln!(log, "{prefix}{}", one_line(w));
        }
    }
    // A diverged run leaves no CSV.
    if let Some(csv) = taken.csv.take().filter(|_| run.diverged.is_none()) {
        csv.commit()?;
    }
    match (taken.measure, &run.diverged, &taken.summary) {
        (Some(_), Some((t, reason)), _) => metrics::json_line(&Diverged { diverged: true, t: *t, reason: reason.clone() }),
        (Some(measure), None, _) => metrics::json_line(&measure.finish(run.loop_time)?),
        (None, _, Some(distance)) => summary(&run, o, distance),
        (None, _, None) => Err("a run without --metrics has its summary".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(a: &[&str]) -> Result<Options, String> {
        let d = Declaration::repository().expect("examples/scenarios.json");
        Options::parse(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>(), &d, PathBuf::from("dist"))
    }

    #[test]
    fn every_numeric_option_is_finite_and_in_range() {
        let too_many = |stop: &str, step: &str| format!("stop time {stop} s at step {step} s: more than the 10000000 steps a run may have");
        let refused: [(&[&str], String); 20] = [
            (&["--stop", "1e308"], too_many("1e308", "0.01")),
            (&["--stop", "1e15"], too_many("1000000000000000.0", "0.01")),
            (&["--stop", "1e7"], too_many("10000000.0", "0.01")),
            (&["--metrics", "--stop", "1e300", "--step", "1"], too_many("1e300", "1.0")),
            (&["--step", "1e-300"], too_many("300.0", "1e-300")),
            (&["--step", "0"], "step 0.0 s: must be finite and positive".into()),
            (&["--step", "-0.01"], "step -0.01 s: must be finite and positive".into()),
            (&["--step", "NaN"], "step NaN s: must be finite and positive".into()),
            (&["--stop", "inf"], "stop time inf s: must be finite and positive".into()),
            (&["--stop", "1.005"], "stop time 1.005 s: not a whole multiple of the step 0.01 s".into()),
            (&["--scenario", "paper", "--step", "0.007"], "stop time 300.0 s: not a whole multiple of the step 0.007 s".into()),
            (&["--diverge-at", "NaN"], "--diverge-at NaN: must be finite and positive".into()),
            (&["--diverge-at", "0"], "--diverge-at 0.0: must be finite and positive".into()),
            (&["--metrics", "--tau-r-limit", "inf"], "--tau-r-limit inf: must be finite and positive".into()),
            (&["--metrics", "--envelope-bin", "nan"], "--envelope-bin NaN: must be finite and positive".into()),
            (
                &["--metrics", "--envelope-bin", "1e-300"],
                "--envelope-bin 1e-300: 300.0 s in bins of 1e-300 s is more than the 10000000 bins an envelope may have".into(),
            ),
            (&["--metrics", "--rms-window", "NaN,300"], "--rms-window \"NaN,300\": A and B must be finite".into()),
            (&["--metrics", "--rms-window", "0,inf"], "--rms-window \"0,inf\": A and B must be finite".into()),
            (&["--metrics", "--max-abs-after", "r,400"], "--max-abs-after r,400.0: T must be within the run, 0 to 300.0 s".into()),
            (&["--metrics", "--max-abs-after", "r,NaN"], "--max-abs-after r,NaN: T must be within the run, 0 to 300.0 s".into()),
        ];
        for (args, message) in refused {
            assert_eq!(parse(args).err(), Some(message), "{args:?}");
        }
        assert_eq!(parse(&["--stop", "1e5"]).map(|o| o.n_steps), Ok(10_000_000), "the maximum is a run");
        assert_eq!(parse(&["--scenario", "practical_1ms"]).map(|o| o.n_steps), Ok(300_000));
        assert!(parse(&["--metrics", "--stop", "1", "--rms-window", "0,1", "--max-abs-after", "r,1", "--envelope-bin", "0.5"]).is_ok());
        assert!(parse(&["--stop", "1"]).is_ok(), "the summary says that its window is empty");
    }

    #[test]
    fn a_hull_name_is_split_at_the_last_equals_sign() {
        let o = parse(&["--plant", "hull.fmu", "--connect", "a=b=x", "--connect", "north=y"]).unwrap();
        assert_eq!(o.setup.plant_names, [("x", "a=b"), ("y", "north")].map(|(a, b)| (a.to_string(), b.to_string())));
        for bad in ["north=", "=x", "north", "a=b="] {
            assert_eq!(parse(&["--plant", "hull.fmu", "--connect", bad]).err(), Some(format!("--connect {bad:?}: expected THEIRS=OURS (e.g. north=x)")));
        }
    }

    #[test]
    fn metrics_alone_record_only_what_they_read() {
        let parse = |a: &[&str]| parse(a).unwrap();
        let o = parse(&["--scenario", "practical", "--metrics", "--rms-distance", "x_t,y_t", "--max-abs-after", "r,30"]);
        assert_eq!(o.setup.only, Some(["x", "y", "x_r", "y_r", "tau_u", "tau_r", "x_t", "y_t", "r"].map(String::from).to_vec()));
        assert_eq!(parse(&["--metrics", "--csv", "out/a.csv"]).setup.only, None, "a CSV has every column");
        assert_eq!(parse(&["--scenario", "paper"]).setup.only, None, "the summary");
    }
}
