//! Chapter 4's validation against in vivo ultrasound (§4.3.6, §4.4.4, Table 4.1, Figure 4.10):
//! the model's linearized architecture at the centroid, at the text's optimal location [15, 5] and
//! at the best location of the scan (`scan.rs`, beyond the text), each quantity as a z-score
//! `(model − mean) / SD` against Table 4.1 and counted within 1 SD; and the scan's summary.
//!
//! The scan scores four quantities (relaxed FL and PA, their changes); the contracted means, the
//! relaxed ones plus the window-tracking changes (`scan.rs`), are z-scored too, for Table 4.1's
//! contracted column, but not counted.

use super::scan::{self, LocationScore};
use super::Results;
use crate::report::{Registry, Tolerance};

/// Table 4.1's six quantities in its printed order (FL, then PA; relaxed, contracted, change):
/// the key of `ch4.validation.<location>.<key>_{<unit>,z}` and the unit.
pub(super) const QUANTITIES: [(&str, &str); 6] = [
    ("fl", "mm"),
    ("flc", "mm"),
    ("dfl", "mm"),
    ("pa", "deg"),
    ("pac", "deg"),
    ("dpa", "deg"),
];

/// The model's values of [`QUANTITIES`] at a scored location.
fn values(s: &LocationScore) -> [Option<f64>; 6] {
    let plus = |a: Option<f64>, d: Option<f64>| a.zip(d).map(|(a, d)| a + d);
    [
        s.fl_mm,
        plus(s.fl_mm, s.dfl_mm),
        s.dfl_mm,
        s.pa_deg,
        plus(s.pa_deg, s.dpa_deg),
        s.dpa_deg,
    ]
}

/// The scores of the two placements of Table 4.3 and of the best scanned location.
pub(super) fn locations(r: &Results) -> Vec<(&'static str, LocationScore)> {
    let data = &r.inputs.us_data;
    let k = r.model.inputs.filters.sd_criterion;
    let mut out = Vec::new();
    for (name, p) in ["centroid", "optimal"].into_iter().zip(&r.us) {
        let v = scan::quantities(&p.table, p.contracted);
        let (available, within, distance) = scan::score(&v, data, k);
        out.push((
            name,
            LocationScore {
                offset_mm: p.probe.offset_mm,
                imaged: true,
                n_in_fov: p.table.linearized.relaxed.n_in_fov,
                fl_mm: v[0],
                pa_deg: v[1],
                dfl_mm: v[2],
                dpa_deg: v[3],
                available,
                within,
                distance,
            },
        ));
    }
    if let Some(b) = scan::best(&r.scan) {
        out.push(("best", b.clone()));
    }
    out
}

/// Adds the validation quantities: `ch4.validation.{centroid,optimal,best}.*`, `ch4.us.best.*`,
/// `ch4.scan.*`.
pub fn add_quantities(q: &mut Registry, r: &Results) {
    let ex = Tolerance::EXACT;
    let sv = Tolerance::SOLVER;
    let data = &r.inputs.us_data;
    let targets = [
        data.fl_relaxed_mm,
        data.fl_contracted_mm,
        data.fl_change_mm,
        data.pa_relaxed_deg,
        data.pa_contracted_deg,
        data.pa_change_deg,
    ];
    for (name, s) in locations(r) {
        let pre = format!("ch4.validation.{name}");
        for (((key, unit), v), [mean, sd]) in QUANTITIES.iter().zip(values(&s)).zip(targets) {
            if let Some(v) = v {
                let what = if key.ends_with('c') {
                    "model contracted (relaxed mean + window change, all fascicles in the FOV)"
                } else {
                    "model (linearized, all fascicles in the FOV)"
                };
                q.add(&format!("{pre}.{key}_{unit}"), unit, v, what, sv);
                q.add(
                    &format!("{pre}.{key}_z"),
                    "SD",
                    (v - mean) / sd,
                    "(model − in vivo mean) / in vivo SD",
                    sv,
                );
            }
        }
        q.add(
            &format!("{pre}.available"),
            "quantities",
            s.available as f64,
            "Table 4.1 quantities the model gives here",
            ex,
        );
        q.add(
            &format!("{pre}.within_sd"),
            "quantities",
            s.within as f64,
            "quantities within 1 SD of Table 4.1",
            ex,
        );
        q.add(
            &format!("{pre}.distance"),
            "SD",
            s.distance,
            "√Σ z² over the available quantities",
            sv,
        );
        if name == "best" {
            q.add(
                "ch4.us.best.x_mm",
                "mm",
                s.offset_mm[0],
                "best-matching probe location, mediolateral offset",
                ex,
            );
            q.add(
                "ch4.us.best.z_mm",
                "mm",
                s.offset_mm[1],
                "best-matching probe location, proximodistal offset",
                ex,
            );
        }
    }
    q.add(
        "ch4.scan.locations",
        "locations",
        r.scan.len() as f64,
        "probe locations scanned",
        ex,
    );
    q.add(
        "ch4.scan.imaged",
        "locations",
        r.scan.iter().filter(|s| s.imaged).count() as f64,
        "locations where an image with both aponeurosis lines was formed",
        ex,
    );
    for n in 0..=4 {
        q.add(
            &format!("ch4.scan.within_sd_{n}"),
            "locations",
            r.scan
                .iter()
                .filter(|s| s.imaged && s.available > 0 && s.within == n)
                .count() as f64,
            "imaged locations with this many quantities within 1 SD of Table 4.1",
            ex,
        );
    }
}
