//! Grades of a reproduced number against the printed one (DESIGN.md, "The report"):
//!
//! - 3 reproduced: |reproduced − published| ≤ ½·10^(−decimals) (the precision printed), or ≤ the
//!   printed SD;
//! - 2 acceptable: within the number's stated tolerance (`acceptable` in published.toml, with its
//!   reason);
//! - 1 unacceptable: outside both;
//! - 0 not reproduced: nothing computes it (context numbers, or a missing quantity), with why.
//!
//! Inputs are not graded: the computation takes them as printed, and the report says so.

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
    /// `None` for inputs (not graded).
    pub grade: Option<Grade>,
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
        reproduced,
        published,
        deviation: None,
        why: String::new(),
    };
    match number.role {
        Role::Context => Verdict {
            grade: Some(Grade::NotReproduced),
            why: number.why.clone().unwrap_or_default(),
            ..base
        },
        Role::Input | Role::Result => {
            let (Some(r), Some(p)) = (reproduced, published) else {
                return Verdict {
                    grade: Some(Grade::NotReproduced),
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
            let (grade, why) = if deviation.abs() <= half_unit {
                (
                    Grade::Reproduced,
                    "within the printed precision".to_string(),
                )
            } else if number.sd.is_some_and(|sd| deviation.abs() <= sd) {
                (Grade::Reproduced, "within the printed SD".to_string())
            } else if let Some(a) = number
                .acceptable
                .as_ref()
                .filter(|a| deviation.abs() <= a.abs.max(a.rel * p.abs()))
            {
                (Grade::Acceptable, a.reason.clone())
            } else {
                let reason = number
                    .acceptable
                    .as_ref()
                    .map(|a| format!("outside the acceptable band ({})", a.reason))
                    .unwrap_or_else(|| "outside the printed precision and SD".to_string());
                (Grade::Unacceptable, reason)
            };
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
}

impl GradeSummary {
    pub fn add(&mut self, v: &Verdict) {
        match v.grade {
            None => self.inputs += 1,
            Some(Grade::Reproduced) => self.reproduced += 1,
            Some(Grade::Acceptable) => self.acceptable += 1,
            Some(Grade::Unacceptable) => self.unacceptable += 1,
            Some(Grade::NotReproduced) => self.not_reproduced += 1,
        }
    }

    pub fn line(&self) -> String {
        format!(
            "grade 3 (reproduced): {}, grade 2 (acceptable): {}, grade 1 (unacceptable): {}, grade 0 (not reproduced): {}; inputs used as printed: {}",
            self.reproduced, self.acceptable, self.unacceptable, self.not_reproduced, self.inputs
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn number(printed: &str, decimals: u32, sd: Option<f64>) -> PublishedNumber {
        PublishedNumber {
            id: "x".into(),
            printed: printed.into(),
            decimals,
            sd,
            unit: "mm".into(),
            source: "§0".into(),
            description: "test".into(),
            role: Role::Result,
            quantity: Some("q".into()),
            acceptable: Some(super::super::published::Acceptable {
                rel: 0.1,
                abs: 0.0,
                reason: "reconstructed geometry".into(),
            }),
            why: None,
        }
    }

    #[test]
    fn grades_by_precision_sd_and_band() {
        let n = number("51.67", 2, None);
        assert_eq!(grade(&n, Some(51.674)).grade, Some(Grade::Reproduced));
        assert_eq!(grade(&n, Some(51.676)).grade, Some(Grade::Acceptable));
        assert_eq!(grade(&n, Some(60.0)).grade, Some(Grade::Unacceptable));
        assert_eq!(grade(&n, None).grade, Some(Grade::NotReproduced));
        let with_sd = number("51.86", 2, Some(5.38));
        assert_eq!(grade(&with_sd, Some(57.0)).grade, Some(Grade::Reproduced));
    }
}
