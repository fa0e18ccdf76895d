//! The robustness atlas: every claim judged under every reading of the protocol (one directory of
//! preset sweeps per reading, as `axonjam reproduce atlas` writes them), as a table of verdicts,
//! each claim classed as holding under every reading, under none, or under some, and the readings
//! ranked by the claims they satisfy.

use super::load_all;
use super::rules::Verdict;
use super::spec::{claim_specs, Claim};
use std::fmt::Write;
use std::path::PathBuf;

/// One reading of the protocol and where its sweeps are.
#[derive(Clone, Debug)]
pub struct Reading {
    /// Short name, e.g. `exit=far` (a column of the atlas).
    pub name: String,
    /// What it changes, in words (the overrides).
    pub what: String,
    /// The directory holding its preset sweeps (`<dir>/<preset>/`).
    pub dir: PathBuf,
}

/// The claims (rows) under the readings (columns).
#[derive(Clone, Debug)]
pub struct Atlas {
    pub readings: Vec<Reading>,
    /// `rows[c][r]`: claim c judged on reading r's data.
    pub rows: Vec<Vec<Claim>>,
}

/// How a claim fares across the readings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Robustness {
    /// Holds under every reading.
    Robust,
    /// Holds under some readings but not all.
    Some,
    /// Holds under none.
    None,
}

impl Robustness {
    pub fn as_str(self) -> &'static str {
        match self {
            Robustness::Robust => "holds under every reading",
            Robustness::Some => "holds under some",
            Robustness::None => "holds under none",
        }
    }
}

impl Atlas {
    /// The claims whose presets are all among `presets`, judged on each reading's directory.
    pub fn judge(readings: Vec<Reading>, presets: &[&str]) -> Atlas {
        let specs: Vec<_> = claim_specs()
            .into_iter()
            .filter(|s| s.presets.iter().all(|p| presets.contains(p)))
            .collect();
        let data: Vec<_> = readings.iter().map(|r| load_all(&r.dir)).collect();
        let rows = specs
            .iter()
            .map(|s| data.iter().map(|d| s.evaluate(d)).collect())
            .collect();
        Atlas { readings, rows }
    }

    /// The verdict of claim `c` under reading `r`.
    pub fn verdict(&self, c: usize, r: usize) -> Verdict {
        self.rows[c][r].verdict
    }

    /// How claim `c` fares across the readings.
    pub fn robustness(&self, c: usize) -> Robustness {
        let holds = self.rows[c]
            .iter()
            .filter(|x| x.verdict == Verdict::Holds)
            .count();
        if holds == self.readings.len() && holds > 0 {
            Robustness::Robust
        } else if holds == 0 {
            Robustness::None
        } else {
            Robustness::Some
        }
    }

    /// The number of claims reading `r` satisfies.
    pub fn holds(&self, r: usize) -> usize {
        (0..self.rows.len())
            .filter(|&c| self.verdict(c, r) == Verdict::Holds)
            .count()
    }

    /// The readings satisfying the most claims (several on a tie), in column order.
    pub fn best(&self) -> Vec<usize> {
        let most = (0..self.readings.len())
            .map(|r| self.holds(r))
            .max()
            .unwrap_or(0);
        (0..self.readings.len())
            .filter(|&r| self.holds(r) == most)
            .collect()
    }

    /// The atlas as Markdown: the readings, the table of verdicts (with each claim's class), the
    /// count per reading, the best reading and the classes.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "## Readings\n");
        let _ = writeln!(s, "| reading | what it changes |\n|---|---|");
        for r in &self.readings {
            let _ = writeln!(s, "| {} | {} |", r.name, r.what);
        }
        let _ = writeln!(s, "\n## Verdicts\n");
        let names: Vec<&str> = self.readings.iter().map(|r| r.name.as_str()).collect();
        let _ = writeln!(s, "| claim | {} | across readings |", names.join(" | "));
        let _ = writeln!(s, "|---|{}---|", "---|".repeat(names.len()));
        for (c, row) in self.rows.iter().enumerate() {
            let first = &row[0];
            let cells: Vec<&str> = row.iter().map(|x| x.verdict.as_str()).collect();
            let _ = writeln!(
                s,
                "| {}: {} | {} | {} |",
                first.figure,
                first.claim,
                cells.join(" | "),
                self.robustness(c).as_str()
            );
        }
        let counts: Vec<String> = (0..self.readings.len())
            .map(|r| format!("{}/{}", self.holds(r), self.rows.len()))
            .collect();
        let _ = writeln!(s, "| **claims that hold** | {} | |", counts.join(" | "));
        let best_readings = self.best();
        let most = best_readings.first().map(|&r| self.holds(r)).unwrap_or(0);
        let best: Vec<&str> = best_readings
            .iter()
            .map(|&r| self.readings[r].name.as_str())
            .collect();
        let _ = writeln!(
            s,
            "\nThe reading that satisfies the most claims: {} ({most} of {}).\n",
            best.join(", "),
            self.rows.len()
        );
        for class in [Robustness::Robust, Robustness::Some, Robustness::None] {
            let claims: Vec<String> = (0..self.rows.len())
                .filter(|&c| self.robustness(c) == class)
                .map(|c| self.rows[c][0].figure.clone())
                .collect();
            let list = if claims.is_empty() {
                "none".to_string()
            } else {
                claims.join(", ")
            };
            let _ = writeln!(s, "- {}: {list}", capitalised(class.as_str()));
        }
        s
    }
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(figure: &str, verdict: Verdict) -> Claim {
        Claim {
            figure: figure.into(),
            claim: "c".into(),
            rule: "r".into(),
            measured: "m".into(),
            effects: Vec::new(),
            replicates: None,
            verdict,
        }
    }

    fn atlas(rows: Vec<Vec<Verdict>>) -> Atlas {
        let n = rows[0].len();
        Atlas {
            readings: (0..n)
                .map(|r| Reading {
                    name: format!("r{r}"),
                    what: "w".into(),
                    dir: PathBuf::new(),
                })
                .collect(),
            rows: rows
                .into_iter()
                .enumerate()
                .map(|(c, v)| {
                    v.into_iter()
                        .map(|v| claim(&format!("Fig {c}"), v))
                        .collect()
                })
                .collect(),
        }
    }

    #[test]
    fn classes_counts_and_the_best_reading() {
        use Verdict::*;
        let a = atlas(vec![
            vec![Holds, Holds, Holds],
            vec![Holds, Differs, Undecided],
            vec![Differs, Undecided, NoData],
            vec![Differs, Holds, Holds],
        ]);
        assert_eq!(a.robustness(0), Robustness::Robust);
        assert_eq!(a.robustness(1), Robustness::Some);
        assert_eq!(a.robustness(2), Robustness::None);
        assert_eq!(a.robustness(3), Robustness::Some);
        assert_eq!((a.holds(0), a.holds(1), a.holds(2)), (2, 2, 2));
        assert_eq!(a.best(), vec![0, 1, 2]);
        let md = a.markdown();
        assert!(md.contains("| Fig 0: c | holds | holds | holds | holds under every reading |"));
        assert!(md.contains("| **claims that hold** | 2/4 | 2/4 | 2/4 | |"));
        assert!(md.contains("- Holds under every reading: Fig 0"));
        assert!(md.contains("- Holds under some: Fig 1, Fig 3"));
        assert!(md.contains("- Holds under none: Fig 2"));
        let b = atlas(vec![vec![Holds, Differs], vec![Holds, Holds]]);
        assert_eq!(b.best(), vec![0]);
        assert!(b
            .markdown()
            .contains("satisfies the most claims: r0 (2 of 2)"));
    }

    #[test]
    fn no_data_everywhere_is_no_claim_held() {
        let dir = std::env::temp_dir().join(format!("axonjam-atlas-empty-{}", std::process::id()));
        let a = Atlas::judge(
            vec![Reading {
                name: "literal".into(),
                what: "nothing".into(),
                dir: dir.clone(),
            }],
            &["fig2", "fig4"],
        );
        assert!(!a.rows.is_empty());
        for c in 0..a.rows.len() {
            assert_eq!(a.verdict(c, 0), Verdict::NoData);
            assert_eq!(a.robustness(c), Robustness::None);
        }
    }
}
