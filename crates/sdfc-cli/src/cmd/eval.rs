//! `sdfc eval`: the contract's distance at points, one per line, in f64 on the CPU (or in f32
//! with the emitted WGSL on the GPU). Point files are data, not source: they are streamed in
//! batches, with memory bounded by a batch, and each batch's distances are written as soon as
//! they are computed. With `--gradient`, each line also holds the distance's exact partials
//! in the point and in every param (`sdfc_eval::gradient`).
//!
//! The point format: one point per line, three numbers separated by whitespace or commas
//! (`1 2 3`, `1,2,3`, `1, 2, 3`); empty lines and lines starting with `#` are skipped.

use crate::args::EvalArgs;
use crate::failure::{Failure, backend_failure, device_failure};
use crate::session::{Session, run_inputs};
use sdfc_ir::Prepared;
use sdfc_render::backend::{Backend, Chosen, CpuBackend, GpuBackend, Picking, Request, Workload};
use std::fmt::Write as _;
use std::io::{BufRead, Read, Write};

/// Points evaluated (and held in memory) at a time.
const BATCH: usize = 1 << 16;

/// One point of a points file: three finite numbers, separated by whitespace or commas.
pub fn parse_point_line(line: &str) -> Option<[f64; 3]> {
    let mut parts = line.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty());
    let mut p = [0.0; 3];
    for c in p.iter_mut() {
        *c = parts.next()?.parse::<f64>().ok().filter(|v| v.is_finite())?;
    }
    parts.next().is_none().then_some(p)
}

pub fn run(session: &mut Session, args: EvalArgs) -> Result<(), Failure> {
    let scene = session.scene(&args.input)?;
    let (time, params) = run_inputs(&scene, &args.inputs)?;
    if args.at.is_empty() && args.points.is_none() {
        return Err(Failure::usage("eval needs points: `--at x,y,z` or `--points FILE`"));
    }
    // With `--gradient`, the distance and its partials in the point and every param.
    let gradient = if args.gradient {
        let free: Vec<u32> = (0..scene.params.len() as u32).collect();
        Some(sdfc_eval::gradient::GradientTape::new(&scene, time, &params, &free).map_err(|u| {
            Failure::user(format!("cannot differentiate the scene: {} has no formula, so `--gradient` cannot be computed", u.what))
        })?)
    } else {
        None
    };
    let prepared = Prepared::new(scene);
    // The contract's distance in f64 on the CPU (culled unions as the unions they stand for),
    // or the emitted WGSL's in f32 on the GPU with `--gpu`.
    let request = if args.gpu { Request::Gpu } else { Request::Cpu };
    let (chosen, _) = Picking::start(request, args.adapter.clone()).choose(&prepared, &Workload::default()).map_err(device_failure)?;
    let gpu;
    let backend: Box<dyn Backend + '_> = match chosen {
        Chosen::Cpu => Box::new(CpuBackend::new(&prepared)),
        Chosen::Gpu(g) => {
            gpu = g;
            Box::new(GpuBackend::new(&gpu, &prepared))
        }
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut flush = |batch: &mut Vec<[f64; 3]>| -> Result<(), Failure> {
        let mut text = String::with_capacity(batch.len() * 20);
        if let Some(tape) = &gradient {
            let g = tape.eval(batch);
            for k in 0..batch.len() {
                // `+ 0.0` writes a negative zero as `0`.
                let _ = write!(text, "{} {} {} {}", g.distance[k] + 0.0, g.point[0][k] + 0.0, g.point[1][k] + 0.0, g.point[2][k] + 0.0);
                for column in &g.params {
                    let _ = write!(text, " {}", column[k] + 0.0);
                }
                text.push('\n');
            }
        } else {
            for d in backend.distances(batch, time, &params).map_err(backend_failure)? {
                let _ = writeln!(text, "{d}");
            }
        }
        batch.clear();
        out.write_all(text.as_bytes()).map_err(|e| Failure::user(format!("cannot write the distances: {e}")))
    };
    let mut batch: Vec<[f64; 3]> = args.at.clone();
    if let Some(file) = &args.points {
        let reader: Box<dyn BufRead + Send> = if file.as_os_str() == "-" {
            Box::new(std::io::BufReader::new(std::io::stdin()))
        } else {
            let f = std::fs::File::open(file).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
            Box::new(std::io::BufReader::new(f))
        };
        flush(&mut batch)?;
        // The points are read and parsed on a thread of their own while the batch before is
        // evaluated and printed.
        std::thread::scope(|scope| -> Result<(), Failure> {
            let (send, receive) = std::sync::mpsc::sync_channel::<Result<Vec<[f64; 3]>, Failure>>(1);
            scope.spawn(move || {
                let mut batch = Vec::with_capacity(BATCH);
                let result = read_points(reader, file, |p| {
                    batch.push(p);
                    if batch.len() == BATCH {
                        // A closed channel means the evaluation failed: stop reading.
                        return send.send(Ok(std::mem::replace(&mut batch, Vec::with_capacity(BATCH)))).is_ok();
                    }
                    true
                });
                let _ = send.send(result.map(|()| batch));
            });
            for b in receive {
                flush(&mut b?)?;
            }
            Ok(())
        })?;
    }
    flush(&mut batch)?;
    out.flush().map_err(|e| Failure::user(format!("cannot write the distances: {e}")))
}

/// Reads `reader`'s points (named `file` in errors), handing each to `each` until it returns
/// false.
pub(crate) fn read_points(
    mut reader: Box<dyn BufRead + Send>,
    file: &std::path::Path,
    mut each: impl FnMut([f64; 3]) -> bool,
) -> Result<(), Failure> {
    let mut buf = String::new();
    for n in 0.. {
        buf.clear();
        let limit = sdfc_ir::limits::MAX_POINT_LINE_BYTES;
        let read =
            (&mut reader).take(limit + 1).read_line(&mut buf).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
        if read == 0 {
            break;
        }
        if read as u64 > limit {
            return Err(Failure::user(format!("{}:{}: the line is longer than {limit} bytes, the limit", file.display(), n + 1)));
        }
        let line = buf.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let p = parse_point_line(line).ok_or_else(|| {
            let not_finite = line.split(|c: char| c == ',' || c.is_whitespace()).find(|s| s.parse::<f64>().is_ok_and(|v| !v.is_finite()));
            match not_finite {
                Some(word) => Failure::user(format!("{}:{}: `{word}` is not a finite number", file.display(), n + 1)),
                None => Failure::user(format!("{}:{}: expected three numbers `x y z` (or `x,y,z`), found `{line}`", file.display(), n + 1)),
            }
        })?;
        if !each(p) {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_point_line;

    #[test]
    fn points_take_spaces_or_commas() {
        assert_eq!(parse_point_line("1 2 3"), Some([1.0, 2.0, 3.0]));
        assert_eq!(parse_point_line("1,2,3"), Some([1.0, 2.0, 3.0]));
        assert_eq!(parse_point_line("1, -2,\t3e1"), Some([1.0, -2.0, 30.0]));
        assert_eq!(parse_point_line("1 2"), None);
        assert_eq!(parse_point_line("1 2 3 4"), None);
        assert_eq!(parse_point_line("1 2 inf"), None);
        assert_eq!(parse_point_line("a b c"), None);
    }
}
