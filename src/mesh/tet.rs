//! Linear tetrahedral meshes with region labels and labelled, outward-oriented boundary faces
//! (the meshes of the fibre-field solve, §3.3.3 and §4.3.2).
//!
//! A tetrahedron `[a, b, c, d]` is positively oriented when
//! `V = det[b − a, c − a, d − a] / 6 > 0`. The face opposite local vertex `i` is
//! [`LOCAL_FACES`]`[i]`, ordered so that its normal `(p₁ − p₀) × (p₂ − p₀)` points away from
//! vertex `i` (outward). A face that belongs to one tetrahedron only is a boundary face: the
//! outer surface and the walls of slits ("flow guides"). Faces are matched by sorting their
//! node triples, so the face list is in a fixed order (by tetrahedron, then local face).
//!
//! Quality is the mean-ratio measure `q = 12 (3|V|)^{2/3} / Σ ℓ²` over the six edges, signed by
//! `V`: 1 for the regular tetrahedron, → 0 for slivers, ≤ 0 for inverted or flat elements.

use nalgebra::Vector3;

/// Local vertex triples of the four faces, face `i` opposite vertex `i`, outward for a positively
/// oriented tetrahedron.
pub const LOCAL_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A boundary face: its nodes (outward orientation), the tetrahedron it bounds, and its label
/// (0 = unlabelled).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundaryFace {
    pub nodes: [usize; 3],
    pub tet: usize,
    pub label: u32,
}

/// A tetrahedral mesh with a region label per tetrahedron and every boundary face.
#[derive(Debug, Clone, PartialEq)]
pub struct TetMesh {
    pub nodes: Vec<Vector3<f64>>,
    pub tets: Vec<[usize; 4]>,
    pub region: Vec<u32>,
    pub faces: Vec<BoundaryFace>,
}

/// Signed volume of the tetrahedron `(a, b, c, d)`.
pub fn signed_tet_volume(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
    d: &Vector3<f64>,
) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a)) / 6.0
}

/// Twice the area vector of triangle `(a, b, c)`: `(b − a) × (c − a)`.
fn doubled_area_vector(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> Vector3<f64> {
    (b - a).cross(&(c - a))
}

/// The faces shared by two tetrahedra, as `((t1, f1), (t2, f2))` pairs, and the faces of one
/// tetrahedron only, as `(t, f)`; both in order of the sorted node triples.
type FacePairs = (Vec<((usize, usize), (usize, usize))>, Vec<(usize, usize)>);

fn match_faces(tets: &[[usize; 4]]) -> FacePairs {
    let mut keys: Vec<([usize; 3], usize, usize)> = Vec::with_capacity(4 * tets.len());
    for (t, tet) in tets.iter().enumerate() {
        for (f, local) in LOCAL_FACES.iter().enumerate() {
            let mut key = local.map(|n| tet[n]);
            key.sort_unstable();
            keys.push((key, t, f));
        }
    }
    keys.sort_unstable();
    let mut shared = Vec::new();
    let mut single = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        if j - i == 2 {
            shared.push(((keys[i].1, keys[i].2), (keys[i + 1].1, keys[i + 1].2)));
        } else {
            // A face of one tetrahedron (or of more than two: a non-manifold mesh, treated as
            // boundary on every side so that nothing is silently glued).
            single.extend(keys[i..j].iter().map(|&(_, t, f)| (t, f)));
        }
        i = j;
    }
    single.sort_unstable();
    (shared, single)
}

impl TetMesh {
    /// Builds a mesh from nodes, tetrahedra and their regions, finding every boundary face
    /// (unlabelled).
    pub fn new(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>, region: Vec<u32>) -> TetMesh {
        let (_, single) = match_faces(&tets);
        let faces = single
            .into_iter()
            .map(|(t, f)| BoundaryFace {
                nodes: LOCAL_FACES[f].map(|n| tets[t][n]),
                tet: t,
                label: 0,
            })
            .collect();
        TetMesh {
            nodes,
            tets,
            region,
            faces,
        }
    }

    /// Connected parts of the node graph (tetrahedra sharing a node are connected): one id per
    /// node, numbered in the order parts are first met in node order, and the number of parts;
    /// nodes of no tetrahedron get `usize::MAX`. Slits cut as removed cells (flow guides) split
    /// the mesh into parts.
    pub fn node_parts(&self) -> (Vec<usize>, usize) {
        let n = self.nodes.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut a: usize) -> usize {
            while parent[a] != a {
                parent[a] = parent[parent[a]];
                a = parent[a];
            }
            a
        }
        let mut used = vec![false; n];
        for tet in &self.tets {
            for &a in tet {
                used[a] = true;
            }
            for &a in &tet[1..] {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, tet[0]));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut id_of_root = vec![usize::MAX; n];
        let mut ids = vec![usize::MAX; n];
        let mut count = 0;
        for a in 0..n {
            if !used[a] {
                continue;
            }
            let r = root(&mut parent, a);
            if id_of_root[r] == usize::MAX {
                id_of_root[r] = count;
                count += 1;
            }
            ids[a] = id_of_root[r];
        }
        (ids, count)
    }

    /// Signed volume of tetrahedron `t`.
    pub fn tet_volume(&self, t: usize) -> f64 {
        let [a, b, c, d] = self.tets[t].map(|n| &self.nodes[n]);
        signed_tet_volume(a, b, c, d)
    }

    /// Total volume (sequential sum in tetrahedron order).
    pub fn volume(&self) -> f64 {
        (0..self.tets.len()).map(|t| self.tet_volume(t)).sum()
    }

    /// Volume of the tetrahedra with region `region`.
    pub fn region_volume(&self, region: u32) -> f64 {
        (0..self.tets.len())
            .filter(|&t| self.region[t] == region)
            .map(|t| self.tet_volume(t))
            .sum()
    }

    /// Centroid of boundary face `f`.
    pub fn face_centroid(&self, f: usize) -> Vector3<f64> {
        let [a, b, c] = self.faces[f].nodes.map(|n| self.nodes[n]);
        (a + b + c) / 3.0
    }

    /// Outward unit normal of boundary face `f` (zero for a degenerate face).
    pub fn face_normal(&self, f: usize) -> Vector3<f64> {
        let [a, b, c] = self.faces[f].nodes.map(|n| &self.nodes[n]);
        doubled_area_vector(a, b, c)
            .try_normalize(0.0)
            .unwrap_or_else(Vector3::zeros)
    }

    /// Area of boundary face `f`.
    pub fn face_area(&self, f: usize) -> f64 {
        let [a, b, c] = self.faces[f].nodes.map(|n| &self.nodes[n]);
        0.5 * doubled_area_vector(a, b, c).norm()
    }

    /// Label every boundary face by a rule on its centroid and outward unit normal.
    pub fn label_faces(&mut self, rule: impl Fn(Vector3<f64>, Vector3<f64>) -> u32) {
        for f in 0..self.faces.len() {
            let label = rule(self.face_centroid(f), self.face_normal(f));
            self.faces[f].label = label;
        }
    }

    /// Total area of the boundary faces carrying `label`.
    pub fn surface_area(&self, label: u32) -> f64 {
        (0..self.faces.len())
            .filter(|&f| self.faces[f].label == label)
            .map(|f| self.face_area(f))
            .sum()
    }

    /// The neighbour of each tetrahedron across the face opposite each local vertex (`None` on
    /// the boundary).
    pub fn neighbours(&self) -> Vec<[Option<usize>; 4]> {
        let (shared, _) = match_faces(&self.tets);
        let mut table = vec![[None; 4]; self.tets.len()];
        for ((t1, f1), (t2, f2)) in shared {
            table[t1][f1] = Some(t2);
            table[t2][f2] = Some(t1);
        }
        table
    }

    /// For each tetrahedron and local face, the index into [`TetMesh::faces`] of the boundary face
    /// there (`None` for interior faces).
    pub fn boundary_face_table(&self) -> Vec<[Option<usize>; 4]> {
        let mut table = vec![[None; 4]; self.tets.len()];
        for (i, face) in self.faces.iter().enumerate() {
            let tet = &self.tets[face.tet];
            if let Some(opposite) = (0..4).find(|&v| !face.nodes.contains(&tet[v])) {
                table[face.tet][opposite] = Some(i);
            }
        }
        table
    }

    /// The sub-mesh of the tetrahedra whose region satisfies `keep` (for example the muscle
    /// without its aponeurosis layers, §4.3.2), with its nodes renumbered in their old order.
    /// Boundary faces of this mesh that survive keep their labels; faces that become boundary
    /// (the interfaces with the removed regions) are labelled 0. Also returns, for each new
    /// tetrahedron and node, its index in this mesh.
    pub fn extract(&self, keep: impl Fn(u32) -> bool) -> (TetMesh, Vec<usize>, Vec<usize>) {
        let old_tets: Vec<usize> = (0..self.tets.len())
            .filter(|&t| keep(self.region[t]))
            .collect();
        let mut used = vec![false; self.nodes.len()];
        for &t in &old_tets {
            for &n in &self.tets[t] {
                used[n] = true;
            }
        }
        let old_nodes: Vec<usize> = (0..self.nodes.len()).filter(|&n| used[n]).collect();
        let mut new_index = vec![usize::MAX; self.nodes.len()];
        for (new, &old) in old_nodes.iter().enumerate() {
            new_index[old] = new;
        }
        let nodes = old_nodes.iter().map(|&n| self.nodes[n]).collect();
        let tets = old_tets
            .iter()
            .map(|&t| self.tets[t].map(|n| new_index[n]))
            .collect();
        let region = old_tets.iter().map(|&t| self.region[t]).collect();
        let mut sub = TetMesh::new(nodes, tets, region);
        // Old labels by (old tetrahedron, sorted old node triple).
        let mut old_labels: Vec<((usize, [usize; 3]), u32)> = self
            .faces
            .iter()
            .map(|f| {
                let mut key = f.nodes;
                key.sort_unstable();
                ((f.tet, key), f.label)
            })
            .collect();
        old_labels.sort_unstable();
        for face in &mut sub.faces {
            let mut key = face.nodes.map(|n| old_nodes[n]);
            key.sort_unstable();
            let probe = (old_tets[face.tet], key);
            if let Ok(i) = old_labels.binary_search_by(|(k, _)| k.cmp(&probe)) {
                face.label = old_labels[i].1;
            }
        }
        (sub, old_tets, old_nodes)
    }

    /// Centroids of the boundary faces carrying `label`, in face order (seed points on a surface
    /// that lie exactly on the mesh).
    pub fn face_centroids(&self, label: u32) -> Vec<Vector3<f64>> {
        (0..self.faces.len())
            .filter(|&f| self.faces[f].label == label)
            .map(|f| self.face_centroid(f))
            .collect()
    }

    /// Axis-aligned bounding box `(min, max)` of the nodes (zeros for an empty mesh).
    pub fn bbox(&self) -> (Vector3<f64>, Vector3<f64>) {
        let Some(first) = self.nodes.first() else {
            return (Vector3::zeros(), Vector3::zeros());
        };
        self.nodes
            .iter()
            .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
    }

    /// Mean-ratio quality of tetrahedron `t` (see the module documentation).
    pub fn tet_quality(&self, t: usize) -> f64 {
        let p = self.tets[t].map(|n| self.nodes[n]);
        let edge_sq: f64 = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
            .iter()
            .map(|&(i, j)| (p[i] - p[j]).norm_squared())
            .sum();
        if edge_sq == 0.0 {
            return 0.0;
        }
        let v = self.tet_volume(t);
        v.signum() * 12.0 * (3.0 * v.abs()).powf(2.0 / 3.0) / edge_sq
    }

    /// The smallest tetrahedron quality (1 regular, ≤ 0 inverted); `f64::INFINITY` when empty.
    pub fn min_quality(&self) -> f64 {
        (0..self.tets.len())
            .map(|t| self.tet_quality(t))
            .fold(f64::INFINITY, f64::min)
    }
}
