//! `tyrefit resonances`: the resonance peaks of a mobility file.

use std::path::PathBuf;

use super::{CliError, Result};
use tyrefit::frf::parse_band;
use tyrefit::identify::resonances::{find_peaks, PeakSettings, Resonance};

/// Arguments of `tyrefit resonances`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mobility, accelerance or receptance file (CSV or UFF58).
    pub file: PathBuf,
    /// Band LO:HI in Hz (default: all data).
    #[arg(long, allow_hyphen_values = true)]
    pub band: Option<String>,
    /// Minimum peak prominence, dB.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub prominence_db: f64,
    /// Which dataset, and how to read a file that does not say.
    #[command(flatten)]
    pub input: crate::cli::InputArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The peaks as a text table.
pub fn table(peaks: &[Resonance]) -> String {
    let mut s = String::from(
        "frequency_hz  level_db  loss_factor  prominence_db   (level in dB re 1 m/(N s))\n",
    );
    let mut narrow = false;
    for p in peaks {
        let sub_line = p.bandwidth_lines.is_some_and(|b| b < 1.0);
        narrow |= sub_line;
        s.push_str(&format!(
            "{:>12.3}  {:>8.2}  {:>11}  {:>13.2}\n",
            p.frequency_hz,
            p.level_db,
            p.loss_factor
                .map(|e| format!("{e:.4}{}", if sub_line { "*" } else { "" }))
                .unwrap_or_else(|| "-".into()),
            p.prominence_db
        ));
    }
    if narrow {
        s.push_str("* half-power bandwidth below one frequency line: η from a local fit through a few lines, not resolved by the data\n");
    }
    s
}

/// Run `tyrefit resonances`.
pub fn run(args: &Args) -> Result<()> {
    let frf = args.input.load(&args.file)?;
    let file = args.file.display().to_string();
    for w in &frf.metadata().warnings {
        // a warning that already names the file (`FILE: 3 lines with |Y| = 0 …`) as it is
        if w.starts_with(&format!("{file}: ")) {
            eprintln!("warning: {w}");
        } else {
            eprintln!("warning: {file}: {w}");
        }
    }
    let band = args.band.as_deref().map(parse_band).transpose()?;
    let peaks = find_peaks(
        &frf,
        &PeakSettings {
            band_hz: band,
            prominence_db: args.prominence_db,
        },
    )?;
    if peaks.is_empty() {
        let (lo, hi) = band.unwrap_or((
            frf.frequency_hz().first().copied().unwrap_or(0.0),
            frf.frequency_hz().last().copied().unwrap_or(0.0),
        ));
        return Err(CliError::Failed(format!(
            "{}: no resonance found in {lo}–{hi} Hz with a prominence of at least {} dB",
            args.file.display(),
            args.prominence_db
        )));
    }
    if args.json {
        let doc = serde_json::json!({
            "file": args.file.display().to_string(),
            "band_hz": band.map(|(a, b)| vec![a, b]),
            "prominence_db": args.prominence_db,
            "resonances": peaks,
        });
        super::print_stdout(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).unwrap_or_default()
        ))?;
    } else {
        super::print_stdout(&table(&peaks))?;
    }
    Ok(())
}
