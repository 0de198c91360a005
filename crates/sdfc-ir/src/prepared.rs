//! A scene made ready once for every back end: the optimized IR and its analysis. The renderer
//! (GPU and CPU), the CPU evaluators, the mesher and the preview all read one `Prepared`, so
//! the analysis is computed once and no command glues the stages together by hand.
//!
//! Invariant: `info` is `SceneInfo::of(&scene)` (or, for the benchmark's experiments alone,
//! that analysis with a part turned off: [`Prepared::with_info`]); the fields are read-only
//! once prepared (a changed scene is prepared again).

use crate::aabb::Aabb;
use crate::analysis::SceneInfo;
use crate::opt::{OptLevel, optimize_owned};
use crate::scene::Scene;

pub struct Prepared {
    scene: Scene,
    info: SceneInfo,
}

impl Prepared {
    /// The scene as it is (already optimized, or at `-O0`), with its analysis.
    pub fn new(scene: Scene) -> Prepared {
        let info = SceneInfo::of(&scene);
        Prepared { scene, info }
    }

    /// The scene with an analysis the caller changed: for experiments that compare tracers
    /// over one analysis with a part turned off (the benchmark's table of the plane split).
    /// Everything else prepares with [`Prepared::new`].
    pub fn with_info(scene: Scene, info: SceneInfo) -> Prepared {
        Prepared { scene, info }
    }

    /// The elaborated scene after the optimizer at `level`, with its analysis.
    pub fn optimized(scene: Scene, level: OptLevel) -> Prepared {
        Prepared::new(optimize_owned(scene, level))
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn info(&self) -> &SceneInfo {
        &self.info
    }

    /// The scene back, to change it and prepare it again.
    pub fn into_scene(self) -> Scene {
        self.scene
    }

    /// The root's bounds where they are finite and not empty (what the tracer clips rays to and
    /// the mesher meshes).
    pub fn bounds(&self) -> Option<Aabb> {
        self.info.root_bounds(&self.scene)
    }

    /// The default value of every param, in declaration order.
    pub fn default_params(&self) -> Vec<f64> {
        self.scene.default_params()
    }
}
