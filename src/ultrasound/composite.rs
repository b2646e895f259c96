//! A composite field of view: two coupled linear arrays with a gap between them and a depth limit
//! (§6.2.2, "Investigating effects of probe size"; Bolsterlee et al. 2016a image the MG with two
//! coupled 46 mm transducers, a 110 mm field of view with an 18 mm gap, 40 mm deep).
//!
//! The coupled probe is placed like a single one ([`super::probe`]): its *envelope* is a probe of
//! length `L = 2 ℓ + g` (element length `ℓ`, gap `g`) and width `W`, with the same offset and
//! angles, giving the frame `(o, e_a, e_d, e_c)`. In probe coordinates the FOV is the union of two
//! boxes
//!
//! ```text
//! B± = { g/2 ≤ ±a ≤ L/2,  |c| ≤ W/2,  d_face ≤ d ≤ d_face + D },
//! ```
//!
//! where `D` is the imaged depth and `d_face` the depth of the transducer face: `h` mm above the
//! shallowest superficial-aponeurosis vertex under the envelope (the model has no skin, so the
//! face is placed over the aponeurosis at a stated distance `h`).
//!
//! **Clipping.** Each polyline segment `p(t)`, `t ∈ [0, 1]`, is clipped to each box by the
//! Liang-Barsky rule of [`super::fov`] (six slab inequalities `p_k t ≤ q_k` per box); the boxes
//! are disjoint, so a segment has at most two inside intervals, taken in order of `t`. Inside
//! intervals that join across segment ends form one piece; a fascicle crossing the gap has a piece
//! on each side. The fraction in the FOV is the arc length of all pieces over the fascicle's arc
//! length, as for the single probe.
//!
//! **Measurement.** The aponeurosis lines are fitted ([`super::aponeurosis::fit_aponeuroses`])
//! through the interface vertices inside the composite FOV (none from the gap), the pieces are
//! projected onto the image plane ([`super::curved::project_to_image`]) and linearized
//! ([`super::linearize::linearize`]) through the first and last in-FOV points, so a fascicle seen
//! on both sides of the gap is linearized across it, as a reader of the dual image would draw it.

use super::aponeurosis::fit_aponeuroses;
use super::fov::{check_fascicle, polyline_length, FovClip};
use super::measure::{
    measure_state_clipped, ContractedLines, PairMeasurement, PairOptions, StateGeometry,
    StateMeasurement,
};
use super::probe::{Probe, ProbeFrame};
use super::{AponeurosisPair, UltrasoundError};
use nalgebra::Vector3;

/// Two coupled linear arrays side by side along the probe axis, with a gap and a depth limit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CoupledProbe {
    /// Length of each array, mm (46 mm in Bolsterlee et al. 2016a).
    pub element_length_mm: f64,
    /// Gap between the arrays, mm (18 mm).
    pub gap_mm: f64,
    /// Footprint width, mm.
    pub width_mm: f64,
    /// Imaged depth below the face, mm (40 mm).
    pub depth_mm: f64,
    /// Distance of the face above the shallowest superficial-aponeurosis vertex, mm.
    pub face_above_superficial_mm: f64,
    pub offset_mm: [f64; 2],
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

impl CoupledProbe {
    /// Length of the whole field of view, `2 ℓ + g`.
    pub fn total_length_mm(&self) -> f64 {
        2.0 * self.element_length_mm + self.gap_mm
    }

    /// The single probe spanning the whole field of view (same offset and angles).
    pub fn envelope(&self) -> Probe {
        Probe {
            length_mm: self.total_length_mm(),
            width_mm: self.width_mm,
            offset_mm: self.offset_mm,
            roll_deg: self.roll_deg,
            pitch_deg: self.pitch_deg,
            yaw_deg: self.yaw_deg,
        }
    }

    fn check(&self) -> Result<(), UltrasoundError> {
        for (field, v, zero_ok) in [
            ("element_length_mm", self.element_length_mm, false),
            ("gap_mm", self.gap_mm, true),
            ("depth_mm", self.depth_mm, false),
            (
                "face_above_superficial_mm",
                self.face_above_superficial_mm,
                true,
            ),
        ] {
            if !v.is_finite() || v < 0.0 || (!zero_ok && v == 0.0) {
                return Err(UltrasoundError::InvalidProbe {
                    field: field.to_string(),
                    expected: format!(
                        "a finite length {} 0 mm, got {v}",
                        if zero_ok { "≥" } else { ">" }
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A coupled probe placed over a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompositeFov {
    /// The envelope's frame (image coordinates `(a, d)` as for a single probe).
    pub frame: ProbeFrame,
    /// Half the gap, mm: `|a| < gap_half_mm` is not imaged.
    pub gap_half_mm: f64,
    /// Depth of the transducer face, mm (probe coordinate `d`).
    pub face_depth_mm: f64,
    /// Imaged depth below the face, mm.
    pub depth_mm: f64,
}

impl CompositeFov {
    /// Places `probe` at `reference`; the face goes `face_above_superficial_mm` above the
    /// shallowest of `superficial_vertices` under the envelope.
    pub fn new(
        probe: &CoupledProbe,
        reference: Vector3<f64>,
        superficial_vertices: &[Vector3<f64>],
    ) -> Result<CompositeFov, UltrasoundError> {
        probe.check()?;
        let frame = ProbeFrame::new(&probe.envelope(), reference)?;
        let shallowest = superficial_vertices
            .iter()
            .filter(|v| frame.contains(v))
            .map(|v| frame.to_probe(v).d)
            .fold(f64::INFINITY, f64::min);
        if !shallowest.is_finite() {
            return Err(UltrasoundError::TooFewAponeurosisVertices {
                side: super::Side::Superficial,
                in_fov: 0,
                columns: 0,
            });
        }
        Ok(CompositeFov {
            frame,
            gap_half_mm: 0.5 * probe.gap_mm,
            face_depth_mm: shallowest - probe.face_above_superficial_mm,
            depth_mm: probe.depth_mm,
        })
    }

    /// The two boxes as `[a_lo, a_hi]` ranges (the `c` and `d` ranges are shared).
    fn a_ranges(&self) -> [[f64; 2]; 2] {
        let h = self.frame.half_length_mm;
        [[-h, -self.gap_half_mm], [self.gap_half_mm, h]]
    }

    /// Whether the point lies in the composite FOV (boundaries included).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let q = self.frame.to_probe(p);
        q.c.abs() <= self.frame.half_width_mm
            && q.d >= self.face_depth_mm
            && q.d <= self.face_depth_mm + self.depth_mm
            && self.a_ranges().iter().any(|r| q.a >= r[0] && q.a <= r[1])
    }

    /// Inside intervals `[t_in, t_out]` (`t_out > t_in`) of the segment from `p0` to `p1`, in
    /// order of `t`.
    fn clip_segment(&self, p0: &Vector3<f64>, p1: &Vector3<f64>) -> Vec<(f64, f64)> {
        let (q0, q1) = (self.frame.to_probe(p0), self.frame.to_probe(p1));
        let (da, dc, dd) = (q1.a - q0.a, q1.c - q0.c, q1.d - q0.d);
        let hw = self.frame.half_width_mm;
        let (d_lo, d_hi) = (self.face_depth_mm, self.face_depth_mm + self.depth_mm);
        let mut out = Vec::with_capacity(2);
        for [a_lo, a_hi] in self.a_ranges() {
            let constraints = [
                (-da, q0.a - a_lo),
                (da, a_hi - q0.a),
                (-dc, q0.c + hw),
                (dc, hw - q0.c),
                (-dd, q0.d - d_lo),
                (dd, d_hi - q0.d),
            ];
            let (mut t_in, mut t_out) = (0.0f64, 1.0f64);
            let mut outside = false;
            for (p, q) in constraints {
                if p == 0.0 {
                    outside |= q < 0.0;
                } else if p < 0.0 {
                    t_in = t_in.max(q / p);
                } else {
                    t_out = t_out.min(q / p);
                }
            }
            if !outside && t_out > t_in {
                out.push((t_in, t_out));
            }
        }
        out.sort_by(|x, y| x.0.total_cmp(&y.0));
        out
    }

    /// Clips one fascicle (index `id`, for error messages) to the composite FOV.
    pub fn clip(&self, id: usize, fascicle: &[Vector3<f64>]) -> Result<FovClip, UltrasoundError> {
        let length_mm = check_fascicle(id, fascicle)?;
        let mut pieces: Vec<Vec<Vector3<f64>>> = Vec::new();
        let mut current: Vec<Vector3<f64>> = Vec::new();
        let flush = |pieces: &mut Vec<Vec<Vector3<f64>>>, current: &mut Vec<Vector3<f64>>| {
            if current.len() >= 2 {
                pieces.push(std::mem::take(current));
            } else {
                current.clear();
            }
        };
        for w in fascicle.windows(2) {
            let (p0, p1) = (w[0], w[1]);
            let intervals = self.clip_segment(&p0, &p1);
            if intervals.is_empty() {
                flush(&mut pieces, &mut current);
            }
            for (t_in, t_out) in intervals {
                let at = |t: f64| {
                    if t == 0.0 {
                        p0
                    } else if t == 1.0 {
                        p1
                    } else {
                        p0 + (p1 - p0) * t
                    }
                };
                if current.is_empty() || t_in > 0.0 {
                    flush(&mut pieces, &mut current);
                    current.push(at(t_in));
                }
                current.push(at(t_out));
                if t_out < 1.0 {
                    flush(&mut pieces, &mut current);
                }
            }
        }
        flush(&mut pieces, &mut current);
        let length_in_fov_mm: f64 = pieces.iter().map(|p| polyline_length(p)).sum();
        Ok(FovClip {
            pieces,
            length_in_fov_mm,
            length_mm,
            fraction_in_fov: (length_in_fov_mm / length_mm).clamp(0.0, 1.0),
        })
    }

    /// The vertices inside the composite FOV.
    pub fn vertices_inside(&self, vertices: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        vertices
            .iter()
            .filter(|v| self.contains(v))
            .copied()
            .collect()
    }

    /// Measures every fascicle of one state against given aponeurosis lines.
    pub fn measure_state(
        &self,
        fascicles: &[Vec<Vector3<f64>>],
        lines: &AponeurosisPair,
    ) -> Result<StateMeasurement, UltrasoundError> {
        measure_state_clipped(&self.frame, fascicles, lines, |id, polyline| {
            self.clip(id, polyline)
        })
    }

    fn lines(
        &self,
        state: &StateGeometry,
        options: &PairOptions,
        relaxed: bool,
    ) -> Result<AponeurosisPair, UltrasoundError> {
        let picks = if relaxed {
            &options.relaxed_picks
        } else {
            &options.contracted_picks
        };
        fit_aponeuroses(
            &self.frame,
            &self.vertices_inside(state.superficial_vertices),
            &self.vertices_inside(state.deep_vertices),
            picks,
            &options.aponeurosis,
        )
    }
}

/// Places the coupled `probe` at `reference` over the relaxed state and measures both states with
/// it (the face is placed over the relaxed superficial aponeurosis; the contracted image reuses
/// the relaxed lines unless `options` asks to refit), as [`super::measure::measure_pair`] does
/// for a single probe.
pub fn measure_pair_composite(
    probe: &CoupledProbe,
    reference: Vector3<f64>,
    relaxed: &StateGeometry,
    contracted: &StateGeometry,
    options: &PairOptions,
) -> Result<PairMeasurement, UltrasoundError> {
    if relaxed.fascicles.len() != contracted.fascicles.len() {
        return Err(UltrasoundError::StateMismatch {
            relaxed: relaxed.fascicles.len(),
            contracted: contracted.fascicles.len(),
        });
    }
    let fov = CompositeFov::new(probe, reference, relaxed.superficial_vertices)?;
    let relaxed_lines = fov.lines(relaxed, options, true)?;
    let contracted_lines = match options.contracted_lines {
        ContractedLines::ReuseRelaxed => relaxed_lines,
        ContractedLines::Refit => fov.lines(contracted, options, false)?,
    };
    Ok(PairMeasurement {
        frame: fov.frame,
        contracted_lines: options.contracted_lines,
        relaxed: fov.measure_state(relaxed.fascicles, &relaxed_lines)?,
        contracted: fov.measure_state(contracted.fascicles, &contracted_lines)?,
    })
}
