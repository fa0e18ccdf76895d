//! The robustness atlas as a figure: claims as rows, readings of the protocol as columns, each
//! cell its verdict's colour ([`axonjam_analysis::claims::Atlas`]).

use super::chart::{Figure, GridPanel, Panel};
use super::style::ANTEROGRADE;
use axonjam_analysis::claims::{Atlas, Verdict};
use plotters::style::RGBColor;

/// The verdicts in legend order, with their colours.
const VERDICTS: [(Verdict, RGBColor); 4] = [
    (Verdict::Holds, ANTEROGRADE),
    (Verdict::Differs, RGBColor(0xb8, 0x4a, 0x3e)),
    (Verdict::Undecided, RGBColor(0xe6, 0xc2, 0x5a)),
    (Verdict::NoData, RGBColor(0xdd, 0xdd, 0xdd)),
];

/// The atlas figure `atlas` (`atlas.png`, `atlas.svg`).
pub fn atlas_figure(atlas: &Atlas) -> Figure {
    let index = |v: Verdict| VERDICTS.iter().position(|(w, _)| *w == v).unwrap_or(3);
    let rows = atlas
        .rows
        .iter()
        .map(|row| {
            let c = &row[0];
            let mut claim: String = c.claim.chars().take(34).collect();
            if c.claim.chars().count() > 34 {
                claim.push('…');
            }
            format!("{}: {claim}", c.figure)
        })
        .collect();
    let cells = atlas
        .rows
        .iter()
        .map(|row| row.iter().map(|c| index(c.verdict)).collect())
        .collect();
    Figure::single(
        "atlas",
        Panel::Grid(GridPanel {
            title: "Claims under each reading of the protocol".into(),
            columns: atlas.readings.iter().map(|r| r.name.clone()).collect(),
            rows,
            cells,
            legend: VERDICTS
                .iter()
                .map(|(v, c)| (v.as_str().to_string(), *c))
                .collect(),
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use axonjam_analysis::claims::{Claim, Reading};
    use std::path::PathBuf;

    #[test]
    fn cells_follow_the_verdicts_and_the_figure_is_sized_to_the_table() {
        let claim = |v| Claim {
            figure: "Fig 2D".into(),
            claim: "relief time rises with density, and a long tail of words".into(),
            rule: String::new(),
            measured: String::new(),
            effects: Vec::new(),
            replicates: None,
            verdict: v,
        };
        let reading = |n: &str| Reading {
            name: n.into(),
            what: String::new(),
            dir: PathBuf::new(),
        };
        let atlas = Atlas {
            readings: vec![reading("literal"), reading("exit=far")],
            rows: vec![
                vec![claim(Verdict::Holds), claim(Verdict::Undecided)],
                vec![claim(Verdict::Differs), claim(Verdict::NoData)],
            ],
        };
        let fig = atlas_figure(&atlas);
        let Panel::Grid(g) = &fig.panels[0] else {
            panic!("not a grid")
        };
        assert_eq!(g.cells, vec![vec![0, 2], vec![1, 3]]);
        assert_eq!(g.rows[0], "Fig 2D: relief time rises with density, an…");
        assert_eq!(fig.size(), g.size());
        let dir = tempfile::tempdir().unwrap();
        let paths = fig.save(dir.path()).unwrap();
        assert!(paths
            .iter()
            .all(|p| std::fs::metadata(p).unwrap().len() > 1000));
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        for text in ["exit", "=far", "holds", "undecided", "no data"] {
            assert!(svg.contains(text), "{text} missing");
        }
    }
}
