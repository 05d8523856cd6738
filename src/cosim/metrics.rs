//! What a run of the closed loop measured, for a summary line and for examples/robustness.py
//! and examples/sensing.py, whose workers should not parse 30000-row CSVs: the RMS of the
//! UUV-submarine distance over a window, its final and largest value, the forces' peaks, the
//! time at the tau_r limit, and the envelope of all three per time bin; on request, the RMS over
//! the same window of another point's distance from the submarine (an estimate of it) and the
//! largest |value| of a column after a time. Written as one JSON line with serde.

use std::collections::BTreeMap;

use serde::Serialize;

use super::master::Run;

/// The metrics' fixed times (s): the peaks "after 5 s" leave out the initial transient, the
/// time at the tau_r limit is counted after 30 s.
pub const PEAKS_AFTER: f64 = 5.0;
pub const LIMIT_AFTER: f64 = 30.0;

/// What [`measure`] computes.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The RMS of the distance is over the communication points in [A, B] (s).
    pub rms_window: (f64, f64),
    /// `at_limit_after_30` counts the samples with |tau_r| at or above this (N m).
    pub tau_r_limit: Option<f64>,
    /// The envelope's bin width (s).
    pub envelope_bin: f64,
    /// Points (x column, y column) whose distance from the submarine's (x_r, y_r) has its RMS
    /// over `rms_window` measured too (an estimate of the submarine: `x_t`, `y_t`).
    pub rms_distances: Vec<(String, String)>,
    /// Columns whose largest |value| at or after a time (s) is measured (`r` after 30 s).
    pub max_abs_after: Vec<(String, f64)>,
}

impl Settings {
    /// The figures of the distance, the forces and the envelope only.
    pub fn new(rms_window: (f64, f64), tau_r_limit: Option<f64>, envelope_bin: f64) -> Settings {
        Settings { rms_window, tau_r_limit, envelope_bin, rms_distances: Vec::new(), max_abs_after: Vec::new() }
    }
}

/// A run's metrics; the fields in the order of the JSON line.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Always false: a diverged run is a [`Diverged`].
    pub diverged: bool,
    pub rms: f64,
    pub rms_window: (f64, f64),
    pub final_distance: f64,
    pub max_distance: f64,
    pub max_tau_u: f64,
    pub max_tau_r: f64,
    pub max_tau_u_after_5: f64,
    pub max_tau_r_after_5: f64,
    pub tau_r_limit: Option<f64>,
    /// The fraction of the samples after 30 s at the tau_r limit; None without a limit.
    pub at_limit_after_30: Option<f64>,
    pub loop_ms: f64,
    pub envelope: Envelope,
    /// Per point of [`Settings::rms_distances`], keyed "XCOL,YCOL": the RMS of its distance from
    /// the submarine over `rms_window`. Absent from the JSON when none was asked for.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub rms_distance: BTreeMap<String, f64>,
    /// Per entry of [`Settings::max_abs_after`], keyed "COL,T" (T as Rust displays it: "r,30" for 30.0): the largest |value| at or after T.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub max_abs_after: BTreeMap<String, f64>,
}

/// Per bin of `bin` s, the largest |tau_u|, |tau_r| and distance.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Envelope {
    pub bin: f64,
    pub tau_u: Vec<f64>,
    pub tau_r: Vec<f64>,
    pub distance: Vec<f64>,
}

/// A run that failed after initialisation: a result, never numbers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diverged {
    /// Always true.
    pub diverged: bool,
    pub t: f64,
    pub reason: String,
}

/// The columns the metrics read.
struct Columns {
    t: usize,
    x: usize,
    y: usize,
    x_r: usize,
    y_r: usize,
}

impl Columns {
    fn of(run: &Run) -> Result<Columns, String> {
        Ok(Columns { t: run.column("time")?, x: run.column("x")?, y: run.column("y")?, x_r: run.column("x_r")?, y_r: run.column("y_r")? })
    }

    /// The UUV-submarine distance of a row.
    fn distance(&self, r: &[f64]) -> f64 {
        (r[self.x] - r[self.x_r]).hypot(r[self.y] - r[self.y_r])
    }

    /// The RMS of `f` over the rows with a time in [a, b]; None if there is none.
    fn rms_of(&self, run: &Run, (a, b): (f64, f64), f: impl Fn(&[f64]) -> f64) -> Option<f64> {
        let mut rms = Rms::default();
        for r in run.rows().filter(|r| r[self.t] >= a && r[self.t] <= b) {
            rms.add(f(r));
        }
        rms.value()
    }
}

/// A root mean square taken as the rows go by: the squares summed in row order, as a sum over
/// the collected window would add them, so the result is the same to the bit.
#[derive(Default)]
struct Rms {
    sum: f64,
    n: usize,
}

impl Rms {
    fn add(&mut self, d: f64) {
        self.sum += d * d;
        self.n += 1;
    }

    /// None without a sample.
    fn value(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum / self.n as f64).sqrt())
    }
}

/// The final UUV-submarine distance and its RMS over `window` (NaN where there are no rows).
pub fn distance_summary(run: &Run, window: (f64, f64)) -> Result<(f64, f64), String> {
    let c = Columns::of(run)?;
    let final_distance = run.rows().last().map_or(f64::NAN, |r| c.distance(r));
    Ok((final_distance, c.rms_of(run, window, |r| c.distance(r)).unwrap_or(f64::NAN)))
}

/// The metrics of a run that completed. One pass over the rows for the figures every run has
/// (each row's distance computed once): the runs of a campaign spend milliseconds here.
pub fn measure(run: &Run, m: &Settings) -> Result<Metrics, String> {
    let c = Columns::of(run)?;
    let (tu, tr) = (run.column("tau_u")?, run.column("tau_r")?);
    if !(m.envelope_bin > 0.0 && m.envelope_bin.is_finite()) {
        return Err(format!("an envelope bin of {} s: must be positive", m.envelope_bin));
    }
    let (a, b) = m.rms_window;
    let n_bins = ((run.rows().last().map_or(0.0, |r| r[c.t]) / m.envelope_bin).ceil() as usize).max(1);
    let (mut tau_u, mut tau_r, mut distance) = (vec![0.0f64; n_bins], vec![0.0f64; n_bins], vec![0.0f64; n_bins]);
    let (mut rms, mut final_distance, mut max_distance) = (Rms::default(), f64::NAN, 0.0f64);
    // max |tau_u|, |tau_r| over the run, then after PEAKS_AFTER.
    let mut peaks = [0.0f64; 4];
    let (mut late, mut at_limit) = (0usize, 0usize);
    for r in run.rows() {
        let (t, d, u, q) = (r[c.t], c.distance(r), r[tu].abs(), r[tr].abs());
        if t >= a && t <= b {
            rms.add(d);
        }
        (final_distance, max_distance) = (d, max_distance.max(d));
        (peaks[0], peaks[1]) = (peaks[0].max(u), peaks[1].max(q));
        if t >= PEAKS_AFTER {
            (peaks[2], peaks[3]) = (peaks[2].max(u), peaks[3].max(q));
        }
        if t >= LIMIT_AFTER {
            late += 1;
            at_limit += m.tau_r_limit.is_some_and(|limit| q >= limit) as usize;
        }
        let i = ((t / m.envelope_bin) as usize).min(n_bins - 1);
        (tau_u[i], tau_r[i], distance[i]) = (tau_u[i].max(u), tau_r[i].max(q), distance[i].max(d));
    }
    let rms = rms.value().ok_or_else(|| format!("--rms-window {a},{b} holds no communication point"))?;
    let mut rms_distance = BTreeMap::new();
    for (xc, yc) in &m.rms_distances {
        let (xi, yi) = (run.column(xc)?, run.column(yc)?);
        let rms = c.rms_of(run, m.rms_window, |r| (r[xi] - r[c.x_r]).hypot(r[yi] - r[c.y_r]));
        rms_distance.insert(format!("{xc},{yc}"), rms.unwrap_or(f64::NAN));
    }
    let mut max_abs_after = BTreeMap::new();
    for (col, after) in &m.max_abs_after {
        let i = run.column(col)?;
        max_abs_after.insert(format!("{col},{after}"), run.rows().filter(|r| r[c.t] >= *after).map(|r| r[i].abs()).fold(0.0, f64::max));
    }
    Ok(Metrics {
        diverged: false,
        rms,
        rms_window: m.rms_window,
        final_distance,
        max_distance,
        max_tau_u: peaks[0],
        max_tau_r: peaks[1],
        max_tau_u_after_5: peaks[2],
        max_tau_r_after_5: peaks[3],
        tau_r_limit: m.tau_r_limit,
        at_limit_after_30: (m.tau_r_limit.is_some() && late > 0).then(|| at_limit as f64 / late as f64),
        loop_ms: run.loop_time.as_secs_f64() * 1e3,
        envelope: Envelope { bin: m.envelope_bin, tau_u, tau_r, distance },
        rms_distance,
        max_abs_after,
    })
}

/// serde_json's compact form with every number in Rust's shortest round-trip form, as in the
/// run's CSV (serde_json's own writes 1e-5 as 0.00001).
struct RoundTrip;

impl serde_json::ser::Formatter for RoundTrip {
    fn write_f64<W: ?Sized + std::io::Write>(&mut self, writer: &mut W, value: f64) -> std::io::Result<()> {
        write!(writer, "{value:?}")
    }
}

/// `value` as one line of JSON.
pub fn json_line<T: Serialize>(value: &T) -> Result<String, String> {
    let mut out = Vec::new();
    value.serialize(&mut serde_json::Serializer::with_formatter(&mut out, RoundTrip)).map_err(|e| format!("metrics as JSON: {e}"))?;
    String::from_utf8(out).map_err(|e| format!("metrics as JSON: {e}"))
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    /// Rows of (time, x, y, x_r, y_r, tau_u, tau_r).
    fn run(rows: &[[f64; 7]]) -> Run {
        Run {
            columns: ["time", "x", "y", "x_r", "y_r", "tau_u", "tau_r"].map(String::from).to_vec(),
            rows: rows.concat(),
            n_steps: rows.len() - 1,
            loop_time: Duration::from_millis(2),
            spent: None,
            warnings: Vec::new(),
            diverged: None,
        }
    }

    #[test]
    fn measures_distance_forces_and_envelope() {
        // Distances 5, 0, 10 at t = 0, 40, 80; |tau_r| at the limit 2 in one of the two samples after 30 s.
        let r = run(&[[0.0, 3.0, 4.0, 0.0, 0.0, -7.0, 1.0], [40.0, 1.0, 1.0, 1.0, 1.0, 2.0, -2.0], [80.0, 6.0, 8.0, 0.0, 0.0, 1.0, 0.5]]);
        let settings = Settings::new((30.0, 100.0), Some(2.0), 50.0);
        let m = measure(&r, &settings).expect("measured");
        assert_eq!((m.rms, m.final_distance, m.max_distance), ((50.0f64).sqrt(), 10.0, 10.0));
        assert_eq!((m.max_tau_u, m.max_tau_r, m.max_tau_u_after_5, m.max_tau_r_after_5), (7.0, 2.0, 2.0, 2.0));
        assert_eq!((m.at_limit_after_30, m.loop_ms), (Some(0.5), 2.0));
        assert_eq!(m.envelope, Envelope { bin: 50.0, tau_u: vec![7.0, 1.0], tau_r: vec![2.0, 0.5], distance: vec![5.0, 10.0] });
        assert_eq!(distance_summary(&r, (0.0, 40.0)), Ok((10.0, (12.5f64).sqrt())));
        assert!(m.rms_distance.is_empty() && m.max_abs_after.is_empty());
        assert!(!json_line(&m).unwrap().contains("rms_distance"), "nothing asked, nothing written");
        let empty = Settings { rms_window: (90.0, 100.0), ..settings.clone() };
        assert!(measure(&r, &empty).is_err_and(|e| e.contains("holds no communication point")));
        assert!(measure(&r, &Settings { envelope_bin: 0.0, ..settings.clone() }).is_err());
    }

    #[test]
    fn measures_another_points_distance_and_a_columns_late_peak() {
        // The point (x, y) seen as an estimate of the submarine: its RMS is the distance's; tau_r
        // after 30 s peaks at 2.
        let r = run(&[[0.0, 3.0, 4.0, 0.0, 0.0, -7.0, 1.0], [40.0, 1.0, 1.0, 1.0, 1.0, 2.0, -2.0], [80.0, 6.0, 8.0, 0.0, 0.0, 1.0, 0.5]]);
        let settings = Settings {
            rms_distances: vec![("x".into(), "y".into())],
            max_abs_after: vec![("tau_r".into(), 30.0), ("tau_u".into(), 0.0)],
            ..Settings::new((30.0, 100.0), None, 50.0)
        };
        let m = measure(&r, &settings).expect("measured");
        assert_eq!(m.rms_distance.get("x,y"), Some(&m.rms));
        assert_eq!((m.max_abs_after.get("tau_r,30"), m.max_abs_after.get("tau_u,0")), (Some(&2.0), Some(&7.0)));
        let line = json_line(&m).unwrap();
        assert!(line.ends_with(r#""rms_distance":{"x,y":7.0710678118654755},"max_abs_after":{"tau_r,30":2.0,"tau_u,0":7.0}}"#), "{line}");
        let unknown = Settings { rms_distances: vec![("x_t".into(), "y".into())], ..settings };
        assert!(measure(&r, &unknown).is_err());
    }

    #[test]
    fn numbers_are_written_as_in_the_csv() {
        let d = Diverged { diverged: true, t: 1e-5, reason: "a \"quoted\"\\ reason".into() };
        assert_eq!(json_line(&d), Ok(r#"{"diverged":true,"t":1e-5,"reason":"a \"quoted\"\\ reason"}"#.to_string()));
        assert_eq!(json_line(&(300.0, 0.1, Option::<f64>::None)), Ok("[300.0,0.1,null]".to_string()));
    }
}
