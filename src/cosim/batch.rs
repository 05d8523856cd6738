//! Many runs in one process: `cosim [COMMON OPTIONS] --batch FILE|-`. Each line of FILE (or of
//! standard input) is one run, a JSON list of the arguments it adds to the common command line
//! (`["--set", "plant.m=201.5", "--set", "plant.X_u=77.1"]`; `[]` is the common run itself),
//! read as if they came after it: a run of the batch is the run of that whole command line,
//! and prints on standard output the very line such a run prints on its own, in the order of
//! the lines. The FMUs are loaded once, on first use (one extraction, one `dlopen` each), and
//! every run instantiates them afresh, so the runs are those of separate processes to the bit,
//! without a process start and three FMU loads each (for examples/robustness.py: about 20 ms
//! per run, against 40-75 ms for the loop itself).
//!
//! A run that fails (a bad option or value in its line, an error before the loop: what makes a
//! run on its own exit with code 1) prints `{"failed":true,"run":N,"error":"..."}` in its place,
//! N its line's number from 1, and the message on standard error; the batch goes on, and exits
//! with code 1 at the end. A common command line that is no run by itself, an unreadable FILE or
//! standard output closing stop the whole batch at once.

use std::io::{BufRead, Write};

use serde::Serialize;

use super::cli::{self, Options};
use super::master::Fmus;
use super::metrics;
use crate::message::one_line;

/// The line a failed run prints in its place.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Failed {
    /// Always true.
    pub failed: bool,
    /// The run's line, from 1.
    pub run: usize,
    pub error: String,
}

/// One line of a batch: the run's arguments.
pub fn parse_line(line: &str) -> Result<Vec<String>, String> {
    let args: Vec<String> = serde_json::from_str(line)
        .map_err(|e| format!("not a JSON list of strings (the run's arguments, e.g. [\"--set\", \"plant.m=200\"]): {e}"))?;
    if args.iter().any(|a| a == "--batch" || a.starts_with("--batch=")) {
        return Err("--batch in a line: a line holds one run's arguments".into());
    }
    Ok(args)
}

/// The runs of `input` on top of the common command line `args` (which holds the `--batch`
/// itself), each line's options given by `options(args + line)`; each run's line goes to `out`,
/// everything else to `log`. Returns the number of runs that failed.
pub fn run<I, P>(args: &[String], options: P, input: I, out: &mut dyn Write, log: &mut dyn Write) -> Result<usize, String>
where
    I: BufRead,
    P: Fn(&[String]) -> Result<Options, String>,
{
    let common = options(args).map_err(|e| format!("the common command line of the batch: {e}"))?;
    let source = common.batch.clone().unwrap_or_else(|| "-".into());
    if let Some(csv) = &common.csv {
        return Err(format!("--csv {} on the common command line of the batch: every run would write it; give each line its own", csv.display()));
    }
    let (mut fmus, mut failed, mut runs) = (Fmus::default(), 0, 0);
    for (i, line) in input.lines().enumerate() {
        runs += 1;
        let line = line.map_err(|e| format!("--batch {source}: line {}: {e}", i + 1))?;
        let prefix = format!("cosim: run {}: ", i + 1);
        let result = parse_line(&line).and_then(|extra| {
            let o = options(&[args, &extra[..]].concat())?;
            cli::run(&o, &mut fmus, log, &prefix)
        });
        let text = match result {
            Ok(text) => text,
            Err(error) => {
                failed += 1;
                let error = one_line(&error);
                let _ = writeln!(log, "{prefix}{error}");
                metrics::json_line(&Failed { failed: true, run: i + 1, error })?
            }
        };
        writeln!(out, "{text}").and_then(|()| out.flush()).map_err(|e| format!("standard output: {e}"))?;
    }
    if runs == 0 {
        return Err(format!("--batch {source}: no line, so no run"));
    }
    Ok(failed)
}

/// The lines of `--batch FILE|-`: the file, or standard input for `-`.
pub fn open(source: &str) -> Result<Box<dyn BufRead>, String> {
    if source == "-" {
        return Ok(Box::new(std::io::stdin().lock()));
    }
    let file = std::fs::File::open(source).map_err(|e| format!("--batch {source}: {e}"))?;
    Ok(Box::new(std::io::BufReader::new(file)))
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::system::Declaration;

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_line_is_a_json_list_of_the_runs_arguments() {
        assert_eq!(parse_line(r#"["--set", "plant.m=201.5", "--stop=10"]"#), Ok(args(&["--set", "plant.m=201.5", "--stop=10"])));
        assert_eq!(parse_line(" [] "), Ok(Vec::new()), "the common run itself");
        assert_eq!(parse_line(r#"["a \"quoted\" \u00e9"]"#), Ok(args(&["a \"quoted\" \u{e9}"])));
        for bad in ["", "--set plant.m=2", r#"["--set", 2]"#, r#"{"set": "plant.m=2"}"#, r#"["--stop", "1"] ["x"]"#, "[\"--stop\""] {
            assert!(parse_line(bad).is_err_and(|e| e.starts_with("not a JSON list of strings")), "{bad:?}");
        }
        for nested in [r#"["--batch", "-"]"#, r#"["--batch=runs.txt"]"#] {
            assert!(parse_line(nested).is_err_and(|e| e.contains("--batch in a line")), "{nested}");
        }
    }

    #[test]
    fn a_lines_arguments_come_after_the_common_ones() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        let parse = |a: &[String]| Options::parse(a, &d, PathBuf::from("dist"));
        let common = args(&["--scenario", "paper", "--set", "plant.m=200", "--stop", "30", "--batch", "-"]);
        let line = parse_line(r#"["--set", "plant.m=150", "--set", "plant.X_u=70", "--stop", "60"]"#).unwrap();
        let o = parse(&[&common[..], &line].concat()).unwrap();
        let whole = parse(&args(&["--scenario", "paper", "--set", "plant.m=150", "--stop", "60", "--set", "plant.X_u=70"])).unwrap();
        assert_eq!(o.setup.overrides, whole.setup.overrides, "a --set of the line replaces the common one in place");
        assert_eq!((o.stop, o.batch.as_deref()), (60.0, Some("-")));
    }

    #[test]
    fn a_failed_run_is_a_line_and_the_batch_goes_on() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        let parse = |a: &[String]| Options::parse(a, &d, PathBuf::from("/nonexistent"));
        let common = args(&["--quiet", "--metrics", "--stop", "1", "--batch", "-"]);
        let input = "[\"--stop\", \"x\"]\nnot json\n[\"--set\", \"rudder.x=1\"]\n[]\n[\"--stop\", \"1e308\"]\n[\"--diverge-at\", \"NaN\"]\n[]\n";
        let (mut out, mut log) = (Vec::new(), Vec::new());
        assert_eq!(run(&common, parse, input.as_bytes(), &mut out, &mut log), Ok(7));
        let out = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 7, "one line per run, in order: {out}");
        assert_eq!(lines[0], r#"{"failed":true,"run":1,"error":"--stop: \"x\" is not a number"}"#);
        assert!(lines[1].starts_with(r#"{"failed":true,"run":2,"error":"not a JSON list"#));
        assert!(lines[2].contains(r#""run":3"#) && lines[2].contains("the unit is one of target, plant, controller"));
        assert!(lines[3].contains(r#""run":4"#) && lines[3].contains("MotherSubmarine.fmu is missing"), "{}", lines[3]);
        assert_eq!(lines[4], r#"{"failed":true,"run":5,"error":"stop time 1e308 s at step 0.01 s: more than the 10000000 steps a run may have"}"#);
        assert_eq!(lines[5], r#"{"failed":true,"run":6,"error":"--diverge-at NaN: must be finite and positive"}"#);
        assert!(lines[6].contains(r#""run":7"#) && lines[6].contains("MotherSubmarine.fmu is missing"), "the batch goes on: {}", lines[6]);
        let log = String::from_utf8(log).unwrap();
        assert!(log.starts_with("cosim: run 1: --stop: \"x\" is not a number\ncosim: run 2: not a JSON list"), "{log}");
    }

    #[test]
    fn an_empty_batch_is_an_error_and_every_message_is_one_bounded_line() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        let parse = |a: &[String]| Options::parse(a, &d, PathBuf::from("/nonexistent"));
        let common = args(&["--quiet", "--stop", "1", "--batch", "-"]);
        let (mut out, mut log) = (Vec::new(), Vec::new());
        assert_eq!(run(&common, parse, "".as_bytes(), &mut out, &mut log), Err("--batch -: no line, so no run".into()));
        let huge = format!("[\"--set\", \"rudder.x={}\"]\n[\"--set\", \"rud\\nder.x=1\"]\n", "9".repeat(1 << 20));
        assert_eq!(run(&common, parse, huge.as_bytes(), &mut out, &mut log), Ok(2));
        let log = String::from_utf8(log).unwrap();
        let lines: Vec<&str> = log.lines().collect();
        assert_eq!(lines.len(), 2, "{}", &log[..log.len().min(300)]);
        assert!(lines.iter().all(|l| l.len() < 2 * crate::message::MAX_CHARS), "bounded");
        assert!(lines[0].contains("characters left out") && lines[1].contains(r"rud\nder"), "{lines:?}");
    }

    #[test]
    fn a_bad_common_line_stops_the_batch_before_any_run() {
        let d = Declaration::repository().expect("examples/scenarios.json");
        let parse = |a: &[String]| Options::parse(a, &d, PathBuf::from("dist"));
        let (mut out, mut log) = (Vec::new(), Vec::new());
        let bad = run(&args(&["--metrics", "--frobnicate", "--batch", "-"]), parse, "[]\n".as_bytes(), &mut out, &mut log);
        assert!(bad.is_err_and(|e| e.starts_with("the common command line of the batch: unknown option \"--frobnicate\"")));
        let csv = run(&args(&["--csv", "out/a.csv", "--batch", "-"]), parse, "[]\n".as_bytes(), &mut out, &mut log);
        assert!(csv.is_err_and(|e| e.contains("--csv out/a.csv on the common command line")));
        assert!(out.is_empty());
    }
}
