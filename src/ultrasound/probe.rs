//! The virtual probe and its field of view (§4.3.5 "Initialization"; the rotations of §6 and
//! Figure 6.1).
//!
//! A probe has a footprint `length_mm` along the muscle by `width_mm` across it, centred at
//! `offset_mm = [x, z]` from a reference point `r` (the model's mid-width, mid-length point; its y
//! sets the depth of the rotation centre). The probe centre, about which it is rotated, is
//!
//! ```text
//! o = r + (offset_x, 0, offset_z).
//! ```
//!
//! **Rotation.** Angles are right-handed about world axes, applied as the intrinsic sequence yaw,
//! then pitch, then roll, i.e. the rotation matrix is
//!
//! ```text
//! R = R_y(yaw) · R_x(pitch) · R_z(roll),
//! ```
//!
//! - *roll* about the probe's long axis (world z before rotation): positive roll raises the
//!   lateral (+x) edge of the footprint towards the skin (+y);
//! - *pitch* about the probe's across axis (world x): positive pitch sends the proximal (+z) end
//!   of the probe deeper (−y), the "corrective pitch" of §6.1 that aligns the image with an
//!   inclined aponeurosis;
//! - *yaw* about the depth axis (world y): positive yaw turns the proximal end of the probe
//!   laterally (+x), the in-plane "rotation" of §6.1.
//!
//! **Probe coordinates.** The probe axes are the rotated world axes
//!
//! ```text
//! e_a = R ẑ (along the probe, proximal),  e_d = −R ŷ (depth, into the muscle),  e_c = R x̂ (across),
//! a = e_a · (p − o),   d = e_d · (p − o),   c = e_c · (p − o).
//! ```
//!
//! The field of view (FOV) is the cuboid of the footprint through the whole depth:
//! `|a| ≤ length/2`, `|c| ≤ width/2`, any `d` (boundary included). The image plane is `(a, d)`:
//! dropping `c` is the reduction to 2D of §4.3.5 ("depth and height only"). Image points are
//! `Vector2 { x: a, y: d }` in mm, depth increasing away from the skin as on an ultrasound screen.

use super::UltrasoundError;
use crate::inputs::{in_range, positive, Check, Validate};
use nalgebra::{Rotation3, Vector2, Vector3};

/// A virtual linear-array probe (see the module documentation for axes and angle conventions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Footprint length along the muscle (z before rotation); 60 mm in §4.3.5.
    pub length_mm: f64,
    /// Footprint width across the muscle (x before rotation); 15 mm in §4.3.5.
    pub width_mm: f64,
    /// `[x, z]` offset of the probe centre from the reference point, mm.
    pub offset_mm: [f64; 2],
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

impl Probe {
    /// The dissertation's probe (60 mm × 15 mm, Clark & Franz 2018), unrotated, at `offset_mm`.
    pub fn clark_franz(offset_mm: [f64; 2]) -> Probe {
        Probe {
            length_mm: 60.0,
            width_mm: 15.0,
            offset_mm,
            roll_deg: 0.0,
            pitch_deg: 0.0,
            yaw_deg: 0.0,
        }
    }

    /// The rotation `R = R_y(yaw) R_x(pitch) R_z(roll)`.
    pub fn rotation(&self) -> Rotation3<f64> {
        let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), self.yaw_deg.to_radians());
        let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), self.pitch_deg.to_radians());
        let roll = Rotation3::from_axis_angle(&Vector3::z_axis(), self.roll_deg.to_radians());
        yaw * pitch * roll
    }

    fn validate(&self) -> Result<(), UltrasoundError> {
        Validate::validate(self, "").map_err(|c| UltrasoundError::InvalidProbe {
            field: c.key,
            expected: c.expected,
        })
    }
}

/// A probe read from a chapter's `inputs.toml` is checked on load: positive finite footprint,
/// finite offsets, angles in [−180°, 180°].
impl Validate for Probe {
    fn validate(&self, prefix: &str) -> Result<(), Check> {
        positive(prefix, "length_mm", self.length_mm)?;
        positive(prefix, "width_mm", self.width_mm)?;
        for (i, value) in self.offset_mm.iter().enumerate() {
            if !value.is_finite() {
                return Err(Check::fail(
                    prefix,
                    &format!("offset_mm[{i}]"),
                    format!("a finite offset in mm, got {value}"),
                ));
            }
        }
        in_range(prefix, "roll_deg", self.roll_deg, -180.0, 180.0)?;
        in_range(prefix, "pitch_deg", self.pitch_deg, -180.0, 180.0)?;
        in_range(prefix, "yaw_deg", self.yaw_deg, -180.0, 180.0)
    }
}

/// The reference point of §4.3.5: the middle of the model's bounding box (mid-width, half of the
/// x range; mid-length, half of the z range; and mid-depth, half of the y range, which sets the
/// depth of the probe's rotation centre). `None` for an empty or non-finite vertex set.
pub fn reference_point(vertices: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    let first = vertices.first()?;
    let (mut lo, mut hi) = (*first, *first);
    for v in vertices {
        if !v.iter().all(|c| c.is_finite()) {
            return None;
        }
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    Some((lo + hi) * 0.5)
}

/// Coordinates of a point in the probe frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeCoords {
    /// Along the probe.
    pub a: f64,
    /// Depth (into the muscle).
    pub d: f64,
    /// Across the probe (dropped in the image).
    pub c: f64,
}

/// A probe placed over a model: its centre, axes and half-extents.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProbeFrame {
    pub centre: Vector3<f64>,
    pub e_a: Vector3<f64>,
    pub e_d: Vector3<f64>,
    pub e_c: Vector3<f64>,
    pub half_length_mm: f64,
    pub half_width_mm: f64,
}

impl ProbeFrame {
    /// Places `probe` relative to `reference` (the model's mid-width, mid-length point).
    pub fn new(probe: &Probe, reference: Vector3<f64>) -> Result<ProbeFrame, UltrasoundError> {
        probe.validate()?;
        if !reference.iter().all(|v| v.is_finite()) {
            return Err(UltrasoundError::InvalidProbe {
                field: "reference".to_string(),
                expected: format!("a finite point, got {reference:?}"),
            });
        }
        let r = probe.rotation();
        Ok(ProbeFrame {
            centre: reference + Vector3::new(probe.offset_mm[0], 0.0, probe.offset_mm[1]),
            e_a: r * Vector3::z(),
            e_d: -(r * Vector3::y()),
            e_c: r * Vector3::x(),
            half_length_mm: 0.5 * probe.length_mm,
            half_width_mm: 0.5 * probe.width_mm,
        })
    }

    /// Probe coordinates of a world point.
    pub fn to_probe(&self, p: &Vector3<f64>) -> ProbeCoords {
        let r = p - self.centre;
        ProbeCoords {
            a: self.e_a.dot(&r),
            d: self.e_d.dot(&r),
            c: self.e_c.dot(&r),
        }
    }

    /// The image-plane point `(a, d)` of a world point.
    pub fn image_point(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let q = self.to_probe(p);
        Vector2::new(q.a, q.d)
    }

    /// The world point with probe coordinates `(a, d, c)`.
    pub fn to_world(&self, q: &ProbeCoords) -> Vector3<f64> {
        self.centre + self.e_a * q.a + self.e_d * q.d + self.e_c * q.c
    }

    /// Whether the point lies in the FOV (boundary included).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let q = self.to_probe(p);
        q.a.abs() <= self.half_length_mm && q.c.abs() <= self.half_width_mm
    }
}
