//! The data of culled unions (`opt/cull.rs` makes them): the grid of cells that lists which
//! children can matter where, and each child's record, the table entry that every back end reads
//! (the tapes, the screen lists, the GPU's buffer). Data only: no pass lives here.

use crate::blend::{BlendKind, CombineOp};
use crate::ids::MaterialId;
use crate::prim::{MAX_RECORD_SCALARS, PrimKind};

/// The cells of a culled union. The grid covers the box `lo .. lo + cell * dims`, which holds
/// every child's bounds widened by `margin`; cell `c` (x fastest) lists, in
/// `items[starts[c] .. starts[c + 1]]`, the children whose bounds widened by `margin` meet it,
/// and `far[c]` is a lower bound of the distance from the cell to any child's bounds.
///
/// Each cell's list holds two lists, one the first part of the other: camera rays read the
/// first `camera_ends[c] - starts[c]`, the children whose bounds widened by the smaller
/// `camera_margin` meet the cell; every other ray (shadows, occlusion, reflections, normals)
/// reads the whole list, sized by `margin` for soft shadows. A camera ray needs exact
/// distances only near the surface it stops at; a soft-shadow ray needs them up to about
/// `t / k` from every surface it passes.
#[derive(Clone, Debug, PartialEq)]
pub struct CullGrid {
    pub lo: [f64; 3],
    pub cell: [f64; 3],
    pub dims: [u32; 3],
    pub margin: f64,
    pub camera_margin: f64,
    pub starts: Vec<u32>,
    pub camera_ends: Vec<u32>,
    pub items: Vec<u32>,
    pub far: Vec<f64>,
    /// `records[k]` is child `k`'s record (`opt::cull::cull_record`), made once by
    /// the cull pass for every back end (the tapes, the screen lists, the GPU's table).
    pub records: Vec<CullRecord>,
}

/// Which of a culled union's lists a tracer reads ([`CullGrid`]): none (the union's own value,
/// the contract's distance), the camera rays' lists or every other ray's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Grids {
    #[default]
    Off,
    Camera,
    Shadow,
}

impl Grids {
    pub fn on(self) -> bool {
        self != Grids::Off
    }
}

impl CullGrid {
    /// The far corner of the grid.
    pub fn hi(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.lo[i] + self.cell[i] * self.dims[i] as f64)
    }

    /// The children cell `cell` lists for rays of kind `lists` (not [`Grids::Off`]).
    pub fn listed(&self, cell: usize, lists: Grids) -> &[u32] {
        let end = if lists == Grids::Camera { self.camera_ends[cell] } else { self.starts[cell + 1] };
        &self.items[self.starts[cell] as usize..end as usize]
    }

    /// The margin of the lists of kind `lists`.
    pub fn margin_of(&self, lists: Grids) -> f64 {
        if lists == Grids::Camera { self.camera_margin } else { self.margin }
    }

    /// Where `p` falls: `Err(d)` outside the grid, with `d` a lower bound of the union's
    /// distance; `Ok((cell, stand_in))` inside, where `stand_in` is a lower bound of the distance
    /// to every child the cell does not list for rays of kind `lists`.
    pub fn locate(&self, p: [f64; 3], lists: Grids) -> Result<(usize, f64), f64> {
        let hi = self.hi();
        let outside: f64 = (0..3).map(|i| (self.lo[i] - p[i]).max(p[i] - hi[i]).max(0.0).powi(2)).sum::<f64>().sqrt();
        if outside > 0.0 {
            // Every child lies inside the grid shrunk by the (larger) margin.
            return Err(outside + self.margin);
        }
        let mut index = 0usize;
        let mut inner = f64::INFINITY;
        for i in (0..3).rev() {
            let c = (((p[i] - self.lo[i]) / self.cell[i]).floor().max(0.0) as u32).min(self.dims[i] - 1);
            let cmin = self.lo[i] + c as f64 * self.cell[i];
            inner = inner.min((p[i] - cmin).min(cmin + self.cell[i] - p[i]).max(0.0));
            index = index * self.dims[i] as usize + c as usize;
        }
        Ok((index, self.far[index].max(self.margin_of(lists) + inner)))
    }
}

/// A culled child as the GPU's table holds it: an exact primitive evaluated at `m · (p - t)`
/// (`m` row-major, a rotation), with its material.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimRecord {
    /// A primitive whose definition is `cullable`.
    pub kind: PrimKind,
    /// Its scalars, as the primitive takes them (zero after the last).
    pub args: [f64; MAX_RECORD_SCALARS],
    pub m: [f64; 9],
    pub t: [f64; 3],
    pub material: MaterialId,
}

/// A culled child as the tables hold it: one primitive, or a group, a combination (a left fold,
/// as the contract's) of a few: a blended union, or an intersection or difference, hard or
/// blended (`blend` is `None` for hard, and then `k` and `second` are 0).
#[derive(Clone, Debug, PartialEq)]
pub enum CullRecord {
    Prim(PrimRecord),
    Group { op: CombineOp, blend: Option<BlendKind>, k: f64, second: f64, members: Vec<PrimRecord> },
}

impl CullRecord {
    /// How much lower than its members' minimum a group can be: a blended union's widening.
    /// An intersection or difference is never below its first member (every blend's union is at
    /// most the minimum, so its negated forms are at least the maximum).
    pub fn widening(&self) -> f64 {
        match self {
            CullRecord::Group { op: CombineOp::Union, blend: Some(blend), k, .. } => {
                (blend.def().widen)(crate::interval::Interval::point(*k))
            }
            _ => 0.0,
        }
    }

    /// Its primitives.
    pub fn prims(&self) -> &[PrimRecord] {
        match self {
            CullRecord::Prim(r) => std::slice::from_ref(r),
            CullRecord::Group { members, .. } => members,
        }
    }
}
