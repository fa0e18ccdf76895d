//! The Markdown report `REPRODUCTION.md`: the claims table ([`evaluate`]) and the
//! protocol-sensitivity table of the `protocol` preset.

use super::data::{
    close, load_preset, no_summary, PointStats, Preset, CHAIN, DENSITY, EXIT, INJECTION_SPACING,
    PRESETS, STOP_GENERATION,
};
use super::effect::{rmst_difference, Rule};
use super::rules::{Verdict, MIN_REPLICATES};
use super::spec::evaluate;
use crate::bootstrap::{expanded_level, RESAMPLES, SEED};
use axonjam_io::results::RunConditions;
use axonjam_io::sweep::run_dir_name;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Name of the report file.
pub const REPORT_FILE: &str = "REPRODUCTION.md";

/// One combination of the protocol study with its two trends.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolRow {
    pub stop_generation: String,
    pub exit: String,
    pub spacing_s_per_bead: f64,
    /// Kaplan–Meier and τ_c text at 0.3, 0.6, 0.9 φmax (N = 5), and N = 1 at 0.9.
    pub cells: Vec<String>,
    /// Relief time rising with density: RMST(0.6) − RMST(0.3) > 0 and RMST(0.9) − RMST(0.6) > 0.
    pub density_trend: Verdict,
    /// N = 5 faster than N = 1 at 0.9 φmax: RMST(N = 1) − RMST(N = 5) > 0.
    pub chain_trend: Verdict,
    /// The three RMST differences with their 95 % intervals, as text.
    pub effects: Vec<String>,
}

/// The protocol combination of a point: stop generation, exit rule, injection spacing (the
/// configuration defaults where the point does not vary them).
fn combination(x: &PointStats) -> (String, String, f64) {
    (
        x.text(STOP_GENERATION).unwrap_or("generated").to_string(),
        x.text(EXIT).unwrap_or("any").to_string(),
        x.num(INJECTION_SPACING).unwrap_or(0.01),
    )
}

/// The protocol-sensitivity table (`protocol` preset), one row per combination.
pub fn protocol_rows(p: &Preset) -> Vec<ProtocolRow> {
    let mut combos: Vec<(String, String, f64)> = Vec::new();
    for x in &p.points {
        let key = combination(x);
        if !combos.contains(&key) {
            combos.push(key);
        }
    }
    combos
        .into_iter()
        .map(|(sg, ex, sp)| {
            let pts: Vec<&PointStats> = p
                .points
                .iter()
                .filter(|x| {
                    let (g, e, s) = combination(x);
                    g == sg && e == ex && close(s, sp)
                })
                .collect();
            let find = |d: f64, n: f64| {
                pts.iter()
                    .find(|x| {
                        x.num(DENSITY).is_some_and(|v| close(v, d))
                            && x.num(CHAIN).is_some_and(|v| close(v, n))
                    })
                    .copied()
            };
            let conds = [(0.3, 5.0), (0.6, 5.0), (0.9, 5.0), (0.9, 1.0)];
            let found: Vec<Option<&PointStats>> = conds.iter().map(|&(d, n)| find(d, n)).collect();
            let cells = found
                .iter()
                .map(|x| x.map(|x| x.km_text()).unwrap_or("—".into()))
                .collect();
            let diff = |a: usize, b: usize, label: &str| match (found[a], found[b]) {
                (Some(x), Some(y)) => rmst_difference(label, x, y, Rule::Above(0.0)),
                _ => None,
            };
            let parts = [
                diff(0, 1, "RMST(0.6) − RMST(0.3)"),
                diff(1, 2, "RMST(0.9) − RMST(0.6)"),
                diff(2, 3, "RMST(N=1) − RMST(N=5)"),
            ];
            let verdict = |p: &[Option<super::effect::Effect>]| {
                if p.iter().any(|e| e.is_none()) {
                    Verdict::NoData
                } else {
                    Verdict::all(p.iter().flatten().map(|e| e.verdict()))
                }
            };
            let density_trend = verdict(&parts[..2]);
            let chain_trend = verdict(&parts[2..]);
            let effects = parts.iter().flatten().map(|e| e.text()).collect();
            ProtocolRow {
                stop_generation: sg,
                exit: ex,
                spacing_s_per_bead: sp,
                cells,
                density_trend,
                chain_trend,
                effects,
            }
        })
        .collect()
}

/// The complete runs of the presets under `root` and those of them with a bead outside the
/// membrane at some sample (`max_leaked_beads` of `conditions.csv` > 0): (preset, run
/// directory, the largest count at one sample).
pub fn leaked_runs(root: &Path) -> (usize, Vec<(String, String, usize)>) {
    let mut complete = 0;
    let mut leaked = Vec::new();
    for preset in PRESETS {
        let Ok(table) = RunConditions::read(&root.join(preset)) else {
            continue;
        };
        complete += table.rows.len();
        for r in &table.rows {
            if let Some(n) = r.row.max_leaked_beads.filter(|&n| n > 0) {
                let dir = run_dir_name(r.point, r.row.replicate);
                leaked.push((preset.to_string(), dir, n));
            }
        }
    }
    (complete, leaked)
}

/// The report's paragraph on leaked runs.
fn leak_section(root: &Path) -> String {
    let (complete, leaked) = leaked_runs(root);
    if leaked.is_empty() {
        return format!(
            "No bead was outside the membrane at any sample of the {complete} complete runs.\n"
        );
    }
    let list: Vec<String> = leaked
        .iter()
        .map(|(p, d, n)| format!("`{p}/{d}` ({n})"))
        .collect();
    format!(
        "{} of the {complete} complete runs had beads outside the membrane (`run.leak_policy` \
         \"warn\", the default on a deformable axon, let them finish; the largest number \
         outside at one sample in parentheses): {}.\n",
        leaked.len(),
        list.join(", ")
    )
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The whole report as Markdown. `header`: lines placed under the title (how it was produced).
pub fn report(root: &Path, header: &str) -> String {
    let claims = evaluate(root);
    let mut s = String::from("# Reproduction of the paper's claims\n\n");
    if !header.is_empty() {
        s.push_str(header.trim_end());
        s.push_str("\n\n");
    }
    let count = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    let _ = writeln!(
        s,
        "{} claims: {} hold, {} differ, {} undecided, {} without data.\n",
        claims.len(),
        count(Verdict::Holds),
        count(Verdict::Differs),
        count(Verdict::Undecided),
        count(Verdict::NoData)
    );
    s.push_str(
        "How to read the numbers. Means are over the complete replicates of a condition. A \
         replicate *jammed* if ⟨|v_x|⟩ fell below 0.95 v0 at a sample after t = 0; its relief \
         time is the first time after the minimum of ⟨|v_x|⟩ at which ⟨|v_x|⟩ ≥ 0.95 v0, and a \
         jammed replicate that never gets there within t_max is *unrelieved*. \"relieved k/n\" \
         is the relieved fraction of the jammed replicates (\"k/j jammed of n\" when some never \
         jammed; those have no relief time and are left out of the relief statistics); \"τ̄ … \
         over relieved\" is the mean (± sample std) **over the relieved replicates only**; τ_c = \
         f·τ̄ + (1 − f)·t_max counts every unrelieved replicate as t_max (a lower bound of the \
         true mean). Relief times are judged as censored time-to-event data: a jammed replicate \
         that never relieved is censored at its run's t_max. \"KM median M [lo, hi]\" is the \
         Kaplan–Meier median relief time with its Brookmeyer–Crowley 95 % interval (log-log \
         transform, Greenwood variance; \"> t_max\": the curve stays above ½, the median is not \
         reached); \"RMST r ± se\" is the Kaplan–Meier restricted mean up to t_max with its \
         standard error, which with every censoring at t_max equals τ_c; trends and ratios of \
         relief times use the RMST, and the log-rank test (χ², p) compares the conditions' \
         curves. S_x is the nematic \
         order (0 by definition without bonds). \"Loaded min S_x\" is the minimum of S_x over \
         the samples with at least half of the run's configured bead count N in the axon \
         (`min_nematic_order_loaded`), which leaves out the filling start and the draining tail \
         where a few beads remain and S_x is noise; the order rows judge it and print the \
         whole-run minimum next to it. SF is the shape factor at that minimum. Kendall τ is the \
         rank correlation (+1: strictly rising, −1: strictly falling). Fig 5G, H fit a sigmoid \
         in log10 k to τ_c of the rates k > 0 (Levenberg–Marquardt, `axonjam_analysis::fit`; the \
         plots' fig5g/h_sigmoid.json fit the relieved replicates instead, so their numbers \
         differ); R² is on the condition means, the slope is dτ/dlog10 k at the midpoint, SE \
         the pooled standard error of τ_c over the replicates; with 5 rates and 4 parameters \
         R² alone is a weak test, hence the shape conditions.\n\n",
    );
    let _ = write!(
        s,
        "Verdicts. Every rule is applied to 95 % intervals, listed under *effect [95 % interval]* \
         with how each was made: *bootstrap* = stratified expanded-percentile bootstrap over the \
         replicates of each condition ({RESAMPLES} resamples, seed {SEED:#x}; quantile levels \
         {:.2} % and {:.2} % at 10 replicates), *KM* = Kaplan–Meier RMST with its standard \
         error (normal interval; a ratio on the log scale), *bound* = a conservative normal \
         interval, *exact* = a configuration value. An effect **holds** when its whole interval \
         lies on the rule's side of the threshold, **differs** when it lies entirely on the \
         other side, and is **undecided** when it straddles the threshold or a condition has \
         fewer than {MIN_REPLICATES} replicates; a claim holds when \
         all its effects hold, differs when one differs, else is undecided. *n* is the number \
         of replicates of its conditions (jammed ones for relief times; min–max).\n\n",
        100.0 * expanded_level(10),
        100.0 * (1.0 - expanded_level(10))
    );
    s.push_str(
        "After the minimum (Fig 3B, S2, S3): \"S_x end\" and \"SF end\" are the means over the \
         last 2 s of the plateau after the loaded minimum, which ends at the last sample holding \
         90 % of the most beads present since the minimum (`nematic_order_end_loaded`, \
         `shape_factor_end_loaded`: the order and shape a run recovered, or kept, before chains \
         began to leave the axon, which shortens them and their SF, or the run ended); \"recovery\" is S_x end − loaded min S_x; \"loaded SF\" and \
         \"tail\" are the mean SF over the loaded window and over the draining tail after it \
         (only runs whose axon drained within t_max have a tail). \"Stalled\" (Fig 6C) is the \
         time after t = 0 with ⟨|v_x|⟩ < 0.95 v0 (`stalled_s`), at most t_max and so never \
         censored.\n\n",
    );
    s.push_str(
        "| panel | claim of the paper | rule | measured | effect [95 % interval] | n | verdict \
         |\n|---|---|---|---|---|---|---|\n",
    );
    for c in &claims {
        let effects = if c.effects.is_empty() {
            "—".to_string()
        } else {
            c.effects
                .iter()
                .map(|e| e.text())
                .collect::<Vec<_>>()
                .join("; ")
        };
        let n = match c.replicates {
            Some((a, b)) if a == b => a.to_string(),
            Some((a, b)) => format!("{a}–{b}"),
            None => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {n} | **{}** |",
            md_escape(&c.figure),
            md_escape(&c.claim),
            md_escape(&c.rule),
            md_escape(&c.measured),
            md_escape(&effects),
            c.verdict.as_str()
        );
    }
    s.push_str("\n## Runs with leaked beads\n\n");
    s.push_str(&leak_section(root));
    s.push_str("\n## Protocol sensitivity (not in the paper)\n\n");
    match load_preset(&root.join("protocol"), "protocol") {
        Err(_) => {
            let _ = writeln!(s, "No data ({}).", no_summary("protocol"));
        }
        Ok(p) => {
            let rows = protocol_rows(&p);
            s.push_str(
                "Fig 2's densities (N_chain = 5) and Fig 4D's N_chain = 1 vs 5 at 0.9 φmax under \
                 every combination of `protocol.stop_generation`, `protocol.exit` and the \
                 injection spacing (`protocol.injection_interval_s_per_bead`: 0.01 s, the \
                 paper's, and 0.5 s, one chain length per chain, run for 90 s). Trends: \
                 **density** = τ_c(0.3) < τ_c(0.6) < τ_c(0.9); **N** = τ_c(N = 5) < τ_c(N = 1) \
                 at 0.9 φmax, each judged on Kaplan–Meier RMST differences with 95 % intervals \
                 (holds / differs / undecided as in the claims). The defaults are not tuned.\n\n\
                 | stop_generation | exit | spacing (s/bead) | 0.3 φmax, N=5 | 0.6 φmax, N=5 \
                 | 0.9 φmax, N=5 | 0.9 φmax, N=1 | RMST differences [95 % interval] | density \
                 trend | N trend |\n\
                 |---|---|---|---|---|---|---|---|---|---|\n",
            );
            for r in &rows {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | **{}** | **{}** |",
                    r.stop_generation,
                    r.exit,
                    r.spacing_s_per_bead,
                    r.cells.join(" | "),
                    md_escape(&r.effects.join("; ")),
                    r.density_trend.as_str(),
                    r.chain_trend.as_str()
                );
            }
            let both: Vec<String> = rows
                .iter()
                .filter(|r| r.density_trend == Verdict::Holds && r.chain_trend == Verdict::Holds)
                .map(|r| {
                    format!(
                        "({}, {}, {})",
                        r.stop_generation, r.exit, r.spacing_s_per_bead
                    )
                })
                .collect();
            let _ = writeln!(
                s,
                "\nCombinations reproducing both of the paper's trends: {}.",
                if both.is_empty() {
                    "none".to_string()
                } else {
                    both.join(", ")
                }
            );
        }
    }
    s
}

/// Writes `root/REPRODUCTION.md` (atomically) and returns its path.
pub fn write_report(root: &Path, header: &str) -> io::Result<PathBuf> {
    let path = root.join(REPORT_FILE);
    axonjam_io::run_dir::write_atomic(&path, report(root, header).as_bytes())?;
    Ok(path)
}
