//! A closed loop of examples/scenarios.json (the paper's by default: MotherSubmarine ->
//! UuvController -> UuvPlant) with a Rust master: the command line of `uuv_fmi::cosim`, which
//! loads the packaged FMUs with `uuv_fmi::importer` and runs exactly uuv_loop's master algorithm
//! (docs/closed-loop.md): the same calls in the same order, the same start-value handling, the
//! grid t_k = start + k h. So both masters give the same numbers, to the bit.
//!
//! ```text
//! cargo run --release --example cosim -- [--scenario NAME] [--loop NAME] [--set UNIT.NAME=VALUE]...
//!     [--plant PATH [--connect THEIRS=OURS]...] [--stop 300] [--step H] [--dist DIR] [--csv PATH]
//!     [--quiet] [--profile] [--metrics] [--diverge-at D] [--rms-window A,B] [--tau-r-limit X]
//!     [--envelope-bin S] [--rms-distance XCOL,YCOL]... [--max-abs-after COL,T]... [--batch FILE|-]
//! ```
//!
//! `--scenario NAME` takes a scenario of examples/scenarios.json: its loop, its step and its
//! start values; `--loop NAME` another of the file's loops (`follow_fixes`: UuvFollowController
//! fed from MotherSubmarine's acoustic fixes). Without either, the `paper` loop with every FMU at
//! its defaults. UNIT is `target`, `plant` or `controller`; the value's type is the variable's
//! declared one (Real, Integer, Boolean `true`/`false`); a `--set` of a name the scenario sets
//! replaces its value in place, as a Python dict update would. `--plant PATH` puts a hull FMU
//! of one's own in UuvPlant's place; each `--connect THEIRS=OURS` names one of its variables
//! that the loop knows as UuvPlant's OURS (`--connect north=x --connect surgeForce=tau_u`), split
//! at its last `=`, the map and the wiring checked as fmu-build checks them;
//! docs/using-your-own-hull.md.
//!
//! The grid: `--stop` and `--step` (default: the scenario's) finite and positive, the stop time a
//! whole multiple of the step, at most 10^7 steps (`uuv_fmi::grid`, the rule of every master,
//! docs/closed-loop.md, "A run's grid"); every other number of the command line finite and in
//! range, checked before the run.
//!
//! At the end: one line with the wall time of the loop alone (k = 0..N, without loading and
//! initialisation), steps per second, the real-time factor, the final UUV-submarine distance
//! and its RMS over 100-300 s (or that the window holds no communication point). `--profile` adds the time spent in each FMU's calls (fmi2DoStep, and
//! get/set: the controller's fmi2GetReal evaluates its law, which has direct feed-through).
//! Errors: a message naming the FMU, the call and the time, exit code 1.
//!
//! `--metrics` (for examples/robustness.py, whose workers should not parse 30000-row CSVs)
//! prints one JSON line instead of that summary: the RMS of the UUV-submarine distance over
//! `--rms-window` (default 100,300 s), its final and largest value, max |tau_u| and |tau_r|
//! over the run and after 5 s, the fraction of the samples after 30 s with |tau_r| >=
//! `--tau-r-limit` (if given), and the envelope: per bin of `--envelope-bin` s (default 1) the
//! largest |tau_u|, |tau_r| and distance. On request it adds `"rms_distance"`: for each
//! `--rms-distance XCOL,YCOL`, under the key "XCOL,YCOL", the RMS over the same window of the
//! distance from the point of those two columns to the submarine (`x_t,y_t`: the follower's
//! estimate of it), and `"max_abs_after"`: for each `--max-abs-after COL,T`, under "COL,T" with T
//! in its shortest form, the largest |COL| at or after T s (`r,30`: the vehicle's yaw rate after
//! 30 s); a column the run does not record is an error. A run that fails after initialisation (fmi2Discard or
//! fmi2Error from a doStep, a non-finite value, or with `--diverge-at D` a distance above D m)
//! is then a result, `{"diverged": true, "t": .., "reason": ..}` with exit code 0, never
//! numbers; errors before the loop still exit with code 1. No run keeps its rows (the CSV is
//! written as they come, its header quoted as RFC 4180 has it); without `--csv` a `--metrics` run
//! reads only the outputs its metrics use and the loop feeds on: the same line, for less.
//!
//! `--batch FILE|-` (for examples/robustness.py: many draws per process) runs one run per line
//! of FILE, or of standard input for `-`: each line a JSON list of the arguments that run adds to
//! the rest of the command line (`["--set", "plant.m=201.5"]`). The FMUs are loaded once and
//! instantiated afresh for every run; each run prints the line it prints on its own, in order,
//! to the bit. A run that fails prints `{"failed":true,"run":N,"error":"..."}` in its place (N
//! its line, from 1) and the message on standard error; the others still run, and the exit code
//! is then 1 (`uuv_fmi::cosim::batch`).

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use uuv_fmi::cosim::cli::{self, Options, USAGE};
use uuv_fmi::cosim::{batch, master::Fmus};
use uuv_fmi::system::Declaration;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let result = Declaration::read(root).and_then(|declaration| {
        let options = |a: &[String]| Options::parse(a, &declaration, root.join("dist"));
        let o = options(&args)?;
        let (mut out, mut log) = (std::io::stdout().lock(), std::io::stderr());
        match &o.batch {
            Some(source) => batch::run(&args, options, batch::open(source)?, &mut out, &mut log).map(|failed| failed == 0),
            None => {
                let line = cli::run(&o, &mut Fmus::default(), &mut log, "cosim: ")?;
                writeln!(out, "{line}").map_err(|e| format!("standard output: {e}"))?;
                Ok(true)
            }
        }
    });
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(message) => {
            eprintln!("cosim: {}", uuv_fmi::message::one_line(&message));
            ExitCode::FAILURE
        }
    }
}
