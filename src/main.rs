//! The `tyrefit` command: parses arguments, calls the library, prints, and
//! maps errors to messages with the flag to change and an exit status.

use clap::Parser;

mod cli;

fn main() {
    let args = cli::Cli::parse();
    if let Err(e) = cli::run(args) {
        eprintln!("tyrefit: error: {e}");
        std::process::exit(e.exit_code());
    }
}
