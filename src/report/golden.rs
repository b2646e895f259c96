//! Regression goldens (DESIGN.md, "Golden values"): every emitted quantity of a chapter, with the
//! tolerance that fits its numerics, stored in `tests/golden/<chapter>.json`, produced by a run
//! (`FASCICLE_BLESS=1 cargo test --release` or `fascicle bless`), never typed by hand. A quantity
//! that moves outside its tolerance, appears or disappears is a drift.

use crate::report::{Registry, Tolerance};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One pinned quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pinned {
    pub value: Option<f64>,
    pub unit: String,
    pub rtol: f64,
    pub atol: f64,
}

/// A quantity that drifted.
#[derive(Debug, Clone, PartialEq)]
pub struct Drift {
    pub name: String,
    pub golden: Option<f64>,
    pub now: Option<f64>,
    pub tolerance: Option<Tolerance>,
}

impl std::fmt::Display for Drift {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: Option<f64>| {
            v.map(|x| format!("{x:.12e}"))
                .unwrap_or_else(|| "absent".into())
        };
        write!(
            f,
            "{}: golden {}, now {}",
            self.name,
            show(self.golden),
            show(self.now)
        )?;
        if let Some(t) = self.tolerance {
            write!(f, " (rtol {:e}, atol {:e})", t.rtol, t.atol)?;
        }
        Ok(())
    }
}

/// The repository's goldens folder.
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("golden")
}

pub fn golden_path(chapter: &str) -> PathBuf {
    golden_dir().join(format!("{chapter}.json"))
}

/// The goldens that go with a chapters folder: `tests/golden` beside it (its repository's), or
/// the source tree's when it has none (a chapters folder copied elsewhere).
pub fn golden_path_for(chapters_dir: &Path, chapter: &str) -> PathBuf {
    let beside = chapters_dir
        .parent()
        .map(|p| p.join("tests").join("golden"))
        .filter(|d| d.is_dir());
    beside
        .unwrap_or_else(golden_dir)
        .join(format!("{chapter}.json"))
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The golden file's text for `registry`.
pub fn to_golden(registry: &Registry) -> String {
    let map: BTreeMap<&str, Pinned> = registry
        .iter()
        .map(|q| {
            (
                q.name.as_str(),
                Pinned {
                    value: finite(q.value),
                    unit: q.unit.clone(),
                    rtol: q.tolerance.rtol,
                    atol: q.tolerance.atol,
                },
            )
        })
        .collect();
    serde_json::to_string_pretty(&map).expect("serialisable") + "\n"
}

/// Reads a golden file.
pub fn read_golden(path: &Path) -> Result<BTreeMap<String, Pinned>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Compares `registry` with the pinned values; the tolerance is the golden's (reviewed in its diff).
pub fn compare(registry: &Registry, golden: &BTreeMap<String, Pinned>) -> Vec<Drift> {
    let mut drifts = Vec::new();
    for (name, pin) in golden {
        let tol = Tolerance {
            rtol: pin.rtol,
            atol: pin.atol,
        };
        let now = registry.value(name).and_then(finite);
        let same = match (pin.value, now) {
            (Some(g), Some(n)) => tol.accepts(g, n),
            (None, None) => registry.get(name).is_some(),
            _ => false,
        };
        if !same {
            drifts.push(Drift {
                name: name.clone(),
                golden: pin.value,
                now,
                tolerance: Some(tol),
            });
        }
    }
    for q in registry.iter() {
        if !golden.contains_key(&q.name) {
            drifts.push(Drift {
                name: q.name.clone(),
                golden: None,
                now: finite(q.value),
                tolerance: None,
            });
        }
    }
    drifts
}

/// Writes the golden file of `chapter` atomically.
pub fn bless(path: &Path, registry: &Registry) -> std::io::Result<PathBuf> {
    let path = path.to_path_buf();
    crate::report::output::write_atomic(&path, to_golden(registry))?;
    Ok(path)
}
