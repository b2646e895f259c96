//! Grades of a reproduced number against the printed one: one rule set, applied the same in every
//! chapter and documented in the report's first section.
//!
//! - 3 reproduced: |reproduced − published| ≤ ½·10^(−decimals) (the precision printed); or, for a
//!   mean printed with its SD over `n` items (`sd` and `n` in published.toml), within the standard
//!   error of that mean, SD/√n, and of the printed sign. The SD itself describes the spread of the
//!   population, not the uncertainty of the mean, and gives no grade.
//! - 2 acceptable: of the printed sign and within the number's stated tolerance (`acceptable` in
//!   published.toml, with its reason). The tolerance is capped at the printed magnitude (a band
//!   wider than the number would accept its opposite or double) unless `acceptable.wide` says why
//!   it may be wider.
//! - 1 unacceptable: outside all of these, or of the opposite sign to a non-zero printed number
//!   (a change that goes the wrong way is a miss, however small) beyond the printed precision.
//! - 0 not reproduced: a result nothing emitted, with why.
//!
//! Two kinds of printed number are not graded and are counted apart: inputs (the computation
//! takes them as printed, and the report says so) and context (numbers that describe the study,
//! such as cadaver facts or literature values, which nothing here computes).

use super::published::{PublishedNumber, Role};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Grade {
    NotReproduced = 0,
    Unacceptable = 1,
    Acceptable = 2,
    Reproduced = 3,
}

impl Grade {
    pub fn number(self) -> u8 {
        self as u8
    }

    pub fn label(self) -> &'static str {
        match self {
            Grade::Reproduced => "reproduced",
            Grade::Acceptable => "acceptable difference",
            Grade::Unacceptable => "unacceptable difference",
            Grade::NotReproduced => "not reproduced",
        }
    }
}

/// The verdict on one printed number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// `None` for inputs and context (not graded).
    pub grade: Option<Grade>,
    /// Result, input or context.
    pub role: Role,
    pub reproduced: Option<f64>,
    pub published: Option<f64>,
    /// reproduced − published.
    pub deviation: Option<f64>,
    /// A sentence: why this grade.
    pub why: String,
}

/// Grades `number` given the value the code emitted for it (`None` when nothing was emitted).
pub fn grade(number: &PublishedNumber, reproduced: Option<f64>) -> Verdict {
    let published = number.value();
    let base = Verdict {
        grade: None,
        role: number.role,
        reproduced,
        published,
        deviation: None,
        why: String::new(),
    };
    if number.role == Role::Context {
        return Verdict {
            why: number.why.clone().unwrap_or_default(),
            ..base
        };
    }
    let (Some(r), Some(p)) = (reproduced, published) else {
        return Verdict {
            grade: (number.role == Role::Result).then_some(Grade::NotReproduced),
            why: number
                .why
                .clone()
                .unwrap_or_else(|| "no quantity was emitted for it".to_string()),
            ..base
        };
    };
    let deviation = r - p;
    let half_unit = 0.5 * 10f64.powi(-(number.decimals as i32)) * (1.0 + 1e-9);
    if number.role == Role::Input {
        let why = if deviation.abs() <= half_unit {
            "an input, used as printed".to_string()
        } else {
            format!(
                "an input, used as {r} (printed {p}); {}",
                number.why.clone().unwrap_or_default()
            )
        };
        return Verdict {
            deviation: Some(deviation),
            why,
            ..base
        };
    }
    let (grade, why) = result_grade(number, r, p, deviation.abs(), half_unit);
    let why = match &number.why {
        Some(w) => format!("{why}; {w}"),
        None => why,
    };
    Verdict {
        grade: Some(grade),
        deviation: Some(deviation),
        why,
        ..base
    }
}

/// The grade of a result `r` against the printed `p` (see the module documentation).
fn result_grade(
    number: &PublishedNumber,
    r: f64,
    p: f64,
    distance: f64,
    half_unit: f64,
) -> (Grade, String) {
    if distance <= half_unit {
        return (
            Grade::Reproduced,
            "within the printed precision".to_string(),
        );
    }
    if r * p < 0.0 {
        return (
            Grade::Unacceptable,
            "of the opposite sign to the printed value".to_string(),
        );
    }
    if let (Some(sd), Some(n)) = (number.sd, number.n.filter(|&n| n >= 2)) {
        let se = sd / f64::from(n).sqrt();
        if distance <= se {
            return (
                Grade::Reproduced,
                format!("within the standard error of the printed mean (SD/√n = {se:.3}, n = {n})"),
            );
        }
    }
    let Some(a) = &number.acceptable else {
        return (
            Grade::Unacceptable,
            "outside the printed precision, and no tolerance is stated".to_string(),
        );
    };
    let stated = a.abs.max(a.rel * p.abs());
    let capped = a.wide.is_none() && stated > p.abs();
    let band = if capped { p.abs() } else { stated };
    let band_text = if capped {
        format!("{} (its band capped at the printed magnitude)", a.reason)
    } else {
        a.reason.clone()
    };
    if distance <= band {
        (Grade::Acceptable, band_text)
    } else {
        (
            Grade::Unacceptable,
            format!("outside the acceptable band ({band_text})"),
        )
    }
}

/// Counts of grades over a chapter (inputs counted apart).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GradeSummary {
    pub reproduced: usize,
    pub acceptable: usize,
    pub unacceptable: usize,
    pub not_reproduced: usize,
    pub inputs: usize,
    /// Context numbers: not a computation (cadaver facts, literature values, study settings).
    pub context: usize,
    /// Repeats of a number printed and graded elsewhere first (`same_as`): counted there.
    pub repeats: usize,
}

impl GradeSummary {
    pub fn add(&mut self, v: &Verdict) {
        match v.grade {
            None if v.role == Role::Context => self.context += 1,
            None => self.inputs += 1,
            Some(Grade::Reproduced) => self.reproduced += 1,
            Some(Grade::Acceptable) => self.acceptable += 1,
            Some(Grade::Unacceptable) => self.unacceptable += 1,
            Some(Grade::NotReproduced) => self.not_reproduced += 1,
        }
    }

    pub fn line(&self) -> String {
        let repeats = match self.repeats {
            0 => String::new(),
            r => format!("; repeats of a number graded where it is first printed {r}"),
        };
        format!(
            "grade 3 (reproduced): {}, grade 2 (acceptable): {}, grade 1 (unacceptable): {}, grade 0 (not reproduced): {}; not graded: inputs used as printed {}, context (not a computation) {}{repeats}",
            self.reproduced,
            self.acceptable,
            self.unacceptable,
            self.not_reproduced,
            self.inputs,
            self.context
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::published::Acceptable;

    fn number(printed: &str, decimals: u32, sd: Option<f64>, n: Option<u32>) -> PublishedNumber {
        PublishedNumber {
            id: "x".into(),
            printed: printed.into(),
            decimals,
            sd,
            n,
            unit: "mm".into(),
            source: "§0".into(),
            description: "test".into(),
            role: Role::Result,
            quantity: Some("q".into()),
            acceptable: Some(Acceptable {
                rel: 0.1,
                abs: 0.0,
                reason: "reconstructed geometry".into(),
                wide: None,
            }),
            why: None,
            same_as: None,
            sd_printed_first: false,
            sd_quantity: None,
        }
    }

    #[test]
    fn grades_by_precision_and_band() {
        let n = number("51.67", 2, None, None);
        assert_eq!(grade(&n, Some(51.674)).grade, Some(Grade::Reproduced));
        assert_eq!(grade(&n, Some(51.676)).grade, Some(Grade::Acceptable));
        assert_eq!(grade(&n, Some(60.0)).grade, Some(Grade::Unacceptable));
        assert_eq!(grade(&n, None).grade, Some(Grade::NotReproduced));
    }

    #[test]
    fn the_sd_gives_no_grade_but_the_standard_error_does() {
        // 57.0 against 51.86 ± 5.38: within the SD, outside 10 %: no longer reproduced.
        let with_sd = number("51.86", 2, Some(5.38), None);
        assert_eq!(grade(&with_sd, Some(57.1)).grade, Some(Grade::Unacceptable));
        assert_eq!(grade(&with_sd, Some(54.0)).grade, Some(Grade::Acceptable));
        // Over n = 16 the standard error is 5.38 / 4 = 1.345.
        let with_n = number("51.86", 2, Some(5.38), Some(16));
        assert_eq!(grade(&with_n, Some(53.2)).grade, Some(Grade::Reproduced));
        assert_eq!(grade(&with_n, Some(53.3)).grade, Some(Grade::Acceptable));
    }

    #[test]
    fn a_change_of_the_wrong_sign_is_a_miss_and_bands_stop_at_the_magnitude() {
        let mut change = number("-1.25", 2, None, None);
        change.acceptable = Some(Acceptable {
            rel: 0.0,
            abs: 3.0,
            reason: "a change in a reconstructed geometry".into(),
            wide: None,
        });
        // +0.555 against -1.25 was within ±3 mm: now of the opposite sign.
        let v = grade(&change, Some(0.555));
        assert_eq!(v.grade, Some(Grade::Unacceptable), "{}", v.why);
        // The ±3 mm band is capped at 1.25 mm: -2.4 is acceptable, -2.6 is not.
        assert_eq!(grade(&change, Some(-2.4)).grade, Some(Grade::Acceptable));
        assert_eq!(grade(&change, Some(-2.6)).grade, Some(Grade::Unacceptable));
        // A stated reason lets the band be wider.
        if let Some(a) = change.acceptable.as_mut() {
            a.wide = Some("a change of a handful of fascicles".into());
        }
        assert_eq!(grade(&change, Some(-4.0)).grade, Some(Grade::Acceptable));
        // Within the printed precision the sign does not matter.
        let zero = number("0.0", 1, None, None);
        assert_eq!(grade(&zero, Some(-0.04)).grade, Some(Grade::Reproduced));
    }

    #[test]
    fn context_and_inputs_are_counted_apart() {
        let mut context = number("5", 0, None, None);
        context.role = Role::Context;
        context.why = Some("subjects of the in vivo study".into());
        let mut input = number("60", 0, None, None);
        input.role = Role::Input;
        let mut summary = GradeSummary::default();
        summary.add(&grade(&context, None));
        summary.add(&grade(&input, Some(60.0)));
        summary.add(&grade(&number("1", 0, None, None), None));
        assert_eq!(
            (summary.context, summary.inputs, summary.not_reproduced),
            (1, 1, 1)
        );
    }
}
