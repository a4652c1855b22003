//! `tyrefit poles FILE`: natural frequencies, damping and modal constants of
//! every FRF dataset of a file by poly-reference LSCF, a stabilisation
//! diagram, automatic pole selection and LSFD ([`tyrefit::identify::poles`]).

use std::path::{Path, PathBuf};

use serde_json::json;

use super::{CliError, Result};
use tyrefit::error::Error;
use tyrefit::frf::{parse_band, Frf};
use tyrefit::identify::poles::{estimate, Denominator, PoleSettings};
use tyrefit::io::{is_frf, load_all, write_atomic, LoadOptions};
use tyrefit::report::poles as out;

/// Arguments of `tyrefit poles`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// FRF file (UFF58 with one or more FRF datasets, or CSV): every dataset is
    /// one reference/response FRF of the poly-reference estimate.
    pub file: PathBuf,
    /// Band LO:HI in Hz (default: every line above 0 Hz). Δt = 1/(2 HI).
    #[arg(long, allow_hyphen_values = true)]
    pub band: Option<String>,
    /// Highest model order N (even): orders 2, 4, …, N are fitted.
    #[arg(long, default_value_t = 80)]
    pub max_order: usize,
    /// FRF datasets to use: `all` (every FRF dataset of the file) or 0-based indices `i,j,…`.
    #[arg(long, default_value = "all")]
    pub datasets: String,
    /// Smallest stability count of a mode (default: a quarter of the orders, at least 3).
    #[arg(long)]
    pub min_count: Option<usize>,
    /// Denominator solution: `tls` (generalised total least squares, unbiased for
    /// noise proportional to the FRF) or `ls` (least squares with a_n = 1, as sdypy-EMA).
    #[arg(long, default_value = "tls")]
    pub denominator: String,
    /// Also list every pole of every order (table, and in the JSON).
    #[arg(long)]
    pub all_poles: bool,
    /// Quantity of the values (mobility, accelerance, receptance) when the file does not say.
    #[arg(long)]
    pub quantity: Option<String>,
    /// Unit of the values (e.g. g/N) when the file does not say.
    #[arg(long)]
    pub unit: Option<String>,
    /// Write the JSON document to PATH (`-`: standard output; the table then goes to stderr).
    #[arg(long)]
    pub json: Option<String>,
    /// Write stabilisation.svg, reconstruction.svg, modes.csv, poles.csv,
    /// reconstruction.csv, summary.txt and poles.json to DIR.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The datasets chosen by `--datasets` (`all`: every FRF dataset; a list:
/// those indices, each of which must be an FRF).
fn choose(path: &Path, all: Vec<Frf>, spec: &str) -> Result<Vec<Frf>> {
    let n = all.len();
    if spec.trim().eq_ignore_ascii_case("all") {
        let frfs: Vec<Frf> = all.into_iter().filter(is_frf).collect();
        if frfs.is_empty() {
            return Err(
                Error::Data(format!("{}: no FRF dataset in the file", path.display())).into(),
            );
        }
        return Ok(frfs);
    }
    let mut idx = Vec::new();
    for part in spec.split(',') {
        let i: usize = part.trim().parse().map_err(|_| {
            CliError::Usage(format!(
                "--datasets `{spec}`: `{}` is not a dataset index (give `all` or 0-based indices such as 0,2)",
                part.trim()
            ))
        })?;
        if i >= n {
            return Err(CliError::Usage(format!(
                "--datasets: dataset {i} out of range ({} has {n} dataset{}, 0..{})",
                path.display(),
                if n == 1 { "" } else { "s" },
                n.saturating_sub(1)
            )));
        }
        if idx.contains(&i) {
            return Err(CliError::Usage(format!(
                "--datasets: dataset {i} given twice"
            )));
        }
        if !is_frf(&all[i]) {
            return Err(Error::Data(format!(
                "{}: dataset {i} is not a frequency response function ({}); poles need FRFs",
                path.display(),
                all[i]
                    .metadata()
                    .labels
                    .get("kind")
                    .map(String::as_str)
                    .unwrap_or("?")
            ))
            .into());
        }
        idx.push(i);
    }
    Ok(idx.into_iter().map(|i| all[i].clone()).collect())
}

/// A short label per FRF: `dataset i (ref r → resp p)` where known.
fn label(i: usize, f: &Frf) -> String {
    let d = f.metadata().dataset_index.unwrap_or(i);
    match (f.metadata().reference_node, f.metadata().response_node) {
        (Some(r), Some(p)) => format!("dataset {d} (ref {r}, resp {p})"),
        _ => format!("dataset {d}"),
    }
}

/// Run `tyrefit poles`.
pub fn run(args: &Args) -> Result<()> {
    if let Some(dir) = &args.out {
        tyrefit::report::check_out_dir(dir)?;
    }
    let options = LoadOptions {
        quantity: args.quantity.as_deref().map(str::parse).transpose()?,
        unit: args.unit.clone(),
    };
    let band = args.band.as_deref().map(parse_band).transpose()?;
    let frfs = choose(&args.file, load_all(&args.file, &options)?, &args.datasets)?;
    let file = args.file.display().to_string();
    let mut warned: Vec<String> = Vec::new();
    for f in &frfs {
        for w in &f.metadata().warnings {
            let w = if w.starts_with(&format!("{file}: ")) {
                w.clone()
            } else {
                format!("{file}: {w}")
            };
            if !warned.contains(&w) {
                eprintln!("warning: {w}");
                warned.push(w);
            }
        }
    }
    let denominator = match args.denominator.trim().to_ascii_lowercase().as_str() {
        "tls" => Denominator::Tls,
        "ls" => Denominator::Ls,
        other => {
            return Err(CliError::Usage(format!(
                "--denominator `{other}`: expected tls or ls"
            )))
        }
    };
    let mut settings = PoleSettings {
        band_hz: band,
        max_order: args.max_order,
        denominator,
        ..PoleSettings::default()
    };
    settings.criteria.min_count = args.min_count;
    let est = estimate(&frfs, &settings).map_err(|e| match e {
        Error::Data(m) => Error::Data(format!("{file}: {m}")),
        other => other.with_input(&file),
    })?;
    let labels: Vec<String> = frfs.iter().enumerate().map(|(i, f)| label(i, f)).collect();
    let quantities: Vec<String> = {
        let mut q: Vec<String> = frfs.iter().map(|f| f.quantity().to_string()).collect();
        q.dedup();
        q
    };
    let header = format!(
        "{file}: {} FRF{} ({}; {})",
        frfs.len(),
        if frfs.len() == 1 { "" } else { "s" },
        labels.join(", "),
        quantities.join("/")
    );
    let datasets: Vec<serde_json::Value> = frfs
        .iter()
        .enumerate()
        .map(|(i, f)| {
            json!({
                "index": f.metadata().dataset_index.unwrap_or(i),
                "quantity": f.quantity(),
                "reference_node": f.metadata().reference_node,
                "reference_direction": f.metadata().reference_direction,
                "response_node": f.metadata().response_node,
                "response_direction": f.metadata().response_direction,
            })
        })
        .collect();
    let json_text = |all: bool| -> Result<String> {
        let doc = out::poles_json(&est, &settings, &file, datasets.clone(), all);
        let mut t =
            serde_json::to_string_pretty(&doc).map_err(|e| Error::Data(format!("JSON: {e}")))?;
        t.push('\n');
        Ok(t)
    };
    let to_stdout = args.json.as_deref() == Some("-");
    match args.json.as_deref() {
        Some("-") => super::print_stdout(&json_text(args.all_poles)?)?,
        Some(path) => write_atomic(Path::new(path), json_text(args.all_poles)?.as_bytes())?,
        None => {}
    }
    let mut text = super::with_flags(&out::summary_text(&est, &header, &labels, args.all_poles));
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let (lo, hi) = est.band_hz;
        let data: Vec<Frf> = frfs
            .iter()
            .map(|f| f.band(lo, hi))
            .collect::<tyrefit::error::Result<_>>()?;
        let title = format!("{file}: stabilisation diagram");
        write_atomic(
            &dir.join("stabilisation.svg"),
            out::stabilisation_svg(&est, &data, &title).as_bytes(),
        )?;
        let title = format!("{file}: LSFD reconstruction");
        let short: Vec<String> = frfs
            .iter()
            .enumerate()
            .map(|(i, f)| format!("dataset {}", f.metadata().dataset_index.unwrap_or(i)))
            .collect();
        write_atomic(
            &dir.join("reconstruction.svg"),
            out::reconstruction_svg(&est, &data, &short, &title).as_bytes(),
        )?;
        write_atomic(&dir.join("modes.csv"), out::modes_csv(&est).as_bytes())?;
        write_atomic(&dir.join("poles.csv"), out::poles_csv(&est).as_bytes())?;
        write_atomic(
            &dir.join("reconstruction.csv"),
            out::reconstruction_csv(&est, &data).as_bytes(),
        )?;
        write_atomic(&dir.join("poles.json"), json_text(true)?.as_bytes())?;
        write_atomic(&dir.join("summary.txt"), text.as_bytes())?;
        text.push_str(&format!(
            "\nwritten to {} (stabilisation.svg, reconstruction.svg, modes.csv, poles.csv, reconstruction.csv, summary.txt, poles.json)\n",
            dir.display()
        ));
    }
    if to_stdout {
        eprint!("{text}");
        Ok(())
    } else {
        super::print_stdout(&text)
    }
}
