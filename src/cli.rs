//! The command line: `fascicle build | check | bless | list | fem`.
//!
//! Exit codes: 0 success, 1 a drift (check) or a failed computation, 2 a bad input or usage.

use crate::golden;
use crate::pipeline::{self, BuildError, BuildOptions};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "fascicle",
    version,
    about = "Regenerates the dissertation's muscle-architecture results from first principles"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Args, Clone)]
pub struct Selection {
    /// Chapters to build (ch3, ch4, ...); all when omitted. May be repeated.
    #[arg(long = "chapter")]
    pub chapters: Vec<String>,
    /// Output folder: figures/ and report/ are written here.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// The chapters folder holding each chapter's inputs.toml (the repository's by default).
    #[arg(long)]
    pub chapters_dir: Option<PathBuf>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Recompute every step instead of reusing cached results.
    #[arg(long)]
    pub no_cache: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build the report: figures/, report/index.html, report/chN.md, results.json, manifest.json.
    Build(Selection),
    /// Build (reusing cached steps) and compare every quantity with the golden values.
    Check(Selection),
    /// Build and rewrite the golden values from this run (review the diff before committing).
    Bless(Selection),
    /// List every chapter, table and figure with the command that regenerates it.
    List,
    /// Solve an FEBio 4.0 input file; prints `norm: <value>` on its last line.
    Fem {
        file: PathBuf,
        /// Folder for the logfiles the .feb requests.
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
}

impl Selection {
    fn options(&self) -> BuildOptions {
        BuildOptions {
            out_dir: self.out.clone(),
            chapters: self.chapters.clone(),
            chapters_dir: self
                .chapters_dir
                .clone()
                .unwrap_or_else(crate::chapter::default_chapters_dir),
            quiet: self.quiet,
            use_cache: !self.no_cache,
        }
    }
}

fn fail(e: &BuildError) -> i32 {
    eprintln!("error: {e}");
    if e.is_input_error() {
        2
    } else {
        1
    }
}

/// Runs the command line; returns the process exit code.
pub fn main_with(cli: Cli) -> i32 {
    match cli.command {
        Command::Build(sel) => match pipeline::build(&sel.options()) {
            Ok((reports, written)) => {
                if !sel.quiet {
                    for r in &reports {
                        eprintln!("{}: {} quantities", r.id, r.registry.len());
                    }
                    eprintln!("wrote {} files under {}", written.len(), sel.out.display());
                }
                0
            }
            Err(e) => fail(&e),
        },
        Command::Check(sel) => match pipeline::build(&sel.options()) {
            Ok((reports, _)) => {
                let mut drifted = 0;
                for r in &reports {
                    let path = golden::golden_path(&r.id);
                    match golden::read_golden(&path) {
                        Ok(g) => {
                            let drifts = golden::compare(&r.registry, &g);
                            for d in &drifts {
                                println!("drift: {d}");
                            }
                            drifted += drifts.len();
                            println!(
                                "{}: {} quantities, {} drifted",
                                r.id,
                                r.registry.len(),
                                drifts.len()
                            );
                        }
                        Err(e) => {
                            println!("{}: no golden values ({e})", r.id);
                            drifted += 1;
                        }
                    }
                }
                i32::from(drifted > 0)
            }
            Err(e) => fail(&e),
        },
        Command::Bless(sel) => match pipeline::build(&sel.options()) {
            Ok((reports, _)) => {
                for r in &reports {
                    match golden::bless(&r.id, &r.registry) {
                        Ok(p) => println!(
                            "blessed {} quantities into {}",
                            r.registry.len(),
                            p.display()
                        ),
                        Err(e) => {
                            eprintln!("error: writing the goldens of {}: {e}", r.id);
                            return 1;
                        }
                    }
                }
                0
            }
            Err(e) => fail(&e),
        },
        Command::List => {
            for ch in crate::chapters::all() {
                println!("{}  {}", ch.id, ch.title);
                println!(
                    "    regenerate: cargo run --release -- build --chapter {}",
                    ch.id
                );
                for (what, about) in (ch.contents)() {
                    println!("    {what:<40} {about}");
                }
            }
            0
        }
        Command::Fem { file, out } => crate::fem_cli::run(&file, &out),
    }
}
