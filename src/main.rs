//! The `tyrefit` command: parses arguments and hands over to the library.

use clap::Parser;

fn main() {
    let cli = tyrefit::cli::Cli::parse();
    if let Err(e) = tyrefit::cli::run(cli) {
        eprintln!("tyrefit: error: {e}");
        std::process::exit(e.exit_code());
    }
}
