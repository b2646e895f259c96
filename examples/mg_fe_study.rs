//! Diagnostic study of chapter 4's FE contraction of the MG model (§4.3.3, Table 4.2 B): why it
//! fails to converge and which physically meaningful choices make it go further.
//!
//! The model is built by the chapter (`fe::build`), then modified here (load path, element kind,
//! fibres, the MTJ boundary condition, solver control) and solved with `fem::solve`, printing per
//! converged step the time, Newton iterations, the smallest element `J` (with where that element
//! lies: block, position `s` along the length, 0 distal .. 1 proximal, whether it has an
//! aponeurosis node, its centroid), the residual reduction `|R|²/|R0|²` and the wall time; on
//! failure the residual history and the ten smallest `J` of the last converged state.
//!
//! Usage: `cargo run --release --example mg_fe_study -- key=value ...`, keys:
//! - `fibres=described|zones` the as-described fibre field (`[fibres] formulation`) or the
//!   origin/insertion zones;
//! - `kind=hex8|tet4` HEX8 three-field or TET4 (six Kuhn tetrahedra per cell; default `[fe] element`);
//! - `cell=6 tcells=6` in-plane cell size (mm) and muscle layers through the thickness;
//! - `path=together|disp_first|act_first` the load path ([`load_path`]);
//! - `mtj=apo` the distal displacement on the aponeurosis end only ([`distal_on_aponeurosis`]);
//! - `dtmax=0.05 dtmin=0.001 retries=5 iter=25 step0=…` solver control;
//! - `rtol=r` FEBio's residual criterion `|R1|² ≤ r |R0|²` (default off, as FEBio);
//! - `visc=η` pseudo-transient continuation (`fem::Control::viscosity`, labelled, vanishes at
//!   convergence);
//! - diagnostics beyond Table 4.2 B, labelled when used: `g=G` (G1 = G2 = G), `p1=P1`, `act=s` and
//!   `disp=s` (activation and displacement scaled; 0 switches one off), `straight=1` (every muscle
//!   fibre the block's mean direction);
//! - `end=T` the end of the ramp (default 1);
//! - `apo_e=E` the aponeurosis Young's modulus in MPa (§4.3.7's sweep; default Table 4.2 B's);
//! - `tracts=1` also carries the complete tracts and prints their mean length change.
//!
//! Measured on 2 shared cores (chapter mesh: 4,322 nodes, 3,300 HEX8), see the branch report.
use fascicle::fem::locate::PointLocator;
use fascicle::fem::{solve, LoadCurve, Model, StepResult};
use fascicle::mg_model::contraction::{build, FeSpec};
use fascicle::mg_model::inputs::FeElement;
use fascicle::mg_model::relaxed::{self as model, Boundary, RunSpec};
use fascicle::mg_model::ModelInputs as Inputs;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::time::Instant;

fn arg<T: std::str::FromStr>(args: &BTreeMap<String, String>, key: &str, default: T) -> T {
    args.get(key)
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The shared model's relaxed spec (`ModelInputs::run_spec`) on a chosen resolution.
fn run_spec(inputs: &Inputs, boundary: Boundary, cell: f64, tcells: usize) -> RunSpec {
    RunSpec {
        cell_mm: cell,
        thickness_cells: tcells,
        ..inputs.run_spec(&inputs.geometry, false, boundary, true)
    }
}

/// Builder change 1 (load path). The chapter ramps displacement and activation together,
/// `u_distal = u·t`, `α = t`. Alternatives:
/// - `disp_first`: the distal displacement over t ∈ [0, ½] (`lc = 2t`, then 1) with the muscle
///   passive, then the activation over t ∈ [½, 1] (`α = 2t − 1`);
/// - `act_first`: the activation over [0, ½] at the reference length, then the displacement.
///
/// Curves 0 (activation) and 2 (displacement) of the chapter's model are replaced; must points
/// (curve 1) are t = ½ and 1 already.
fn load_path(model: &mut Model, path: &str) {
    let ramp_early = LoadCurve::linear(vec![(0.0, 0.0), (0.5, 1.0), (1.0, 1.0)]);
    let ramp_late = LoadCurve::linear(vec![(0.0, 0.0), (0.5, 0.0), (1.0, 1.0)]);
    match path {
        "together" => {}
        "disp_first" => {
            model.curves[0] = ramp_late;
            model.curves[2] = ramp_early;
        }
        "act_first" => {
            model.curves[0] = ramp_early;
            model.curves[2] = ramp_late;
        }
        other => panic!("unknown path {other}"),
    }
}

/// Builder change 2 (element kind): every HEX8 cell split into its six Kuhn tetrahedra
/// (`mesh::grid::KUHN_TETS`, conforming on the structured grid), each inheriting the cell's fibre.
/// Builder change 3 (the MTJ boundary condition): the distal displacement `(0, −a, p)·lc(t)` is
/// prescribed only on the `DistalEnd` nodes that belong to an aponeurosis element (the deep
/// aponeurosis' end, where the tendon pulls: the MTJ); the muscle belly's distal end face is
/// left free instead of being driven as a rigid piston into the thin distal tip.
fn distal_on_aponeurosis(model: &mut Model, apo_nodes: &[bool]) {
    for bc in &mut model.prescribed {
        bc.nodes.retain(|&n| apo_nodes[n]);
    }
}

struct Where {
    block: String,
    centroid: Vector3<f64>,
    /// Position along the model's z extent, 0 distal .. 1 proximal.
    s: f64,
    touches_apo: bool,
}

fn element_info(model: &Model, e: usize, apo_nodes: &[bool]) -> Where {
    let mut k = e;
    let (zlo, zhi) = model
        .nodes
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.z), b.max(p.z))
        });
    for b in &model.blocks {
        if k < b.connectivity.len() {
            let c = &b.connectivity[k];
            let centroid = c.iter().map(|&n| model.nodes[n]).sum::<Vector3<f64>>() / c.len() as f64;
            return Where {
                block: b.name.clone(),
                centroid,
                s: (centroid.z - zlo) / (zhi - zlo),
                touches_apo: c.iter().any(|&n| apo_nodes[n]),
            };
        }
        k -= b.connectivity.len();
    }
    unreachable!()
}

fn mean_length(tracts: &[Vec<Vector3<f64>>]) -> f64 {
    let l: f64 = tracts
        .iter()
        .map(|t| t.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>())
        .sum();
    l / tracts.len().max(1) as f64
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: BTreeMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| a.split_once('=').map(|(k, v)| (k.into(), v.into())))
        .collect();
    let inputs: Inputs =
        fascicle::inputs::load(std::path::Path::new("chapters/mg_model/inputs.toml"))?;
    let boundary = match args
        .get("fibres")
        .map(String::as_str)
        .unwrap_or("described")
    {
        "zones" => Boundary::Zones {
            origin_fraction: inputs.fibres.origin_fraction,
            insertion_fraction: inputs.fibres.insertion_fraction,
        },
        _ => Boundary::AsDescribed,
    };
    let cell = arg(&args, "cell", inputs.mesh.cell_mm);
    let tcells = arg(&args, "tcells", inputs.mesh.thickness_cells);
    let mut fe = inputs.fe.clone();
    fe.min_time_step = arg(&args, "dtmin", 1e-3);
    fe.max_retries = arg(&args, "retries", 5);
    fe.max_iterations = arg(&args, "iter", 25);
    match args.get("kind").map(String::as_str) {
        Some("tet4") => fe.element = FeElement::Tet4,
        Some("hex8") => fe.element = FeElement::Hex8,
        _ => {}
    }
    let dtmax = arg(&args, "dtmax", 0.05);
    let spec = FeSpec {
        run: run_spec(&inputs, boundary, cell, tcells),
        fe,
        aponeurosis_e_mpa: arg(&args, "apo_e", inputs.fe.aponeurosis.youngs_modulus_mpa),
        dtmax,
        end_time: arg(&args, "end", 1.0),
    };
    let t0 = Instant::now();
    let built = build(&spec)?;
    let mut model = built.model;
    load_path(
        &mut model,
        args.get("path").map(String::as_str).unwrap_or("together"),
    );
    if let Some(s) = args.get("step0").and_then(|v| v.parse().ok()) {
        model.control.step_size = s;
        model.control.time_steps = (1.0f64 / s).round() as usize;
        model.control.step_size = 1.0 / model.control.time_steps as f64;
    }
    model.control.viscosity = arg(&args, "visc", 0.0);
    model.control.rtol = arg(&args, "rtol", model.control.rtol);
    // Diagnostic only (not Table 4.2 B): the muscle's shear moduli G1 = G2 = g.
    if let Some(g) = args.get("g").and_then(|v| v.parse::<f64>().ok()) {
        if let fascicle::fem::Material::Uncoupled { parts, .. } = &mut model.materials[0] {
            for p in parts {
                if let fascicle::fem::DevMaterial::Muscle(m) = p {
                    m.g1 = g;
                    m.g2 = g;
                }
            }
        }
        println!("DIAGNOSTIC: muscle G1 = G2 = {g} MPa (Table 4.2 B: 5e-4)");
    }
    // Diagnostic only: the passive fibre scale P1 (0 removes the kink of f_p at λ̃ = 1).
    if let Some(p1) = args.get("p1").and_then(|v| v.parse::<f64>().ok()) {
        if let fascicle::fem::Material::Uncoupled { parts, .. } = &mut model.materials[0] {
            for p in parts {
                if let fascicle::fem::DevMaterial::Muscle(m) = p {
                    m.p1 = p1;
                }
            }
        }
        println!("DIAGNOSTIC: muscle P1 = {p1} (Table 4.2 B: 0.05)");
    }
    // Diagnostic: every muscle fibre replaced by the block's mean fibre (a straight, uniform field).
    if arg(&args, "straight", 0) == 1 {
        let f = &mut model.blocks[0].fibres;
        let mean = f.iter().fold(Vector3::zeros(), |m, d| {
            m + if d.dot(&f[0]) < 0.0 { -d } else { *d }
        });
        let mean = mean.normalize();
        f.iter_mut().for_each(|d| *d = mean);
        println!("DIAGNOSTIC: uniform muscle fibre {:.3?}", mean);
    }
    // Diagnostic: the activation scaled (act=0 gives the passive displacement alone).
    let act: f64 = arg(&args, "act", 1.0);
    if act != 1.0 {
        for p in &mut model.curves[0].points {
            p.1 *= act;
        }
        println!("DIAGNOSTIC: activation scaled by {act}");
    }
    // Diagnostic: the displacement scaled (disp=0 gives the activation alone).
    let disp: f64 = arg(&args, "disp", 1.0);
    if disp != 1.0 {
        for p in &mut model.curves[2].points {
            p.1 *= disp;
        }
        println!("DIAGNOSTIC: distal displacement scaled by {disp}");
    }
    let mut apo_nodes = vec![false; model.nodes.len()];
    for b in model.blocks.iter().filter(|b| b.name != "muscle") {
        for c in &b.connectivity {
            for &n in c {
                apo_nodes[n] = true;
            }
        }
    }
    if args.get("mtj").map(String::as_str) == Some("apo") {
        distal_on_aponeurosis(&mut model, &apo_nodes);
        println!(
            "builder change: distal displacement on the deep aponeurosis end only ({} nodes)",
            model.prescribed[0].nodes.len()
        );
    }
    println!(
        "model: {} nodes, {} elements ({:?}), fibres {:?}, fallbacks {}, built in {:.1} s",
        model.nodes.len(),
        model.element_count(),
        model.blocks[0].kind,
        boundary,
        built.fibre_fallbacks,
        t0.elapsed().as_secs_f64()
    );
    // Fibre angle to the z axis (mean over muscle elements), a quick picture of the field.
    let fib = &model.blocks[0].fibres;
    let mean_angle = fib
        .iter()
        .map(|f| f.z.abs().min(1.0).acos().to_degrees())
        .sum::<f64>()
        / fib.len() as f64;
    println!("mean muscle fibre angle to the long axis: {mean_angle:.1} deg");

    // Tracts (optional): the relaxed complete tracts, located in the reference mesh.
    let want_tracts = arg(&args, "tracts", 0) == 1;
    let tracts: Vec<Vec<Vector3<f64>>> = if want_tracts {
        model::run(&spec.run)?.complete_polylines()
    } else {
        Vec::new()
    };
    let locator = PointLocator::new(&model);
    let locs: Vec<Vec<_>> = tracts
        .iter()
        .map(|t| t.iter().map(|p| locator.locate(&model, p)).collect())
        .collect();
    let l0 = mean_length(&tracts);
    if want_tracts {
        println!("{} complete tracts, mean length {l0:.2} mm", tracts.len());
    }
    let carried = |step: &StepResult| -> Vec<Vec<Vector3<f64>>> {
        tracts
            .iter()
            .zip(&locs)
            .map(|(t, l)| {
                let mut last = Vector3::zeros();
                t.iter()
                    .zip(l)
                    .map(|(p, l)| {
                        if let Some(l) = l {
                            last = locator.displacement(l, step);
                        }
                        p + last
                    })
                    .collect()
            })
            .collect()
    };

    let start = Instant::now();
    let mut total_iter = 0;
    let mut reached = 0.0;
    let mut last_step: Option<StepResult> = None;
    let result = solve(&model, &mut |step: &StepResult| {
        reached = step.time;
        total_iter += step.iterations;
        let (e_min, j_min) =
            step.element_j
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |(k, m), (e, &j)| {
                        if j < m {
                            (e, j)
                        } else {
                            (k, m)
                        }
                    },
                );
        let w = element_info(&model, e_min, &apo_nodes);
        let mut line = format!(
            "step {:3} t {:.4} it {:2} minJ {:.3} [{} s={:.2} apo-node={} at ({:.0},{:.0},{:.0})] {:.1} s",
            step.step,
            step.time,
            step.iterations,
            j_min,
            w.block,
            w.s,
            w.touches_apo,
            w.centroid.x,
            w.centroid.y,
            w.centroid.z,
            start.elapsed().as_secs_f64()
        );
        if let (Some(first), Some(last)) = (step.history.first(), step.history.last()) {
            line += &format!(
                " |R|²/|R0|² {:.1e}",
                last.residual_norm2 / first.residual_norm2.max(f64::MIN_POSITIVE)
            );
        }
        if want_tracts && step.step > 0 {
            let l = mean_length(&carried(step));
            line += &format!(" tract {l:.2} mm ({:+.2})", l - l0);
        }
        println!("{line}");
        last_step = Some(step.clone());
    });
    println!(
        "reached t = {reached:.4} in {:.1} s, {total_iter} iterations",
        start.elapsed().as_secs_f64()
    );
    match result {
        Ok(sol) => println!("converged: {} steps, {} cut-backs", sol.steps, sol.cutbacks),
        Err(e) => {
            println!("FAILED: {e}");
            if let Some(step) = last_step {
                // The ten smallest J at the last converged state, with where they lie.
                let mut order: Vec<usize> = (0..step.element_j.len()).collect();
                order.sort_by(|&a, &b| step.element_j[a].total_cmp(&step.element_j[b]));
                for &e in order.iter().take(10) {
                    let w = element_info(&model, e, &apo_nodes);
                    println!(
                        "  elem {e:5} J {:.4} {} s={:.2} apo-node={} ({:.1},{:.1},{:.1})",
                        step.element_j[e],
                        w.block,
                        w.s,
                        w.touches_apo,
                        w.centroid.x,
                        w.centroid.y,
                        w.centroid.z
                    );
                }
            }
        }
    }
    Ok(())
}
