//! What a run of the closed loop measured, for a summary line and for examples/robustness.py
//! and examples/sensing.py, whose workers should not parse 30000-row CSVs: the RMS of the
//! UUV-submarine distance over a window, its final and largest value, the forces' peaks, the
//! time at the tau_r limit, and the envelope of all three per time bin; on request, the RMS over
//! the same window of another point's distance from the submarine (an estimate of it) and the
//! largest |value| of a column after a time. Written as one JSON line with serde.

use std::collections::BTreeMap;

use serde::Serialize;

use super::master::{Run, Sink};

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

    /// The columns the metrics read, besides the time.
    pub fn columns(&self) -> Vec<String> {
        let mut columns: Vec<String> = ["x", "y", "x_r", "y_r", "tau_u", "tau_r"].map(String::from).to_vec();
        columns.extend(self.rms_distances.iter().flat_map(|(x, y)| [x.clone(), y.clone()]));
        columns.extend(self.max_abs_after.iter().map(|(column, _)| column.clone()));
        columns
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
#[derive(Default)]
struct Columns {
    t: usize,
    x: usize,
    y: usize,
    x_r: usize,
    y_r: usize,
}

impl Columns {
    fn of(columns: &[String]) -> Result<Columns, String> {
        let at = |name: &str| columns.iter().position(|n| n == name).ok_or_else(|| format!("no column {name}"));
        Ok(Columns { t: at("time")?, x: at("x")?, y: at("y")?, x_r: at("x_r")?, y_r: at("y_r")? })
    }

    /// The UUV-submarine distance of a row.
    fn distance(&self, r: &[f64]) -> f64 {
        (r[self.x] - r[self.x_r]).hypot(r[self.y] - r[self.y_r])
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

/// The final UUV-submarine distance and its RMS over a window, taken as the rows come: what
/// the summary line of a run without `--metrics` says.
pub struct DistanceSummary {
    window: (f64, f64),
    c: Columns,
    rms: Rms,
    final_distance: Option<f64>,
}

impl DistanceSummary {
    pub fn new(window: (f64, f64)) -> DistanceSummary {
        DistanceSummary { window, c: Columns::default(), rms: Rms::default(), final_distance: None }
    }

    /// The final distance (None without a row) and the RMS over the window (None when it holds
    /// no communication point).
    pub fn finish(&self) -> (Option<f64>, Option<f64>) {
        (self.final_distance, self.rms.value())
    }
}

impl Sink for DistanceSummary {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        self.c = Columns::of(columns)?;
        Ok(())
    }

    fn row(&mut self, r: &[f64]) {
        let d = self.c.distance(r);
        if r[self.c.t] >= self.window.0 && r[self.c.t] <= self.window.1 {
            self.rms.add(d);
        }
        self.final_distance = Some(d);
    }
}

/// The metrics of a run that completed, from its recorded rows ([`Measure`] over them).
pub fn measure(run: &Run, m: &Settings) -> Result<Metrics, String> {
    let mut measure = Measure::new(m);
    measure.columns(&run.columns)?;
    for r in run.rows() {
        measure.row(r);
    }
    measure.finish(run.loop_time)
}

/// The metrics of a run taken as its rows come, each row once, in order ([`Sink`]), so a run
/// need not keep them; [`Measure::finish`] gives them.
pub struct Measure {
    m: Settings,
    c: Columns,
    tau: (usize, usize),
    /// Per point of [`Settings::rms_distances`]: its columns and the RMS so far.
    points: Vec<(usize, usize, Rms)>,
    /// Per entry of [`Settings::max_abs_after`]: its column and the largest |value| so far.
    late_peaks: Vec<(usize, f64)>,
    rms: Rms,
    final_distance: f64,
    max_distance: f64,
    /// max |tau_u|, |tau_r| over the run, then after [`PEAKS_AFTER`].
    peaks: [f64; 4],
    /// The rows after [`LIMIT_AFTER`], and those among them with |tau_r| at the limit.
    late: usize,
    at_limit: usize,
    last_t: f64,
    /// Per bin of the envelope, max |tau_u|, |tau_r| and distance; a row past the last bin is
    /// counted in it at the end (finish).
    envelope: [Vec<f64>; 3],
}

impl Measure {
    pub fn new(m: &Settings) -> Measure {
        Measure {
            m: m.clone(),
            c: Columns::default(),
            tau: (0, 0),
            points: Vec::new(),
            late_peaks: Vec::new(),
            rms: Rms::default(),
            final_distance: f64::NAN,
            max_distance: 0.0,
            peaks: [0.0; 4],
            late: 0,
            at_limit: 0,
            last_t: 0.0,
            envelope: Default::default(),
        }
    }

    /// The metrics of the rows so far.
    pub fn finish(self, loop_time: std::time::Duration) -> Result<Metrics, String> {
        let m = self.m;
        let (a, b) = m.rms_window;
        let rms = self.rms.value().ok_or_else(|| format!("--rms-window {a},{b} holds no communication point (the run: 0 to {:?} s)", self.last_t))?;
        let n_bins = ((self.last_t / m.envelope_bin).ceil() as usize).max(1);
        let [tau_u, tau_r, distance] = self.envelope.map(|mut e| {
            e.resize(e.len().max(n_bins), 0.0);
            let last = e[n_bins..].iter().fold(e[n_bins - 1], |acc, v| acc.max(*v));
            e.truncate(n_bins);
            e[n_bins - 1] = last;
            e
        });
        let rms_distance =
            m.rms_distances.iter().zip(&self.points).map(|((xc, yc), (_, _, rms))| (format!("{xc},{yc}"), rms.value().unwrap_or(f64::NAN))).collect();
        let max_abs_after = m.max_abs_after.iter().zip(&self.late_peaks).map(|((col, after), (_, peak))| (format!("{col},{after}"), *peak)).collect();
        Ok(Metrics {
            diverged: false,
            rms,
            rms_window: m.rms_window,
            final_distance: self.final_distance,
            max_distance: self.max_distance,
            max_tau_u: self.peaks[0],
            max_tau_r: self.peaks[1],
            max_tau_u_after_5: self.peaks[2],
            max_tau_r_after_5: self.peaks[3],
            tau_r_limit: m.tau_r_limit,
            at_limit_after_30: (m.tau_r_limit.is_some() && self.late > 0).then(|| self.at_limit as f64 / self.late as f64),
            loop_ms: loop_time.as_secs_f64() * 1e3,
            envelope: Envelope { bin: m.envelope_bin, tau_u, tau_r, distance },
            rms_distance,
            max_abs_after,
        })
    }
}

impl Sink for Measure {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        let at = |name: &str| columns.iter().position(|n| n == name).ok_or_else(|| format!("no column {name}"));
        if !(self.m.envelope_bin > 0.0 && self.m.envelope_bin.is_finite()) {
            return Err(format!("an envelope bin of {} s: must be positive", self.m.envelope_bin));
        }
        self.c = Columns::of(columns)?;
        self.tau = (at("tau_u")?, at("tau_r")?);
        self.points = self.m.rms_distances.iter().map(|(x, y)| Ok((at(x)?, at(y)?, Rms::default()))).collect::<Result<_, String>>()?;
        self.late_peaks = self.m.max_abs_after.iter().map(|(col, _)| Ok((at(col)?, 0.0))).collect::<Result<_, String>>()?;
        Ok(())
    }

    fn row(&mut self, r: &[f64]) {
        let (c, m) = (&self.c, &self.m);
        let (t, d, u, q) = (r[c.t], c.distance(r), r[self.tau.0].abs(), r[self.tau.1].abs());
        let in_window = t >= m.rms_window.0 && t <= m.rms_window.1;
        if in_window {
            self.rms.add(d);
        }
        (self.final_distance, self.max_distance, self.last_t) = (d, self.max_distance.max(d), t);
        (self.peaks[0], self.peaks[1]) = (self.peaks[0].max(u), self.peaks[1].max(q));
        if t >= PEAKS_AFTER {
            (self.peaks[2], self.peaks[3]) = (self.peaks[2].max(u), self.peaks[3].max(q));
        }
        if t >= LIMIT_AFTER {
            self.late += 1;
            self.at_limit += m.tau_r_limit.is_some_and(|limit| q >= limit) as usize;
        }
        let i = (t / m.envelope_bin) as usize;
        for (e, value) in self.envelope.iter_mut().zip([u, q, d]) {
            if e.len() <= i {
                e.resize(i + 1, 0.0);
            }
            e[i] = e[i].max(value);
        }
        for (x, y, rms) in self.points.iter_mut().filter(|_| in_window) {
            rms.add((r[*x] - r[c.x_r]).hypot(r[*y] - r[c.y_r]));
        }
        for ((col, peak), (_, after)) in self.late_peaks.iter_mut().zip(&m.max_abs_after) {
            if t >= *after {
                *peak = peak.max(r[*col].abs());
            }
        }
    }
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
        let mut summary = DistanceSummary::new((0.0, 40.0));
        summary.columns(&r.columns).unwrap();
        r.rows().for_each(|row| summary.row(row));
        assert_eq!(summary.finish(), (Some(10.0), Some((12.5f64).sqrt())));
        let mut empty = DistanceSummary::new((100.0, 300.0));
        empty.columns(&r.columns).unwrap();
        r.rows().for_each(|row| empty.row(row));
        assert_eq!(empty.finish(), (Some(10.0), None), "no NaN: the window holds no row");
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
    fn a_row_on_the_last_bins_end_counts_in_the_last_bin() {
        // Bins of 50 s up to t = 100 s: two, the row at 100 s in the second, as at 50 s.
        let r = run(&[[0.0, 3.0, 4.0, 0.0, 0.0, -7.0, 1.0], [50.0, 1.0, 1.0, 1.0, 1.0, 2.0, -2.0], [100.0, 6.0, 8.0, 0.0, 0.0, 1.0, 0.5]]);
        let m = measure(&r, &Settings::new((0.0, 100.0), None, 50.0)).expect("measured");
        assert_eq!(m.envelope, Envelope { bin: 50.0, tau_u: vec![7.0, 2.0], tau_r: vec![1.0, 2.0], distance: vec![5.0, 10.0] });
        assert_eq!((m.at_limit_after_30, m.rms), (None, (125.0f64 / 3.0).sqrt()));
        let short = measure(&run(&[[0.0, 3.0, 4.0, 0.0, 0.0, -7.0, 1.0]]), &Settings::new((0.0, 1.0), None, 1.0)).expect("one row");
        assert_eq!(short.envelope.distance, vec![5.0], "at least one bin");
    }

    #[test]
    fn numbers_are_written_as_in_the_csv() {
        let d = Diverged { diverged: true, t: 1e-5, reason: "a \"quoted\"\\ reason".into() };
        assert_eq!(json_line(&d), Ok(r#"{"diverged":true,"t":1e-5,"reason":"a \"quoted\"\\ reason"}"#.to_string()));
        assert_eq!(json_line(&(300.0, 0.1, Option::<f64>::None)), Ok("[300.0,0.1,null]".to_string()));
    }
}
