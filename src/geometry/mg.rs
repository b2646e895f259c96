//! The reconstructed MRI-style medial gastrocnemius of chapter 4 (§4.3.2-4.3.3, Table 4.2 A): a
//! parametric solid of muscle and two aponeuroses, since the MR images are not available.
//!
//! - [`params`]: the typed, validated inputs (`[geometry]` of the chapter's `inputs.toml`);
//! - [`solid`]: the map of the parameter box `(u, v, w)` to space, the regions and the grid;
//! - [`measure`]: the dimensions of Table 4.2 A measured from the map (extents, volumes by two
//!   methods);
//! - [`surface`]: the labelled boundary faces (muscle-aponeurosis interfaces, skin, the fixed
//!   proximal ends, the displaced distal ends = MTJ) and STL export;
//! - [`meshing`]: the hexahedral mesh (`crate::mesh::mapped_grid`) and its labelled tetrahedral
//!   split.
//!
//! Use:
//!
//! ```text
//! let solid = MgSolid::new(&params)?;                  // params: the chapter's [geometry]
//! let table = solid.dimensions();                      // Table 4.2 A, measured
//! let res = Resolution { cell_mm: 3.0, thickness_cells: 8, aponeurosis_cells: 1 };
//! let [u, v, w] = solid.grid(res);                     // aponeurosis edges on grid lines
//! let hex = mapped_grid(&u, &v, &w, |p| solid.map(p), |_, c| solid.keep(c),
//!                       |_, c| solid.region_of(c).id());
//! let mesh = solid.mesh(res, &[Region::Muscle]);       // or all three regions
//! let tets = mesh.labelled_tets(&solid);               // boundary faces: SurfaceLabel::id()
//! ```
//!
//! Axes: x mediolateral (+ lateral), y anteroposterior (+ posterior = superficial, where the probe
//! sits), z proximodistal (+ proximal); the muscle's mid-width, mid-length point is at `x = z = 0`,
//! and `y = 0` separates the posterior share `β` of the mid-width thickness from the anterior one.

pub mod measure;
pub mod meshing;
pub mod params;
pub mod sampling;
pub mod solid;
pub mod surface;

pub use measure::{Dimensions, PartDimensions};
pub use meshing::{HexFace, MgMesh};
pub use params::{AponeurosisParams, MgParams};
pub use sampling::SurfaceSampling;
pub use solid::{Face, MgError, MgSolid, ParamBox, Region, Resolution, APO_DEPTH};
pub use surface::{CellFace, LabelledFace, SurfaceLabel};
