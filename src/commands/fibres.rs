//! `fascicle fibres MESH --origin SURF --insertion SURF [--formulation F] [--units U] --out DIR`:
//! the fibre field on a user's mesh (`crate::own_muscle::fibres`), written as `fibres.vtu`,
//! `fibres.feb` and `fibres.json`.

use super::{check_out, fail, write_all};
use crate::flow::Formulation;
use crate::own_muscle::{self, fibres, Units};
use std::path::Path;

/// What the command was asked.
pub struct FibresArgs<'a> {
    pub mesh: &'a Path,
    pub origin: &'a str,
    pub insertion: &'a str,
    pub formulation: Formulation,
    pub units: Units,
    pub out: &'a Path,
    pub quiet: bool,
}

/// Runs the command; returns the exit code.
pub fn run(a: &FibresArgs) -> i32 {
    if let Err(code) = check_out(a.out) {
        return code;
    }
    let say = |m: String| {
        if !a.quiet {
            eprintln!("{m}");
        }
    };
    let labelled = match own_muscle::read_mesh(a.mesh, a.units)
        .and_then(|v| own_muscle::label(v, a.mesh, a.origin, a.insertion))
    {
        Ok(l) => l,
        Err(e) => return fail(&e),
    };
    say(format!(
        "{}: {} nodes, {} cells ({} tetrahedra); solving the {} field",
        a.mesh.display(),
        labelled.volume.nodes.len(),
        labelled.volume.cells.len(),
        labelled.split.mesh.tets.len(),
        a.formulation.key()
    ));
    let run = match fibres::solve(labelled, a.formulation, a.mesh) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    say(format!(
        "solved in {} iterations (relative residual {:.1e}); inflow {:.6}, outflow {:.6}",
        run.solved.iterations, run.solved.relative_residual, run.solved.inflow, run.solved.outflow
    ));
    let files = [
        (
            "fibres.vtu",
            crate::formats::vtu::write(&run.field_file()).into_bytes(),
        ),
        (
            "fibres.feb",
            crate::fem::write_feb(&run.model(), &[]).into_bytes(),
        ),
        ("fibres.json", run.summary_json(a.mesh).into_bytes()),
    ];
    write_all(a.out, &files, a.quiet)
}
