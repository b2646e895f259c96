//! The fibre direction field `d = −∇φ/|∇φ|` of a solved potential (§3.3.3, §4.3.2: fibres run
//! down the potential, from origin, φ = 1, to insertion, φ = 0), made continuous for streamlines.
//!
//! P1 gradients are constant per tetrahedron ([`FibreField::element_directions`], the per-element
//! fibre map that finite-element models use). For tractography they are recovered at the nodes as
//! the volume-weighted mean of the gradients of the tetrahedra around each node,
//! `gₙ = Σₑ Vₑ ∇φₑ / Σₑ Vₑ`, normalised `dₙ = −gₙ/|gₙ|`, and interpolated linearly inside each
//! tetrahedron with its barycentric coordinates, `d(x) = N(Σᵢ λᵢ(x) dᵢ)` with `N` the
//! normalisation. Nodes on either side of a slit belong to different tetrahedra, so the recovered
//! field does not leak through flow guides. The potential itself is interpolated linearly.
//!
//! A flow ([`FibreField::from_flow`], the Stokes formulation) brings its own nodal velocities;
//! its directions are made tangent to the walls in the same way, and its pressure plays the
//! potential's part.
//!
//! Then ([`FibreField::new`], [`FibreField::with_walls`]) the recovered directions at nodes on
//! zero-flux faces (the slip walls and the slit walls) are made tangent to those faces, as the slip condition `u·n = 0` demands of the continuous flow:
//! the area-weighted wall normals at the node are orthonormalised (a normal joins the basis when
//! more than 0.3 of it lies outside the span of those before, so a smoothly curved wall counts as
//! one plane and an edge between two walls as two), and their components are removed,
//! `dₙ ← N(dₙ − Σ_b (dₙ·b) b)`; where less than 0.2 of `dₙ` is left the node is a corner that the
//! flow turns around (the direction is singular there) and `dₙ = 0`. Then a streamline can approach a wall but not cross it between
//! nodes; P1 nodal averages otherwise keep an O(h) normal component there, and a streamline that
//! runs along a wall may run into it. (On the pennate block of `crate::mesh::samples`, 12 × 3 × 40
//! cells, no tract seeded at mid-thickness reached the origin without this, every one with it.)
//! [`FibreField::new`] finds the zero-flux faces itself: a label all of whose face nodes carry the
//! same potential is an equipotential (a Dirichlet surface, where −∇φ is normal to the face and
//! must stay so); every other boundary face is a wall. [`FibreField::with_walls`] takes the
//! Dirichlet labels instead; [`FibreField::without_walls`] keeps the plain recovered field (for a
//! prescribed potential whose boundary is not zero-flux).

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::laplace::element_gradients;
use crate::mesh::{Location, PointLocator, RayExit, TetMesh};

/// The face labels all of whose nodes carry one and the same potential value, in increasing
/// order. Nodes outside `phi` are ignored (the caller checks the length).
fn equipotential_labels(mesh: &TetMesh, phi: &[f64]) -> Vec<u32> {
    let mut value: BTreeMap<u32, Option<u64>> = BTreeMap::new();
    for face in &mesh.faces {
        for &n in &face.nodes {
            let Some(&p) = phi.get(n) else { continue };
            let bits = p.to_bits();
            value
                .entry(face.label)
                .and_modify(|v| {
                    if *v != Some(bits) {
                        *v = None;
                    }
                })
                .or_insert(Some(bits));
        }
    }
    value
        .into_iter()
        .filter(|(_, v)| v.is_some())
        .map(|(label, _)| label)
        .collect()
}

/// Below this tangential remainder of a unit nodal direction a wall node is a corner.
const CORNER_REMAINDER: f64 = 0.2;

/// Removes from each nodal direction its components along the wall normals at the node.
fn make_tangent_to_walls(
    mesh: &TetMesh,
    dirichlet_labels: &[u32],
    directions: &mut [Vector3<f64>],
) {
    // Area-weighted normals (doubled area vectors) of the wall faces at each node, in face order.
    let mut normals: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); mesh.nodes.len()];
    for face in mesh
        .faces
        .iter()
        .filter(|f| !dirichlet_labels.contains(&f.label))
    {
        let [a, b, c] = face.nodes.map(|n| mesh.nodes[n]);
        let area_vector = (b - a).cross(&(c - a));
        for &n in &face.nodes {
            normals[n].push(area_vector);
        }
    }
    for (n, wall) in normals.iter().enumerate() {
        let Some(mean) = wall.iter().sum::<Vector3<f64>>().try_normalize(0.0) else {
            continue;
        };
        let mut basis = vec![mean];
        for normal in wall.iter().filter_map(|v| v.try_normalize(0.0)) {
            if basis.len() == 3 {
                break;
            }
            let rest = basis.iter().fold(normal, |r, b| r - r.dot(b) * b);
            if rest.norm() > 0.3 {
                basis.push(rest.normalize());
            }
        }
        let d = basis.iter().fold(directions[n], |d, b| d - d.dot(b) * b);
        // Little left: a corner the flow turns around (singular there); its direction is left zero.
        directions[n] = if d.norm() >= CORNER_REMAINDER {
            d.normalize()
        } else {
            Vector3::zeros()
        };
    }
}

/// A continuous unit fibre field over a tetrahedral mesh (see the module documentation).
#[derive(Debug, Clone)]
pub struct FibreField {
    mesh: TetMesh,
    locator: PointLocator,
    phi: Vec<f64>,
    element_directions: Vec<Vector3<f64>>,
    node_directions: Vec<Vector3<f64>>,
}

impl FibreField {
    /// The field of potential `phi` (one value per node of `mesh`) on `mesh`, which it clones.
    ///
    /// # Panics
    /// If `phi.len() != mesh.nodes.len()` (a programming error: `phi` comes from
    /// [`super::solve_laplace`] on the same mesh).
    /// The recovered directions are made tangent to every boundary face whose label is not an
    /// equipotential of `phi` (see the module documentation).
    pub fn new(mesh: &TetMesh, phi: &[f64]) -> FibreField {
        let equipotentials = equipotential_labels(mesh, phi);
        Self::build(mesh, phi, Some(&equipotentials))
    }

    /// The plain recovered field, with no wall tangency.
    ///
    /// # Panics
    /// As [`FibreField::new`].
    pub fn without_walls(mesh: &TetMesh, phi: &[f64]) -> FibreField {
        Self::build(mesh, phi, None)
    }

    /// As [`FibreField::new`], with the nodal directions made tangent to every boundary face whose
    /// label is not in `dirichlet_labels` (see the module documentation).
    ///
    /// # Panics
    /// As [`FibreField::new`].
    pub fn with_walls(mesh: &TetMesh, phi: &[f64], dirichlet_labels: &[u32]) -> FibreField {
        Self::build(mesh, phi, Some(dirichlet_labels))
    }

    /// The field of a flow: unit `element_velocity` per tetrahedron and unit `node_velocity` at
    /// the nodes (the flow's own nodal values, not recovered), made tangent to every boundary face
    /// whose label is not in `openings`; `pressure` (per node, falling along the flow) serves as
    /// the potential that tracts measure their progress by.
    ///
    /// # Panics
    /// If the three slices do not have one value per tetrahedron / node of `mesh`.
    pub fn from_flow(
        mesh: &TetMesh,
        element_velocity: &[Vector3<f64>],
        node_velocity: &[Vector3<f64>],
        pressure: &[f64],
        openings: &[u32],
    ) -> FibreField {
        assert_eq!(
            element_velocity.len(),
            mesh.tets.len(),
            "one velocity per tet"
        );
        assert_eq!(
            node_velocity.len(),
            mesh.nodes.len(),
            "one velocity per node"
        );
        assert_eq!(pressure.len(), mesh.nodes.len(), "one pressure per node");
        let unit = |v: &Vector3<f64>| v.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
        let mut node_directions: Vec<Vector3<f64>> = node_velocity.iter().map(unit).collect();
        make_tangent_to_walls(mesh, openings, &mut node_directions);
        FibreField {
            mesh: mesh.clone(),
            locator: PointLocator::new(mesh),
            phi: pressure.to_vec(),
            element_directions: element_velocity.iter().map(unit).collect(),
            node_directions,
        }
    }

    /// A field given by its parts (read back from a file that [`crate::formats::vtu`] wrote):
    /// unit directions per tetrahedron and per node, as they are, and the potential that tracts
    /// measure their progress by.
    ///
    /// # Panics
    /// If the slices do not have one value per tetrahedron / node of `mesh`.
    pub fn from_parts(
        mesh: &TetMesh,
        phi: &[f64],
        element_directions: &[Vector3<f64>],
        node_directions: &[Vector3<f64>],
    ) -> FibreField {
        assert_eq!(
            element_directions.len(),
            mesh.tets.len(),
            "one direction per tet"
        );
        assert_eq!(
            node_directions.len(),
            mesh.nodes.len(),
            "one direction per node"
        );
        assert_eq!(phi.len(), mesh.nodes.len(), "one potential per node");
        FibreField {
            mesh: mesh.clone(),
            locator: PointLocator::new(mesh),
            phi: phi.to_vec(),
            element_directions: element_directions.to_vec(),
            node_directions: node_directions.to_vec(),
        }
    }

    fn build(mesh: &TetMesh, phi: &[f64], dirichlet_labels: Option<&[u32]>) -> FibreField {
        assert_eq!(
            phi.len(),
            mesh.nodes.len(),
            "one potential value per mesh node expected"
        );
        let gradients = element_gradients(mesh, phi);
        let element_directions = gradients
            .iter()
            .map(|g| (-g).try_normalize(0.0).unwrap_or_else(Vector3::zeros))
            .collect();
        let mut sum = vec![Vector3::zeros(); mesh.nodes.len()];
        for (t, tet) in mesh.tets.iter().enumerate() {
            let weighted = mesh.tet_volume(t).abs() * gradients[t];
            for &n in tet {
                sum[n] += weighted;
            }
        }
        let mut node_directions: Vec<Vector3<f64>> = sum
            .iter()
            .map(|g| (-g).try_normalize(0.0).unwrap_or_else(Vector3::zeros))
            .collect();
        if let Some(labels) = dirichlet_labels {
            make_tangent_to_walls(mesh, labels, &mut node_directions);
        }
        FibreField {
            mesh: mesh.clone(),
            locator: PointLocator::new(mesh),
            phi: phi.to_vec(),
            element_directions,
            node_directions,
        }
    }

    /// Per-tetrahedron unit −∇φ (zero where ∇φ = 0).
    pub fn element_directions(&self) -> &[Vector3<f64>] {
        &self.element_directions
    }

    /// Recovered unit directions at the nodes.
    pub fn node_directions(&self) -> &[Vector3<f64>] {
        &self.node_directions
    }

    /// The mesh the field lives on.
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// Nodal potential values.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// The tetrahedron holding `p` and its barycentric coordinates.
    pub fn locate(&self, p: Vector3<f64>) -> Option<Location> {
        self.locator.locate(p)
    }

    /// As [`FibreField::locate`], walking from tetrahedron `hint` first (faster for nearby points).
    pub fn locate_from(&self, hint: usize, p: Vector3<f64>) -> Option<Location> {
        self.locator.locate_from(hint, p)
    }

    /// The first boundary face met along a ray from `start` in tetrahedron `tet`.
    pub fn ray_exit(
        &self,
        tet: usize,
        start: Vector3<f64>,
        direction: Vector3<f64>,
    ) -> Option<RayExit> {
        self.locator.ray_exit(tet, start, direction)
    }

    /// The boundary face carrying `label` that `p` lies on (within 1e-9 mm of its plane), for
    /// example the face where a tract ended.
    pub fn boundary_face_at(&self, p: Vector3<f64>, label: u32) -> Option<usize> {
        self.locator
            .boundary_face_at(&p, 1e-9, |f| self.mesh.faces[f].label == label)
    }

    /// The outward unit normal of the face carrying `label` at `p` (for pennation angles at the
    /// ends of tracts: the angle to the surface is `asin |t·n|` for a unit tangent `t`).
    pub fn surface_normal_at(&self, p: Vector3<f64>, label: u32) -> Option<Vector3<f64>> {
        self.boundary_face_at(p, label)
            .map(|f| self.mesh.face_normal(f))
    }

    /// The unit fibre direction at a located point (`None` where the interpolant vanishes).
    pub fn direction_in(&self, location: &Location) -> Option<Vector3<f64>> {
        let tet = &self.mesh.tets[location.tet];
        let d: Vector3<f64> = (0..4)
            .map(|i| location.barycentric[i] * self.node_directions[tet[i]])
            .sum();
        d.try_normalize(0.0)
    }

    /// The potential at a located point.
    pub fn potential_in(&self, location: &Location) -> f64 {
        let tet = &self.mesh.tets[location.tet];
        (0..4)
            .map(|i| location.barycentric[i] * self.phi[tet[i]])
            .sum()
    }

    /// The unit fibre direction at `p` (`None` outside the mesh or where the field vanishes).
    pub fn direction_at(&self, p: Vector3<f64>) -> Option<Vector3<f64>> {
        self.locate(p).and_then(|l| self.direction_in(&l))
    }

    /// The interpolated potential at `p` (`None` outside the mesh).
    pub fn potential_at(&self, p: Vector3<f64>) -> Option<f64> {
        self.locate(p).map(|l| self.potential_in(&l))
    }
}
