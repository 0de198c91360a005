//! Warnings about programs that compile: unused names, `.round`/`.onion` on bounds, and
//! declared Lipschitz bounds that the expression's measured gradient exceeds.

use super::Elaborator;
use sdfc_ir::scene::*;
use sdfc_syntax::Diagnostic;
use sdfc_syntax::ast::ItemKind;

impl<'a, 'd> Elaborator<'a, 'd> {
    /// `round` and `onion` assume an exact distance: on a bound they give a different shape.
    pub(super) fn bound_warnings(&mut self) {
        let exact = sdfc_ir::lipschitz::node_exact(&self.scene);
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
                        .note(
                            "note: twist, bend, non-uniform scale, displace, fields and some primitives give bounds, not exact distances",
                        ),
                );
            }
        }
    }

    /// A `field` or `.displace` whose declared `lipschitz` is below its expression's gradient:
    /// the tracer divides its steps by the bound, so a low one steps through the surface (a dark,
    /// muddy render). The gradient is measured by central differences at 216 points of a grid
    /// (64 for an expression of over a thousand operations) over the shape's box (the displaced shape's, or `[-2, 2]³` for a field or an unbounded
    /// shape), at time 0 with the params at their defaults; a bound is reported when the largest
    /// gradient measured is over 1.2 times it. Reported once per place in the source.
    pub(super) fn lipschitz_warnings(&mut self) {
        let bounds = sdfc_ir::bounds::node_bounds(&self.scene);
        let params = self.scene.default_params();
        let mut seen = std::collections::HashSet::new();
        for node in &self.scene.nodes {
            let (expr, declared, what, b) = match &node.kind {
                NodeKind::Displace { expr, lipschitz, child } => (*expr, *lipschitz, "displacement", bounds[child.0 as usize]),
                NodeKind::Field { expr, lipschitz } => (*expr, *lipschitz, "field", sdfc_ir::bounds::Aabb::INFINITE),
                _ => continue,
            };
            let ex = &self.scene.exprs;
            let order = ex.post_order(&[expr], |_| true);
            let uses_point = order.iter().any(|&e| matches!(ex.get(e), sdfc_ir::Expr::Point(_)));
            if !uses_point || !seen.insert((node.span.file, node.span.start, node.span.end)) {
                continue;
            }
            let b = if b.is_finite() && !b.is_empty() { b } else { sdfc_ir::bounds::Aabb::symmetric([2.0; 3]) };
            let size = (0..3).map(|i| b.max[i] - b.min[i]).fold(0.0f64, f64::max).max(1e-6);
            let h = 1e-4 * size;
            // Fewer samples of a big expression (a model of thousands of operations), whose
            // gradient's peaks are no sharper for it: the lint stays a small part of the compile.
            let n = if order.len() > 1000 { 4 } else { 6 };
            // Each sample and its six neighbours for the central differences, evaluated together.
            let mut points = Vec::with_capacity(n * n * n * 6);
            for k in 0..n * n * n {
                let (i, j, l) = (k % n, (k / n) % n, k / (n * n));
                // Cell centres, nudged off the grid's symmetry planes (where many gradients vanish).
                let t = |c: usize, a: usize| (c as f64 + 0.5 + 0.3 * ((k * 7 + a * 3) as f64 * 0.618_034).fract() - 0.15) / n as f64;
                let p: [f64; 3] = std::array::from_fn(|a| b.min[a] + (b.max[a] - b.min[a]) * t([i, j, l][a], a));
                for a in 0..3 {
                    let (mut hi, mut lo) = (p, p);
                    hi[a] += h;
                    lo[a] -= h;
                    points.extend([hi, lo]);
                }
            }
            let d = self.scene.exprs.eval_at(expr, 0.0, &params, &points);
            let mut measured = 0.0f64;
            for six in d.chunks(6) {
                let g: Vec<f64> = (0..3).map(|a| (six[2 * a] - six[2 * a + 1]) / (2.0 * h)).collect();
                let m = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                if m.is_finite() {
                    measured = measured.max(m);
                }
            }
            if measured > 1.2 * declared {
                let suggest = (measured * 1.1 * 10.0).ceil() / 10.0;
                self.diags.push(
                    Diagnostic::warning("lipschitz", format!("this {what}'s gradient reaches {measured:.2}, above its declared lipschitz bound {declared}"))
                        .at(node.span, format!("measured at {} points of its box", n * n * n))
                        .note(format!("help: declare `lipschitz: {suggest}`; the tracer divides its steps by the bound, so one that is too low steps through the surface and the render comes out dark and muddy")),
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
