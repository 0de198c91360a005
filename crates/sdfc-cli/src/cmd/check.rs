//! `sdfc check`: the diagnostics only.

use crate::failure::Failure;
use crate::session::Session;
use std::path::Path;

pub fn run(session: &mut Session, input: &Path) -> Result<(), Failure> {
    session.scene(input)?;
    Ok(())
}
