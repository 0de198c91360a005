//! `sdfc-ir`: the middle of sdfc. Elaborates ASTs into the scene IR, and evaluates it on the CPU.
//!
//! - [`elaborate()`]: parse + resolve + evaluate compile-time values → [`Scene`].
//! - [`expr`]: folded scalar expressions in an arena.
//! - [`scene`]: shape nodes, materials, camera, lights, render settings; [`camera`] and
//!   [`shading`]: the camera, lights and materials, whose fields may vary at run time.
//! - [`eval`]: the CPU distance evaluator (what `sdfc eval` prints; the oracle of GPU tests).
//! - [`prim`]: one file per primitive, and the registry everything else reads; [`blend`]: the blends.
//! - [`analysis`]: the facts back ends need (bounds, Lipschitz bounds, exactness, reachability,
//!   uniform materials), computed once per scene.
//! - [`lipschitz`]: per-node bounds on the gradient of the distance, which the tracer divides by.
//!
//! Pure: files come through [`SourceLoader`]; nothing prints.

pub mod aabb;
pub mod analysis;
pub mod blend;
pub mod bounds;
pub mod builtins;
pub mod camera;
pub mod dump;
pub mod expr;
pub mod ids;
pub mod interval;
pub mod limits;
pub mod lipschitz;
pub mod noise;
pub mod opt;
pub mod params;
pub mod prepared;
pub mod prim;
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
