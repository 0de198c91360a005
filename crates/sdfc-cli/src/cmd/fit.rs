//! `sdfc fit`: the values of a scene's `param`s that put its surface through a target — points
//! on a surface (`--points`, the format `sdfc eval` reads), a mesh's surface sampled (`--mesh`),
//! both solved by `sdfc_eval::fit`, a silhouette seen by the scene's camera (`--mask`), solved
//! by `sdfc_eval::silhouette`, or a depth image (`--depth`), solved by `sdfc_eval::depth`. It prints the fitted values as `--set` lines (and
//! as JSON with `--json`), the loss of every iteration on stderr (and plotted with `--plot`), a
//! picture of the start and the fit over the target with `--picture`, and with `--write` puts
//! them in the scene file as the params' defaults (formatted, comments kept, atomically).

use crate::args::FitArgs;
use crate::failure::Failure;
use crate::session::{Session, run_inputs};
use sdfc_eval::depth::{Depth, fit_depth};
use sdfc_eval::fit::{FitError, FitOptions, Free, Loss, fit_points};
use sdfc_eval::silhouette::{Mask, fit_silhouette};
use std::fmt::Write as _;

pub fn run(session: &mut Session, args: FitArgs) -> Result<(), Failure> {
    if args.write && args.input.as_os_str() == "-" {
        return Err(Failure::usage("--write puts the values into the scene file: give the scene as a file, not `-`"));
    }
    let scene = session.scene(&args.input)?;
    let (time, params) = run_inputs(&scene, &args.inputs)?;
    if scene.params.is_empty() {
        return Err(Failure::user(format!(
            "{} has no params to fit: declare the dimensions to find as `param name = value in min..max`",
            args.input.display()
        )));
    }
    // The params to fit: those named, or every param not fixed by --set.
    let mut free = vec![];
    let names: Vec<&str> = scene.params.iter().map(|p| p.name.as_str()).collect();
    let chosen: Vec<String> = if args.param.is_empty() {
        scene.params.iter().filter(|p| !args.inputs.set.iter().any(|(n, _)| *n == p.name)).map(|p| p.name.clone()).collect()
    } else {
        args.param.clone()
    };
    for name in &chosen {
        let Some(i) = names.iter().position(|n| n == name) else {
            let hint = match sdfc_syntax::diagnostic::did_you_mean(name, names.iter().copied()) {
                Some(s) => format!("; did you mean `{s}`?"),
                None => format!("; the scene's params are {}", names.join(", ")),
            };
            return Err(Failure::usage(format!("--param: unknown param `{name}`{hint}")));
        };
        let p = &scene.params[i];
        if !(p.min < p.max) {
            return Err(Failure::user(format!("param `{name}` has the empty range {}..{}: nothing to fit", p.min, p.max)));
        }
        free.push(Free { index: i as u32, min: p.min, max: p.max });
    }
    if free.is_empty() {
        return Err(Failure::usage("every param is fixed by --set: nothing is left to fit"));
    }
    let loss = match args.loss.as_deref().unwrap_or(if args.mask.is_some() || args.depth.is_some() { "squared" } else { "huber" }) {
        "squared" => Loss::Squared,
        "huber" => Loss::Huber,
        "cauchy" => Loss::Cauchy,
        other => return Err(Failure::usage(format!("--loss: `{other}` is not a loss; choose squared, huber or cauchy"))),
    };
    let options = FitOptions { loss, max_iterations: args.max_iterations, ..FitOptions::default() };
    let unexpressible = |e: FitError| match e {
        FitError::Unexpressible(u) => {
            Failure::user(format!("cannot differentiate the scene: {} has no formula (fitting needs the scene as an expression)", u.what))
        }
        FitError::NoPoints => Failure::user("the target has no points"),
        FitError::NoParams => Failure::usage("nothing to fit"),
    };
    let (report, target) = match (&args.points, &args.mesh, &args.mask, &args.depth) {
        (Some(_), None, None, None) | (None, Some(_), None, None) => {
            let points = match &args.points {
                Some(file) => read_points(file)?,
                None => sample_mesh(args.mesh.as_deref().expect("a mesh"), args.samples)?,
            };
            if points.is_empty() {
                return Err(Failure::user("the target has no points"));
            }
            (fit_points(&scene, time, &params, &free, &points, &options).map_err(unexpressible)?, Target::Points(points))
        }
        (None, None, Some(file), None) => {
            let mask = read_mask(file, &scene)?;
            (fit_silhouette(&scene, time, &params, &free, &mask, &options).map_err(unexpressible)?, Target::Mask(mask))
        }
        (None, None, None, Some(file)) => {
            let depth = read_depth(file, &scene)?;
            let mask = Mask {
                width: depth.width,
                height: depth.height,
                coverage: depth.distance.iter().map(|d| if d.is_some() { 1.0 } else { 0.0 }).collect(),
            };
            (fit_depth(&scene, time, &params, &free, &depth, &options).map_err(unexpressible)?, Target::Mask(mask))
        }
        _ => return Err(Failure::usage("fit needs one target: `--points FILE`, `--mesh FILE`, `--mask PNG` or `--depth PNG`")),
    };
    for (k, it) in report.iterations.iter().enumerate() {
        if it.loss.is_nan() {
            eprintln!("fit: done after {} iterations: mean squared residual {:.6e}", k, it.mean_squared);
        } else {
            eprintln!("fit: iteration {k}: mean squared residual {:.6e}, loss {:.6e}", it.mean_squared, it.loss);
        }
    }
    if !report.converged {
        eprintln!("fit: warning: stopped at the limit of {} iterations before the params settled", args.max_iterations);
    }
    // Each value to the fewest digits within a billionth of its range: far below what a fit
    // resolves, and `0.7` rather than `0.6999999999999326` in the scene.
    let fitted: Vec<(String, f64)> = free
        .iter()
        .map(|f| (scene.params[f.index as usize].name.clone(), shortest(report.params[f.index as usize], 1e-9 * (f.max - f.min))))
        .collect();
    let mut text = String::new();
    for (name, value) in &fitted {
        let _ = writeln!(text, "--set {name}={value}");
    }
    print!("{text}");
    if let Some(json) = &args.json {
        let value = serde_json::json!({
            "params": fitted.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
            "converged": report.converged,
            "target": match &target {
                Target::Points(points) => serde_json::json!({ "points": points.len() }),
                Target::Mask(mask) => serde_json::json!({ "pixels": mask.coverage.len() }),
            },
            "mean_squared": report.iterations.iter().map(|i| i.mean_squared).collect::<Vec<_>>(),
        });
        let body = serde_json::to_string_pretty(&value).expect("JSON of numbers") + "\n";
        crate::output::write_file(json, body.as_bytes()).map_err(Failure::user)?;
    }
    if let Some(path) = &args.plot {
        let svg = plot(&report.iterations).map_err(Failure::user)?;
        crate::output::write_file(path, svg.as_bytes()).map_err(Failure::user)?;
    }
    if let Some(path) = &args.picture {
        let png = picture(&scene, time, [&params, &report.params], &target)?;
        crate::output::write_file(path, &png).map_err(Failure::user)?;
    }
    if args.write {
        write_defaults(session, &args.input, &fitted)?;
    }
    Ok(())
}

/// The loss (the robust loss of each round, and the mean squared distance) per iteration, on
/// a log scale, as an SVG.
fn plot(iterations: &[sdfc_eval::fit::Iteration]) -> Result<String, String> {
    use plotters::prelude::*;
    let series = |f: fn(&sdfc_eval::fit::Iteration) -> f64| -> Vec<(f64, f64)> {
        iterations.iter().enumerate().map(|(k, i)| (k as f64, f(i))).filter(|(_, v)| v.is_finite() && *v > 0.0).collect()
    };
    let (squared, loss) = (series(|i| i.mean_squared), series(|i| i.loss));
    let values = squared.iter().chain(&loss).map(|p| p.1);
    let (lo, hi) = values.fold((f64::INFINITY, 0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo / 2.0, hi * 2.0) } else { (1e-12, 1.0) };
    let last = iterations.len().max(2) as f64 - 1.0;
    let mut svg = String::new();
    {
        let failed = |e: &dyn std::fmt::Display| format!("cannot draw the plot: {e}");
        let area = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        area.fill(&WHITE).map_err(|e| failed(&e))?;
        let mut chart = ChartBuilder::on(&area)
            .caption("sdfc fit: loss per iteration", ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0f64..last, (lo..hi).log_scale())
            .map_err(|e| failed(&e))?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .y_desc("loss")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| failed(&e))?;
        let blue = RGBColor(40, 110, 200);
        let orange = RGBColor(230, 120, 30);
        chart
            .draw_series(LineSeries::new(squared, blue.stroke_width(2)))
            .map_err(|e| failed(&e))?
            .label("mean squared residual")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(loss, orange.stroke_width(2)))
            .map_err(|e| failed(&e))?
            .label("robust loss (its round's scale)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], orange.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| failed(&e))?;
        area.present().map_err(|e| failed(&e))?;
    }
    Ok(rgb_colours(&svg))
}

/// `svg` with its `#rrggbb` colours written as `rgb(r, g, b)`: the same picture, and no text
/// in it that reads as a reference such as an issue number where the file is kept (the book).
fn rgb_colours(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len());
    let mut rest = svg;
    while let Some(at) = rest.find('#') {
        out.push_str(&rest[..at]);
        let hex = rest.get(at + 1..at + 7).filter(|h| h.bytes().all(|b| b.is_ascii_hexdigit()));
        match hex {
            Some(h) => {
                let c = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).unwrap_or(0);
                out.push_str(&format!("rgb({}, {}, {})", c(0), c(2), c(4)));
                rest = &rest[at + 7..];
            }
            None => {
                out.push('#');
                rest = &rest[at + 1..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// The side of each half of [`picture`] for points.
const PICTURE_SIDE: u32 = 480;

/// The scene at `values[0]` (the start) and `values[1]` (the fit) side by side, rendered on
/// the CPU under its camera, with the target over both: of points, every point in front of the
/// camera (hidden or not), red where it is farther than a hundredth of the points' spread from
/// that surface and green where it is on it; of a mask, at the mask's size, the outline of the
/// target's silhouette in red.
fn picture(scene: &sdfc_ir::Scene, time: f64, values: [&[f64]; 2], target: &Target) -> Result<Vec<u8>, Failure> {
    use sdfc_render::backend::{Backend, CpuBackend};
    let prepared = sdfc_ir::Prepared::new(scene.clone());
    let cpu = CpuBackend::new(&prepared);
    let (w, h) = match target {
        Target::Points(_) => (PICTURE_SIDE, PICTURE_SIDE),
        Target::Mask(mask) => (mask.width, mask.height),
    };
    let mut out = vec![0u8; (2 * w * h * 3) as usize];
    for (half, params) in values.iter().enumerate() {
        let frame = sdfc_render::Frame::of(&prepared, time, params).with_size(w, h).with_samples(1);
        let (pixels, _) = cpu.render(&frame).map_err(crate::failure::backend_failure)?;
        let put = |out: &mut [u8], x: u32, y: u32, rgb: [u8; 3]| {
            let i = ((y * 2 * w + half as u32 * w + x) * 3) as usize;
            out[i..i + 3].copy_from_slice(&rgb);
        };
        for y in 0..h {
            for x in 0..w {
                let p = pixels[(y * w + x) as usize];
                put(&mut out, x, y, [p as u8, (p >> 8) as u8, (p >> 16) as u8]);
            }
        }
        match target {
            Target::Points(points) => {
                let spread = sdfc_eval::fit::spread(points);
                // At most this many points are drawn, evenly picked: the picture stays readable.
                let shown: Vec<[f64; 3]> = points.iter().step_by(points.len().div_ceil(4000).max(1)).copied().collect();
                let distances = cpu.distances(&shown, time, params).map_err(crate::failure::backend_failure)?;
                let view = &frame.view;
                let (fwd, right, up) = view.basis();
                let tan_half = view.tan_half_fov();
                let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                for (q, d) in shown.iter().zip(&distances) {
                    let rel = [q[0] - view.position[0], q[1] - view.position[1], q[2] - view.position[2]];
                    let z = dot(rel, fwd);
                    if z <= 0.0 {
                        continue;
                    }
                    let nx = dot(rel, right) / (z * tan_half * w as f64 / h as f64);
                    let ny = dot(rel, up) / (z * tan_half);
                    let (px, py) = ((nx + 1.0) / 2.0 * w as f64, (1.0 - ny) / 2.0 * h as f64);
                    let colour = if d.abs() > 0.01 * spread { [235, 40, 40] } else { [40, 200, 70] };
                    let (cx, cy) = (px.floor() as i64, py.floor() as i64);
                    for (x, y) in [(cx, cy), (cx + 1, cy), (cx, cy + 1), (cx + 1, cy + 1)] {
                        if (0..w as i64).contains(&x) && (0..h as i64).contains(&y) {
                            put(&mut out, x as u32, y as u32, colour);
                        }
                    }
                }
            }
            Target::Mask(mask) => {
                let inside = |x: u32, y: u32| mask.coverage[(y * w + x) as usize] >= 0.5;
                for y in 0..h {
                    for x in 0..w {
                        let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)].iter().any(|&(dx, dy)| {
                            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                            (0..w as i64).contains(&nx) && (0..h as i64).contains(&ny) && inside(nx as u32, ny as u32) != inside(x, y)
                        });
                        if edge && inside(x, y) {
                            put(&mut out, x, y, [235, 40, 40]);
                        }
                    }
                }
            }
        }
    }
    let mut png = vec![];
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&out, 2 * w, h, image::ExtendedColorType::Rgb8)
            .map_err(|e| Failure::user(format!("cannot encode the picture: {e}")))?;
    }
    Ok(png)
}

/// What a fit was fitted to.
enum Target {
    Points(Vec<[f64; 3]>),
    Mask(Mask),
}

/// A depth PNG (16-bit grey, as `render --aov depth` writes it) as each pixel's distance
/// along its ray, `None` where it is white (a miss), checked against the scene's image size.
fn read_depth(file: &std::path::Path, scene: &sdfc_ir::Scene) -> Result<Depth, Failure> {
    let bytes = std::fs::read(file).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
    let image = image::load_from_memory(&bytes).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
    if !matches!(image.color(), image::ColorType::L16) {
        return Err(Failure::user(format!(
            "{} is not a 16-bit grey PNG: a depth image is what `sdfc render --aov depth` writes",
            file.display()
        )));
    }
    let (w, h) = (image.width(), image.height());
    check_size(file, scene, w, h)?;
    let far = scene.render.max_distance;
    let distance: Vec<Option<f64>> =
        image.to_luma16().pixels().map(|p| (p.0[0] < u16::MAX).then(|| p.0[0] as f64 / 65535.0 * far)).collect();
    if !distance.iter().any(Option::is_some) {
        return Err(Failure::user(format!("{} sees nothing (every pixel is a miss), so there is nothing to fit to", file.display())));
    }
    Ok(Depth { width: w, height: h, distance })
}

/// That an image of `w × h` pixels is seen by the scene's camera at its size.
fn check_size(file: &std::path::Path, scene: &sdfc_ir::Scene, w: u32, h: u32) -> Result<(), Failure> {
    let (sw, sh) = (scene.render.width, scene.render.height);
    if (w, h) != (sw, sh) {
        return Err(Failure::user(format!(
            "{} is {w}×{h} pixels but the scene's camera renders {sw}×{sh}: the target must be seen by the scene's camera at its size (`render {{ width: {w}, height: {h} }}` in the scene, or render the target at {sw}×{sh})",
            file.display()
        )));
    }
    Ok(())
}

/// A mask PNG as each pixel's coverage (its grey level over 255), checked against the scene's
/// image size.
fn read_mask(file: &std::path::Path, scene: &sdfc_ir::Scene) -> Result<Mask, Failure> {
    let bytes = std::fs::read(file).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
    let image = image::load_from_memory(&bytes).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
    let (w, h) = (image.width(), image.height());
    check_size(file, scene, w, h)?;
    let coverage: Vec<f64> = image.to_luma8().pixels().map(|p| p.0[0] as f64 / 255.0).collect();
    if !coverage.iter().any(|&c| c > 0.0) {
        return Err(Failure::user(format!("{} is all black: the object covers no pixel, so there is nothing to fit to", file.display())));
    }
    Ok(Mask { width: w, height: h, coverage })
}

/// The decimal with the fewest significant digits within `tolerance` of `value`.
fn shortest(value: f64, tolerance: f64) -> f64 {
    (1..17)
        .map(|digits| format!("{value:.*e}", digits - 1).parse::<f64>().unwrap_or(value))
        .find(|v| (v - value).abs() <= tolerance)
        .unwrap_or(value)
}

/// The points of a points file, every one of them (a fit needs them all at once).
fn read_points(file: &std::path::Path) -> Result<Vec<[f64; 3]>, Failure> {
    let reader: Box<dyn std::io::BufRead + Send> = if file.as_os_str() == "-" {
        Box::new(std::io::BufReader::new(std::io::stdin()))
    } else {
        let f = std::fs::File::open(file).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
        Box::new(std::io::BufReader::new(f))
    };
    let mut points = vec![];
    crate::cmd::eval::read_points(reader, file, |p| {
        points.push(p);
        points.len() < sdfc_ir::limits::MAX_FIT_POINTS
    })?;
    if points.len() >= sdfc_ir::limits::MAX_FIT_POINTS {
        return Err(Failure::user(format!(
            "{} has more than {} points, the limit of a fit",
            file.display(),
            sdfc_ir::limits::MAX_FIT_POINTS - 1
        )));
    }
    Ok(points)
}

/// `n` points on the surface of a mesh file, by area, with a fixed seed.
fn sample_mesh(file: &std::path::Path, n: usize) -> Result<Vec<[f64; 3]>, Failure> {
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("");
    let Some(format) = sdfc_mesh::write::Format::from_extension(ext) else {
        return Err(Failure::user(format!(
            "cannot tell the mesh format of {}: sdfc reads files ending in .stl, .obj, .ply, .glb or .3mf",
            file.display()
        )));
    };
    if n == 0 || n >= sdfc_ir::limits::MAX_FIT_POINTS {
        return Err(Failure::usage(format!("--samples must be between 1 and {}", sdfc_ir::limits::MAX_FIT_POINTS - 1)));
    }
    let bytes = crate::cmd::verify::read_limited(file)?;
    let mesh = sdfc_mesh::read::read(&bytes, format).map_err(|e| Failure::user(format!("cannot read {}: {e}", file.display())))?;
    let points = sdfc_mesh::sample::surface_points(&mesh, n, 0x5eed);
    if points.is_empty() {
        return Err(Failure::user(format!("{} has no triangles with an area to sample", file.display())));
    }
    Ok(points)
}

/// Rewrites the scene file with `values` as the defaults of those params, formatted.
fn write_defaults(session: &Session, path: &std::path::Path, values: &[(String, f64)]) -> Result<(), Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| Failure::user(format!("cannot read {}: {e}", path.display())))?;
    let id = sdfc_syntax::FileId(0);
    let (file, diags) = sdfc_syntax::parser::parse(id, &text);
    if !diags.is_empty() {
        session.report(&diags);
        return Err(Failure::errors());
    }
    let mut edits: Vec<(usize, usize, String)> = vec![];
    for item in &file.items {
        if let sdfc_syntax::ast::ItemKind::Param { name, default, .. } = &item.kind
            && let Some((_, v)) = values.iter().find(|(n, _)| *n == name.node)
        {
            edits.push((default.span.start as usize, default.span.end as usize, format!("{v}")));
        }
    }
    let mut out = text.clone();
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    for (start, end, v) in edits {
        out.replace_range(start..end, &v);
    }
    let out = sdfc_syntax::format::format(id, &out).map_err(|diags| {
        session.report(&diags);
        Failure::errors()
    })?;
    crate::output::write_file(path, out.as_bytes()).map_err(Failure::user)
}
