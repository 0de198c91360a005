//! The workspace's integration tests, one binary (as rust-analyzer keeps them): each module is
//! one boundary of the product, and most drive the built `sdfc` binary. One binary links wgpu,
//! naga and the rest once rather than once per file.
//!
//! Run one module with `cargo test -p sdfc-cli --test it -- cli::`.

mod support;

mod abi;
mod backends;
mod book;
mod browser;
mod cli;
mod conformance;
mod counting;
mod diagnostics;
mod differential;
mod embedding;
mod examples;
mod farm;
mod faults;
mod fit;
mod format;
mod host;
mod images;
mod lsp;
mod mesh;
mod mesh_in;
mod normals;
mod preview;
mod three_mf;
mod volumes;
