//! The per-fascicle record of one probe placement as CSV (§4.3.5-4.3.6; what Figures 5.1 and 5.3
//! plot): per state and fascicle, the fraction in the FOV, the 3D and linearized length and
//! pennation, the curved 2D length, the filters, and the image's two aponeurosis lines. Written
//! by chapter 4's exports and by `fascicle probe` alike.

use super::aponeurosis::{AponeurosisLine, FallbackRule, LineRule};
use super::measure::PairMeasurement;
use super::table::ArchitectureTable;
use std::fmt::Write;

/// The columns of one aponeurosis line in the per-fascicle CSV.
const LINE_COLUMNS: &str = "slope,intercept_mm,r_squared,regression_r_squared,rule,points";

fn line_fields(line: &AponeurosisLine) -> String {
    let rule = match line.rule {
        LineRule::Regression => "regression",
        LineRule::Picks => "picks",
        LineRule::Fallback(FallbackRule::NearestMuscle) => "fallback_nearest_muscle",
        LineRule::Fallback(FallbackRule::MostSuperficial) => "fallback_most_superficial",
    };
    format!(
        "{},{},{},{},{rule},{}",
        line.slope, line.intercept, line.r_squared, line.regression_r_squared, line.n_points
    )
}

/// The per-fascicle CSV of one probe image (the contracted rows when `with_contracted`): one row
/// per fascicle and state, with the linearized pennation to the deep line (the reported angle)
/// and to the superficial line, and the state's two aponeurosis lines (`d = slope · a +
/// intercept` in image coordinates, mm; the R² of the points used and of the regression through
/// every surface sample in the FOV; the rule that made the line; the number of points it was
/// fitted through), repeated on each row so that every row stands alone.
pub fn records_csv(
    pair: &PairMeasurement,
    table: &ArchitectureTable,
    with_contracted: bool,
) -> String {
    let line_header = |side: &str| {
        LINE_COLUMNS
            .split(',')
            .map(|c| format!("{side}_line_{c}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut s = format!(
        "state,fascicle,fraction_in_fov,length_3d_mm,pennation_3d_deg,linearized_length_mm,linearized_pennation_deg,linearized_pennation_superficial_deg,curved_length_2d_mm,passes_filters,present,{},{}\n",
        line_header("superficial"),
        line_header("deep"),
    );
    let opt = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
    for (state, records, image) in [
        ("relaxed", &table.relaxed_records, &pair.relaxed),
        ("contracted", &table.contracted_records, &pair.contracted),
    ] {
        if state == "contracted" && !with_contracted {
            continue;
        }
        let lines = format!(
            "{},{}",
            line_fields(&image.lines.superficial),
            line_fields(&image.lines.deep)
        );
        for r in records {
            let superficial = image
                .fascicles
                .get(r.id)
                .filter(|f| f.id == r.id)
                .and_then(|f| f.linearized.as_ref().ok())
                .map(|l| l.pennation_superficial_rad.to_degrees());
            let _ = writeln!(
                s,
                "{state},{},{},{},{},{},{},{},{},{},{},{lines}",
                r.id,
                r.fraction_in_fov,
                r.length_3d_mm,
                r.pennation_3d_rad.to_degrees(),
                opt(r.linearized_length_mm),
                opt(r.linearized_pennation_rad.map(f64::to_degrees)),
                opt(superficial),
                r.curved_length_2d_mm,
                r.passes_filters,
                r.present
            );
        }
    }
    s
}
