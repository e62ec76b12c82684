//! The generalized winding number of a closed triangle mesh (Jacobson,
//! Kavan and Sorkine-Hornung 2013): the signed solid angle the surface
//! subtends at a point, over 4 pi. It is 1 inside an outward-oriented closed
//! surface and 0 outside, whatever the triangles' shapes, so it decides
//! inside from outside where a nearest-feature test, which trusts the normal
//! of the one triangle, edge or vertex nearest the point, can be fooled by
//! slivers.
//!
//! A query sums the exact solid angles of the triangles near the point and
//! takes each far cluster of triangles by its dipole, the first term of
//! the solid angle's expansion about the cluster's centre (Barill, Dickson,
//! Schmidt, Levin and Jacobson 2018, "Fast winding numbers for soups and
//! clouds"): a query costs the logarithm of the triangle count, not the
//! count, which a body of 50K surface triangles touching another needs.

use nalgebra::Vector3;

/// The winding number at `p` of the surface made of `triangles` (their corners): the sum
/// over the triangles of their signed solid angles at `p` (Van Oosterom and
/// Strackee 1983, `tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a.b)|c| +
/// (b.c)|a| + (c.a)|b|)` with `a, b, c` the corners relative to `p`), over
/// 4 pi.
pub fn winding_number<I>(triangles: I, p: &Vector3<f64>) -> f64
where
    I: IntoIterator<Item = [Vector3<f64>; 3]>,
{
    let total: f64 = triangles
        .into_iter()
        .map(|corners| solid_angle(&corners, p))
        .sum();
    total / (4.0 * std::f64::consts::PI)
}

/// The signed solid angle a triangle subtends at `p` (Van Oosterom and
/// Strackee 1983).
fn solid_angle(corners: &[Vector3<f64>; 3], p: &Vector3<f64>) -> f64 {
    let [a, b, c] = corners.map(|x| x - p);
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let numerator = a.dot(&b.cross(&c));
    let denominator = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
    2.0 * numerator.atan2(denominator)
}

/// How far, in cluster radii, a query must be from a cluster's centre for
/// its dipole to stand for it (Barill et al. 2018 take 2 with more terms
/// of the expansion): the dipole's error is of the order of the cluster's
/// solid angle times its radius over the distance. The next term, tried,
/// made the error of a sphere's winding number larger (seen from its
/// centre, a cap's second term has the sign opposite to its error).
const FAR: f64 = 3.0;

/// Triangles at most in a leaf of the tree.
const LEAF: usize = 8;

/// A cluster of triangles: its bounding sphere around its area-weighted
/// centroid, the sum of its area vectors (its dipole), and its children or
/// its triangles.
#[derive(Debug, Clone)]
struct Cluster {
    centre: Vector3<f64>,
    radius: f64,
    /// `N = sum_t A_t n_t`, its triangles' area times their unit normals.
    dipole: Vector3<f64>,
    contents: Contents,
}

#[derive(Debug, Clone)]
enum Contents {
    /// Indices of the two child clusters.
    Split(usize, usize),
    /// The range of its triangles in the tree's order.
    Leaf(std::ops::Range<usize>),
}

/// A closed surface's triangles arranged for fast winding numbers: a
/// bounding volume hierarchy whose clusters carry their dipoles.
#[derive(Debug, Clone)]
pub struct WindingTree {
    triangles: Vec<[Vector3<f64>; 3]>,
    clusters: Vec<Cluster>,
}

impl WindingTree {
    /// The tree of the surface made of `triangles` (their corners).
    pub fn new(triangles: Vec<[Vector3<f64>; 3]>) -> Self {
        let mut tree = Self {
            triangles,
            clusters: Vec::new(),
        };
        let count = tree.triangles.len();
        if count > 0 {
            let centroids: Vec<Vector3<f64>> = tree
                .triangles
                .iter()
                .map(|[a, b, c]| (a + b + c) / 3.0)
                .collect();
            let mut order: Vec<usize> = (0..count).collect();
            tree.split(&centroids, &mut order, 0);
            let sorted = order.iter().map(|&t| tree.triangles[t]).collect();
            tree.triangles = sorted;
        }
        tree
    }

    /// Builds the cluster of `order[..]` (triangle indices, to be put in
    /// the tree's order from `start`) and returns its index.
    fn split(&mut self, centroids: &[Vector3<f64>], order: &mut [usize], start: usize) -> usize {
        let area = |t: usize| {
            let [a, b, c] = &self.triangles[t];
            (b - a).cross(&(c - a)) * 0.5
        };
        let mut dipole = Vector3::zeros();
        let mut weighted = Vector3::zeros();
        let mut weight = 0.0;
        let (mut low, mut high) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for &t in order.iter() {
            let n = area(t);
            dipole += n;
            weighted += centroids[t] * n.norm();
            weight += n.norm();
            low = low.inf(&centroids[t]);
            high = high.sup(&centroids[t]);
        }
        let centre = if weight > 0.0 {
            weighted / weight
        } else {
            (low + high) * 0.5
        };
        let radius = order
            .iter()
            .flat_map(|&t| self.triangles[t].iter())
            .map(|x| (x - centre).norm())
            .fold(0.0, f64::max);
        let index = self.clusters.len();
        self.clusters.push(Cluster {
            centre,
            radius,
            dipole,
            contents: Contents::Leaf(start..start + order.len()),
        });
        if order.len() > LEAF {
            let axis = (high - low).imax();
            let middle = order.len() / 2;
            order.select_nth_unstable_by(middle, |&s, &t| {
                centroids[s][axis].total_cmp(&centroids[t][axis])
            });
            let (first, second) = order.split_at_mut(middle);
            let left = self.split(centroids, first, start);
            let right = self.split(centroids, second, start + middle);
            self.clusters[index].contents = Contents::Split(left, right);
        }
        index
    }

    /// The winding number at `p`: exact over the triangles of the clusters
    /// `p` is near, and each far cluster's solid angle
    /// `sum_t int_t n . (x - p) / |x - p|^3 dA` taken to first order about
    /// its centre `c`, `N . (c - p) / |c - p|^3`; over 4 pi.
    pub fn winding_number(&self, p: &Vector3<f64>) -> f64 {
        if self.clusters.is_empty() {
            return 0.0;
        }
        let mut total = 0.0;
        // Each split halves its triangles, so a path from the root is at
        // most 61 clusters long for any count that fits in memory, and the
        // depth-first stack, one entry per level plus one, fits in 64: no
        // allocation per query (a step's contacts make many).
        let mut stack = [0usize; 64];
        let mut pending = 1;
        while pending > 0 {
            pending -= 1;
            let cluster = &self.clusters[stack[pending]];
            let offset = cluster.centre - p;
            let distance = offset.norm();
            if distance > FAR * cluster.radius {
                total += cluster.dipole.dot(&offset) / distance.powi(3);
                continue;
            }
            match &cluster.contents {
                Contents::Split(left, right) => {
                    stack[pending] = *left;
                    stack[pending + 1] = *right;
                    pending += 2;
                }
                Contents::Leaf(range) => {
                    total += self.triangles[range.clone()]
                        .iter()
                        .map(|corners| solid_angle(corners, p))
                        .sum::<f64>()
                }
            }
        }
        total / (4.0 * std::f64::consts::PI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltburn_mesh::primitives;

    fn corners(points: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[Vector3<f64>; 3]> {
        triangles
            .iter()
            .map(|t| t.map(|v| Vector3::from(points[v as usize])))
            .collect()
    }

    #[test]
    fn a_closed_box_winds_once_around_its_inside_and_not_around_its_outside() {
        let (points, triangles) = primitives::box_surface([0.0; 3], [1.0, 2.0, 0.5]);
        let surface = corners(&points, &triangles);
        for (p, expected) in [
            ([0.5, 1.0, 0.25], 1.0),
            ([0.01, 1.99, 0.49], 1.0),
            ([1.5, 1.0, 0.25], 0.0),
            ([-0.01, -0.01, -0.01], 0.0),
            ([0.5, 3.0, 0.25], 0.0),
        ] {
            let w = winding_number(surface.iter().copied(), &Vector3::from(p));
            assert!((w - expected).abs() < 1e-9, "{p:?}: {w}");
        }
    }

    /// A latitude-longitude sphere of `2 segments (rings - 1)` triangles,
    /// outward.
    fn sphere(centre: Vector3<f64>, rings: usize, segments: usize) -> Vec<[Vector3<f64>; 3]> {
        let at = |ring: usize, segment: usize| {
            let polar = std::f64::consts::PI * ring as f64 / rings as f64;
            let azimuth = 2.0 * std::f64::consts::PI * segment as f64 / segments as f64;
            centre
                + Vector3::new(
                    polar.sin() * azimuth.cos(),
                    polar.cos(),
                    -polar.sin() * azimuth.sin(),
                )
        };
        let mut triangles = Vec::new();
        for ring in 0..rings {
            for segment in 0..segments {
                let next = (segment + 1) % segments;
                let (a, b) = (at(ring, segment), at(ring, next));
                let (c, d) = (at(ring + 1, segment), at(ring + 1, next));
                if ring > 0 {
                    triangles.push([a, c, b]);
                }
                if ring + 1 < rings {
                    triangles.push([b, c, d]);
                }
            }
        }
        triangles
    }

    /// The tree's winding numbers against the exact sum, for a sphere of
    /// 20000 triangles at points inside, outside and a hundredth of its
    /// radius either side of its surface: within 0.02 (0.011 at worst, at
    /// the centre, where every cluster is far and their errors add), so
    /// inside and outside, 0.5 apart from the threshold, are never
    /// mistaken.
    #[test]
    fn the_tree_agrees_with_the_exact_sum_inside_outside_and_beside_the_surface() {
        let surface = sphere(Vector3::new(0.2, -0.1, 0.3), 101, 100);
        assert_eq!(surface.len(), 20000);
        let tree = WindingTree::new(surface.clone());
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            // Directions spread over the sphere, radii from 0 to 2.
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / 200.0;
            let turn = k as f64 * 2.399_963;
            let direction = Vector3::new(
                (1.0 - z * z).sqrt() * turn.cos(),
                (1.0 - z * z).sqrt() * turn.sin(),
                z,
            );
            let radius = [0.0, 0.5, 0.99, 1.01, 1.5, 2.0][k % 6];
            let p = Vector3::new(0.2, -0.1, 0.3) + direction * radius;
            let exact = winding_number(surface.iter().copied(), &p);
            let fast = tree.winding_number(&p);
            assert_eq!(exact > 0.5, radius < 1.0, "{p}: {exact}");
            assert_eq!(fast > 0.5, radius < 1.0, "{p}: {fast}");
            worst = worst.max((fast - exact).abs());
        }
        assert!(worst < 0.02, "{worst}");
    }
}
