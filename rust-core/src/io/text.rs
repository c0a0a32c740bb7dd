//! Helpers shared by the text readers.

use super::IoError;

/// Lines of a text buffer with 1-based numbers; `\r\n` and `\n` both end a line.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix(b"\r").unwrap_or(l)))
}

/// Whitespace-separated tokens of a line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

pub(crate) fn as_str(tok: &[u8]) -> &str {
    std::str::from_utf8(tok).unwrap_or("<non-UTF-8>")
}

pub(crate) fn parse_f64(
    format: &'static str,
    line: usize,
    tok: Option<&[u8]>,
) -> Result<f64, IoError> {
    let tok = tok.ok_or_else(|| {
        IoError::parse(
            format,
            format!("line {line}"),
            "expected a number, found end of line",
        )
    })?;
    as_str(tok).parse::<f64>().map_err(|_| {
        IoError::parse(
            format,
            format!("line {line}"),
            format!("'{}' is not a number", as_str(tok)),
        )
    })
}

pub(crate) fn parse_i64(
    format: &'static str,
    line: usize,
    tok: Option<&[u8]>,
) -> Result<i64, IoError> {
    let tok = tok.ok_or_else(|| {
        IoError::parse(
            format,
            format!("line {line}"),
            "expected an integer, found end of line",
        )
    })?;
    as_str(tok).parse::<i64>().map_err(|_| {
        IoError::parse(
            format,
            format!("line {line}"),
            format!("'{}' is not an integer", as_str(tok)),
        )
    })
}

/// A capacity to reserve for `declared` records when at most `bytes_left /
/// min_record` can exist: a huge declared count is never allocated up front.
pub(crate) fn safe_capacity(declared: usize, bytes_left: usize, min_record: usize) -> usize {
    declared.min(bytes_left / min_record.max(1) + 1)
}

/// Writes an f64 as the shortest text that reads back to the same bits.
pub(crate) fn push_f64(out: &mut Vec<u8>, x: f64) {
    use std::io::Write;
    let _ = write!(out, "{x}");
}
