//! Gmsh's `.msh` format, version 4.1, ASCII (the Gmsh reference manual, "MSH file format"): the
//! `$MeshFormat`, `$PhysicalNames`, `$Entities`, `$Nodes` and `$Elements` sections; other sections
//! are skipped. Physical groups name what the commands use: a physical volume is a region, a
//! physical surface a named surface. Volume elements are 4-node tetrahedra (type 4) and 8-node
//! hexahedra (type 5); surface elements 3-node triangles (type 2) and 4-node quadrangles (type 3);
//! points and lines are ignored. A volume entity without a physical group is region
//! `volume N`; a surface entity without one is surface `surface N`.
//!
//! The writer writes the same subset: one entity per region and per named surface, each with one
//! physical group, so a mesh read, written and read again is the same mesh.

use super::{Cell, FormatError, VolumeMesh};
use crate::fem::model::ElementKind;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The tokens of the file with their line numbers.
struct Tokens<'a> {
    file: &'a str,
    items: Vec<(&'a str, usize)>,
    at: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, file: &'a str) -> Tokens<'a> {
        let mut items = Vec::new();
        for (i, line) in text.lines().enumerate() {
            // A quoted physical name is one token (it may hold spaces).
            let mut rest = line.trim_start();
            while !rest.is_empty() {
                if let Some(after) = rest.strip_prefix('"') {
                    let end = after.find('"').map_or(after.len(), |e| e + 1);
                    let (tok, r) = rest.split_at((end + 1).min(rest.len()));
                    items.push((tok, i + 1));
                    rest = r.trim_start();
                } else {
                    let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
                    items.push((&rest[..end], i + 1));
                    rest = rest[end..].trim_start();
                }
            }
        }
        Tokens { file, items, at: 0 }
    }

    fn line(&self) -> usize {
        self.items
            .get(self.at.min(self.items.len().saturating_sub(1)))
            .map_or(0, |t| t.1)
    }

    fn err<T>(&self, message: impl Into<String>) -> Result<T, FormatError> {
        Err(FormatError::syntax(self.file, self.line(), message))
    }

    fn next(&mut self, what: &str) -> Result<&'a str, FormatError> {
        match self.items.get(self.at) {
            Some(&(t, _)) => {
                self.at += 1;
                Ok(t)
            }
            None => self.err(format!("the file ends where {what} was expected")),
        }
    }

    fn int(&mut self, what: &str) -> Result<i64, FormatError> {
        let t = self.next(what)?;
        t.parse().or_else(|_| {
            self.at -= 1;
            self.err(format!(
                "'{}' is not an integer, expected {what}",
                crate::quote::clip(t)
            ))
        })
    }

    fn count(&mut self, what: &str) -> Result<usize, FormatError> {
        let v = self.int(what)?;
        usize::try_from(v).or_else(|_| {
            self.at -= 1;
            self.err(format!("{v} is negative, expected {what} (a count)"))
        })
    }

    fn real(&mut self, what: &str) -> Result<f64, FormatError> {
        let t = self.next(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => {
                self.at -= 1;
                self.err(format!(
                    "'{}' is not a finite number, expected {what}",
                    crate::quote::clip(t)
                ))
            }
        }
    }

    fn expect(&mut self, word: &str) -> Result<(), FormatError> {
        let t = self.next(word)?;
        if t == word {
            Ok(())
        } else {
            self.at -= 1;
            self.err(format!(
                "'{}' found, expected {word}",
                crate::quote::clip(t)
            ))
        }
    }
}

/// The nodes per element of the Gmsh element types read here (`None`: not supported).
fn element_nodes(kind: i64) -> Option<(usize, usize)> {
    // (dimension, nodes)
    match kind {
        15 => Some((0, 1)),
        1 => Some((1, 2)),
        2 => Some((2, 3)),
        3 => Some((2, 4)),
        4 => Some((3, 4)),
        5 => Some((3, 8)),
        _ => None,
    }
}

/// Parses a Gmsh 4.1 ASCII mesh.
pub fn parse(text: &str, file: &str) -> Result<VolumeMesh, FormatError> {
    let mut t = Tokens::new(text, file);
    let mut names: BTreeMap<(i64, i64), String> = BTreeMap::new();
    // (dim, entity tag) → its physical tags
    let mut physicals: BTreeMap<(i64, i64), Vec<i64>> = BTreeMap::new();
    let mut node_index: BTreeMap<i64, usize> = BTreeMap::new();
    let mut mesh = VolumeMesh::default();
    let mut seen_format = false;
    let mut seen_elements = false;
    while t.at < t.items.len() {
        let section = t.next("a section")?;
        match section {
            "$MeshFormat" => {
                let version = t.next("the version")?;
                if version != "4.1" {
                    t.at -= 1;
                    return t.err(format!(
                        "version {} found, expected 4.1 (Gmsh: File > Export > Gmsh MSH, Version 4 ASCII)",
                        crate::quote::clip(version)
                    ));
                }
                if t.int("the file type")? != 0 {
                    t.at -= 1;
                    return t.err(
                        "a binary .msh, expected ASCII (Gmsh: File > Export, untick 'Save all elements'/'binary')",
                    );
                }
                t.int("the data size")?;
                t.expect("$EndMeshFormat")?;
                seen_format = true;
            }
            "$PhysicalNames" => {
                let n = t.count("the number of physical names")?;
                for _ in 0..n {
                    let dim = t.int("a physical dimension")?;
                    let tag = t.int("a physical tag")?;
                    let name = t.next("a quoted physical name")?;
                    let Some(inner) = name.strip_prefix('"').and_then(|s| s.strip_suffix('"'))
                    else {
                        t.at -= 1;
                        return t.err("expected a quoted physical name");
                    };
                    names.insert((dim, tag), inner.to_string());
                }
                t.expect("$EndPhysicalNames")?;
            }
            "$Entities" => {
                let counts = [
                    t.count("the number of points")?,
                    t.count("the number of curves")?,
                    t.count("the number of surfaces")?,
                    t.count("the number of volumes")?,
                ];
                for (dim, &n) in counts.iter().enumerate() {
                    for _ in 0..n {
                        let tag = t.int("an entity tag")?;
                        let coordinates = if dim == 0 { 3 } else { 6 };
                        for _ in 0..coordinates {
                            t.real("an entity's coordinates")?;
                        }
                        let np = t.count("the number of physical tags")?;
                        let mut tags = Vec::with_capacity(np.min(64));
                        for _ in 0..np {
                            tags.push(t.int("a physical tag")?);
                        }
                        if dim > 0 {
                            let nb = t.count("the number of bounding entities")?;
                            for _ in 0..nb {
                                t.int("a bounding entity")?;
                            }
                        }
                        physicals.insert((dim as i64, tag), tags);
                    }
                }
                t.expect("$EndEntities")?;
            }
            "$Nodes" => {
                let blocks = t.count("the number of node blocks")?;
                let total = t.count("the number of nodes")?;
                t.int("the smallest node tag")?;
                t.int("the largest node tag")?;
                mesh.nodes.reserve(total.min(1 << 24));
                for _ in 0..blocks {
                    t.int("the entity dimension")?;
                    t.int("the entity tag")?;
                    let parametric = t.int("the parametric flag")?;
                    if parametric != 0 {
                        return t.err("parametric node coordinates are not supported (expected 0)");
                    }
                    let n = t.count("the number of nodes in the block")?;
                    let mut tags = Vec::with_capacity(n.min(1 << 24));
                    for _ in 0..n {
                        tags.push(t.int("a node tag")?);
                    }
                    for tag in tags {
                        let p = Vector3::new(t.real("x")?, t.real("y")?, t.real("z")?);
                        if node_index.insert(tag, mesh.nodes.len()).is_some() {
                            return t.err(format!("node {tag} is defined twice"));
                        }
                        mesh.nodes.push(p);
                    }
                }
                if mesh.nodes.len() != total {
                    return t.err(format!(
                        "{} nodes read, the section header says {total}",
                        mesh.nodes.len()
                    ));
                }
                t.expect("$EndNodes")?;
            }
            "$Elements" => {
                if !seen_format {
                    return t.err("$Elements before $MeshFormat: expected a Gmsh 4.1 file");
                }
                let blocks = t.count("the number of element blocks")?;
                t.count("the number of elements")?;
                t.int("the smallest element tag")?;
                t.int("the largest element tag")?;
                for _ in 0..blocks {
                    let dim = t.int("the entity dimension")?;
                    let entity = t.int("the entity tag")?;
                    let kind = t.int("the element type")?;
                    let n = t.count("the number of elements in the block")?;
                    let Some((kind_dim, per)) = element_nodes(kind) else {
                        t.at -= 2;
                        return t.err(format!(
                            "element type {kind} is not supported: expected 4 (4-node tetrahedron) or 5 (8-node hexahedron) in volumes, 2 or 3 (triangle, quadrangle) on surfaces; remesh with first-order elements"
                        ));
                    };
                    if kind_dim as i64 != dim {
                        return t.err(format!("element type {kind} in a block of dimension {dim}"));
                    }
                    let tags = physicals.get(&(dim, entity)).cloned().unwrap_or_default();
                    let group_names: Vec<String> = if tags.is_empty() {
                        vec![format!(
                            "{} {entity}",
                            if dim == 3 { "volume" } else { "surface" }
                        )]
                    } else {
                        tags.iter()
                            .map(|p| names.get(&(dim, *p)).cloned().unwrap_or(p.to_string()))
                            .collect()
                    };
                    let region = (dim == 3).then(|| mesh.region_index(&group_names[0]));
                    for _ in 0..n {
                        t.int("an element tag")?;
                        let mut nodes = Vec::with_capacity(per);
                        for _ in 0..per {
                            let tag = t.int("a node tag")?;
                            match node_index.get(&tag) {
                                Some(&i) => nodes.push(i),
                                None => {
                                    t.at -= 1;
                                    return t.err(format!(
                                        "node {tag} is not in $Nodes (expected $Nodes before $Elements)"
                                    ));
                                }
                            }
                        }
                        match (dim, region) {
                            (3, Some(region)) => mesh.cells.push(Cell {
                                kind: if per == 4 {
                                    ElementKind::Tet4
                                } else {
                                    ElementKind::Hex8
                                },
                                nodes,
                                region,
                            }),
                            (2, _) => {
                                for name in &group_names {
                                    mesh.surfaces
                                        .entry(name.clone())
                                        .or_default()
                                        .push(nodes.clone());
                                }
                            }
                            _ => {}
                        }
                    }
                }
                t.expect("$EndElements")?;
                seen_elements = true;
            }
            s if s.starts_with('$') && !s.starts_with("$End") => {
                // Another section: skip to its end.
                let end = format!("$End{}", &s[1..]);
                loop {
                    if t.next(&end)? == end {
                        break;
                    }
                }
            }
            other => {
                t.at -= 1;
                return t.err(format!(
                    "'{}' found, expected a section such as $MeshFormat",
                    crate::quote::clip(other)
                ));
            }
        }
    }
    if !seen_format {
        return Err(FormatError::syntax(
            file,
            0,
            "no $MeshFormat section: expected a Gmsh .msh file (version 4.1, ASCII)",
        ));
    }
    if !seen_elements || mesh.cells.is_empty() {
        return Err(FormatError::syntax(
            file,
            0,
            "no volume elements (4-node tetrahedra or 8-node hexahedra): expected a volume mesh",
        ));
    }
    Ok(mesh)
}

/// Writes `mesh` as Gmsh 4.1 ASCII (node tags and element tags from 1).
pub fn write(mesh: &VolumeMesh) -> String {
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    let surfaces: Vec<(&String, &Vec<Vec<usize>>)> = mesh.surfaces.iter().collect();
    let _ = writeln!(s, "$PhysicalNames\n{}", mesh.regions.len() + surfaces.len());
    for (i, (name, _)) in surfaces.iter().enumerate() {
        let _ = writeln!(s, "2 {} \"{name}\"", i + 1);
    }
    for (i, name) in mesh.regions.iter().enumerate() {
        let _ = writeln!(s, "3 {} \"{name}\"", i + 1);
    }
    s.push_str("$EndPhysicalNames\n");
    let (lo, hi) = mesh.bbox();
    let bbox = format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
    );
    let _ = writeln!(
        s,
        "$Entities\n0 0 {} {}",
        surfaces.len(),
        mesh.regions.len()
    );
    for i in 0..surfaces.len() {
        let _ = writeln!(s, "{} {bbox} 1 {} 0", i + 1, i + 1);
    }
    for i in 0..mesh.regions.len() {
        let _ = writeln!(s, "{} {bbox} 1 {} 0", i + 1, i + 1);
    }
    s.push_str("$EndEntities\n");
    let n = mesh.nodes.len();
    let _ = writeln!(s, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}");
    for i in 0..n {
        let _ = writeln!(s, "{}", i + 1);
    }
    for p in &mesh.nodes {
        let _ = writeln!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
    }
    s.push_str("$EndNodes\n");
    // Blocks: each surface's triangles and quadrangles, then each region's tetrahedra and
    // hexahedra.
    let mut blocks: Vec<(usize, usize, i64, Vec<&Vec<usize>>)> = Vec::new();
    for (i, (_, facets)) in surfaces.iter().enumerate() {
        for (kind, per) in [(2, 3), (3, 4)] {
            let these: Vec<&Vec<usize>> = facets.iter().filter(|f| f.len() == per).collect();
            if !these.is_empty() {
                blocks.push((2, i + 1, kind, these));
            }
        }
    }
    for r in 0..mesh.regions.len() {
        for (kind, ek) in [(4, ElementKind::Tet4), (5, ElementKind::Hex8)] {
            let these: Vec<&Vec<usize>> = mesh
                .cells
                .iter()
                .filter(|c| c.region == r && c.kind == ek)
                .map(|c| &c.nodes)
                .collect();
            if !these.is_empty() {
                blocks.push((3, r + 1, kind, these));
            }
        }
    }
    let total: usize = blocks.iter().map(|b| b.3.len()).sum();
    let _ = writeln!(s, "$Elements\n{} {total} 1 {total}", blocks.len());
    let mut tag = 1;
    for (dim, entity, kind, elements) in &blocks {
        let _ = writeln!(s, "{dim} {entity} {kind} {}", elements.len());
        for e in elements {
            let _ = write!(s, "{tag}");
            for n in e.iter() {
                let _ = write!(s, " {}", n + 1);
            }
            s.push('\n');
            tag += 1;
        }
    }
    s.push_str("$EndElements\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file as the Gmsh manual's example lays it out (two tetrahedra, one named surface).
    const SAMPLE: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 7 \"top face\"\n3 9 \"muscle\"\n$EndPhysicalNames\n$Entities\n0 0 1 1\n3 0 0 0 1 1 1 1 7 0\n1 0 0 0 1 1 1 1 9 1 3\n$EndEntities\n$Nodes\n1 5 1 5\n3 1 0 5\n1\n2\n3\n4\n5\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n$EndNodes\n$Elements\n2 3 1 3\n2 3 2 1\n1 2 3 4\n3 1 4 2\n2 1 2 3 4\n3 2 3 4 5\n$EndElements\n";

    #[test]
    fn reads_physical_groups_as_regions_and_surfaces() {
        let m = parse(SAMPLE, "sample.msh").unwrap();
        assert_eq!(m.nodes.len(), 5);
        assert_eq!(m.cells.len(), 2);
        assert_eq!(m.regions, vec!["muscle".to_string()]);
        assert_eq!(m.cells[0].nodes, vec![0, 1, 2, 3]);
        assert_eq!(m.surfaces["top face"], vec![vec![1, 2, 3]]);
    }

    #[test]
    fn write_then_read_is_the_same_mesh() {
        let m = parse(SAMPLE, "sample.msh").unwrap();
        let again = parse(&write(&m), "again.msh").unwrap();
        assert_eq!(again, m);
    }

    #[test]
    fn refuses_what_it_cannot_read_with_the_line() {
        let v2 = SAMPLE.replace("4.1 0 8", "2.2 0 8");
        let e = parse(&v2, "old.msh").unwrap_err().to_string();
        assert!(
            e.starts_with("old.msh:2:") && e.contains("expected 4.1"),
            "{e}"
        );
        let tet10 = SAMPLE.replace("3 1 4 2", "3 1 11 2");
        let e = parse(&tet10, "t10.msh").unwrap_err().to_string();
        assert!(e.contains("element type 11 is not supported"), "{e}");
        let missing = SAMPLE.replace("2 1 2 3 4\n", "2 1 2 3 44\n");
        let e = parse(&missing, "m.msh").unwrap_err().to_string();
        assert!(
            e.contains("node 44 is not in $Nodes") && e.contains("m.msh:33"),
            "{e}"
        );
        let nan = SAMPLE.replace("1 1 1\n$EndNodes", "1 nan 1\n$EndNodes");
        assert!(parse(&nan, "n.msh")
            .unwrap_err()
            .to_string()
            .contains("not a finite number"));
        let cut = &SAMPLE[..SAMPLE.len() - 30];
        assert!(parse(cut, "c.msh")
            .unwrap_err()
            .to_string()
            .contains("the file ends"));
    }
}
