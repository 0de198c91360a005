//! Axis-aligned boxes: the bounds of shapes, of cells and of value boxes. A leaf.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Aabb {
    pub const INFINITE: Aabb = Aabb { min: [f64::NEG_INFINITY; 3], max: [f64::INFINITY; 3] };
    pub const EMPTY: Aabb = Aabb { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };

    /// A profile's box: `min..max` in the plane, every `z`.
    pub fn profile(min: [f64; 2], max: [f64; 2]) -> Aabb {
        Aabb { min: [min[0], min[1], f64::NEG_INFINITY], max: [max[0], max[1], f64::INFINITY] }
    }

    pub fn symmetric(h: [f64; 3]) -> Aabb {
        Aabb { min: h.map(|c| -c.abs()), max: h.map(f64::abs) }
    }

    pub fn is_finite(&self) -> bool {
        self.min.iter().chain(&self.max).all(|c| c.is_finite())
    }

    pub fn is_empty(&self) -> bool {
        (0..3).any(|i| self.min[i] > self.max[i])
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb { min: std::array::from_fn(|i| self.min[i].min(o.min[i])), max: std::array::from_fn(|i| self.max[i].max(o.max[i])) }
    }

    pub fn intersect(&self, o: &Aabb) -> Aabb {
        Aabb { min: std::array::from_fn(|i| self.min[i].max(o.min[i])), max: std::array::from_fn(|i| self.max[i].min(o.max[i])) }
    }

    pub fn grow(&self, r: f64) -> Aabb {
        Aabb { min: self.min.map(|c| c - r), max: self.max.map(|c| c + r) }
    }

    /// The squared Euclidean distance from `p` to the box (0 inside): its root is a lower
    /// bound of an exact distance to a shape inside the box, wherever that is positive.
    pub fn distance_squared(&self, p: [f64; 3]) -> f64 {
        let gap: [f64; 3] = std::array::from_fn(|i| (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0));
        gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]
    }

    /// Largest distance from the Y axis (`xz`) of a point in the box.
    pub fn radius_xz(&self) -> f64 {
        let x = self.min[0].abs().max(self.max[0].abs());
        let z = self.min[2].abs().max(self.max[2].abs());
        (x * x + z * z).sqrt()
    }

    /// Largest distance from the Z axis (`xy`) of a point in the box.
    pub fn radius_xy(&self) -> f64 {
        let x = self.min[0].abs().max(self.max[0].abs());
        let y = self.min[1].abs().max(self.max[1].abs());
        (x * x + y * y).sqrt()
    }

    pub fn radius(&self) -> f64 {
        let m: [f64; 3] = std::array::from_fn(|i| self.min[i].abs().max(self.max[i].abs()));
        (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt()
    }
}
