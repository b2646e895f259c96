//! Step 3 of §4.3.5, "Generate linear aponeuroses": the straight superficial and deep aponeurosis
//! lines of the image.
//!
//! The aponeurosis surface vertices inside the FOV are projected to the image plane `(a, d)` and
//! a least-squares line `d = m a + q` is fitted through them (see `stats::ols` for the maths). The
//! text accepts the fit when `R² ≥ 0.75`. Otherwise, in the text, a person picked "the most
//! superficial of the relevant points" and the line was fitted through the picks, which were saved.
//! Here the choice is made, in this order:
//!
//! 1. **Picks** supplied by the caller (`[a, d]` image points, mm, e.g. saved in a chapter's
//!    inputs) are always used as given when present: the line is the least-squares line through
//!    them (exactly the line through two picks). They override the regression, so that a saved
//!    analysis is reproduced whatever the fit quality.
//! 2. **Regression** through all in-FOV vertices, when `R² ≥ min_r_squared` (0.75). A vertex set
//!    that lies exactly on a line parallel to the probe (all `d` equal) fits exactly and counts as
//!    `R² = 1`.
//! 3. **Fallback** (deterministic stand-in for the manual picks): the FOV length `[−L/2, L/2]` is cut
//!    into columns of `column_width_mm` (the last one may be shorter); in each non-empty column one
//!    vertex is kept and the line is fitted through those. Which vertex is kept is the
//!    [`FallbackRule`]: by default the vertex nearest the muscle belly (largest `d` for the
//!    superficial aponeurosis, smallest `d` for the deep one: the aponeurosis-muscle interface on
//!    which the fascicles end; for the deep line this is also its most superficial vertex), or
//!    literally the most superficial vertex (smallest `d`) of each column for both lines. Ties go
//!    to the vertex given first.
//!
//! The line reports the rule that made it and its R² (of the points it was fitted through).

use super::probe::ProbeFrame;
use super::UltrasoundError;
use crate::stats::least_squares_line;
use nalgebra::{Vector2, Vector3};

/// Which aponeurosis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Side {
    Superficial,
    Deep,
}

/// The deterministic rule used when the regression's R² is below the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FallbackRule {
    /// Per column, the vertex nearest the muscle belly (default).
    NearestMuscle,
    /// Per column, the most superficial vertex (smallest depth), for both lines.
    MostSuperficial,
}

/// How an aponeurosis line was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LineRule {
    Regression,
    Fallback(FallbackRule),
    Picks,
}

/// Options of the aponeurosis fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AponeurosisOptions {
    /// Accept the regression when `R² ≥ min_r_squared` (0.75 in §4.3.5).
    pub min_r_squared: f64,
    pub fallback: FallbackRule,
    /// Column width of the fallback rule, mm (default 2 mm).
    pub column_width_mm: f64,
}

impl Default for AponeurosisOptions {
    fn default() -> Self {
        AponeurosisOptions {
            min_r_squared: 0.75,
            fallback: FallbackRule::NearestMuscle,
            column_width_mm: 2.0,
        }
    }
}

/// A straight aponeurosis in the image plane: `d = slope · a + intercept` (mm).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AponeurosisLine {
    pub side: Side,
    pub slope: f64,
    pub intercept: f64,
    /// R² of the fit through the points used.
    pub r_squared: f64,
    /// Number of points the line was fitted through.
    pub n_points: usize,
    /// R² of the regression through all in-FOV vertices (NaN when there were fewer than two or
    /// they did not span the probe length), whatever rule was finally used.
    pub regression_r_squared: f64,
    pub rule: LineRule,
}

impl AponeurosisLine {
    /// Depth of the line at `a`.
    pub fn depth_at(&self, a: f64) -> f64 {
        self.slope * a + self.intercept
    }

    /// Unit direction of the line, pointing along +a.
    pub fn direction(&self) -> Vector2<f64> {
        Vector2::new(1.0, self.slope).normalize()
    }
}

/// Both aponeurosis lines of one image.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AponeurosisPair {
    pub superficial: AponeurosisLine,
    pub deep: AponeurosisLine,
}

/// Saved picks (`[a, d]` image points, mm) for one image, per line.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinePicks {
    pub superficial: Option<Vec<[f64; 2]>>,
    pub deep: Option<Vec<[f64; 2]>>,
}

fn fit(points: &[Vector2<f64>]) -> Option<(f64, f64, f64)> {
    let a: Vec<f64> = points.iter().map(|p| p.x).collect();
    let d: Vec<f64> = points.iter().map(|p| p.y).collect();
    least_squares_line(&a, &d)
        .ok()
        .map(|f| (f.slope, f.intercept, f.r_squared))
}

/// The image points of the vertices that lie in the FOV, in input order.
pub fn vertices_in_fov(frame: &ProbeFrame, vertices: &[Vector3<f64>]) -> Vec<Vector2<f64>> {
    vertices
        .iter()
        .filter(|v| frame.contains(v))
        .map(|v| frame.image_point(v))
        .collect()
}

/// One vertex per non-empty column, chosen by `rule` (see the module documentation).
pub fn fallback_points(
    frame: &ProbeFrame,
    points: &[Vector2<f64>],
    side: Side,
    rule: FallbackRule,
    column_width_mm: f64,
) -> Vec<Vector2<f64>> {
    let length = 2.0 * frame.half_length_mm;
    let n_columns = ((length / column_width_mm).ceil() as usize).max(1);
    let mut best: Vec<Option<Vector2<f64>>> = vec![None; n_columns];
    // "Better" means nearer the muscle (or more superficial), strictly, so ties keep the first.
    let better = |candidate: f64, current: f64| match (rule, side) {
        (FallbackRule::NearestMuscle, Side::Superficial) => candidate > current,
        (FallbackRule::NearestMuscle, Side::Deep) => candidate < current,
        (FallbackRule::MostSuperficial, _) => candidate < current,
    };
    for p in points {
        let column =
            (((p.x + frame.half_length_mm) / column_width_mm).floor() as usize).min(n_columns - 1);
        match best[column] {
            Some(current) if !better(p.y, current.y) => {}
            _ => best[column] = Some(*p),
        }
    }
    best.into_iter().flatten().collect()
}

/// Fits one aponeurosis line (see the module documentation for the rules and their order).
pub fn fit_aponeurosis_line(
    frame: &ProbeFrame,
    vertices: &[Vector3<f64>],
    side: Side,
    picks: Option<&[[f64; 2]]>,
    options: &AponeurosisOptions,
) -> Result<AponeurosisLine, UltrasoundError> {
    if !(options.column_width_mm.is_finite() && options.column_width_mm > 0.0) {
        return Err(UltrasoundError::InvalidOption {
            field: "column_width_mm",
            expected: format!("a finite width > 0 mm, got {}", options.column_width_mm),
        });
    }
    let in_fov = vertices_in_fov(frame, vertices);
    let regression = fit(&in_fov);
    let regression_r_squared = regression.map_or(f64::NAN, |r| r.2);
    let line = |(slope, intercept, r_squared): (f64, f64, f64), n_points, rule| AponeurosisLine {
        side,
        slope,
        intercept,
        r_squared,
        n_points,
        regression_r_squared,
        rule,
    };
    if let Some(picks) = picks {
        let points: Vec<Vector2<f64>> = picks.iter().map(|p| Vector2::new(p[0], p[1])).collect();
        let fitted = fit(&points).ok_or_else(|| UltrasoundError::BadPicks {
            side,
            expected: format!(
                "at least 2 finite picks with different positions a along the probe, got {}",
                points.len()
            ),
        })?;
        return Ok(line(fitted, points.len(), LineRule::Picks));
    }
    if let Some(r) = regression.filter(|r| r.2 >= options.min_r_squared) {
        return Ok(line(r, in_fov.len(), LineRule::Regression));
    }
    let chosen = fallback_points(
        frame,
        &in_fov,
        side,
        options.fallback,
        options.column_width_mm,
    );
    let fitted = fit(&chosen).ok_or(UltrasoundError::TooFewAponeurosisVertices {
        side,
        in_fov: in_fov.len(),
        columns: chosen.len(),
    })?;
    Ok(line(
        fitted,
        chosen.len(),
        LineRule::Fallback(options.fallback),
    ))
}

/// Fits the superficial and deep lines of one image.
pub fn fit_aponeuroses(
    frame: &ProbeFrame,
    superficial_vertices: &[Vector3<f64>],
    deep_vertices: &[Vector3<f64>],
    picks: &LinePicks,
    options: &AponeurosisOptions,
) -> Result<AponeurosisPair, UltrasoundError> {
    Ok(AponeurosisPair {
        superficial: fit_aponeurosis_line(
            frame,
            superficial_vertices,
            Side::Superficial,
            picks.superficial.as_deref(),
            options,
        )?,
        deep: fit_aponeurosis_line(
            frame,
            deep_vertices,
            Side::Deep,
            picks.deep.as_deref(),
            options,
        )?,
    })
}
