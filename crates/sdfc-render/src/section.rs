//! Sections: the scene's distance drawn on a plane across an axis, as a 2D image. A 2D field
//! (a profile, a model such as Prospero written as `field { … }` of `p.x` and `p.y`) is drawn as
//! the image it is, and a solid is cut open to see inside it.
//!
//! A section is a set of points, one per pixel centre, whose distances a backend computes
//! (`Backend::section`), and a colouring of those distances: the mask (inside, `d ≤ 0`, is
//! white) or the distance picture (orange outside, blue inside, darker near the surface, with
//! contour bands and a white line on the surface).

use crate::{Aov, Frame};

/// The plane `axis = at`, and the rectangle of it the image covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// 0, 1 or 2: the plane `x = at`, `y = at` or `z = at`.
    pub axis: usize,
    pub at: f64,
    /// `[u0, v0, u1, v1]` in the image's coordinates: `u` to the right, `v` up (see [`Self::point`]).
    pub window: [f64; 4],
}

impl Section {
    /// The window the image covers when none is given: the scene's `bounds` across the plane,
    /// grown by a tenth, or `[-1, 1]` high where they are unbounded; widened to the image's
    /// shape, so that pixels are square.
    pub fn default_window(axis: usize, bounds: Option<sdfc_ir::bounds::Aabb>, width: u32, height: u32) -> [f64; 4] {
        let aspect = width as f64 / height as f64;
        let (u, v) = image_axes(axis);
        let finite = bounds.filter(|b| [u, v].iter().all(|&i| b.min[i].is_finite() && b.max[i].is_finite() && b.min[i] <= b.max[i]));
        let (cu, cv, mut hu, mut hv) = match finite {
            Some(b) => {
                // `u` may run against the world axis (see `point`): the window is mirrored then.
                let (su, sv) = (axis_sign(axis).0, axis_sign(axis).1);
                let (cu, cv) = (su * (b.min[u] + b.max[u]) / 2.0, sv * (b.min[v] + b.max[v]) / 2.0);
                let (hu, hv) = ((b.max[u] - b.min[u]) / 2.0 * 1.1, (b.max[v] - b.min[v]) / 2.0 * 1.1);
                (cu, cv, hu.max(1e-6), hv.max(1e-6))
            }
            None => (0.0, 0.0, aspect, 1.0),
        };
        if hu / hv < aspect {
            hu = hv * aspect;
        } else {
            hv = hu / aspect;
        }
        [cu - hu, cv - hv, cu + hu, cv + hv]
    }

    /// The point of the scene at image coordinates `(u, v)`: for `z = c`, `(u, v, c)` (seen
    /// from +Z); for `y = c`, `(u, c, -v)` (seen from above); for `x = c`, `(c, v, -u)` (seen
    /// from +X).
    pub fn point(&self, u: f64, v: f64) -> [f64; 3] {
        match self.axis {
            0 => [self.at, v, -u],
            1 => [u, self.at, -v],
            _ => [u, v, self.at],
        }
    }

    /// The points at the centres of the frame's pixels (of its region, where it has one), row
    /// by row from the top left.
    pub fn points(&self, frame: &Frame) -> Vec<[f64; 3]> {
        let [x, y, w, h] = frame.region.unwrap_or([0, 0, frame.width, frame.height]);
        let [u0, v0, u1, v1] = self.window;
        let (du, dv) = ((u1 - u0) / frame.width as f64, (v1 - v0) / frame.height as f64);
        let mut out = Vec::with_capacity(w as usize * h as usize);
        for j in y..y + h {
            let v = v1 - (j as f64 + 0.5) * dv;
            for i in x..x + w {
                out.push(self.point(u0 + (i as f64 + 0.5) * du, v));
            }
        }
        out
    }

    /// The frame's pixels (of its region, where it has one) as a grid: the corner of the first
    /// pixel, the steps to the next pixel right and down, and the grid's width and height.
    /// Pixel `(i, j)`'s centre is `corner + (i + ½)·right + (j + ½)·down`, [`Self::points`]'s.
    pub fn grid(&self, frame: &Frame) -> ([f64; 3], [f64; 3], [f64; 3], usize, usize) {
        let [x, y, w, h] = frame.region.unwrap_or([0, 0, frame.width, frame.height]);
        let [u0, v0, u1, v1] = self.window;
        let (du, dv) = ((u1 - u0) / frame.width as f64, (v1 - v0) / frame.height as f64);
        let corner = self.point(u0 + x as f64 * du, v1 - y as f64 * dv);
        let o = self.point(0.0, 0.0);
        let (pu, pv) = (self.point(du, 0.0), self.point(0.0, -dv));
        let right = std::array::from_fn(|a| pu[a] - o[a]);
        let down = std::array::from_fn(|a| pv[a] - o[a]);
        (corner, right, down, w as usize, h as usize)
    }

    /// The pixels of `distances` (one per point of [`Self::points`]) as the frame's AOV: the mask
    /// (`0xffffffff` where `d ≤ 0`) or the distance picture (RGBA8), its bands and surface line
    /// sized by the window.
    pub fn pixels(&self, frame: &Frame, distances: &[f64]) -> Vec<u32> {
        let pixel = (self.window[3] - self.window[1]) / frame.height as f64;
        let height = self.window[3] - self.window[1];
        match frame.aov {
            Aov::Mask => distances.iter().map(|&d| if d <= 0.0 { u32::MAX } else { 0 }).collect(),
            _ => distances.iter().map(|&d| distance_colour(d, pixel, height)).collect(),
        }
    }
}

/// Which world axes the image's `u` and `v` follow on the plane across `axis`.
fn image_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (2, 1),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// Whether `u` and `v` run with (1) or against (-1) their world axes.
fn axis_sign(axis: usize) -> (f64, f64) {
    match axis {
        0 => (-1.0, 1.0),
        1 => (1.0, -1.0),
        _ => (1.0, 1.0),
    }
}

/// The distance picture's colour for `d`, packed RGBA8 (red in the low byte): orange outside,
/// blue inside, darker towards the surface, banded every twentieth of the window's height, and
/// a white line on the surface a pixel and a half wide. A distance that is not a number is
/// magenta.
fn distance_colour(d: f64, pixel: f64, height: f64) -> u32 {
    if d.is_nan() {
        return pack([1.0, 0.0, 1.0]);
    }
    let base: [f64; 3] = if d > 0.0 { [0.9, 0.6, 0.3] } else { [0.65, 0.85, 1.0] };
    let s = d.abs() / height * 2.0;
    let shade = (1.0 - (-6.0 * s).exp()) * (0.8 + 0.2 * (std::f64::consts::TAU * 20.0 * d / height).cos());
    let line = 1.0 - smoothstep(0.0, 1.5 * pixel, d.abs());
    pack(base.map(|c| c * shade * (1.0 - line) + line))
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Linear `[0, 1]` channels packed as sRGB RGBA8, as the tracers' colour pixels are.
fn pack(c: [f64; 3]) -> u32 {
    let srgb = |x: f64| {
        let x = x.clamp(0.0, 1.0);
        let s = if x <= 0.0031308 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
        (s * 255.0 + 0.5) as u32
    };
    srgb(c[0]) | srgb(c[1]) << 8 | srgb(c[2]) << 16 | 0xff << 24
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, aov: Aov) -> Frame {
        Frame { aov, ..Frame::new(w, h, sdfc_ir::View::default()) }
    }

    /// Pixel centres: the window's corners are pixel corners, rows from the top.
    #[test]
    fn points_are_pixel_centres_from_the_top_left() {
        let s = Section { axis: 2, at: 0.25, window: [-1.0, -1.0, 1.0, 1.0] };
        let p = s.points(&frame(4, 2, Aov::Mask));
        assert_eq!(p[0], [-0.75, 0.5, 0.25]);
        assert_eq!(p[3], [0.75, 0.5, 0.25]);
        assert_eq!(p[4], [-0.75, -0.5, 0.25]);
        let (corner, right, down, w, h) = s.grid(&frame(4, 2, Aov::Mask));
        assert_eq!((w, h), (4, 2));
        for (k, q) in p.iter().enumerate() {
            let (i, j) = ((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5);
            let g: [f64; 3] = std::array::from_fn(|a| corner[a] + i * right[a] + j * down[a]);
            assert!((0..3).all(|a| (g[a] - q[a]).abs() < 1e-12), "{g:?} {q:?}");
        }
        let seen_from_above = Section { axis: 1, at: 0.0, window: [-1.0, -1.0, 1.0, 1.0] };
        assert_eq!(seen_from_above.point(0.5, 0.25), [0.5, 0.0, -0.25]);
        let seen_from_x = Section { axis: 0, at: 2.0, window: [-1.0, -1.0, 1.0, 1.0] };
        assert_eq!(seen_from_x.point(0.5, 0.25), [2.0, 0.25, -0.5]);
    }

    /// The default window holds the bounds across the plane, centred, with square pixels; an
    /// unbounded scene gets `[-1, 1]` high.
    #[test]
    fn the_default_window_holds_the_bounds() {
        let b = sdfc_ir::bounds::Aabb { min: [1.0, -1.0, -3.0], max: [3.0, 1.0, -1.0] };
        let [u0, v0, u1, v1] = Section::default_window(2, Some(b), 200, 100);
        assert!((u0 + u1 - 4.0).abs() < 1e-12 && (v0 + v1).abs() < 1e-12);
        assert!(((u1 - u0) / (v1 - v0) - 2.0).abs() < 1e-12 && v1 - v0 >= 2.2 - 1e-12);
        // Seen from above, `v` is -z: the window's centre is at v = 2.
        let [_, v0, _, v1] = Section::default_window(1, Some(b), 100, 100);
        assert!((v0 + v1 - 4.0).abs() < 1e-12);
        assert_eq!(Section::default_window(2, None, 200, 100), [-2.0, -1.0, 2.0, 1.0]);
    }

    /// The mask is white where `d ≤ 0`; the picture is white on the surface, orange outside,
    /// blue inside, magenta for NaN.
    #[test]
    fn pixels_colour_the_distances() {
        let s = Section { axis: 2, at: 0.0, window: [-1.0, -1.0, 1.0, 1.0] };
        let f = frame(2, 2, Aov::Mask);
        assert_eq!(s.pixels(&f, &[-1.0, 0.0, 1e-9, f64::NAN]), vec![u32::MAX, u32::MAX, 0, 0]);
        let c = s.pixels(&frame(2, 2, Aov::Color), &[0.0, 0.5, -0.5, f64::NAN]);
        let rgb = |p: u32| [p & 255, (p >> 8) & 255, (p >> 16) & 255];
        assert_eq!(rgb(c[0]), [255, 255, 255]);
        let (outside, inside) = (rgb(c[1]), rgb(c[2]));
        assert!(outside[0] > outside[2] && inside[2] > inside[0], "{outside:?} {inside:?}");
        assert_eq!(rgb(c[3]), [255, 0, 255]);
    }
}
