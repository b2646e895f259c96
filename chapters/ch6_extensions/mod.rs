//! Chapter 6: the future work the dissertation proposes (§6.2), run on the shared MG model of
//! chapters 4-6 (`crate::mg_model`) and the core's simulated ultrasound, in the text's order:
//!
//! 1. corrective probe alignment (§4.5, §6.2.2): the probe pitched onto the local aponeurosis
//!    against the unaligned probe;
//! 2. probe rotation and tilt (§6.2.2): yaw and roll from −40° to 40° at 9 sites around
//!    mid-belly, errors against the 3D truth and the count of ≥ 75 % fascicles, with the error
//!    slopes compared with Bolsterlee et al. (2016a);
//! 3. probe size (§6.2.2): two coupled 46 mm arrays with an 18 mm gap, 40 mm deep
//!    (`crate::ultrasound::composite`), against the 60 mm probe;
//! 4. fascicle curvature (§6.2.1, Equation 8, `crate::tract::curvature`), relaxed and contracted, by
//!    region and against the linearization errors, compared with Muramatsu et al. (2002);
//! 5. B-mode-like frames of representative probes (`crate::ultrasound::bmode`) beside their line drawings.
//!
//! The studies are in `studies` (their maths in its module text). The FE contraction does not
//! reach 50 % activation yet (chapter 4): every contracted result is reported as not computed
//! while `model.contracted` is `None`, and is filled in, with no code change, when it is `Some`.
//! Chapter 6 prints no numbers of its own (chapters/dissertation-numbers.csv has no ch6 rows);
//! the literature values are shown as comparisons, not graded.

mod figures;
pub mod inputs;
pub mod studies;
mod tables;

use crate::chapter::{ChapterEntry, ChapterError, ChapterFiles, ChapterReport, Context};
use crate::mg_model::MgModel;
use crate::report::{Registry, Tolerance};
use inputs::Inputs;
use studies::{AlignmentSite, Axis, CurvatureState, Metrics, SizeCase, Sweep};

pub const ENTRY: ChapterEntry = ChapterEntry {
    id: "ch6",
    folder: "ch6_extensions",
    title: "Chapter 6: the proposed future work, run (probe alignment, rotation, tilt and size; fascicle curvature)",
    run,
    check,
    contents,
};

pub(crate) const COMMAND: &str = "cargo run --release -- build --chapter ch6";
pub(crate) const INPUTS: &str = "chapters/ch6_extensions/inputs.toml";
pub(crate) const MODEL_INPUTS: &str = "chapters/mg_model/inputs.toml";
/// What the report says where a contracted result is missing.
pub const NOT_COMPUTED: &str =
    "not computed: the FE contraction did not reach 50 % activation (see chapter 4)";

fn contents() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "table ch6.inclinations",
            "aponeurosis inclination under the probe against §4.5",
        ),
        (
            "table ch6.alignment",
            "corrective pitch against the unaligned probe (§4.5)",
        ),
        (
            "table ch6.rotation",
            "errors and ≥ 75 % counts against the rotation angle (9 sites)",
        ),
        (
            "table ch6.tilt",
            "errors and ≥ 75 % counts against the tilt angle (9 sites)",
        ),
        (
            "table ch6.rotation_tilted",
            "the rotation sweep under a fixed 20° tilt",
        ),
        (
            "table ch6.slopes",
            "error slopes against Bolsterlee et al. (2016a)",
        ),
        (
            "table ch6.size",
            "coupled 110 mm probe against the 60 mm probe",
        ),
        (
            "table ch6.curvature",
            "fascicle curvature (Equation 8) against Muramatsu et al. (2002)",
        ),
        ("table ch6.bmode", "the B-mode-like frames"),
        (
            "figure ch6_alignment_errors",
            "linearization errors of the unaligned and pitched probes",
        ),
        (
            "figure ch6_rotation_*, ch6_tilt_*",
            "maps and curves of the sweeps",
        ),
        (
            "figure ch6_size_fraction",
            "fraction of each fascicle in the FOV, both probes",
        ),
        (
            "figure ch6_curvature_*",
            "curvature distribution and against the errors",
        ),
        (
            "figure ch6_bmode_*",
            "B-mode-like PNG beside the line drawing (SVG)",
        ),
    ]
}

/// Everything the chapter computed.
pub struct Results {
    pub inputs: Inputs,
    pub model: MgModel,
    pub alignment: Vec<AlignmentSite>,
    pub rotation: Sweep,
    pub tilt: Sweep,
    /// The rotation sweep under a fixed tilt (`[sweep].tilted_rotation_roll_deg`).
    pub rotation_tilted: Sweep,
    pub size: Vec<SizeCase>,
    pub curvature_relaxed: CurvatureState,
    pub curvature_contracted: Option<CurvatureState>,
}

/// Runs the chapter's studies on the shared model `model`.
pub fn compute(ctx: &Context, inputs: Inputs, model: MgModel) -> Result<Results, ChapterError> {
    ctx.say("  corrective probe alignment (§4.5, §6.2.2)");
    let alignment = studies::alignment(&model, &inputs)?;
    let angles = inputs.sweep.angles_deg();
    let sites = inputs.sweep.sites();
    ctx.say("  probe rotation and tilt at 9 sites (§6.2.2)");
    let rotation = studies::sweep(&model, "rotation", Axis::Rotation, 0.0, &angles, &sites)?;
    let tilt = studies::sweep(&model, "tilt", Axis::Tilt, 0.0, &angles, &sites)?;
    let rotation_tilted = studies::sweep(
        &model,
        "rotation_tilted",
        Axis::Rotation,
        inputs.sweep.tilted_rotation_roll_deg,
        &angles,
        &sites,
    )?;
    ctx.say("  probe size: two coupled arrays (§6.2.2)");
    let size = studies::size(&model, &inputs)?;
    ctx.say("  fascicle curvature (§6.2.1, Equation 8)");
    let (curvature_relaxed, curvature_contracted) = studies::curvature(&model, &inputs)?;
    Ok(Results {
        inputs,
        model,
        alignment,
        rotation,
        tilt,
        rotation_tilted,
        size,
        curvature_relaxed,
        curvature_contracted,
    })
}

const SV: Tolerance = Tolerance {
    rtol: 1e-6,
    atol: 1e-6,
};
const EX: Tolerance = Tolerance::EXACT;

/// `-40` → `m40`, `5` → `p5`, `0` → `0`: an angle in a quantity name.
pub fn angle_key(angle_deg: f64) -> String {
    let a = angle_deg.round() as i64;
    match a.signum() {
        -1 => format!("m{}", -a),
        1 => format!("p{a}"),
        _ => "0".into(),
    }
}

/// The metric columns every image reports: (key, unit, what, accessor).
pub type Accessor = fn(&Metrics) -> Option<f64>;
pub const METRICS: [(&str, &str, &str, Accessor); 9] = [
    (
        "fl3d_mean_mm",
        "mm",
        "mean 3D FL of the compared fascicles",
        |m| m.fl3d_mean_mm,
    ),
    (
        "fllin_mean_mm",
        "mm",
        "mean linearized FL of the compared fascicles",
        |m| m.fllin_mean_mm,
    ),
    (
        "pa3d_mean_deg",
        "deg",
        "mean 3D PA (iii) of the compared fascicles",
        |m| m.pa3d_mean_deg,
    ),
    (
        "palin_mean_deg",
        "deg",
        "mean linearized PA of the compared fascicles",
        |m| m.palin_mean_deg,
    ),
    ("fl_error_mm", "mm", "mean FL_lin − FL_3D", |m| {
        m.fl_error_mm
    }),
    ("fl_abs_error_mm", "mm", "mean |FL_lin − FL_3D|", |m| {
        m.fl_abs_error_mm
    }),
    (
        "fl_abs_error_pct",
        "%",
        "mean |FL_lin − FL_3D| / FL_3D (Equation 7)",
        |m| m.fl_abs_error_pct,
    ),
    ("pa_error_deg", "deg", "mean PA_lin − PA_3D", |m| {
        m.pa_error_deg
    }),
    ("pa_abs_error_deg", "deg", "mean |PA_lin − PA_3D|", |m| {
        m.pa_abs_error_deg
    }),
];

/// Adds the counts and errors of one image under `prefix`.
fn add_metrics(q: &mut Registry, prefix: &str, m: &Metrics) {
    q.add(
        &format!("{prefix}.n75"),
        "fascicles",
        m.n_present as f64,
        "fascicles ≥ 75 % in the FOV",
        EX,
    );
    q.add(
        &format!("{prefix}.n_in_fov"),
        "fascicles",
        m.n_in_fov as f64,
        "filtered fascicles in the FOV",
        EX,
    );
    q.add(
        &format!("{prefix}.n_compared"),
        "fascicles",
        m.n_compared as f64,
        "≥ 75 % fascicles with a linearized and a 3D value",
        EX,
    );
    if let Some(f) = m.mean_fraction_in_fov {
        q.add(
            &format!("{prefix}.fraction_in_fov_pct"),
            "%",
            100.0 * f,
            "mean percentage of each fascicle in the FOV (fascicles in the FOV)",
            SV,
        );
    }
    for (key, unit, what, get) in METRICS {
        if let Some(v) = get(m) {
            q.add(&format!("{prefix}.{key}"), unit, v, what, SV);
        }
    }
}

fn add_ols(
    q: &mut Registry,
    prefix: &str,
    what: &str,
    unit: &str,
    fit: &Option<crate::stats::Ols>,
) {
    if let Some(f) = fit {
        q.add(&format!("{prefix}_{unit}"), unit, f.slope, what, SV);
        q.add(&format!("{prefix}_r2"), "1", f.r_squared, "its R²", SV);
        q.add(
            &format!("{prefix}_n"),
            "images",
            f.n as f64,
            "images behind it",
            EX,
        );
    }
}

fn add_sweep(q: &mut Registry, s: &Sweep) {
    let p = format!("ch6.{}", s.key);
    q.add(
        &format!("{p}.missing_images"),
        "images",
        s.missing() as f64,
        "site × angle placements with no aponeurosis to fit",
        EX,
    );
    add_ols(
        q,
        &format!("{p}.fl_error_slope"),
        "least-squares slope of |FL error| against |angle|, all sites",
        "mm_per_deg",
        &s.slope(|m| m.fl_abs_error_mm),
    );
    add_ols(
        q,
        &format!("{p}.pa_error_slope"),
        "least-squares slope of |PA error| against |angle|, all sites",
        "deg_per_deg",
        &s.slope(|m| m.pa_abs_error_deg),
    );
    add_ols(
        q,
        &format!("{p}.pa_signed_error_slope"),
        "least-squares slope of the signed PA error against |angle|, all sites",
        "deg_per_deg",
        &s.slope(|m| m.pa_error_deg),
    );
    add_ols(
        q,
        &format!("{p}.n75_slope"),
        "least-squares slope of the ≥ 75 % count against |angle|, all sites",
        "per_deg",
        &s.slope(|m| Some(m.n_present as f64)),
    );
    for k in 0..s.sites.len() {
        if let Some(f) = s.site_slope(k, |m| m.fl_abs_error_mm) {
            q.add(
                &format!("{p}.site{k}.fl_error_slope_mm_per_deg"),
                "mm/deg",
                f.slope,
                "slope of |FL error| against |angle| at this site",
                SV,
            );
        }
    }
    for (k, a) in s.angles_deg.iter().enumerate() {
        let pre = format!("{p}.at_{}deg", angle_key(*a));
        for (key, unit, what, get) in [
            (
                "n75_mean",
                "fascicles",
                "mean over the sites of the ≥ 75 % count",
                (|m| Some(m.n_present as f64)) as Accessor,
            ),
            (
                "fl_error_mean_mm",
                "mm",
                "mean over the sites of the mean FL error",
                |m| m.fl_error_mm,
            ),
            (
                "fl_abs_error_mean_mm",
                "mm",
                "mean over the sites of the mean |FL error|",
                |m| m.fl_abs_error_mm,
            ),
            (
                "pa_error_mean_deg",
                "deg",
                "mean over the sites of the mean PA error",
                |m| m.pa_error_deg,
            ),
            (
                "pa_abs_error_mean_deg",
                "deg",
                "mean over the sites of the mean |PA error|",
                |m| m.pa_abs_error_deg,
            ),
        ] {
            if let Some(v) = s.angle_mean(k, get) {
                q.add(&format!("{pre}.{key}"), unit, v, what, SV);
            }
        }
    }
}

fn add_curvature(q: &mut Registry, state: &str, c: &CurvatureState) {
    let p = format!("ch6.curvature.{state}");
    let v = c.values();
    if let Ok(s) = crate::stats::summary(&v) {
        q.add(
            &format!("ch6.curvature.{state}_mean_per_m"),
            "1/m",
            s.mean,
            "mean over the fascicles of the mean curvature (Equation 8)",
            SV,
        );
        if let Some(sd) = s.sd {
            q.add(
                &format!("{p}.sd_per_m"),
                "1/m",
                sd,
                "its SD over the fascicles",
                SV,
            );
        }
        q.add(
            &format!("{p}.median_per_m"),
            "1/m",
            s.median,
            "median over the fascicles",
            SV,
        );
        q.add(
            &format!("{p}.max_per_m"),
            "1/m",
            s.max,
            "largest fascicle mean curvature",
            SV,
        );
    }
    q.add(
        &format!("{p}.n_fitted"),
        "fascicles",
        v.len() as f64,
        "fascicles with a polynomial fit",
        EX,
    );
    for (name, m) in studies::REGIONS.iter().zip(&c.regional) {
        if let Some(m) = m {
            q.add(
                &format!("{p}.{name}_mean_per_m"),
                "1/m",
                *m,
                "regional mean curvature",
                SV,
            );
        }
    }
    let (k, fl, pa): (Vec<f64>, Vec<f64>, Vec<f64>) =
        c.points
            .iter()
            .fold((vec![], vec![], vec![]), |(mut a, mut b, mut d), p| {
                a.push(p.0);
                b.push(p.1);
                d.push(p.2);
                (a, b, d)
            });
    for (key, y, unit) in [
        ("fl_abs_error", &fl, "mm_per_per_m"),
        ("pa_abs_error", &pa, "deg_per_per_m"),
    ] {
        if let Ok(f) = crate::stats::ols(&k, y) {
            q.add(&format!("{p}.{key}_vs_curvature_slope_{unit}"), unit, f.slope, "least-squares slope of the per-fascicle linearization error against its curvature (unrotated sites)", SV);
            q.add(
                &format!("{p}.{key}_vs_curvature_r"),
                "1",
                f.r,
                "its Pearson r",
                SV,
            );
            q.add(
                &format!("{p}.{key}_vs_curvature_p"),
                "1",
                f.p_slope,
                "p of the slope's t-test",
                SV,
            );
            q.add(
                &format!("{p}.{key}_vs_curvature_n"),
                "fascicle images",
                f.n as f64,
                "points behind it",
                EX,
            );
        }
    }
}

/// Every named quantity of the chapter.
pub fn quantities(r: &Results) -> Registry {
    let mut q = Registry::new();
    q.add(
        "ch6.contracted.computed",
        "1",
        if r.model.contracted.is_some() {
            1.0
        } else {
            0.0
        },
        "1 when the FE contraction reached the evaluation activation",
        EX,
    );
    q.add(
        "ch6.fe.calibrated",
        "1",
        if r.model.is_calibrated() { 1.0 } else { 0.0 },
        "1 when the contracted state comes from chapter 4's labelled calibration [fe.calibration]",
        EX,
    );
    for site in &r.alignment {
        let p = format!("ch6.alignment.{}", site.name);
        q.add(
            &format!("{p}.superficial_inclination_deg"),
            "deg",
            site.superficial_inclination_deg,
            "signed inclination of the superficial aponeurosis under the probe (atan of dy/dz)",
            SV,
        );
        q.add(
            &format!("{p}.deep_inclination_deg"),
            "deg",
            site.deep_inclination_deg,
            "signed inclination of the deep aponeurosis under the probe",
            SV,
        );
        for ((variant, _), (pitch, image)) in studies::ALIGNMENTS.iter().zip(&site.images) {
            let pre = format!("{p}.{variant}");
            q.add(
                &format!("{pre}.pitch_deg"),
                "deg",
                *pitch,
                "probe pitch",
                SV,
            );
            if let Some(i) = image {
                add_metrics(&mut q, &format!("{pre}.relaxed"), &i.relaxed);
                if let Some(c) = &i.contracted {
                    add_metrics(&mut q, &format!("{pre}.contracted"), c);
                }
            }
        }
        // The change the alignment makes to the linearized measurement.
        if let (Some(Some(u)), Some(Some(a))) = (
            site.images.first().map(|x| &x.1),
            site.images.get(1).map(|x| &x.1),
        ) {
            for (key, unit, get) in [
                ("fllin", "mm", (|m| m.fllin_mean_mm) as Accessor),
                ("palin", "deg", |m| m.palin_mean_deg),
                ("fl_abs_error", "mm", |m| m.fl_abs_error_mm),
                ("pa_abs_error", "deg", |m| m.pa_abs_error_deg),
            ] {
                if let (Some(x), Some(y)) = (get(&a.relaxed), get(&u.relaxed)) {
                    q.add(
                        &format!("{p}.superficial_minus_unaligned.{key}_{unit}"),
                        unit,
                        x - y,
                        "aligned − unaligned (relaxed)",
                        SV,
                    );
                }
            }
        }
    }
    let centroid_solid = |v: f64| {
        crate::mg_model::measure::face_angle_deg(
            &r.model.solid,
            v,
            r.model.inputs.probe.length_mm,
            r.model.inputs.probe.width_mm,
        )
    };
    q.add(
        "ch6.alignment.solid.deep_inclination_deg",
        "deg",
        centroid_solid(0.0),
        "deep face inclination at the centroid from the solid (chapter 4's measure)",
        SV,
    );
    q.add(
        "ch6.alignment.solid.superficial_inclination_deg",
        "deg",
        centroid_solid(1.0),
        "superficial face inclination at the centroid from the solid",
        SV,
    );
    for s in [&r.rotation, &r.tilt, &r.rotation_tilted] {
        add_sweep(&mut q, s);
    }
    for c in &r.size {
        let p = format!("ch6.size.{}.{}", c.site, c.probe);
        q.add(
            &format!("{p}.fov_length_mm"),
            "mm",
            c.length_mm,
            "length of the field of view",
            EX,
        );
        add_metrics(&mut q, &format!("{p}.relaxed"), &c.relaxed);
        if let Some(m) = &c.contracted {
            add_metrics(&mut q, &format!("{p}.contracted"), m);
        }
    }
    add_curvature(&mut q, "relaxed", &r.curvature_relaxed);
    if let Some(c) = &r.curvature_contracted {
        add_curvature(&mut q, "contracted", c);
    }
    q
}

/// Loads and checks this chapter's input files (see `ChapterEntry::check`).
fn check(ctx: &Context) -> Result<(), ChapterError> {
    ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    crate::mg_model::ModelInputs::load(ctx)?;
    Ok(())
}

fn run(ctx: &Context) -> Result<ChapterReport, ChapterError> {
    let ChapterFiles {
        inputs,
        published,
        narrative,
        mut hashes,
    } = ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    let model = MgModel::build(ctx)?;
    hashes.push(model.input_hash.clone());
    let settings = serde_json::json!({
        "sweep": inputs.sweep,
        "coupled_probe": inputs.coupled_probe,
        "curvature": inputs.curvature,
        "bmode": inputs.bmode,
        "contracted_computed": model.contracted.is_some(),
        "fe_calibrated": model.is_calibrated(),
    });
    let results = compute(ctx, inputs, model)?;
    let mut registry = quantities(&results);
    ctx.say("  B-mode-like frames and figures");
    let figures = figures::all(&results, &mut registry)?;
    Ok(ChapterReport {
        id: ENTRY.id.into(),
        title: ENTRY.title.into(),
        tables: tables::all(&results, &registry),
        registry,
        published,
        figures,
        narrative_template: narrative,
        inputs: hashes,
        settings,
        exports: Vec::new(),
    })
}
