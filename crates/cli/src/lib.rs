//! The pipeline behind the `axonjam` command: runs into their directories (checkpoints, resume,
//! extend), sweeps, the paper's reproduction, plots, renders and benchmarks. The binary parses
//! the command line into these modules' argument structs; the Python package calls the same
//! functions, so a run from either writes the same files.
// The doc comments of the argument structs are the `--help` text, printed as written: `<NAME>`
// and `[base]` there are placeholders and TOML tables, not HTML or intra-doc links.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

pub mod adaptive;
pub mod atlas;
pub mod bench;
pub mod collect;
pub mod forces;
pub mod kymograph;
pub mod leaks;
pub mod movies;
pub mod plot;
pub mod render;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod sweep;
pub mod workers;

/// Prints a line to stdout; a closed pipe (`axonjam bench | head -1`) ends the output quietly
/// instead of panicking. Returns whether the reader is still there.
pub fn emit(line: &str) -> anyhow::Result<bool> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{line}").and_then(|_| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e.into()),
    }
}
