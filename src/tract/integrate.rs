//! One half of a tract: the adaptive Dormand-Prince RK5(4) integration of `dx/ds = σ d(x)`
//! (`σ = +1` down the potential, `−1` up it) from a seed until the curve leaves the mesh
//! (§3.3.3, §4.3.2).
//!
//! A step of length `h` from `x` evaluates the seven Dormand-Prince stages
//! `kᵢ = σ d(x + h Σⱼ aᵢⱼ kⱼ)` and takes the fifth-order solution `x' = x + h Σ bᵢ kᵢ`; the local
//! error is estimated by `ε = h |Σ (bᵢ − b̂ᵢ) kᵢ|` against the embedded fourth-order weights `b̂`.
//! A step is accepted when `ε ≤ tolerance` (or `h` is already the minimum step), and the next `h`
//! is `h · clamp(0.9 (tolerance/ε)^{1/5}, 0.2, 5)`, within `[min_step, max_step]`. The last stage is
//! at `x'`, so it is reused as the first stage of the next step (FSAL).
//!
//! When a stage falls outside the mesh the step is shortened: to 0.9 of the distance at which the
//! straight line `x + s k₁` leaves the mesh when that is shorter than `h`, otherwise to `h/4`, and
//! never below the minimum step. Once that distance is at most the minimum step, the tract ends on
//! that line, at the exact crossing with the boundary face (found by
//! [`crate::mesh::PointLocator::ray_exit`]), whose label names the surface reached. The error of
//! this last straight piece is of order `min_step² × curvature`.
//!
//! A streamline of a gradient field is monotone in the potential. Where the discrete potential has a
//! spurious local extremum (a P1 solution on a mesh that breaks the discrete maximum principle),
//! the integration circles it without progress; a half-tract whose potential has not advanced for
//! [`STALL_STEPS`] accepted steps ends as [`TractEnd::Stalled`] instead of running out its budget.

use nalgebra::Vector3;

use super::{TractEnd, TractSettings};
use crate::flow::FibreField;
use crate::mesh::Location;

/// Dormand-Prince coefficients `aᵢⱼ` (rows 2..7).
const A: [[f64; 6]; 6] = [
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Error weights `bᵢ − b̂ᵢ`.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// A half-tract this close to its maximum length has reached it (steps are not cut finer).
const MAX_LENGTH_SLACK_MM: f64 = 1e-9;
/// An exit closer than this to the last point is that point.
const SAME_POINT_MM: f64 = 1e-12;
/// Step budget of one half-tract.
const MAX_STEPS: usize = 1_000_000;
/// Accepted steps without progress in the potential after which a half-tract has stalled.
pub const STALL_STEPS: usize = 500;

enum Step {
    /// Every stage inside: the new point, its location and field, and the error estimate.
    Inside {
        x: Vector3<f64>,
        location: Location,
        k_end: Option<Vector3<f64>>,
        error: f64,
    },
    /// A stage fell outside the mesh.
    Outside,
    /// A stage met a point where the field vanishes.
    NoField,
}

fn dormand_prince_step(
    field: &FibreField,
    x: Vector3<f64>,
    tet: usize,
    k1: Vector3<f64>,
    h: f64,
    sign: f64,
) -> Step {
    let mut k = [Vector3::zeros(); 7];
    k[0] = k1;
    let mut hint = tet;
    // Stages 2..7; the seventh is evaluated at the fifth-order solution itself.
    for stage in 1..7 {
        let increment: Vector3<f64> = (0..stage).map(|j| A[stage - 1][j] * k[j]).sum();
        let y = x + h * increment;
        let Some(location) = field.locate_from(hint, y) else {
            return Step::Outside;
        };
        hint = location.tet;
        let direction = field.direction_in(&location).map(|d| sign * d);
        if stage == 6 {
            k[6] = direction.unwrap_or_else(Vector3::zeros);
            let error = h * (0..7).map(|i| E[i] * k[i]).sum::<Vector3<f64>>().norm();
            return Step::Inside {
                x: y,
                location,
                k_end: direction,
                error,
            };
        }
        match direction {
            Some(d) => k[stage] = d,
            None => return Step::NoField,
        }
    }
    Step::NoField
}

/// Follows the tract from `seed` (located at `location`) with direction `sign · d`; returns the
/// accepted points after the seed, ending with the exit point when it leaves through a face, and
/// how it ended.
pub fn trace_half(
    field: &FibreField,
    seed: Vector3<f64>,
    location: Location,
    sign: f64,
    settings: &TractSettings,
) -> (Vec<Vector3<f64>>, TractEnd) {
    let mut points = Vec::new();
    let (mut x, mut location) = (seed, location);
    let Some(mut k1) = field.direction_in(&location).map(|d| sign * d) else {
        return (points, TractEnd::Stalled);
    };
    let (min_step, max_step, tolerance) = (
        settings.min_step_mm,
        settings.max_step_mm,
        settings.tolerance_mm,
    );
    let mut h = settings.initial_step_mm;
    let mut length = 0.0;
    // Progress is measured as the potential travelled in the tract's direction (down for sign +1).
    let mut best = -sign * field.potential_in(&location);
    let mut without_progress = 0;
    for _ in 0..MAX_STEPS {
        let remaining = settings.max_length_mm - length;
        if remaining <= MAX_LENGTH_SLACK_MM {
            return (points, TractEnd::MaxLength);
        }
        let h_try = h.min(remaining);
        let at_minimum = h_try <= min_step;
        match dormand_prince_step(field, x, location.tet, k1, h_try, sign) {
            Step::Inside {
                x: x_new,
                location: location_new,
                k_end,
                error,
            } => {
                if error <= tolerance || at_minimum {
                    length += (x_new - x).norm();
                    x = x_new;
                    location = location_new;
                    points.push(x);
                    let Some(k) = k_end else {
                        return (points, TractEnd::Stalled);
                    };
                    let progress = -sign * field.potential_in(&location);
                    if progress > best {
                        best = progress;
                        without_progress = 0;
                    } else {
                        without_progress += 1;
                        if without_progress >= STALL_STEPS {
                            return (points, TractEnd::Stalled);
                        }
                    }
                    k1 = k;
                    let factor = if error > 0.0 {
                        (0.9 * (tolerance / error).powf(0.2)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                    h = (h_try * factor).clamp(min_step, max_step);
                } else {
                    h = (h_try * (0.9 * (tolerance / error).powf(0.2)).max(0.2)).max(min_step);
                }
            }
            Step::NoField if at_minimum => return (points, TractEnd::Stalled),
            Step::NoField => h = (h_try / 4.0).max(min_step),
            Step::Outside => {
                let exit = field.ray_exit(location.tet, x, k1);
                match exit {
                    Some(exit) if exit.distance <= min_step => {
                        // A point already on the surface (a seed there) is not repeated.
                        let point = if exit.distance > SAME_POINT_MM {
                            points.push(exit.point);
                            exit.point
                        } else {
                            x
                        };
                        let label = field.mesh().faces[exit.face].label;
                        return (points, TractEnd::Surface { label, point });
                    }
                    Some(exit) if at_minimum => {
                        // The curve turns out of the mesh faster than its tangent line: take a
                        // minimum Euler step along the tangent, which stays inside.
                        let x_new = x + h_try * k1;
                        let Some(location_new) = field.locate_from(location.tet, x_new) else {
                            points.push(exit.point);
                            let label = field.mesh().faces[exit.face].label;
                            return (
                                points,
                                TractEnd::Surface {
                                    label,
                                    point: exit.point,
                                },
                            );
                        };
                        let Some(k) = field.direction_in(&location_new) else {
                            return (points, TractEnd::Stalled);
                        };
                        length += h_try;
                        x = x_new;
                        location = location_new;
                        points.push(x);
                        k1 = sign * k;
                    }
                    Some(exit) if exit.distance < h_try => h = (0.9 * exit.distance).max(min_step),
                    Some(_) => h = (h_try / 4.0).max(min_step),
                    None if at_minimum => return (points, TractEnd::LeftDomain),
                    None => h = (h_try / 4.0).max(min_step),
                }
            }
        }
    }
    (points, TractEnd::Stalled)
}
