//! The generalized winding number of an imported mesh (Jacobson et al. 2013): the solid angle
//! its triangles subtend at a point over 4π, one inside a closed mesh and zero outside, and
//! between the two near a hole. Computed hierarchically (Barill et al. 2018, *Fast winding
//! numbers*, order one): a cluster of the hierarchy that is far from the point, relative to its
//! size, counts as one dipole, its area-weighted normal at its area-weighted centre; near ones
//! are summed triangle by triangle exactly.

use super::bvh::{Bvh, Triangle, box_distance_squared};
use glam::DVec3;
use std::f64::consts::PI;

struct Cluster {
    /// Half the sum of the triangles' cross products: their area-weighted normals.
    normal: DVec3,
    centre: DVec3,
    /// The distance from `centre` to the farthest corner of the node's box.
    radius: f64,
}

pub(super) struct WindingTree {
    clusters: Vec<Cluster>,
}

/// The signed solid angle of the triangle at `p` (Van Oosterom and Strackee 1983): positive
/// where `p` lies behind it, on the side its counter-clockwise normal points away from.
pub(super) fn solid_angle(t: &Triangle, p: [f64; 3]) -> f64 {
    let p = DVec3::from(p);
    let [a, b, c] = t.map(|v| DVec3::from(v) - p);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let div = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * det.atan2(div)
}

impl WindingTree {
    pub fn new(bvh: &Bvh) -> WindingTree {
        let mut sums = vec![(DVec3::ZERO, DVec3::ZERO, 0.0f64); bvh.nodes.len()];
        // Children follow their parents, so a backward walk sums children first.
        for i in (0..bvh.nodes.len()).rev() {
            let n = &bvh.nodes[i];
            sums[i] = if n.count > 0 {
                bvh.leaf(n).iter().fold((DVec3::ZERO, DVec3::ZERO, 0.0), |(normal, moment, area), t| {
                    let [a, b, c] = t.map(DVec3::from);
                    let cross = (b - a).cross(c - a);
                    let w = 0.5 * cross.length();
                    (normal + 0.5 * cross, moment + w * (a + b + c) / 3.0, area + w)
                })
            } else {
                let (x, y) = (sums[i + 1], sums[n.index as usize]);
                (x.0 + y.0, x.1 + y.1, x.2 + y.2)
            };
        }
        let clusters = bvh
            .nodes
            .iter()
            .zip(&sums)
            .map(|(n, &(normal, moment, area))| {
                let centre = if area > 0.0 { moment / area } else { (DVec3::from(n.lo) + DVec3::from(n.hi)) / 2.0 };
                let far = DVec3::from(std::array::from_fn(|i| (centre[i] - n.lo[i]).abs().max((n.hi[i] - centre[i]).abs())));
                Cluster { normal, centre, radius: far.length() }
            })
            .collect();
        WindingTree { clusters }
    }

    /// The winding number at `p`. `accuracy` picks how far (in cluster radii) a cluster must be
    /// to count as a dipole: 2.5 radii for a hundredth, 1.5 where a quarter is enough.
    pub fn at(&self, bvh: &Bvh, p: [f64; 3], accuracy: f64) -> f64 {
        let beta = if accuracy >= 0.25 { 1.5 } else { 2.5 };
        let q = DVec3::from(p);
        let mut total = 0.0;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top] as usize;
            let (n, c) = (&bvh.nodes[i], &self.clusters[i]);
            let r = c.centre - q;
            let dist2 = r.length_squared();
            if dist2 > (beta * c.radius).powi(2) && box_distance_squared(n, p) > 0.0 {
                total += c.normal.dot(r) / (dist2 * dist2.sqrt());
                continue;
            }
            if n.count > 0 {
                total += bvh.leaf(n).iter().map(|t| solid_angle(t, p)).sum::<f64>();
                continue;
            }
            if top + 2 > stack.len() {
                // Deeper than a median split makes for any mesh under the limit; counted exactly.
                total += all_below(bvh, i, p);
                continue;
            }
            stack[top] = i as u32 + 1;
            stack[top + 1] = n.index;
            top += 2;
        }
        total / (4.0 * PI)
    }
}

fn all_below(bvh: &Bvh, i: usize, p: [f64; 3]) -> f64 {
    let n = &bvh.nodes[i];
    if n.count > 0 {
        bvh.leaf(n).iter().map(|t| solid_angle(t, p)).sum()
    } else {
        all_below(bvh, i + 1, p) + all_below(bvh, n.index as usize, p)
    }
}
