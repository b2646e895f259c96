//! Nodal displacements from an FEBio logfile (`<Output><logfile><node_data data="ux;uy;uz"
//! file="...">`), as FEBio and `fascicle fem` write it: one block per converged step,
//!
//! ```text
//! *Step  = 10
//! *Time  = 1
//! *Data  = ux;uy;uz
//! 1,0,0,-5
//! 2,0.1,0,-5
//! ```
//!
//! rows of a 1-based node id and one value per `*Data` name, separated by the request's `delim`
//! (a comma, spaces or a tab). The reader takes the last block (the last converged step, the
//! state a completed run ends in), finds `ux`, `uy` and `uz` among the names in any order, and
//! returns each node's displacement (`None` for a node the file does not list, e.g. a `node_set`
//! request). Numbers are as printed (`%.12g` in FEBio and `fascicle fem`), so a displacement read
//! back is exact to about 1e-12 relative.

use super::FormatError;
use nalgebra::Vector3;

/// The displacements of one logged step.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedDisplacement {
    pub step: usize,
    pub time: f64,
    /// By zero-based node index (`id - 1`), `None` where the block has no row.
    pub u: Vec<Option<Vector3<f64>>>,
}

fn header_value<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let rest = line.strip_prefix(key)?.trim_start();
    Some(rest.strip_prefix('=')?.trim())
}

/// Reads the last block of a node-data logfile for a mesh of `nodes` nodes.
pub fn parse_displacement(
    text: &str,
    file: &str,
    nodes: usize,
) -> Result<LoggedDisplacement, FormatError> {
    let err = |line: usize, m: String| FormatError::syntax(file, line, m);
    let lines: Vec<&str> = text.lines().collect();
    let Some(start) = lines
        .iter()
        .rposition(|l| l.trim_start().starts_with("*Step"))
    else {
        return Err(err(
            0,
            "no '*Step' block: expected an FEBio logfile of node_data (data=\"ux;uy;uz\")".into(),
        ));
    };
    let mut step = None;
    let mut time = None;
    let mut names: Option<Vec<String>> = None;
    let mut u: Vec<Option<Vector3<f64>>> = vec![None; nodes];
    let mut columns = [0usize; 3];
    for (k, raw) in lines.iter().enumerate().skip(start) {
        let line = raw.trim();
        let at = k + 1;
        if line.is_empty() {
            continue;
        }
        if line.starts_with('*') {
            if let Some(v) = header_value(line, "*Step") {
                step = v.parse::<usize>().ok();
            } else if let Some(v) = header_value(line, "*Time") {
                time = v.parse::<f64>().ok();
            } else if let Some(v) = header_value(line, "*Data") {
                let n: Vec<String> = v.split(';').map(|s| s.trim().to_string()).collect();
                for (c, want) in ["ux", "uy", "uz"].iter().enumerate() {
                    match n.iter().position(|x| x == want) {
                        Some(p) => columns[c] = p,
                        None => {
                            return Err(err(
                                at,
                                format!("*Data is '{v}': expected the displacements ux;uy;uz (node_data data=\"ux;uy;uz\")"),
                            ))
                        }
                    }
                }
                names = Some(n);
            }
            continue;
        }
        let Some(names) = &names else {
            return Err(err(
                at,
                "a data row before '*Data': expected '*Data  = ux;uy;uz' after '*Step' and '*Time'"
                    .into(),
            ));
        };
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let id: Option<usize> = fields.first().and_then(|f| f.parse().ok());
        let values: Option<Vec<f64>> = fields
            .get(1..)
            .unwrap_or_default()
            .iter()
            .map(|f| f.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match (id, values) {
            (Some(id), Some(v)) if (1..=nodes).contains(&id) && v.len() == names.len() => {
                if u[id - 1].is_some() {
                    return Err(err(at, format!("node {id} is listed twice in this step")));
                }
                u[id - 1] = Some(Vector3::new(v[columns[0]], v[columns[1]], v[columns[2]]));
            }
            (Some(id), Some(_)) if !(1..=nodes).contains(&id) => {
                return Err(err(
                    at,
                    format!(
                    "node {id}: the mesh has nodes 1 to {nodes}: expected the logfile of this mesh"
                ),
                ))
            }
            _ => {
                return Err(err(
                    at,
                    format!(
                        "expected a node id and {} finite numbers ({}), found '{}'",
                        names.len(),
                        names.join(";"),
                        crate::quote::clip(line)
                    ),
                ))
            }
        }
    }
    match (step, time, names) {
        (Some(step), Some(time), Some(_)) => Ok(LoggedDisplacement { step, time, u }),
        _ => Err(err(
            start + 1,
            "the last block lacks '*Step  = N', '*Time  = t' or '*Data  = ...'".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_block_is_read_in_any_column_order() {
        let text = "*Step  = 0\n*Time  = 0\n*Data  = ux;uy;uz\n1,0,0,0\n2,0,0,0\n\
                    *Step  = 4\n*Time  = 1\n*Data  = x;uz;uy;ux\n2 9 -5 0.5 1e-3\n1 9 3 0 0\n";
        let d = parse_displacement(text, "run.log", 3).unwrap();
        assert_eq!((d.step, d.time), (4, 1.0));
        assert_eq!(d.u[0], Some(Vector3::new(0.0, 0.0, 3.0)));
        assert_eq!(d.u[1], Some(Vector3::new(1e-3, 0.5, -5.0)));
        assert_eq!(d.u[2], None);
        for (bad, words) in [
            (
                "*Step  = 1\n*Time  = 1\n*Data  = Rx;Ry;Rz\n1,0,0,0\n",
                "expected the displacements",
            ),
            (
                "*Step  = 1\n*Time  = 1\n*Data  = ux;uy;uz\n7,0,0,0\n",
                "nodes 1 to 3",
            ),
            (
                "*Step  = 1\n*Time  = 1\n*Data  = ux;uy;uz\n1,0,nan,0\n",
                "run.log:4",
            ),
            (
                "*Step  = 1\n*Time  = 1\n*Data  = ux;uy;uz\n1,0,0,0\n1,0,0,0\n",
                "twice",
            ),
            ("1,0,0,0\n", "no '*Step' block"),
        ] {
            let e = parse_displacement(bad, "run.log", 3)
                .unwrap_err()
                .to_string();
            assert!(e.contains(words), "{bad:?}: {e}");
        }
    }
}
