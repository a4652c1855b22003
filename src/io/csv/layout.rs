//! Layout: the header row (names with units in `[...]`/`(...)`, or a row of
//! units under the names), each column's role (frequency, real/imaginary
//! part, magnitude, level, phase, coherence, complex values), and from the
//! roles the [`Layout`]: the frequency column and the column groups that
//! hold the values, one FRF each (`Re Y11, Im Y11, Re Y21, Im Y21`: two).

use std::path::Path;

use super::lex::{split_text_line, Lexed};
use super::number::parse_complex;
use crate::error::{Error, Result};
use crate::io::units;

/// One header field: lower-case name tokens and unit text.
#[derive(Debug, Clone)]
pub(super) struct HeaderField {
    /// The field as written (with a units-row unit appended as `[unit]`).
    pub text: String,
    /// Lower-case name tokens.
    pub tokens: Vec<String>,
    /// The same tokens as written (case kept).
    pub words: Vec<String>,
    /// The unit text in brackets, if any.
    pub unit: Option<String>,
}

fn split_name_unit(field: &str) -> (String, Option<String>) {
    let f = field.trim().trim_matches('"').trim();
    let close = match f.chars().last() {
        Some(']') => Some(('[', ']')),
        Some(')') => Some(('(', ')')),
        _ => None,
    };
    if let Some((open, close)) = close {
        let chars: Vec<(usize, char)> = f.char_indices().collect();
        let mut depth = 0;
        for &(pos, c) in chars.iter().rev() {
            if c == close {
                depth += 1;
            } else if c == open {
                depth -= 1;
                if depth == 0 {
                    let name = f[..pos].trim().to_string();
                    let unit = f[pos + open.len_utf8()..f.len() - close.len_utf8()]
                        .trim()
                        .to_string();
                    return (name, Some(unit));
                }
            }
        }
    }
    (f.to_string(), None)
}

pub(super) fn tokens_of(name: &str) -> Vec<String> {
    words_of(name).iter().map(|w| w.to_lowercase()).collect()
}

/// The alphanumeric words of a name as written (case kept).
fn words_of(name: &str) -> Vec<String> {
    name.split(|c: char| !(c.is_alphanumeric() || c == '²'))
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect()
}

/// `s` without its trailing ASCII digits, when it has some and something is
/// left (`re1` → `re`, `y11` → `y`).
fn digit_stem(s: &str) -> Option<&str> {
    let stem = s.trim_end_matches(|c: char| c.is_ascii_digit());
    (stem.len() < s.len() && !stem.is_empty()).then_some(stem)
}

/// Quantity symbols and words that may appear in brackets instead of a unit
/// (`Re(Y)`, `Im(H21)`: a symbol with the indices of its DOFs).
fn is_quantity_symbol(s: &str) -> bool {
    let l = s.trim().to_lowercase();
    let bare = |l: &str| {
        matches!(
            l,
            "y" | "h"
                | "a"
                | "frf"
                | "h1"
                | "h2"
                | "mobility"
                | "accelerance"
                | "receptance"
                | "inertance"
        )
    };
    bare(&l) || digit_stem(&l).is_some_and(|stem| matches!(stem, "y" | "h" | "a" | "frf"))
}

/// What a header column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Freq,
    Re,
    Im,
    Mag,
    Phase,
    Level,
    Coherence,
    Other,
}

const COHERENCE_WORDS: &[&str] = &["coherence", "coh", "gamma2", "γ²", "coh2", "cohere"];
const PHASE_WORDS: &[&str] = &["phase", "phi", "arg", "angle", "ph", "pha"];
const RE_WORDS: &[&str] = &["re", "real"];
const IM_WORDS: &[&str] = &["im", "imag", "imaginary"];
const MAG_WORDS: &[&str] = &[
    "mag",
    "magnitude",
    "abs",
    "amplitude",
    "amp",
    "modulus",
    "mod",
];
const LEVEL_WORDS: &[&str] = &["db", "level", "lvl"];
const FREQ_WORDS: &[&str] = &[
    "f",
    "freq",
    "frequency",
    "frequencies",
    "frequenz",
    "fréquence",
    "frecuencia",
    "hz",
    "fhz",
    "khz",
];
/// Words that say nothing about which FRF a column belongs to.
const NOISE_WORDS: &[&str] = &[
    "part", "of", "value", "values", "deg", "degree", "degrees", "rad", "radian", "radians",
];

/// The role word lists in the order [`role_of`] tries them, with their role.
const ROLE_WORDS: &[(Role, &[&str])] = &[
    (Role::Coherence, COHERENCE_WORDS),
    (Role::Phase, PHASE_WORDS),
    (Role::Re, RE_WORDS),
    (Role::Im, IM_WORDS),
    (Role::Mag, MAG_WORDS),
    (Role::Level, LEVEL_WORDS),
    (Role::Freq, FREQ_WORDS),
];

fn role_of(f: &HeaderField) -> Role {
    if let Some(u) = &f.unit {
        if u.trim().to_lowercase().starts_with("db") {
            return Role::Level;
        }
    }
    // a role word, or (except for the frequency) a role word with the
    // index of its FRF appended (`re1`, `phase2`)
    let has = |role: Role, list: &[&str]| {
        f.tokens.iter().any(|t| {
            list.contains(&t.as_str())
                || (role != Role::Freq && digit_stem(t).is_some_and(|s| list.contains(&s)))
        })
    };
    ROLE_WORDS
        .iter()
        .find(|(role, list)| has(*role, list))
        .map(|(role, _)| *role)
        .unwrap_or(Role::Other)
}

/// The part of a column's name that tells which FRF it belongs to: its words
/// without role words (`Re`, `Phase`, …) and words like `part` or `deg`; a
/// role word with an index keeps the index (`re1` → `1`). `Re Y11` and
/// `Im Y11` both give `Y11`.
fn group_label(f: &HeaderField) -> String {
    let is_word =
        |l: &str| NOISE_WORDS.contains(&l) || ROLE_WORDS.iter().any(|(_, list)| list.contains(&l));
    let mut kept = Vec::new();
    for w in &f.words {
        let l = w.to_lowercase();
        if is_word(&l) {
            continue;
        }
        match digit_stem(&l) {
            Some(stem) if is_word(stem) => kept.push(w[stem.len()..].to_string()),
            _ => kept.push(w.clone()),
        }
    }
    kept.join(" ")
}

/// Phase in radians when the column says so (unit or name), else degrees.
fn phase_is_rad(f: &HeaderField) -> Result<bool> {
    let name_rad = f.tokens.iter().any(|t| t == "rad" || t == "radians");
    match &f.unit {
        Some(u) => match u.trim().to_lowercase().as_str() {
            "rad" | "radian" | "radians" => Ok(true),
            "deg" | "°" | "degree" | "degrees" | "grad" => Ok(false),
            _ => Err(Error::UnknownUnit(u.clone())),
        },
        None => Ok(name_rad),
    }
}

fn strip_brackets(cell: &str) -> &str {
    let t = cell.trim().trim_matches('"').trim();
    let t = t
        .strip_prefix('[')
        .and_then(|x| x.strip_suffix(']'))
        .or_else(|| t.strip_prefix('(').and_then(|x| x.strip_suffix(')')))
        .unwrap_or(t);
    t.trim()
}

/// A cell of a units row: empty, `-`, a unit, a frequency unit, an angle unit or dB.
fn is_unit_cell(cell: &str) -> bool {
    let t = strip_brackets(cell);
    let l = t.to_lowercase();
    t.is_empty()
        || matches!(
            l.as_str(),
            "-" | "deg" | "°" | "rad" | "degree" | "degrees" | "1"
        )
        || l.starts_with("db")
        || units::parse_frequency_unit(t).is_ok()
        || units::parse_dims(t).is_ok()
}

/// The header row of a file: its line, its fields, and whether a row of units
/// under the names was merged into them.
#[derive(Debug, Clone)]
pub(super) struct Header {
    /// The line of the names.
    pub line: usize,
    /// One field per data column.
    pub fields: Vec<HeaderField>,
    /// True when the line after the names is a row of units.
    pub units_row: bool,
}

/// The header of a file: the last text line before the data when it has as
/// many fields as the data (with a row of units under the names merged in);
/// None when there is none. A last text line that looks like a header with
/// another column count is an error naming both lines.
pub(super) fn header(lexed: &Lexed, path: &Path) -> Result<Option<Header>> {
    let text_lines = &lexed.text_lines;
    let Some(&(last_l, hline)) = text_lines.last() else {
        return Ok(None);
    };
    let d = lexed.dialect;
    let ncol = d.columns;
    let mut hl = last_l;
    let mut raw_fields = split_text_line(hline, d.delimiter);
    let mut units_row = false;
    // a row of units under the names (`Frequency,Real,Imag` then `Hz,m/(N s),m/(N s)`)
    if raw_fields.len() == ncol
        && text_lines.len() >= 2
        && raw_fields.iter().all(|f| is_unit_cell(f))
    {
        let (pl, prev) = text_lines[text_lines.len() - 2];
        let names = split_text_line(prev, d.delimiter);
        if names.len() == ncol {
            raw_fields = names
                .iter()
                .zip(&raw_fields)
                .map(|(n, u)| {
                    let u = strip_brackets(u);
                    if u.is_empty() {
                        n.clone()
                    } else {
                        format!("{n} [{u}]")
                    }
                })
                .collect();
            units_row = true;
            hl = pl;
        }
    }
    if raw_fields.len() == ncol {
        let fields = raw_fields
            .into_iter()
            .map(|rf| {
                let (name, mut unit) = split_name_unit(&rf);
                let mut words = words_of(&name);
                if let Some(u) = &unit {
                    if is_quantity_symbol(u) {
                        words.extend(words_of(u));
                        unit = None;
                    }
                }
                HeaderField {
                    text: rf,
                    tokens: words.iter().map(|w| w.to_lowercase()).collect(),
                    words,
                    unit,
                }
            })
            .collect();
        return Ok(Some(Header {
            line: hl,
            fields,
            units_row,
        }));
    }
    let looks_like_header = raw_fields.len() >= 2
        && !hline.contains(':')
        && !hline.contains('=')
        && raw_fields
            .iter()
            .filter(|rf| {
                let (name, unit) = split_name_unit(rf);
                let h = HeaderField {
                    text: (*rf).clone(),
                    tokens: tokens_of(&name),
                    words: Vec::new(),
                    unit,
                };
                role_of(&h) != Role::Other
            })
            .count()
            >= 2;
    if looks_like_header {
        return Err(Error::parse(
            path,
            Some(hl),
            format!(
                "header has {} columns but the data (line {}) has {} ({} delimited)",
                raw_fields.len(),
                d.first_data_line,
                ncol,
                d.delimiter.name()
            ),
        ));
    }
    Ok(None)
}

/// How the complex values of a column group are spread over its columns
/// (0-based column indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Values {
    /// `Y = re + i im`.
    ReIm {
        /// The real-part column.
        re: usize,
        /// The imaginary-part column.
        im: usize,
    },
    /// `Y = |Y| e^{iφ}`.
    MagPhase {
        /// The magnitude column.
        mag: usize,
        /// The phase column.
        phase: usize,
        /// True when the phase is in radians (else degrees).
        rad: bool,
    },
    /// `|Y| = ref·10^{L/20}`, phase φ.
    DbPhase {
        /// The level (dB) column.
        db: usize,
        /// The phase column.
        phase: usize,
        /// True when the phase is in radians (else degrees).
        rad: bool,
    },
    /// One column of complex numbers (`a+bj`).
    Complex {
        /// The column.
        col: usize,
    },
}

impl Values {
    /// The columns whose header may give the unit and quantity of the values.
    pub(super) fn unit_columns(self) -> Vec<usize> {
        match self {
            Values::ReIm { re, im } => vec![re, im],
            Values::MagPhase { mag, .. } => vec![mag],
            Values::DbPhase { db, .. } => vec![db],
            Values::Complex { col } => vec![col],
        }
    }

    /// Every column of the values (0-based), in the order of the fields.
    pub fn columns(self) -> Vec<usize> {
        match self {
            Values::ReIm { re, im } => vec![re, im],
            Values::MagPhase { mag, phase, .. } => vec![mag, phase],
            Values::DbPhase { db, phase, .. } => vec![db, phase],
            Values::Complex { col } => vec![col],
        }
    }

    /// The representation's name in `labels["columns"]`.
    pub fn describe(self) -> &'static str {
        match self {
            Values::ReIm { .. } => "re/im",
            Values::MagPhase { rad: false, .. } => "magnitude/phase (deg)",
            Values::MagPhase { rad: true, .. } => "magnitude/phase (rad)",
            Values::DbPhase { rad: false, .. } => "level (dB)/phase (deg)",
            Values::DbPhase { rad: true, .. } => "level (dB)/phase (rad)",
            Values::Complex { .. } => "complex",
        }
    }
}

/// One FRF's columns: its values and, when present, its coherence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnGroup {
    /// How the values are spread over the columns.
    pub values: Values,
    /// The coherence column (0-based).
    pub coherence: Option<usize>,
    /// What tells this group from the others in a file with several: its
    /// columns' shared name without `Re`/`Im`/`Mag`/`Phase` (`Y11` from
    /// `Re Y11`, `Im Y11`); None for a file's only group or unnamed groups.
    pub name: Option<String>,
}

/// The frequency column and its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyColumn {
    /// The column (0-based).
    pub column: usize,
    /// Factor from the column's unit to Hz (`kHz`: 1000).
    pub scale_to_hz: f64,
}

/// The column layout of a delimited file.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The line of the header row (None: a headerless file read by column count).
    pub header_line: Option<usize>,
    /// The header fields as written (empty when headerless).
    pub header: Vec<String>,
    /// True when a row of units under the names was merged into the header.
    pub units_row: bool,
    /// The frequency column; None when the grid comes from `f0`/`df` or is given.
    pub frequency: Option<FrequencyColumn>,
    /// The column groups of the values, one FRF each.
    pub groups: Vec<ColumnGroup>,
    /// Columns ignored and why, in column order.
    pub warnings: Vec<String>,
}

/// True when the first data line's field `i` is a complex number (not a real).
fn first_is_complex(lexed: &Lexed, i: usize) -> bool {
    let f = lexed.first_fields[i];
    let f = if lexed.dialect.decimal_comma {
        f.replace(',', ".")
    } else {
        f.to_string()
    };
    f.parse::<f64>().is_err() && parse_complex(&f).is_some()
}

/// The layout of a file from its header (see [`header`]) or, without one,
/// from its column count: 3 columns are frequency, real, imaginary; 2 with a
/// complex second are frequency and complex values; 1 complex column has its
/// grid from `f0`/`df`. Ambiguous or missing columns are errors naming the
/// header line.
pub(super) fn columns(header: Option<&Header>, lexed: &Lexed, path: &Path) -> Result<Layout> {
    match header {
        Some(h) => from_header(h, lexed, path),
        None => headerless(lexed, path),
    }
}

fn headerless(lexed: &Lexed, path: &Path) -> Result<Layout> {
    let d = lexed.dialect;
    let ncol = d.columns;
    let complex_cols: Vec<usize> = (0..ncol).filter(|&i| first_is_complex(lexed, i)).collect();
    let (frequency, values) = match (ncol, complex_cols.as_slice()) {
        (3, []) => (Some(0), Values::ReIm { re: 1, im: 2 }),
        (2, [1]) => (Some(0), Values::Complex { col: 1 }),
        (1, [0]) => (None, Values::Complex { col: 0 }),
        _ => {
            return Err(Error::parse(
                path,
                Some(d.first_data_line),
                format!(
                    "no header row and {ncol} {} column{}: add a header naming the columns (e.g. `frequency_hz,re,im`); only a 3-column file (frequency, real, imaginary) or a frequency + complex column is read without one",
                    d.delimiter.name(),
                    if ncol == 1 { "" } else { "s" }
                ),
            ))
        }
    };
    Ok(Layout {
        header_line: None,
        header: Vec::new(),
        units_row: false,
        frequency: frequency.map(|column| FrequencyColumn {
            column,
            scale_to_hz: 1.0,
        }),
        groups: vec![ColumnGroup {
            values,
            coherence: None,
            name: None,
        }],
        warnings: Vec::new(),
    })
}

/// A role's name in messages (`real-part`, `phase`).
fn role_name(r: Role) -> &'static str {
    match r {
        Role::Freq => "frequency",
        Role::Re => "real-part",
        Role::Im => "imaginary-part",
        Role::Mag => "magnitude",
        Role::Phase => "phase",
        Role::Level => "level (dB)",
        Role::Coherence => "coherence",
        Role::Other => "unrecognised",
    }
}

/// `` `a`, `b` `` of the header texts of `cols`.
fn quoted(hf: &[HeaderField], cols: &[usize]) -> String {
    cols.iter()
        .map(|&i| format!("`{}`", hf[i].text))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Pair the first columns of the FRF column groups (`a`: real parts,
/// magnitudes or levels) with their second (`b`: imaginary parts or phases),
/// in the order of `a`. One of each is one group. Several: by name (`Re Y11`
/// with `Im Y11`, `mag1` with `phase1`: the same [`group_label`]), or, when the
/// names tell nothing apart (all `a` alike and all `b` alike), by position when
/// each first column stands next to its second. Anything else is ambiguous.
fn pair_columns(
    hf: &[HeaderField],
    (ra, a): (Role, &[usize]),
    (rb, b): (Role, &[usize]),
    perr: &dyn Fn(String) -> Error,
) -> Result<Vec<(usize, usize)>> {
    if a.len() != b.len() {
        return Err(perr(format!(
            "ambiguous columns: {} {} column{} ({}) but {} {} column{}{}; each FRF needs one of each",
            a.len(),
            role_name(ra),
            if a.len() == 1 { "" } else { "s" },
            quoted(hf, a),
            b.len(),
            role_name(rb),
            if b.len() == 1 { "" } else { "s" },
            if b.is_empty() {
                String::new()
            } else {
                format!(" ({})", quoted(hf, b))
            },
        )));
    }
    if a.len() == 1 {
        return Ok(vec![(a[0], b[0])]);
    }
    let la: Vec<String> = a
        .iter()
        .map(|&i| group_label(&hf[i]).to_lowercase())
        .collect();
    let lb: Vec<String> = b
        .iter()
        .map(|&i| group_label(&hf[i]).to_lowercase())
        .collect();
    let distinct = |l: &[String]| {
        l.iter()
            .enumerate()
            .all(|(i, x)| !x.is_empty() && !l[..i].contains(x))
    };
    if distinct(&la) && distinct(&lb) {
        let mut pairs = Vec::with_capacity(a.len());
        let mut unmatched = Vec::new();
        for (k, l) in la.iter().enumerate() {
            match lb.iter().position(|x| x == l) {
                Some(j) => pairs.push((a[k], b[j])),
                None => unmatched.push(a[k]),
            }
        }
        if unmatched.is_empty() {
            return Ok(pairs);
        }
        return Err(perr(format!(
            "ambiguous columns: {} {} no {} column of the same name (the {} columns are {}); name each pair alike (`Re Y11`, `Im Y11`)",
            quoted(hf, &unmatched),
            if unmatched.len() == 1 { "has" } else { "have" },
            role_name(rb),
            role_name(rb),
            quoted(hf, b)
        )));
    }
    let alike = |l: &[String]| l.iter().all(|x| x == &l[0]);
    if alike(&la) && alike(&lb) {
        let mut all: Vec<(usize, bool)> = a
            .iter()
            .map(|&i| (i, true))
            .chain(b.iter().map(|&i| (i, false)))
            .collect();
        all.sort_unstable();
        let adjacent = all
            .chunks(2)
            .all(|p| p[0].1 != p[1].1 && p[1].0 == p[0].0 + 1);
        if adjacent {
            return Ok(all
                .chunks(2)
                .map(|p| {
                    if p[0].1 {
                        (p[0].0, p[1].0)
                    } else {
                        (p[1].0, p[0].0)
                    }
                })
                .collect());
        }
    }
    Err(perr(format!(
        "ambiguous columns: cannot tell which {} column goes with which {} column ({}; {}): give each pair the same name (`Re Y11`, `Im Y11`) or put each {} column next to its {} column",
        role_name(ra),
        role_name(rb),
        quoted(hf, a),
        quoted(hf, b),
        role_name(ra),
        role_name(rb)
    )))
}

/// Give each group its coherence column: one group and one coherence; or as
/// many coherence columns as groups, matched by name (`Coh Y11` to `Re Y11`,
/// also by the name's digits: `coherence 11` to `Y11`) or else by position
/// (the k-th coherence after the k-th group's first column and before the
/// next group's). Anything else is ambiguous.
fn assign_coherence(
    hf: &[HeaderField],
    groups: &mut [ColumnGroup],
    coherence: &[usize],
    perr: &dyn Fn(String) -> Error,
) -> Result<()> {
    match (groups.len(), coherence.len()) {
        (_, 0) => return Ok(()),
        (1, 1) => {
            groups[0].coherence = Some(coherence[0]);
            return Ok(());
        }
        _ => {}
    }
    let first = |g: &ColumnGroup| g.values.unit_columns()[0];
    let labels: Vec<String> = groups
        .iter()
        .map(|g| group_label(&hf[first(g)]).to_lowercase())
        .collect();
    let digits = |s: &str| s.chars().filter(char::is_ascii_digit).collect::<String>();
    let by = |key: &dyn Fn(&str) -> String| -> Option<Vec<usize>> {
        let gk: Vec<String> = labels.iter().map(|l| key(l)).collect();
        if gk
            .iter()
            .enumerate()
            .any(|(i, k)| k.is_empty() || gk[..i].contains(k))
        {
            return None;
        }
        let mut out = vec![usize::MAX; groups.len()];
        for &c in coherence {
            let k = key(&group_label(&hf[c]).to_lowercase());
            let g = gk.iter().position(|x| *x == k)?;
            if out[g] != usize::MAX {
                return None;
            }
            out[g] = c;
        }
        Some(out)
    };
    let matched = if coherence.len() == groups.len() {
        by(&|s: &str| s.to_string())
            .or_else(|| by(&digits))
            .or_else(|| {
                // by position: group k's first column < coherence k < group k+1's
                let starts: Vec<usize> = groups.iter().map(first).collect();
                let ok = coherence
                    .iter()
                    .enumerate()
                    .all(|(k, &c)| c > starts[k] && starts.get(k + 1).is_none_or(|&next| c < next));
                ok.then(|| coherence.to_vec())
            })
    } else {
        None
    };
    match matched {
        Some(m) => {
            for (g, c) in groups.iter_mut().zip(m) {
                g.coherence = Some(c);
            }
            Ok(())
        }
        None => Err(perr(format!(
            "ambiguous columns: {} coherence column{} ({}) for {} FRF column groups; give one per FRF, named after it (`Coh Y11` for `Re Y11`) or placed after its FRF's columns",
            coherence.len(),
            if coherence.len() == 1 { "" } else { "s" },
            quoted(hf, coherence),
            groups.len()
        ))),
    }
}

fn from_header(h: &Header, lexed: &Lexed, path: &Path) -> Result<Layout> {
    let hl = h.line;
    let hf = &h.fields;
    let perr = |msg: String| Error::parse(path, Some(hl), msg);
    let roles: Vec<Role> = hf.iter().map(role_of).collect();
    let cols = |r: Role| -> Vec<usize> { (0..roles.len()).filter(|&i| roles[i] == r).collect() };
    let fcs = cols(Role::Freq);
    if fcs.len() > 1 {
        return Err(perr(format!(
            "ambiguous columns: {} look like frequency ({}); keep one",
            fcs.len(),
            quoted(hf, &fcs)
        )));
    }
    let re = cols(Role::Re);
    let im = cols(Role::Im);
    let mag = cols(Role::Mag);
    let ph = cols(Role::Phase);
    let lv = cols(Role::Level);
    let coherence = cols(Role::Coherence);
    let fc = fcs.first().copied().ok_or_else(|| {
        perr(format!(
            "no frequency column (expected a header named f, freq, frequency or Hz; found `{}`)",
            hf.iter()
                .map(|h| h.text.as_str())
                .collect::<Vec<_>>()
                .join("`, `")
        ))
    })?;
    let scale_to_hz = if let Some(u) = &hf[fc].unit {
        units::parse_frequency_unit(u).map_err(|e| perr(e.to_string()))?
    } else if hf[fc].tokens.iter().any(|t| t == "khz") {
        1e3
    } else {
        1.0
    };
    let reps = [
        !re.is_empty() || !im.is_empty(),
        !mag.is_empty(),
        !lv.is_empty(),
    ];
    if reps.iter().filter(|&&b| b).count() > 1 {
        return Err(perr(
            "ambiguous columns: more than one of re/im, magnitude and level (dB) present; keep one representation".into(),
        ));
    }
    let others: Vec<usize> = (0..roles.len())
        .filter(|&i| roles[i] == Role::Other)
        .collect();
    let rad_of = |phase: usize| phase_is_rad(&hf[phase]).map_err(|e| perr(e.to_string()));
    let values: Vec<Values> = if !re.is_empty() || !im.is_empty() {
        match (re.len(), im.len()) {
            (1, 0) => {
                return Err(perr(
                    "missing column: a real-part column but no imaginary part (`im`/`imag`)".into(),
                ))
            }
            (0, 1) => {
                return Err(perr(
                    "missing column: an imaginary-part column but no real part (`re`/`real`)"
                        .into(),
                ))
            }
            _ => pair_columns(hf, (Role::Re, &re), (Role::Im, &im), &perr)?
                .into_iter()
                .map(|(re, im)| Values::ReIm { re, im })
                .collect(),
        }
    } else if !mag.is_empty() {
        if ph.is_empty() {
            return Err(perr("missing column: magnitude but no phase column".into()));
        }
        pair_columns(hf, (Role::Mag, &mag), (Role::Phase, &ph), &perr)?
            .into_iter()
            .map(|(mag, phase)| {
                Ok(Values::MagPhase {
                    mag,
                    phase,
                    rad: rad_of(phase)?,
                })
            })
            .collect::<Result<_>>()?
    } else if !lv.is_empty() {
        if ph.is_empty() {
            return Err(perr(
                "missing column: level (dB) but no phase column".into(),
            ));
        }
        pair_columns(hf, (Role::Level, &lv), (Role::Phase, &ph), &perr)?
            .into_iter()
            .map(|(db, phase)| {
                Ok(Values::DbPhase {
                    db,
                    phase,
                    rad: rad_of(phase)?,
                })
            })
            .collect::<Result<_>>()?
    } else {
        let cands: Vec<usize> = others
            .iter()
            .copied()
            .filter(|&i| first_is_complex(lexed, i))
            .collect();
        match cands.len() {
            1 => vec![Values::Complex { col: cands[0] }],
            0 => {
                return Err(perr(format!(
                    "missing columns: no re/im, magnitude/phase, level/phase or complex-valued column (found `{}`)",
                    hf.iter().map(|h| h.text.as_str()).collect::<Vec<_>>().join("`, `")
                )))
            }
            _ => {
                return Err(perr(
                    "ambiguous columns: more than one column of complex numbers".into(),
                ))
            }
        }
    };
    let several = values.len() > 1;
    let mut groups: Vec<ColumnGroup> = values
        .into_iter()
        .map(|values| {
            let label = group_label(&hf[values.unit_columns()[0]]);
            ColumnGroup {
                values,
                coherence: None,
                name: (several && !label.is_empty()).then_some(label),
            }
        })
        .collect();
    assign_coherence(hf, &mut groups, &coherence, &perr)?;
    let mut warnings = Vec::new();
    for &c in &others {
        if !groups
            .iter()
            .any(|g| matches!(g.values, Values::Complex { col } if col == c))
        {
            warnings.push(format!(
                "column {} `{}` not recognised; ignored",
                c + 1,
                hf[c].text
            ));
        }
    }
    if !ph.is_empty()
        && groups
            .iter()
            .all(|g| matches!(g.values, Values::ReIm { .. } | Values::Complex { .. }))
    {
        warnings.push(if ph.len() == 1 {
            "phase column ignored (values come from re/im)".into()
        } else {
            format!(
                "{} phase columns ignored (values come from re/im)",
                ph.len()
            )
        });
    }
    Ok(Layout {
        header_line: Some(hl),
        header: hf.iter().map(|f| f.text.clone()).collect(),
        units_row: h.units_row,
        frequency: Some(FrequencyColumn {
            column: fc,
            scale_to_hz,
        }),
        groups,
        warnings,
    })
}
