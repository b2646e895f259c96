//! Meshes of the muscle solids (§3.3.2: the extruded outline of the ex vivo MG with its two
//! 0.5 mm "flow guide" slits; §4.3.2: the lofted MG solid with its aponeurosis layers).
//!
//! The solids are reconstructed as parametric maps `x = M(ξ)` from a box of parameters
//! `ξ = (u, v, w)` to space, so a mesh is a structured grid in parameter space mapped to space
//! ([`grid`]): hexahedra, from which cells are left out to cut slits and holes. Each hexahedron is
//! split into six tetrahedra sharing its main diagonal ([`tet`]), the conforming Kuhn split, and
//! the linear tetrahedra carry the fibre-field solve (`crate::flow`). Boundary faces (outer
//! surface and slit walls) are found and labelled by a rule on their centroid and normal;
//! [`locate`] finds the tetrahedron holding a point.

pub mod grid;
pub mod locate;
pub mod samples;
pub mod tet;
pub mod volume;

pub use grid::{mapped_grid, HexMesh};
pub use locate::{Location, PointLocator, RayExit, BARYCENTRIC_TOLERANCE};
pub use tet::{BoundaryFace, TetMesh, LOCAL_FACES};
