//! Chapter 5: the 2D-3D error study (§5.3-5.4, Table 4 of chapter 5, Table 5, Figures 5.1-5.7,
//! Appendices 1-2), on the shared MG model of chapters 4-6 (`crate::mg_model`), in the text's
//! order:
//!
//! 1. **3D against 2D at the reference location** `[15, 5]` (§5.3.1, Figures 5.1-5.2): every
//!    fascicle in the FOV with its relaxed 3D, 2D curved and linearized length and pennation;
//!    the means over all fascicles in the FOV and over the ≥ 75 % set, and their changes with
//!    contraction; the percentage error of Equation 7,
//!    `E = |FL_lin − FL_3D| / FL_3D × 100`, per fascicle and of the means.
//! 2. **Figure 5.3**: `E_i` against the percentage of fascicle `i` in the FOV, `100 f_i`, with the
//!    least-squares line `E = a + b·100 f` (slope, intercept, r, the t-test p of the slope); the
//!    text's "inverse relationship" is `b < 0`.
//! 3. **Table 5 and Appendix 2**: per location and state, both methods' rows
//!    (`crate::ultrasound::ArchitectureTable`) and the signed percentage differences the tables
//!    print, `(3D − lin)/3D × 100` (item 22 of DISSERTATION-INCONSISTENCIES.md).
//! 4. **Location** (§5.3.2, Figure 5.4): the difference of the ≥ 75 % linearized means at each
//!    location from the reference's, `Δ_L = m_L − m_ref`, relaxed and contracted; Figure 5.4B's map
//!    marks the sign of `Δ_L` and whether `|Δ_L| ≤ k·SD_ref` (k = 1, `[filters].sd_criterion`).
//!    Figure 5.5: the change in mean linearized FL and PA with contraction at each location.
//! 5. **Window against fascicle tracking** (§5.3.3, Figure 5.6) and **relaxed against contracted
//!    aponeurosis lines** (§5.3.4, Figure 5.7): the per-location changes, paired across locations,
//!    their means ± SD and medians, and the Wilcoxon matched-pairs signed-rank test
//!    (`crate::stats::wilcoxon`: exact p for small n without ties, else the normal approximation
//!    with tie correction).
//! 6. **Appendix 1**: a line drawing of each image (fascicles in the FOV, the aponeurosis lines,
//!    the FOV box), relaxed and contracted.
//!
//! The contracted state is the FE contraction at 50 % activation (`MgModel::contracted`). While
//! it is `None` (the contraction does not converge yet; chapter 4), only relaxed quantities are
//! emitted and every contracted or change number grades as missing with that reason; the same
//! code fills them in when the contraction lands (tests/ch5_chapter.rs drives it with a stand-in
//! contracted state).

mod figures;
pub mod inputs;
mod quantities;
mod tables;

use crate::chapter::{ChapterEntry, ChapterError, ChapterFiles, ChapterReport, Context};
use crate::mg_model::imaging::Placement;
use crate::mg_model::MgModel;
use crate::report::Published;
use crate::ultrasound::ContractedLines;
use inputs::{Inputs, Location};
pub use quantities::quantities;

pub const ENTRY: ChapterEntry = ChapterEntry {
    id: "ch5",
    folder: "ch5_error_study",
    title: "Chapter 5: 2D ultrasound against 3D architecture, imaging location and two tracking assumptions",
    run,
    check,
    contents,
};

const COMMAND: &str = "cargo run --release -- build --chapter ch5";
const INPUTS: &str = "chapters/ch5_error_study/inputs.toml";
const MODEL_INPUTS: &str = "chapters/mg_model/inputs.toml";

/// The reason every contracted or change number is missing while the FE contraction does not
/// reach the evaluation state.
pub const NO_CONTRACTION: &str =
    "not computed: the FE contraction did not reach 50 % activation; see chapter 4";

fn contents() -> Vec<(&'static str, &'static str)> {
    vec![
        ("table ch5.table4", "Table 4 (ch5): the probe locations"),
        (
            "table ch5.s5_4_1",
            "§5.4.1: 3D against linearized at [15,5], and the changes",
        ),
        (
            "table ch5.table5",
            "Table 5: [0,0] and [15,5], 3D, linearized and % difference",
        ),
        (
            "table ch5.fig5_3",
            "Figure 5.3: least-squares fit of FL error against % in FOV",
        ),
        (
            "table ch5.fig5_4a",
            "Figure 5.4A: differences from the reference by location",
        ),
        (
            "table ch5.fig5_5",
            "Figure 5.5: change in mean linearized FL and PA by location",
        ),
        (
            "table ch5.tracking",
            "Figure 5.6: window against fascicle tracking, Wilcoxon",
        ),
        (
            "table ch5.aponeurosis",
            "Figure 5.7: relaxed against contracted aponeurosis lines, Wilcoxon",
        ),
        (
            "table ch5.app2.*",
            "Appendix 2: linearized, 3D and % error tables by location",
        ),
        (
            "figure ch5_fig5_1_*",
            "Figure 5.1: per-fascicle 3D, curved and linearized FL and PA; B/D the means ± SD",
        ),
        (
            "figure ch5_fig5_2a_change_length, ch5_fig5_2b_change_pennation",
            "Figure 5.2: the change of the means with contraction",
        ),
        (
            "figure ch5_fig5_3_error_vs_fov",
            "Figure 5.3: FL error against % in FOV",
        ),
        (
            "figure ch5_fig5_4b_map",
            "Figure 5.4B: map of differences from the reference",
        ),
        (
            "figure ch5_fig5_5_change_length, ch5_fig5_5_change_pennation",
            "Figure 5.5: the change in mean linearized FL and PA by location",
        ),
        (
            "figure ch5_fig5_6_*, ch5_fig5_7_*",
            "Figures 5.6 and 5.7: tracking and aponeurosis-line comparisons, FL and PA",
        ),
        (
            "figure ch5_app1_*",
            "Appendix 1: line drawings of each image",
        ),
    ]
}

/// One probe location, imaged with the relaxed aponeurosis lines reused in the contracted image
/// (the default, §4.3.5) and with lines refitted to the contracted aponeuroses (§5.3.4).
pub struct LocationResult {
    pub location: Location,
    pub key: String,
    pub reused: Placement,
    /// The refitted-lines image (an error when the contracted aponeuroses give no line here).
    pub refit: Result<Placement, String>,
}

/// Everything the chapter computed.
pub struct Results {
    pub inputs: Inputs,
    pub model: MgModel,
    /// The locations of `[[location]]` in order (Appendix 2's locations 1-9), then the reference;
    /// those that could be imaged.
    pub locations: Vec<LocationResult>,
    /// Locations that could not be imaged (no aponeurosis line under the probe), with why.
    pub failed: Vec<(Location, String)>,
    /// Whether the contracted state is a computed one.
    pub contracted: bool,
}

impl Results {
    /// The reference location's result (always present: it is the last).
    pub fn reference(&self) -> &LocationResult {
        self.locations.last().expect("the reference is imaged")
    }

    /// The location with `label`.
    pub fn by_label(&self, label: &str) -> Option<&LocationResult> {
        self.locations.iter().find(|l| l.location.label == label)
    }

    /// Every location of the inputs, imaged or not, in Appendix 2's order (the reference last).
    pub fn all_locations(&self) -> Vec<Location> {
        let mut all = self.inputs.location.clone();
        all.push(self.inputs.reference.clone());
        all
    }

    /// The locations other than the reference.
    pub fn others(&self) -> &[LocationResult] {
        &self.locations[..self.locations.len() - 1]
    }
}

/// Images the model at every location of `inputs` (the reference last), both aponeurosis options.
pub fn compute(ctx: &Context, inputs: Inputs, model: MgModel) -> Result<Results, ChapterError> {
    ctx.say("  simulated ultrasound at the reference and locations A-I (§5.3.1-5.3.4)");
    let all: Vec<Location> = inputs
        .location
        .iter()
        .cloned()
        .chain(std::iter::once(inputs.reference.clone()))
        .collect();
    let reused_options = model.imaging_options();
    let refit_options = crate::mg_model::imaging::ImagingOptions {
        contracted_lines: ContractedLines::Refit,
        ..reused_options
    };
    let mut locations = Vec::new();
    let mut failed = Vec::new();
    for location in all {
        let probe = [model.probe_at(location.offset_mm)];
        match model.image(&probe, &reused_options) {
            Ok(mut reused) => {
                let refit = model
                    .image(&probe, &refit_options)
                    .map_err(|e| e.to_string())
                    .map(|mut p| p.remove(0));
                locations.push(LocationResult {
                    key: location.key(),
                    location,
                    reused: reused.remove(0),
                    refit,
                });
            }
            Err(e) if location != inputs.reference => failed.push((location, e.to_string())),
            Err(e) => return Err(ChapterError::compute("ch5/ultrasound at the reference", e)),
        }
    }
    Ok(Results {
        inputs,
        contracted: model.contracted.is_some(),
        model,
        locations,
        failed,
    })
}

/// The chapter's figures for computed results `r` and their quantities `q`.
pub fn figures(
    r: &Results,
    q: &crate::report::Registry,
) -> Result<Vec<crate::report::Figure>, ChapterError> {
    figures::all(r, q)
}

/// The chapter's tables for computed results `r`, their quantities and the printed numbers.
pub fn tables(
    r: &Results,
    q: &crate::report::Registry,
    published: &Published,
) -> Vec<crate::report::Table> {
    tables::all(r, q, published)
}

/// Whether quantity `name` needs the contracted state.
pub fn needs_contraction(name: &str) -> bool {
    let group = [
        "ch5.tracking.",
        "ch5.aponeurosis.",
        "ch5.wilcoxon.",
        "ch5.discussion.",
    ]
    .iter()
    .any(|p| name.starts_with(p));
    let contracted = [".contracted", ".track", ".refit", "_final", "ratio"]
        .iter()
        .any(|p| name.contains(p));
    let change = [".dfl", ".dpa", "pcterr.d"]
        .iter()
        .any(|p| name.contains(p))
        && !name.contains(".relaxed.");
    group || contracted || change
}

/// Says in each printed number's `why` why its quantity is missing from `registry`.
fn explain_missing(
    published: &mut Published,
    registry: &crate::report::Registry,
    contracted: bool,
    failed: &[(Location, String)],
) {
    for n in &mut published.number {
        let Some(q) = n.quantity.as_deref() else {
            continue;
        };
        if registry.get(q).is_some() {
            continue;
        }
        let not_imaged = failed.iter().find(|(l, _)| {
            let k = l.key();
            q.starts_with(&format!("ch5.loc.{k}.")) || q.starts_with(&format!("ch5.fig54.{k}."))
        });
        let reason = if let Some((l, e)) = not_imaged {
            format!("not computed: no image at {} ({e})", l.bracket())
        } else if !contracted && needs_contraction(q) {
            NO_CONTRACTION.to_string()
        } else {
            format!("not computed: no fascicle of this model meets the set's criterion here ({q})")
        };
        n.why = Some(match n.why.take() {
            Some(w) => format!("{reason}. {w}"),
            None => reason,
        });
    }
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
        mut published,
        narrative,
        mut hashes,
    } = ChapterFiles::<Inputs>::load(ctx, ENTRY.folder)?;
    let model = MgModel::build(ctx)?;
    hashes.push(model.input_hash.clone());
    let settings = serde_json::json!({
        "probe": model.inputs.probe,
        "filters": model.inputs.filters,
        "fe_reached_time": model.fe.reached_time,
        "fe_calibrated": model.is_calibrated(),
        "contracted_state": model.contracted.is_some(),
        "statistics": inputs.statistics,
    });
    let results = compute(ctx, inputs, model)?;
    let registry = quantities(&results);
    explain_missing(
        &mut published,
        &registry,
        results.contracted,
        &results.failed,
    );
    let tables = tables::all(&results, &registry, &published);
    let figures = figures::all(&results, &registry)?;
    // Per-fascicle measurements at every location, for other tools.
    let exports = results
        .locations
        .iter()
        .map(|l| {
            (
                format!("fascicles_{}.csv", l.key),
                crate::mg_model::export::placement_csv(&l.reused).into_bytes(),
            )
        })
        .collect();
    Ok(ChapterReport {
        id: ENTRY.id.into(),
        title: ENTRY.title.into(),
        registry,
        published,
        tables,
        figures,
        narrative_template: narrative,
        inputs: hashes,
        settings,
        exports,
    })
}
