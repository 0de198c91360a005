//! The handles of the IR: shape nodes and materials. A leaf: it imports nothing of the crate.

/// Handle of a shape node in [`crate::Scene::nodes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// Index into [`crate::Scene::materials`]; 0 is the default material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);
