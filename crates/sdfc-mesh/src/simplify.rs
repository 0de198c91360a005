//! Flat regions are not over-tessellated: a vertex whose triangles all lie in one plane is
//! removed, and the polygon of its neighbours re-triangulated in that plane (ear clipping).
//!
//! Invariant: the mesh stays closed, manifold and consistently oriented, and its surface is
//! unchanged (only coplanar fans are replaced, by triangles of the same polygon). A removal is
//! refused where a new edge would already exist elsewhere (it would be shared by more than two
//! triangles), where the fan is folded (not a star around the vertex), or where the polygon
//! cannot be cut into triangles of positive area.

use crate::Mesh;
use glam::DVec3;

/// The normal of triangle `abc` scaled by twice its area.
fn area_normal([a, b, c]: [[f64; 3]; 3]) -> DVec3 {
    let a = DVec3::from(a);
    (DVec3::from(b) - a).cross(DVec3::from(c) - a)
}

/// Passes over the vertices: removals open up further ones in the next pass.
const PASSES: usize = 6;
/// Fans larger than this are left (re-triangulating them costs the square of their size).
const MAX_FAN: usize = 32;

pub fn flat_regions(mesh: &mut Mesh, cell: f64) {
    let min_area = 1e-10 * cell * cell;
    let flat = 1e-6 * cell;
    let mut alive: Vec<bool> = vec![true; mesh.triangles.len()];
    let mut incident: Vec<Vec<u32>> = vec![vec![]; mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            incident[tri[k] as usize].push(t as u32);
        }
    }
    // The vertices to look at: all, then the neighbours of those removed in the last pass.
    let mut todo: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    let mut queued = vec![false; mesh.positions.len()];
    for _ in 0..PASSES {
        let mut next: Vec<u32> = vec![];
        for v in std::mem::take(&mut todo) {
            incident[v as usize].retain(|&t| alive[t as usize]);
            let fan: &[u32] = &incident[v as usize];
            if fan.len() < 3 || fan.len() > MAX_FAN {
                continue;
            }
            let fan = fan.to_vec();
            let Some(ring) = ring_of(v, &fan, &mesh.triangles) else { continue };
            let p = mesh.positions[v as usize];
            // The fan's plane, and every triangle of it facing the same way (a star).
            let mut n = DVec3::ZERO;
            for &t in &fan {
                n += area_normal(mesh.triangles[t as usize].map(|i| mesh.positions[i as usize]));
            }
            let len = n.length();
            if !(len > 0.0) {
                continue;
            }
            let n = n / len;
            let p = DVec3::from(p);
            let coplanar = ring.iter().all(|&r| (DVec3::from(mesh.positions[r as usize]) - p).dot(n).abs() <= flat)
                && fan.iter().all(|&t| {
                    let tn = area_normal(mesh.triangles[t as usize].map(|i| mesh.positions[i as usize]));
                    tn.dot(n) > 0.0 && tn.dot(n) >= (1.0 - 1e-9) * tn.length()
                });
            if !coplanar {
                continue;
            }
            let Some(new) = ear_clip(&ring, &mesh.positions, n, min_area) else { continue };
            // Every new edge is a ring edge (already there, kept) or a diagonal not yet in the mesh.
            let is_ring_edge = |e: (u32, u32)| (0..ring.len()).any(|k| (ring[k], ring[(k + 1) % ring.len()]) == e);
            // An edge between two ring vertices exists elsewhere when a living triangle of one
            // holds the other (fans are small, so this is a short scan).
            let exists = |a: u32, b: u32| {
                incident[a as usize]
                    .iter()
                    .any(|&t| alive[t as usize] && mesh.triangles[t as usize].contains(&b) && !mesh.triangles[t as usize].contains(&v))
            };
            let mut new_edges: Vec<(u32, u32)> = vec![];
            let valid = new.iter().all(|t| {
                (0..3).all(|k| {
                    let e = (t[k], t[(k + 1) % 3]);
                    is_ring_edge(e) || {
                        // (A diagonal is in two new triangles, once each way.)
                        let fresh = !exists(e.0, e.1) && !new_edges.contains(&e);
                        new_edges.push(e);
                        fresh
                    }
                })
            });
            if !valid {
                continue;
            }
            for &t in &fan {
                alive[t as usize] = false;
            }
            for t in new {
                let id = mesh.triangles.len() as u32;
                mesh.triangles.push(t);
                alive.push(true);
                for k in 0..3 {
                    incident[t[k] as usize].push(id);
                }
            }
            for &r in &ring {
                if !std::mem::replace(&mut queued[r as usize], true) {
                    next.push(r);
                }
            }
        }
        for &r in &next {
            queued[r as usize] = false;
        }
        if next.is_empty() {
            break;
        }
        todo = next;
    }
    // Keep the living triangles and the vertices they use, renumbered.
    let triangles: Vec<[u32; 3]> = mesh.triangles.iter().zip(&alive).filter(|(_, a)| **a).map(|(t, _)| *t).collect();
    let mut map = vec![u32::MAX; mesh.positions.len()];
    let mut positions = vec![];
    for t in &triangles {
        for &i in t {
            if map[i as usize] == u32::MAX {
                map[i as usize] = positions.len() as u32;
                positions.push(mesh.positions[i as usize]);
            }
        }
    }
    mesh.triangles = triangles.into_iter().map(|t| t.map(|i| map[i as usize])).collect();
    mesh.positions = positions;
}

/// The neighbours of `v` in order around it (counter-clockwise seen from outside), if its fan is
/// one closed disk.
fn ring_of(v: u32, fan: &[u32], triangles: &[[u32; 3]]) -> Option<Vec<u32>> {
    // In each triangle (v, a, b) counter-clockwise, a comes before b around v. Fans are small:
    // a list of pairs searched linearly.
    let mut next: Vec<(u32, u32)> = Vec::with_capacity(fan.len());
    for &t in fan {
        let tri = triangles[t as usize];
        let k = tri.iter().position(|&x| x == v)?;
        let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
        if next.iter().any(|&(x, _)| x == a) {
            return None;
        }
        next.push((a, b));
    }
    let after = |x: u32| next.iter().find(|&&(a, _)| a == x).map(|&(_, b)| b);
    let start = next[0].0;
    let mut ring = vec![start];
    let mut at = after(start)?;
    while at != start {
        if ring.len() > fan.len() {
            return None;
        }
        ring.push(at);
        at = after(at)?;
    }
    (ring.len() == fan.len()).then_some(ring)
}

/// Triangles covering the polygon `ring` (counter-clockwise around normal `n`), by ear clipping,
/// each of area above `min_area`; `None` where the polygon cannot be cut so.
fn ear_clip(ring: &[u32], positions: &[[f64; 3]], n: DVec3, min_area: f64) -> Option<Vec<[u32; 3]>> {
    let mut poly: Vec<u32> = ring.to_vec();
    let mut out = Vec::with_capacity(ring.len() - 2);
    let area2 = |a: u32, b: u32, c: u32| area_normal([a, b, c].map(|i| positions[i as usize])).dot(n);
    while poly.len() > 3 {
        let m = poly.len();
        let ear = (0..m).find(|&i| {
            let (a, b, c) = (poly[(i + m - 1) % m], poly[i], poly[(i + 1) % m]);
            if area2(a, b, c) <= 2.0 * min_area {
                return false;
            }
            // No other vertex of the polygon inside (or on) the ear.
            poly.iter().all(|&q| {
                q == a || q == b || q == c || {
                    let (x, y, z) = (area2(a, b, q), area2(b, c, q), area2(c, a, q));
                    !(x >= 0.0 && y >= 0.0 && z >= 0.0)
                }
            })
        })?;
        let (a, b, c) = (poly[(ear + m - 1) % m], poly[ear], poly[(ear + 1) % m]);
        out.push([a, b, c]);
        poly.remove(ear);
    }
    if area2(poly[0], poly[1], poly[2]) <= 2.0 * min_area {
        return None;
    }
    out.push([poly[0], poly[1], poly[2]]);
    Some(out)
}
