//! Writing: the canonical CSV, exact in SI.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Result;
use crate::frf::Frf;

/// The canonical CSV text of an FRF: `# quantity=<q> unit=<SI unit>`, then
/// `frequency_hz,re,im[,coherence]`, then the values in SI, every f64 in its
/// shortest round-trip form (exact).
pub fn to_canonical_string(frf: &Frf) -> String {
    let mut s = String::with_capacity(frf.len() * 64 + 64);
    let _ = writeln!(
        s,
        "# quantity={} unit={}",
        frf.quantity().name(),
        frf.quantity().si_unit()
    );
    if frf.coherence().is_some() {
        s.push_str("frequency_hz,re,im,coherence\n");
    } else {
        s.push_str("frequency_hz,re,im\n");
    }
    for i in 0..frf.len() {
        let v = frf.values()[i];
        let _ = write!(s, "{:?},{:e},{:e}", frf.frequency_hz()[i], v.re, v.im);
        if let Some(c) = &frf.coherence() {
            let _ = write!(s, ",{:?}", c[i]);
        }
        s.push('\n');
    }
    s
}

/// Write the canonical CSV ([`to_canonical_string`]) atomically.
pub fn write_canonical(path: &Path, frf: &Frf) -> Result<()> {
    crate::io::write_atomic(path, to_canonical_string(frf).as_bytes())
}
