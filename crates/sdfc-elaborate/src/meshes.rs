//! Imported meshes: every `mesh("path")` call in the program's files, found in the syntax trees
//! and read once through the [`SourceLoader`] before anything is evaluated (as imports are), so
//! that evaluation stays pure. A file that cannot be read or is not a mesh is an error at the
//! path; a mesh with a border or with triangles left out is a warning there.

use super::{Elaborator, SourceLoader, Value, limits};
use sdfc_ir::imported::ImportedMesh;
use sdfc_ir::scene::NodeKind;
use sdfc_syntax::ast::{self, BlockItem, ExprKind, ItemKind};
use sdfc_syntax::{Diagnostic, FileId, Span};
use std::collections::HashMap;
use std::sync::Arc;

/// The meshes read, by the span of the path's string.
pub(super) type Meshes = HashMap<Span, Arc<ImportedMesh>>;

pub(super) fn load_meshes(files: &[(FileId, ast::File)], loader: &mut dyn SourceLoader, diags: &mut Vec<Diagnostic>) -> Meshes {
    let mut paths = vec![];
    for (file, ast) in files {
        for item in &ast.items {
            item_paths(item, &mut |span, path| paths.push((*file, span, path.to_string())));
        }
    }
    let mut meshes = Meshes::new();
    for (file, span, path) in paths {
        match loader.load_mesh(file, &path) {
            Err(message) => diags.push(
                Diagnostic::error("mesh", format!("cannot import the mesh \"{path}\": {message}"))
                    .at(span, "this mesh cannot be read")
                    .note("note: mesh paths are relative to the scene file; STL (binary or ASCII), OBJ, PLY and GLB files are read"),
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
                meshes.insert(span, mesh);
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
        let Some(mesh) = self.meshes.get(&path).cloned() else { return Value::Error };
        if self.scene.nodes.len() + 1 >= limits::MAX_NODES {
            return self.error(
                Diagnostic::error("limit", format!("the scene has more than {} shapes", limits::MAX_NODES)).at(span, "too many shapes"),
            );
        }
        Value::Shape(self.push_node(NodeKind::ImportedMesh(mesh), span))
    }
}

/// Calls `f` with each `mesh("path")` call's path and its span in the item.
fn item_paths(item: &ast::Item, f: &mut dyn FnMut(Span, &str)) {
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

fn block_paths(block: &ast::Block, f: &mut dyn FnMut(Span, &str)) {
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

fn expr_paths(e: &ast::Expr, f: &mut dyn FnMut(Span, &str)) {
    match &e.kind {
        ExprKind::Call { callee, args, block } => {
            let args = args.as_deref().unwrap_or_default();
            if callee.node == "mesh"
                && let Some(ast::Arg { name: None, value: ast::Expr { kind: ExprKind::Str(path), span } }) = args.first()
            {
                f(*span, path);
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
