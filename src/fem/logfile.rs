//! FEBio-format logfiles and the `.feb` runner behind `fascicle fem FILE.feb` (§4.3.3).
//!
//! Each requested `node_data`/`element_data` file holds one block per state FEBio's
//! `output_level` asks for (by default every converged step, step 0 being the initial state; with
//! `OUTPUT_MUST_POINTS` the steps that land on a must point, with `OUTPUT_FINAL` the end state):
//!
//! ```text
//! *Step  = 1
//! *Time  = 0.1
//! *Data  = ux;uy;uz
//! 2,0.1,0,0
//! ```
//!
//! with numbers printed as C's `%.12g` (times as `%.9g`, as FEBio's `DataRecord`). Reactions are reported as FEBio does: the
//! internal force on prescribed dofs and 0 on dofs held by zero displacement or free. Every file
//! is rewritten after each converged step through a temporary file and a rename, so an
//! interrupted or failed solve leaves complete files holding every converged step.
use super::feb::{read_feb, LogRequest, LogTarget};
use super::model::{Model, OutputLevel};
use super::solver::{solve, StepResult};
use super::FemError;
use std::path::{Path, PathBuf};

/// C's `%.{prec}g`.
pub fn format_g(x: f64, prec: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let prec = prec.max(1);
    let sci = format!("{:.*e}", prec - 1, x);
    let (mant, exp) = sci.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("integer exponent");
    let strip = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if exp < -4 || exp >= prec as i32 {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{}{:02}", strip(mant), sign, exp.abs())
    } else {
        let decimals = (prec as i32 - 1 - exp).max(0) as usize;
        strip(&format!("{:.*}", decimals, x))
    }
}

/// The rows of one step for one request.
pub fn format_block(req: &LogRequest, model: &Model, step: &StepResult) -> String {
    let mut s = format!(
        "*Step  = {}\n*Time  = {}\n*Data  = {}\n",
        step.step,
        format_g(step.time, 9),
        req.data.join(";")
    );
    for &item in &req.items {
        s.push_str(&(item + 1).to_string());
        for v in &req.data {
            let value = match req.target {
                LogTarget::Node => {
                    let u = step.displacements[item];
                    let r = step.reactions[item];
                    let x = model.nodes[item] + u;
                    match v.as_str() {
                        "ux" => u.x,
                        "uy" => u.y,
                        "uz" => u.z,
                        "x" => x.x,
                        "y" => x.y,
                        "z" => x.z,
                        "Rx" => r.x,
                        "Ry" => r.y,
                        _ => r.z,
                    }
                }
                LogTarget::Element => {
                    let st = step.element_stress[item];
                    match v.as_str() {
                        "sx" => st[(0, 0)],
                        "sy" => st[(1, 1)],
                        "sz" => st[(2, 2)],
                        "sxy" => st[(0, 1)],
                        "syz" => st[(1, 2)],
                        "sxz" => st[(0, 2)],
                        _ => step.element_j[item],
                    }
                }
            };
            s.push_str(&req.delim);
            s.push_str(&format_g(value, 12));
        }
        s.push('\n');
    }
    s
}

/// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, contents: &str) -> Result<(), FemError> {
    let io = |e: std::io::Error| FemError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, contents).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// A converged step as the runner reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSummary {
    /// Step number.
    pub step: usize,
    /// Time.
    pub time: f64,
    /// Newton iterations.
    pub iterations: usize,
}

/// Result of running an FEBio file.
#[derive(Debug, Clone, PartialEq)]
pub struct FebRun {
    /// L2 norm of the final solution over the free dofs (FEBio's `-task=test` value).
    pub norm: f64,
    /// Converged steps, including step 0.
    pub history: Vec<StepSummary>,
    /// Logfiles written.
    pub files: Vec<PathBuf>,
}

/// Reads `path`, solves it as FEBio does (its quasi-Newton and time stepper, `fem::Algorithm`),
/// and writes its logfiles into `out_dir`. A bad input writes nothing;
/// a solve that fails leaves every converged step in the logfiles and returns the error.
pub fn run_feb_file(path: &Path, out_dir: &Path) -> Result<FebRun, FemError> {
    run_feb_file_as(path, out_dir, None)
}

/// [`run_feb_file`] with the algorithm `algorithm` in place of the file's (FEBio's) where given.
/// The logfiles get the states FEBio's `output_level` asks for (`OutputLevel`).
pub fn run_feb_file_as(
    path: &Path,
    out_dir: &Path,
    algorithm: Option<crate::fem::Algorithm>,
) -> Result<FebRun, FemError> {
    let mut feb = read_feb(path)?;
    if let Some(a) = algorithm {
        feb.model.control.algorithm = a;
    }
    std::fs::create_dir_all(out_dir).map_err(|e| FemError::Io {
        path: out_dir.display().to_string(),
        message: e.to_string(),
    })?;
    let files: Vec<PathBuf> = feb.logs.iter().map(|l| out_dir.join(&l.file)).collect();
    let mut contents = vec![String::new(); feb.logs.len()];
    let mut history = Vec::new();
    let mut write_err = None;
    let model = &feb.model;
    let level = model.control.output_level;
    let result = solve(model, &mut |step: &StepResult| {
        history.push(StepSummary {
            step: step.step,
            time: step.time,
            iterations: step.iterations,
        });
        // FEBio marks the steps that land on a must point only when it has a time stepper.
        let logged = match level {
            OutputLevel::Never => false,
            OutputLevel::MajorIterations | OutputLevel::Final => true,
            OutputLevel::MustPoints => {
                model.control.time_stepper && step.step > 0 && model.on_must_point(step.time)
            }
        };
        if logged {
            for (k, req) in feb.logs.iter().enumerate() {
                let block = format_block(req, model, step);
                if level == OutputLevel::Final {
                    // Only the last state is kept, and written once the run reaches its end.
                    contents[k] = block;
                    continue;
                }
                contents[k].push_str(&block);
                if let Err(e) = write_atomic(&files[k], &contents[k]) {
                    write_err.get_or_insert(e);
                }
            }
        }
    });
    if let Some(e) = write_err {
        return Err(e);
    }
    let sol = result?;
    if level == OutputLevel::Final {
        for (file, text) in files.iter().zip(&contents) {
            write_atomic(file, text)?;
        }
    }
    Ok(FebRun {
        norm: sol.norm,
        history,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::format_g;

    #[test]
    fn format_g_matches_c() {
        assert_eq!(format_g(0.00103234998817, 12), "0.00103234998817");
        assert_eq!(format_g(2.53457960457e-11, 12), "2.53457960457e-11");
        assert_eq!(format_g(1.00003441344, 12), "1.00003441344");
        assert_eq!(format_g(0.1, 6), "0.1");
        assert_eq!(format_g(1.0, 12), "1");
        assert_eq!(format_g(-1.5e20, 12), "-1.5e+20");
        assert_eq!(format_g(123456.0, 6), "123456");
        assert_eq!(format_g(1234567.0, 6), "1.23457e+06");
    }
}
