//! A culled union in a tape: its grid, the lists the tape reads, and its children's records
//! (a primitive at `m · (p - t)`, or a group's blended fold of several), evaluated per point as
//! the tree evaluator walks the grid, with the same functions in the same order; a group folds
//! only its members near enough to change its value ([`fold_near`]), which is the same fold.

use sdfc_ir::blend::BlendKind;
use sdfc_ir::blend::combine;
use sdfc_ir::bounds::Aabb;
use sdfc_ir::opt::cull::MAX_GROUP_MEMBERS;
use sdfc_ir::prim::MAX_SCALARS;
use sdfc_ir::scene::*;

/// A culled union's child as a record: a primitive with constant scalars at `m · (p - t)`.
#[derive(Clone, Debug)]
pub(super) struct Record {
    eval: fn(&[f64], [f64; 3]) -> f64,
    args: [f64; MAX_SCALARS],
    n: usize,
    m: [f64; 9],
    t: [f64; 3],
    material: f64,
}

impl Record {
    /// The record's distance at `p`: its primitive at `m · (p - t)`.
    fn distance(&self, p: [f64; 3]) -> f64 {
        let q = [p[0] - self.t[0], p[1] - self.t[1], p[2] - self.t[2]];
        let r = &self.m;
        let q = [0, 1, 2].map(|i| r[3 * i] * q[0] + r[3 * i + 1] * q[1] + r[3 * i + 2] * q[2]);
        (self.eval)(&self.args[..self.n], q)
    }
}

/// The fewest members a blended union needs for [`fold_near`]: with 3, the snowmen of
/// `bench/parts.sh` and the molecules took 15% more CPU time with it than with the plain fold
/// (their members are spheres, as cheap as a box distance); the mixed scenes' groups of 4 boxes
/// spread over the scene gain from it.
const MIN_NEAR_FOLD: usize = 4;

/// A culled union's child as its record holds it: a primitive, or a group's fold (a blended
/// union, or an intersection or difference, hard or blended), with each member's box where
/// [`fold_near`] may leave some out (blended unions only).
#[derive(Clone, Debug)]
pub(super) enum Tabled {
    Prim(Record),
    Group { op: CombineOp, blend: Option<(BlendKind, f64, f64)>, members: Vec<Record>, boxes: Option<Vec<Aabb>> },
}

impl Tabled {
    pub(super) fn new(r: &sdfc_ir::records::CullRecord) -> Tabled {
        use sdfc_ir::records::CullRecord;
        let record = |r: &sdfc_ir::records::PrimRecord| {
            let mut args = [0.0; MAX_SCALARS];
            args[..r.args.len()].copy_from_slice(&r.args);
            Record { eval: r.kind.def().eval, args, n: r.kind.def().scalars(), m: r.m, t: r.t, material: r.material.0 as f64 }
        };
        match r {
            CullRecord::Prim(r) => Tabled::Prim(record(r)),
            CullRecord::Group { op, blend, k, second, members } => {
                let boxes: Vec<Aabb> = members.iter().map(sdfc_ir::opt::cull::record_box).collect();
                Tabled::Group {
                    op: *op,
                    blend: blend.map(|b| (b, *k, *second)),
                    members: members.iter().map(record).collect(),
                    // Where members do not lie apart, every one is always near: the plain fold.
                    // So too for fewer than `MIN_NEAR_FOLD` members, whose plain fold costs less
                    // than finding the near ones. An intersection or difference needs every member.
                    boxes: match (op, blend) {
                        (CombineOp::Union, Some(_)) if members.len() >= MIN_NEAR_FOLD => {
                            sdfc_ir::opt::cull::members_apart(*k, &boxes).then_some(boxes)
                        }
                        _ => None,
                    },
                }
            }
        }
    }

    #[inline]
    pub(super) fn distance(&self, p: [f64; 3]) -> f64 {
        match self {
            Tabled::Prim(r) => r.distance(p),
            Tabled::Group { blend: Some(blend), members, boxes: Some(boxes), .. } => fold_near(*blend, members, boxes, p).0,
            Tabled::Group { op, blend, members, .. } => {
                members[1..].iter().fold(members[0].distance(p), |d, m| combine(*op, *blend, d, m.distance(p)))
            }
        }
    }

    /// The distance and material, as the tree evaluator's hit folds them.
    pub(super) fn hit(&self, p: [f64; 3]) -> (f64, f64) {
        match self {
            Tabled::Prim(r) => (r.distance(p), r.material),
            Tabled::Group { blend: Some(blend), members, boxes: Some(boxes), .. } => fold_near(*blend, members, boxes, p),
            Tabled::Group { op, blend, members, .. } => {
                members[1..].iter().fold((members[0].distance(p), members[0].material), |(d, mat), m| {
                    let dm = m.distance(p);
                    (combine(*op, *blend, d, dm), if sdfc_ir::blend::picks_child(*op, d, dm) { m.material } else { mat })
                })
            }
        }
    }
}

/// A group's blended fold at `p` (the distance, and the material as the tree's hit folds it),
/// over only the members near enough to change it: the others are not evaluated.
///
/// Every blend is the plain minimum once its operands differ by `|k|` beyond the smaller
/// one's positive part (`b ≥ max(a, 0) + |k|` gives `a` from `(a, b)` and from `(b, a)`), and
/// over positive operands it is never more than `|k|` below their minimum. So with `N` the
/// members evaluated, `n` the group's size and `T = max(0, max over N of their values) + n|k|`:
/// a member whose box is farther than `T` is at least `T` away; a run of such members at the
/// start of the fold folds to at least `T - (n - 2)|k|`, which the first member of `N` then
/// replaces; one after it meets an accumulated value at most `T - n|k|` and leaves it. The
/// fold over `N` in order is then the whole fold (to rounding). `N` starts with the member of
/// the nearest box and grows until no unevaluated box is within `T`.
fn fold_near(blend: (BlendKind, f64, f64), members: &[Record], boxes: &[Aabb], p: [f64; 3]) -> (f64, f64) {
    let n = members.len().min(MAX_GROUP_MEMBERS);
    // Squared distances to the boxes, compared with squared reaches.
    let mut gap = [0.0; MAX_GROUP_MEMBERS];
    let mut value = [0.0; MAX_GROUP_MEMBERS];
    let mut nearest = 0;
    for j in 0..n {
        gap[j] = boxes[j].distance_squared(p);
        if gap[j] < gap[nearest] {
            nearest = j;
        }
    }
    value[nearest] = members[nearest].distance(p);
    let mut evaluated = 1u32 << nearest;
    let reach = n as f64 * blend.1.abs();
    let mut within = value[nearest].max(0.0) + reach;
    loop {
        let before = evaluated;
        for j in 0..n {
            if evaluated & (1 << j) == 0 && gap[j] <= within * within {
                value[j] = members[j].distance(p);
                evaluated |= 1 << j;
                within = within.max(value[j] + reach);
            }
        }
        if evaluated == before {
            break;
        }
    }
    let first = evaluated.trailing_zeros() as usize;
    let (mut d, mut material) = (value[first], members[first].material);
    for j in first + 1..n {
        if evaluated & (1 << j) != 0 {
            let dm = value[j];
            if dm < d {
                material = members[j].material;
            }
            d = combine(CombineOp::Union, Some(blend), d, dm);
        }
    }
    (d, material)
}

#[derive(Clone, Debug)]
pub(super) struct Grid {
    pub(super) grid: std::sync::Arc<CullGrid>,
    /// The lists this tape reads.
    pub(super) lists: Grids,
    /// Whether this is the culled union camera rays march ([`sdfc_ir::SceneInfo::march_culled`]): in a
    /// camera tape, it reads the tile's list ([`super::Scratch::set_listed`]) where one is set.
    pub(super) screen: bool,
    pub(super) records: Vec<Tabled>,
}

/// A culled union at one point, as the tree evaluator computes it with grids: the distance, and
/// the material of the nearest listed child closer than the stand-in (0 with none).
pub(super) fn culled_hit(g: &Grid, p: [f64; 3]) -> (f64, f64) {
    match g.grid.locate(p, g.lists) {
        Err(d) => (d, 0.0),
        Ok((cell, stand_in)) => g.grid.listed(cell, g.lists).iter().fold((stand_in, 0.0), |(d, m), &i| {
            let (dc, mc) = g.records[i as usize].hit(p);
            if dc < d { (dc, mc) } else { (d, m) }
        }),
    }
}
