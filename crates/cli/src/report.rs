//! Where the pipeline's messages go: warnings to stderr and one-line results to stdout, unless
//! a host takes them (the Python package turns them into `warnings.warn` and `print`, so that
//! a notebook shows them and a program can filter or redirect them).

use std::sync::OnceLock;

/// What a message is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Something the user should know that does not stop the work (a leaked bead under
    /// `leak_policy = "warn"`, a failed run of a sweep).
    Warning,
    /// A result line (a sweep's summary, the reproduction's steps).
    Info,
}

type Sink = Box<dyn Fn(Level, &str) + Send + Sync>;

static SINK: OnceLock<Sink> = OnceLock::new();

/// Sends every later message to `sink` instead of stderr and stdout (once per process; a
/// second call is ignored and returns false).
pub fn set_sink(sink: impl Fn(Level, &str) + Send + Sync + 'static) -> bool {
    SINK.set(Box::new(sink)).is_ok()
}

fn send(level: Level, message: &str) {
    match (SINK.get(), level) {
        (Some(sink), _) => sink(level, message),
        (None, Level::Warning) => eprintln!("{message}"),
        (None, Level::Info) => println!("{message}"),
    }
}

/// A warning (stderr, or the host's sink).
pub fn warn(message: &str) {
    send(Level::Warning, message);
}

/// A result line (stdout, or the host's sink).
pub fn info(message: &str) {
    send(Level::Info, message);
}
