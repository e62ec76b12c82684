//! A pinhole camera.

use nalgebra::Vector3;

/// A perspective camera at `eye` looking at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position, m.
    pub eye: Vector3<f64>,
    /// Point looked at, m.
    pub target: Vector3<f64>,
    /// Which way is up in the image.
    pub up: Vector3<f64>,
    /// Vertical field of view, degrees.
    pub vertical_fov: f64,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
}

impl Camera {
    /// The unit direction of the ray through the centre of pixel `(x, y)`, row 0
    /// at the top.
    pub fn ray(&self, x: usize, y: usize) -> Vector3<f64> {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(&self.up).normalize();
        let up = right.cross(&forward);
        let half = (0.5 * self.vertical_fov.to_radians()).tan();
        let aspect = self.width as f64 / self.height as f64;
        let u = (2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0) * half * aspect;
        let v = (1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64) * half;
        (forward + u * right + v * up).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_ray_looks_at_the_target_and_edges_span_the_field_of_view() {
        let camera = Camera {
            eye: Vector3::new(0.0, 0.0, 5.0),
            target: Vector3::zeros(),
            up: Vector3::y(),
            vertical_fov: 90.0,
            width: 101,
            height: 101,
        };
        let centre = camera.ray(50, 50);
        assert!((centre.z + 1.0).abs() < 1e-12);
        // The top row's ray is (almost) 45 degrees up.
        let top = camera.ray(50, 0);
        let angle = top.y.atan2(-top.z).to_degrees();
        assert!((angle - 45.0 * 100.0 / 101.0).abs() < 0.5, "{angle}");
        assert!(camera.ray(100, 50).x > 0.0, "x grows to the right");
    }
}
