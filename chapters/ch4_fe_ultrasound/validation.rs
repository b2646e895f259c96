//! Chapter 4's validation against in vivo ultrasound (§4.3.6, §4.4.4, Table 4.1, Figure 4.10):
//! the model's linearized architecture at the centroid, at the text's optimal location [15, 5] and
//! at the best location of the scan (`scan.rs`, beyond the text), each quantity as a z-score
//! `(model − mean) / SD` against Table 4.1 and counted within 1 SD; and the scan's summary.

use super::scan::{self, LocationScore};
use super::{Results, COMMAND, INPUTS, MODEL_INPUTS};
use crate::report::{Cell, Registry, Table, Tolerance};

const KEYS: [&str; 4] = ["fl", "pa", "dfl", "dpa"];
const UNITS: [&str; 4] = ["mm", "deg", "mm", "deg"];
const LABELS: [&str; 4] = [
    "relaxed FL (mm)",
    "relaxed PA (°)",
    "change in FL (mm)",
    "change in PA (°)",
];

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
        data.pa_relaxed_deg,
        data.fl_change_mm,
        data.pa_change_deg,
    ];
    for (name, s) in locations(r) {
        let pre = format!("ch4.validation.{name}");
        let values = [s.fl_mm, s.pa_deg, s.dfl_mm, s.dpa_deg];
        for (((key, unit), v), [mean, sd]) in KEYS.iter().zip(UNITS).zip(values).zip(targets) {
            if let Some(v) = v {
                q.add(
                    &format!("{pre}.{key}_{unit}"),
                    unit,
                    v,
                    "model (linearized, all fascicles in the FOV)",
                    sv,
                );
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

/// Table 4.1 against the model at the centroid, [15, 5] and the best scanned location.
pub fn table(r: &Results) -> Table {
    let locs = locations(r);
    let title = |name: &str, s: &LocationScore| {
        format!("model at {name} [{}, {}]", s.offset_mm[0], s.offset_mm[1])
    };
    let mut columns = vec![
        "quantity".to_string(),
        "Table 4.1 (in vivo, mean ± SD)".to_string(),
    ];
    columns.extend(locs.iter().map(|(n, s)| title(n, s)));
    let cols: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut t = Table::new(
        "ch4.table4_1",
        "Table 4.1: in vivo ultrasound against the model (§4.3.6, §4.4.4, Figure 4.10)",
        "Model: linearized means over all fascicles in the FOV (the text's 60.75 mm at [15, 5] is this mean); changes by window tracking, 50 % activation. Each model cell shows the value and its z-score against Table 4.1; the best location is the scan's (beyond the text: most quantities within 1 SD, then the smallest √Σz²). Changes need the FE contraction; where it did not reach 50 % activation they are absent.",
        &cols,
    );
    let published = [
        "ch4.table4_1.fl.relaxed_mm",
        "ch4.table4_1.pa.relaxed_deg",
        "ch4.table4_1.fl.change_mm",
        "ch4.table4_1.pa.change_deg",
    ];
    for (i, key) in KEYS.iter().enumerate() {
        let mut cells = vec![Cell::graded(published[i])];
        for (name, s) in &locs {
            let v = [s.fl_mm, s.pa_deg, s.dfl_mm, s.dpa_deg][i];
            cells.push(match v {
                Some(_) => Cell::value(format!("ch4.validation.{name}.{key}_{}", UNITS[i]), 2),
                None => Cell::text(if i < 2 {
                    "no fascicle in the FOV"
                } else {
                    "needs the contraction"
                }),
            });
        }
        t.row(LABELS[i], cells);
        let mut z = vec![Cell::text("")];
        for (name, s) in &locs {
            let v = [s.fl_mm, s.pa_deg, s.dfl_mm, s.dpa_deg][i];
            z.push(match v {
                Some(_) => Cell::value(format!("ch4.validation.{name}.{key}_z"), 2),
                None => Cell::text("—"),
            });
        }
        t.row(&format!("{} z-score", LABELS[i]), z);
    }
    let mut within = vec![Cell::text("")];
    let mut distance = vec![Cell::text("")];
    for (name, _) in &locs {
        within.push(Cell::value(format!("ch4.validation.{name}.within_sd"), 0));
        distance.push(Cell::value(format!("ch4.validation.{name}.distance"), 2));
    }
    t.row("quantities within 1 SD", within);
    t.row("distance √Σz²", distance);
    t.command = COMMAND.into();
    t.inputs = vec![INPUTS.into(), MODEL_INPUTS.into()];
    t
}
