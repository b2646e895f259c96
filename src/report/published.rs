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
    /// The emitted quantity the printed SD is compared with: the SD is then graded as a number of
    /// its own ([`PublishedNumber::sd_number`]), an SD against an SD.
    #[serde(default)]
    pub sd_quantity: Option<String>,
    #[serde(default)]
    pub acceptable: Option<Acceptable>,
    /// Why it is context, or why a result is not reproduced, or which reading of a contradiction
    /// is taken.
    #[serde(default)]
    pub why: Option<String>,
    /// The id of the printed number this one repeats (the same number printed again in another
    /// table, section or chapter): graded by the same rule and tolerance (a test holds them equal),
    /// shown with its grade, and counted once, where it is first printed.
    #[serde(default)]
    pub same_as: Option<String>,
    /// On a repeat whose first printing has no SD (Table 5 prints "± 0.00" beside single-fascicle
    /// means that Table 4.3 prints bare): the SD is printed first here, so its graded number
    /// (`sd_quantity`) is counted here, not as a repeat.
    #[serde(default)]
    pub sd_printed_first: bool,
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

    /// The printed SD as a number of its own (id `<id>.sd`), when it has an `sd_quantity`: graded
    /// by the same rules, an SD against an SD, within half the printed SD (the spread of a few
    /// fascicles in a reconstructed geometry), capped at the printed magnitude as every band is.
    /// A printed SD of zero (one fascicle, or identical ones) is said so, and matches only a
    /// reproduced zero. A repeat's SD repeats the first one's SD, unless the first printing has
    /// none (`sd_printed_first`). Graded at the SD's printed precision (the larger of its own
    /// decimals and the mean's: [`PublishedNumber::printed_sd`]).
    pub fn sd_number(&self) -> Option<PublishedNumber> {
        let (sd, quantity) = (self.sd?, self.sd_quantity.clone()?);
        let printed = self.printed_sd()?;
        let decimals = printed.split_once('.').map_or(0, |(_, f)| f.len()) as u32;
        Some(PublishedNumber {
            id: format!("{}.sd", self.id),
            printed,
            decimals,
            sd: None,
            n: None,
            unit: self.unit.clone(),
            source: self.source.clone(),
            description: format!("SD of the {}", self.description),
            role: Role::Result,
            quantity: Some(quantity),
            sd_quantity: None,
            acceptable: Some(Acceptable {
                rel: 0.5,
                abs: 0.0,
                reason: "an SD over the fascicles of a reconstructed geometry: within half the printed SD".into(),
                wide: None,
            }),
            why: (sd == 0.0).then(|| {
                "a printed SD of 0 is the spread of one fascicle (or of identical ones): only a reproduced 0 matches it".into()
            }),
            same_as: self
                .same_as
                .as_ref()
                .filter(|_| !self.sd_printed_first)
                .map(|first| format!("{first}.sd")),
            sd_printed_first: false,
        })
    }

    /// The printed SD as text: at the larger of the mean's decimals and its own, so that a value
    /// stored without its trailing zeros reads as printed (0.4 beside 14.36 → "0.40").
    pub fn printed_sd(&self) -> Option<String> {
        let sd = self.sd?;
        let own = sd.to_string().split_once('.').map_or(0, |(_, f)| f.len());
        Some(format!("{sd:.*}", own.max(self.decimals as usize)))
    }

    /// The number as printed with its SD, if any ("55.30 ± 6.43").
    pub fn printed_with_sd(&self) -> String {
        match self.printed_sd() {
            Some(sd) => format!("{} ± {sd}", self.printed),
            None => self.printed.clone(),
        }
    }

    /// The decimals a reproduced value is shown with beside this number: its printed precision
    /// (a count as an integer), or three for a number printed as a fraction ("1/3" → 0.333).
    pub fn shown_decimals(&self) -> usize {
        if self.printed.contains('/') {
            3
        } else {
            self.decimals as usize
        }
    }
}

/// One of the chapter's main claims, for the report's scorecard: the claim in words and the
/// printed number that carries it (its grade is the claim's verdict).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Headline {
    /// The claim, one line, as the dissertation makes it.
    pub claim: String,
    /// The id of the printed number (a `[[number]]` of the same file) that carries it.
    pub number: String,
}

/// All printed numbers of a chapter, and its main claims.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    #[serde(default)]
    pub number: Vec<PublishedNumber>,
    #[serde(default)]
    pub headline: Vec<Headline>,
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
            if n.sd_printed_first && (n.same_as.is_none() || n.sd_quantity.is_none()) {
                return Err(InputError::new(
                    file,
                    key("sd_printed_first"),
                    "only on a repeat (`same_as`) whose SD is graded (`sd_quantity`)",
                ));
            }
            if n.sd_quantity.is_some() && (n.sd.is_none() || n.role != Role::Result) {
                return Err(InputError::new(
                    file,
                    key("sd_quantity"),
                    "only on a printed result with an `sd`",
                ));
            }
        }
        for (i, n) in p.number.iter().enumerate() {
            let Some(first) = &n.same_as else { continue };
            let in_file = p.by_id(first);
            if first == &n.id || in_file.is_some_and(|f| f.same_as.is_some()) {
                return Err(InputError::new(
                    file,
                    format!("number[{i}] ({}).same_as", n.id),
                    "the id of another printed number that is not itself a repeat",
                ));
            }
        }
        for (i, h) in p.headline.iter().enumerate() {
            if p.by_id(&h.number).map(|n| n.role) != Some(Role::Result) {
                return Err(InputError::new(
                    file,
                    format!("headline[{i}].number"),
                    format!(
                        "the id of a printed result of this file (`{}` is none)",
                        crate::quote::clip(&h.number)
                    ),
                ));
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

    /// Every number graded: each printed number, followed by its SD where that is graded too.
    pub fn graded(&self) -> Vec<PublishedNumber> {
        self.number
            .iter()
            .flat_map(|n| std::iter::once(n.clone()).chain(n.sd_number()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE: &str = "[[number]]\nid = \"a.b\"\nprinted = \"1/3\"\ndecimals = 0\nunit = \"\"\nsource = \"s\"\ndescription = \"d\"\nrole = \"result\"\nquantity = \"q\"\n";

    #[test]
    fn a_headline_names_a_printed_result_of_the_file() {
        let file = Path::new("published.toml");
        let good = format!("{ONE}\n[[headline]]\nclaim = \"c\"\nnumber = \"a.b\"\n");
        let p = Published::parse(file, &good).unwrap();
        assert_eq!(p.headline[0].number, "a.b");
        assert_eq!(p.number[0].shown_decimals(), 3);
        let mut n = p.number[0].clone();
        n.printed = "14.36".into();
        n.decimals = 2;
        for (sd, shown) in [
            (0.4, "14.36 ± 0.40"),
            (0.0, "14.36 ± 0.00"),
            (3.972017, "14.36 ± 3.972017"),
        ] {
            n.sd = Some(sd);
            assert_eq!(n.printed_with_sd(), shown);
        }
        let bad = format!("{ONE}\n[[headline]]\nclaim = \"c\"\nnumber = \"a.x\"\n");
        let e = Published::parse(file, &bad).unwrap_err().to_string();
        assert!(e.contains("headline[0].number") && e.contains("a.x"), "{e}");
    }

    #[test]
    fn an_sd_quantity_needs_a_printed_sd() {
        let file = Path::new("published.toml");
        let bad = format!("{ONE}sd_quantity = \"q_sd\"\n");
        let e = Published::parse(file, &bad).unwrap_err().to_string();
        assert!(
            e.contains("published.toml") && e.contains("sd_quantity"),
            "{e}"
        );
        let good = format!("{ONE}sd = 0.5\nsd_quantity = \"q_sd\"\n");
        let graded = Published::parse(file, &good).unwrap().graded();
        assert_eq!(graded.len(), 2);
        assert_eq!(graded[1].id, "a.b.sd");
        assert_eq!(graded[1].quantity.as_deref(), Some("q_sd"));
    }

    #[test]
    fn a_graded_sd_keeps_its_printed_precision_and_says_where_it_is_first_printed() {
        let file = Path::new("published.toml");
        // An SD printed with more decimals than its mean is graded at its own precision.
        let text = format!("{ONE}sd = 3.972017\nsd_quantity = \"q_sd\"\n")
            .replace("decimals = 0", "decimals = 5");
        let sd = &Published::parse(file, &text).unwrap().graded()[1];
        assert_eq!((sd.printed.as_str(), sd.decimals), ("3.972017", 6));
        // A repeat's SD repeats the first printing's, unless it is printed first here.
        let repeat = format!("{ONE}sd = 0.0\nsd_quantity = \"q_sd\"\nsame_as = \"x.y\"\n");
        let sd = &Published::parse(file, &repeat).unwrap().graded()[1];
        assert_eq!(sd.same_as.as_deref(), Some("x.y.sd"));
        let first = format!("{repeat}sd_printed_first = true\n");
        let sd = &Published::parse(file, &first).unwrap().graded()[1];
        assert_eq!((sd.same_as.as_deref(), sd.printed.as_str()), (None, "0"));
        let bad = format!("{ONE}sd_printed_first = true\n");
        let e = Published::parse(file, &bad).unwrap_err().to_string();
        assert!(
            e.contains("sd_printed_first") && e.contains("same_as"),
            "{e}"
        );
    }
}
