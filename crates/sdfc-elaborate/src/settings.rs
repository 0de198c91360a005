//! The settings items: `material`, `param`, `camera`, `light`, `sky` and `render` blocks. Params and
//! render settings are compile-time constants checked against their ranges. Camera, light and
//! material fields may also depend on `time` and params (materials on the point `p` too): a
//! constant is checked against its range, a run-time value is taken into it inside its
//! expression (`max(x, 0)`, `clamp(x, 0, 1)`), so every back end computes the same value.

use super::names::{Binding, Implicit};
use super::{Elaborator, Value};
use sdfc_ir::builtins;
use sdfc_ir::expr::{Binary, ExprId, Exprs, Ternary};
use sdfc_ir::scene::*;
use sdfc_syntax::ast;
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, Span};
use std::collections::HashMap;

impl<'a, 'd> Elaborator<'a, 'd> {
    pub(super) fn const_num(&mut self, v: &Value, span: Span, what: &str) -> Option<f64> {
        match v {
            Value::Num(e) => match self.scene.exprs.as_const(*e) {
                Some(c) => Some(c),
                None => {
                    self.runtime_error(span, what);
                    None
                }
            },
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("{what} must be a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }

    pub(super) fn runtime_error(&mut self, span: Span, what: &str) {
        self.diags.push(
            Diagnostic::error("not-constant", format!("{what} must be known at compile time"))
                .at(span, "this depends on `time`, a `param` or `p`")
                .note("note: shape sizes, transforms, the camera, lights and materials may vary at run time; this may not"),
        );
    }

    pub(super) fn const_vec3(&mut self, v: &Value, span: Span, what: &str) -> Option<[f64; 3]> {
        let comps = self.to_vec3(v, span)?;
        let mut out = [0.0; 3];
        for (i, c) in comps.iter().enumerate() {
            match self.scene.exprs.as_const(*c) {
                Some(x) => out[i] = x,
                None => {
                    self.runtime_error(span, what);
                    return None;
                }
            }
        }
        Some(out)
    }

    /// A number that may depend on `time` and params (and on `p` where it is bound), taken into
    /// `lo..=hi` (`None`: unbounded): a constant outside is an error, a run-time value is clamped.
    fn runtime_num(&mut self, v: &Value, span: Span, what: &str, lo: Option<f64>, hi: Option<f64>) -> Option<ExprId> {
        let e = match v {
            Value::Num(e) => *e,
            Value::Error => return None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("{what} must be a number, found {t}")).at(span, format!("this is {t}")));
                return None;
            }
        };
        self.into_range(e, span, what, lo, hi)
    }

    fn into_range(&mut self, e: ExprId, span: Span, what: &str, lo: Option<f64>, hi: Option<f64>) -> Option<ExprId> {
        if let Some(x) = self.scene.exprs.as_const(e) {
            let below = lo.is_some_and(|lo| x < lo);
            let above = hi.is_some_and(|hi| x > hi);
            if below || above || x.is_nan() {
                let must = match (lo, hi) {
                    (Some(lo), Some(hi)) => format!("between {lo} and {hi}"),
                    (Some(0.0), None) => "0 or more".to_string(),
                    (Some(lo), None) => format!("at least {lo}"),
                    (None, Some(hi)) => format!("at most {hi}"),
                    (None, None) => "a number".to_string(),
                };
                self.diags.push(Diagnostic::error("range", format!("{what} must be {must}, found {x}")).at(span, "out of range"));
                return None;
            }
            return Some(e);
        }
        let ex = &mut self.scene.exprs;
        Some(match (lo, hi) {
            (Some(lo), Some(hi)) => {
                let (l, h) = (ex.constant(lo), ex.constant(hi));
                ex.ternary(Ternary::Clamp, e, l, h)
            }
            (Some(lo), None) => {
                let l = ex.constant(lo);
                ex.binary(Binary::Max, e, l)
            }
            (None, Some(hi)) => {
                let h = ex.constant(hi);
                ex.binary(Binary::Min, e, h)
            }
            (None, None) => e,
        })
    }

    /// A vec3 (or a number, broadcast) that may depend on `time` and params, each component
    /// taken into `lo..` like [`Self::runtime_num`].
    fn runtime_vec3(&mut self, v: &Value, span: Span, what: &str, lo: Option<f64>) -> Option<V3> {
        let comps = self.to_vec3(v, span)?;
        let mut out = comps;
        for (i, c) in comps.iter().enumerate() {
            out[i] = self.into_range(*c, span, what, lo, None)?;
        }
        Some(out)
    }

    pub(super) fn fields<'f>(&mut self, fields: &'f [ast::Setting], keys: &[&str], block: &str) -> Vec<(&'f ast::Setting, Value)> {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        let mut out = vec![];
        for f in fields {
            if !keys.contains(&f.key.node.as_str()) {
                let mut d = Diagnostic::error("unknown-name", format!("`{}` is not a setting of `{block}`", f.key.node))
                    .at(f.key.span, "unknown setting");
                if let Some(s) = did_you_mean(&f.key.node, keys.iter().copied()) {
                    d = d.note(format!("help: did you mean `{s}`?"));
                } else {
                    d = d.note(format!("note: `{block}` takes {}", keys.join(", ")));
                }
                self.diags.push(d);
                continue;
            }
            if let Some(prev) = seen.insert(&f.key.node, f.key.span) {
                self.diags.push(
                    Diagnostic::error("duplicate", format!("`{}` is set twice", f.key.node))
                        .at(f.key.span, "second setting")
                        .with(prev, "first setting"),
                );
                continue;
            }
            let v = self.expr(&f.value);
            out.push((f, v));
        }
        out
    }

    pub(super) fn material_item(&mut self, name: &'a ast::Ident, fields: &[ast::Setting]) {
        let mut m = Material::constant(&mut self.scene.exprs, Some(name.node.clone()), &MaterialAt::default());
        // Material fields see the point `p`, in the coordinates of the shape the material is
        // given to: a texture.
        let values = self.with_point_values(|el| el.fields(fields, builtins::MATERIAL_KEYS, "material"));
        for (f, v) in values {
            let span = f.value.span;
            match f.key.node.as_str() {
                "color" => m.color = self.runtime_vec3(&v, span, "a material colour", Some(0.0)).unwrap_or(m.color),
                "emission" => m.emission = self.runtime_vec3(&v, span, "a material emission", Some(0.0)).unwrap_or(m.emission),
                "roughness" => m.roughness = self.runtime_num(&v, span, "roughness", Some(0.0), Some(1.0)).unwrap_or(m.roughness),
                "metallic" => m.metallic = self.runtime_num(&v, span, "metallic", Some(0.0), Some(1.0)).unwrap_or(m.metallic),
                _ => {}
            }
        }
        let id = MaterialId(self.scene.materials.len() as u32);
        self.scene.materials.push(m);
        self.materials_by_name.insert(&name.node, id);
    }

    /// A colour given by `.color(c)`: an anonymous material, one per distinct colour.
    pub(super) fn color_material(&mut self, v: &Value, span: Span) -> Option<MaterialId> {
        let c = self.runtime_vec3(v, span, "a colour", Some(0.0))?;
        let wanted = Material { color: c, ..Material::constant(&mut self.scene.exprs, None, &MaterialAt::default()) };
        Some(match self.scene.materials.iter().skip(1).position(|m| *m == wanted) {
            Some(i) => MaterialId(i as u32 + 1),
            None => {
                self.scene.materials.push(wanted);
                MaterialId(self.scene.materials.len() as u32 - 1)
            }
        })
    }

    pub(super) fn param_item(&mut self, name: &'a ast::Ident, default: &ast::Expr, min: &ast::Expr, max: &ast::Expr) {
        let dv = self.expr(default);
        let lo = self.expr(min);
        let hi = self.expr(max);
        let (Some(d), Some(lo), Some(hi)) = (
            self.const_num(&dv, default.span, "a param's default"),
            self.const_num(&lo, min.span, "a param's range"),
            self.const_num(&hi, max.span, "a param's range"),
        ) else {
            return;
        };
        if lo > hi {
            self.diags.push(
                Diagnostic::error("range", format!("the range {lo}..{hi} of `{}` is empty", name.node))
                    .at(min.span.to(max.span), "lower end above upper end"),
            );
            return;
        }
        if d < lo || d > hi {
            self.diags.push(
                Diagnostic::error("range", format!("the default {d} of `{}` is outside its range {lo}..{hi}", name.node))
                    .at(default.span, "outside the range")
                    .with(min.span.to(max.span), "the range"),
            );
            return;
        }
        let index = self.scene.params.len() as u32;
        self.scene.params.push(Param { name: name.node.clone(), default: d, min: lo, max: hi, span: name.span });
        self.params.insert(&name.node, index);
    }

    pub(super) fn camera_item(&mut self, fields: &[ast::Setting]) {
        for (f, v) in self.fields(fields, builtins::CAMERA_KEYS, "camera") {
            let span = f.value.span;
            let cam = self.scene.camera.clone();
            match f.key.node.as_str() {
                "position" => self.scene.camera.position = self.runtime_vec3(&v, span, "the camera position", None).unwrap_or(cam.position),
                "target" => self.scene.camera.target = self.runtime_vec3(&v, span, "the camera target", None).unwrap_or(cam.target),
                "up" => self.scene.camera.up = self.runtime_vec3(&v, span, "the camera's up", None).unwrap_or(cam.up),
                "fov" => {
                    let (lo, hi) = (sdfc_ir::camera::FOV_MIN, sdfc_ir::camera::FOV_MAX);
                    self.scene.camera.fov = self.runtime_num(&v, span, "fov (degrees)", Some(lo), Some(hi)).unwrap_or(cam.fov)
                }
                key @ ("aperture" | "focus" | "orthographic") => {
                    let what = match key {
                        "aperture" => "a camera's aperture",
                        "focus" => "a camera's focus distance",
                        _ => "an orthographic camera's view height",
                    };
                    let Some(x) = self.const_num(&v, span, what) else { continue };
                    let bad = if key == "aperture" { x < 0.0 } else { x <= 0.0 };
                    if bad {
                        let must = if key == "aperture" { "must not be negative" } else { "must be positive" };
                        self.diags.push(Diagnostic::error("range", format!("{what} {must}, found {x}")).at(span, "out of range"));
                        continue;
                    }
                    let lens = &mut self.scene.camera.lens;
                    match key {
                        "aperture" => lens.aperture = x,
                        "focus" => lens.focus = Some(x),
                        _ => lens.ortho = x,
                    }
                }
                _ => {}
            }
        }
        // A moving camera is checked at every frame it is drawn at.
        if !self.scene.camera.moves(&self.scene.exprs) && self.scene.view_at(0.0, &[]).is_degenerate() {
            self.diags.push(
                Diagnostic::error("camera", "the camera's position, target and up do not define a view")
                    .at(fields.first().map_or(Span::default(), |f| f.key.span), "in this camera")
                    .note("note: target must differ from position, and up must not be parallel to the view direction"),
            );
        }
    }

    /// `sky { zenith, horizon, ground }` (a gradient) or `sky { color }` (any colour expression of
    /// the unit direction `d`), lowered to one colour expression of `d`:
    /// `horizon + (zenith - horizon) · max(d.y, 0) + (ground - horizon) · max(-d.y, 0)`.
    pub(super) fn sky_item(&mut self, fields: &[ast::Setting], span: Span) {
        let d: Vec<ExprId> = (0..3).map(|i| self.scene.exprs.point(i)).collect();
        self.locals.push(Binding::Implicit(Implicit::Direction), Value::Vec(d));
        let values = self.fields(fields, builtins::SKY_KEYS, "sky");
        self.locals.pop();
        let linear = |ex: &mut Exprs, c: [f64; 3]| c.map(|x| ex.constant(sdfc_ir::shading::srgb_to_linear(x)));
        let mut zenith = linear(&mut self.scene.exprs, [0.36, 0.55, 0.85]);
        let mut horizon = linear(&mut self.scene.exprs, [0.82, 0.86, 0.9]);
        let mut ground = linear(&mut self.scene.exprs, [0.3, 0.28, 0.26]);
        let (mut gradient, mut color) = (None, None);
        for (f, v) in values {
            let vs = f.value.span;
            let Some(c) = self.runtime_vec3(&v, vs, "a sky colour", Some(0.0)) else { continue };
            match f.key.node.as_str() {
                "zenith" => zenith = c,
                "horizon" => horizon = c,
                "ground" => ground = c,
                _ => {
                    color = Some((c, f.key.span));
                    continue;
                }
            }
            gradient.get_or_insert(f.key.span);
        }
        let sky = match (color, gradient) {
            (Some((_, cs)), Some(gs)) => {
                self.diags.push(
                    Diagnostic::error(
                        "sky",
                        "a sky is a gradient (`zenith`, `horizon`, `ground`) or a `color` of the direction `d`, not both",
                    )
                    .at(cs, "a colour")
                    .with(gs, "a gradient"),
                );
                return;
            }
            (Some((c, _)), None) => c,
            _ => {
                let ex = &mut self.scene.exprs;
                let zero = ex.constant(0.0);
                let y = ex.point(1);
                let up = ex.binary(Binary::Max, y, zero);
                let ny = ex.neg(y);
                let down = ex.binary(Binary::Max, ny, zero);
                std::array::from_fn(|i| {
                    let dz = ex.sub(zenith[i], horizon[i]);
                    let dg = ex.sub(ground[i], horizon[i]);
                    let a = ex.mul(dz, up);
                    let b = ex.mul(dg, down);
                    let s = ex.add(horizon[i], a);
                    ex.add(s, b)
                })
            }
        };
        let _ = span;
        self.scene.sky = Some(sky);
    }

    /// A `volume { … }` (book: Volumes): the box it fills is required, because its density is an
    /// expression of `p` that nothing else bounds.
    pub(super) fn volume_item(&mut self, fields: &[ast::Setting], span: Span) {
        use sdfc_ir::volume::{G_LIMIT, MAX_VOLUMES, Volume};
        let p: Vec<ExprId> = (0..3).map(|i| self.scene.exprs.point(i)).collect();
        self.locals.push(Binding::Implicit(Implicit::Point), Value::Vec(p));
        let values = self.fields(fields, builtins::VOLUME_KEYS, "volume");
        self.locals.pop();
        let ex = &mut self.scene.exprs;
        let (one, zero) = (ex.constant(1.0), ex.constant(0.0));
        let mut v = Volume {
            density: one,
            absorption: zero,
            scattering: one,
            albedo: [one; 3],
            emission: [zero; 3],
            anisotropy: zero,
            shape: None,
            center: [0.0; 3],
            half: [0.0; 3],
            falloff: 0.0,
            step: 0.0,
            span,
        };
        let (mut size, mut step, mut emission, mut strength, mut center) = (None, None, None, None, None);
        let mut ok = true;
        for (f, value) in values {
            let vs = f.value.span;
            let got = match f.key.node.as_str() {
                "density" => self.runtime_num(&value, vs, "a volume's density", Some(0.0), None).map(|e| v.density = e),
                "absorption" => self.runtime_num(&value, vs, "`absorption`", Some(0.0), None).map(|e| v.absorption = e),
                "scattering" => self.runtime_num(&value, vs, "`scattering`", Some(0.0), None).map(|e| v.scattering = e),
                "color" => self.runtime_vec3(&value, vs, "a volume's colour", Some(0.0)).map(|c| v.albedo = c),
                "emission" => self.runtime_vec3(&value, vs, "a volume's emission", Some(0.0)).map(|c| emission = Some(c)),
                "emission_strength" => self.runtime_num(&value, vs, "`emission_strength`", Some(0.0), None).map(|e| strength = Some(e)),
                "anisotropy" => self.runtime_num(&value, vs, "`anisotropy`", Some(-G_LIMIT), Some(G_LIMIT)).map(|e| v.anisotropy = e),
                "center" => self.const_vec3(&value, vs, "a volume's `center`").map(|c| center = Some(c)),
                "shape" => match value {
                    Value::Shape(n) => {
                        v.shape = Some(n);
                        Some(())
                    }
                    Value::Error => None,
                    other => {
                        let t = other.type_name();
                        let mut d = Diagnostic::error("type", format!("a volume's `shape` must be a shape, found {t}"))
                            .at(vs, format!("this is {t}"));
                        if matches!(other, Value::Profile(_)) {
                            d = d.note("help: lift the profile into a solid with `.extrude(height)` or `.revolve(offset)`");
                        }
                        self.diags.push(d);
                        None
                    }
                },
                "size" => match self.const_vec3(&value, vs, "a volume's `size`") {
                    Some(s) if s.iter().all(|&x| x > 0.0 && x.is_finite()) => {
                        size = Some(s);
                        Some(())
                    }
                    Some(s) => {
                        self.diags.push(
                            Diagnostic::error(
                                "range",
                                format!("a volume's `size` must be more than 0 on every axis, found [{}, {}, {}]", s[0], s[1], s[2]),
                            )
                            .at(vs, "the box the medium fills"),
                        );
                        None
                    }
                    None => None,
                },
                "falloff" => match self.const_num(&value, vs, "`falloff`") {
                    Some(x) if x >= 0.0 => {
                        v.falloff = x;
                        Some(())
                    }
                    Some(x) => {
                        self.diags
                            .push(Diagnostic::error("range", format!("`falloff` must be 0 or more, found {x}")).at(vs, "out of range"));
                        None
                    }
                    None => None,
                },
                _ => match self.const_num(&value, vs, "a volume's `step`") {
                    Some(x) if x > 0.0 && x.is_finite() => {
                        step = Some(x);
                        Some(())
                    }
                    Some(x) => {
                        self.diags.push(
                            Diagnostic::error("range", format!("a volume's `step` must be more than 0, found {x}"))
                                .at(vs, "the distance between samples")
                                .note("help: leave it out for the default: the box's diagonal / 128"),
                        );
                        None
                    }
                    None => None,
                },
            };
            ok &= got.is_some();
        }
        // A shape bounds the medium by its box, unless a box is given too.
        if size.is_none()
            && ok
            && let Some(n) = v.shape
        {
            let b = sdfc_ir::bounds::node_bounds(&self.scene)[n.0 as usize];
            if b.is_finite() && !b.is_empty() {
                center.get_or_insert([0, 1, 2].map(|i| 0.5 * (b.min[i] + b.max[i])));
                size = Some([0, 1, 2].map(|i| (b.max[i] - b.min[i]).max(1e-6)));
            } else {
                self.diags.push(
                    Diagnostic::error("volume", "this volume's shape is unbounded, so it cannot bound the medium")
                        .at(span, "give it a box")
                        .note("help: add `center: [x, y, z], size: [w, h, d]`"),
                );
                return;
            }
        }
        v.center = center.unwrap_or([0.0; 3]);
        let Some(size) = size else {
            if ok {
                self.diags.push(
                    Diagnostic::error("volume", "a volume needs a `size`: the box it fills")
                        .at(span, "this volume has no bounds")
                        .note("help: or fill a shape: `shape: sphere(1).translate([0, 2, 0])`")
                        .note("note: its density is an expression of `p` that may be everywhere above 0; the box bounds what the tracer marches")
                        .note("help: add `center: [x, y, z], size: [w, h, d]`"),
                );
            }
            return;
        };
        if !ok {
            return;
        }
        v.half = size.map(|s| 0.5 * s);
        v.step = step.unwrap_or_else(|| (size[0] * size[0] + size[1] * size[1] + size[2] * size[2]).sqrt() / 128.0);
        let ex = &mut self.scene.exprs;
        let strength = strength.unwrap_or(one);
        v.emission = emission.map_or([zero; 3], |c| c.map(|x| ex.mul(x, strength)));
        if self.scene.volumes.len() >= MAX_VOLUMES {
            self.diags.push(
                Diagnostic::error("limit", format!("a scene has at most {MAX_VOLUMES} volumes"))
                    .at(span, "one too many")
                    .note("help: add the densities of several media in one volume"),
            );
            return;
        }
        self.scene.volumes.push(v);
    }

    pub(super) fn light_item(&mut self, fields: &[ast::Setting], span: Span) {
        let mut light = Light::default_light(&mut self.scene.exprs);
        let mut kind = None;
        for (f, v) in self.fields(fields, builtins::LIGHT_KEYS, "light") {
            let vs = f.value.span;
            match f.key.node.as_str() {
                "direction" | "position" => {
                    if kind.is_some() {
                        self.diags.push(
                            Diagnostic::error("light", "a light has either a `direction` or a `position`, not both")
                                .at(f.key.span, "second one"),
                        );
                        continue;
                    }
                    let what = if f.key.node == "direction" { "a light's direction" } else { "a light's position" };
                    if let Some(x) = self.runtime_vec3(&v, vs, what, None) {
                        if f.key.node == "direction" {
                            let c = x.map(|e| self.scene.exprs.as_const(e));
                            if let [Some(a), Some(b), Some(c)] = c
                                && (a * a + b * b + c * c).sqrt() <= sdfc_ir::shading::DIRECTION_MIN
                            {
                                self.diags.push(Diagnostic::error("light", "a light's direction must not be zero").at(vs, "zero vector"));
                            }
                            kind = Some(LightKind::Directional(x));
                        } else {
                            kind = Some(LightKind::Point(x));
                        }
                    }
                }
                "color" => light.color = self.runtime_vec3(&v, vs, "a light's colour", Some(0.0)).unwrap_or(light.color),
                "intensity" => {
                    light.intensity = self.runtime_num(&v, vs, "a light's intensity", Some(0.0), None).unwrap_or(light.intensity)
                }
                "shadow" => {
                    if let Some(x) = self.const_num(&v, vs, "a light's shadow sharpness") {
                        if x < 0.0 {
                            self.diags.push(Diagnostic::error("range", "shadow must be 0 (off) or positive").at(vs, "negative"));
                        } else {
                            light.shadow = x;
                        }
                    }
                }
                _ => {}
            }
        }
        // A direction or position that failed is reported already.
        let placed = fields.iter().any(|f| f.key.node == "direction" || f.key.node == "position");
        match kind {
            Some(k) => light.kind = k,
            None if placed => {}
            None => {
                self.diags.push(
                    Diagnostic::error("light", "a light needs a `direction` (directional) or a `position` (point light)")
                        .at(span, "this light has neither"),
                );
            }
        }
        self.scene.lights.push(light);
    }

    pub(super) fn render_item(&mut self, fields: &[ast::Setting]) {
        for (f, v) in self.fields(fields, builtins::RENDER_KEYS, "render") {
            let vs = f.value.span;
            let key = f.key.node.as_str();
            match key {
                "mesh_cells" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    let (lo, hi) = (2 * sdfc_ir::imported::grid::BRICK as u32, sdfc_ir::limits::MAX_MESH_CELLS);
                    if x.fract() != 0.0 || x < lo as f64 || x > hi as f64 {
                        self.diags.push(
                            Diagnostic::error("range", format!("mesh_cells must be a whole number from {lo} to {hi}, found {x}"))
                                .at(vs, "out of range"),
                        );
                        continue;
                    }
                    self.scene.render.mesh_cells = x as u32;
                }
                "width" | "height" | "samples" | "max_steps" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    let max = match key {
                        "samples" => sdfc_ir::limits::MAX_SAMPLES,
                        "max_steps" => sdfc_ir::limits::MAX_STEPS,
                        _ => sdfc_ir::limits::MAX_IMAGE_SIDE,
                    } as f64;
                    if x.fract() != 0.0 || x < 1.0 || x > max {
                        self.diags.push(
                            Diagnostic::error("range", format!("{key} must be a whole number from 1 to {max}, found {x}"))
                                .at(vs, "out of range"),
                        );
                        continue;
                    }
                    let r = &mut self.scene.render;
                    let x = x as u32;
                    match key {
                        "width" => r.width = x,
                        "height" => r.height = x,
                        "samples" => r.samples = x,
                        _ => r.max_steps = x,
                    }
                }
                "max_distance" | "epsilon" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    if x <= 0.0 {
                        self.diags.push(Diagnostic::error("range", format!("{key} must be positive, found {x}")).at(vs, "out of range"));
                        continue;
                    }
                    if key == "epsilon" { self.scene.render.epsilon = x } else { self.scene.render.max_distance = x }
                }
                "fog" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    if x < 0.0 {
                        self.diags.push(Diagnostic::error("range", "fog must not be negative").at(vs, "negative"));
                        continue;
                    }
                    self.scene.render.fog = x;
                }
                "shutter" => {
                    let Some(x) = self.const_num(&v, vs, "the shutter (seconds)") else { continue };
                    if x < 0.0 {
                        self.diags.push(Diagnostic::error("range", "the shutter must not be negative").at(vs, "negative"));
                        continue;
                    }
                    self.scene.render.shutter = x;
                }
                "background" => {
                    if let Some(c) = self.const_vec3(&v, vs, "the background colour") {
                        self.scene.render.background = c;
                    }
                }
                "ao" => match v {
                    Value::Bool(b) => self.scene.render.ao = b,
                    Value::Error => {}
                    other => {
                        let t = other.type_name();
                        self.diags
                            .push(Diagnostic::error("type", format!("ao must be `true` or `false`, found {t}")).at(vs, "not a boolean"));
                    }
                },
                _ => {}
            }
        }
    }
}
