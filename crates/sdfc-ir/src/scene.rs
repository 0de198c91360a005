//! The scene IR: a tree of shape nodes in an arena, plus the scene's settings.
//!
//! This is what the optimizer rewrites, the CPU evaluator runs and the WGSL emitter prints. Every
//! number in it is an [`ExprId`] into [`Scene::exprs`]; settings that must be known at compile time
//! (camera, lights, render block, materials) are plain `f64`.
//!
//! Invariants: children come before their parents in `nodes` (a node only refers to smaller ids),
//! and `root` is the last node, so a forward walk visits every child before its parent.

use crate::blend::BlendKind;
pub use crate::blend::CombineOp;
pub use crate::expr::V3;
use crate::expr::{ExprId, Exprs};
pub use crate::ids::{MaterialId, NodeId};
pub use crate::params::Param;
use crate::prim::{Exactness, PrimDef, PrimKind};
pub use crate::records::{CullGrid, Grids};
use crate::warp::{WarpDef, WarpKind};
use sdfc_syntax::Span;

/// A primitive with its arguments resolved (defaults filled in, numbers broadcast to vectors),
/// flattened to scalars in the order of its parameters ([`crate::prim`]).
#[derive(Clone, Debug, PartialEq, Hash)]
pub struct Prim {
    pub kind: PrimKind,
    pub args: Vec<ExprId>,
}

impl Prim {
    pub fn def(&self) -> &'static PrimDef {
        self.kind.def()
    }

    pub fn name(&self) -> &'static str {
        self.kind.name()
    }

    /// Whether the distance is exact (outside, at least: contract §5) rather than a bound.
    pub fn is_exact(&self) -> bool {
        self.def().exactness != Exactness::Bound
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Blend {
    Hard,
    /// A blend of [`crate::blend::BLENDS`] with its argument `k` and its second argument (the
    /// blend's default, or `k` again where it has none).
    Soft {
        kind: BlendKind,
        k: ExprId,
        second: ExprId,
    },
}

/// A change of the evaluation point (or of the distance, for scale) applied to one child.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Transform {
    /// Evaluate the child at `p - v`.
    Translate(V3),
    /// Evaluate the child at `transpose(R) · p`; `R` is row-major.
    Rotate([ExprId; 9]),
    /// `s · d(p / s)`.
    Scale(ExprId),
    /// `min(s) · d(p / s)`: a bound.
    ScaleVec(V3),
    /// A warp of [`crate::warp`]: the child at the warp's map of `p`, plus its rest term.
    Warp(Warp),
    /// Made by the optimizer from chains of translations and rotations: evaluate the child at
    /// `transpose(R) · (p - t)`; `R` is row-major.
    Rigid { rotation: [ExprId; 9], translation: V3 },
}

/// A warp with its arguments resolved, flattened to scalars in the order of its parameters.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Warp {
    pub kind: WarpKind,
    pub args: Vec<ExprId>,
}

impl Warp {
    pub fn def(&self) -> &'static WarpDef {
        self.kind.def()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum NodeKind {
    /// Contains no point: the union of nothing. Its distance is `+inf` (a large constant on the GPU).
    Empty,
    Prim(Prim),
    Combine {
        op: CombineOp,
        blend: Blend,
        children: Vec<NodeId>,
    },
    Transform {
        transform: Transform,
        child: NodeId,
    },
    /// `d - r`.
    Round {
        radius: ExprId,
        child: NodeId,
    },
    /// `abs(d) - t`.
    Onion {
        thickness: ExprId,
        child: NodeId,
    },
    /// `.extrude(height)` of a profile (contract §5b): with `w = [d, abs(p.z) - height / 2]`,
    /// `min(max(w.x, w.y), 0) + length(max(w, 0))`.
    Extrude {
        height: ExprId,
        child: NodeId,
    },
    /// `d + expr(p)`; `lipschitz` bounds the gradient of `expr`.
    Displace {
        expr: ExprId,
        lipschitz: f64,
        child: NodeId,
    },
    /// `mesh(path)`: the signed distance to an imported triangle mesh (`crate::imported`).
    ImportedMesh(std::sync::Arc<crate::imported::ImportedMesh>),
    /// A distance written as an expression of the point.
    Field {
        expr: ExprId,
        lipschitz: f64,
    },
    /// Everything below has this material (the outermost `.material` wins).
    Material {
        material: MaterialId,
        child: NodeId,
    },
    /// A hard union whose children are looked up in a grid of cells (`opt/cull.rs`): only the
    /// children listed in the point's cell are evaluated.
    Culled {
        children: Vec<NodeId>,
        grid: std::sync::Arc<CullGrid>,
    },
}

impl NodeKind {
    /// The nodes this node refers to, in order.
    pub fn children(&self) -> Vec<NodeId> {
        match self {
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => children.clone(),
            NodeKind::Transform { child, .. }
            | NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. }
            | NodeKind::Material { child, .. } => vec![*child],
            NodeKind::Empty | NodeKind::Prim(_) | NodeKind::ImportedMesh(_) | NodeKind::Field { .. } => vec![],
        }
    }

    /// The same node with its children replaced through `f`.
    pub fn map_children(&self, mut f: impl FnMut(NodeId) -> NodeId) -> NodeKind {
        let mut k = self.clone();
        match &mut k {
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => children.iter_mut().for_each(|c| *c = f(*c)),
            NodeKind::Transform { child, .. }
            | NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. }
            | NodeKind::Material { child, .. } => *child = f(*child),
            NodeKind::Empty | NodeKind::Prim(_) | NodeKind::ImportedMesh(_) | NodeKind::Field { .. } => {}
        }
        k
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub kind: NodeKind,
    /// Where the node was written, for diagnostics of later passes.
    pub span: Span,
}

pub use crate::camera::{Camera, View};

/// Steps of a reflection ray (`sdfc_reflection`).
pub const REFLECT_STEPS: u32 = 64;
/// Surfaces this rough or rougher reflect the sky alone, without a reflection ray.
pub const REFLECT_ROUGHNESS: f64 = 0.6;
pub use crate::shading::{Light, LightAt, LightKind, Material, MaterialAt, srgb_to_linear};

#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub max_steps: u32,
    pub max_distance: f64,
    pub epsilon: f64,
    /// Linear RGB.
    pub background: [f64; 3],
    pub ao: bool,
    pub fog: f64,
    /// Motion blur: seconds the exposure lasts; sample `s` of `n` is taken at
    /// `time + shutter · s / n`.
    pub shutter: f64,
    /// Tracer settings that are not part of the language (the command line sets them): the
    /// over-relaxation factor of sphere-tracing steps (1 turns it off) and whether near misses
    /// are marched again with half steps.
    pub relaxation: f64,
    pub refine: bool,
    /// Cells along the longest side of an imported mesh's sampled grid on the GPU
    /// (`imported::grid`).
    pub mesh_cells: u32,
}

/// The default over-relaxation factor: off. Relaxed steps save a few steps per ray (`bench
/// tracer`, in the book's Performance chapter), but lose hits where a folding operation makes
/// the distance overestimate (polar and limited repetition), so it stays a `--relaxation` option.
pub const DEFAULT_RELAXATION: f64 = 1.0;
/// Steps closer than this many epsilons to a surface are not relaxed.
pub const RELAX_MIN_DISTANCE_EPSILONS: f64 = 64.0;
/// A ray that escapes within this many epsilons of a surface is marched again.
pub const REFINE_DISTANCE_EPSILONS: f64 = 200.0;
/// The most half steps that second march takes.
pub const REFINE_STEPS: u32 = 32;

impl Default for RenderSettings {
    fn default() -> Self {
        let bg = [0x8f, 0xa8, 0xc8].map(|c| srgb_to_linear(c as f64 / 255.0));
        RenderSettings {
            width: 640,
            height: 360,
            samples: 1,
            max_steps: 256,
            max_distance: 100.0,
            epsilon: 0.0005,
            background: bg,
            ao: true,
            fog: 0.0,
            shutter: 0.0,
            relaxation: DEFAULT_RELAXATION,
            refine: true,
            mesh_cells: crate::imported::grid::DEFAULT_CELLS,
        }
    }
}

/// A whole compiled program: the scene's shape plus everything needed to render it.
#[derive(Clone, Debug)]
pub struct Scene {
    pub exprs: Exprs,
    pub nodes: Vec<Node>,
    pub root: NodeId,
    /// Index 0 is the default material.
    pub materials: Vec<Material>,
    pub params: Vec<Param>,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub render: RenderSettings,
    /// Whether anything depends on `time`.
    pub uses_time: bool,
    /// The `sky`: a linear colour, an expression of the unit direction `d` (as the point), and of
    /// `time` and params. `None`: the environment follows the background (`sky_at`).
    pub sky: Option<V3>,
    /// The `volume` items: participating media, their fields expressions of the point `p`.
    pub volumes: Vec<crate::volume::Volume>,
}

impl Scene {
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// Default values of the params, in order.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }

    /// The camera at `time` with these param values.
    pub fn view_at(&self, time: f64, params: &[f64]) -> View {
        self.camera.at(&self.exprs, time, params)
    }

    /// The camera at time 0 with the params' defaults: what the library's `SDFC_CAMERA_*`
    /// constants hold.
    pub fn default_view(&self) -> View {
        self.view_at(0.0, &self.default_params())
    }

    pub fn lights_at(&self, time: f64, params: &[f64]) -> Vec<LightAt> {
        self.lights.iter().map(|l| l.at(&self.exprs, time, params)).collect()
    }

    /// Material `id` at `point` (in the coordinates of the shape it was given to).
    pub fn material_at(&self, id: MaterialId, point: [f64; 3], time: f64, params: &[f64]) -> MaterialAt {
        self.materials[id.0 as usize].at(&self.exprs, &crate::expr::EvalEnv { point, time, params })
    }

    /// Whether any material reads the point `p`: then hits report the point in the material's
    /// own coordinates.
    /// The sky's colour in the unit direction `d`: the `sky` item's, or, without one, the studio
    /// environment made from the background `b`: `(0.5 b + 0.5) · (0.4 + 0.8 · clamp(d.y, 0, 1))`.
    pub fn sky_at(&self, d: [f64; 3], time: f64, params: &[f64]) -> [f64; 3] {
        match &self.sky {
            Some(c) => {
                let env = crate::expr::EvalEnv { point: d, time, params };
                c.map(|e| self.exprs.eval(e, &env).max(0.0))
            }
            None => self.render.background.map(|b| (0.5 * b + 0.5) * (0.4 + 0.8 * d[1].clamp(0.0, 1.0))),
        }
    }

    /// The sky light on a surface of normal `n`: the sky in the normal's direction, or, without
    /// a `sky` item, `b · (0.55 + 0.45 n.y) + 0.04 · (0.5 - 0.5 n.y)` from the background `b`.
    pub fn sky_ambient_at(&self, n: [f64; 3], time: f64, params: &[f64]) -> [f64; 3] {
        match &self.sky {
            Some(_) => self.sky_at(n, time, params),
            None => self.render.background.map(|b| b * (0.55 + 0.45 * n[1]) + 0.04 * (0.5 - 0.5 * n[1])),
        }
    }

    /// The meshes the scene imports (`mesh(path)`), node by node.
    pub fn imported_meshes(&self) -> impl Iterator<Item = &std::sync::Arc<crate::imported::ImportedMesh>> {
        self.nodes.iter().filter_map(|n| match &n.kind {
            NodeKind::ImportedMesh(m) => Some(m),
            _ => None,
        })
    }

    pub fn has_textures(&self) -> bool {
        self.materials.iter().any(|m| m.uses_point(&self.exprs))
    }
}
