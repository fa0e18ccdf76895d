//! Numbers and values on one line, for messages and written files.

use toml::Value;

/// A float as TOML writes it, round-trip exact (`1e-19`, `0.001`, `30.0`, `inf`, `nan`).
pub(super) fn fmt_float(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:e}")
    } else {
        format!("{x:?}")
    }
}

/// A number with 6 significant digits, for derived quantities in messages.
pub(super) fn fmt_sig(x: f64) -> String {
    if !x.is_finite() {
        return fmt_float(x);
    }
    let s = format!("{x:.5e}");
    // Parse back to get the shortest representation of the rounded value.
    match s.parse::<f64>() {
        Ok(v) => {
            let short = format!("{v}");
            if short.len() <= 12 {
                short
            } else {
                format!("{v:e}")
            }
        }
        Err(_) => s,
    }
}

/// A string without control characters, at most `max` characters.
fn truncate(s: &str, max: usize) -> String {
    let mut out: String = s.chars().take(max).collect();
    if s.chars().count() > max {
        out.push('…');
    }
    out
}

pub(super) fn printable(s: &str) -> String {
    truncate(&s.escape_debug().to_string(), 60)
}

/// A value on one line, shortened (for messages).
pub(super) fn short_value(v: &Value) -> String {
    let full = one_line(v, 0);
    truncate(&full, 80)
}

pub(super) fn one_line(v: &Value, depth: usize) -> String {
    if depth > 4 {
        return "…".to_string();
    }
    match v {
        Value::String(s) => format!("\"{}\"", truncate(&s.escape_debug().to_string(), 60)),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => fmt_float(*f),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) => {
            let items: Vec<String> = a.iter().take(8).map(|x| one_line(x, depth + 1)).collect();
            let more = if a.len() > 8 { ", …" } else { "" };
            format!("[{}{more}]", items.join(", "))
        }
        Value::Table(t) => {
            let items: Vec<String> = t
                .iter()
                .take(8)
                .map(|(k, x)| format!("{} = {}", printable(k), one_line(x, depth + 1)))
                .collect();
            let more = if t.len() > 8 { ", …" } else { "" };
            format!("{{ {}{more} }}", items.join(", "))
        }
    }
}

/// `" unit"`, or nothing for a unitless key.
pub(super) fn with_unit(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}
