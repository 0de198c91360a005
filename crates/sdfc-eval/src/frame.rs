//! The one place that chooses how the CPU evaluates a frame's points: the tape where the scene
//! fits in one ([`super::tape::MAX_OPS`]), the tree evaluator otherwise. `sdfc eval`, the mesher
//! and the tests read distances and materials through it, so a scene too large for a tape is
//! slower there, never refused.

use super::tape::{Scratch, Tape};
use super::tree::Evaluator;
use sdfc_ir::analysis::SceneInfo;
use sdfc_ir::scene::{Grids, MaterialId, Scene};

/// A scene's distance (and, when asked for, the nearest material) at one instant and one
/// assignment of its params.
pub struct FrameEvaluator<'s> {
    how: How<'s>,
}

enum How<'s> {
    /// A scene that is one field: its expression's tape, pruned over runs of points.
    Field(crate::expr_tape::ExprTape),
    Tape {
        distance: Tape,
        hit: Option<Tape>,
    },
    Tree(Evaluator<'s>),
}

/// One thread's working memory for a [`FrameEvaluator`].
pub struct FrameRegisters {
    field: crate::expr_tape::ExprScratch,
    distance: Option<Scratch>,
    hit: Option<Scratch>,
}

impl<'s> FrameEvaluator<'s> {
    /// The evaluator of `scene` at `time` with `params`, reading culled unions' lists as
    /// `grids` says; with `hits`, it also gives the nearest material.
    pub fn new(scene: &'s Scene, info: &SceneInfo, time: f64, params: &[f64], grids: Grids, hits: bool) -> FrameEvaluator<'s> {
        if let (sdfc_ir::NodeKind::Field { expr, .. }, false) = (&scene.node(scene.root).kind, hits) {
            return FrameEvaluator { how: How::Field(crate::expr_tape::ExprTape::new(&scene.exprs, *expr, time, params)) };
        }
        let distance = Tape::new(scene, info, time, params, grids);
        let hit = if hits { Some(Tape::new_hit(scene, info, time, params, grids)) } else { None };
        let how = match (distance, hit) {
            (Ok(distance), None) => How::Tape { distance, hit: None },
            (Ok(distance), Some(Ok(hit))) => How::Tape { distance, hit: Some(hit) },
            _ => How::Tree(Evaluator { grids, ..Evaluator::with_inputs(scene, time, params.to_vec()) }),
        };
        FrameEvaluator { how }
    }

    /// The contract's distance at points of a prepared scene, at `time` with `params`: culled
    /// unions evaluated as the unions they stand for, no materials.
    pub fn points(prepared: &'s sdfc_ir::Prepared, time: f64, params: &[f64]) -> FrameEvaluator<'s> {
        FrameEvaluator::new(prepared.scene(), prepared.info(), time, params, Grids::Off, false)
    }

    /// The tree evaluator alone: what a scene too large for a tape gets (and what tests compare
    /// the tape's results with).
    pub fn tree(scene: &'s Scene, time: f64, params: &[f64], grids: Grids) -> FrameEvaluator<'s> {
        FrameEvaluator { how: How::Tree(Evaluator { grids, ..Evaluator::with_inputs(scene, time, params.to_vec()) }) }
    }

    /// Whether the points go through the tape (the fast path) rather than the tree.
    pub fn uses_tape(&self) -> bool {
        matches!(self.how, How::Tape { .. } | How::Field(_))
    }

    /// Working memory for one thread.
    pub fn registers(&self) -> FrameRegisters {
        match &self.how {
            How::Tape { distance, hit } => {
                FrameRegisters { field: Default::default(), distance: Some(distance.scratch()), hit: hit.as_ref().map(Tape::scratch) }
            }
            How::Field(_) | How::Tree(_) => FrameRegisters { field: Default::default(), distance: None, hit: None },
        }
    }

    /// The distance at each of `points`.
    pub fn distances(&self, registers: &mut FrameRegisters, points: &[[f64; 3]], out: &mut [f64]) {
        assert_eq!(points.len(), out.len());
        match &self.how {
            How::Field(tape) => tape.eval_points(&mut registers.field, points, out),
            How::Tape { distance, .. } => distance.eval(registers.distance.as_mut().expect("the tape's registers"), points, out),
            How::Tree(ev) => {
                for (o, p) in out.iter_mut().zip(points) {
                    *o = ev.distance(*p);
                }
            }
        }
    }

    /// The distance and the nearest surface's material at each of `points`. Needs an evaluator
    /// made with `hits`.
    pub fn hits(&self, registers: &mut FrameRegisters, points: &[[f64; 3]], out: &mut [(f64, MaterialId)]) {
        assert_eq!(points.len(), out.len());
        match &self.how {
            How::Tape { hit, .. } => {
                let hit = hit.as_ref().expect("an evaluator made with hits");
                hit.eval_hit(registers.hit.as_mut().expect("the hit tape's registers"), points, out)
            }
            How::Tree(ev) => {
                for (o, p) in out.iter_mut().zip(points) {
                    *o = ev.hit(*p);
                }
            }
            How::Field(_) => unreachable!("an evaluator made with hits has the tape or the tree"),
        }
    }
}
