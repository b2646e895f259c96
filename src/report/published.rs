//! The dissertation's printed numbers for one chapter (`chapters/<ch>/published.toml`), transcribed
//! from the seed (via the reference CSV of every printed number), each keyed to the quantity the
//! code emits for it, or marked as an input of the computation, or as context that nothing here
//! computes (with the reason).

use crate::inputs::InputError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a printed number is to the reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A computed result, graded against the emitted `quantity`.
    Result,
    /// A number the computation takes in (the emitted `quantity` echoes the value used).
    Input,
    /// A number that describes the study (subjects, software settings of a tool not used here):
    /// nothing computes it; `why` says so. Graded 0.
    Context,
}

/// A tolerance, with its reason, within which a difference is acceptable (grade 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Acceptable {
    /// Relative band, |reproduced − published| ≤ rel·|published|.
    #[serde(default)]
    pub rel: f64,
    /// Absolute band in the number's unit.
    #[serde(default)]
    pub abs: f64,
    pub reason: String,
    /// Why the band may be wider than the printed magnitude (otherwise it is capped there).
    #[serde(default)]
    pub wide: Option<String>,
}

/// One printed number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PublishedNumber {
    /// The id of the number in the reference CSV (`reference/dissertation-numbers.csv`).
    pub id: String,
    /// The number exactly as printed ("51.67", "1/3").
    pub printed: String,
    /// Decimals printed (the precision that a reproduction within half a unit matches).
    pub decimals: u32,
    /// The standard deviation printed with it, if any.
    #[serde(default)]
    pub sd: Option<f64>,
    /// The number of items a printed mean is over, where the text gives it (with `sd`, the
    /// standard error of the mean is `sd / √n`).
    #[serde(default)]
    pub n: Option<u32>,
    pub unit: String,
    /// Where it is printed (table or section).
    pub source: String,
    pub description: String,
    pub role: Role,
    /// The emitted quantity it is compared with (results and inputs).
    #[serde(default)]
    pub quantity: Option<String>,
    #[serde(default)]
    pub acceptable: Option<Acceptable>,
    /// Why it is context, or why a result is not reproduced, or which reading of a contradiction
    /// is taken.
    #[serde(default)]
    pub why: Option<String>,
}

impl PublishedNumber {
    /// The printed number as a value (`"1/3"` → 0.333…); `None` when it is not a number.
    pub fn value(&self) -> Option<f64> {
        let t = self.printed.trim();
        if let Some((a, b)) = t.split_once('/') {
            let (a, b) = (a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?);
            return Some(a / b);
        }
        t.replace(',', "").parse().ok()
    }
}

/// All printed numbers of a chapter.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    #[serde(default)]
    pub number: Vec<PublishedNumber>,
}

impl Published {
    /// Parses `published.toml` text; errors name the file and the key.
    pub fn parse(file: &Path, text: &str) -> Result<Published, InputError> {
        let p: Published = toml::from_str(text).map_err(|e| {
            InputError::new(
                file,
                "number",
                format!("a list of printed numbers: {}", e.message()),
            )
        })?;
        for (i, n) in p.number.iter().enumerate() {
            let key = |k: &str| format!("number[{i}] ({}).{k}", n.id);
            if matches!(n.role, Role::Result | Role::Input) && n.quantity.is_none() {
                return Err(InputError::new(
                    file,
                    key("quantity"),
                    "the name of the emitted quantity",
                ));
            }
            if n.role == Role::Context && n.why.is_none() {
                return Err(InputError::new(
                    file,
                    key("why"),
                    "the reason nothing computes it",
                ));
            }
            if n.role != Role::Context && n.value().is_none() {
                return Err(InputError::new(file, key("printed"), "a number"));
            }
        }
        Ok(p)
    }

    /// The printed numbers graded against quantity `name`.
    pub fn for_quantity<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a PublishedNumber> {
        self.number
            .iter()
            .filter(move |n| n.quantity.as_deref() == Some(name))
    }

    /// The printed number with reference id `id`.
    pub fn by_id(&self, id: &str) -> Option<&PublishedNumber> {
        self.number.iter().find(|n| n.id == id)
    }
}
