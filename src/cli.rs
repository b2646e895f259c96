//! The command line: `fascicle build | check | bless | list | fem | fibres | tracts | probe`.
//!
//! Exit codes: 0 success, 1 a drift (check) or a failed computation, 2 a bad input or usage.

use crate::pipeline::{self, BuildError, BuildOptions};
use crate::report::golden;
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
    /// Solve an FEBio 4.0 input file as FEBio does (its quasi-Newton and time stepper); prints
    /// `norm: <value>` on its last line.
    Fem {
        file: PathBuf,
        /// Folder for the logfiles the .feb requests.
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Solve with fascicle's robust full Newton and its step control (the chapters' path)
        /// instead of FEBio's algorithm.
        #[arg(long)]
        robust: bool,
    },
    /// Solve the fibre field of your own muscle mesh (Gmsh .msh 4.1 ASCII, FEBio .feb, VTK .vtu
    /// or legacy .vtk unstructured grid; TET4, HEX8): writes fibres.vtu (ParaView, `fascicle tracts`), fibres.feb (FEBio, `fascicle fem`)
    /// and fibres.json.
    Fibres {
        /// The volume mesh: .msh (physical groups name regions and surfaces), .feb (<Surface>
        /// names), .vtu or .vtk (triangle / quad cells labelled by integer cell data such as
        /// meshio's gmsh:physical: the surface is named by its number).
        mesh: PathBuf,
        /// The surface the fibres start from (a physical surface / <Surface> name / .vtu label).
        #[arg(long)]
        origin: String,
        /// The surface the fibres end on.
        #[arg(long)]
        insertion: String,
        /// How the field is made: uniform_flux (Choi & Blemker 2013), potential (1 / 0 on the
        /// surfaces) or stokes (the dissertation's CFD).
        #[arg(long, default_value = "uniform_flux", value_parser = parse_formulation)]
        formulation: crate::flow::Formulation,
        /// The mesh file's length unit.
        #[arg(long, value_enum, default_value = "mm")]
        units: crate::own_muscle::Units,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Trace fascicle tracts of a fibre field (the fibres.vtu of `fascicle fibres`): writes
    /// tracts.vtk, tracts.tck (MRtrix), tracts.trk (TrackVis), tracts.csv and tracts.json.
    Tracts {
        /// The volume mesh the field was solved on.
        mesh: PathBuf,
        /// The field: the fibres.vtu that `fascicle fibres` wrote for MESH.
        fibres: PathBuf,
        /// The origin surface (as given to `fascicle fibres`).
        #[arg(long)]
        origin: String,
        /// The insertion surface.
        #[arg(long)]
        insertion: String,
        /// Seeds: origin (every origin face), origin:SPACING (one per SPACING mm cube),
        /// grid:SPACING (a lattice inside the muscle), or a CSV file of x,y,z rows in mm.
        #[arg(long, default_value = "origin")]
        seeds: String,
        /// The mesh file's length unit (fibres.vtu is in mm, as `fascicle fibres` writes it).
        #[arg(long, value_enum, default_value = "mm")]
        units: crate::own_muscle::Units,
        /// Largest tracing step, mm.
        #[arg(long, default_value_t = 2.0)]
        max_step_mm: f64,
        /// Longest length followed from a seed each way, mm.
        #[arg(long, default_value_t = 1000.0)]
        max_length_mm: f64,
        /// Degree of the polynomial the curvature (Eq. 8) is computed on.
        #[arg(long, default_value_t = 3)]
        curvature_degree: usize,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// The virtual ultrasound probe of §4.3.5 over your tracts and aponeuroses: writes table.csv,
    /// table.json (Table 4.3's rows per placement), fascicles_<x>_<z>.csv, the simulated images
    /// (SVG, PNG) and probe.html.
    Probe {
        /// The relaxed tracts: .tck, .trk, .vtk (legacy polydata) or .csv (tract,x,y,z).
        #[arg(long)]
        tracts: PathBuf,
        /// The same tracts deformed (same count and points per tract): the contracted state.
        #[arg(long)]
        tracts_contracted: Option<PathBuf>,
        /// Or the contracted state as an FE solution: a .vtu of the reference mesh with point data
        /// `displacement` (as exports/ch4/mg_model_contracted.vtu), or an FEBio logfile with
        /// --displacement-mesh; the tracts and aponeurosis samples are carried by it.
        #[arg(long, conflicts_with = "tracts_contracted")]
        displacement: Option<PathBuf>,
        /// With an FEBio logfile as --displacement (node_data ux;uy;uz; its last step is read):
        /// the .feb it was solved from.
        #[arg(long, requires = "displacement")]
        displacement_mesh: Option<PathBuf>,
        /// The superficial aponeurosis: a closed .stl, or a .csv of x,y,z muscle-interface points.
        #[arg(long)]
        superficial: PathBuf,
        /// The deep aponeurosis (as --superficial).
        #[arg(long)]
        deep: PathBuf,
        /// The superficial aponeurosis, contracted (with --deep-contracted).
        #[arg(long)]
        superficial_contracted: Option<PathBuf>,
        /// The deep aponeurosis, contracted.
        #[arg(long)]
        deep_contracted: Option<PathBuf>,
        /// Each tract's 3D pennation, rows tract,relaxed_deg,contracted_deg (computed from the
        /// surfaces when omitted).
        #[arg(long)]
        pennation: Option<PathBuf>,
        /// The probe and the analysis (probe.toml; see the README).
        #[arg(long)]
        probe: PathBuf,
        /// The length unit of the tract and surface files.
        #[arg(long, value_enum, default_value = "mm")]
        units: crate::own_muscle::Units,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
}

fn parse_formulation(s: &str) -> Result<crate::flow::Formulation, String> {
    crate::flow::Formulation::from_key(s).ok_or_else(|| {
        format!("'{s}' is not a formulation: expected uniform_flux, potential or stokes")
    })
}

impl Selection {
    /// The build options; without `--chapters-dir`, the chapters folder found
    /// ([`crate::chapter::find_chapters_dir`]), said on stderr. `Err` is exit 2.
    fn options(&self) -> Result<BuildOptions, i32> {
        let chapters_dir = match &self.chapters_dir {
            Some(d) => d.clone(),
            None => match crate::chapter::find_chapters_dir() {
                Ok((d, from)) => {
                    if !self.quiet {
                        eprintln!("chapters: {} ({from})", d.display());
                    }
                    d
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Err(2);
                }
            },
        };
        Ok(BuildOptions {
            out_dir: self.out.clone(),
            chapters: self.chapters.clone(),
            chapters_dir,
            quiet: self.quiet,
            use_cache: !self.no_cache,
        })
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
        Command::Build(sel) => match sel.options().map(|o| pipeline::build(&o)) {
            Err(code) => code,
            Ok(result) => match result {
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
        },
        Command::Check(sel) => match sel.options().map(|o| (pipeline::build(&o), o)) {
            Err(code) => code,
            Ok((result, options)) => match result {
                Ok((reports, _)) => {
                    let mut drifted = 0;
                    for r in &reports {
                        let path = golden::golden_path_for(&options.chapters_dir, &r.id);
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
        },
        Command::Bless(sel) => match sel.options().map(|o| (pipeline::build(&o), o)) {
            Err(code) => code,
            Ok((result, options)) => match result {
                Ok((reports, _)) => {
                    for r in &reports {
                        let path = golden::golden_path_for(&options.chapters_dir, &r.id);
                        match golden::bless(&path, &r.registry) {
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
        Command::Fem { file, out, robust } => crate::commands::fem::run(&file, &out, robust),
        Command::Fibres {
            mesh,
            origin,
            insertion,
            formulation,
            units,
            out,
            quiet,
        } => crate::commands::fibres::run(&crate::commands::fibres::FibresArgs {
            mesh: &mesh,
            origin: &origin,
            insertion: &insertion,
            formulation,
            units,
            out: &out,
            quiet,
        }),
        Command::Tracts {
            mesh,
            fibres,
            origin,
            insertion,
            seeds,
            units,
            max_step_mm,
            max_length_mm,
            curvature_degree,
            out,
            quiet,
        } => crate::commands::tracts::run(&crate::commands::tracts::TractsArgs {
            mesh: &mesh,
            fibres: &fibres,
            origin: &origin,
            insertion: &insertion,
            seeds: &seeds,
            units,
            max_step_mm,
            max_length_mm,
            curvature_degree,
            out: &out,
            quiet,
        }),
        Command::Probe {
            tracts,
            tracts_contracted,
            displacement,
            displacement_mesh,
            superficial,
            deep,
            superficial_contracted,
            deep_contracted,
            pennation,
            probe,
            units,
            out,
            quiet,
        } => crate::commands::probe::run(&crate::commands::probe::ProbeArgs {
            tracts: &tracts,
            tracts_contracted: tracts_contracted.as_deref(),
            displacement: displacement.as_deref(),
            displacement_mesh: displacement_mesh.as_deref(),
            superficial: &superficial,
            deep: &deep,
            superficial_contracted: superficial_contracted.as_deref(),
            deep_contracted: deep_contracted.as_deref(),
            pennation: pennation.as_deref(),
            probe: &probe,
            units,
            out: &out,
            quiet,
        }),
    }
}
