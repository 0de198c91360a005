//! `sdfc-eval`: evaluating a scene's distance (and materials) on the CPU, in f64. Pure.
//!
//! - [`tree`]: the tree evaluator, the contract's formulas applied node by node in f64: the slow,
//!   obvious reference (`sdfc eval` falls back to it, hits and materials use it).
//! - [`tape`]: the scene specialised per frame into a flat program over registers, evaluated over
//!   batches of points in structure-of-arrays form: what the CPU renderer, `sdfc eval` and the
//!   mesher run. It is held to the tree evaluator (within 1e-12) by its tests.
//! - [`expr_tape`]: one expression of the point (a field's body) as a compact program that
//!   interval arithmetic over a region shortens: the tape runs big fields through it, and 2D
//!   sections of a field are drawn with it tile by tile.
//! - [`gradient`]: the distance and its partials in the point and in chosen params, as one tape
//!   with several results: `sdfc eval --gradient` and `sdfc fit`.
//! - [`fit`]: a scene's params fitted to points on a surface (Levenberg–Marquardt, robust).
//! - [`silhouette`]: a scene's params fitted to a mask seen by its camera (each ray's closest
//!   approach, a soft coverage, its derivative by the envelope theorem).
//! - [`depth`]: a scene's params fitted to a depth image seen by its camera (each ray's hit,
//!   its derivative by the implicit function theorem).
//! - [`frame`]: the choice between the two for a frame's points, made in one place.

pub mod depth;
pub mod expr_tape;
pub mod fit;
pub mod frame;
pub mod gradient;
pub mod silhouette;
pub mod tape;
pub mod tree;

pub use frame::{FrameEvaluator, FrameRegisters};
pub use tape::{Tape, TapeError};
pub use tree::*;
