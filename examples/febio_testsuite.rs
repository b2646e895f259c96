//! Runs the FE core over FEBio's own verification problems (a local checkout of
//! febiosoftware/TestSuite, not part of the build) and compares each final solution norm with
//! FEBio's gold value (`code/linuxGoldStandards.py`, the last entry of each problem's row).
//!
//! Usage: `cargo run --release --example febio_testsuite -- PATH/TO/TestSuite [tolerance]`
//! (relative tolerance, default 1e-4: FEBio's own tolerances leave its gold norms that close to
//! the converged answer). Each problem prints one line: `ok` (norm within the tolerance, or both
//! below 1e-12), `DIFFERS`, `unsupported` (the reader names the first thing outside its subset),
//! `failed` (a solve that stops) or `no gold`; a summary follows. Only solid-mechanics problems
//! (`<Module type="solid"/>`) are tried.
use fascicle::fem::{read_feb, solve, FemError};
use std::collections::BTreeMap;
use std::path::Path;

/// `name -> gold norm` from the gold-standards file: rows `'name': [..., 'value'],`.
fn gold_norms(text: &str) -> BTreeMap<String, f64> {
    let mut gold = BTreeMap::new();
    for line in text.lines() {
        let Some((name, rest)) = line.trim().split_once(':') else {
            continue;
        };
        let name = name.trim().trim_matches(|c| c == '\'' || c == '{');
        let last = rest
            .trim()
            .trim_end_matches(['}', ','])
            .trim_end_matches(']');
        if let Some(v) = last
            .rsplit(',')
            .next()
            .map(|v| v.trim().trim_matches('\''))
            .and_then(|v| v.parse::<f64>().ok())
        {
            gold.insert(name.to_string(), v);
        }
    }
    gold
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(root) = args.first().map(Path::new) else {
        return Err("usage: febio_testsuite PATH/TO/TestSuite [tolerance]".into());
    };
    let tolerance: f64 = args.get(1).map_or(Ok(1e-4), |t| t.parse())?;
    let gold = gold_norms(&std::fs::read_to_string(
        root.join("code/linuxGoldStandards.py"),
    )?);
    let mut files: Vec<_> = std::fs::read_dir(root.join("Verify"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "feb"))
        .collect();
    files.sort();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        if !text.contains("<Module type=\"solid\"") {
            continue;
        }
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        let outcome = match read_feb(&path) {
            Err(FemError::Input { tag, message, .. }) => {
                println!("{name:6} unsupported  <{tag}>: {message}");
                "unsupported"
            }
            Err(e) => {
                println!("{name:6} unsupported  {e}");
                "unsupported"
            }
            Ok(feb) => match solve(&feb.model, &mut |_| {}) {
                Err(e) => {
                    let first = e.to_string();
                    println!(
                        "{name:6} failed       {}",
                        first.lines().next().unwrap_or("")
                    );
                    "failed"
                }
                Ok(sol) => match gold.get(name.as_ref()) {
                    None => {
                        println!("{name:6} no gold      norm {:.12e}", sol.norm);
                        "no gold"
                    }
                    Some(&g) => {
                        let close = (sol.norm - g).abs() <= tolerance * g.abs()
                            || (sol.norm.abs() < 1e-12 && g.abs() < 1e-12);
                        let rel = (sol.norm - g).abs() / g.abs().max(f64::MIN_POSITIVE);
                        let verdict = if close { "ok" } else { "DIFFERS" };
                        println!(
                            "{name:6} {verdict:12} norm {:.12e}  gold {g:.12e}  relative {rel:.1e}",
                            sol.norm
                        );
                        verdict
                    }
                },
            },
        };
        *counts.entry(outcome).or_default() += 1;
    }
    let summary: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    println!("solid problems: {}", summary.join(", "));
    Ok(())
}
