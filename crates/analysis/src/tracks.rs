//! The metrics experimentalists compute from kymographs, on the tracks of a run
//! (`tracks.csv`, [`axonjam_io::results::TrackRow`]): per track the net and total displacement,
//! the fraction of time moving, the runs (length, speed, direction), the pauses (duration) and
//! the reversals; per run their summary ([`TrackSummary`], `summary.json` field `tracks`).
//!
//! A track is one chain id, its rows in time order (ids are never reused, so a track is one
//! unbroken stretch of frames). The interval between two consecutive rows takes the `state`
//! and the sign of `v_x` of the later row: the state is KymoAnalyzer's rule (Neumann et al.
//! 2017) applied by the run writer (paused when |v_x| ≤ `tracks.pause_speed_um_per_s`).
//! Consecutive moving intervals of one sign make a *run*: its length is |x at its end − x at
//! its start|, its speed that length over its duration. Consecutive paused intervals make a
//! *pause*. A *reversal* is a run in the opposite direction of the run before it on the same
//! track (pauses between them allowed). Runs and pauses cut by the start or end of a track
//! count as they are (experimental kymographs cut them at the field of view the same way).

use axonjam_io::results::{TrackRow, TrackSummary, MOVING};
use std::collections::BTreeMap;
use std::path::Path;

/// One row of a track as the metrics need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub t_s: f64,
    pub x_um: f64,
    pub v_x_um_per_s: f64,
    pub moving: bool,
}

/// A run: consecutive moving intervals of one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// |x at its end − x at its start| (µm).
    pub length_um: f64,
    pub duration_s: f64,
    /// +1 towards +x (anterograde), −1 towards −x.
    pub sign: i8,
}

impl Run {
    /// Length over duration (µm/s).
    pub fn speed_um_per_s(&self) -> f64 {
        self.length_um / self.duration_s
    }
}

/// The metrics of one track.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackMetrics {
    /// x at the last row − x at the first (µm).
    pub net_displacement_um: f64,
    /// Σ |Δx| over the intervals (µm).
    pub total_displacement_um: f64,
    /// Time from the first row to the last (s).
    pub duration_s: f64,
    /// Time in moving intervals (s).
    pub moving_s: f64,
    pub runs: Vec<Run>,
    /// Durations of the pauses (s).
    pub pauses_s: Vec<f64>,
    pub reversals: usize,
}

impl TrackMetrics {
    /// Moving time over the track's duration (NaN for a track of one row).
    pub fn fraction_moving(&self) -> f64 {
        self.moving_s / self.duration_s
    }
}

/// The metrics of one track's points (in time order).
pub fn metrics(points: &[Point]) -> TrackMetrics {
    let mut m = TrackMetrics::default();
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return m;
    };
    m.net_displacement_um = last.x_um - first.x_um;
    m.duration_s = last.t_s - first.t_s;
    // The open segment: (moving, sign, x at its start, t at its start).
    let mut open: Option<(bool, i8, f64, f64)> = None;
    let mut last_run_sign: Option<i8> = None;
    let mut close = |m: &mut TrackMetrics, seg: (bool, i8, f64, f64), end: &Point| {
        let (moving, sign, x0, t0) = seg;
        let dt = end.t_s - t0;
        if moving {
            if last_run_sign.is_some_and(|s| s != sign) {
                m.reversals += 1;
            }
            last_run_sign = Some(sign);
            m.runs.push(Run {
                length_um: (end.x_um - x0).abs(),
                duration_s: dt,
                sign,
            });
        } else {
            m.pauses_s.push(dt);
        }
    };
    for w in points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let dt = b.t_s - a.t_s;
        m.total_displacement_um += (b.x_um - a.x_um).abs();
        let sign = if b.v_x_um_per_s < 0.0 { -1 } else { 1 };
        let key = (b.moving, if b.moving { sign } else { 0 });
        if b.moving {
            m.moving_s += dt;
        }
        match open {
            Some(seg) if (seg.0, seg.1) == key => {}
            Some(seg) => {
                close(&mut m, seg, a);
                open = Some((key.0, key.1, a.x_um, a.t_s));
            }
            None => open = Some((key.0, key.1, a.x_um, a.t_s)),
        }
    }
    if let Some(seg) = open {
        close(&mut m, seg, last);
    }
    m
}

/// Every track of `tracks.csv` rows: chain id → its points in time order.
pub fn tracks(rows: &[TrackRow]) -> BTreeMap<u64, Vec<Point>> {
    let mut out: BTreeMap<u64, Vec<Point>> = BTreeMap::new();
    for r in rows {
        out.entry(r.id).or_default().push(Point {
            t_s: r.t_s,
            x_um: r.x_um,
            v_x_um_per_s: r.v_x_um_per_s,
            moving: r.state == MOVING,
        });
    }
    for p in out.values_mut() {
        p.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    }
    out
}

/// Reads `tracks.csv` (or its `.part`); errors name the file and the line.
pub fn read_rows(path: &Path) -> Result<Vec<TrackRow>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize()
        .map(|row| row.map_err(|e| format!("{}: {e}", path.display())))
        .collect()
}

/// The metrics of every track with at least two rows, by chain id.
pub fn all_metrics(rows: &[TrackRow]) -> BTreeMap<u64, TrackMetrics> {
    tracks(rows)
        .into_iter()
        .filter(|(_, p)| p.len() >= 2)
        .map(|(id, p)| (id, metrics(&p)))
        .collect()
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in xs {
        s += x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// The run's summary of the tracks' metrics (means over tracks, runs or pauses; NaN over none).
pub fn summarize(metrics: &BTreeMap<u64, TrackMetrics>, pause_speed_um_per_s: f64) -> TrackSummary {
    let all = || metrics.values();
    let runs = || all().flat_map(|m| m.runs.iter());
    let pauses = || all().flat_map(|m| m.pauses_s.iter().copied());
    let duration: f64 = all().map(|m| m.duration_s).sum();
    let moving: f64 = all().map(|m| m.moving_s).sum();
    TrackSummary {
        pause_speed_um_per_s,
        tracks: metrics.len(),
        fraction_moving: if duration > 0.0 {
            moving / duration
        } else {
            f64::NAN
        },
        mean_net_displacement_um: mean(all().map(|m| m.net_displacement_um.abs())),
        mean_total_displacement_um: mean(all().map(|m| m.total_displacement_um)),
        runs: runs().count(),
        mean_run_length_um: mean(runs().map(|r| r.length_um)),
        mean_run_speed_um_per_s: mean(runs().map(Run::speed_um_per_s)),
        pauses: pauses().count(),
        mean_pause_s: mean(pauses()),
        reversals: all().map(|m| m.reversals).sum(),
    }
}

/// The summary of the tracks in a `tracks.csv` file.
pub fn summarize_file(path: &Path, pause_speed_um_per_s: f64) -> Result<TrackSummary, String> {
    let rows = read_rows(path)?;
    Ok(summarize(&all_metrics(&rows), pause_speed_um_per_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A track sampled every 0.1 s: `(intervals, velocity)` pieces, paused where |v| ≤ 0.2.
    fn track(pieces: &[(usize, f64)]) -> Vec<Point> {
        let mut p = vec![Point {
            t_s: 0.0,
            x_um: 1.0,
            v_x_um_per_s: pieces[0].1,
            moving: pieces[0].1.abs() > 0.2,
        }];
        for &(n, v) in pieces {
            for _ in 0..n {
                let last = *p.last().unwrap();
                p.push(Point {
                    t_s: last.t_s + 0.1,
                    x_um: last.x_um + v * 0.1,
                    v_x_um_per_s: v,
                    moving: v.abs() > 0.2,
                });
            }
        }
        p
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// 1 s forward at 0.5 µm/s, a 0.5 s pause, 0.4 s back at 0.5 µm/s, 0.3 s forward at
    /// 1 µm/s: three runs (0.5, 0.2, 0.3 µm), one pause, two reversals.
    #[test]
    fn runs_pauses_and_reversals_of_a_hand_made_track() {
        let p = track(&[(10, 0.5), (5, 0.0), (4, -0.5), (3, 1.0)]);
        let m = metrics(&p);
        assert_eq!(m.runs.len(), 3);
        let want = [(0.5, 1.0, 1), (0.2, 0.4, -1), (0.3, 0.3, 1)];
        for (r, (len, dur, sign)) in m.runs.iter().zip(want) {
            assert!(close(r.length_um, len) && close(r.duration_s, dur), "{r:?}");
            assert_eq!(r.sign, sign);
        }
        assert!(close(m.runs[2].speed_um_per_s(), 1.0));
        assert_eq!(m.pauses_s.len(), 1);
        assert!(close(m.pauses_s[0], 0.5));
        assert_eq!(m.reversals, 2);
        assert!(close(m.net_displacement_um, 0.5 - 0.2 + 0.3));
        assert!(close(m.total_displacement_um, 1.0));
        assert!(close(m.duration_s, 2.2));
        assert!(close(m.fraction_moving(), 1.7 / 2.2));
    }

    /// A slow creep below the threshold is a pause, not a run; a pause between two runs of the
    /// same direction is no reversal.
    #[test]
    fn slow_creep_is_a_pause_and_same_direction_runs_are_no_reversal() {
        let p = track(&[(3, 0.6), (6, 0.15), (2, 0.6)]);
        let m = metrics(&p);
        assert_eq!(m.runs.len(), 2);
        assert_eq!(m.reversals, 0);
        assert_eq!(m.pauses_s.len(), 1);
        assert!(close(m.pauses_s[0], 0.6));
        assert!(close(m.moving_s, 0.5));
        // the creep still moves the track
        assert!(close(
            m.total_displacement_um,
            0.3 * 0.6 + 0.6 * 0.15 + 0.2 * 0.6
        ));
    }

    /// The summary over two tracks: time-weighted moving fraction, means over runs and pauses.
    #[test]
    fn summary_of_two_tracks() {
        let a = metrics(&track(&[(10, 0.5), (5, 0.0)]));
        let b = metrics(&track(&[(5, -1.0)]));
        let s = summarize(&BTreeMap::from([(1, a), (2, b)]), 0.2);
        assert_eq!((s.tracks, s.runs, s.pauses, s.reversals), (2, 2, 1, 0));
        assert!(close(s.fraction_moving, 1.5 / 2.0));
        assert!(close(s.mean_run_length_um, (0.5 + 0.5) / 2.0));
        assert!(close(s.mean_run_speed_um_per_s, (0.5 + 1.0) / 2.0));
        assert!(close(s.mean_pause_s, 0.5));
        assert!(close(s.mean_net_displacement_um, 0.5));
        let empty = summarize(&BTreeMap::new(), 0.2);
        assert!(empty.fraction_moving.is_nan() && empty.mean_run_length_um.is_nan());
    }

    /// Rows of tracks.csv group by id and sort by time; single-row tracks have no metrics.
    #[test]
    fn rows_group_into_tracks() {
        let row = |t: f64, id: u64, x: f64, v: f64| TrackRow {
            t_s: t,
            id,
            direction: "anterograde".into(),
            beads: 1,
            x_um: x,
            v_x_um_per_s: v,
            state: if v.abs() <= 0.2 { "paused" } else { "moving" }.into(),
            motion: "run".into(),
        };
        let rows = [
            row(0.1, 3, 1.05, 0.5),
            row(0.0, 3, 1.0, 0.5),
            row(0.0, 4, 2.0, 0.0),
        ];
        let m = all_metrics(&rows);
        assert_eq!(m.len(), 1);
        assert!(close(m[&3].runs[0].length_um, 0.05));
    }
}
