//! Binary STL: one facet per triangle with its face normal (no materials: STL has none).

use crate::Mesh;

pub fn stl(mesh: &Mesh) -> Vec<u8> {
    let tris: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
            let f = |p: [f64; 3]| stl_io::Vertex::new(p.map(|x| x as f32));
            stl_io::Triangle { normal: stl_io::Normal::new(n.map(|x| (x / l) as f32)), vertices: [f(a), f(b), f(c)] }
        })
        .collect();
    let mut out = Vec::with_capacity(84 + 50 * tris.len());
    stl_io::write_stl(&mut out, tris.iter()).expect("writing to memory cannot fail");
    out
}
