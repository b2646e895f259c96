//! Steps 6 and 7: the filters of §4.3.6 and the summary rows of Table 4.3, Table 5 and Appendix 2,
//! for the 3D and the linearized measurements, plus the window/fascicle tracking of §5.3.3.
//!
//! **Filters (step 6).** A fascicle enters the analysis when its *relaxed* 3D length is
//! `≤ 75 mm` (the physiological maximum of §4.3.6) and its relaxed 3D pennation is `≤ 90°`; the
//! filter is decided once, on the relaxed state, and applies to both states (§4.4.1: fascicles
//! "75 mm or shorter … when relaxed"; Table 5's single contracted fascicle at `[15,5]` is 76.79 mm
//! long, so the contracted length was not filtered). A NaN pennation fails the filter. In one
//! state, a filtered fascicle is *present* when `fraction in FOV ≥ 75 %`, and *in the FOV* when
//! the fraction is `> 0`.
//!
//! **Rows (step 7)**, per method `M` (3D or linearized) and state, over the fascicles that pass
//! the filters and have a value for `M` (every fascicle has a 3D length; the 3D pennation must be
//! finite; the linearized value exists when the fascicle could be linearized):
//!
//! - `n_present`: size of the present set `P_s` (fraction ≥ 75 %);
//! - `n_present_both` (contracted only): `|P_relaxed ∩ P_contracted|`;
//! - mean fraction in FOV over `P_s`; summaries (mean ± SD, …) of FL and PA over `P_s`;
//! - summaries of FL and PA over all fascicles in the FOV, `A_s` (fraction > 0);
//! - *window tracking* change (the experimental one): `mean_{P_c} − mean_{P_r}` (and the same over
//!   `A_s`);
//! - *fascicle tracking* change (§5.3.3, possible only in a model): the fascicles of `P_r`
//!   followed to the contracted state, `mean_{i ∈ T} (v_i^c − v_i^r)` where `T ⊆ P_r` are those
//!   with a contracted value (for the linearized method: still in the FOV and linearizable).
//!
//! Angles are in radians. The per-fascicle records carry everything Figure 5.1 and Figure 5.3
//! plot (fraction, 3D and linearized FL and PA, curved 2D length).

use super::measure::{measure_pair, PairMeasurement, PairOptions, StateGeometry, StateMeasurement};
use super::probe::Probe;
use super::UltrasoundError;
use crate::stats::{summary, Summary};
use nalgebra::Vector3;

/// Thresholds of the filters (§4.3.6; the ≥ 75 % presence criterion of §4.4.3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Filters {
    pub max_length_3d_mm: f64,
    pub max_pennation_3d_rad: f64,
    pub min_fraction_in_fov: f64,
}

impl Default for Filters {
    fn default() -> Self {
        Filters {
            max_length_3d_mm: 75.0,
            max_pennation_3d_rad: std::f64::consts::FRAC_PI_2,
            min_fraction_in_fov: 0.75,
        }
    }
}

/// The caller's 3D pennation angle of every fascicle in each state, radians (e.g. the mean of
/// the deep and superficial end-tangent angles, `pennation3d`).
#[derive(Debug, Clone, Copy)]
pub struct Pennation3d<'a> {
    pub relaxed: &'a [f64],
    pub contracted: &'a [f64],
}

/// One fascicle in one state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FascicleRecord {
    pub id: usize,
    pub fraction_in_fov: f64,
    pub length_3d_mm: f64,
    pub pennation_3d_rad: f64,
    pub linearized_length_mm: Option<f64>,
    pub linearized_pennation_rad: Option<f64>,
    pub curved_length_2d_mm: f64,
    /// Passes the 3D filters (decided on the relaxed state).
    pub passes_filters: bool,
    /// `passes_filters` and fraction ≥ the presence threshold.
    pub present: bool,
}

/// The rows of one method in one state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StateRow {
    pub n_present: usize,
    /// `|P_relaxed ∩ P_contracted|`; `None` in the relaxed row.
    pub n_present_both: Option<usize>,
    pub mean_fraction_in_fov: Option<f64>,
    pub length_mm: Option<Summary>,
    pub pennation_rad: Option<Summary>,
    pub n_in_fov: usize,
    pub all_length_mm: Option<Summary>,
    pub all_pennation_rad: Option<Summary>,
}

/// Change from relaxed to contracted of a pair of means (`None` when either set is empty).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Change {
    /// Number of fascicles behind the contracted value (window) or followed (fascicle tracking).
    pub n: usize,
    pub length_mm: Option<f64>,
    pub pennation_rad: Option<f64>,
}

/// Table 4.3 / Table 5 / Appendix 2 rows for one method.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodTable {
    pub relaxed: StateRow,
    pub contracted: StateRow,
    /// Window tracking over the present sets.
    pub window_change: Change,
    /// Window tracking over all fascicles in the FOV.
    pub all_window_change: Change,
    /// Fascicle tracking of the relaxed present set.
    pub fascicle_change: Change,
}

/// Both methods and the per-fascicle records.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArchitectureTable {
    pub three_d: MethodTable,
    pub linearized: MethodTable,
    pub relaxed_records: Vec<FascicleRecord>,
    pub contracted_records: Vec<FascicleRecord>,
}

/// Step 6: which fascicles pass the 3D filters, decided on the relaxed state.
pub fn passes_filters(
    relaxed: &StateMeasurement,
    relaxed_pennation_3d: &[f64],
    filters: &Filters,
) -> Result<Vec<bool>, UltrasoundError> {
    check_count("relaxed", relaxed, relaxed_pennation_3d)?;
    Ok(relaxed
        .fascicles
        .iter()
        .zip(relaxed_pennation_3d)
        .map(|(f, pa)| {
            f.length_3d_mm <= filters.max_length_3d_mm && *pa <= filters.max_pennation_3d_rad
        })
        .collect())
}

fn check_count(
    state: &'static str,
    measurement: &StateMeasurement,
    pennation: &[f64],
) -> Result<(), UltrasoundError> {
    if measurement.fascicles.len() != pennation.len() {
        return Err(UltrasoundError::PennationCount {
            state,
            fascicles: measurement.fascicles.len(),
            angles: pennation.len(),
        });
    }
    Ok(())
}

/// The per-fascicle records of one state.
pub fn fascicle_records(
    state: &StateMeasurement,
    pennation_3d: &[f64],
    passes: &[bool],
    filters: &Filters,
) -> Vec<FascicleRecord> {
    state
        .fascicles
        .iter()
        .zip(pennation_3d)
        .zip(passes)
        .map(|((f, &pa), &ok)| {
            let lin = f.linearized.as_ref().ok();
            FascicleRecord {
                id: f.id,
                fraction_in_fov: f.fraction_in_fov,
                length_3d_mm: f.length_3d_mm,
                pennation_3d_rad: pa,
                linearized_length_mm: lin.map(|l| l.length_mm),
                linearized_pennation_rad: lin.map(|l| l.pennation_deep_rad),
                curved_length_2d_mm: f.curved.length_mm,
                passes_filters: ok,
                present: ok && f.fraction_in_fov >= filters.min_fraction_in_fov,
            }
        })
        .collect()
}

/// The (FL, PA) a method assigns to a record, when it has one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Method {
    ThreeD,
    Linearized,
}

impl Method {
    fn value(self, r: &FascicleRecord) -> Option<(f64, f64)> {
        match self {
            Method::ThreeD => r
                .pennation_3d_rad
                .is_finite()
                .then_some((r.length_3d_mm, r.pennation_3d_rad)),
            Method::Linearized => r.linearized_length_mm.zip(r.linearized_pennation_rad),
        }
    }
}

fn summarize_values(values: &[f64]) -> Option<Summary> {
    summary(values).ok()
}

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Records of a method's present set (`present == true`) or in-FOV set (`present == false`).
fn set(records: &[FascicleRecord], method: Method, present: bool) -> Vec<&FascicleRecord> {
    records
        .iter()
        .filter(|r| {
            let member = if present {
                r.present
            } else {
                r.passes_filters && r.fraction_in_fov > 0.0
            };
            member && method.value(r).is_some()
        })
        .collect()
}

fn lengths_and_angles(set: &[&FascicleRecord], method: Method) -> (Vec<f64>, Vec<f64>) {
    set.iter().filter_map(|r| method.value(r)).unzip()
}

fn state_row(records: &[FascicleRecord], method: Method, both: Option<usize>) -> StateRow {
    let present = set(records, method, true);
    let in_fov = set(records, method, false);
    let (fl, pa) = lengths_and_angles(&present, method);
    let (all_fl, all_pa) = lengths_and_angles(&in_fov, method);
    let fractions: Vec<f64> = present.iter().map(|r| r.fraction_in_fov).collect();
    StateRow {
        n_present: present.len(),
        n_present_both: both,
        mean_fraction_in_fov: mean(&fractions),
        length_mm: summarize_values(&fl),
        pennation_rad: summarize_values(&pa),
        n_in_fov: in_fov.len(),
        all_length_mm: summarize_values(&all_fl),
        all_pennation_rad: summarize_values(&all_pa),
    }
}

fn window_change(
    relaxed: &[FascicleRecord],
    contracted: &[FascicleRecord],
    method: Method,
    present: bool,
) -> Change {
    let r = lengths_and_angles(&set(relaxed, method, present), method);
    let c = lengths_and_angles(&set(contracted, method, present), method);
    let diff = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a - b);
    Change {
        n: c.0.len(),
        length_mm: diff(mean(&c.0), mean(&r.0)),
        pennation_rad: diff(mean(&c.1), mean(&r.1)),
    }
}

fn fascicle_change(
    relaxed: &[FascicleRecord],
    contracted: &[FascicleRecord],
    method: Method,
) -> Change {
    let (dl, da): (Vec<f64>, Vec<f64>) = set(relaxed, method, true)
        .iter()
        .filter_map(|r| {
            let (l0, a0) = method.value(r)?;
            let (l1, a1) = method.value(contracted.get(r.id)?)?;
            Some((l1 - l0, a1 - a0))
        })
        .unzip();
    Change {
        n: dl.len(),
        length_mm: mean(&dl),
        pennation_rad: mean(&da),
    }
}

fn method_table(
    relaxed: &[FascicleRecord],
    contracted: &[FascicleRecord],
    method: Method,
) -> MethodTable {
    let present_relaxed: Vec<usize> = set(relaxed, method, true).iter().map(|r| r.id).collect();
    let both = set(contracted, method, true)
        .iter()
        .filter(|r| present_relaxed.binary_search(&r.id).is_ok())
        .count();
    MethodTable {
        relaxed: state_row(relaxed, method, None),
        contracted: state_row(contracted, method, Some(both)),
        window_change: window_change(relaxed, contracted, method, true),
        all_window_change: window_change(relaxed, contracted, method, false),
        fascicle_change: fascicle_change(relaxed, contracted, method),
    }
}

/// Steps 1-7 for one probe placement: both states measured ([`measure_pair`]) and tabulated
/// ([`summarize`]); the chapters and `fascicle probe` image through it.
pub fn image_placement(
    probe: &Probe,
    reference: Vector3<f64>,
    relaxed: &StateGeometry,
    contracted: &StateGeometry,
    options: &PairOptions,
    pennation_3d: Pennation3d,
    filters: &Filters,
) -> Result<(PairMeasurement, ArchitectureTable), UltrasoundError> {
    let pair = measure_pair(probe, reference, relaxed, contracted, options)?;
    let table = summarize(&pair, pennation_3d, filters)?;
    Ok((pair, table))
}

/// Step 7: the summary rows of both methods for one probe placement.
pub fn summarize(
    pair: &PairMeasurement,
    pennation_3d: Pennation3d,
    filters: &Filters,
) -> Result<ArchitectureTable, UltrasoundError> {
    check_count("contracted", &pair.contracted, pennation_3d.contracted)?;
    let passes = passes_filters(&pair.relaxed, pennation_3d.relaxed, filters)?;
    let relaxed_records = fascicle_records(&pair.relaxed, pennation_3d.relaxed, &passes, filters);
    let contracted_records =
        fascicle_records(&pair.contracted, pennation_3d.contracted, &passes, filters);
    Ok(ArchitectureTable {
        three_d: method_table(&relaxed_records, &contracted_records, Method::ThreeD),
        linearized: method_table(&relaxed_records, &contracted_records, Method::Linearized),
        relaxed_records,
        contracted_records,
    })
}
