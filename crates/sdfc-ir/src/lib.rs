//! `sdfc-ir`: the middle of sdfc, the scene IR and what is known about it. Pure.
//!
//! - [`scene`]: shape nodes, materials, camera, lights, render settings; [`camera`] and
//!   [`shading`]: the camera, lights and materials, whose fields may vary at run time.
//! - [`expr`]: folded scalar expressions in an arena.
//! - [`prim`], [`warp`], [`blend`]: one file per primitive, warp and blend, and the registries
//!   everything else reads.
//! - [`analysis`]: the facts back ends need (bounds, Lipschitz bounds, exactness, reachability,
//!   uniform materials), computed once per scene; [`lipschitz`]: per-node bounds on the gradient
//!   of the distance, which the tracer divides by.
//! - [`imported`]: meshes brought in by `mesh(path)`, their exact signed distance.
//! - [`opt`]: the optimizer, one pass per file.
//! - [`Prepared`]: a scene with its analysis, made once and read by every back end.
//!
//! The elaborator (`sdfc-elaborate`) builds a [`Scene`] from source; the CPU evaluators
//! (`sdfc-eval`) and the emitter (`sdfc-wgsl`) read it. Nothing here reads files or prints.

pub mod aabb;
pub mod analysis;
pub mod as_expr;
pub mod blend;
pub mod bounds;
pub mod builtins;
pub mod camera;
pub mod derive;
pub mod dump;
pub mod expr;
pub mod ids;
pub mod imported;
pub mod interval;
pub mod limits;
pub mod lipschitz;
pub mod noise;
pub mod normals;
pub mod opt;
pub mod params;
pub mod prepared;
pub mod prim;
pub mod real;
pub mod records;
pub mod scene;
pub mod screen;
pub mod shading;
pub mod undefined;
pub mod volume;
pub mod warp;

pub use analysis::SceneInfo;
pub use expr::{EvalEnv, Expr, ExprId, Exprs};
pub use prepared::Prepared;
pub use scene::*;
