//! The study harness of UuvFollowController fed from acoustic fixes: the closed loop of a
//! scenario of examples/scenarios.json run in-process, the models linked into this binary
//! ([`uuv_fmi::cosim::linked`]: the FMI entry points called directly, no archive, no shared
//! library) under the Rust master's feed-through algorithm ([`uuv_fmi::cosim::master`], the
//! same calls in the same order as examples/uuv_loop.py). So its numbers are those of the
//! packaged FMUs (examples/acoustic.py) to the bit, without packaging.
//!
//! ```text
//! cargo run --release --example acoustic_study -- loop [OPTIONS]
//! cargo run --release --example acoustic_study -- estimate [OPTIONS]
//! cargo run --release --example acoustic_study -- montecarlo --factors FILE [OPTIONS]
//! ```
//!
//! `loop`: the closed loop of `--scenario` (default `practical_acoustic`), one run per seed of
//! `--seeds` (fix_seed; the seeds in `--lossy` with fix_dropout 0.1, the others 0), and per run
//! and as mean / worst: the RMS of the UUV-submarine distance and of the estimator's own error
//! (x_t, y_t against the submarine) over 100-300 s, max |r| after 30 s and after 100 s, max
//! |tau_r| after 30 s, max |tau_u|, the largest change of tau_r and of tau_u between two samples
//! after 5 s. `--csv PATH`: every column of the first seed's run.
//!
//! `estimate`: the submarine and UuvFollowController's estimator and reference alone (the
//! vehicle sits on the reference): the RMS error over 100-300 s of the estimate and of the
//! reference, the reference's largest course rate after 30 s and its largest difference from
//! the submarine's turn rate, and the jumps of the estimate at the fixes (RMS across and along
//! the course). `--csv PATH`: the first seed's estimate and reference.
//!
//! `montecarlo`: the `loop` scenario with the plant's parameters multiplied by the factors of
//! FILE (a CSV: a header of parameter names, one draw per row, as examples/robustness.py draws
//! them), the plant's scale 1 and h_max 0.01 s as in that campaign, the first seed; the RMS of
//! every draw, its median, 95th percentile and the number of diverged runs (a failure, or a
//! distance > 50 m).
//!
//! Options: `--scenario NAME`, `--set UNIT.NAME=VALUE` (UNIT target, plant or controller;
//! repeatable, after the seed's settings), `--step H`, `--stop T` (the scenario's), `--seeds
//! 1,2,3` (1), `--lossy 4,5`, `--csv PATH`, `--factors FILE`.

use std::io::Write;
use std::time::Duration;

use nalgebra::{Vector2, Vector3};

use uuv_fmi::controller::practical::{Practical, PracticalState, Sample};
use uuv_fmi::controller::NominalModel;
use uuv_fmi::cosim::linked::Linked;
use uuv_fmi::cosim::master::{ClosedLoop, Run, Setup, CONTROLLER, PLANT, TARGET};
use uuv_fmi::fmu::{Model, Values};
use uuv_fmi::models::{uuv_follow_controller, MotherSubmarine, UuvController, UuvFollowController, UuvPlant};
use uuv_fmi::system::{Declaration, ROLES};

/// The distance at which a run counts as lost (m), as in examples/robustness.py.
const DIVERGE_AT: f64 = 50.0;
/// The RMS window (s).
const WINDOW: (f64, f64) = (100.0, 300.0);

#[derive(Clone, Debug, Default)]
struct Options {
    scenario: String,
    sets: Vec<String>,
    step: Option<f64>,
    stop: Option<f64>,
    seeds: Vec<i32>,
    lossy: Vec<i32>,
    csv: Option<String>,
    factors: Option<String>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options { scenario: "practical_acoustic".into(), seeds: vec![1], ..Options::default() };
    let mut it = args.iter();
    let list = |s: &str| s.split(',').map(|x| x.trim().parse::<i32>().map_err(|e| format!("{x:?}: {e}"))).collect::<Result<Vec<_>, _>>();
    while let Some(flag) = it.next() {
        let mut value = || it.next().cloned().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--scenario" => o.scenario = value()?,
            "--set" => o.sets.push(value()?),
            "--step" => o.step = Some(value()?.parse().map_err(|e| format!("--step: {e}"))?),
            "--stop" => o.stop = Some(value()?.parse().map_err(|e| format!("--stop: {e}"))?),
            "--seeds" => o.seeds = list(&value()?)?,
            "--lossy" => o.lossy = list(&value()?)?,
            "--csv" => o.csv = Some(value()?),
            "--factors" => o.factors = Some(value()?),
            _ => return Err(format!("unknown option {flag:?}")),
        }
    }
    if o.seeds.is_empty() {
        return Err("--seeds names no seed".into());
    }
    Ok(o)
}

/// The scenario with the seed's fixes and `o`'s settings on top, and its number of steps.
fn setup(o: &Options, seed: i32, extra: &[(usize, String, String)]) -> Result<(Setup, usize), String> {
    let d = Declaration::repository()?;
    let mut s = Setup::scenario(&d, &o.scenario)?;
    s.set(TARGET, "fix_seed", &seed.to_string())?;
    s.set(TARGET, "fix_dropout", if o.lossy.contains(&seed) { "0.1" } else { "0.0" })?;
    for (unit, name, value) in extra {
        s.set(*unit, name, value)?;
    }
    for set in &o.sets {
        let (lhs, v) = set.split_once('=').ok_or_else(|| format!("--set {set:?}: expected UNIT.NAME=VALUE"))?;
        let (unit, name) = lhs.split_once('.').ok_or_else(|| format!("--set {set:?}: expected UNIT.NAME=VALUE"))?;
        let unit = ROLES.iter().position(|r| r.name() == unit).ok_or_else(|| format!("--set {set:?}: UNIT is target, plant or controller"))?;
        s.set(unit, name, v)?;
    }
    if let Some(h) = o.step {
        s.step = h;
    }
    let stop = o.stop.unwrap_or(d.scenario(&o.scenario)?.stop_time);
    let n = uuv_fmi::grid::steps(stop, s.step)?;
    s.diverge_at = Some(DIVERGE_AT);
    Ok((s, n))
}

/// The closed loop of `setup` over `n` steps with the models linked in; every row recorded.
fn linked_run(setup: &Setup, n: usize) -> Result<Run, String> {
    let link = |name: &str| -> Result<Linked, String> {
        match name {
            "MotherSubmarine" => Linked::of::<MotherSubmarine>(),
            "UuvPlant" => Linked::of::<UuvPlant>(),
            "UuvController" => Linked::of::<UuvController>(),
            "UuvFollowController" => Linked::of::<UuvFollowController>(),
            other => return Err(format!("no linked model {other}")),
        }
        .map_err(|e| e.to_string())
    };
    let fmus = [link(setup.lp.unit(ROLES[TARGET]))?, link(setup.lp.unit(ROLES[PLANT]))?, link(setup.lp.unit(ROLES[CONTROLLER]))?];
    let mut lp = ClosedLoop::initialise(&fmus, setup)?;
    let columns = lp.columns().to_vec();
    let mut rows = vec![0.0f64; (n + 1) * columns.len()];
    let result = (|| {
        for (k, row) in rows.chunks_exact_mut(columns.len()).enumerate() {
            lp.exchange(k, row)?;
            if k == n {
                break;
            }
            lp.step(k)?;
        }
        Ok::<(), String>(())
    })();
    let reached = lp.reached();
    let warnings = lp.finish();
    let diverged = match result {
        Ok(()) => None,
        Err(message) => Some((reached.ok_or(message.clone())?, message)),
    };
    Ok(Run { columns, rows, n_steps: n, loop_time: Duration::ZERO, spent: None, warnings, diverged })
}

/// What one run gives.
#[derive(Clone, Debug, Default)]
struct Metrics {
    rms: f64,
    rms_estimate: f64,
    r_max_30: f64,
    r_max_100: f64,
    tau_r_max_30: f64,
    tau_u_max: f64,
    dtau_r_max_5: f64,
    dtau_u_max_5: f64,
    diverged: Option<String>,
}

fn measure(run: &Run) -> Result<Metrics, String> {
    if let Some((t, why)) = &run.diverged {
        return Ok(Metrics { diverged: Some(format!("t = {t}: {why}")), ..Metrics::default() });
    }
    let col = |name: &str| run.column(name);
    let (t, x, y, xr, yr, r, tu, tr) = (col("time")?, col("x")?, col("y")?, col("x_r")?, col("y_r")?, col("r")?, col("tau_u")?, col("tau_r")?);
    let estimate = col("x_t").and_then(|a| Ok((a, col("y_t")?))).ok();
    let mut m = Metrics::default();
    let (mut sum, mut sum_est, mut count) = (0.0, 0.0, 0usize);
    let mut prev: Option<&[f64]> = None;
    for row in run.rows() {
        let time = row[t];
        if (WINDOW.0 - 1e-9..=WINDOW.1 + 1e-9).contains(&time) {
            sum += (row[x] - row[xr]).powi(2) + (row[y] - row[yr]).powi(2);
            if let Some((xt, yt)) = estimate {
                sum_est += (row[xt] - row[xr]).powi(2) + (row[yt] - row[yr]).powi(2);
            }
            count += 1;
        }
        if time >= 100.0 {
            m.r_max_100 = m.r_max_100.max(row[r].abs());
        }
        if time > 30.0 {
            m.r_max_30 = m.r_max_30.max(row[r].abs());
            m.tau_r_max_30 = m.tau_r_max_30.max(row[tr].abs());
        }
        m.tau_u_max = m.tau_u_max.max(row[tu].abs());
        if let (Some(p), true) = (prev, time > 5.0) {
            m.dtau_u_max_5 = m.dtau_u_max_5.max((row[tu] - p[tu]).abs());
            m.dtau_r_max_5 = m.dtau_r_max_5.max((row[tr] - p[tr]).abs());
        }
        prev = Some(row);
    }
    if count == 0 {
        return Err(format!("the run holds no communication point in {WINDOW:?} s"));
    }
    m.rms = (sum / count as f64).sqrt();
    m.rms_estimate = if estimate.is_some() { (sum_est / count as f64).sqrt() } else { f64::NAN };
    Ok(m)
}

/// The submarine, the estimator and the reference alone; [estimate RMS, reference RMS, the
/// reference's largest course rate, its largest difference from the submarine's turn rate].
fn estimate_only(o: &Options, seed: i32, csv: Option<&str>) -> Result<[f64; 4], String> {
    let (s, n) = setup(o, seed, &[])?;
    if s.lp.unit(ROLES[CONTROLLER]) != "UuvFollowController" {
        return Err(format!("scenario {}: estimate needs a loop with UuvFollowController", o.scenario));
    }
    let fixes = s.lp.connections.iter().any(|c| c.from.1 == "t_fix");
    let values = |vars: &'static [uuv_fmi::fmu::Variable], overrides: &[(String, String)]| -> Result<Values, String> {
        let mut v = Values::start(vars);
        for (name, text) in overrides {
            let i = vars.iter().position(|var| var.name == name.as_str()).ok_or_else(|| format!("no variable {name}"))?;
            let x = match text.as_str() {
                "true" => 1.0,
                "false" => 0.0,
                _ => text.parse::<f64>().map_err(|e| format!("{name}={text}: {e}"))?,
            };
            v.set(i, x);
        }
        Ok(v)
    };
    let mut target_values = values(MotherSubmarine::variables(), &s.overrides[TARGET])?;
    let ctrl_values = values(UuvFollowController::variables(), &s.overrides[CONTROLLER])?;
    let law = Practical::new(uuv_follow_controller::gains(&ctrl_values), NominalModel::TABLE_1).map_err(|e| e.to_string())?;
    let mut target = MotherSubmarine::new();
    target.initialize(&mut target_values, 0.0).map_err(|e| e.message().to_string())?;
    let get = |v: &Values, name: &str| -> f64 {
        MotherSubmarine::variables().iter().position(|var| var.name == name).map_or(f64::NAN, |i| v.get(i))
    };
    let h = s.step;
    let mut state = PracticalState::START;
    let mut jumps = [0.0; 5];
    let mut jump_max = [0.0f64; 2];
    let mut out_csv = csv.map(|p| std::fs::File::create(p).map(std::io::BufWriter::new).map_err(|e| format!("{p}: {e}"))).transpose()?;
    let io = |e: std::io::Error| format!("the CSV: {e}");
    if let Some(f) = out_csv.as_mut() {
        writeln!(f, "time,x_r,y_r,x_t,y_t,x_ref,y_ref,vx_ref,vy_ref,ax_ref,ay_ref,vx_t,vy_t,ax_t,ay_t").map_err(io)?;
    }
    let (mut se, mut sr, mut count, mut chi_dot_max, mut chi_err_max) = (0.0, 0.0, 0usize, 0.0f64, 0.0f64);
    for k in 0..=n {
        let t = k as f64 * h;
        let tv = &target_values;
        let truth = (Vector2::new(get(tv, "x"), get(tv, "y")), get(tv, "U"), get(tv, "psi"));
        let (z, t_fix) = if fixes { (Vector2::new(get(tv, "x_fix"), get(tv, "y_fix")), get(tv, "t_fix")) } else { (truth.0, -1.0) };
        let sample = Sample { z, t_fix, eta: Vector3::new(truth.0[0], truth.0[1], truth.2), nu: Vector3::new(truth.1, 0.0, 0.0) };
        let before = law.evaluate_predicted(&sample, &state, t).map_err(|e| e.to_string())?.signals.estimate;
        let out = law.evaluate(&sample, &state, t).map_err(|e| e.to_string())?;
        if let (Some(b), Some(e), true) = (before, out.signals.estimate, t > 30.0) {
            if b != e {
                let along = e.v / e.v.norm().max(1e-9);
                let cross = Vector2::new(-along[1], along[0]);
                let (dp, dv) = (e.p - b.p, e.v - b.v);
                jumps[0] += dp.dot(&along).powi(2);
                jumps[1] += dp.dot(&cross).powi(2);
                jumps[2] += dv.dot(&along).powi(2);
                jumps[3] += dv.dot(&cross).powi(2);
                jumps[4] += 1.0;
                jump_max[0] = jump_max[0].max(dp.norm());
                jump_max[1] = jump_max[1].max(dv.norm());
            }
        }
        if let (Some(r), Some(e)) = (out.signals.target, out.signals.estimate) {
            if let Some(f) = out_csv.as_mut() {
                let tr = truth.0;
                let cells = [t, tr[0], tr[1], e.p[0], e.p[1], r.p[0], r.p[1], r.v[0], r.v[1], r.a[0], r.a[1], e.v[0], e.v[1], e.a[0], e.a[1]];
                writeln!(f, "{}", cells.map(|c| format!("{c:?}")).join(",")).map_err(io)?;
            }
            if (WINDOW.0 - 1e-9..=WINDOW.1 + 1e-9).contains(&t) {
                se += (e.p - truth.0).norm_squared();
                sr += (r.p - truth.0).norm_squared();
                count += 1;
            }
            if t > 30.0 {
                let chi_dot = (r.v[0] * r.a[1] - r.v[1] * r.a[0]) / r.v.norm_squared();
                chi_dot_max = chi_dot_max.max(chi_dot.abs());
                chi_err_max = chi_err_max.max((chi_dot - get(tv, "r")).abs());
            }
        }
        state = law.advance(&out, h);
        if k < n {
            // MotherSubmarine defers its step to the read after it, as through the FMI layer.
            target.do_step(&mut target_values, t, h).map_err(|e| e.message().to_string())?;
            target.outputs_after_step(&mut target_values, t + h).map_err(|e| e.message().to_string())?;
        }
    }
    if jumps[4] > 0.0 {
        let j = jumps.map(|x| (x / jumps[4]).sqrt());
        eprintln!(
            "seed {seed}: jumps per fix after 30 s (RMS): position along {:.3} cross {:.3} m, velocity along {:.3} cross {:.3} m/s; largest {:.3} m, {:.3} m/s",
            j[0], j[1], j[2], j[3], jump_max[0], jump_max[1]
        );
    }
    if count == 0 {
        return Err(format!("no estimate in {WINDOW:?} s"));
    }
    Ok([(se / count as f64).sqrt(), (sr / count as f64).sqrt(), chi_dot_max, chi_err_max])
}

fn mean_worst(x: &[f64]) -> (f64, f64) {
    (x.iter().sum::<f64>() / x.len() as f64, x.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((command, rest)) = args.split_first() else {
        eprintln!("usage: acoustic_study loop|estimate|montecarlo [OPTIONS] (see the source's documentation)");
        return std::process::ExitCode::FAILURE;
    };
    let result = parse(rest).and_then(|o| match command.as_str() {
        "loop" => run_loops(&o),
        "estimate" => run_estimates(&o),
        "montecarlo" => run_montecarlo(&o),
        other => Err(format!("unknown command {other:?}")),
    });
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("acoustic_study: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run_loops(o: &Options) -> Result<(), String> {
    println!("seed  rms_m  est_rms_m  r_max_30  r_max_100  tau_r_max_30  tau_u_max  dtau_r_5  dtau_u_5");
    let mut rows = Vec::new();
    for (i, &seed) in o.seeds.iter().enumerate() {
        let (s, n) = setup(o, seed, &[])?;
        let run = linked_run(&s, n)?;
        if let (0, Some(path)) = (i, &o.csv) {
            run.write_csv(std::path::Path::new(path))?;
        }
        let m = measure(&run)?;
        if let Some(why) = &m.diverged {
            println!("{seed:4}  diverged: {why}");
            continue;
        }
        let lossy = if o.lossy.contains(&seed) { "*" } else { " " };
        println!(
            "{seed:4}{lossy} {:.4}  {:.4}     {:.4}    {:.4}    {:7.1}       {:7.1}    {:6.2}    {:6.1}",
            m.rms, m.rms_estimate, m.r_max_30, m.r_max_100, m.tau_r_max_30, m.tau_u_max, m.dtau_r_max_5, m.dtau_u_max_5
        );
        rows.push(m);
    }
    if rows.len() > 1 {
        let col = |f: fn(&Metrics) -> f64| rows.iter().map(f).collect::<Vec<_>>();
        let (rm, rw) = mean_worst(&col(|m| m.rms));
        let (em, ew) = mean_worst(&col(|m| m.rms_estimate));
        let worst = |f: fn(&Metrics) -> f64| mean_worst(&col(f)).1;
        println!(
            "mean/worst rms {rm:.4}/{rw:.4}  estimate {em:.4}/{ew:.4}  worst r_30 {:.4} r_100 {:.4} tau_r_30 {:.1} tau_u {:.1} dtau_r {:.2} dtau_u {:.1}",
            worst(|m| m.r_max_30),
            worst(|m| m.r_max_100),
            worst(|m| m.tau_r_max_30),
            worst(|m| m.tau_u_max),
            worst(|m| m.dtau_r_max_5),
            worst(|m| m.dtau_u_max_5)
        );
    }
    Ok(())
}

fn run_estimates(o: &Options) -> Result<(), String> {
    let (mut est, mut refs) = (Vec::new(), Vec::new());
    for (i, &seed) in o.seeds.iter().enumerate() {
        let [e, r, chi, a] = estimate_only(o, seed, if i == 0 { o.csv.as_deref() } else { None })?;
        println!("seed {seed:4}: estimate {e:.4} m, reference {r:.4} m, reference course rate <= {chi:.4} rad/s, its error <= {a:.4} rad/s");
        est.push(e);
        refs.push(r);
    }
    let ((em, ew), (rm, rw)) = (mean_worst(&est), mean_worst(&refs));
    println!("mean/worst: estimate {em:.4}/{ew:.4} m, reference {rm:.4}/{rw:.4} m");
    Ok(())
}

fn run_montecarlo(o: &Options) -> Result<(), String> {
    let path = o.factors.as_ref().ok_or("montecarlo needs --factors FILE")?;
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().ok_or("an empty factors file")?.split(',').map(|s| s.trim().to_string()).collect();
    let nominal = Values::start(UuvPlant::variables());
    let start_of = |name: &str| -> Result<f64, String> {
        let i = UuvPlant::variables().iter().position(|v| v.name == name).ok_or_else(|| format!("UuvPlant has no parameter {name}"))?;
        Ok(nominal.get(i))
    };
    let mut rms = Vec::new();
    let mut diverged = 0;
    for (i, line) in lines.enumerate() {
        let factors: Vec<f64> = line.split(',').map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}"))).collect::<Result<_, _>>()?;
        let mut extra = vec![(PLANT, "h_max".to_string(), "0.01".to_string()), (PLANT, "scale".to_string(), "1.0".to_string())];
        for (name, f) in names.iter().zip(factors) {
            extra.push((PLANT, name.clone(), format!("{:?}", f * start_of(name)?)));
        }
        let (s, n) = setup(o, o.seeds[0], &extra)?;
        let m = measure(&linked_run(&s, n)?)?;
        match m.diverged {
            Some(why) => {
                diverged += 1;
                println!("draw {i}: diverged, {why}");
            }
            None => rms.push(m.rms),
        }
    }
    if rms.is_empty() {
        return Err(format!("every one of the {diverged} draws diverged"));
    }
    rms.sort_by(f64::total_cmp);
    let q = |p: f64| rms[((rms.len() - 1) as f64 * p).round() as usize];
    println!("{} draws: {diverged} diverged; RMS median {:.4} m, p95 {:.4} m, max {:.4} m", rms.len() + diverged, q(0.5), q(0.95), q(1.0));
    Ok(())
}
