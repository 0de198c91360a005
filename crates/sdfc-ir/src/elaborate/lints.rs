//! Warnings about programs that compile: unused names, and `.round`/`.onion` on bounds.

use super::Elaborator;
use crate::scene::*;
use sdfc_syntax::Diagnostic;
use sdfc_syntax::ast::ItemKind;

impl<'a, 'd> Elaborator<'a, 'd> {
    /// `round` and `onion` assume an exact distance: on a bound they give a different shape.
    pub(super) fn bound_warnings(&mut self) {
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

    pub(super) fn unused_warnings(&mut self) {
        if self.quiet_cascades {
            return;
        }
        let main_items = &self.files[0].1.items;
        for item in main_items {
            let (name, what) = match &item.kind {
                ItemKind::Let { name, .. } => (name, "let"),
                ItemKind::Fn { name, .. } => (name, "fn"),
                ItemKind::Param { name, .. } => (name, "param"),
                ItemKind::Material { name, .. } => (name, "material"),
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

}
