//! The files of a batch: a manifest CSV (`file,pressure_bar[,label]`,
//! paths relative to the manifest) or files whose names carry the pressure
//! (`tyre_2.0bar.csv`), each an entry with a label, a unique directory
//! name, its origin for messages and its pressure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One file of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchEntry {
    /// The label as the user wrote it (the manifest's `label` cell, else the
    /// file's stem); the summary keeps it verbatim.
    pub label: String,
    /// Output directory name, unique within the batch (`[A-Za-z0-9._-]`, not
    /// starting with `.`): [`safe_label`] of the label, `-2`, `-3`, … on repeats.
    pub dir: String,
    /// Where the entry comes from, for messages: `MANIFEST:LINE`, or the file
    /// as given on the command line.
    pub origin: String,
    /// Path to read.
    pub path: PathBuf,
    /// The file as the user wrote it (manifest cell or argument).
    pub file: String,
    /// Inflation pressure, bar (gauge, as the paper); NaN when unknown
    /// (then `error` says why).
    pub pressure_bar: f64,
    /// A problem found before fitting (no pressure in the file name, a
    /// pressure out of range): the file becomes a failed row with this error
    /// and is not read.
    pub error: Option<String>,
}

/// Pressure in bar from a file name such as `smooth_2.0bar.csv`,
/// `p2,5bar.uff` or `tyre-3bar-run2.csv`: the number (digits, `.` or `,` as
/// decimal mark) right before the last `bar` (any case) that has one.
pub fn pressure_from_name(name: &str) -> Option<f64> {
    let lower = name.to_ascii_lowercase();
    let bytes = lower.as_bytes();
    let mut found = None;
    let mut from = 0;
    while let Some(i) = lower[from..].find("bar") {
        let at = from + i;
        let mut s = at;
        while s > 0
            && (bytes[s - 1].is_ascii_digit() || bytes[s - 1] == b'.' || bytes[s - 1] == b',')
        {
            s -= 1;
        }
        let num = lower[s..at].replace(',', ".");
        let num = num.trim_start_matches('.');
        if let Ok(v) = num.parse::<f64>() {
            if v.is_finite() && v >= 0.0 {
                found = Some(v);
            }
        }
        from = at + 3;
    }
    found
}

/// A directory-safe label: characters outside `[A-Za-z0-9._-]` become `_`;
/// empty or dot-only labels become `file`; a label starting with `.` gets a
/// `_` in front (no hidden directory).
pub fn safe_label(text: &str) -> String {
    let s: String = text
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.chars().all(|c| c == '.') {
        "file".into()
    } else if s.starts_with('.') {
        format!("_{s}")
    } else {
        s
    }
}

/// Make the directory names unique by appending `-2`, `-3`, … to repeats
/// (compared without case, for case-insensitive file systems). Returns one
/// warning per renamed entry, naming it and the entry that has the name.
fn uniquify(entries: &mut [BatchEntry]) -> Vec<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut warnings = Vec::new();
    for i in 0..entries.len() {
        let base = entries[i].dir.clone();
        let mut k = 1;
        let mut holder = None;
        while let Some(&j) = seen.get(&entries[i].dir.to_lowercase()) {
            holder.get_or_insert(j);
            k += 1;
            entries[i].dir = format!("{base}-{k}");
        }
        seen.insert(entries[i].dir.to_lowercase(), i);
        if let Some(j) = holder {
            let (e, other) = (&entries[i], &entries[j]);
            let why = if e.label == other.label {
                format!("label `{}` repeats the label of {}", e.label, other.origin)
            } else {
                format!(
                    "label `{}` gives the same directory name (`{base}`) as {} (label `{}`)",
                    e.label, other.origin, other.label
                )
            };
            warnings.push(format!(
                "{}: {why}; its report goes to `{}/` (the summary keeps the label; simulate and modes choose it by label `{}`)",
                e.origin, e.dir, e.dir
            ));
        }
    }
    warnings
}

fn check_pressure(p: f64, where_: &str) -> Result<f64> {
    if p.is_finite() && (0.0..=100.0).contains(&p) {
        Ok(p)
    } else {
        Err(Error::Data(format!(
            "{where_}: pressure {p} bar is not between 0 and 100 bar"
        )))
    }
}

/// Read a manifest: CSV with a header holding `file` and `pressure_bar` (and
/// optionally `label`); `#` lines are comments. Relative paths are resolved
/// against the manifest's directory. A row without a file, or whose pressure
/// is missing, not a number or out of range, is an entry with `error` set
/// (naming the manifest line; its pressure NaN): a failed row, the others are
/// still fitted. Errors: an unreadable manifest, a header without `file` and
/// `pressure_bar`, invalid CSV, no rows. Also returns the warnings of
/// `uniquify` (repeated labels).
pub fn read_manifest(path: &Path) -> Result<(Vec<BatchEntry>, Vec<String>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut rd = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let headers: Vec<String> = rd
        .headers()
        .map_err(|e| Error::parse(path, Some(1), format!("invalid CSV header: {e}")))?
        .iter()
        .map(|h| h.to_ascii_lowercase())
        .collect();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (Some(fc), Some(pc)) = (col("file"), col("pressure_bar")) else {
        return Err(Error::parse(
            path,
            Some(1),
            format!(
                "the header must name the columns `file` and `pressure_bar` (optional `label`), found `{}`",
                headers.join(",")
            ),
        ));
    };
    let lc = col("label");
    let base = path.parent().unwrap_or(Path::new(""));
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            Error::parse(path, line, format!("invalid CSV: {e}"))
        })?;
        let line = rec.position().map(|p| p.line() as usize);
        if rec.iter().all(|c| c.is_empty()) {
            continue;
        }
        let origin = match line {
            Some(l) => format!("{}:{l}", path.display()),
            None => path.display().to_string(),
        };
        let file = rec.get(fc).unwrap_or("").to_string();
        let ptext = rec.get(pc).unwrap_or("");
        // a bad row is a failed row with its error, not the end of the batch
        let checked: std::result::Result<f64, String> = if file.is_empty() {
            Err(Error::parse(path, line, "missing file").to_string())
        } else if ptext.is_empty() {
            Err(Error::parse(path, line, "missing pressure_bar").to_string())
        } else {
            match ptext.parse::<f64>() {
                Ok(p) => check_pressure(p, &origin).map_err(|e| e.to_string()),
                Err(_) => Err(Error::parse(
                    path,
                    line,
                    format!("pressure_bar `{ptext}` is not a number"),
                )
                .to_string()),
            }
        };
        let (pressure_bar, error) = match checked {
            Ok(p) => (p, None),
            Err(e) => (f64::NAN, Some(e)),
        };
        let fpath = Path::new(&file);
        let resolved = if fpath.is_absolute() {
            fpath.to_path_buf()
        } else {
            base.join(fpath)
        };
        let label = match lc.and_then(|i| rec.get(i)).filter(|l| !l.is_empty()) {
            Some(l) => l.to_string(),
            None => fpath
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| file.clone()),
        };
        out.push(BatchEntry {
            dir: safe_label(&label),
            label,
            origin,
            path: resolved,
            file,
            pressure_bar,
            error,
        });
    }
    if out.is_empty() {
        return Err(Error::parse(path, None, "the manifest lists no files"));
    }
    let warnings = uniquify(&mut out);
    Ok((out, warnings))
}

/// Entries from file names carrying the pressure (`*_2.0bar.*`); labelled by
/// file stem. A name without a pressure, or with one out of range, gives an
/// entry with `error` set (a failed row: the other files are still fitted).
/// Errors: no file given. Also returns the warnings of `uniquify` (two
/// files with the same stem).
pub fn entries_from_names(files: &[PathBuf]) -> Result<(Vec<BatchEntry>, Vec<String>)> {
    if files.is_empty() {
        return Err(Error::InvalidOption {
            option: "files",
            value: None,
            why: "no files to fit: give a manifest or the files".into(),
        });
    }
    let mut out = Vec::new();
    for f in files {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (pressure_bar, error) = match pressure_from_name(&name) {
            None => (
                f64::NAN,
                Some(format!(
                    "{}: no pressure in the file name (expected e.g. tyre_2.0bar.csv); use a manifest",
                    f.display()
                )),
            ),
            Some(p) => match check_pressure(p, &f.display().to_string()) {
                Ok(p) => (p, None),
                Err(e) => (p, Some(e.to_string())),
            },
        };
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or(name);
        out.push(BatchEntry {
            dir: safe_label(&stem),
            label: stem,
            origin: f.display().to_string(),
            path: f.clone(),
            file: f.display().to_string(),
            pressure_bar,
            error,
        });
    }
    let warnings = uniquify(&mut out);
    Ok((out, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn pressure_in_names() {
        assert_eq!(pressure_from_name("smooth_2.0bar.csv"), Some(2.0));
        assert_eq!(pressure_from_name("tyre-3bar-run2.uff"), Some(3.0));
        assert_eq!(pressure_from_name("p2,5BAR.csv"), Some(2.5));
        assert_eq!(pressure_from_name("barrel_1.5bar.csv"), Some(1.5));
        assert_eq!(pressure_from_name("tyre.csv"), None);
        assert_eq!(pressure_from_name("bar.csv"), None);
    }

    fn entry(label: &str, origin: &str) -> BatchEntry {
        BatchEntry {
            label: label.into(),
            dir: safe_label(label),
            origin: origin.into(),
            path: "a".into(),
            file: "a".into(),
            pressure_bar: 1.0,
            error: None,
        }
    }

    #[test]
    fn labels_are_safe_and_unique() {
        assert_eq!(safe_label("a b/../c"), "a_b_.._c");
        assert_eq!(safe_label(".."), "file");
        assert_eq!(safe_label(""), "file");
        // no hidden directory
        assert_eq!(safe_label("../../escaped"), "_.._.._escaped");
        assert_eq!(safe_label(".hidden"), "_.hidden");
        assert_eq!(safe_label("<b>one</b>&amp"), "_b_one__b__amp");
        let mut e = vec![
            entry("x", "m.csv:2"),
            entry("x", "m.csv:3"),
            entry("X", "m.csv:4"),
            entry("a b", "m.csv:5"),
            entry("a_b", "m.csv:6"),
        ];
        let w = uniquify(&mut e);
        let dirs: Vec<&str> = e.iter().map(|e| e.dir.as_str()).collect();
        assert_eq!(dirs, ["x", "x-2", "X-3", "a_b", "a_b-2"]);
        // the labels are untouched
        assert_eq!(e[2].label, "X");
        assert_eq!(e[3].label, "a b");
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(
            w[0].starts_with(
                "m.csv:3: label `x` repeats the label of m.csv:2; its report goes to `x-2/`"
            ),
            "{w:?}"
        );
        assert!(
            w[2].starts_with(
                "m.csv:6: label `a_b` gives the same directory name (`a_b`) as m.csv:5 (label `a b`); its report goes to `a_b-2/`"
            ),
            "{w:?}"
        );
    }
}
