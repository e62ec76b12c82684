//! Constructive solid geometry on signed distances.

use super::{Aabb, SignedDistance};

/// The union of shapes: `min_i phi_i`.
#[derive(Debug)]
pub struct Union<const D: usize> {
    parts: Vec<Box<dyn SignedDistance<D>>>,
}

impl<const D: usize> Union<D> {
    /// The union of `parts` (at least one).
    pub fn new(parts: Vec<Box<dyn SignedDistance<D>>>) -> Option<Self> {
        (!parts.is_empty()).then_some(Self { parts })
    }
}

impl<const D: usize> SignedDistance<D> for Union<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        self.parts
            .iter()
            .map(|s| s.signed_distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    fn bounds(&self) -> Aabb<D> {
        let first = self.parts[0].bounds();
        self.parts.iter().fold(first, |b, s| b.union(&s.bounds()))
    }

    fn contains(&self, p: [f64; D]) -> bool {
        self.parts.iter().any(|s| s.contains(p))
    }
}

/// The intersection of shapes: `max_i phi_i`.
#[derive(Debug)]
pub struct Intersection<const D: usize> {
    parts: Vec<Box<dyn SignedDistance<D>>>,
}

impl<const D: usize> Intersection<D> {
    /// The intersection of `parts` (at least one).
    pub fn new(parts: Vec<Box<dyn SignedDistance<D>>>) -> Option<Self> {
        (!parts.is_empty()).then_some(Self { parts })
    }
}

impl<const D: usize> SignedDistance<D> for Intersection<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        self.parts
            .iter()
            .map(|s| s.signed_distance(p))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn bounds(&self) -> Aabb<D> {
        let first = self.parts[0].bounds();
        self.parts
            .iter()
            .fold(first, |b, s| b.intersection(&s.bounds()))
    }

    fn contains(&self, p: [f64; D]) -> bool {
        self.parts.iter().all(|s| s.contains(p))
    }
}

/// One shape with another carved out: `max(phi_a, -phi_b)`.
#[derive(Debug)]
pub struct Difference<const D: usize> {
    kept: Box<dyn SignedDistance<D>>,
    removed: Box<dyn SignedDistance<D>>,
}

impl<const D: usize> Difference<D> {
    /// `kept` without `removed`.
    pub fn new(kept: Box<dyn SignedDistance<D>>, removed: Box<dyn SignedDistance<D>>) -> Self {
        Self { kept, removed }
    }
}

impl<const D: usize> SignedDistance<D> for Difference<D> {
    fn signed_distance(&self, p: [f64; D]) -> f64 {
        self.kept
            .signed_distance(p)
            .max(-self.removed.signed_distance(p))
    }

    fn bounds(&self) -> Aabb<D> {
        self.kept.bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{Cuboid, Sphere};

    #[test]
    fn csg_membership() {
        let ball =
            || -> Box<dyn SignedDistance<2>> { Box::new(Sphere::new([0.0, 0.0], 1.0).unwrap()) };
        let slab = || -> Box<dyn SignedDistance<2>> {
            Box::new(Cuboid::new([0.0, -2.0], [2.0, 2.0]).unwrap())
        };
        let union = Union::new(vec![ball(), slab()]).unwrap();
        let inter = Intersection::new(vec![ball(), slab()]).unwrap();
        let diff = Difference::new(ball(), slab());
        for (p, u, i, d) in [
            ([-0.5, 0.0], true, false, true),
            ([0.5, 0.0], true, true, false),
            ([1.5, 1.5], true, false, false),
            ([-1.5, 0.0], false, false, false),
        ] {
            assert_eq!(union.contains(p), u, "union at {p:?}");
            assert_eq!(inter.contains(p), i, "intersection at {p:?}");
            assert_eq!(diff.contains(p), d, "difference at {p:?}");
        }
        let b = inter.bounds();
        assert_eq!((b.min, b.max), ([0.0, -1.0], [1.0, 1.0]));
        assert!(Union::<2>::new(vec![]).is_none());
    }
}
