//! A pinhole camera.

/// A perspective camera at `eye` looking at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position, m.
    pub eye: [f64; 3],
    /// Point looked at, m.
    pub target: [f64; 3],
    /// Which way is up in the image.
    pub up: [f64; 3],
    /// Vertical field of view, degrees.
    pub vertical_fov: f64,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

impl Camera {
    /// The unit direction of the ray through the centre of pixel `(x, y)`, row 0
    /// at the top.
    pub fn ray(&self, x: usize, y: usize) -> [f64; 3] {
        let forward = normalize(sub(self.target, self.eye));
        let right = normalize(cross(forward, self.up));
        let up = cross(right, forward);
        let half = (0.5 * self.vertical_fov.to_radians()).tan();
        let aspect = self.width as f64 / self.height as f64;
        let u = (2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0) * half * aspect;
        let v = (1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64) * half;
        normalize([
            forward[0] + u * right[0] + v * up[0],
            forward[1] + u * right[1] + v * up[1],
            forward[2] + u * right[2] + v * up[2],
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_ray_looks_at_the_target_and_edges_span_the_field_of_view() {
        let camera = Camera {
            eye: [0.0, 0.0, 5.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            vertical_fov: 90.0,
            width: 101,
            height: 101,
        };
        let centre = camera.ray(50, 50);
        assert!((centre[2] + 1.0).abs() < 1e-12);
        // The top row's ray is (almost) 45 degrees up.
        let top = camera.ray(50, 0);
        let angle = top[1].atan2(-top[2]).to_degrees();
        assert!((angle - 45.0 * 100.0 / 101.0).abs() < 0.5, "{angle}");
        assert!(camera.ray(100, 50)[0] > 0.0, "x grows to the right");
    }
}
