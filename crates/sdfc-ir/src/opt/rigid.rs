//! Nested translations and rotations folded into one rigid map per chain.
//!
//! `translate(v)` is `Rigid(I, v)` and `rotate(R)` is `Rigid(R, 0)`; an outer `Rigid(R1, t1)`
//! around an inner `Rigid(R2, t2)` is `Rigid(R1 R2, t1 + R1 t2)`, because the child is evaluated
//! at `R2ᵀ (R1ᵀ (p - t1) - t2) = (R1 R2)ᵀ (p - (t1 + R1 t2))`.
//!
//! Invariant: the distance at every point is unchanged up to float rounding (the matrices are
//! multiplied in f64 when constant, then rounded once).

use super::rewrite;
use crate::expr::{ExprId, Exprs};
use crate::scene::*;

pub fn run(mut scene: Scene) -> Scene {
    // The walk reads nodes only: the arena moves out and back.
    let mut exprs = std::mem::take(&mut scene.exprs);
    let rewritten = rewrite(&scene, |b, node, kind| {
        let NodeKind::Transform { transform, child } = kind else { return b.push(kind, node.span) };
        let (r, t) = match transform {
            Transform::Translate(v) => (identity(&mut exprs), v),
            Transform::Rotate(m) => (m, [exprs.constant(0.0); 3]),
            Transform::Rigid { rotation, translation } => (rotation, translation),
            other => return b.push(NodeKind::Transform { transform: other, child }, node.span),
        };
        let (r, t, child) = match b.kind(child).clone() {
            NodeKind::Transform { transform: Transform::Rigid { rotation: r2, translation: t2 }, child: inner } => {
                let r12 = exprs.mat3_mul(&r, &r2);
                let rt2 = matvec(&mut exprs, &r, &t2);
                let t12 = [0, 1, 2].map(|i| exprs.add(t[i], rt2[i]));
                (r12, t12, inner)
            }
            _ => (r, t, child),
        };
        b.push(NodeKind::Transform { transform: Transform::Rigid { rotation: r, translation: t }, child }, node.span)
    });
    let mut out = rewritten.into_scene(scene);
    out.exprs = exprs;
    out
}

fn identity(ex: &mut Exprs) -> [ExprId; 9] {
    let (z, o) = (ex.constant(0.0), ex.constant(1.0));
    [o, z, z, z, o, z, z, z, o]
}

fn matvec(ex: &mut Exprs, a: &[ExprId; 9], v: &[ExprId; 3]) -> [ExprId; 3] {
    let zero = ex.constant(0.0);
    let mut out = [zero; 3];
    for r in 0..3 {
        let mut acc = zero;
        for k in 0..3 {
            let m = ex.mul(a[r * 3 + k], v[k]);
            acc = ex.add(acc, m);
        }
        out[r] = acc;
    }
    out
}
