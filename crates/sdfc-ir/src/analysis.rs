//! The facts about a scene that its back ends need, computed once, in one pass per fact over
//! the node arena, into a side table indexed by node id, as naga's validator hands `ModuleInfo`
//! to its back ends. The WGSL emitter, the CPU renderer, the tape and the mesher read it; none
//! recomputes a fact.
//!
//! Invariant: a `SceneInfo` describes exactly the scene it was computed from; any rewrite of the
//! scene (an optimizer pass, a per-frame specialisation) needs a new one.

use crate::bounds::{Aabb, node_bounds};
use crate::lipschitz::{node_exact, node_lipschitz};
use crate::scene::*;
use glam::DVec3;

#[derive(Clone, Debug)]
pub struct SceneInfo {
    /// A box around every point where the node's distance is ≤ 0 (`bounds.rs`).
    pub bounds: Vec<Aabb>,
    /// Bound on the gradient of the node's distance (`lipschitz.rs`).
    pub lipschitz: Vec<f64>,
    /// Whether the node's distance is exact (`lipschitz.rs`).
    pub exact: Vec<bool>,
    /// Whether the root reaches the node.
    pub reachable: Vec<bool>,
    /// Whether the root reaches the node without passing through a culled union: the nodes the
    /// tracer evaluates as code when grids are read from their buffer.
    pub reachable_past_grids: Vec<bool>,
    /// The one material of the node's whole subtree, if it has only one.
    pub uniform_material: Vec<Option<MaterialId>>,
    /// Whether the root's Lipschitz bound rests on one the user declared (`field`, `.displace`).
    pub declares_lipschitz: bool,
    /// A box outside which the node's distance (the contract's value) is never less than the
    /// distance to the box, where one is known: evaluators skip a union's child whose box is
    /// farther than the union's value so far, which leaves the value unchanged.
    pub value_boxes: Vec<Option<Aabb>>,
    /// Whether the node's subtree holds a culled union (whose grid walk, when tracing, gives
    /// stand-in distances that [`SceneInfo::value_boxes`] do not describe).
    pub has_grid: Vec<bool>,
    /// The scene's floors and walls, split off for the tracer: see [`PlaneSplit`].
    pub planes: Option<PlaneSplit>,
    /// The culled union that camera rays march directly, if there is one: the root, one of the
    /// root's hard union's children, or one of the plane split's rest. Its children are in
    /// world coordinates, so the host can find per frame which of them each tile of pixels sees
    /// ([`crate::screen`]).
    pub march_culled: Option<NodeId>,
    /// How the renderers take normals ([`crate::normals`]), computed on first use: only
    /// renderers and shaders read it, and the gradient is the one fact that costs more than a
    /// pass over the nodes.
    normals: std::sync::OnceLock<crate::normals::Normals>,
}

/// The planes among the root union's children, which the tracer intersects analytically: it
/// marches only the other children (`rest`, clipped to their bounds and to the nearest plane
/// along the ray) and takes the plane's exact hit where they miss. A grazing ray towards a floor
/// otherwise takes up to the whole step budget to crawl towards it; now a ray that misses the
/// rest's box takes none.
///
/// Invariant: the root is a hard union, `planes` are its children that are constant `plane`
/// primitives (alone or under `.material`), `rest` the others in order, so
/// `min(rest, planes)` is the root's distance.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneSplit {
    /// Unit normal and offset: the plane's distance is `dot(p, normal) - offset`.
    pub planes: Vec<([f64; 3], f64)>,
    pub rest: Vec<NodeId>,
    /// The rest's bounds, where finite and not empty.
    pub rest_bounds: Option<Aabb>,
}

/// Most children the rest may have: the tracer's rest distance is one expression over them.
pub const MAX_REST_CHILDREN: usize = 64;

fn plane_split(scene: &Scene, bounds: &[Aabb]) -> Option<PlaneSplit> {
    let NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children } = &scene.node(scene.root).kind else { return None };
    let (mut planes, mut rest) = (vec![], vec![]);
    for &c in children {
        let prim = match &scene.node(c).kind {
            NodeKind::Prim(p) => Some(p),
            NodeKind::Material { child, .. } => match &scene.node(*child).kind {
                NodeKind::Prim(p) => Some(p),
                _ => None,
            },
            _ => None,
        };
        let plane =
            prim.filter(|p| p.def().half_space).and_then(|p| p.args.iter().map(|&e| scene.exprs.as_const(e)).collect::<Option<Vec<f64>>>());
        match plane {
            Some(a) => {
                let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                planes.push(([a[0] / l, a[1] / l, a[2] / l], a[3]));
            }
            None => rest.push(c),
        }
    }
    if planes.is_empty() || rest.len() > MAX_REST_CHILDREN {
        return None;
    }
    let rb = rest.iter().fold(Aabb::EMPTY, |a, c| a.union(&bounds[c.0 as usize]));
    Some(PlaneSplit { planes, rest, rest_bounds: (rb.is_finite() && !rb.is_empty()).then_some(rb) })
}

impl PlaneSplit {
    /// Where the ray `ro + t rd` meets the nearest plane (0 from inside one; ∞ for none).
    pub fn hit(&self, ro: [f64; 3], rd: [f64; 3]) -> f64 {
        let (ro, rd) = (DVec3::from(ro), DVec3::from(rd));
        self.planes.iter().fold(f64::INFINITY, |best, &(n, o)| {
            let n = DVec3::from(n);
            let s = ro.dot(n) - o;
            let v = rd.dot(n);
            let t = if s <= 0.0 {
                0.0
            } else if v < 0.0 {
                s / -v
            } else {
                f64::INFINITY
            };
            best.min(t)
        })
    }

    /// The distance from `p` to the nearest plane.
    pub fn distance(&self, p: [f64; 3]) -> f64 {
        let p = DVec3::from(p);
        self.planes.iter().fold(f64::INFINITY, |best, &(n, o)| best.min(p.dot(DVec3::from(n)) - o))
    }
}

impl SceneInfo {
    pub fn of(scene: &Scene) -> SceneInfo {
        let bounds = node_bounds(scene);
        let lipschitz = node_lipschitz(scene, &bounds);
        let exact = node_exact(scene);
        let reachable = reach(scene, false);
        let reachable_past_grids = reach(scene, true);
        let uniform_material = uniform_materials(scene);
        let declares_lipschitz =
            scene.nodes.iter().zip(&reachable).any(|(n, &r)| r && matches!(n.kind, NodeKind::Field { .. } | NodeKind::Displace { .. }));
        let value_boxes = value_boxes(scene, &bounds);
        let mut has_grid = Vec::with_capacity(scene.nodes.len());
        for n in &scene.nodes {
            let g = matches!(n.kind, NodeKind::Culled { .. }) || n.kind.children().iter().any(|c| has_grid[c.0 as usize]);
            has_grid.push(g);
        }
        let planes = plane_split(scene, &bounds);
        // A culled union used more than once (a `let` shape placed twice) is also evaluated at
        // moved points, where the lists do not hold.
        let mut uses = vec![0u32; scene.nodes.len()];
        for (n, &r) in scene.nodes.iter().zip(&reachable) {
            for c in n.kind.children().iter().filter(|_| r) {
                uses[c.0 as usize] += 1;
            }
        }
        let culled = |id: &NodeId| matches!(scene.node(*id).kind, NodeKind::Culled { .. }) && uses[id.0 as usize] <= 1;
        let march_culled = match (&planes, &scene.node(scene.root).kind) {
            (Some(split), _) => split.rest.iter().copied().find(culled),
            (None, NodeKind::Culled { .. }) => Some(scene.root),
            (None, NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children }) => children.iter().copied().find(culled),
            _ => None,
        };
        SceneInfo {
            bounds,
            lipschitz,
            exact,
            reachable,
            reachable_past_grids,
            uniform_material,
            declares_lipschitz,
            value_boxes,
            has_grid,
            planes,
            march_culled,
            normals: std::sync::OnceLock::new(),
        }
    }

    /// This analysis with the normals taken as `normals` says, not as [`Normals::of`] would
    /// choose: for comparing the two methods on one scene (the tests and the benchmark).
    ///
    /// [`Normals::of`]: crate::normals::Normals::of
    pub fn with_normals(self, normals: crate::normals::Normals) -> SceneInfo {
        SceneInfo { normals: std::sync::OnceLock::from(normals), ..self }
    }

    /// How the renderers take the normals of `scene` (the scene this was computed from).
    pub fn normals(&self, scene: &Scene) -> &crate::normals::Normals {
        self.normals.get_or_init(|| crate::normals::Normals::of(scene, &self.reachable))
    }

    /// The root's bounds, where they are finite and not empty: what the tracer clips rays to.
    pub fn root_bounds(&self, scene: &Scene) -> Option<Aabb> {
        let b = self.bounds[scene.root.0 as usize];
        (b.is_finite() && !b.is_empty()).then_some(b)
    }

    /// What the tracer divides its steps by: the root's Lipschitz bound, at least 1.
    pub fn step_divisor(&self, scene: &Scene) -> f64 {
        self.lipschitz[scene.root.0 as usize].max(1.0)
    }

    /// Whether the tracer refines near misses: where asked (`RenderSettings::refine`) and where
    /// the scene's Lipschitz bound rests on one the user declared. The compiler's own bounds are
    /// safe, and folding operations (repetition) are traced as the contract's reference tracer
    /// traces them.
    pub fn refines_near_misses(&self, scene: &Scene) -> bool {
        scene.render.refine && self.declares_lipschitz
    }
}

/// Value boxes, children first. For each kind of node, why its box holds: an exact (or
/// box-dominated) primitive's distance is at least the distance to its bounds; a hard union's is
/// its children's smallest, at least the distance to the union of their boxes; an intersection's
/// or difference's is at least one child's; rigid motions and uniform scales keep distances, so
/// the child's box moved likewise holds; each warp says in its definition which box holds and
/// why ([`crate::warp::WarpDef::value_box`]); `.round(r)` and `.onion(t)` lower the distance by at most `|r|` (`|t|`), and a displacement by at most the
/// largest magnitude of its expression, where the box grown by that much does.
fn value_boxes(scene: &Scene, bounds: &[Aabb]) -> Vec<Option<Aabb>> {
    let mut out: Vec<Option<Aabb>> = Vec::with_capacity(scene.nodes.len());
    let b = |e: crate::ExprId| crate::bounds::abs_bound(&scene.exprs, &scene.params, e).unwrap_or(f64::INFINITY);
    let b3 = |v: &V3| v.map(|e| crate::bounds::abs_bound(&scene.exprs, &scene.params, e).unwrap_or(f64::INFINITY));
    for (i, node) in scene.nodes.iter().enumerate() {
        let of = |c: &NodeId| out[c.0 as usize];
        let vb = match &node.kind {
            NodeKind::Empty => None,
            NodeKind::Prim(p) => p.def().value_above_box().then_some(bounds[i]),
            // An exact distance: never below the distance to the triangles' box.
            NodeKind::ImportedMesh(_) => Some(bounds[i]),
            NodeKind::Combine { op: CombineOp::Union, blend: Blend::Hard, children } | NodeKind::Culled { children, .. } => {
                children.iter().map(of).try_fold(Aabb::EMPTY, |acc, c| c.map(|c| acc.union(&c)))
            }
            // Every blended union is at most `min(a, b)` (`blend/`), so a blended intersection or
            // difference, a negated union of negated operands, is at least what the hard one is.
            NodeKind::Combine { op: CombineOp::Intersection, children, .. } => {
                // The smallest box of a child that has one.
                children.iter().filter_map(of).filter(Aabb::is_finite).min_by(|a, c| volume(a).total_cmp(&volume(c)))
            }
            NodeKind::Combine { op: CombineOp::Difference, children, .. } => of(&children[0]),
            NodeKind::Combine { .. } => None,
            NodeKind::Transform { transform, child } => match transform {
                Transform::Translate(_) | Transform::Rotate(_) | Transform::Rigid { .. } | Transform::Scale(_) => {
                    of(child).map(|c| crate::bounds::transform_bounds(scene, transform, &c, &b, &b3))
                }
                Transform::Warp(w) => of(child).and_then(|c| (w.def().value_box)(&crate::bounds::warp_intervals(scene, w), &c)),
                Transform::ScaleVec(_) => None,
            },
            NodeKind::Round { radius, child } => of(child).map(|c| c.grow(b(*radius))),
            NodeKind::Onion { thickness, child } => of(child).map(|c| c.grow(b(*thickness))),
            // Never below the larger of the profile's value and the cut's, each above its box.
            NodeKind::Extrude { height, child } => of(child).map(|c| crate::bounds::extrude_bounds(&c, b(*height))),
            NodeKind::Material { child, .. } => of(child),
            // `d + e` with `|e| ≤ E` over every point and input is at most `E` below `d`.
            NodeKind::Displace { expr, child, .. } => {
                let e = crate::interval::of(&scene.exprs, &scene.params, *expr).magnitude();
                of(child).filter(|_| e.is_finite()).map(|c| c.grow(e))
            }
            NodeKind::Field { .. } => None,
        };
        out.push(vb);
    }
    // An empty or infinite box says nothing useful to a skip (a profile's, infinite along Z,
    // was needed above for its extrusion's).
    out.into_iter().map(|vb| vb.filter(|v| v.is_finite() && !v.is_empty())).collect()
}

fn volume(b: &Aabb) -> f64 {
    (0..3).map(|i| (b.max[i] - b.min[i]).max(0.0)).product()
}

fn reach(scene: &Scene, stop_at_grids: bool) -> Vec<bool> {
    let mut seen = vec![false; scene.nodes.len()];
    seen[scene.root.0 as usize] = true;
    // Volumes' shapes are evaluated too (by the medium).
    for v in &scene.volumes {
        if let Some(s) = v.shape {
            seen[s.0 as usize] = true;
        }
    }
    // Parents come after children, so one backward sweep marks everything reachable.
    for i in (0..scene.nodes.len()).rev() {
        if seen[i] && !(stop_at_grids && matches!(scene.nodes[i].kind, NodeKind::Culled { .. })) {
            for c in scene.nodes[i].kind.children() {
                seen[c.0 as usize] = true;
            }
        }
    }
    seen
}

/// The one material each node's surface has, where it has one. A textured material (one that
/// reads `p`) is not uniform above a transform: its point is the one in the coordinates of the
/// shape it was given to, which only the hit functions below the transform know.
fn uniform_materials(scene: &Scene) -> Vec<Option<MaterialId>> {
    let textured: Vec<bool> = scene.materials.iter().map(|m| m.uses_point(&scene.exprs)).collect();
    let mut out: Vec<Option<MaterialId>> = Vec::with_capacity(scene.nodes.len());
    for node in &scene.nodes {
        let m = match &node.kind {
            NodeKind::Material { material, .. } => Some(*material),
            NodeKind::Combine { op: CombineOp::Difference, children, .. } => out[children[0].0 as usize],
            NodeKind::Combine { children, .. } | NodeKind::Culled { children, .. } => {
                let first = out[children[0].0 as usize];
                if children.iter().all(|c| out[c.0 as usize] == first) { first } else { None }
            }
            NodeKind::Transform { child, .. } => out[child.0 as usize].filter(|m| !textured[m.0 as usize]),
            NodeKind::Round { child, .. }
            | NodeKind::Onion { child, .. }
            | NodeKind::Extrude { child, .. }
            | NodeKind::Displace { child, .. } => out[child.0 as usize],
            NodeKind::Empty | NodeKind::Prim(_) | NodeKind::ImportedMesh(_) | NodeKind::Field { .. } => Some(MaterialId(0)),
        };
        out.push(m);
    }
    out
}
