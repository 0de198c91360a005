//! Imported meshes and level sets: every `mesh("path")` and `levelset("path")` call in the
//! program's files, found in the syntax trees and read once through the [`SourceLoader`] before
//! anything is evaluated (as imports are), so that evaluation stays pure. A file that cannot be
//! read or is not a mesh (a level set) is an error at the path; a mesh with a border or with
//! triangles left out, and a level set that is not a distance, are warnings there.

use super::{Elaborator, SourceLoader, Value, limits};
use sdfc_ir::imported::ImportedMesh;
use sdfc_ir::imported::field::ImportedField;
use sdfc_ir::scene::NodeKind;
use sdfc_syntax::ast::{self, BlockItem, ExprKind, ItemKind};
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::HashMap;
use std::sync::Arc;

/// The gradient above which a level set is said not to be a distance: past what sdfc's own
/// blends reach (a chamfer's √2), so that a scene exported by sdfc reads back without a warning.
const NOT_A_DISTANCE: f64 = 1.5;

/// The meshes and level sets read, by the span of the path's string.
#[derive(Default)]
pub(super) struct Imported {
    pub meshes: HashMap<Span, Arc<ImportedMesh>>,
    pub fields: HashMap<Span, Arc<ImportedField>>,
}

pub(super) fn load_meshes(files: &[(FileId, ast::File)], loader: &mut dyn SourceLoader, diags: &mut Vec<Diagnostic>) -> Imported {
    let mut paths = vec![];
    for (file, ast) in files {
        for item in &ast.items {
            item_paths(item, &mut |callee, span, path| paths.push((*file, callee, span, path.to_string())));
        }
    }
    let mut meshes = Imported::default();
    for (file, callee, span, path) in paths {
        if callee == "levelset" {
            match loader.load_field(file, &path) {
                Err(message) => diags.push(
                    Diagnostic::error("levelset", format!("cannot import the level set \"{path}\": {message}"))
                        .at(span, "this level set cannot be read")
                        .note("note: level set paths are relative to the scene file; 3MF files with an implicit function and a level set are read"),
                ),
                Ok(field) => {
                    meshes.fields.insert(span, field);
                }
            }
            continue;
        }
        match loader.load_mesh(file, &path) {
            Err(message) => diags.push(
                Diagnostic::error("mesh", format!("cannot import the mesh \"{path}\": {message}"))
                    .at(span, "this mesh cannot be read")
                    .note("note: mesh paths are relative to the scene file; STL (binary or ASCII), OBJ, PLY, GLB and 3MF files are read"),
            ),
            Ok(mesh) => {
                if mesh.boundary_edges > 0 {
                    diags.push(
                        Diagnostic::warning(
                            "open-mesh",
                            format!(
                                "the mesh \"{path}\" is not closed: {} edge{} border only one triangle",
                                mesh.boundary_edges,
                                if mesh.boundary_edges == 1 { "" } else { "s" }
                            ),
                        )
                        .at(span, "this mesh has holes")
                        .note("note: inside and outside are told by the winding number, which is right away from the holes; near one, the sign may flip"),
                    );
                }
                if mesh.degenerate > 0 {
                    diags.push(
                        Diagnostic::warning(
                            "degenerate-triangles",
                            format!(
                                "{} triangle{} of the mesh \"{path}\" {} zero area and {} left out",
                                mesh.degenerate,
                                if mesh.degenerate == 1 { "" } else { "s" },
                                if mesh.degenerate == 1 { "has" } else { "have" },
                                if mesh.degenerate == 1 { "is" } else { "are" }
                            ),
                        )
                        .at(span, "in this mesh"),
                    );
                }
                meshes.meshes.insert(span, mesh);
            }
        }
    }
    meshes
}

impl<'a, 'd> Elaborator<'a, 'd> {
    /// `mesh(path)`: the mesh read before evaluation ([`load_meshes`]), as a shape.
    pub(super) fn mesh(&mut self, args: &[ast::Arg], span: Span) -> Value {
        let help = "help: `mesh(\"part.stl\")`, the path a string relative to the scene file";
        let path = match args {
            [ast::Arg { name: None, value: ast::Expr { kind: ExprKind::Str(_), span: at } }] => *at,
            [] => return self.error(Diagnostic::error("arguments", "`mesh` takes the path of a mesh file").at(span, "no path").note(help)),
            [one] => {
                return self.error(
                    Diagnostic::error("arguments", "`mesh` takes the path of a mesh file as a string written in the call")
                        .at(one.value.span, "not a string")
                        .note(help),
                );
            }
            [_, extra, ..] => {
                return self.error(
                    Diagnostic::error("arguments", "`mesh` takes one argument, the path").at(extra.value.span, "extra argument").note(help),
                );
            }
        };
        // A mesh that could not be read was reported where it was read.
        let Some(mesh) = self.meshes.meshes.get(&path).cloned() else { return Value::Error };
        if self.scene.nodes.len() + 1 >= limits::MAX_NODES {
            return self.error(
                Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"),
            );
        }
        Value::Shape(self.push_node(NodeKind::ImportedMesh(mesh), span))
    }
}

impl<'a, 'd> Elaborator<'a, 'd> {
    /// `levelset(path)`: the level set read before evaluation, as a `field` of its expression.
    pub(super) fn levelset(&mut self, args: &[ast::Arg], span: Span) -> Value {
        let help = "help: `levelset(\"part.3mf\")` (the path a string relative to the scene file), or `levelset(\"part.3mf\", lipschitz: 2)` with the bound to trace it with";
        let (path, rest) = match args {
            [ast::Arg { name: None, value: ast::Expr { kind: ExprKind::Str(_), span: at } }, rest @ ..] => (*at, rest),
            [] => {
                return self
                    .error(Diagnostic::error("arguments", "`levelset` takes the path of a 3MF file").at(span, "no path").note(help));
            }
            [one, ..] => {
                return self.error(
                    Diagnostic::error("arguments", "`levelset` takes the path of a 3MF file as a string written in the call")
                        .at(one.value.span, "not a string")
                        .note(help),
                );
            }
        };
        // `lipschitz:`, the bound the level set is traced with, given by the user.
        let mut declared = None;
        for a in rest {
            if a.name.as_ref().map(|n| n.node.as_str()) != Some("lipschitz") || declared.is_some() {
                return self.error(
                    Diagnostic::error("arguments", "`levelset` takes the path and, named, `lipschitz:`")
                        .at(a.value.span, "extra argument")
                        .note(help),
                );
            }
            let v = self.eval_args(std::slice::from_ref(a)).pop().unwrap_or(Value::Error);
            match self.const_num(&v, a.value.span, "a level set's lipschitz bound") {
                Some(l) if l > 0.0 => declared = Some((l, a.value.span)),
                Some(_) => return self.error(Diagnostic::error("range", "lipschitz must be positive").at(a.value.span, "not positive")),
                None => return Value::Error,
            }
        }
        let Some(field) = self.meshes.fields.get(&path).cloned() else { return Value::Error };
        if self.scene.nodes.len() + 1 >= limits::MAX_NODES {
            return self.error(
                Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"),
            );
        }
        // The field's expression, copied into the scene's arena (the point stays the point).
        let mut copied: HashMap<sdfc_ir::ExprId, sdfc_ir::ExprId> = HashMap::new();
        for e in field.exprs.post_order(&[field.distance], |_| true) {
            let get = |id: sdfc_ir::ExprId| copied[&id];
            let id = match field.exprs.get(e) {
                sdfc_ir::Expr::Const(v) => self.scene.exprs.constant(v),
                sdfc_ir::Expr::Point(i) => self.scene.exprs.point(i),
                sdfc_ir::Expr::Time => self.scene.exprs.time(),
                sdfc_ir::Expr::Param(_) => unreachable!("an imported level set has no params"),
                sdfc_ir::Expr::Unary(op, a) => self.scene.exprs.unary(op, get(a)),
                sdfc_ir::Expr::Binary(op, a, b) => self.scene.exprs.binary(op, get(a), get(b)),
                sdfc_ir::Expr::Ternary(op, a, b, c) => self.scene.exprs.ternary(op, get(a), get(b), get(c)),
            };
            copied.insert(e, id);
        }
        let expr = copied[&field.distance];
        let pathname = &field.path;
        let lipschitz = match declared {
            // A declared bound is held to the measured gradient by the Lipschitz lint, as a `field`'s is.
            Some((l, _)) => l,
            None => {
                if field.measured > NOT_A_DISTANCE {
                    self.diags.push(
                        Diagnostic::warning(
                            "not-a-distance",
                            format!(
                                "the level set \"{pathname}\" is not a distance: its gradient reaches {:.3}, so it is traced with the bound {:.3}",
                                field.measured, field.lipschitz
                            ),
                        )
                        .at(path, "this level set")
                        .note("note: rendering it takes smaller steps; its surface is where it is 0 all the same; `lipschitz:` sets the bound and says it is known"),
                    );
                }
                field.lipschitz
            }
        };
        Value::Shape(self.push_node(NodeKind::Field { expr, lipschitz }, span))
    }
}

/// Calls `f` with each `mesh("path")` and `levelset("path")` call's name, path and its span in
/// the item.
fn item_paths(item: &ast::Item, f: &mut dyn FnMut(&'static str, Span, &str)) {
    match &item.kind {
        ItemKind::Import { .. } => {}
        ItemKind::Let { value, .. } => expr_paths(value, f),
        ItemKind::Param { default, min, max, .. } => [default, min, max].into_iter().for_each(|e| expr_paths(e, f)),
        ItemKind::Fn { params, body, .. } => {
            params.iter().filter_map(|p| p.default.as_ref()).for_each(|e| expr_paths(e, f));
            expr_paths(body, f);
        }
        ItemKind::Material { fields, .. }
        | ItemKind::Camera { fields }
        | ItemKind::Light { fields }
        | ItemKind::Render { fields }
        | ItemKind::Sky { fields }
        | ItemKind::Volume { fields } => fields.iter().for_each(|s| expr_paths(&s.value, f)),
        ItemKind::Scene { body } => block_paths(body, f),
    }
}

fn block_paths(block: &ast::Block, f: &mut dyn FnMut(&'static str, Span, &str)) {
    for item in &block.items {
        match item {
            BlockItem::Let { value, .. } | BlockItem::Expr(value) => expr_paths(value, f),
            BlockItem::For { start, end, body, .. } => {
                expr_paths(start, f);
                expr_paths(end, f);
                block_paths(body, f);
            }
        }
    }
}

fn expr_paths(e: &ast::Expr, f: &mut dyn FnMut(&'static str, Span, &str)) {
    match &e.kind {
        ExprKind::Call { callee, args, block } => {
            let args = args.as_deref().unwrap_or_default();
            let import = ["mesh", "levelset"].into_iter().find(|n| callee.node == *n);
            if let Some(name) = import
                && let Some(ast::Arg { name: None, value: ast::Expr { kind: ExprKind::Str(path), span } }) = args.first()
            {
                f(name, *span, path);
            }
            args.iter().for_each(|a| expr_paths(&a.value, f));
            if let Some(b) = block {
                block_paths(b, f);
            }
        }
        ExprKind::Method { receiver, args, .. } => {
            expr_paths(receiver, f);
            args.iter().for_each(|a| expr_paths(&a.value, f));
        }
        ExprKind::Member { receiver, .. } | ExprKind::Neg(receiver) => expr_paths(receiver, f),
        ExprKind::Binary(_, a, b) => {
            expr_paths(a, f);
            expr_paths(b, f);
        }
        ExprKind::Vector(items) => items.iter().for_each(|x| expr_paths(x, f)),
        ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Color(_) | ExprKind::Str(_) | ExprKind::Name(_) | ExprKind::Error => {}
    }
}
