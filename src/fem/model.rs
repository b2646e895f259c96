//! The finite-element model as data: nodes, element blocks, materials, boundary conditions,
//! load curves and solver control (§4.3.3). Buildable from code (chapter 4) or read from an FEBio
//! 4.0 `.feb` file (`feb::read_feb`).
//!
//! Time-dependent values are `value · lc(t)` with load curves interpolated and extended as
//! FEBio's `<load_controller type="loadcurve">` (linear, step, smooth, smooth step; constant,
//! extrapolated, repeated, repeated with offset).
use super::material::Material;
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// A scalar that may follow a load curve: `value · lc(t)` (or `value` without a curve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Scale.
    pub value: f64,
    /// Index into `Model::curves`.
    pub curve: Option<usize>,
}

impl Param {
    /// A constant.
    pub fn constant(value: f64) -> Self {
        Param { value, curve: None }
    }

    /// `value · lc(t)` with the curves' values at `t` given.
    pub fn at(&self, curve_values: &[f64]) -> f64 {
        match self.curve {
            Some(c) => self.value * curve_values[c],
            None => self.value,
        }
    }
}

/// Interpolation of a load curve between its points, as FEBio's `PointCurve` (FEBio 4,
/// `FECore/PointCurve.cpp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear.
    Linear,
    /// Piecewise constant, FEBio's convention: strictly between two points (and at an interior
    /// point) the value of the next point, the first point's value at the first time.
    Step,
    /// FEBio's `SMOOTH`: with two points linear, with three the parabola through them; with more,
    /// on each interval the linear blend of the parabolas through its points and the neighbour on
    /// either side (the parabola of the first or last three points on the end intervals).
    Smooth,
    /// FEBio's `SMOOTH_STEP`: `f0 + (f1 − f0) w³ (10 − 15 w + 6 w²)`, `w` the fraction of the
    /// interval (a quintic with zero first and second derivatives at both points).
    SmoothStep,
}

/// How a load curve continues beyond its first and last points (FEBio's `extend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extend {
    /// The end values.
    Constant,
    /// Linear from the end (the end interval's line; for `SMOOTH` the chord to the value
    /// 0.1 % of the curve's span inside the end; step curves stay constant).
    Extrapolate,
    /// The curve repeated with period `t_last − t_first`.
    Repeat,
    /// Repeated, each period offset by `f_last − f_first`.
    RepeatOffset,
}

/// A load curve: points `(t, value)` sorted by t, with its interpolation and extension.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCurve {
    /// The points, sorted by time.
    pub points: Vec<(f64, f64)>,
    /// Interpolation between points.
    pub interpolation: Interpolation,
    /// Extension beyond the ends.
    pub extend: Extend,
}

fn lerp(t: f64, (t0, f0): (f64, f64), (t1, f1): (f64, f64)) -> f64 {
    f0 + (f1 - f0) * (t - t0) / (t1 - t0)
}

/// The parabola through three points, evaluated at `t` (Lagrange form, as FEBio's `qerp`).
fn qerp(t: f64, (t0, f0): (f64, f64), (t1, f1): (f64, f64), (t2, f2): (f64, f64)) -> f64 {
    let q0 = ((t2 - t) * (t1 - t)) / ((t2 - t0) * (t1 - t0));
    let q1 = ((t2 - t) * (t - t0)) / ((t2 - t1) * (t1 - t0));
    let q2 = ((t - t1) * (t - t0)) / ((t2 - t1) * (t2 - t0));
    f0 * q0 + f1 * q1 + f2 * q2
}

impl LoadCurve {
    /// Piecewise-linear curve, extended constantly.
    pub fn linear(points: Vec<(f64, f64)>) -> Self {
        LoadCurve {
            points,
            interpolation: Interpolation::Linear,
            extend: Extend::Constant,
        }
    }

    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        let n = p.len();
        if n == 0 {
            return 0.0;
        }
        if n == 1 {
            return p[0].1;
        }
        let last = n - 1;
        if t == p[0].0 {
            return p[0].1;
        }
        if t == p[last].0 {
            return p[last].1;
        }
        if t < p[0].0 || t > p[last].0 {
            return self.extended(t);
        }
        // The first point later than t (1..=last).
        let k = p.partition_point(|q| q.0 <= t);
        match self.interpolation {
            Interpolation::Linear => lerp(t, p[k - 1], p[k]),
            Interpolation::Step => p[k].1,
            Interpolation::SmoothStep => {
                let ((t0, f0), (t1, f1)) = (p[k - 1], p[k]);
                let w = (t - t0) / (t1 - t0);
                let (w2, w3) = (w * w, w * w * w);
                f0 + (f1 - f0) * w3 * (10.0 - 15.0 * w + 6.0 * w2)
            }
            Interpolation::Smooth => match n {
                2 => lerp(t, p[0], p[1]),
                3 => qerp(t, p[0], p[1], p[2]),
                _ if k == 1 => qerp(t, p[0], p[1], p[2]),
                _ if k == last => qerp(t, p[k - 2], p[k - 1], p[k]),
                _ => {
                    let q1 = qerp(t, p[k - 2], p[k - 1], p[k]);
                    let q2 = qerp(t, p[k - 1], p[k], p[k + 1]);
                    lerp(t, (p[k - 1].0, q1), (p[k].0, q2))
                }
            },
        }
    }

    /// Value beyond the ends (at least two points, `t` outside `[t_first, t_last]`).
    fn extended(&self, t: f64) -> f64 {
        let p = &self.points;
        let last = p.len() - 1;
        let (first, end) = (p[0], p[last]);
        let span = end.0 - first.0;
        let before = t < first.0;
        let constant = if before { first.1 } else { end.1 };
        if !t.is_finite() || span <= 0.0 {
            return constant;
        }
        match self.extend {
            Extend::Constant => constant,
            Extend::Extrapolate => match self.interpolation {
                Interpolation::Step | Interpolation::SmoothStep => constant,
                Interpolation::Linear if before => lerp(t, p[0], p[1]),
                Interpolation::Linear => lerp(t, p[last - 1], end),
                Interpolation::Smooth => {
                    let dt = 0.001 * span;
                    if before {
                        lerp(t, first, (first.0 + dt, self.value(first.0 + dt)))
                    } else {
                        lerp(t, (end.0 - dt, self.value(end.0 - dt)), end)
                    }
                }
            },
            Extend::Repeat | Extend::RepeatOffset => {
                let (mut t, mut periods) = (t, 0.0);
                if before {
                    while t < first.0 {
                        t += span;
                        periods -= 1.0;
                    }
                } else {
                    while t > end.0 {
                        t -= span;
                        periods += 1.0;
                    }
                }
                let offset = if self.extend == Extend::RepeatOffset {
                    periods * (end.1 - first.1)
                } else {
                    0.0
                };
                self.value(t) + offset
            }
        }
    }
}

/// Element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Linear tetrahedron, one integration point, displacement only (FEBio's TET4G1).
    Tet4,
    /// Trilinear hexahedron: three-field (mean dilatation) for uncoupled materials, 2×2×2 Gauss.
    Hex8,
}

impl ElementKind {
    /// Nodes per element.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Tet4 => 4,
            ElementKind::Hex8 => 8,
        }
    }

    /// FEBio's name.
    pub fn febio_name(self) -> &'static str {
        match self {
            ElementKind::Tet4 => "tet4",
            ElementKind::Hex8 => "hex8",
        }
    }
}

/// A block of elements of one type and one material.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementBlock {
    /// Name (FEBio part name).
    pub name: String,
    /// Element type.
    pub kind: ElementKind,
    /// Index into `Model::materials`.
    pub material: usize,
    /// Zero-based node indices, `kind.nodes()` per element, FEBio's node order.
    pub connectivity: Vec<Vec<usize>>,
    /// Unit reference fibre direction per element.
    pub fibres: Vec<Vector3<f64>>,
}

/// Zero displacement of some dofs of a node set.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedBc {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// Which of x, y, z are held.
    pub dofs: [bool; 3],
}

/// Prescribed displacement `u_dof = value·lc(t)` on a node set.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedBc {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// 0, 1, 2 for x, y, z.
    pub dof: usize,
    /// The displacement, mm.
    pub value: Param,
}

/// A nodal force `value · lc(t)` (N) on every node of a set.
#[derive(Debug, Clone, PartialEq)]
pub struct NodalLoad {
    /// Zero-based node indices.
    pub nodes: Vec<usize>,
    /// Force vector scale, N.
    pub force: Vector3<f64>,
    /// Load curve index.
    pub curve: Option<usize>,
}

/// Time stepping and Newton control (FEBio's Control section).
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Number of steps (end time = `time_steps · step_size`).
    pub time_steps: usize,
    /// FEBio's automatic time stepper (`<time_stepper>` in a `.feb`): step growth, cut-backs and
    /// must points. Without it (FEBio's rule when a file has no `<time_stepper>`) every step is
    /// exactly `step_size` and the first step that does not converge stops the run.
    pub time_stepper: bool,
    /// Initial step size.
    pub step_size: f64,
    /// Smallest step before the solve is declared failed.
    pub dtmin: f64,
    /// Largest step; with `dtmax_curve` a must-point curve.
    pub dtmax: f64,
    /// Optional must-point load curve: steps land on its points and `dtmax = lc(t)`.
    pub dtmax_curve: Option<usize>,
    /// Desired Newton iterations per step (step grows when fewer are needed).
    pub opt_iter: usize,
    /// Retries (cut-backs) of one step before failing.
    pub max_retries: usize,
    /// Cut-back factor on a failed step.
    pub cutback: f64,
    /// Relative displacement tolerance (FEBio dtol), 0 = off.
    pub dtol: f64,
    /// Relative energy tolerance (FEBio etol), 0 = off.
    pub etol: f64,
    /// Relative residual tolerance (FEBio rtol), 0 = off.
    pub rtol: f64,
    /// Absolute squared-residual floor for convergence (FEBio min_residual).
    pub min_residual: f64,
    /// Line-search tolerance (FEBio lstol), 0 = off.
    pub lstol: f64,
    /// Most Newton iterations in one attempt of a step.
    pub max_iter: usize,
    /// Extra Newton iterations after FEBio's criteria are met (tightens the answer).
    pub polish_iter: usize,
    /// Pseudo-time viscous regularisation η (0 = off, FEBio's path); see `solver`.
    pub viscosity: f64,
    /// Beyond FEBio: the residual criterion `|R1|² ≤ must_point_rtol |R0|²` in place of `rtol`
    /// at the must points (the times `dtmax_curve` lands steps on, where results are read), so
    /// those states are equilibria to a tighter tolerance than the path between them (0 = off).
    pub must_point_rtol: f64,
    /// Most Newton iterations of an attempt at a must point when `must_point_rtol` is set; an
    /// attempt that has not met the path's criteria (`rtol`) after `max_iter` iterations stops
    /// there (the extra iterations tighten a converging state, they do not rescue a failing one).
    pub must_point_max_iter: usize,
    /// Which nonlinear solver and time stepper run the model: fascicle's robust full Newton
    /// (the chapters' default) or FEBio's quasi-Newton with its automatic time stepper (what a
    /// `.feb` file gets).
    pub algorithm: Algorithm,
    /// Which converged states the logfiles get (FEBio's `output_level`).
    pub output_level: OutputLevel,
}

/// FEBio's `output_level`: when the logfiles (`<logfile>` data) are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputLevel {
    /// `OUTPUT_NEVER`: no logfile data.
    Never,
    /// `OUTPUT_MAJOR_ITRS` (FEBio's default): the initial state and every converged step.
    MajorIterations,
    /// `OUTPUT_MUST_POINTS`: the converged steps that end on a must point of the time stepper.
    MustPoints,
    /// `OUTPUT_FINAL`: the last state of a run that reaches its end time.
    Final,
}

/// The nonlinear solver and time-stepping rules of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Algorithm {
    /// Full Newton with a line search, the modified and damped directions where the stiffness
    /// is indefinite, cut-backs by `cutback`, must-point residual criteria (`solver`).
    Robust,
    /// FEBio's `FESolidSolver2` with its quasi-Newton strategy and `FETimeStepController`
    /// (`solver::quasi_newton`, `solver::stepper`), followed as FEBio 4 does.
    Febio(QuasiNewton),
}

/// FEBio's quasi-Newton settings (`<solver>` and `<qn_method type="BFGS">`), FEBio 4's
/// defaults in [`QuasiNewton::default`]; `max_ups = 0` is FEBio's full Newton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiNewton {
    /// FEBio's `qn_method type`.
    pub strategy: Strategy,
    /// Most BFGS updates between stiffness reformations (`max_ups`); 0: a reformation every
    /// iteration (full Newton).
    pub max_ups: usize,
    /// Update vectors kept (`max_buffer_size`; 0: `max_ups`).
    pub max_buffer_size: usize,
    /// Whether the buffer cycles once full (`cycle_buffer`).
    pub cycle_buffer: bool,
    /// Largest condition number of an update before a reformation (`cmax`).
    pub cmax: f64,
    /// Most stiffness reformations in one attempt of a step (`max_refs`).
    pub max_refs: usize,
    /// Reform when the energy norm grows (`diverge_reform`).
    pub diverge_reform: bool,
    /// Reform at the start of every step (`reform_each_time_step`).
    pub reform_each_time_step: bool,
    /// Smallest line-search factor (`lsmin`).
    pub lsmin: f64,
    /// Most line-search iterations (`lsiter`).
    pub lsiter: usize,
    /// Squared residual at which a step is abandoned (`max_residual`; 0: off).
    pub max_residual: f64,
    /// The time stepper's `aggressiveness`: 0 cuts a failed step back linearly by
    /// `dt / (max_retries + 1)`, otherwise by the factor `cutback`.
    pub aggressiveness: usize,
    /// The time stepper's `dtforce`: every step `dtmax`.
    pub dtforce: bool,
}

/// FEBio's quasi-Newton strategies (`FENewtonStrategy`): how the inverse stiffness is updated
/// between reformations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// `BFGSSolver`: rank-two updates, a reformation after `max_ups − 1` of them.
    Bfgs,
    /// `FEFullNewtonStrategy`: a reformation every iteration.
    FullNewton,
    /// `FEModifiedNewtonStrategy`: the stiffness of the step's start, never updated (reformed
    /// only where the line search or the energy asks for it).
    ModifiedNewton,
}

impl Algorithm {
    /// FEBio's settings: the model's own, or FEBio's defaults for the robust path (what a `.feb`
    /// written from such a model asks FEBio for).
    pub fn quasi_newton(&self) -> QuasiNewton {
        match self {
            Algorithm::Febio(q) => *q,
            Algorithm::Robust => QuasiNewton::default(),
        }
    }
}

impl Default for QuasiNewton {
    fn default() -> Self {
        QuasiNewton {
            strategy: Strategy::Bfgs,
            max_ups: 10,
            max_buffer_size: 0,
            cycle_buffer: true,
            cmax: 1e5,
            max_refs: 15,
            diverge_reform: true,
            reform_each_time_step: true,
            lsmin: 0.01,
            lsiter: 5,
            max_residual: 0.0,
            aggressiveness: 0,
            dtforce: false,
        }
    }
}

impl Default for Control {
    fn default() -> Self {
        Control {
            time_steps: 10,
            time_stepper: true,
            step_size: 0.1,
            dtmin: 1e-4,
            dtmax: 0.1,
            dtmax_curve: None,
            opt_iter: 10,
            max_retries: 5,
            cutback: 0.5,
            dtol: 1e-3,
            etol: 1e-2,
            rtol: 0.0,
            min_residual: 1e-20,
            lstol: 0.9,
            max_iter: 30,
            polish_iter: 1,
            viscosity: 0.0,
            must_point_rtol: 0.0,
            must_point_max_iter: 0,
            algorithm: Algorithm::Robust,
            output_level: OutputLevel::MajorIterations,
        }
    }
}

/// A complete quasi-static problem.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    /// Reference node positions, mm.
    pub nodes: Vec<Vector3<f64>>,
    /// Element blocks; global element numbering runs through the blocks in order.
    pub blocks: Vec<ElementBlock>,
    /// Materials referenced by the blocks.
    pub materials: Vec<Material>,
    /// Material names (FEBio `name`), parallel to `materials`.
    pub material_names: Vec<String>,
    /// Named node sets (zero-based indices).
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named element sets (zero-based global element indices).
    pub element_sets: BTreeMap<String, Vec<usize>>,
    /// Zero-displacement conditions.
    pub fixed: Vec<FixedBc>,
    /// Prescribed displacements.
    pub prescribed: Vec<PrescribedBc>,
    /// Nodal forces.
    pub loads: Vec<NodalLoad>,
    /// Load curves.
    pub curves: Vec<LoadCurve>,
    /// Solver control.
    pub control: Control,
}

impl Model {
    /// The global element indices of the part (block) `name`, `None` if there is no such part.
    pub fn part_elements(&self, name: &str) -> Option<Vec<usize>> {
        let mut offset = 0;
        for b in &self.blocks {
            if b.name == name {
                return Some((offset..offset + b.connectivity.len()).collect());
            }
            offset += b.connectivity.len();
        }
        None
    }

    /// Number of elements over all blocks.
    pub fn element_count(&self) -> usize {
        self.blocks.iter().map(|b| b.connectivity.len()).sum()
    }

    /// Values of all load curves at time `t`.
    pub fn curve_values(&self, t: f64) -> Vec<f64> {
        self.curves.iter().map(|c| c.value(t)).collect()
    }

    /// End time `time_steps · step_size`.
    pub fn end_time(&self) -> f64 {
        self.control.time_steps as f64 * self.control.step_size
    }

    /// The must points: the times of the `dtmax` curve's points (none without one).
    pub fn must_points(&self) -> Vec<f64> {
        self.control
            .dtmax_curve
            .map(|k| self.curves[k].points.iter().map(|p| p.0).collect())
            .unwrap_or_default()
    }

    /// Whether a step ending at `t` ends on a must point (after t = 0).
    pub fn on_must_point(&self, t: f64) -> bool {
        self.must_points()
            .iter()
            .any(|&m| m > 0.0 && (m - t).abs() <= 1e-10 * m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(points: &[(f64, f64)], interpolation: Interpolation, extend: Extend) -> LoadCurve {
        LoadCurve {
            points: points.to_vec(),
            interpolation,
            extend,
        }
    }

    #[test]
    fn smooth_curves_reproduce_lines_and_parabolas_exactly() {
        let line = curve(
            &[(0.0, 1.0), (2.0, 5.0)],
            Interpolation::Smooth,
            Extend::Constant,
        );
        assert!((line.value(0.5) - 2.0).abs() < 1e-14);
        // Any parabola sampled at 3, 4 or 6 unevenly spaced points is reproduced everywhere
        // between them (both parabolas of an interval are the parabola itself).
        let f = |t: f64| 0.5 - 1.5 * t + 2.0 * t * t;
        for times in [
            &[0.0, 0.4, 1.0][..],
            &[0.0, 0.3, 0.7, 1.0],
            &[0.0, 0.1, 0.35, 0.5, 0.8, 1.0],
        ] {
            let pts: Vec<(f64, f64)> = times.iter().map(|&t| (t, f(t))).collect();
            let c = curve(&pts, Interpolation::Smooth, Extend::Constant);
            for k in 0..=40 {
                let t = k as f64 / 40.0;
                assert!((c.value(t) - f(t)).abs() < 1e-12, "t = {t}");
            }
        }
        // A non-polynomial curve still passes through its points and blends between them.
        let c = curve(
            &[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, 1.0)],
            Interpolation::Smooth,
            Extend::Constant,
        );
        for (t, v) in &c.points {
            assert!((c.value(*t) - v).abs() < 1e-14);
        }
        // Middle interval: at its midpoint the mean of the parabolas through its points and the
        // left neighbour (0.75) and the right neighbour (0.25).
        assert!((c.value(1.5) - 0.5).abs() < 1e-14);
    }

    #[test]
    fn step_and_smooth_step_follow_febio() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 3.0)];
        let step = curve(&pts, Interpolation::Step, Extend::Constant);
        // FEBio's STEP: the value of the next point, inside an interval and at an interior point.
        assert_eq!(step.value(0.0), 0.0);
        assert_eq!(step.value(0.5), 2.0);
        assert_eq!(step.value(1.0), 3.0);
        assert_eq!(step.value(2.0), 3.0);
        let smooth = curve(&pts, Interpolation::SmoothStep, Extend::Constant);
        assert!((smooth.value(0.5) - 1.0).abs() < 1e-14);
        assert!((smooth.value(1.5) - 2.5).abs() < 1e-14);
        // Zero slope at the points: a small step away changes the value by O(h³).
        let h = 1e-3;
        assert!((smooth.value(1.0 + h) - 2.0).abs() < 20.0 * h * h * h);
        assert!((smooth.value(1.0 - h) - 2.0).abs() < 20.0 * h * h * h);
    }

    #[test]
    fn curves_extend_as_febio() {
        let pts = [(1.0, 1.0), (2.0, 3.0)];
        let c = curve(&pts, Interpolation::Linear, Extend::Constant);
        assert_eq!((c.value(0.0), c.value(5.0)), (1.0, 3.0));
        let c = curve(&pts, Interpolation::Linear, Extend::Extrapolate);
        assert!((c.value(0.0) + 1.0).abs() < 1e-14);
        assert!((c.value(3.5) - 6.0).abs() < 1e-14);
        let c = curve(&pts, Interpolation::Step, Extend::Extrapolate);
        assert_eq!((c.value(0.0), c.value(5.0)), (1.0, 3.0));
        let c = curve(&pts, Interpolation::Linear, Extend::Repeat);
        assert!((c.value(2.5) - 2.0).abs() < 1e-14);
        assert!((c.value(0.25) - 1.5).abs() < 1e-14);
        let c = curve(&pts, Interpolation::Linear, Extend::RepeatOffset);
        assert!((c.value(2.5) - 4.0).abs() < 1e-14);
        assert!((c.value(3.5) - 6.0).abs() < 1e-14);
        assert!(c.value(0.5).abs() < 1e-14);
        // SMOOTH extrapolates along the chord to the value 0.1 % of the span inside the end:
        // for a parabola that is (nearly) its end tangent.
        let f = |t: f64| t * t;
        let pts: Vec<(f64, f64)> = [0.0, 0.5, 1.0].iter().map(|&t| (t, f(t))).collect();
        let c = curve(&pts, Interpolation::Smooth, Extend::Extrapolate);
        let slope = (1.0 - f(1.0 - 1e-3)) / 1e-3;
        assert!((c.value(2.0) - (1.0 + slope)).abs() < 1e-12);
        assert!((slope - 2.0).abs() < 2e-3);
    }
}
