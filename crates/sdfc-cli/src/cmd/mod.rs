//! One module per command: what it reads, what it computes through the pure crates, what it
//! writes.

pub mod check;
pub mod compile;
pub mod eval;
pub mod export;
pub mod fit;
pub mod fmt;
pub mod mesh;
pub mod preview;
pub mod render;
pub mod stitch;
pub mod verify;
pub mod watch;
