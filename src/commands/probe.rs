//! `fascicle probe --tracts FILE --superficial SURF --deep SURF --probe probe.toml --out DIR`: the
//! simulated ultrasound of §4.3.5-§4.3.6 on a user's tracts and aponeuroses
//! (`crate::own_muscle::probe`), relaxed and, with `--tracts-contracted` or an FE solution
//! `--displacement FILE.vtu` (`crate::own_muscle::displacement`), contracted. Writes
//! `table.csv` and `table.json` (the rows of Table 4.3 per probe placement: 3D, curved 2D and
//! linearized), `fascicles_<x>_<z>.csv` (per fascicle, as chapter 4 exports them), the simulated
//! images `image_<x>_<z>_<state>.svg` / `.png` and `probe.html` (all of it on one page).

use super::{check_out, fail, write_all};
use crate::own_muscle::displacement::Displacement;
use crate::own_muscle::probe::{self, Aponeurosis, ProbeFile, ProbeImage, ProbedModel};
use crate::own_muscle::{OwnError, Units};
use crate::stats::Summary;
use crate::ultrasound::{records_csv, AponeurosisLine, Change, MethodTable, StateRow};
use std::fmt::Write;
use std::path::Path;

/// What the command was asked.
pub struct ProbeArgs<'a> {
    pub tracts: &'a Path,
    pub tracts_contracted: Option<&'a Path>,
    pub displacement: Option<&'a Path>,
    pub displacement_mesh: Option<&'a Path>,
    pub superficial: &'a Path,
    pub deep: &'a Path,
    pub superficial_contracted: Option<&'a Path>,
    pub deep_contracted: Option<&'a Path>,
    pub pennation: Option<&'a Path>,
    pub probe: &'a Path,
    pub units: Units,
    pub out: &'a Path,
    pub quiet: bool,
}

/// Runs the command; returns the exit code.
pub fn run(a: &ProbeArgs) -> i32 {
    if let Err(code) = check_out(a.out) {
        return code;
    }
    match compute(a) {
        Ok(files) => write_all(a.out, &files, a.quiet),
        Err(e) => fail(&e),
    }
}

fn usage(message: String) -> OwnError {
    OwnError::Input {
        file: "command line".into(),
        message,
    }
}

/// Reads every input and builds the model the probe sees.
fn read_model(a: &ProbeArgs, file: &ProbeFile) -> Result<ProbedModel, OwnError> {
    if a.superficial_contracted.is_some() != a.deep_contracted.is_some() {
        return Err(usage(
            "--superficial-contracted and --deep-contracted go together: give both or neither"
                .into(),
        ));
    }
    let depth = -(file.probe.probes()[0].rotation() * nalgebra::Vector3::y());
    let spacing = file.analysis.surface_sample_mm;
    let surface = |path: &Path, side| probe::read_surface(path, side, &depth, spacing, a.units);
    let relaxed = probe::read_tracts(a.tracts, a.units)?;
    let displacement = match a.displacement {
        Some(path) => Some(Displacement::read(path, a.displacement_mesh, a.units)?),
        None => None,
    };
    let mut unlocated = None;
    let contracted = match a.tracts_contracted {
        None => match &displacement {
            Some(d) => {
                let (c, n) = d.carry_tracts(&relaxed)?;
                unlocated = Some([n, 0]);
                Some(c)
            }
            None => None,
        },
        Some(path) => {
            let c = probe::read_tracts(path, a.units)?;
            if let Some((i, _)) = relaxed
                .iter()
                .zip(&c)
                .enumerate()
                .find(|(_, (r, c))| r.len() != c.len())
            {
                return Err(OwnError::input(path, format!("tract {i} has {} points, the relaxed one {}: expected the relaxed tracts deformed (same tracts, same points)", c[i].len(), relaxed[i].len())));
            }
            if c.len() != relaxed.len() {
                return Err(OwnError::input(
                    path,
                    format!(
                        "{} tracts, the relaxed file {}: expected the relaxed tracts deformed",
                        c.len(),
                        relaxed.len()
                    ),
                ));
            }
            Some(c)
        }
    };
    let superficial = surface(a.superficial, Aponeurosis::Superficial)?;
    let deep = surface(a.deep, Aponeurosis::Deep)?;
    let (superficial_contracted, deep_contracted) = match (
        a.superficial_contracted,
        a.deep_contracted,
    ) {
        (Some(s), Some(d)) => (
            surface(s, Aponeurosis::Superficial)?,
            surface(d, Aponeurosis::Deep)?,
        ),
        _ if displacement.is_some() => {
            let d = displacement.as_ref().expect("matched");
            let (s, d2) = (d.carry(&superficial), d.carry(&deep));
            if let Some(u) = &mut unlocated {
                u[1] = s.unlocated + d2.unlocated;
            }
            (s.points, d2.points)
        }
        _ => {
            if file.analysis.contracted_lines == probe::LinesKey::Refit {
                return Err(usage(format!("{}: analysis.contracted_lines = \"refit\" fits the contracted lines to the contracted aponeuroses: give --superficial-contracted and --deep-contracted", a.probe.display())));
            }
            (superficial.clone(), deep.clone())
        }
    };
    let (relaxed_pa_deg, contracted_pa_deg) = match a.pennation {
        Some(path) => probe::read_pennation(path, relaxed.len())?,
        None => {
            let angles = |tracts: &[Vec<nalgebra::Vector3<f64>>], s, d| -> Vec<f64> {
                tracts
                    .iter()
                    .map(|t| probe::pennation_3d_deg(t, s, d).unwrap_or(90.0))
                    .collect()
            };
            let r = angles(&relaxed, &superficial, &deep);
            let c = match &contracted {
                Some(c) => angles(c, &superficial_contracted, &deep_contracted),
                None => r.clone(),
            };
            (r, c)
        }
    };
    let reference = match file.probe.reference_mm {
        Some([x, y, z]) => nalgebra::Vector3::new(x, y, z),
        None => probe::default_reference(&superficial, &deep),
    };
    Ok(ProbedModel {
        relaxed,
        contracted,
        superficial,
        deep,
        superficial_contracted,
        deep_contracted,
        relaxed_pa_deg,
        contracted_pa_deg,
        reference,
        unlocated,
        logged_step: displacement.as_ref().and_then(|d| d.step),
    })
}

fn compute(a: &ProbeArgs) -> Result<Vec<(String, Vec<u8>)>, OwnError> {
    let file: ProbeFile = crate::inputs::load(a.probe)?;
    check_unique_offsets(a.probe, &file)?;
    let model = read_model(a, &file)?;
    if !a.quiet {
        eprintln!(
            "imaging {} tracts with {} probe placement(s)",
            model.relaxed.len(),
            file.probe.offsets_mm.len()
        );
        if let Some((step, time)) = model.logged_step {
            eprintln!("displacement: the logfile's last step, {step} at t = {time}");
        }
        if let Some([tracts, surfaces]) = model.unlocated.filter(|u| u[0] + u[1] > 0) {
            eprintln!("note: {tracts} tract points and {surfaces} surface samples lie outside the displacement's mesh and moved with a located neighbour");
        }
    }
    let images = probe::image(&model, &file).map_err(|e| {
        OwnError::input(
            a.probe,
            format!("{e} (is the probe over the muscle? the offsets are from the reference point [{:.3}, {:.3}, {:.3}] mm)", model.reference.x, model.reference.y, model.reference.z),
        )
    })?;
    let contracted = model.contracted.is_some();
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let mut csv = String::from("offset_x_mm,offset_z_mm,method,quantity,state,n,mean,sd\n");
    let mut json = Vec::new();
    let mut pages = Vec::new();
    for image in &images {
        let [x, z] = image.probe.offset_mm;
        let rows = table_rows(image, contracted);
        for r in &rows {
            for (state, cell) in [("relaxed", &r.relaxed), ("contracted", &r.contracted)] {
                if let Some(c) = cell {
                    let opt = |v: Option<f64>| v.map(|v| format!("{v:?}")).unwrap_or_default();
                    let _ = writeln!(
                        csv,
                        "{x},{z},{},{},{state},{},{},{}",
                        r.method,
                        r.quantity,
                        c.n,
                        opt(c.mean),
                        opt(c.sd)
                    );
                }
            }
        }
        json.push(serde_json::json!({
            "offset_mm": image.probe.offset_mm,
            "probe": image.probe,
            "frame": image.pair.frame,
            "lines": { "relaxed": image.pair.relaxed.lines, "contracted": image.pair.contracted.lines },
            "three_d": image.table.three_d,
            "linearized": image.table.linearized,
            "curved_2d_length_mm": image.curved_length_mm,
        }));
        files.push((
            format!("fascicles_{x}_{z}.csv"),
            records_csv(&image.pair, &image.table, contracted).into_bytes(),
        ));
        let mut figures = Vec::new();
        for (state, measurement) in [
            ("relaxed", &image.pair.relaxed),
            ("contracted", &image.pair.contracted),
        ] {
            if state == "contracted" && !contracted {
                continue;
            }
            let records = if state == "relaxed" {
                &image.table.relaxed_records
            } else {
                &image.table.contracted_records
            };
            let present: Vec<usize> = records.iter().filter(|r| r.present).map(|r| r.id).collect();
            let title = format!("Simulated image at [{x}, {z}] mm, {state}");
            let (chart, _) =
                crate::ultrasound::drawing::draw_image(&title, &image.pair, measurement, &present);
            let name = format!("image_{x}_{z}_{state}");
            let failed = |e: crate::plot::PlotError| OwnError::Failed {
                file: name.clone(),
                message: e.to_string(),
            };
            let svg = crate::plot::svg(&chart, &name).map_err(failed)?;
            let png = crate::plot::png(&chart, &name).map_err(failed)?;
            figures.push(serde_json::json!({
                "svg": svg,
                "file": format!("{name}.svg"),
                "caption": format!("{title}: aponeurosis lines (black), the 2D curved fascicles in the field of view (blue), linearized (orange; red: the {} present ones)", present.len()),
            }));
            files.push((format!("{name}.svg"), svg.into_bytes()));
            files.push((format!("{name}.png"), png));
        }
        pages.push(serde_json::json!({
            "id": format!("probe_{x}_{z}"),
            "x": x,
            "z": z,
            "probe": describe_probe(image),
            "lines": format!("{}; {}", describe_line(&image.pair.relaxed.lines.superficial), describe_line(&image.pair.relaxed.lines.deep)),
            "rows": rows.iter().map(|r| serde_json::json!({
                "method": r.method,
                "quantity": r.quantity,
                "relaxed": r.relaxed.as_ref().map(Cell::text).unwrap_or_default(),
                "contracted": r.contracted.as_ref().map(Cell::text).unwrap_or_default(),
            })).collect::<Vec<_>>(),
            "figures": figures,
        }));
    }
    let inputs = [
        ("tracts, relaxed", Some(a.tracts)),
        ("tracts, contracted", a.tracts_contracted),
        ("contracted state (FE displacement)", a.displacement),
        ("superficial aponeurosis", Some(a.superficial)),
        ("deep aponeurosis", Some(a.deep)),
        (
            "superficial aponeurosis, contracted",
            a.superficial_contracted,
        ),
        ("deep aponeurosis, contracted", a.deep_contracted),
        ("3D pennation per tract", a.pennation),
        ("probe", Some(a.probe)),
    ];
    let mut context = tera::Context::new();
    context.insert(
        "inputs",
        &inputs
            .iter()
            .filter_map(|(what, f)| {
                f.map(|f| serde_json::json!({"what": what, "file": f.display().to_string()}))
            })
            .collect::<Vec<_>>(),
    );
    context.insert("placements", &pages);
    context.insert("contracted", &contracted);
    context.insert("max_length", &file.analysis.max_length_3d_mm);
    context.insert("max_pennation", &file.analysis.max_pennation_3d_deg);
    context.insert("min_fraction", &(100.0 * file.analysis.min_fraction_in_fov));
    let html =
        crate::report::render::render_page("probe.html", PROBE_HTML, &context).map_err(|e| {
            OwnError::Failed {
                file: "probe.html".into(),
                message: e.to_string(),
            }
        })?;
    let summary = serde_json::json!({
        "reference_mm": [model.reference.x, model.reference.y, model.reference.z],
        "tracts": model.relaxed.len(),
        "contracted": contracted,
        "unlocated_points": model.unlocated.map(|[t, s]| serde_json::json!({"tracts": t, "surfaces": s})),
        "logged_step": model.logged_step.map(|(step, time)| serde_json::json!({"step": step, "time": time})),
        "angles": "radians in three_d and linearized (the library's unit); degrees in table.csv",
        "placements": json,
    });
    files.push(("table.csv".into(), csv.into_bytes()));
    files.push((
        "table.json".into(),
        (serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n").into_bytes(),
    ));
    files.push(("probe.html".into(), html.into_bytes()));
    Ok(files)
}

const PROBE_HTML: &str = include_str!("../../templates/probe.html.tera");

fn check_unique_offsets(path: &Path, file: &ProbeFile) -> Result<(), OwnError> {
    let o = &file.probe.offsets_mm;
    for i in 0..o.len() {
        if let Some(j) = (0..i).find(|&j| o[j] == o[i]) {
            return Err(OwnError::input(
                path,
                format!(
                    "key `probe.offsets_mm`: offsets {j} and {i} are both {:?}: expected distinct placements",
                    o[i]
                ),
            ));
        }
    }
    Ok(())
}

fn describe_probe(image: &ProbeImage) -> String {
    let p = &image.probe;
    format!(
        "{} × {} mm footprint, roll {}°, pitch {}°, yaw {}°, centre ({:.3}, {:.3}, {:.3}) mm",
        p.length_mm,
        p.width_mm,
        p.roll_deg,
        p.pitch_deg,
        p.yaw_deg,
        image.pair.frame.centre.x,
        image.pair.frame.centre.y,
        image.pair.frame.centre.z
    )
}

fn describe_line(l: &AponeurosisLine) -> String {
    format!(
        "{:?}: depth = {:.4} a + {:.3} mm (R² {:.3}, {} points, {:?})",
        l.side, l.slope, l.intercept, l.r_squared, l.n_points, l.rule
    )
}

/// One cell of the table: a count, with a mean and SD where the quantity has them.
struct Cell {
    n: usize,
    mean: Option<f64>,
    sd: Option<f64>,
}

impl Cell {
    fn count(n: usize) -> Cell {
        Cell {
            n,
            mean: None,
            sd: None,
        }
    }

    fn summary(s: Option<Summary>, scale: f64) -> Cell {
        match s {
            Some(s) => Cell {
                n: s.n,
                mean: Some(s.mean * scale),
                sd: s.sd.map(|v| v * scale),
            },
            None => Cell::count(0),
        }
    }

    fn change(c: &Change, length: bool) -> Cell {
        Cell {
            n: c.n,
            mean: if length {
                c.length_mm
            } else {
                c.pennation_rad.map(f64::to_degrees)
            },
            sd: None,
        }
    }

    fn text(&self) -> String {
        match (self.mean, self.sd) {
            (Some(m), Some(s)) => format!("{m:.2} ± {s:.2} ({})", self.n),
            (Some(m), None) => format!("{m:.2} ({})", self.n),
            _ => format!("{}", self.n),
        }
    }
}

/// One row of the table: a quantity of one method in both states.
struct Row {
    method: &'static str,
    quantity: &'static str,
    relaxed: Option<Cell>,
    contracted: Option<Cell>,
}

fn state_rows(method: &'static str, t: &MethodTable, contracted: bool) -> Vec<Row> {
    let deg = 1f64.to_degrees();
    let both = |f: &dyn Fn(&StateRow) -> Cell, quantity| Row {
        method,
        quantity,
        relaxed: Some(f(&t.relaxed)),
        contracted: contracted.then(|| f(&t.contracted)),
    };
    let change = |c: &Change, length, quantity| Row {
        method,
        quantity,
        relaxed: None,
        contracted: contracted.then(|| Cell::change(c, length)),
    };
    let mut rows = vec![
        both(
            &|s| Cell::count(s.n_present),
            "fascicles ≥ threshold present",
        ),
        Row {
            method,
            quantity: "present both relaxed and contracted",
            relaxed: None,
            contracted: contracted.then(|| Cell::count(t.contracted.n_present_both.unwrap_or(0))),
        },
        both(
            &|s| Cell {
                n: s.n_present,
                mean: s.mean_fraction_in_fov,
                sd: None,
            },
            "mean fraction of FL in FOV",
        ),
        both(&|s| Cell::summary(s.length_mm, 1.0), "FL (mm)"),
        both(&|s| Cell::summary(s.pennation_rad, deg), "PA (deg)"),
        both(
            &|s| Cell::summary(s.all_length_mm, 1.0),
            "FL of all fascicles in FOV (mm)",
        ),
        both(
            &|s| Cell::summary(s.all_pennation_rad, deg),
            "PA of all fascicles in FOV (deg)",
        ),
    ];
    rows.push(change(&t.window_change, true, "change in mean FL (mm)"));
    rows.push(change(&t.window_change, false, "change in mean PA (deg)"));
    rows.push(change(
        &t.fascicle_change,
        true,
        "change in FL, fascicles tracked (mm)",
    ));
    rows.push(change(
        &t.fascicle_change,
        false,
        "change in PA, fascicles tracked (deg)",
    ));
    rows
}

fn table_rows(image: &ProbeImage, contracted: bool) -> Vec<Row> {
    let mut rows = state_rows("3D", &image.table.three_d, contracted);
    rows.push(Row {
        method: "2D curved",
        quantity: "FL (mm)",
        relaxed: Some(Cell::summary(image.curved_length_mm[0], 1.0)),
        contracted: contracted.then(|| Cell::summary(image.curved_length_mm[1], 1.0)),
    });
    rows.extend(state_rows(
        "linearized",
        &image.table.linearized,
        contracted,
    ));
    rows
}
