//! The `fascicle` binary: see `fascicle --help` and the README.

use clap::Parser;

fn main() {
    let cli = fascicle::cli::Cli::parse();
    std::process::exit(fascicle::cli::main_with(cli));
}
