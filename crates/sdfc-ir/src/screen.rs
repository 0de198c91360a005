//! Screen-space work lists: for each 8×8 tile of a frame's pixels, the children of the culled
//! union that camera rays march ([`SceneInfo::march_culled`]) whose bounds a ray through the
//! tile can meet, found on the host per frame from the camera. A camera ray then evaluates only
//! its tile's list, a few children, instead of walking the grid, and a ray whose tile lists none
//! leaves the union at its first step. Shadow, occlusion and reflection rays leave the tile:
//! they read the grid's lists sized for soft shadows ([`crate::CullGrid`]).
//!
//! Invariant: a child missing from a tile's list has its bounds, widened by the grid's camera
//! margin, wholly off every ray through the tile's pixels (a pinhole or orthographic camera, any
//! sample offset inside a pixel, rays from the camera forwards). Along those rays the minimum
//! over the list is then a safe sphere-tracing step (a ray cannot meet an unlisted child), and
//! it equals the union's distance wherever that is below the camera margin, so hits do not
//! change. A camera with an aperture (rays from anywhere on the lens) gets no lists.
//!
//! Each list is sorted by the depth (along the view direction) at which its children's bounding
//! spheres begin. At a point of depth `z` a ray evaluates them in that order and stops at the
//! first whose sphere begins at least the distance found so far beyond `z` (no later child can
//! be nearer), and skips those whose sphere ends before `z` (rays only move deeper; not with
//! over-relaxation, whose check of a long step looks back). So a ray evaluates the few
//! children around its point, not the whole frustum's.
//!
//! A group's depths in a tile span only the spheres of its members that the tile's rays can
//! meet, so a group spread over the screen prunes like a primitive. Its other members' spheres,
//! widened by the camera margin, miss those rays: along them the group is at least the margin,
//! or the distance to the met spheres, away. So a group the pruning stops at or skips is either
//! that far (the minimum does not change below the margin) or beyond the step (the ray cannot
//! reach its surface, which lies inside its members' spheres, within the step).
//!
//! A child's spheres are its members' ([`crate::opt::cull::record_sphere`]: a sphere's own, or
//! the one through the corners of the primitive's unturned box, which a rotation leaves as
//! tight), each grown by a blended union's widening; an intersection or a difference has its
//! first member's alone, since it is never below that member.
//!
//! Finding the lists costs one projection per child: a bounding sphere of centre `c` (relative
//! to the camera, depth `c_f > R` along the view) and radius `R` projects, on the image plane at
//! depth 1, within `R |c| / ((c_f - R) c_f)` of `c`'s own projection along each image axis.

use crate::analysis::SceneInfo;
use crate::camera::View;
use crate::records::CullRecord;
use crate::scene::*;
use glam::DVec3;

/// Side of a tile in pixels: the compute tracer's workgroup and the CPU tracer's tile.
pub const TILE: u32 = 8;
/// A tile whose rays can meet more children than this reads the grid instead: on the CPU,
/// where a list's entries cost little more than the distances they lead to ...
pub const MAX_LISTED_CPU: usize = 64;
/// ... and on the GPU, where on lavapipe every entry read is a gather as dear as a short
/// distance, so that long lists cost more than the grid they replace (`bench/scale.sh` and the
/// book's *Performance* chapter have the measurements).
pub const MAX_LISTED_GPU: usize = 8;
/// The distance a camera ray takes from the union where its tile lists no child (`SDFC_FAR`).
pub const NONE_LISTED: f64 = 1e10;

/// The children of the culled union camera rays march, as bounding spheres (widened by the
/// camera margin), in the union's order (the order of its records): `spheres[j]` bounds child
/// `child[j]`, which has one sphere, or one per member for a group ([`crate::opt::cull`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Bodies {
    pub node: NodeId,
    pub spheres: Vec<([f64; 3], f64)>,
    pub child: Vec<u32>,
    /// The union's number of children.
    pub children: usize,
}

/// The lists of one frame: `spans[tile]` is `(start, count)` into `items` (child indices of
/// [`Bodies::node`], by `near`), tiles row by row from the top left; `None` where the tile
/// reads the grid. `near[e]` and `far[e]` are the depths ([`Depth`]) at which entry `e`'s
/// child's bounding spheres that the tile's rays can meet begin and end (a group's members
/// elsewhere do not count: its value on those rays is at least the camera margin or the
/// distance to the spheres that are met, so the depth pruning stays exact).
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenLists {
    pub tiles_x: u32,
    pub tiles_y: u32,
    pub spans: Vec<Option<(u32, u32)>>,
    pub items: Vec<u32>,
    pub near: Vec<f64>,
    pub far: Vec<f64>,
    pub depth: Depth,
}

/// The depth the lists are ordered by: along `forward` from `eye`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Depth {
    pub eye: [f64; 3],
    pub forward: [f64; 3],
    /// Whether a ray may skip the children behind its point (not with over-relaxation).
    pub skip_behind: bool,
}

impl Depth {
    pub fn of(&self, p: [f64; 3]) -> f64 {
        (0..3).map(|i| (p[i] - self.eye[i]) * self.forward[i]).sum()
    }
}

/// The list one batch of camera rays reads: children by `near`, each with its depths.
#[derive(Clone, Debug, PartialEq)]
pub struct TileList {
    pub items: Vec<u32>,
    pub near: Vec<f64>,
    pub far: Vec<f64>,
    pub depth: Depth,
}

impl TileList {
    /// The minimum over the listed children's distances at `p` (`distance(i)` of child `i`),
    /// pruned by depth as the module says; [`NONE_LISTED`] where none is near.
    #[inline]
    pub fn min_distance(&self, p: [f64; 3], mut distance: impl FnMut(u32) -> f64) -> f64 {
        let z = self.depth.of(p);
        let mut d = NONE_LISTED;
        for (j, &i) in self.items.iter().enumerate() {
            if self.near[j] - z >= d {
                break;
            }
            if self.depth.skip_behind && self.far[j] < z {
                continue;
            }
            d = d.min(distance(i));
        }
        d
    }
}

impl Bodies {
    /// The bodies of `scene`'s culled union that camera rays march, if it has one.
    pub fn of(scene: &Scene, info: &SceneInfo) -> Option<Bodies> {
        let node = info.march_culled?;
        let NodeKind::Culled { children, grid } = &scene.node(node).kind else { return None };
        let (mut spheres, mut child) = (vec![], vec![]);
        for (k, record) in grid.records.iter().enumerate() {
            // A child is at least as far as the nearest of its members' spheres, less a blended
            // union's widening; an intersection or difference as its first member's sphere.
            let members = match record {
                CullRecord::Group { op: CombineOp::Intersection | CombineOp::Difference, members, .. } => &members[..1],
                _ => record.prims(),
            };
            for r in members {
                let (centre, radius) = crate::opt::cull::record_sphere(r);
                spheres.push((centre, radius + record.widening() + grid.camera_margin));
                child.push(k as u32);
            }
        }
        Some(Bodies { node, spheres, child, children: children.len() })
    }

    /// The lists of a `width × height` frame seen by `view`, of at most `max_listed` children
    /// ([`MAX_LISTED_CPU`], [`MAX_LISTED_GPU`]); `None` for a camera with an aperture.
    /// `relaxation` is the tracer's over-relaxation factor.
    pub fn lists(&self, view: &View, width: u32, height: u32, relaxation: f64, max_listed: usize) -> Option<ScreenLists> {
        if view.lens.aperture > 0.0 || width == 0 || height == 0 {
            return None;
        }
        let (tiles_x, tiles_y) = (width.div_ceil(TILE), height.div_ceil(TILE));
        let (fwd, right, up) = view.basis();
        let (fwd, right, up) = (DVec3::from(fwd), DVec3::from(right), DVec3::from(up));
        let (w, h) = (width as f64, height as f64);
        let aspect = w / h;
        let tan_half = view.tan_half_fov();
        let ortho = view.lens.ortho;
        // Image-plane coordinates to pixels (`sdfc_camera_ray` and the CPU's ray, inverted).
        let (sx, sy) = if ortho > 0.0 { (aspect * 0.5 * ortho, 0.5 * ortho) } else { (aspect * tan_half, tan_half) };
        let to_px = |x: f64| (x / sx + 1.0) * 0.5 * w;
        let to_py = |y: f64| (1.0 - y / sy) * 0.5 * h;
        // Per tile, the listed children with the depths at which the spheres of theirs that the
        // tile's rays can meet begin and end: a group's members elsewhere on screen do not widen
        // its depths here (the module's invariant, for groups).
        let mut per_tile: Vec<Vec<(u32, f64, f64)>> = vec![vec![]; (tiles_x * tiles_y) as usize];
        let mut overflow = vec![false; per_tile.len()];
        for (&(centre, r), &k) in self.spheres.iter().zip(&self.child) {
            let c = DVec3::from(centre) - DVec3::from(view.position);
            let (cf, cr, cu) = (c.dot(fwd), c.dot(right), c.dot(up));
            // Rays go forwards from the camera's plane: a body wholly behind it is never met.
            if cf + r <= 0.0 {
                continue;
            }
            let rect = if ortho > 0.0 {
                Some((cr - r, cr + r, cu - r, cu + r))
            } else if cf - r > 1e-9 * r.max(1.0) {
                let len = (cf * cf + cr * cr + cu * cu).sqrt();
                let spread = r * len / ((cf - r) * cf);
                let (x, y) = (cr / cf, cu / cf);
                Some((x - spread, x + spread, y - spread, y + spread))
            } else {
                // The body reaches the camera's plane: every ray may meet it.
                None
            };
            let (tx0, tx1, ty0, ty1) = match rect {
                Some((x0, x1, y0, y1)) => {
                    // A pixel of padding covers f32 rays; a pixel's samples stay inside it.
                    let (px0, px1) = (to_px(x0).floor() - 1.0, to_px(x1).floor() + 1.0);
                    let (py0, py1) = (to_py(y1).floor() - 1.0, to_py(y0).floor() + 1.0);
                    if px1 < 0.0 || py1 < 0.0 || px0 >= w || py0 >= h || !(px0 <= px1 && py0 <= py1) {
                        continue;
                    }
                    let tile = |p: f64, n: u32| ((p.max(0.0) as u64 / TILE as u64) as u32).min(n - 1);
                    (tile(px0, tiles_x), tile(px1, tiles_x), tile(py0, tiles_y), tile(py1, tiles_y))
                }
                None => (0, tiles_x - 1, 0, tiles_y - 1),
            };
            let (near, far) = (cf - r, cf + r);
            for ty in ty0..=ty1 {
                for tx in tx0..=tx1 {
                    let t = (ty * tiles_x + tx) as usize;
                    if overflow[t] {
                        continue;
                    }
                    // A group's spheres come together: list it once, spanning those met here.
                    if let Some(last) = per_tile[t].last_mut().filter(|last| last.0 == k) {
                        last.1 = last.1.min(near);
                        last.2 = last.2.max(far);
                        continue;
                    }
                    if per_tile[t].len() == max_listed {
                        overflow[t] = true;
                        per_tile[t] = vec![];
                        continue;
                    }
                    per_tile[t].push((k, near, far));
                }
            }
        }
        let mut spans = Vec::with_capacity(per_tile.len());
        let (mut items, mut near, mut far) = (vec![], vec![], vec![]);
        for (list, &over) in per_tile.iter_mut().zip(&overflow) {
            list.sort_by(|a, b| a.1.total_cmp(&b.1));
            spans.push((!over).then(|| (items.len() as u32, list.len() as u32)));
            items.extend(list.iter().map(|e| e.0));
            near.extend(list.iter().map(|e| e.1));
            far.extend(list.iter().map(|e| e.2));
        }
        Some(ScreenLists {
            tiles_x,
            tiles_y,
            spans,
            items,
            near,
            far,
            depth: Depth { eye: view.position, forward: fwd.to_array(), skip_behind: relaxation <= 1.0 },
        })
    }
}

impl ScreenLists {
    /// The children listed for any of the pixels `x0..x1 × y0..y1` (each once, by `near`), or
    /// `None` where one of their tiles reads the grid.
    pub fn covering(&self, x0: u32, x1: u32, y0: u32, y1: u32) -> Option<TileList> {
        let mut entries: Vec<(u32, f64, f64)> = vec![];
        let mut tiles = 0;
        for ty in y0 / TILE..=((y1.max(y0 + 1) - 1) / TILE).min(self.tiles_y - 1) {
            for tx in x0 / TILE..=((x1.max(x0 + 1) - 1) / TILE).min(self.tiles_x - 1) {
                let (start, count) = self.spans[(ty * self.tiles_x + tx) as usize]?;
                entries.extend((start as usize..(start + count) as usize).map(|e| (self.items[e], self.near[e], self.far[e])));
                tiles += 1;
            }
        }
        if tiles > 1 {
            // A child listed in several of the tiles spans the depths it has in any.
            entries.sort_unstable_by_key(|e| e.0);
            entries.dedup_by(|later, kept| {
                let same = later.0 == kept.0;
                if same {
                    kept.1 = kept.1.min(later.1);
                    kept.2 = kept.2.max(later.2);
                }
                same
            });
            entries.sort_by(|a, b| a.1.total_cmp(&b.1));
        }
        Some(TileList {
            items: entries.iter().map(|e| e.0).collect(),
            near: entries.iter().map(|e| e.1).collect(),
            far: entries.iter().map(|e| e.2).collect(),
            depth: self.depth,
        })
    }
}

/// `sdfc_screen` (binding 3) holding no lists: every tile reads the grid.
pub const UNLISTED: u32 = u32::MAX;

/// The contents of the compute tracer's `sdfc_screen` buffer for one frame (read by the WGSL
/// of `sdfc_wgsl::abi::cull`): the number of tiles across (0 where the frame has no
/// lists), then per tile its first word and count ([`UNLISTED`] where it reads the
/// grid), then the items, three words each: the child, and the f32 depths where its bounding
/// sphere begins and ends.
pub fn gpu_words(lists: Option<&ScreenLists>) -> Vec<u32> {
    let Some(l) = lists else { return vec![0] };
    let base = 1 + 2 * l.spans.len();
    let mut out = Vec::with_capacity(base + 3 * l.items.len());
    out.push(l.tiles_x);
    for span in &l.spans {
        match span {
            Some((start, count)) => out.extend([(base + 3 * *start as usize) as u32, *count]),
            None => out.extend([0, UNLISTED]),
        }
    }
    for ((&i, &near), &far) in l.items.iter().zip(&l.near).zip(&l.far) {
        out.extend([i, (near as f32).to_bits(), (far as f32).to_bits()]);
    }
    out
}
