//! Named quantities: every number a chapter emits, with its unit, its value and the numerical
//! tolerance within which a rerun must reproduce it (the regression golden's tolerance).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How closely a rerun must reproduce a quantity: `|now − golden| ≤ atol + rtol·|golden|`.
/// Chosen per quantity from its numerics (closed form, solver tolerance, mesh).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

impl Tolerance {
    /// Closed forms and counts: reproduced to round-off.
    pub const EXACT: Tolerance = Tolerance {
        rtol: 1e-12,
        atol: 1e-12,
    };
    /// Results of an iterative solve or of streamline integration.
    pub const SOLVER: Tolerance = Tolerance {
        rtol: 1e-6,
        atol: 1e-9,
    };

    pub fn accepts(&self, golden: f64, now: f64) -> bool {
        if golden.is_nan() || now.is_nan() {
            return golden.is_nan() && now.is_nan();
        }
        (now - golden).abs() <= self.atol + self.rtol * golden.abs()
    }
}

/// One emitted number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quantity {
    /// Dotted name, `chN.group.what_unit`, e.g. `ch3.model.fiber_length_mean_mm`.
    pub name: String,
    pub unit: String,
    pub value: f64,
    /// What it is, in a few words (shown in the report).
    pub description: String,
    pub tolerance: Tolerance,
}

/// Every quantity of a build, by name (sorted, so every listing is deterministic).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Registry {
    quantities: BTreeMap<String, Quantity>,
}

impl Registry {
    pub fn new() -> Registry {
        Registry::default()
    }

    /// Adds a quantity. Panics on a duplicate name: two computations claiming one name is a bug in
    /// the chapter code, never a user error.
    pub fn add(
        &mut self,
        name: &str,
        unit: &str,
        value: f64,
        description: &str,
        tolerance: Tolerance,
    ) -> f64 {
        let previous = self.quantities.insert(
            name.to_string(),
            Quantity {
                name: name.to_string(),
                unit: unit.to_string(),
                value,
                description: description.to_string(),
                tolerance,
            },
        );
        assert!(previous.is_none(), "quantity {name} emitted twice");
        value
    }

    pub fn get(&self, name: &str) -> Option<&Quantity> {
        self.quantities.get(name)
    }

    pub fn value(&self, name: &str) -> Option<f64> {
        self.get(name).map(|q| q.value)
    }

    pub fn iter(&self) -> impl Iterator<Item = &Quantity> {
        self.quantities.values()
    }

    pub fn len(&self) -> usize {
        self.quantities.len()
    }

    pub fn is_empty(&self) -> bool {
        self.quantities.is_empty()
    }

    /// Moves every quantity of `other` into `self` (names must not collide).
    pub fn merge(&mut self, other: Registry) {
        for (_, q) in other.quantities {
            self.add(&q.name, &q.unit, q.value, &q.description, q.tolerance);
        }
    }

    /// The quantities whose name starts with `prefix`.
    pub fn with_prefix<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = &'a Quantity> + 'a {
        self.quantities
            .range(prefix.to_string()..)
            .take_while(move |(k, _)| k.starts_with(prefix))
            .map(|(_, q)| q)
    }
}
