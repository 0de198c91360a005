//! `sdfc-eval`: evaluating a scene's distance (and materials) on the CPU, in f64. Pure.
//!
//! - [`tree`]: the tree evaluator, the contract's formulas applied node by node in f64: the slow,
//!   obvious reference (`sdfc eval` falls back to it, hits and materials use it).
//! - [`tape`]: the scene specialised per frame into a flat program over registers, evaluated over
//!   batches of points in structure-of-arrays form: what the CPU renderer, `sdfc eval` and the
//!   mesher run. It is held to the tree evaluator (within 1e-12) by its tests.
//! - [`frame`]: the choice between the two for a frame's points, made in one place.

pub mod frame;
pub mod tape;
pub mod tree;

pub use frame::{FrameEvaluator, FrameRegisters};
pub use tape::{Tape, TapeError};
pub use tree::*;
