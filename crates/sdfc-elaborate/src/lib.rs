//! `sdfc-elaborate`: ASTs of a program's files to the scene IR. Pure.
//!
//! This is name resolution, type checking and compile-time evaluation in one walk: `let`, `fn`
//! and `for` are evaluated away, arguments are bound to the tables in [`sdfc_ir::builtins`], and
//! what is left is a shape DAG whose numbers are (folded) expressions. Errors never stop the walk:
//! a failed expression becomes [`Value::Error`], which is silently accepted everywhere, so each
//! mistake is reported once.
//!
//! Files come from a [`SourceLoader`] supplied by the driver, which keeps this crate free of IO.
//!
//! One module per part of the language: `imports`, `names` (every name resolved once, lexically,
//! before evaluation), `scope` (the values of names), `settings` (the
//! settings items), `expr` (expressions), `bind` (the one argument binder), `calls`
//! (functions and primitives), `blocks` (blocks and loops), `functions` (built-in
//! functions), `methods` (shape methods) and `lints` (warnings).

mod bind;
mod blocks;
mod calls;
mod expr;
mod functions;
mod imports;
mod lints;
mod meshes;
mod methods;
mod names;
mod polygon;
mod scope;
mod settings;
mod shadowing;

use names::Binding;
pub use names::{Def, DefId, DefKind, Implicit, Names};
use scope::item_name_span;
use sdfc_ir::expr::ExprId;
use sdfc_ir::limits;
use sdfc_ir::scene::*;
use sdfc_syntax::ast::{self, ItemKind};
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::{HashMap, HashSet};

/// Reads imported files for the elaborator. `load` resolves `path` relative to the file `from`
/// and returns the file's id and text. The same file must always get the same id.
pub trait SourceLoader {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String>;

    /// The mesh at `path` (relative to file `from`) for `mesh(path)`, read and made ready to
    /// measure ([`sdfc_ir::imported::ImportedMesh::new`]), or why it cannot be.
    fn load_mesh(&mut self, _from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::ImportedMesh>, String> {
        Err(format!("meshes are not available here (`{path}`)"))
    }

    /// The level set at `path` (relative to file `from`) for `levelset(path)`: a 3MF's implicit
    /// function read as an expression ([`sdfc_ir::imported::field::ImportedField`]), or why it
    /// cannot be.
    fn load_field(&mut self, _from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::field::ImportedField>, String> {
        Err(format!("level sets are not available here (`{path}`)"))
    }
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
    /// What each top-level `let` evaluated to, by the span of its name: a constant as the
    /// language writes it (`0.5`, `[1, 0, 0]`, `true`), else its type (`a shape`, `a number that
    /// depends on time or params`). For the language server's hover.
    pub values: Vec<(Span, String)>,
    /// Every definition of the program and every use of one, for the language server.
    pub names: Names,
    /// The syntax tree of each file that was read, the main file first.
    pub parsed: Vec<(FileId, ast::File)>,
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
    imports::load_imports(0, &mut files, &mut index, &mut chain, &mut vec![], loader, &mut diags);
    let file_ids = files.iter().map(|(f, _)| *f).collect();
    // After a syntax error the AST is partial: a missing scene or an unused name is then most
    // likely a consequence, not a second mistake, so those reports are held back.
    let syntax_errors = sdfc_syntax::diagnostic::has_errors(&diags);
    let names = names::resolve(&files, syntax_errors, &mut diags);
    let meshes = meshes::load_meshes(&files, loader, &mut diags);
    let mut el = Elaborator::new(&files, &names, &meshes, &mut diags);
    el.quiet_cascades = syntax_errors;
    el.run();
    let values = el.let_values();
    let scene = el.finish();
    // Reading order: by file, then position; diagnostics without a span keep their place at the end.
    let key = |d: &Diagnostic| d.primary_span().map_or((u32::MAX, u32::MAX), |s| (s.file.0, s.start));
    diags.sort_by_key(key);
    // A function's body is evaluated at each call: what is wrong in it is said once.
    let mut once: Vec<Diagnostic> = Vec::with_capacity(diags.len());
    for d in diags {
        let said = once.iter().rev().take_while(|o| key(o) == key(&d)).any(|o| *o == d);
        if !said {
            once.push(d);
        }
    }
    let diags = once;
    let ok = !sdfc_syntax::diagnostic::has_errors(&diags);
    Elaborated { scene: if ok { scene } else { None }, diagnostics: diags, files: file_ids, values, names, parsed: files }
}

/// A folded constant as a scene would write it: the shortest text that reads back the same f64.
fn format_number(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 { format!("{}", v as i64) } else { format!("{v}") }
}

/// A value during elaboration.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Num(ExprId),
    /// 2 to 4 components.
    Vec(Vec<ExprId>),
    Bool(bool),
    Shape(NodeId),
    /// A 2D shape (contract §5b): a node whose distance is the same at every `z`, until lifted.
    Profile(NodeId),
    Material(MaterialId),
    /// An expression that failed; its error is already reported.
    Error,
}

impl Value {
    pub(crate) fn type_name(&self) -> &'static str {
        match self {
            Value::Num(_) => "a number",
            Value::Vec(v) if v.len() == 3 => "a vec3",
            Value::Vec(v) if v.len() == 2 => "a vec2",
            Value::Vec(_) => "a vec4",
            Value::Bool(_) => "a boolean",
            Value::Shape(_) => "a shape",
            Value::Profile(_) => "a profile",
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
    names: &'a Names,
    meshes: &'a meshes::Imported,
    diags: &'d mut Vec<Diagnostic>,
    globals: HashMap<&'a str, Global<'a>>,
    lets: HashMap<&'a str, LetState>,
    params: HashMap<&'a str, u32>,
    materials_by_name: HashMap<&'a str, MaterialId>,
    used: HashSet<&'a str>,
    /// The values of the names in scope, innermost last.
    locals: shadowing::Shadowing<Binding, Value>,
    call_depth: usize,
    /// The functions being called, outermost first (recursion is found here), and those whose
    /// recursion was reported.
    calling: Vec<&'a str>,
    recursion_reported: HashSet<&'a str>,
    /// Shapes produced inside `for` loops so far, and how deep in loops the walk is.
    unrolled: usize,
    loop_depth: usize,
    unroll_reported: bool,
    scene: Scene,
    root: Option<NodeId>,
    quiet_cascades: bool,
}

impl<'a, 'd> Elaborator<'a, 'd> {
    fn new(files: &'a [(FileId, ast::File)], names: &'a Names, meshes: &'a meshes::Imported, diags: &'d mut Vec<Diagnostic>) -> Self {
        let mut exprs = sdfc_ir::expr::Exprs::default();
        let materials = vec![Material::constant(&mut exprs, None, &MaterialAt::default())];
        let camera = Camera::constant(&mut exprs, &View::default());
        let scene = Scene {
            exprs,
            nodes: vec![],
            root: NodeId(0),
            materials,
            params: vec![],
            camera,
            lights: vec![],
            render: RenderSettings::default(),
            uses_time: false,
            sky: None,
            volumes: vec![],
        };
        Elaborator {
            files,
            names,
            meshes,
            diags,
            globals: HashMap::new(),
            lets: HashMap::new(),
            params: HashMap::new(),
            materials_by_name: HashMap::new(),
            used: HashSet::new(),
            locals: Default::default(),
            call_depth: 0,
            calling: vec![],
            recursion_reported: HashSet::new(),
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
        // Global names, imported files included: each name's first definition (`names`).
        for (f, i) in self.names.global_items() {
            let item = &self.files[f].1.items[i];
            let kind = match &item.kind {
                ItemKind::Let { .. } => GlobalKind::Let,
                ItemKind::Fn { .. } => GlobalKind::Fn,
                ItemKind::Param { .. } => GlobalKind::Param,
                _ => GlobalKind::Material,
            };
            self.globals.insert(scope::item_name(item), Global { kind, item });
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
        let mut sky_seen: Option<Span> = None;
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
                ItemKind::Volume { fields } => self.volume_item(fields, item.span),
                ItemKind::Sky { fields } => {
                    if let Some(prev) = sky_seen {
                        self.diags.push(
                            Diagnostic::error("duplicate", "a program has at most one `sky` block")
                                .at(item.span, "second sky")
                                .with(prev, "first sky"),
                        );
                    }
                    sky_seen = Some(item.span);
                    self.sky_item(fields, item.span);
                }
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
            let light = Light::default_light(&mut self.scene.exprs);
            self.scene.lights.push(light);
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
                let members = self.block_shapes(body);
                let mut children = vec![];
                for m in members {
                    if m.profile {
                        self.diags.push(
                            Diagnostic::error("type", "a profile is 2D: a scene holds solids")
                                .at(m.span, "this is a profile")
                                .note("help: lift it into a solid with `.extrude(height)` or `.revolve(offset)`"),
                        );
                    } else {
                        children.push(m.node);
                    }
                }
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

    fn let_values(&self) -> Vec<(Span, String)> {
        let number = |id: ExprId| match self.scene.exprs.as_const(id) {
            Some(v) => Ok(format_number(v)),
            None => Err(()),
        };
        let mut out = Vec::new();
        for (name, state) in &self.lets {
            let (Some(g), LetState::Done(v)) = (self.globals.get(name), state) else { continue };
            let text = match v {
                Value::Num(id) => number(*id).unwrap_or_else(|()| "a number that depends on time or params".into()),
                Value::Vec(ids) => match ids.iter().map(|id| number(*id)).collect::<Result<Vec<_>, ()>>() {
                    Ok(parts) => format!("[{}]", parts.join(", ")),
                    Err(()) => format!("{} that depends on time or params", v.type_name()),
                },
                Value::Bool(b) => b.to_string(),
                Value::Error => continue,
                other => other.type_name().to_string(),
            };
            out.push((item_name_span(g.item), text));
        }
        out.sort_by_key(|(s, _)| (s.file, s.start));
        out
    }

    fn finish(mut self) -> Option<Scene> {
        let root = self.root?;
        self.bound_warnings();
        self.lipschitz_warnings();
        // Keep the root last (scene invariant): it is, since it was built last.
        debug_assert_eq!(root.0 as usize, self.scene.nodes.len() - 1);
        self.scene.root = root;
        Some(self.scene)
    }
}
