//! The chapter's named quantities: per location (`ch5.loc.<key>.…`, the rows of Table 5 and
//! Appendix 2), at the reference (`ch5.ref.…`, `ch5.fig53.…`), by location against the reference
//! (`ch5.fig54.…`), the two method comparisons with their Wilcoxon tests (`ch5.tracking.…`,
//! `ch5.aponeurosis.…`, `ch5.wilcoxon.…`) and the counts the discussion (§5.5) states.
//!
//! Conventions: angles in degrees; an SD over a single fascicle is 0 (MATLAB's `std` of one value,
//! what the dissertation prints as "± 0.00"); percentage differences of the tables are signed,
//! `(3D − lin)/3D × 100` (item 22), and the errors of Equation 7 are absolute.

use super::{LocationResult, Results};
use crate::report::{Registry, Tolerance};
use crate::stats::{
    ols, percent_error_abs, percent_error_signed_table5, summary, wilcoxon_signed_rank_with,
    Summary, WilcoxonMethod, WilcoxonOptions,
};
use crate::ultrasound::{Change, FascicleRecord, MethodTable, StateRow};

/// Results of the imaging: reproduced to the solver-independent round-off of the geometry.
const SV: Tolerance = Tolerance {
    rtol: 1e-6,
    atol: 1e-6,
};
const EX: Tolerance = Tolerance::EXACT;

/// The state labels of quantity names.
pub const STATES: [&str; 2] = ["relaxed", "contracted"];

fn sd_or_zero(s: &Summary) -> f64 {
    s.sd.unwrap_or(0.0)
}

/// One method's state row as quantities under `pre` (`ch5.loc.<key>.<method>.<state>`).
fn add_state_row(q: &mut Registry, pre: &str, row: &StateRow, contracted: bool) {
    q.add(
        &format!("{pre}.n75"),
        "fascicles",
        row.n_present as f64,
        "fascicles ≥ 75 % present in the FOV",
        EX,
    );
    q.add(
        &format!("{pre}.n_in_fov"),
        "fascicles",
        row.n_in_fov as f64,
        "fascicles in the FOV (any part)",
        EX,
    );
    if contracted {
        if let Some(n) = row.n_present_both {
            q.add(
                &format!("{pre}.n75_both"),
                "fascicles",
                n as f64,
                "fascicles ≥ 75 % present both relaxed and contracted",
                EX,
            );
        }
    }
    if let Some(f) = row.mean_fraction_in_fov {
        q.add(
            &format!("{pre}.frac_fl_in_fov"),
            "1",
            f,
            "mean fraction of the 3D length in the FOV (≥ 75 % set)",
            SV,
        );
    }
    let mut put = |key: &str, s: &Option<Summary>, angle: bool, what: &str| {
        if let Some(s) = s {
            let f = |x: f64| if angle { x.to_degrees() } else { x };
            let unit = if angle { "deg" } else { "mm" };
            q.add(
                &format!("{pre}.{key}_mean_{unit}"),
                unit,
                f(s.mean),
                what,
                SV,
            );
            q.add(
                &format!("{pre}.{key}_sd_{unit}"),
                unit,
                f(sd_or_zero(s)),
                "its SD (0 for one fascicle)",
                SV,
            );
        }
    };
    put("fl", &row.length_mm, false, "mean FL of the ≥ 75 % set");
    put("pa", &row.pennation_rad, true, "mean PA of the ≥ 75 % set");
    put(
        "fl_all",
        &row.all_length_mm,
        false,
        "mean FL of all fascicles in the FOV",
    );
    put(
        "pa_all",
        &row.all_pennation_rad,
        true,
        "mean PA of all fascicles in the FOV",
    );
}

fn add_change(q: &mut Registry, pre: &str, suffix: &str, c: &Change, what: &str) {
    if let Some(d) = c.length_mm {
        q.add(
            &format!("{pre}.dfl{suffix}_mm"),
            "mm",
            d,
            &format!("change in mean FL, {what}"),
            SV,
        );
    }
    if let Some(d) = c.pennation_rad {
        q.add(
            &format!("{pre}.dpa{suffix}_deg"),
            "deg",
            d.to_degrees(),
            &format!("change in mean PA, {what}"),
            SV,
        );
    }
}

fn add_method(q: &mut Registry, pre: &str, m: &MethodTable, contracted: bool) {
    add_state_row(q, &format!("{pre}.relaxed"), &m.relaxed, false);
    if contracted {
        add_state_row(q, &format!("{pre}.contracted"), &m.contracted, true);
        add_change(
            q,
            pre,
            "",
            &m.window_change,
            "≥ 75 % sets (window tracking)",
        );
        add_change(
            q,
            pre,
            "_all",
            &m.all_window_change,
            "all fascicles in the FOV",
        );
        add_change(
            q,
            &format!("{pre}.track"),
            "",
            &m.fascicle_change,
            "the relaxed ≥ 75 % fascicles followed (fascicle tracking)",
        );
        q.add(
            &format!("{pre}.track.n"),
            "fascicles",
            m.fascicle_change.n as f64,
            "relaxed ≥ 75 % fascicles followed to the contracted image",
            EX,
        );
    }
}

/// The signed percentage difference of two optional values (`None` when either is missing or the
/// 3D value is zero).
fn signed(lin: Option<f64>, three_d: Option<f64>) -> Option<f64> {
    percent_error_signed_table5(lin?, three_d?).ok()
}

fn mean(s: &Option<Summary>) -> Option<f64> {
    s.map(|s| s.mean)
}

/// The percentage-difference rows of Table 5 / Appendix 2 at one location.
fn add_percent_errors(q: &mut Registry, l: &LocationResult, contracted: bool) {
    let t = &l.reused.table;
    let pre = format!("ch5.loc.{}.pcterr", l.key);
    let states: Vec<(&str, &StateRow, &StateRow)> = if contracted {
        vec![
            ("relaxed", &t.three_d.relaxed, &t.linearized.relaxed),
            (
                "contracted",
                &t.three_d.contracted,
                &t.linearized.contracted,
            ),
        ]
    } else {
        vec![("relaxed", &t.three_d.relaxed, &t.linearized.relaxed)]
    };
    for (st, d3, lin) in states {
        for (key, l_v, d_v) in [
            ("avg_fl_pct", mean(&lin.length_mm), mean(&d3.length_mm)),
            (
                "avg_pa_pct",
                mean(&lin.pennation_rad),
                mean(&d3.pennation_rad),
            ),
            (
                "fl_all_pct",
                mean(&lin.all_length_mm),
                mean(&d3.all_length_mm),
            ),
            (
                "pa_all_pct",
                mean(&lin.all_pennation_rad),
                mean(&d3.all_pennation_rad),
            ),
        ] {
            if let Some(e) = signed(l_v, d_v) {
                q.add(
                    &format!("{pre}.{st}.{key}"),
                    "%",
                    e,
                    "(3D − linearized)/3D × 100, as Table 5 and Appendix 2 print",
                    SV,
                );
            }
        }
    }
    if contracted {
        for (key, l_v, d_v) in [
            (
                "dfl_pct",
                t.linearized.window_change.length_mm,
                t.three_d.window_change.length_mm,
            ),
            (
                "dpa_pct",
                t.linearized.window_change.pennation_rad,
                t.three_d.window_change.pennation_rad,
            ),
        ] {
            if let Some(e) = signed(l_v, d_v) {
                q.add(
                    &format!("{pre}.{key}"),
                    "%",
                    e,
                    "(3D − linearized)/3D × 100 of the change in mean",
                    SV,
                );
            }
        }
    }
}

/// Equation 7 of the ≥ 75 % means at one location and state.
fn eq7_of_means(l: &LocationResult, contracted_state: bool) -> Option<f64> {
    let t = &l.reused.table;
    let (lin, d3) = if contracted_state {
        (&t.linearized.contracted, &t.three_d.contracted)
    } else {
        (&t.linearized.relaxed, &t.three_d.relaxed)
    };
    percent_error_abs(mean(&lin.length_mm)?, mean(&d3.length_mm)?).ok()
}

/// The fascicles of Figures 5.1 and 5.3: in the FOV, passing the filters, linearized.
pub fn visible(records: &[FascicleRecord]) -> Vec<&FascicleRecord> {
    records
        .iter()
        .filter(|r| r.passes_filters && r.fraction_in_fov > 0.0 && r.linearized_length_mm.is_some())
        .collect()
}

/// Equation 7 for one fascicle (linearized against 3D length).
pub fn eq7(r: &FascicleRecord) -> Option<f64> {
    percent_error_abs(r.linearized_length_mm?, r.length_3d_mm).ok()
}

fn add_reference(q: &mut Registry, r: &Results) {
    let refl = r.reference();
    let contracted = r.contracted;
    if let Some(e) = eq7_of_means(refl, false) {
        q.add(
            "ch5.ref.linearized.fl_error_pct_initial",
            "%",
            e,
            "Eq. 7 of the relaxed ≥ 75 % means at the reference",
            SV,
        );
    }
    if contracted {
        if let Some(e) = eq7_of_means(refl, true) {
            q.add(
                "ch5.ref.linearized.fl_error_pct_final",
                "%",
                e,
                "Eq. 7 of the contracted ≥ 75 % means at the reference",
                SV,
            );
            if let Some(e0) = eq7_of_means(refl, false).filter(|e0| *e0 > 0.0) {
                q.add(
                    "ch5.ref.linearized.fl_error_ratio_final_initial",
                    "1",
                    e / e0,
                    "contracted Eq. 7 error over relaxed one at the reference (§5.5 \"almost 3 times\")",
                    SV,
                );
            }
        }
    }
    if let Some(c) = r.by_label(&r.inputs.centroid.label) {
        if let Some(e) = eq7_of_means(c, false) {
            q.add(
                "ch5.centroid.linearized.fl_error_pct_initial",
                "%",
                e,
                "Eq. 7 of the relaxed ≥ 75 % means at the centroid",
                SV,
            );
        }
    }
    // Per fascicle (Figures 5.1 and 5.3).
    let vis = visible(&refl.reused.table.relaxed_records);
    let errors: Vec<f64> = vis.iter().filter_map(|f| eq7(f)).collect();
    let curved: Vec<f64> = vis
        .iter()
        .filter_map(|f| percent_error_abs(f.curved_length_2d_mm, f.length_3d_mm).ok())
        .collect();
    q.add(
        "ch5.ref.n_visible",
        "fascicles",
        vis.len() as f64,
        "fascicles in the FOV at the reference that pass the filters and are linearized",
        EX,
    );
    if let Ok(s) = summary(&errors) {
        q.add(
            "ch5.ref.linearized.fl_error_pct_mean",
            "%",
            s.mean,
            "mean Eq. 7 error of the linearized FL over the fascicles in the FOV",
            SV,
        );
    }
    if let Ok(s) = summary(&curved) {
        q.add(
            "ch5.ref.curved.fl_error_pct_mean",
            "%",
            s.mean,
            "mean Eq. 7 error of the curved 2D FL over the fascicles in the FOV",
            SV,
        );
    }
    let x: Vec<f64> = vis.iter().map(|f| 100.0 * f.fraction_in_fov).collect();
    if let Ok(fit) = ols(&x, &errors) {
        for (name, v, unit, what) in [
            (
                "ch5.fig53.n",
                fit.n as f64,
                "fascicles",
                "points of the fit",
            ),
            (
                "ch5.fig53.slope",
                fit.slope,
                "%/%",
                "slope of Eq. 7 error against % in FOV",
            ),
            (
                "ch5.fig53.slope_se",
                fit.slope_se,
                "%/%",
                "its standard error",
            ),
            ("ch5.fig53.intercept", fit.intercept, "%", "intercept"),
            ("ch5.fig53.r", fit.r, "1", "correlation coefficient"),
            ("ch5.fig53.r_squared", fit.r_squared, "1", "r²"),
            (
                "ch5.fig53.p",
                fit.p_slope,
                "1",
                "two-sided p of the slope (t-test)",
            ),
            (
                "ch5.fig53.inverse",
                f64::from(u8::from(fit.slope < 0.0)),
                "1",
                "1 when the relation is inverse (negative slope), as §5.4.1 reports",
            ),
        ] {
            q.add(name, unit, v, what, SV);
        }
    }
}

/// The linearized ≥ 75 % row of `l` in a state.
fn lin_row(l: &LocationResult, contracted_state: bool) -> &StateRow {
    let t = &l.reused.table.linearized;
    if contracted_state {
        &t.contracted
    } else {
        &t.relaxed
    }
}

fn add_location_differences(q: &mut Registry, r: &Results, k_sd: f64) {
    let refl = r.reference();
    let mut ratios = Vec::new();
    for l in r.others() {
        let mut dfl = [None, None];
        for (s, st) in STATES.iter().enumerate() {
            let contracted_state = s == 1;
            if contracted_state && !r.contracted {
                continue;
            }
            let (row, base) = (
                lin_row(l, contracted_state),
                lin_row(refl, contracted_state),
            );
            let pre = format!("ch5.fig54.{}.{st}", l.key);
            for (key, unit, v, b, angle) in [
                ("dfl_mm", "mm", row.length_mm, base.length_mm, false),
                (
                    "dpa_deg",
                    "deg",
                    row.pennation_rad,
                    base.pennation_rad,
                    true,
                ),
            ] {
                let (Some(v), Some(b)) = (v, b) else { continue };
                let f = |x: f64| if angle { x.to_degrees() } else { x };
                let d = f(v.mean) - f(b.mean);
                if !angle {
                    dfl[s] = Some(d);
                }
                q.add(
                    &format!("{pre}.{key}"),
                    unit,
                    d,
                    "≥ 75 % linearized mean here minus at the reference",
                    SV,
                );
                q.add(
                    &format!("{pre}.{}_within_sd", &key[1..3]),
                    "1",
                    f64::from(u8::from(d.abs() <= k_sd * f(sd_or_zero(&b)))),
                    "1 when within the SD criterion of the reference's SD (filled symbol, Figure 5.4B)",
                    EX,
                );
            }
        }
        if let [Some(a), Some(b)] = dfl {
            if a != 0.0 {
                ratios.push((b / a).abs());
            }
        }
    }
    if let Some(m) = ratios.iter().copied().reduce(f64::max) {
        q.add(
            "ch5.fig54.max_ratio_contracted_relaxed_fl",
            "1",
            m,
            "largest |contracted FL difference| / |relaxed FL difference| over the locations",
            SV,
        );
    }
}

/// The paired per-location changes of one comparison, its summaries and Wilcoxon test.
struct Paired {
    labels: Vec<String>,
    a: Vec<f64>,
    b: Vec<f64>,
}

/// The per-location (window, fascicle) and (relaxed lines, refit lines) changes, FL in mm and PA in
/// degrees, over the locations where both members of the pair exist.
fn pairs(r: &Results, fl: bool, aponeurosis: bool) -> Paired {
    let mut p = Paired {
        labels: Vec::new(),
        a: Vec::new(),
        b: Vec::new(),
    };
    let pick = |c: &Change| {
        if fl {
            c.length_mm
        } else {
            c.pennation_rad.map(f64::to_degrees)
        }
    };
    for l in &r.locations {
        let window = pick(&l.reused.table.linearized.window_change);
        let other = if aponeurosis {
            l.refit
                .as_ref()
                .ok()
                .and_then(|p| pick(&p.table.linearized.window_change))
        } else {
            pick(&l.reused.table.linearized.fascicle_change)
        };
        if let (Some(x), Some(y)) = (window, other) {
            p.labels.push(l.location.label.clone());
            p.a.push(x);
            p.b.push(y);
        }
    }
    p
}

/// The per-location pairs of a comparison, for the tables and figures.
pub fn paired_changes(r: &Results, fl: bool, aponeurosis: bool) -> Vec<(String, f64, f64)> {
    let p = pairs(r, fl, aponeurosis);
    p.labels
        .into_iter()
        .zip(p.a.into_iter().zip(p.b))
        .map(|(l, (a, b))| (l, a, b))
        .collect()
}

fn add_summary(q: &mut Registry, pre: &str, unit: &str, values: &[f64]) {
    if let Ok(s) = summary(values) {
        q.add(
            &format!("{pre}_mean_{unit}"),
            unit,
            s.mean,
            "mean over the locations",
            SV,
        );
        q.add(
            &format!("{pre}_sd_{unit}"),
            unit,
            sd_or_zero(&s),
            "its sample SD",
            SV,
        );
        q.add(
            &format!("{pre}_median_{unit}"),
            unit,
            s.median,
            "median over the locations",
            SV,
        );
        q.add(
            &format!("{pre}_n"),
            "locations",
            s.n as f64,
            "locations",
            EX,
        );
    }
}

fn add_comparisons(q: &mut Registry, r: &Results) {
    let opts = WilcoxonOptions {
        exact_max_n: r.inputs.statistics.exact_max_n,
        continuity_correction: r.inputs.statistics.continuity_correction,
        zero_rtol: r.inputs.statistics.zero_difference_rtol,
    };
    for (aponeurosis, group, a_name, b_name) in [
        (false, "tracking", "window", "fascicle"),
        (true, "aponeurosis", "relaxed", "contracted"),
    ] {
        for (fl, key, unit) in [(true, "fl", "mm"), (false, "pa", "deg")] {
            let p = pairs(r, fl, aponeurosis);
            add_summary(q, &format!("ch5.{group}.{a_name}.d{key}"), unit, &p.a);
            add_summary(q, &format!("ch5.{group}.{b_name}.d{key}"), unit, &p.b);
            if let Ok(w) = wilcoxon_signed_rank_with(&p.a, &p.b, &opts) {
                let pre = format!("ch5.wilcoxon.{group}.{key}");
                q.add(
                    &format!("{pre}.p"),
                    "1",
                    w.p_two_sided,
                    "two-sided p (Wilcoxon signed-rank)",
                    SV,
                );
                q.add(&format!("{pre}.w"), "1", w.statistic, "W = min(W+, W−)", SV);
                q.add(
                    &format!("{pre}.n"),
                    "pairs",
                    w.n_nonzero as f64,
                    "non-zero pairs",
                    EX,
                );
                q.add(
                    &format!("{pre}.exact"),
                    "1",
                    f64::from(u8::from(w.method == WilcoxonMethod::Exact)),
                    "1 when the exact distribution gave p",
                    EX,
                );
            }
        }
    }
    // §5.4.4: the contracted-lines PA change without the outlier locations.
    let pa = pairs(r, false, true);
    let kept: Vec<f64> =
        pa.b.iter()
            .copied()
            .filter(|d| d.abs() <= r.inputs.aponeurosis.outlier_abs_dpa_deg)
            .collect();
    if let Ok(s) = summary(&kept) {
        q.add(
            "ch5.aponeurosis.contracted.dpa_mean_without_outliers_deg",
            "deg",
            s.mean,
            "mean change in PA with refitted lines, outlier locations excluded",
            SV,
        );
        q.add(
            "ch5.aponeurosis.contracted.dpa_sd_without_outliers_deg",
            "deg",
            sd_or_zero(&s),
            "its SD",
            SV,
        );
        q.add(
            "ch5.aponeurosis.contracted.n_outliers",
            "locations",
            (pa.b.len() - kept.len()) as f64,
            "locations excluded as outliers",
            EX,
        );
    }
}

/// The counts and bounds §5.5 states, over the locations and both states.
fn add_discussion(q: &mut Registry, r: &Results) {
    if !r.contracted {
        return;
    }
    let mut max_fl: f64 = 0.0;
    let mut max_pa: f64 = 0.0;
    let mut single = 0;
    let mut single_negative = 0;
    let mut more = 0;
    for l in &r.locations {
        let t = &l.reused.table;
        let mut any_single = false;
        let mut any_negative = false;
        for (d3, lin) in [
            (&t.three_d.relaxed, &t.linearized.relaxed),
            (&t.three_d.contracted, &t.linearized.contracted),
        ] {
            if let Some(e) = signed(mean(&lin.length_mm), mean(&d3.length_mm)) {
                max_fl = max_fl.max(e.abs());
                if e.abs() < 9.5 {
                    any_single = true;
                    any_negative |= e < -0.5;
                }
            }
            if let Some(e) = signed(mean(&lin.pennation_rad), mean(&d3.pennation_rad)) {
                max_pa = max_pa.max(e.abs());
            }
        }
        single += usize::from(any_single);
        single_negative += usize::from(any_single && any_negative);
        more += usize::from(t.linearized.contracted.n_present > t.linearized.relaxed.n_present);
    }
    for (name, v, unit, what) in [
        (
            "ch5.discussion.max_abs_avg_fl_pct",
            max_fl,
            "%",
            "largest |% difference| of the ≥ 75 % mean FL, all locations and states",
        ),
        (
            "ch5.discussion.max_abs_avg_pa_pct",
            max_pa,
            "%",
            "largest |% difference| of the ≥ 75 % mean PA, all locations and states",
        ),
        (
            "ch5.discussion.n_locations_single_digit_fl_pct",
            single as f64,
            "locations",
            "locations with a single-digit (rounded) FL % difference in at least one state",
        ),
        (
            "ch5.discussion.n_locations_single_digit_negative",
            single_negative as f64,
            "locations",
            "of these, locations with a negative one",
        ),
        (
            "ch5.discussion.n_locations_more_contracted",
            more as f64,
            "locations",
            "locations with more ≥ 75 % fascicles contracted than relaxed",
        ),
    ] {
        q.add(name, unit, v, what, SV);
    }
}

fn add_inputs(q: &mut Registry, r: &Results) {
    let f = &r.model.inputs.filters;
    q.add(
        "ch5.input.presence_pct",
        "%",
        f.presence_pct,
        "≥ 75 % presence criterion ([filters] of the model)",
        EX,
    );
    q.add(
        "ch5.input.sd_criterion",
        "SD",
        f.sd_criterion,
        "within-SD criterion ([filters] of the model)",
        EX,
    );
    q.add(
        "ch5.input.n_locations",
        "locations",
        r.locations.len() as f64,
        "locations imaged (the reference and A-I)",
        EX,
    );
    let refl = &r.inputs.reference;
    q.add(
        "ch5.input.reference.x_mm",
        "mm",
        refl.offset_mm[0],
        "reference location, mediolateral",
        EX,
    );
    q.add(
        "ch5.input.reference.z_mm",
        "mm",
        refl.offset_mm[1],
        "reference location, proximodistal",
        EX,
    );
    for l in &r.inputs.location {
        q.add(
            &format!("ch5.input.loc.{}.x_mm", l.label),
            "mm",
            l.offset_mm[0],
            "location, mediolateral",
            EX,
        );
        q.add(
            &format!("ch5.input.loc.{}.z_mm", l.label),
            "mm",
            l.offset_mm[1],
            "location, proximodistal",
            EX,
        );
    }
    q.add(
        "ch5.n_not_imaged",
        "locations",
        r.failed.len() as f64,
        "locations where no aponeurosis line could be fitted under the probe (table ch5.table4 names them)",
        EX,
    );
    q.add(
        "ch5.contracted_available",
        "1",
        f64::from(u8::from(r.contracted)),
        "1 when the FE contraction reached the evaluation state",
        EX,
    );
    q.add(
        "ch5.fe.reached_time",
        "1",
        r.model.fe.reached_time,
        "last converged time of the FE ramp with Table 4.2 B's materials (1 = complete)",
        SV,
    );
    q.add(
        "ch5.fe.calibrated",
        "1",
        f64::from(u8::from(r.model.is_calibrated())),
        "1 when the contracted state comes from chapter 4's labelled calibration [fe.calibration]",
        EX,
    );
}

/// The chapter's named quantities.
pub fn quantities(r: &Results) -> Registry {
    let mut q = Registry::new();
    add_inputs(&mut q, r);
    for l in &r.locations {
        let t = &l.reused.table;
        add_method(
            &mut q,
            &format!("ch5.loc.{}.3d", l.key),
            &t.three_d,
            r.contracted,
        );
        add_method(
            &mut q,
            &format!("ch5.loc.{}.lin", l.key),
            &t.linearized,
            r.contracted,
        );
        add_percent_errors(&mut q, l, r.contracted);
        if r.contracted {
            let pre = format!("ch5.loc.{}.refit", l.key);
            let Ok(refit) = &l.refit else { continue };
            let lr = &refit.table.linearized;
            add_change(
                &mut q,
                &pre,
                "",
                &lr.window_change,
                "≥ 75 % sets, contracted lines refitted",
            );
            add_change(
                &mut q,
                &pre,
                "_all",
                &lr.all_window_change,
                "all fascicles, contracted lines refitted",
            );
        }
    }
    add_reference(&mut q, r);
    add_location_differences(&mut q, r, r.model.inputs.filters.sd_criterion);
    if r.contracted {
        add_comparisons(&mut q, r);
        add_discussion(&mut q, r);
    }
    q
}
