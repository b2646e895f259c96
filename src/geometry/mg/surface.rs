//! Labelled boundary of the MG solid (§4.3.2-4.3.3, §4.3.5): the faces the flow, the FE model and
//! the simulated ultrasound need, classified in parameter space, and STL export.
//!
//! A face of a grid cell is the plane `ξ_axis = c` between two parameter points `q ∓ ε e_axis`;
//! the regions on its two sides decide its label:
//!
//! | side A | side B | label |
//! |---|---|---|
//! | muscle | superficial aponeurosis | `SuperficialInterface` (origin, potential 1) |
//! | muscle | deep aponeurosis | `DeepInterface` (insertion, potential 0) |
//! | solid | none, at `w = 1` | `ProximalEnd` (fixed in the FE, §4.3.3) |
//! | solid | none, at `w = 0` | `DistalEnd` (the MTJ, displaced in the FE) |
//! | solid | none, elsewhere | `Skin` |
//!
//! The muscle's proximal end face and the superficial aponeurosis's form `ProximalEnd`; the
//! muscle's distal end face and the deep aponeurosis's form `DistalEnd`.

use nalgebra::Vector3;

use super::solid::{MgSolid, Region};

/// The label of a boundary or interface face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SurfaceLabel {
    /// Muscle face under the superficial (origin) aponeurosis.
    SuperficialInterface,
    /// Muscle face under the deep (insertion) aponeurosis.
    DeepInterface,
    /// Outer surface of the solid that is neither end.
    Skin,
    /// Proximal end faces (muscle, superficial aponeurosis): fixed.
    ProximalEnd,
    /// Distal end faces (muscle, deep aponeurosis): the MTJ, displaced.
    DistalEnd,
}

impl SurfaceLabel {
    /// A mesh face label: 1 superficial interface, 2 deep interface, 3 skin, 4 proximal end, 5
    /// distal end (0 is left for interior faces).
    pub fn id(self) -> u32 {
        match self {
            SurfaceLabel::SuperficialInterface => 1,
            SurfaceLabel::DeepInterface => 2,
            SurfaceLabel::Skin => 3,
            SurfaceLabel::ProximalEnd => 4,
            SurfaceLabel::DistalEnd => 5,
        }
    }

    /// Every label, in order.
    pub const ALL: [SurfaceLabel; 5] = [
        SurfaceLabel::SuperficialInterface,
        SurfaceLabel::DeepInterface,
        SurfaceLabel::Skin,
        SurfaceLabel::ProximalEnd,
        SurfaceLabel::DistalEnd,
    ];
}

/// One face of a grid cell: the parameter axis it is normal to (0 = u, 1 = v, 2 = w) and whether it
/// is the cell's upper (`plus`) or lower face along that axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellFace {
    pub axis: usize,
    pub plus: bool,
}

impl CellFace {
    /// The six faces of a cell.
    pub const ALL: [CellFace; 6] = [
        CellFace {
            axis: 0,
            plus: false,
        },
        CellFace {
            axis: 0,
            plus: true,
        },
        CellFace {
            axis: 1,
            plus: false,
        },
        CellFace {
            axis: 1,
            plus: true,
        },
        CellFace {
            axis: 2,
            plus: false,
        },
        CellFace {
            axis: 2,
            plus: true,
        },
    ];
}

/// A labelled face of a grid: the cell it belongs to (for an interface, the muscle cell), which
/// face, its four corners as grid node indices and mapped, ordered so that their normal points out
/// of the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledFace {
    pub label: SurfaceLabel,
    /// The region of `cell`.
    pub region: Region,
    pub cell: [usize; 3],
    pub face: CellFace,
    pub nodes: [[usize; 3]; 4],
    pub corners: [Vector3<f64>; 4],
}

impl LabelledFace {
    /// The face split into two triangles along its first diagonal, outward from its cell.
    pub fn triangles(&self) -> [[Vector3<f64>; 3]; 2] {
        let c = &self.corners;
        [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
    }
}

const EPS: f64 = 1e-9;

impl MgSolid {
    /// The label of the face through parameter point `face_centre` normal to parameter `axis`
    /// (`None` for a face inside one region or outside the solid).
    pub fn face_label(&self, face_centre: Vector3<f64>, axis: usize) -> Option<SurfaceLabel> {
        let mut step = Vector3::zeros();
        step[axis] = EPS;
        let below = self.region_of(face_centre - step);
        let above = self.region_of(face_centre + step);
        if below == above {
            return None;
        }
        let pair = if below < above {
            (below, above)
        } else {
            (above, below)
        };
        Some(match pair {
            (Region::Muscle, Region::SuperficialApo) => SurfaceLabel::SuperficialInterface,
            (Region::Muscle, Region::DeepApo) => SurfaceLabel::DeepInterface,
            _ if axis == 2 && face_centre.z >= 1.0 - EPS => SurfaceLabel::ProximalEnd,
            _ if axis == 2 && face_centre.z <= EPS => SurfaceLabel::DistalEnd,
            _ => SurfaceLabel::Skin,
        })
    }

    /// The label of face `face` of grid cell `cell` (see [`MgSolid::face_label`]).
    pub fn cell_face_label(
        &self,
        grid: &[Vec<f64>; 3],
        cell: [usize; 3],
        face: CellFace,
    ) -> Option<SurfaceLabel> {
        self.face_label(face_centre(grid, cell, face), face.axis)
    }

    /// Every labelled face of the kept cells of `grid`, each once (an interface from its muscle
    /// cell), in grid order (cells `k`, `j`, `i`, then faces as [`CellFace::ALL`]).
    pub fn labelled_faces(&self, grid: &[Vec<f64>; 3]) -> Vec<LabelledFace> {
        let [u, v, w] = grid;
        let mut out = Vec::new();
        for k in 0..w.len() - 1 {
            for j in 0..v.len() - 1 {
                for i in 0..u.len() - 1 {
                    let cell = [i, j, k];
                    let centre = Vector3::new(
                        0.5 * (u[i] + u[i + 1]),
                        0.5 * (v[j] + v[j + 1]),
                        0.5 * (w[k] + w[k + 1]),
                    );
                    let region = self.region_of(centre);
                    if region == Region::None {
                        continue;
                    }
                    for face in CellFace::ALL {
                        let Some(label) = self.cell_face_label(grid, cell, face) else {
                            continue;
                        };
                        let interface = matches!(
                            label,
                            SurfaceLabel::SuperficialInterface | SurfaceLabel::DeepInterface
                        );
                        if interface && region != Region::Muscle {
                            continue;
                        }
                        let nodes = face_nodes(cell, face);
                        let corners =
                            nodes.map(|[a, b, c]| self.map(Vector3::new(u[a], v[b], w[c])));
                        out.push(LabelledFace {
                            label,
                            region,
                            cell,
                            face,
                            nodes,
                            corners,
                        });
                    }
                }
            }
        }
        out
    }

    /// The distinct mapped grid nodes on faces labelled `label` (sorted by grid index `k, j, i`):
    /// for example the muscle surface points facing an aponeurosis, which the ultrasound fits its
    /// aponeurosis lines through.
    pub fn labelled_points(&self, grid: &[Vec<f64>; 3], label: SurfaceLabel) -> Vec<Vector3<f64>> {
        let faces = self.labelled_faces(grid);
        distinct_face_nodes(faces.iter().filter(|f| f.label == label))
            .into_iter()
            .map(|key| self.grid_point(grid, key))
            .collect()
    }

    /// The mapped grid node with key `[k, j, i]` (see [`distinct_face_nodes`]).
    pub fn grid_point(&self, grid: &[Vec<f64>; 3], [k, j, i]: [usize; 3]) -> Vector3<f64> {
        self.map(Vector3::new(grid[0][i], grid[1][j], grid[2][k]))
    }
}

/// The distinct grid nodes of `faces` as keys `[k, j, i]`, sorted (grid order).
pub fn distinct_face_nodes<'a>(
    faces: impl IntoIterator<Item = &'a LabelledFace>,
) -> Vec<[usize; 3]> {
    let mut keys: Vec<[usize; 3]> = faces
        .into_iter()
        .flat_map(|f| f.nodes)
        .map(|[i, j, k]| [k, j, i])
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// The parameter point at the centre of a cell face.
pub fn face_centre(grid: &[Vec<f64>; 3], cell: [usize; 3], face: CellFace) -> Vector3<f64> {
    let mut p = Vector3::zeros();
    for axis in 0..3 {
        let (lo, hi) = (grid[axis][cell[axis]], grid[axis][cell[axis] + 1]);
        p[axis] = if axis == face.axis {
            if face.plus {
                hi
            } else {
                lo
            }
        } else {
            0.5 * (lo + hi)
        };
    }
    p
}

/// The grid node indices of a cell face, ordered so that their normal points out of the cell
/// (for an orientation-preserving map).
pub fn face_nodes(cell: [usize; 3], face: CellFace) -> [[usize; 3]; 4] {
    let (a, b) = ((face.axis + 1) % 3, (face.axis + 2) % 3);
    let node = |da: usize, db: usize| {
        let mut n = cell;
        n[face.axis] += usize::from(face.plus);
        n[a] += da;
        n[b] += db;
        n
    };
    // (a, b) in counter-clockwise order seen from +axis gives the normal +e_axis.
    if face.plus {
        [node(0, 0), node(1, 0), node(1, 1), node(0, 1)]
    } else {
        [node(0, 0), node(0, 1), node(1, 1), node(1, 0)]
    }
}

pub use crate::formats::stl::{write_stl_ascii, write_stl_binary};
