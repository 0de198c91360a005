//! `sdfc-3mf`: 3MF, the printing world's format, as bytes in and out (pure: no files).
//!
//! - [`package`]: the container, a zip of XML parts (Open Packaging Conventions): the content
//!   types, the relationship to the root model, the model.
//! - [`write`]: models as XML: a mesh object with its colours as a materials-extension colour
//!   group, and a scene's distance as an `implicitfunction` graph with a `levelset` over an
//!   evaluation box (the Volumetric and Implicit extensions).
//! - [`implicit`]: the mapping between an expression of the point ([`sdfc_ir::Exprs`]) and the
//!   implicit extension's math nodes, both ways.
//! - [`read`]: a package's model back: its mesh objects and its level sets as expressions.

pub mod implicit;
pub mod package;
pub mod read;
pub mod write;

/// The namespaces of the parts sdfc writes and reads.
pub mod ns {
    pub const CORE: &str = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02";
    pub const MATERIAL: &str = "http://schemas.microsoft.com/3dmanufacturing/material/2015/02";
    pub const VOLUMETRIC: &str = "http://schemas.3mf.io/3dmanufacturing/volumetric/2022/01";
    pub const IMPLICIT: &str = "http://schemas.3mf.io/3dmanufacturing/implicit/2023/12";
}

/// The unit of a model's coordinates (core specification, `model/@unit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    Micron,
    Millimeter,
    Centimeter,
    Inch,
    Foot,
    Meter,
}

impl Unit {
    pub const ALL: [Unit; 6] = [Unit::Micron, Unit::Millimeter, Unit::Centimeter, Unit::Inch, Unit::Foot, Unit::Meter];

    /// The attribute's value.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Micron => "micron",
            Unit::Millimeter => "millimeter",
            Unit::Centimeter => "centimeter",
            Unit::Inch => "inch",
            Unit::Foot => "foot",
            Unit::Meter => "meter",
        }
    }

    pub fn by_name(name: &str) -> Option<Unit> {
        Unit::ALL.into_iter().find(|u| u.name() == name)
    }
}

/// Why bytes are not a 3MF sdfc can read, or a scene not one it can write: one sentence.
#[derive(Clone, Debug, PartialEq)]
pub struct Error(pub String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

pub(crate) fn err<T>(message: impl Into<String>) -> Result<T, Error> {
    Err(Error(message.into()))
}
