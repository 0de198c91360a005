//! Elaboration: ASTs of a program's files to the scene IR.
//!
//! This is name resolution, type checking and compile-time evaluation in one walk: `let`, `fn`
//! and `for` are evaluated away, arguments are bound to the tables in [`crate::builtins`], and
//! what is left is a shape DAG whose numbers are (folded) expressions. Errors never stop the walk:
//! a failed expression becomes [`Value::Error`], which is silently accepted everywhere, so each
//! mistake is reported once.
//!
//! Files come from a [`SourceLoader`] supplied by the driver, which keeps this crate free of IO.

use crate::builtins::{self, ArgTy, ParamSpec};
use crate::expr::{Binary, ExprId, Ternary, Unary};
use crate::scene::*;
use sdfc_syntax::ast::{self, BinOp, BlockItem, ExprKind, ItemKind};
use sdfc_syntax::diagnostic::did_you_mean;
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::{HashMap, HashSet};

/// Limits that keep every input bounded (documented in the book's limits table).
pub mod limits {
    /// Shapes produced by unrolling `for` loops, in total.
    pub const MAX_UNROLLED_SHAPES: usize = 100_000;
    /// Nested `import`s.
    pub const MAX_IMPORT_DEPTH: usize = 64;
    /// Nested `fn` calls (a recursive `fn` has no base case in this language).
    pub const MAX_CALL_DEPTH: usize = 64;
    /// Shape nodes in one scene.
    pub const MAX_NODES: usize = 1_000_000;
}

/// Reads imported files for the elaborator. `load` resolves `path` relative to the file `from`
/// and returns the file's id and text. The same file must always get the same id.
pub trait SourceLoader {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String>;
}

/// A loader for programs without imports (and tests): every import fails.
pub struct NoImports;
impl SourceLoader for NoImports {
    fn load(&mut self, _from: FileId, path: &str) -> Result<(FileId, String), String> {
        Err(format!("imports are not available here (`{path}`)"))
    }
}

/// The result of elaboration: the scene when there were no errors, and all diagnostics.
pub struct Elaborated {
    pub scene: Option<Scene>,
    pub diagnostics: Vec<Diagnostic>,
    /// The files that were read (the main file first), for watch mode and error rendering.
    pub files: Vec<FileId>,
}

/// Parses `src` (file `main`) and everything it imports, and elaborates the program.
pub fn elaborate(main: FileId, src: &str, loader: &mut dyn SourceLoader) -> Elaborated {
    let mut diags = Vec::new();
    let (ast, d) = sdfc_syntax::parse(main, src);
    diags.extend(d);
    let mut files = vec![(main, ast)];
    let mut index = HashMap::new();
    index.insert(main, 0usize);
    let mut chain = vec![main];
    load_imports(0, &mut files, &mut index, &mut chain, &mut vec![], loader, &mut diags);
    let file_ids = files.iter().map(|(f, _)| *f).collect();
    // After a syntax error the AST is partial: a missing scene or an unused name is then most
    // likely a consequence, not a second mistake, so those reports are held back.
    let syntax_errors = sdfc_syntax::diagnostic::has_errors(&diags);
    let mut el = Elaborator::new(&files, &mut diags);
    el.quiet_cascades = syntax_errors;
    el.run();
    let scene = el.finish();
    // Reading order: by file, then position; diagnostics without a span keep their place at the end.
    diags.sort_by_key(|d| d.primary_span().map_or((u32::MAX, u32::MAX), |s| (s.file.0, s.start)));
    let ok = !sdfc_syntax::diagnostic::has_errors(&diags);
    Elaborated { scene: if ok { scene } else { None }, diagnostics: diags, files: file_ids }
}

fn load_imports(
    at: usize,
    files: &mut Vec<(FileId, ast::File)>,
    index: &mut HashMap<FileId, usize>,
    chain: &mut Vec<FileId>,
    chain_spans: &mut Vec<Span>,
    loader: &mut dyn SourceLoader,
    diags: &mut Vec<Diagnostic>,
) {
    let from = files[at].0;
    let imports: Vec<_> = files[at]
        .1
        .items
        .iter()
        .filter_map(|i| match &i.kind {
            ItemKind::Import { path } => Some(path.clone()),
            _ => None,
        })
        .collect();
    for path in imports {
        let with_chain = |mut d: Diagnostic, spans: &[Span]| {
            for s in spans.iter().rev() {
                d = d.with(*s, "imported from here");
            }
            d
        };
        if chain.len() > limits::MAX_IMPORT_DEPTH {
            diags.push(with_chain(
                Diagnostic::error("limit", format!("imports nested deeper than {}", limits::MAX_IMPORT_DEPTH))
                    .at(path.span, "this import is too deep"),
                chain_spans,
            ));
            return;
        }
        match loader.load(from, &path.node) {
            Err(msg) => diags.push(with_chain(
                Diagnostic::error("import", format!("cannot import \"{}\": {msg}", path.node))
                    .at(path.span, "this file cannot be read")
                    .note("note: import paths are relative to the importing file"),
                chain_spans,
            )),
            Ok((id, text)) => {
                if chain.contains(&id) {
                    diags.push(with_chain(
                        Diagnostic::error("import-cycle", format!("import cycle: \"{}\" is already being imported", path.node))
                            .at(path.span, "this import closes the cycle")
                            .note("note: a file cannot import itself, directly or through other files"),
                        chain_spans,
                    ));
                    continue;
                }
                if index.contains_key(&id) {
                    continue;
                }
                let (ast, d) = sdfc_syntax::parse(id, &text);
                diags.extend(d);
                files.push((id, ast));
                let new_at = files.len() - 1;
                index.insert(id, new_at);
                chain.push(id);
                chain_spans.push(path.span);
                load_imports(new_at, files, index, chain, chain_spans, loader, diags);
                chain.pop();
                chain_spans.pop();
            }
        }
    }
}

/// A value during elaboration.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Num(ExprId),
    /// 2 to 4 components.
    Vec(Vec<ExprId>),
    Bool(bool),
    Shape(NodeId),
    Material(MaterialId),
    /// An expression that failed; its error is already reported.
    Error,
}

impl Value {
    fn type_name(&self) -> &'static str {
        match self {
            Value::Num(_) => "a number",
            Value::Vec(v) if v.len() == 3 => "a vec3",
            Value::Vec(v) if v.len() == 2 => "a vec2",
            Value::Vec(_) => "a vec4",
            Value::Bool(_) => "a boolean",
            Value::Shape(_) => "a shape",
            Value::Material(_) => "a material",
            Value::Error => "an error",
        }
    }
}

#[derive(Clone, Copy)]
enum GlobalKind {
    Let,
    Fn,
    Param,
    Material,
}

#[derive(Clone, Copy)]
struct Global<'a> {
    kind: GlobalKind,
    item: &'a ast::Item,
}

enum LetState {
    InProgress,
    Done(Value),
}

struct Elaborator<'a, 'd> {
    files: &'a [(FileId, ast::File)],
    diags: &'d mut Vec<Diagnostic>,
    globals: HashMap<&'a str, Global<'a>>,
    lets: HashMap<&'a str, LetState>,
    params: HashMap<&'a str, u32>,
    materials_by_name: HashMap<&'a str, MaterialId>,
    used: HashSet<&'a str>,
    locals: Vec<(String, Value)>,
    call_depth: usize,
    /// Shapes produced inside `for` loops so far, and how deep in loops the walk is.
    unrolled: usize,
    loop_depth: usize,
    unroll_reported: bool,
    scene: Scene,
    root: Option<NodeId>,
    quiet_cascades: bool,
}

impl<'a, 'd> Elaborator<'a, 'd> {
    fn new(files: &'a [(FileId, ast::File)], diags: &'d mut Vec<Diagnostic>) -> Self {
        let scene = Scene {
            exprs: Default::default(),
            nodes: vec![],
            root: NodeId(0),
            materials: vec![Material::default()],
            params: vec![],
            camera: Camera::default(),
            lights: vec![],
            render: RenderSettings::default(),
            uses_time: false,
        };
        Elaborator {
            files,
            diags,
            globals: HashMap::new(),
            lets: HashMap::new(),
            params: HashMap::new(),
            materials_by_name: HashMap::new(),
            used: HashSet::new(),
            locals: vec![],
            call_depth: 0,
            unrolled: 0,
            loop_depth: 0,
            unroll_reported: false,
            scene,
            root: None,
            quiet_cascades: false,
        }
    }

    fn error(&mut self, d: Diagnostic) -> Value {
        self.diags.push(d);
        Value::Error
    }

    fn push_node(&mut self, kind: NodeKind, span: Span) -> NodeId {
        let id = NodeId(self.scene.nodes.len() as u32);
        self.scene.nodes.push(Node { kind, span });
        id
    }

    fn run(&mut self) {
        // Global names, imported files included.
        for (_, file) in self.files.iter() {
            for item in &file.items {
                let (name, kind) = match &item.kind {
                    ItemKind::Let { name, .. } => (name, GlobalKind::Let),
                    ItemKind::Fn { name, .. } => (name, GlobalKind::Fn),
                    ItemKind::Param { name, .. } => (name, GlobalKind::Param),
                    ItemKind::Material { name, .. } => (name, GlobalKind::Material),
                    _ => continue,
                };
                if builtins::CONSTANTS.contains(&name.node.as_str()) || name.node == "p" {
                    self.diags.push(
                        Diagnostic::error("duplicate", format!("`{}` is a built-in name and cannot be redefined", name.node))
                            .at(name.span, "choose another name"),
                    );
                    continue;
                }
                if let Some(prev) = self.globals.get(name.node.as_str()) {
                    let prev_span = item_name_span(prev.item);
                    self.diags.push(
                        Diagnostic::error("duplicate", format!("`{}` is defined twice", name.node))
                            .at(name.span, "second definition")
                            .with(prev_span, "first definition")
                            .note("note: top-level names must be unique, imported ones included"),
                    );
                    continue;
                }
                self.globals.insert(&name.node, Global { kind, item });
            }
        }
        // Materials and params first: they are values that other items refer to.
        for (_, file) in self.files {
            for item in &file.items {
                match &item.kind {
                    ItemKind::Material { name, fields } => self.material_item(name, fields),
                    ItemKind::Param { name, default, min, max } => self.param_item(name, default, min, max),
                    _ => {}
                }
            }
        }
        // The main file's settings and scene; imported files contribute only names.
        let main = &self.files[0].1;
        let mut scene_item: Option<&ast::Item> = None;
        let mut camera_seen: Option<Span> = None;
        let mut render_seen: Option<Span> = None;
        for item in &main.items {
            match &item.kind {
                ItemKind::Camera { fields } => {
                    if let Some(prev) = camera_seen {
                        self.diags.push(
                            Diagnostic::error("duplicate", "a program has at most one `camera` block")
                                .at(item.span, "second camera")
                                .with(prev, "first camera"),
                        );
                    }
                    camera_seen = Some(item.span);
                    self.camera_item(fields);
                }
                ItemKind::Light { fields } => self.light_item(fields, item.span),
                ItemKind::Render { fields } => {
                    if let Some(prev) = render_seen {
                        self.diags.push(
                            Diagnostic::error("duplicate", "a program has at most one `render` block")
                                .at(item.span, "second render block")
                                .with(prev, "first render block"),
                        );
                    }
                    render_seen = Some(item.span);
                    self.render_item(fields);
                }
                ItemKind::Scene { .. } => {
                    if let Some(prev) = scene_item {
                        self.diags.push(
                            Diagnostic::error("duplicate", "a program has exactly one `scene` block")
                                .at(item.span, "second scene")
                                .with(prev.span, "first scene"),
                        );
                    } else {
                        scene_item = Some(item);
                    }
                }
                _ => {}
            }
        }
        if self.scene.lights.is_empty() {
            self.scene.lights.push(Light::default());
        }
        // Every let is evaluated (and checked) even when the scene does not use it.
        // In source order, so that diagnostics come out the same on every run.
        let mut lets: Vec<(&'a str, &'a ast::Item)> =
            self.globals.iter().filter(|(_, g)| matches!(g.kind, GlobalKind::Let)).map(|(n, g)| (*n, g.item)).collect();
        lets.sort_by_key(|(_, item)| (item.span.file, item.span.start));
        for (name, item) in lets {
            self.global_let(name, item);
        }
        match scene_item {
            Some(item) => {
                let ItemKind::Scene { body } = &item.kind else { unreachable!() };
                let children = self.block_shapes(body);
                let root = self.union_of(children, item.span);
                self.root = Some(root);
            }
            None if self.quiet_cascades => {}
            None => {
                let end = main.items.last().map_or(Span::new(self.files[0].0, 0..0), |i| i.span);
                self.diags.push(
                    Diagnostic::error("no-scene", "the program has no `scene` block")
                        .at(Span { start: end.end, ..end }, "expected a `scene { … }` block in this file")
                        .note("help: add `scene { sphere(1) }`"),
                );
            }
        }
        self.unused_warnings();
    }

    /// `round` and `onion` assume an exact distance: on a bound they give a different shape.
    fn bound_warnings(&mut self) {
        let exact = crate::lipschitz::node_exact(&self.scene);
        for node in &self.scene.nodes {
            let (child, what) = match &node.kind {
                NodeKind::Round { child, .. } => (*child, "round"),
                NodeKind::Onion { child, .. } => (*child, "onion"),
                _ => continue,
            };
            if !exact[child.0 as usize] {
                self.diags.push(
                    Diagnostic::warning("bound", format!("`.{what}` applied to a shape whose distance is only a bound"))
                        .at(node.span, "the result is not an offset surface of this shape")
                        .note("note: twist, bend, non-uniform scale, displace, fields and some primitives give bounds, not exact distances"),
                );
            }
        }
    }

    fn unused_warnings(&mut self) {
        if self.quiet_cascades {
            return;
        }
        let main_items = &self.files[0].1.items;
        for item in main_items {
            let (name, what) = match &item.kind {
                ItemKind::Let { name, .. } => (name, "let"),
                ItemKind::Fn { name, .. } => (name, "fn"),
                _ => continue,
            };
            if !self.used.contains(name.node.as_str()) && !name.node.starts_with('_') {
                self.diags.push(
                    Diagnostic::warning("unused", format!("unused {what} `{}`", name.node))
                        .at(name.span, "never used")
                        .note("help: remove it, or start its name with `_`"),
                );
            }
        }
    }

    fn finish(mut self) -> Option<Scene> {
        let root = self.root?;
        self.bound_warnings();
        // Keep the root last (scene invariant): it is, since it was built last.
        debug_assert_eq!(root.0 as usize, self.scene.nodes.len() - 1);
        self.scene.root = root;
        Some(self.scene)
    }

    // ---- items ----

    fn const_num(&mut self, v: &Value, span: Span, what: &str) -> Option<f64> {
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

    fn runtime_error(&mut self, span: Span, what: &str) {
        self.diags.push(
            Diagnostic::error("not-constant", format!("{what} must be known at compile time"))
                .at(span, "this depends on `time`, a `param` or `p`")
                .note("note: only shape sizes and transforms may vary at run time"),
        );
    }

    fn const_vec3(&mut self, v: &Value, span: Span, what: &str) -> Option<[f64; 3]> {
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

    fn fields<'f>(&mut self, fields: &'f [ast::Field], keys: &[&str], block: &str) -> Vec<(&'f ast::Field, Value)> {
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

    fn material_item(&mut self, name: &'a ast::Ident, fields: &[ast::Field]) {
        let mut m = Material { name: Some(name.node.clone()), ..Material::default() };
        for (f, v) in self.fields(fields, builtins::MATERIAL_KEYS, "material") {
            let span = f.value.span;
            match f.key.node.as_str() {
                "color" => m.color = self.const_vec3(&v, span, "a material colour").unwrap_or(m.color),
                "emission" => m.emission = self.const_vec3(&v, span, "a material emission").unwrap_or(m.emission),
                "roughness" => m.roughness = self.unit_interval(&v, span, "roughness").unwrap_or(m.roughness),
                "metallic" => m.metallic = self.unit_interval(&v, span, "metallic").unwrap_or(m.metallic),
                _ => {}
            }
        }
        let id = MaterialId(self.scene.materials.len() as u32);
        self.scene.materials.push(m);
        self.materials_by_name.insert(&name.node, id);
    }

    fn unit_interval(&mut self, v: &Value, span: Span, what: &str) -> Option<f64> {
        let x = self.const_num(v, span, what)?;
        if !(0.0..=1.0).contains(&x) {
            self.diags.push(Diagnostic::error("range", format!("{what} must be between 0 and 1, found {x}")).at(span, "out of range"));
            return None;
        }
        Some(x)
    }

    fn param_item(&mut self, name: &'a ast::Ident, default: &ast::Expr, min: &ast::Expr, max: &ast::Expr) {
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
                Diagnostic::error("range", format!("the range {lo}..{hi} of `{}` is empty", name.node)).at(min.span.to(max.span), "lower end above upper end"),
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

    fn camera_item(&mut self, fields: &[ast::Field]) {
        for (f, v) in self.fields(fields, builtins::CAMERA_KEYS, "camera") {
            let span = f.value.span;
            let cam = self.scene.camera.clone();
            match f.key.node.as_str() {
                "position" => self.scene.camera.position = self.const_vec3(&v, span, "the camera position").unwrap_or(cam.position),
                "target" => self.scene.camera.target = self.const_vec3(&v, span, "the camera target").unwrap_or(cam.target),
                "up" => self.scene.camera.up = self.const_vec3(&v, span, "the camera's up").unwrap_or(cam.up),
                "fov" => {
                    if let Some(x) = self.const_num(&v, span, "the field of view") {
                        if x <= 0.0 || x >= 180.0 {
                            self.diags.push(Diagnostic::error("range", format!("fov must be between 0 and 180 degrees, found {x}")).at(span, "out of range"));
                        } else {
                            self.scene.camera.fov = x;
                        }
                    }
                }
                _ => {}
            }
        }
        let c = &self.scene.camera;
        let fwd = sub3(c.target, c.position);
        if len3(fwd) < 1e-9 || len3(cross3(fwd, c.up)) < 1e-9 * len3(fwd) * len3(c.up).max(1e-300) {
            self.diags.push(
                Diagnostic::error("camera", "the camera's position, target and up do not define a view")
                    .at(fields.first().map_or(Span::default(), |f| f.key.span), "in this camera")
                    .note("note: target must differ from position, and up must not be parallel to the view direction"),
            );
        }
    }

    fn light_item(&mut self, fields: &[ast::Field], span: Span) {
        let mut light = Light::default();
        let mut kind = None;
        for (f, v) in self.fields(fields, builtins::LIGHT_KEYS, "light") {
            let vs = f.value.span;
            match f.key.node.as_str() {
                "direction" | "position" => {
                    if kind.is_some() {
                        self.diags.push(
                            Diagnostic::error("light", "a light has either a `direction` or a `position`, not both").at(f.key.span, "second one"),
                        );
                        continue;
                    }
                    if let Some(x) = self.const_vec3(&v, vs, "a light's direction or position") {
                        if f.key.node == "direction" {
                            if len3(x) < 1e-12 {
                                self.diags.push(Diagnostic::error("light", "a light's direction must not be zero").at(vs, "zero vector"));
                            }
                            kind = Some(LightKind::Directional(x));
                        } else {
                            kind = Some(LightKind::Point(x));
                        }
                    }
                }
                "color" => light.color = self.const_vec3(&v, vs, "a light's colour").unwrap_or(light.color),
                "intensity" => light.intensity = self.const_num(&v, vs, "a light's intensity").unwrap_or(light.intensity),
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
        match kind {
            Some(k) => light.kind = k,
            None => {
                self.diags.push(
                    Diagnostic::error("light", "a light needs a `direction` (directional) or a `position` (point light)")
                        .at(span, "this light has neither"),
                );
            }
        }
        self.scene.lights.push(light);
    }

    fn render_item(&mut self, fields: &[ast::Field]) {
        for (f, v) in self.fields(fields, builtins::RENDER_KEYS, "render") {
            let vs = f.value.span;
            let key = f.key.node.as_str();
            match key {
                "width" | "height" | "samples" | "max_steps" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    let max = match key {
                        "samples" => 1024.0,
                        "max_steps" => 100_000.0,
                        _ => 16384.0,
                    };
                    if x.fract() != 0.0 || x < 1.0 || x > max {
                        self.diags.push(
                            Diagnostic::error("range", format!("{key} must be a whole number from 1 to {max}, found {x}")).at(vs, "out of range"),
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
                    if key == "epsilon" {
                        self.scene.render.epsilon = x
                    } else {
                        self.scene.render.max_distance = x
                    }
                }
                "fog" => {
                    let Some(x) = self.const_num(&v, vs, key) else { continue };
                    if x < 0.0 {
                        self.diags.push(Diagnostic::error("range", "fog must not be negative").at(vs, "negative"));
                        continue;
                    }
                    self.scene.render.fog = x;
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
                        self.diags.push(Diagnostic::error("type", format!("ao must be `true` or `false`, found {t}")).at(vs, "not a boolean"));
                    }
                },
                _ => {}
            }
        }
    }

    // ---- names ----

    fn global_let(&mut self, name: &'a str, item: &'a ast::Item) -> Value {
        match self.lets.get(name) {
            Some(LetState::Done(v)) => return v.clone(),
            Some(LetState::InProgress) => {
                let span = item_name_span(item);
                return self.error(
                    Diagnostic::error("cycle", format!("`{name}` is defined in terms of itself"))
                        .at(span, "this definition depends on its own value"),
                );
            }
            None => {}
        }
        let ItemKind::Let { value, .. } = &item.kind else { unreachable!() };
        self.lets.insert(name, LetState::InProgress);
        // A global's body sees only globals, not the locals of whoever asked for it first.
        let saved = std::mem::take(&mut self.locals);
        let depth = std::mem::replace(&mut self.call_depth, 0);
        let v = self.expr(value);
        self.locals = saved;
        self.call_depth = depth;
        self.lets.insert(name, LetState::Done(v.clone()));
        v
    }

    fn lookup(&mut self, name: &str, span: Span) -> Value {
        if let Some((_, v)) = self.locals.iter().rev().find(|(n, _)| n == name) {
            return v.clone();
        }
        if let Some(g) = self.globals.get(name).copied() {
            let gname: &'a str = item_name(g.item);
            self.used.insert(gname);
            return match g.kind {
                GlobalKind::Let => self.global_let(gname, g.item),
                GlobalKind::Param => match self.params.get(name) {
                    Some(&i) => Value::Num(self.scene.exprs.param(i)),
                    None => Value::Error,
                },
                GlobalKind::Material => match self.materials_by_name.get(name) {
                    Some(&m) => Value::Material(m),
                    None => Value::Error,
                },
                GlobalKind::Fn => self.error(
                    Diagnostic::error("type", format!("`{name}` is a function; call it with arguments"))
                        .at(span, format!("write `{name}(…)`"))
                        .with(item_name_span(g.item), "defined here"),
                ),
            };
        }
        match name {
            "pi" => return Value::Num(self.scene.exprs.constant(std::f64::consts::PI)),
            "tau" => return Value::Num(self.scene.exprs.constant(std::f64::consts::TAU)),
            "time" => {
                self.scene.uses_time = true;
                return Value::Num(self.scene.exprs.time());
            }
            _ => {}
        }
        if builtins::primitive(name).is_some() || builtins::block_shape(name).is_some() {
            return self.error(
                Diagnostic::error("syntax", format!("`{name}` is a shape; call it with its arguments"))
                    .at(span, format!("write `{name}(…)`")),
            );
        }
        if name == "p" {
            return self.error(
                Diagnostic::error("unknown-name", "`p` is only defined inside `field { … }` and `.displace(…)`")
                    .at(span, "not inside a field or displacement"),
            );
        }
        let mut candidates: Vec<String> = self.locals.iter().map(|(n, _)| n.clone()).collect();
        candidates.extend(self.globals.keys().map(|s| s.to_string()));
        candidates.extend(builtins::CONSTANTS.iter().map(|s| s.to_string()));
        let mut d = Diagnostic::error("unknown-name", format!("unknown name `{name}`")).at(span, "not defined");
        if let Some(s) = did_you_mean(name, candidates.iter().map(String::as_str)) {
            d = d.note(format!("help: did you mean `{s}`?"));
        }
        self.error(d)
    }

    // ---- expressions ----

    fn expr(&mut self, e: &ast::Expr) -> Value {
        match &e.kind {
            ExprKind::Number(v) => Value::Num(self.scene.exprs.constant(*v)),
            ExprKind::Bool(b) => Value::Bool(*b),
            ExprKind::Color(c) => Value::Vec(c.iter().map(|&x| self.scene.exprs.constant(x)).collect()),
            ExprKind::Vector(items) => {
                if !(2..=4).contains(&items.len()) {
                    return self.error(
                        Diagnostic::error("type", format!("a vector has 2, 3 or 4 components, found {}", items.len())).at(e.span, "this vector"),
                    );
                }
                let mut comps = vec![];
                for it in items {
                    match self.expr(it) {
                        Value::Num(x) => comps.push(x),
                        Value::Error => return Value::Error,
                        other => {
                            let t = other.type_name();
                            return self.error(
                                Diagnostic::error("type", format!("vector components must be numbers, found {t}")).at(it.span, format!("this is {t}")),
                            );
                        }
                    }
                }
                Value::Vec(comps)
            }
            ExprKind::Name(n) => self.lookup(n, e.span),
            ExprKind::Neg(inner) => match self.expr(inner) {
                Value::Num(x) => Value::Num(self.scene.exprs.neg(x)),
                Value::Vec(v) => Value::Vec(v.into_iter().map(|x| self.scene.exprs.neg(x)).collect()),
                Value::Error => Value::Error,
                other => {
                    let t = other.type_name();
                    self.error(Diagnostic::error("type", format!("cannot negate {t}")).at(e.span, format!("this is {t}")))
                }
            },
            ExprKind::Binary(op, a, b) => {
                let va = self.expr(a);
                let vb = self.expr(b);
                self.binary(*op, va, vb, e.span, a.span, b.span)
            }
            ExprKind::Call { callee, args, block } => self.call(callee, args.as_deref(), block.as_ref(), e.span),
            ExprKind::Method { receiver, name, args } => {
                let recv = self.expr(receiver);
                self.method(recv, receiver.span, name, args, e.span)
            }
            ExprKind::Member { receiver, name } => {
                let recv = self.expr(receiver);
                self.member(recv, receiver.span, name)
            }
            ExprKind::Error => Value::Error,
        }
    }

    fn check_finite(&mut self, v: Value, span: Span) -> Value {
        let bad = match &v {
            Value::Num(x) => self.scene.exprs.as_const(*x).is_some_and(|c| !c.is_finite()),
            Value::Vec(xs) => xs.iter().any(|x| self.scene.exprs.as_const(*x).is_some_and(|c| !c.is_finite())),
            _ => false,
        };
        if bad {
            return self.error(
                Diagnostic::error("const-eval", "this expression has no finite value (division by zero, or a function outside its domain)")
                    .at(span, "evaluates to infinity or NaN at compile time"),
            );
        }
        v
    }

    fn binary(&mut self, op: BinOp, a: Value, b: Value, span: Span, sa: Span, sb: Span) -> Value {
        use Value::*;
        if matches!(a, Error) || matches!(b, Error) {
            return Error;
        }
        let arith = match op {
            BinOp::Add => Some(Binary::Add),
            BinOp::Sub => Some(Binary::Sub),
            BinOp::Mul => Some(Binary::Mul),
            BinOp::Div => Some(Binary::Div),
            BinOp::Mod => Some(Binary::Mod),
            _ => None,
        };
        match (&a, &b) {
            (Shape(x), Shape(y)) => {
                let cop = match op {
                    BinOp::Union => CombineOp::Union,
                    BinOp::Intersect => CombineOp::Intersection,
                    BinOp::Sub => CombineOp::Difference,
                    _ => {
                        return self.error(
                            Diagnostic::error("type", format!("`{}` does not apply to shapes", op.symbol()))
                                .at(span, "shapes combine with `|` (union), `&` (intersection) and `-` (difference)"),
                        );
                    }
                };
                let id = self.push_node(NodeKind::Combine { op: cop, blend: Blend::Hard, children: vec![*x, *y] }, span);
                Shape(id)
            }
            _ if arith.is_some() => {
                let bop = arith.unwrap();
                let r = self.zip(&a, &b, span, sa, sb, op.symbol(), |ex, x, y| ex.binary(bop, x, y));
                self.check_finite(r, span)
            }
            _ => {
                let (ta, tb) = (a.type_name(), b.type_name());
                self.error(
                    Diagnostic::error("type", format!("`{}` needs two shapes, found {ta} and {tb}", op.symbol()))
                        .at(span, "here")
                        .with(sa, ta)
                        .with(sb, tb),
                )
            }
        }
    }

    /// Component-wise arithmetic with broadcasting of numbers.
    fn zip(
        &mut self,
        a: &Value,
        b: &Value,
        span: Span,
        sa: Span,
        sb: Span,
        what: &str,
        f: impl Fn(&mut crate::expr::Exprs, ExprId, ExprId) -> ExprId,
    ) -> Value {
        let ex = &mut self.scene.exprs;
        match (a, b) {
            (Value::Num(x), Value::Num(y)) => Value::Num(f(ex, *x, *y)),
            (Value::Vec(xs), Value::Num(y)) => Value::Vec(xs.iter().map(|x| f(ex, *x, *y)).collect()),
            (Value::Num(x), Value::Vec(ys)) => Value::Vec(ys.iter().map(|y| f(ex, *x, *y)).collect()),
            (Value::Vec(xs), Value::Vec(ys)) if xs.len() == ys.len() => {
                Value::Vec(xs.iter().zip(ys).map(|(x, y)| f(ex, *x, *y)).collect())
            }
            _ => {
                let (ta, tb) = (a.type_name(), b.type_name());
                self.error(
                    Diagnostic::error("type", format!("`{what}` cannot combine {ta} and {tb}"))
                        .at(span, "mismatched operands")
                        .with(sa, ta)
                        .with(sb, tb),
                )
            }
        }
    }

    fn member(&mut self, recv: Value, recv_span: Span, name: &ast::Ident) -> Value {
        let comps = match recv {
            Value::Vec(v) => v,
            Value::Error => return Value::Error,
            other => {
                let t = other.type_name();
                let mut d = Diagnostic::error("type", format!("`.{}` needs a vector, found {t}", name.node)).at(name.span, "swizzle");
                if builtins::method(&name.node).is_some() {
                    d = Diagnostic::error("syntax", format!("`.{}` is a method; call it with arguments", name.node))
                        .at(name.span, format!("write `.{}(…)`", name.node));
                }
                return self.error(d.with(recv_span, format!("this is {t}")));
            }
        };
        let letters = name.node.as_bytes();
        if !(1..=4).contains(&letters.len()) {
            return self.bad_swizzle(name, comps.len());
        }
        let mut out = vec![];
        for &l in letters {
            let i = match l {
                b'x' => 0,
                b'y' => 1,
                b'z' => 2,
                b'w' => 3,
                _ => return self.bad_swizzle(name, comps.len()),
            };
            if i >= comps.len() {
                return self.bad_swizzle(name, comps.len());
            }
            out.push(comps[i]);
        }
        if out.len() == 1 { Value::Num(out[0]) } else { Value::Vec(out) }
    }

    fn bad_swizzle(&mut self, name: &ast::Ident, n: usize) -> Value {
        let avail = &"xyzw"[..n.min(4)];
        let mut d = Diagnostic::error("unknown-name", format!("`.{}` is not a swizzle of a vec{n}", name.node))
            .at(name.span, format!("use the letters {avail}"));
        if let Some(s) = did_you_mean(&name.node, builtins::METHODS.iter().map(|m| m.name)) {
            d = d.note(format!("help: did you mean the method `.{s}(…)`?"));
        }
        self.error(d)
    }

    fn to_num(&mut self, v: &Value, span: Span) -> Option<ExprId> {
        match v {
            Value::Num(x) => Some(*x),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("expected a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }

    fn to_vec3(&mut self, v: &Value, span: Span) -> Option<V3> {
        match v {
            Value::Num(x) => Some([*x; 3]),
            Value::Vec(xs) if xs.len() == 3 => Some([xs[0], xs[1], xs[2]]),
            Value::Error => None,
            other => {
                let t = other.type_name();
                self.error(Diagnostic::error("type", format!("expected a vec3 or a number, found {t}")).at(span, format!("this is {t}")));
                None
            }
        }
    }

    // ---- calls ----

    /// Binds call arguments to a signature: positional first, then named. Returns one entry per
    /// parameter (`None` for an optional parameter not given), or `None` after reporting an error.
    fn bind(
        &mut self,
        what: &str,
        params: &[ParamSpec],
        args: &[ast::Arg],
        values: Vec<Value>,
        call_span: Span,
    ) -> Option<Vec<Option<(Value, Span)>>> {
        let mut out: Vec<Option<(Value, Span)>> = vec![None; params.len()];
        let mut ok = true;
        let mut positional = 0;
        let mut seen_named = false;
        for (arg, v) in args.iter().zip(values) {
            match &arg.name {
                None => {
                    if seen_named {
                        self.diags.push(
                            Diagnostic::error("arguments", "positional arguments must come before named ones").at(arg.value.span, "positional after named"),
                        );
                        ok = false;
                        continue;
                    }
                    if positional >= params.len() {
                        self.diags.push(
                            Diagnostic::error(
                                "arguments",
                                format!("`{what}` takes at most {} argument{}, found {}", params.len(), plural(params.len()), args.len()),
                            )
                            .at(arg.value.span, "extra argument")
                            .note(format!("note: `{what}({})`", signature_text(params))),
                        );
                        ok = false;
                        continue;
                    }
                    out[positional] = Some((v, arg.value.span));
                    positional += 1;
                }
                Some(n) => {
                    seen_named = true;
                    match params.iter().position(|p| p.name == n.node) {
                        None => {
                            let mut d = Diagnostic::error("arguments", format!("`{what}` has no argument `{}`", n.node))
                                .at(n.span, "unknown argument");
                            if let Some(s) = did_you_mean(&n.node, params.iter().map(|p| p.name)) {
                                d = d.note(format!("help: did you mean `{s}`?"));
                            }
                            d = d.note(format!("note: `{what}({})`", signature_text(params)));
                            self.diags.push(d);
                            ok = false;
                        }
                        Some(i) if out[i].is_some() => {
                            self.diags.push(
                                Diagnostic::error("arguments", format!("argument `{}` is given twice", n.node)).at(n.span, "given again here"),
                            );
                            ok = false;
                        }
                        Some(i) => out[i] = Some((v, arg.value.span)),
                    }
                }
            }
        }
        for (i, p) in params.iter().enumerate() {
            if out[i].is_none() {
                let ex = &mut self.scene.exprs;
                out[i] = match p.default {
                    builtins::Default::Required => {
                        self.diags.push(
                            Diagnostic::error("arguments", format!("`{what}` is missing its argument `{}`", p.name))
                                .at(call_span, format!("`{}` not given", p.name))
                                .note(format!("note: `{what}({})`", signature_text(params))),
                        );
                        ok = false;
                        None
                    }
                    builtins::Default::Num(x) => Some((Value::Num(ex.constant(x)), call_span)),
                    builtins::Default::Vec3(v) => Some((Value::Vec(v.iter().map(|&x| ex.constant(x)).collect()), call_span)),
                    builtins::Default::None => None,
                };
            }
        }
        ok.then_some(out)
    }

    fn eval_args(&mut self, args: &[ast::Arg]) -> Vec<Value> {
        args.iter().map(|a| self.expr(&a.value)).collect()
    }

    fn call(&mut self, callee: &ast::Ident, args: Option<&[ast::Arg]>, block: Option<&ast::Block>, span: Span) -> Value {
        let name = callee.node.as_str();
        let no_args: &[ast::Arg] = &[];
        let arg_list = args.unwrap_or(no_args);
        // Locals shadow everything, but are never callable.
        if self.locals.iter().any(|(n, _)| n == name) {
            return self.error(Diagnostic::error("type", format!("`{name}` is a value, not a function")).at(callee.span, "not callable"));
        }
        if let Some(g) = self.globals.get(name).copied() {
            self.used.insert(item_name(g.item));
            if let GlobalKind::Fn = g.kind {
                return self.call_fn(g, arg_list, span);
            }
            return self.error(
                Diagnostic::error("type", format!("`{name}` is not a function"))
                    .at(callee.span, "called here")
                    .with(item_name_span(g.item), "defined here"),
            );
        }
        if let Some(sig) = builtins::block_shape(name) {
            return self.block_shape(sig, callee, arg_list, block, span);
        }
        if block.is_some() {
            unreachable!("the parser attaches blocks only to block shapes");
        }
        if let Some(sig) = builtins::primitive(name) {
            let values = self.eval_args(arg_list);
            let Some(bound) = self.bind(name, sig.params, arg_list, values, span) else { return Value::Error };
            return self.primitive(name, bound, span);
        }
        if let Some(arity) = builtins::function(name) {
            let values = self.eval_args(arg_list);
            if arg_list.iter().any(|a| a.name.is_some()) {
                return self.error(
                    Diagnostic::error("arguments", format!("built-in `{name}` takes positional arguments only")).at(span, "named argument"),
                );
            }
            if values.len() != arity {
                return self.error(
                    Diagnostic::error("arguments", format!("`{name}` takes {arity} argument{}, found {}", plural(arity), values.len()))
                        .at(span, "wrong number of arguments"),
                );
            }
            if values.iter().any(|v| matches!(v, Value::Error)) {
                return Value::Error;
            }
            let spans: Vec<Span> = arg_list.iter().map(|a| a.value.span).collect();
            let r = self.builtin_fn(name, &values, &spans, span);
            return self.check_finite(r, span);
        }
        let mut candidates: Vec<&str> = self.globals.keys().copied().collect();
        candidates.extend(builtins::PRIMITIVES.iter().map(|s| s.name));
        candidates.extend(builtins::BLOCK_SHAPES.iter().map(|s| s.name));
        candidates.extend(builtins::FUNCTIONS.iter().map(|(n, _)| *n));
        let kind = if block.is_some() { "shape" } else { "function or shape" };
        let mut d = Diagnostic::error("unknown-name", format!("unknown {kind} `{name}`")).at(callee.span, "not defined");
        if let Some(s) = did_you_mean(name, candidates) {
            d = d.note(format!("help: did you mean `{s}`?"));
        }
        self.error(d)
    }

    fn call_fn(&mut self, g: Global<'a>, args: &[ast::Arg], span: Span) -> Value {
        let ItemKind::Fn { name, params, body } = &g.item.kind else { unreachable!() };
        if self.call_depth >= limits::MAX_CALL_DEPTH {
            return self.error(
                Diagnostic::error("limit", format!("calls nested deeper than {} (is `{}` recursive?)", limits::MAX_CALL_DEPTH, name.node))
                    .at(span, "too deep")
                    .with(name.span, "this function"),
            );
        }
        let values = self.eval_args(args);
        // Bind by name with the declaration underlined on a mismatch.
        let mut bound: Vec<Option<Value>> = vec![None; params.len()];
        let mut ok = true;
        let mut pos = 0;
        for (a, v) in args.iter().zip(values) {
            let idx = match &a.name {
                None => {
                    if pos >= params.len() {
                        self.diags.push(
                            Diagnostic::error(
                                "arguments",
                                format!("`{}` takes {} argument{}, found {}", name.node, params.len(), plural(params.len()), args.len()),
                            )
                            .at(a.value.span, "extra argument")
                            .with(name.span, "declared here"),
                        );
                        ok = false;
                        continue;
                    }
                    pos += 1;
                    pos - 1
                }
                Some(n) => match params.iter().position(|p| p.name.node == n.node) {
                    Some(i) if bound[i].is_none() => i,
                    Some(_) => {
                        self.diags.push(Diagnostic::error("arguments", format!("argument `{}` is given twice", n.node)).at(n.span, "given again"));
                        ok = false;
                        continue;
                    }
                    None => {
                        let mut d = Diagnostic::error("arguments", format!("`{}` has no parameter `{}`", name.node, n.node))
                            .at(n.span, "unknown argument")
                            .with(name.span, "declared here");
                        if let Some(s) = did_you_mean(&n.node, params.iter().map(|p| p.name.node.as_str())) {
                            d = d.note(format!("help: did you mean `{s}`?"));
                        }
                        self.diags.push(d);
                        ok = false;
                        continue;
                    }
                },
            };
            bound[idx] = Some(v);
        }
        if !ok {
            return Value::Error;
        }
        // Defaults are evaluated in the function's own scope: globals and the earlier parameters.
        let saved = std::mem::take(&mut self.locals);
        self.call_depth += 1;
        let mut result = None;
        for (i, p) in params.iter().enumerate() {
            let v = match bound[i].take() {
                Some(v) => v,
                None => match &p.default {
                    Some(d) => self.expr(d),
                    None => {
                        self.diags.push(
                            Diagnostic::error("arguments", format!("`{}` is missing its argument `{}`", name.node, p.name.node))
                                .at(span, format!("`{}` not given", p.name.node))
                                .with(p.name.span, "declared here without a default"),
                        );
                        result = Some(Value::Error);
                        break;
                    }
                },
            };
            self.locals.push((p.name.node.clone(), v));
        }
        let result = result.unwrap_or_else(|| self.expr(body));
        self.call_depth -= 1;
        self.locals = saved;
        result
    }

    fn block_shape(
        &mut self,
        sig: &builtins::Signature,
        callee: &ast::Ident,
        args: &[ast::Arg],
        block: Option<&ast::Block>,
        span: Span,
    ) -> Value {
        let name = sig.name;
        let Some(block) = block else {
            return self.error(
                Diagnostic::error("syntax", format!("`{name}` needs a block: `{name} {{ … }}`")).at(callee.span, "no block"),
            );
        };
        let values = self.eval_args(args);
        let Some(bound) = self.bind(name, sig.params, args, values, callee.span) else { return Value::Error };
        if name == "field" {
            let lip = bound[0].clone().map(|(v, s)| (self.const_num(&v, s, "a field's lipschitz bound"), s));
            let lipschitz = match lip {
                Some((Some(l), s)) if l <= 0.0 => {
                    return self.error(Diagnostic::error("range", "lipschitz must be positive").at(s, "not positive"));
                }
                Some((Some(l), _)) => l,
                _ => return Value::Error,
            };
            let exprs: Vec<&ast::Expr> = block
                .items
                .iter()
                .filter_map(|i| if let BlockItem::Expr(e) = i { Some(e) } else { None })
                .collect();
            if exprs.len() != 1 || block.items.len() != 1 {
                return self.error(
                    Diagnostic::error("syntax", "`field { … }` holds exactly one expression of `p`").at(block.span, "expected one expression"),
                );
            }
            let v = self.with_point(|el| el.expr(exprs[0]));
            let Some(expr) = self.to_num(&v, exprs[0].span) else { return Value::Error };
            return Value::Shape(self.push_node(NodeKind::Field { expr, lipschitz }, span));
        }
        let op = match name {
            "union" => CombineOp::Union,
            "intersection" => CombineOp::Intersection,
            _ => CombineOp::Difference,
        };
        let get = |i: usize| bound[i].clone();
        let mut blend = Blend::Hard;
        let mut given = vec![];
        for (i, key) in ["smooth", "chamfer", "round", "stairs"].iter().enumerate() {
            if let Some((v, s)) = get(i) {
                given.push((*key, s));
                let Some(k) = self.to_num(&v, s) else { return Value::Error };
                if let Some(c) = self.scene.exprs.as_const(k)
                    && c < 0.0
                {
                    return self.error(Diagnostic::error("range", format!("`{key}` must not be negative, found {c}")).at(s, "negative"));
                }
                blend = match *key {
                    "smooth" => Blend::Smooth(k),
                    "chamfer" => Blend::Chamfer(k),
                    "round" => Blend::Round(k),
                    _ => {
                        let steps = match get(4) {
                            Some((v, s)) => match self.to_num(&v, s) {
                                Some(n) => n,
                                None => return Value::Error,
                            },
                            None => self.scene.exprs.constant(4.0),
                        };
                        Blend::Stairs { radius: k, steps }
                    }
                };
            }
        }
        if given.len() > 1 {
            return self.error(
                Diagnostic::error("arguments", format!("`{name}` takes one blend, found `{}` and `{}`", given[0].0, given[1].0))
                    .at(given[1].1, "second blend")
                    .with(given[0].1, "first blend"),
            );
        }
        if let (Some((_, s)), false) = (get(4), matches!(blend, Blend::Stairs { .. })) {
            return self.error(Diagnostic::error("arguments", "`steps` goes with `stairs: k`").at(s, "no `stairs` blend"));
        }
        let children = self.block_shapes(block);
        let node = match (op, children.len()) {
            (CombineOp::Union, 0) => self.push_node(NodeKind::Empty, span),
            (_, 0) => {
                return self.error(Diagnostic::error("empty", format!("`{name}` needs at least one shape")).at(block.span, "empty block"));
            }
            (_, 1) => children[0],
            _ => self.push_node(NodeKind::Combine { op, blend, children }, span),
        };
        Value::Shape(node)
    }

    fn with_point(&mut self, f: impl FnOnce(&mut Self) -> Value) -> Value {
        let p: Vec<ExprId> = (0..3).map(|i| self.scene.exprs.point(i)).collect();
        self.locals.push(("p".into(), Value::Vec(p)));
        let v = f(self);
        self.locals.pop();
        v
    }

    /// The shapes of a block, loops unrolled and lets scoped to the block.
    fn block_shapes(&mut self, block: &ast::Block) -> Vec<NodeId> {
        let mark = self.locals.len();
        let mut out = vec![];
        self.block_items(&block.items, &mut out);
        self.locals.truncate(mark);
        out
    }

    fn block_items(&mut self, items: &[BlockItem], out: &mut Vec<NodeId>) {
        for item in items {
            match item {
                BlockItem::Let { name, value } => {
                    let v = self.expr(value);
                    self.locals.push((name.node.clone(), v));
                }
                BlockItem::Expr(e) => match self.expr(e) {
                    Value::Shape(s) => {
                        out.push(s);
                        if self.loop_depth > 0 {
                            self.unrolled += 1;
                        }
                    }
                    Value::Error => {}
                    other => {
                        let t = other.type_name();
                        self.diags.push(
                            Diagnostic::error("type", format!("a block holds shapes, found {t}")).at(e.span, format!("this is {t}, not a shape")),
                        );
                    }
                },
                BlockItem::For { var, start, end, body, span } => {
                    let a = self.expr(start);
                    let b = self.expr(end);
                    let (Some(a), Some(b)) = (self.const_num(&a, start.span, "a loop bound"), self.const_num(&b, end.span, "a loop bound"))
                    else {
                        continue;
                    };
                    let n = if b > a { (b - a).ceil() } else { 0.0 };
                    if n > limits::MAX_UNROLLED_SHAPES as f64 {
                        self.report_unroll(*span);
                        continue;
                    }
                    self.loop_depth += 1;
                    for k in 0..n as usize {
                        if self.unroll_reported {
                            break;
                        }
                        let i = self.scene.exprs.constant(a + k as f64);
                        let mark = self.locals.len();
                        self.locals.push((var.node.clone(), Value::Num(i)));
                        self.block_items(&body.items, out);
                        self.locals.truncate(mark);
                        if self.unrolled > limits::MAX_UNROLLED_SHAPES {
                            self.report_unroll(*span);
                            break;
                        }
                    }
                    self.loop_depth -= 1;
                }
            }
        }
    }

    fn report_unroll(&mut self, span: Span) {
        if !self.unroll_reported {
            self.unroll_reported = true;
            self.diags.push(
                Diagnostic::error("limit", format!("loops unroll to more than {} shapes", limits::MAX_UNROLLED_SHAPES))
                    .at(span, "this loop goes over the limit")
                    .note("help: use `.repeat(spacing, count: n)` for regular arrays of shapes"),
            );
        }
    }

    fn union_of(&mut self, children: Vec<NodeId>, span: Span) -> NodeId {
        match children.len() {
            0 => self.push_node(NodeKind::Empty, span),
            // Wrapped anyway so that the root is the last node.
            _ => self.push_node(NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children }, span),
        }
    }

    fn builtin_fn(&mut self, name: &str, v: &[Value], spans: &[Span], span: Span) -> Value {
        let unary = match name {
            "abs" => Some(Unary::Abs),
            "sign" => Some(Unary::Sign),
            "floor" => Some(Unary::Floor),
            "ceil" => Some(Unary::Ceil),
            "fract" => Some(Unary::Fract),
            "sqrt" => Some(Unary::Sqrt),
            "exp" => Some(Unary::Exp),
            "log" => Some(Unary::Log),
            "sin" => Some(Unary::Sin),
            "cos" => Some(Unary::Cos),
            "tan" => Some(Unary::Tan),
            "asin" => Some(Unary::Asin),
            "acos" => Some(Unary::Acos),
            "atan" => Some(Unary::Atan),
            "radians" => Some(Unary::Radians),
            "degrees" => Some(Unary::Degrees),
            _ => None,
        };
        if let Some(op) = unary {
            return match &v[0] {
                Value::Num(x) => Value::Num(self.scene.exprs.unary(op, *x)),
                Value::Vec(xs) => Value::Vec(xs.iter().map(|x| self.scene.exprs.unary(op, *x)).collect()),
                other => self.fn_type_error(name, other, spans[0]),
            };
        }
        let binary = match name {
            "min" => Some(Binary::Min),
            "max" => Some(Binary::Max),
            "pow" => Some(Binary::Pow),
            "atan2" => Some(Binary::Atan2),
            "step" => Some(Binary::Step),
            _ => None,
        };
        if let Some(op) = binary {
            return self.zip(&v[0], &v[1], span, spans[0], spans[1], name, |ex, a, b| ex.binary(op, a, b));
        }
        let ternary = match name {
            "clamp" => Some(Ternary::Clamp),
            "mix" => Some(Ternary::Mix),
            "smoothstep" => Some(Ternary::Smoothstep),
            _ => None,
        };
        if let Some(op) = ternary {
            // Broadcast all three to the widest.
            let width = v.iter().map(|x| if let Value::Vec(c) = x { c.len() } else { 1 }).max().unwrap_or(1);
            let mut cols: Vec<Vec<ExprId>> = vec![];
            for (x, s) in v.iter().zip(spans) {
                match x {
                    Value::Num(e) => cols.push(vec![*e; width]),
                    Value::Vec(c) if c.len() == width => cols.push(c.clone()),
                    other => return self.fn_type_error(name, other, *s),
                }
            }
            let out: Vec<ExprId> = (0..width).map(|i| self.scene.exprs.ternary(op, cols[0][i], cols[1][i], cols[2][i])).collect();
            return if width == 1 { Value::Num(out[0]) } else { Value::Vec(out) };
        }
        let vecs: Vec<Option<Vec<ExprId>>> = v.iter().map(|x| if let Value::Vec(c) = x { Some(c.clone()) } else { None }).collect();
        for (i, vv) in vecs.iter().enumerate() {
            if vv.is_none() {
                return self.fn_type_error(name, &v[i], spans[i]);
            }
        }
        let vecs: Vec<Vec<ExprId>> = vecs.into_iter().map(Option::unwrap).collect();
        if vecs.len() == 2 && vecs[0].len() != vecs[1].len() {
            return self.error(Diagnostic::error("type", format!("`{name}` needs two vectors of the same size")).at(span, "mismatched sizes"));
        }
        let ex = &mut self.scene.exprs;
        let dot = |ex: &mut crate::expr::Exprs, a: &[ExprId], b: &[ExprId]| {
            let mut acc = ex.constant(0.0);
            for (x, y) in a.iter().zip(b) {
                let m = ex.mul(*x, *y);
                acc = ex.add(acc, m);
            }
            acc
        };
        match name {
            "length" => {
                let d = dot(ex, &vecs[0], &vecs[0]);
                Value::Num(ex.unary(Unary::Sqrt, d))
            }
            "distance" => {
                let diff: Vec<ExprId> = vecs[0].iter().zip(&vecs[1]).map(|(a, b)| ex.sub(*a, *b)).collect();
                let d = dot(ex, &diff, &diff);
                Value::Num(ex.unary(Unary::Sqrt, d))
            }
            "dot" => Value::Num(dot(ex, &vecs[0], &vecs[1])),
            "normalize" => {
                let d = dot(ex, &vecs[0], &vecs[0]);
                let l = ex.unary(Unary::Sqrt, d);
                Value::Vec(vecs[0].iter().map(|x| ex.div(*x, l)).collect())
            }
            "cross" => {
                if vecs[0].len() != 3 {
                    return self.error(Diagnostic::error("type", "`cross` needs two vec3").at(span, "not vec3"));
                }
                let (a, b) = (&vecs[0], &vecs[1]);
                let mut c = vec![];
                for (i, j) in [(1, 2), (2, 0), (0, 1)] {
                    let l = ex.mul(a[i], b[j]);
                    let r = ex.mul(a[j], b[i]);
                    c.push(ex.sub(l, r));
                }
                Value::Vec(c)
            }
            _ => unreachable!("every built-in function is handled"),
        }
    }

    fn fn_type_error(&mut self, name: &str, v: &Value, span: Span) -> Value {
        let t = v.type_name();
        self.error(Diagnostic::error("type", format!("`{name}` does not take {t}")).at(span, format!("this is {t}")))
    }

    fn primitive(&mut self, name: &str, b: Vec<Option<(Value, Span)>>, span: Span) -> Value {
        let mut nums = vec![];
        let mut vecs = vec![];
        let mut ints = vec![];
        let sig = builtins::primitive(name).unwrap();
        for (p, arg) in sig.params.iter().zip(&b) {
            let (v, s) = arg.clone().expect("primitives have no optional parameters without default");
            match p.ty {
                ArgTy::Num => nums.push(self.to_num(&v, s)),
                ArgTy::Vec3 => vecs.push(self.to_vec3(&v, s)),
                ArgTy::Int => {
                    let n = self.const_num(&v, s, "an iteration count");
                    let n = match n {
                        Some(n) if n.fract() == 0.0 && (0.0..=64.0).contains(&n) => Some(n as u32),
                        Some(n) => {
                            self.diags.push(Diagnostic::error("range", format!("iterations must be a whole number from 0 to 64, found {n}")).at(s, "out of range"));
                            None
                        }
                        None => None,
                    };
                    ints.push(n);
                }
                _ => unreachable!(),
            }
        }
        if nums.iter().any(Option::is_none) || vecs.iter().any(Option::is_none) || ints.iter().any(Option::is_none) {
            return Value::Error;
        }
        let n: Vec<ExprId> = nums.into_iter().map(Option::unwrap).collect();
        // Sizes these formulas divide by must be positive when they are known.
        let positive: &[&str] = match name {
            "pyramid" => &["base", "height"],
            "menger" | "sierpinski" => &["size"],
            "gyroid" => &["scale"],
            _ => &[],
        };
        let num_params: Vec<&ParamSpec> = sig.params.iter().filter(|p| p.ty == ArgTy::Num).collect();
        for (i, p) in num_params.iter().enumerate() {
            if positive.contains(&p.name)
                && let Some(c) = self.scene.exprs.as_const(n[i])
                && c <= 0.0
            {
                let s = b.iter().zip(sig.params).find(|(_, q)| q.name == p.name).and_then(|(a, _)| a.as_ref().map(|a| a.1)).unwrap_or(span);
                return self.error(Diagnostic::error("range", format!("`{name}`'s {} must be positive, found {c}", p.name)).at(s, "not positive"));
            }
        }
        let v: Vec<V3> = vecs.into_iter().map(Option::unwrap).collect();
        let i: Vec<u32> = ints.into_iter().map(Option::unwrap).collect();
        let prim = match name {
            "sphere" => Prim::Sphere { radius: n[0] },
            "box" => Prim::Box { size: v[0], radius: n[0] },
            "box_frame" => Prim::BoxFrame { size: v[0], thickness: n[0] },
            "torus" => Prim::Torus { major: n[0], minor: n[1] },
            "link" => Prim::Link { length: n[0], major: n[1], minor: n[2] },
            "cylinder" => Prim::Cylinder { radius: n[0], height: n[1] },
            "cone" => Prim::Cone { radius: n[0], height: n[1], top: n[2] },
            "capsule" => Prim::Capsule { radius: n[0], height: n[1] },
            "plane" => {
                if let Some(c) = v[0].iter().map(|x| self.scene.exprs.as_const(*x)).collect::<Option<Vec<_>>>()
                    && c.iter().all(|x| *x == 0.0)
                {
                    return self.error(Diagnostic::error("range", "a plane's normal must not be zero").at(span, "zero normal"));
                }
                Prim::Plane { normal: v[0], offset: n[0] }
            }
            "ellipsoid" => Prim::Ellipsoid { radii: v[0] },
            "octahedron" => Prim::Octahedron { radius: n[0] },
            "hex_prism" => Prim::HexPrism { radius: n[0], height: n[1] },
            "tri_prism" => Prim::TriPrism { radius: n[0], height: n[1] },
            "pyramid" => Prim::Pyramid { base: n[0], height: n[1] },
            "gyroid" => Prim::Gyroid { scale: n[0], thickness: n[1] },
            "mandelbulb" => Prim::Mandelbulb { power: n[0], iterations: i[0] },
            "menger" => Prim::Menger { size: n[0], iterations: i[0] },
            "sierpinski" => Prim::Sierpinski { size: n[0], iterations: i[0] },
            _ => unreachable!("every primitive in the table is handled"),
        };
        if self.scene.nodes.len() >= limits::MAX_NODES {
            return self.error(Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"));
        }
        Value::Shape(self.push_node(NodeKind::Prim(prim), span))
    }

    // ---- methods ----

    fn method(&mut self, recv: Value, recv_span: Span, name: &ast::Ident, args: &[ast::Arg], span: Span) -> Value {
        let Some(sig) = builtins::method(&name.node) else {
            let mut d = Diagnostic::error("unknown-name", format!("unknown method `.{}`", name.node)).at(name.span, "not a method");
            if let Some(s) = did_you_mean(&name.node, builtins::METHODS.iter().map(|m| m.name)) {
                d = d.note(format!("help: did you mean `.{s}`?"));
            }
            return self.error(d);
        };
        let values = if sig.name == "displace" {
            let mut vs = vec![];
            for (i, a) in args.iter().enumerate() {
                let is_expr = a.name.as_ref().map_or(i == 0, |n| n.node == "expr");
                vs.push(if is_expr { self.with_point(|el| el.expr(&a.value)) } else { self.expr(&a.value) });
            }
            vs
        } else {
            self.eval_args(args)
        };
        let child = match recv {
            Value::Shape(s) => s,
            Value::Error => return Value::Error,
            other => {
                let t = other.type_name();
                return self.error(
                    Diagnostic::error("type", format!("`.{}` is a shape method, but this is {t}", name.node))
                        .at(name.span, "shape method")
                        .with(recv_span, format!("this is {t}")),
                );
            }
        };
        let what = format!(".{}", sig.name);
        let Some(b) = self.bind(&what, sig.params, args, values, span) else { return Value::Error };
        let arg = |i: usize| b[i].clone();
        let transform = |el: &mut Self, t: Transform| Value::Shape(el.push_node(NodeKind::Transform { transform: t, child }, span));
        match sig.name {
            "translate" => {
                let (v, s) = arg(0).unwrap();
                let Some(v) = self.to_vec3(&v, s) else { return Value::Error };
                transform(self, Transform::Translate(v))
            }
            "rotate" => {
                let (v, s) = arg(0).unwrap();
                let m = match arg(1) {
                    Some((axis, axs)) => {
                        let Some(angle) = self.to_num(&v, s) else { return Value::Error };
                        let Some(axis) = self.to_vec3(&axis, axs) else { return Value::Error };
                        if let Some(c) = axis.iter().map(|x| self.scene.exprs.as_const(*x)).collect::<Option<Vec<_>>>()
                            && c.iter().all(|x| *x == 0.0)
                        {
                            return self.error(Diagnostic::error("range", "a rotation axis must not be zero").at(axs, "zero axis"));
                        }
                        axis_angle(&mut self.scene.exprs, angle, axis)
                    }
                    None => match &v {
                        Value::Vec(c) if c.len() == 3 => euler(&mut self.scene.exprs, [c[0], c[1], c[2]]),
                        Value::Error => return Value::Error,
                        other => {
                            let t = other.type_name();
                            return self.error(
                                Diagnostic::error("type", format!("`.rotate` takes a vec3 of angles, or an angle and `axis:`, found {t}"))
                                    .at(s, format!("this is {t}"))
                                    .note("help: `.rotate([0, 45, 0])` or `.rotate(45, axis: [0, 1, 0])`"),
                            );
                        }
                    },
                };
                transform(self, Transform::Rotate(m))
            }
            "scale" => {
                let (v, s) = arg(0).unwrap();
                match v {
                    Value::Num(x) => {
                        if let Some(c) = self.scene.exprs.as_const(x)
                            && c <= 0.0
                        {
                            return self.error(Diagnostic::error("range", format!("a scale must be positive, found {c}")).at(s, "not positive"));
                        }
                        transform(self, Transform::Scale(x))
                    }
                    Value::Vec(ref c) if c.len() == 3 => {
                        for x in c {
                            if let Some(k) = self.scene.exprs.as_const(*x)
                                && k <= 0.0
                            {
                                return self.error(Diagnostic::error("range", format!("a scale must be positive, found {k}")).at(s, "not positive"));
                            }
                        }
                        let all_same = c.iter().all(|x| *x == c[0]);
                        if all_same { transform(self, Transform::Scale(c[0])) } else { transform(self, Transform::ScaleVec([c[0], c[1], c[2]])) }
                    }
                    Value::Error => Value::Error,
                    other => {
                        let t = other.type_name();
                        self.error(Diagnostic::error("type", format!("`.scale` takes a number or a vec3, found {t}")).at(s, format!("this is {t}")))
                    }
                }
            }
            "mirror" => {
                let (v, s) = arg(0).unwrap();
                let Some(c) = self.const_vec3(&v, s, "a mirror's axes") else { return Value::Error };
                transform(self, Transform::Mirror([c[0] != 0.0, c[1] != 0.0, c[2] != 0.0]))
            }
            "repeat" => {
                let (v, s) = arg(0).unwrap();
                let Some(sp) = self.to_vec3(&v, s) else { return Value::Error };
                let mut spacing = [None; 3];
                for i in 0..3 {
                    match self.scene.exprs.as_const(sp[i]) {
                        Some(c) if c <= 0.0 => {}
                        _ => spacing[i] = Some(sp[i]),
                    }
                }
                match arg(1) {
                    None => transform(self, Transform::Repeat(spacing)),
                    Some((cv, cs)) => {
                        let Some(count) = self.const_vec3(&cv, cs, "a repeat count") else { return Value::Error };
                        if count.iter().any(|c| c.fract() != 0.0 || *c < 1.0) {
                            return self.error(
                                Diagnostic::error("range", "repeat counts must be whole numbers of at least 1").at(cs, "not a count"),
                            );
                        }
                        let count = count.map(|c| self.scene.exprs.constant(c));
                        transform(self, Transform::RepeatCount { spacing, count })
                    }
                }
            }
            "repeat_polar" => {
                let (v, s) = arg(0).unwrap();
                let Some(n) = self.const_num(&v, s, "a polar repeat count") else { return Value::Error };
                if n.fract() != 0.0 || n < 1.0 {
                    return self.error(Diagnostic::error("range", format!("repeat_polar needs a whole number of at least 1, found {n}")).at(s, "not a count"));
                }
                let n = self.scene.exprs.constant(n);
                transform(self, Transform::RepeatPolar(n))
            }
            "twist" | "bend" | "round" | "onion" => {
                let (v, s) = arg(0).unwrap();
                let Some(k) = self.to_num(&v, s) else { return Value::Error };
                match sig.name {
                    "twist" => transform(self, Transform::Twist(k)),
                    "bend" => transform(self, Transform::Bend(k)),
                    "round" => Value::Shape(self.push_node(NodeKind::Round { radius: k, child }, span)),
                    _ => Value::Shape(self.push_node(NodeKind::Onion { thickness: k, child }, span)),
                }
            }
            "elongate" => {
                let (v, s) = arg(0).unwrap();
                let Some(e) = self.to_vec3(&v, s) else { return Value::Error };
                transform(self, Transform::Elongate(e))
            }
            "displace" => {
                let (v, s) = arg(0).unwrap();
                let Some(expr) = self.to_num(&v, s) else { return Value::Error };
                let (lv, ls) = arg(1).unwrap();
                let Some(l) = self.const_num(&lv, ls, "a displacement's lipschitz bound") else { return Value::Error };
                if l < 0.0 {
                    return self.error(Diagnostic::error("range", "lipschitz must not be negative").at(ls, "negative"));
                }
                Value::Shape(self.push_node(NodeKind::Displace { expr, lipschitz: l, child }, span))
            }
            "material" => {
                let (v, s) = arg(0).unwrap();
                match v {
                    Value::Material(m) => Value::Shape(self.push_node(NodeKind::Material { material: m, child }, span)),
                    Value::Error => Value::Error,
                    other => {
                        let t = other.type_name();
                        self.error(
                            Diagnostic::error("type", format!("`.material` takes the name of a `material`, found {t}"))
                                .at(s, format!("this is {t}"))
                                .note("help: declare one with `material gold { color: #ffcc44 }`, or use `.color(c)`"),
                        )
                    }
                }
            }
            "color" => {
                let (v, s) = arg(0).unwrap();
                let Some(c) = self.const_vec3(&v, s, "a colour") else { return Value::Error };
                let id = match self.scene.materials.iter().position(|m| m.name.is_none() && m.color == c && m == &Material { color: c, ..Material::default() }) {
                    Some(i) if i > 0 => MaterialId(i as u32),
                    _ => {
                        self.scene.materials.push(Material { color: c, ..Material::default() });
                        MaterialId(self.scene.materials.len() as u32 - 1)
                    }
                };
                Value::Shape(self.push_node(NodeKind::Material { material: id, child }, span))
            }
            _ => unreachable!("every method in the table is handled"),
        }
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn signature_text(params: &[ParamSpec]) -> String {
    params
        .iter()
        .map(|p| match p.default {
            builtins::Default::Required => p.name.to_string(),
            builtins::Default::Num(v) => format!("{} = {v}", p.name),
            builtins::Default::Vec3(v) => format!("{} = [{}, {}, {}]", p.name, v[0], v[1], v[2]),
            builtins::Default::None => format!("{}: …", p.name),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn item_name(item: &ast::Item) -> &str {
    match &item.kind {
        ItemKind::Let { name, .. } | ItemKind::Fn { name, .. } | ItemKind::Param { name, .. } | ItemKind::Material { name, .. } => &name.node,
        _ => "",
    }
}

fn item_name_span(item: &ast::Item) -> Span {
    match &item.kind {
        ItemKind::Let { name, .. } | ItemKind::Fn { name, .. } | ItemKind::Param { name, .. } | ItemKind::Material { name, .. } => name.span,
        _ => item.span,
    }
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn len3(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn cos_sin(ex: &mut crate::expr::Exprs, degrees: ExprId) -> (ExprId, ExprId) {
    let r = ex.unary(Unary::Radians, degrees);
    (ex.unary(Unary::Cos, r), ex.unary(Unary::Sin, r))
}

/// `R = Rz(z) · Ry(y) · Rx(x)`: about X first, then the fixed Y, then the fixed Z (contract §7).
fn euler(ex: &mut crate::expr::Exprs, a: [ExprId; 3]) -> [ExprId; 9] {
    let zero = ex.constant(0.0);
    let one = ex.constant(1.0);
    let (cx, sx) = cos_sin(ex, a[0]);
    let (cy, sy) = cos_sin(ex, a[1]);
    let (cz, sz) = cos_sin(ex, a[2]);
    let nsx = ex.neg(sx);
    let nsy = ex.neg(sy);
    let nsz = ex.neg(sz);
    let rx = [one, zero, zero, zero, cx, nsx, zero, sx, cx];
    let ry = [cy, zero, sy, zero, one, zero, nsy, zero, cy];
    let rz = [cz, nsz, zero, sz, cz, zero, zero, zero, one];
    let yx = ex.mat3_mul(&ry, &rx);
    ex.mat3_mul(&rz, &yx)
}

/// Rodrigues' rotation by `angle` degrees about `axis` (normalized here).
fn axis_angle(ex: &mut crate::expr::Exprs, angle: ExprId, axis: V3) -> [ExprId; 9] {
    let mut l2 = ex.constant(0.0);
    for a in axis {
        let sq = ex.mul(a, a);
        l2 = ex.add(l2, sq);
    }
    let l = ex.unary(Unary::Sqrt, l2);
    let [x, y, z] = axis.map(|a| ex.div(a, l));
    let (c, s) = cos_sin(ex, angle);
    let one = ex.constant(1.0);
    let t = ex.sub(one, c);
    let m = |ex: &mut crate::expr::Exprs, a: ExprId, b: ExprId| {
        let ab = ex.mul(a, b);
        ex.mul(t, ab)
    };
    let (txx, tyy, tzz) = (m(ex, x, x), m(ex, y, y), m(ex, z, z));
    let (txy, txz, tyz) = (m(ex, x, y), m(ex, x, z), m(ex, y, z));
    let (sx, sy, sz) = (ex.mul(s, x), ex.mul(s, y), ex.mul(s, z));
    [
        ex.add(txx, c),
        ex.sub(txy, sz),
        ex.add(txz, sy),
        ex.add(txy, sz),
        ex.add(tyy, c),
        ex.sub(tyz, sx),
        ex.sub(txz, sy),
        ex.add(tyz, sx),
        ex.add(tzz, c),
    ]
}
