//! `sdfc-ir`: the middle of sdfc. Elaborates ASTs into the scene IR, and evaluates it on the CPU.
//!
//! - [`elaborate()`]: parse + resolve + evaluate compile-time values → [`Scene`].
//! - [`expr`]: folded scalar expressions in an arena.
//! - [`scene`]: shape nodes, materials, camera, lights, render settings.
//! - [`eval`]: the CPU distance evaluator (what `sdfc eval` prints; the oracle of GPU tests).
//! - [`lipschitz`]: per-node bounds on the gradient of the distance, which the tracer divides by.
//!
//! Pure: files come through [`SourceLoader`]; nothing prints.

pub mod bounds;
pub mod builtins;
pub mod dump;
pub mod elaborate;
pub mod eval;
pub mod expr;
pub mod lipschitz;
pub mod opt;
pub mod scene;

pub use elaborate::{Elaborated, NoImports, SourceLoader, Value, elaborate, limits};
pub use eval::Evaluator;
pub use expr::{EvalEnv, Expr, ExprId, Exprs};
pub use scene::*;
