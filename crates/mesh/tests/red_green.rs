//! Red-green refinement: lattice match, conformity, quality, embedded boundary.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_mesh::boundary::{extract, inside_measure, material_measure};
use meltburn_mesh::components::connected_components;
use meltburn_mesh::patterns::{Green, green_children, red_children};
use meltburn_mesh::quality::{
    GREEN_ANGLE_RANGE_2D, GREEN_DIHEDRAL_RANGE_3D, angle_range, check_conforming,
};
use meltburn_mesh::simplex::{dihedral_angles, edges, midpoint};
use meltburn_mesh::{Lattice, NewValues, RedGreenMesh, near_boundary};
use std::collections::HashMap;

fn sphere<const D: usize>(centre: [f64; D], radius: f64) -> impl Fn([f64; D]) -> f64 + Sync {
    move |x| {
        (0..D)
            .map(|a| (x[a] - centre[a]).powi(2))
            .sum::<f64>()
            .sqrt()
            - radius
    }
}

fn torus(major: f64, minor: f64) -> impl Fn([f64; 3]) -> f64 + Sync {
    move |x| {
        let [a, b, c] = [x[0] - 0.5, x[1] - 0.5, x[2] - 0.5];
        let ring = (a * a + c * c).sqrt() - major;
        (ring * ring + b * b).sqrt() - minor
    }
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// One lattice simplex with its edge midpoints, for pattern tests.
fn one_simplex<const D: usize>() -> (Vec<[i64; D]>, [u32; 4], [u32; 6]) {
    let lattice = Lattice::<D>::new([0.0; D], 1.0, [2; D], 3).unwrap();
    let (mut points, simplices) = lattice.simplices();
    let s = simplices[0];
    let mut m = [0u32; 6];
    for (e, &[i, j]) in edges::<D>().iter().enumerate() {
        points.push(midpoint(points[s[i] as usize], points[s[j] as usize]));
        m[e] = (points.len() - 1) as u32;
    }
    (points, s, m)
}

/// Losasso et al. 2006, figure 6, and Molino et al. 2003: red children of a BCC
/// tetrahedron are BCC tetrahedra of half the spacing, on the finer lattice.
#[test]
fn red_children_are_the_half_spacing_lattice() {
    let (points, s, m) = one_simplex::<3>();
    let children = red_children::<3>(&s, &m, &points);
    let positions: Vec<[f64; 3]> = points.iter().map(|p| p.map(|c| c as f64)).collect();
    let parent_volume = meltburn_mesh::simplex::signed_measure::<3>(&positions, &s);
    let mut total = 0.0;
    for c in &children {
        let v = meltburn_mesh::simplex::signed_measure::<3>(&positions, c);
        assert!((v - parent_volume / 8.0).abs() < 1e-9 * parent_volume);
        total += v;
        let angles = sorted(dihedral_angles::<3>(&positions, c));
        for (a, e) in angles.iter().zip([60.0, 60.0, 60.0, 60.0, 90.0, 90.0]) {
            assert!((a.to_degrees() - e).abs() < 1e-9, "{angles:?}");
        }
        // Each child joins two level-1 cube centres (or corners) with the two
        // corners of a level-1 face: its two long edges are axis aligned.
        let axis_aligned = edges::<3>()
            .iter()
            .filter(|&&[i, j]| {
                let (a, b) = (points[c[i] as usize], points[c[j] as usize]);
                (0..3).filter(|&d| a[d] != b[d]).count() == 1
            })
            .count();
        assert_eq!(axis_aligned, 2);
    }
    assert!((total - parent_volume).abs() < 1e-9);

    let (points, s, m) = one_simplex::<2>();
    let positions: Vec<[f64; 2]> = points.iter().map(|p| p.map(|c| c as f64)).collect();
    for c in &red_children::<2>(&s, &m, &points)[..4] {
        let angles = sorted(dihedral_angles::<2>(&positions, c));
        for (a, e) in angles.iter().zip([45.0, 45.0, 90.0]) {
            assert!((a.to_degrees() - e).abs() < 1e-9, "{angles:?}");
        }
        // The hypotenuse joins two corners of the half-spacing squares: it is
        // axis aligned.
        let long = (0..3)
            .max_by_key(|&k| {
                let (a, b) = (points[c[k] as usize], points[c[(k + 1) % 3] as usize]);
                (a[0] - b[0]).pow(2) + (a[1] - b[1]).pow(2)
            })
            .unwrap();
        let (a, b) = (points[c[long] as usize], points[c[(long + 1) % 3] as usize]);
        assert!(a[0] == b[0] || a[1] == b[1]);
    }
}

/// Every allowed green pattern of a BCC tetrahedron (one edge, two opposite
/// edges, the three edges of a face) and of a BCS triangle (one edge): the
/// extreme angles are the documented bounds.
#[test]
fn green_children_of_a_bcc_tetrahedron_stay_within_the_documented_range() {
    let (points, s, m) = one_simplex::<3>();
    let positions: Vec<[f64; 3]> = points.iter().map(|p| p.map(|c| c as f64)).collect();
    let mut patterns: Vec<Green> = (0..6).map(Green::Edge).collect();
    patterns.extend([(0, 5), (1, 4), (2, 3)].map(|(a, b)| Green::Opposite(a, b)));
    patterns.extend((0..4).map(Green::Face));
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for pattern in patterns {
        let mut out = Vec::new();
        green_children::<3>(&s, pattern, &points, &|e| m[e], &mut out);
        let volume: f64 = out
            .iter()
            .map(|c| meltburn_mesh::simplex::signed_measure::<3>(&positions, c))
            .sum();
        let parent = meltburn_mesh::simplex::signed_measure::<3>(&positions, &s);
        assert!((volume - parent).abs() < 1e-9, "{pattern:?}");
        for c in &out {
            for a in dihedral_angles::<3>(&positions, c) {
                lo = lo.min(a.to_degrees());
                hi = hi.max(a.to_degrees());
            }
        }
    }
    println!("green dihedral angles of BCC: {lo} .. {hi}");
    assert!((lo - GREEN_DIHEDRAL_RANGE_3D.0).abs() < 1e-6, "{lo}");
    assert!((hi - GREEN_DIHEDRAL_RANGE_3D.1).abs() < 1e-6, "{hi}");

    let (points, s, m) = one_simplex::<2>();
    let positions: Vec<[f64; 2]> = points.iter().map(|p| p.map(|c| c as f64)).collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for e in 0..3 {
        let mut out = Vec::new();
        green_children::<2>(&s, Green::Edge(e), &points, &|e| m[e], &mut out);
        for c in &out {
            for a in dihedral_angles::<2>(&positions, c) {
                lo = lo.min(a.to_degrees());
                hi = hi.max(a.to_degrees());
            }
        }
    }
    println!("green angles of BCS: {lo} .. {hi}");
    assert!((lo - GREEN_ANGLE_RANGE_2D.0).abs() < 1e-6, "{lo}");
    assert!((hi - GREEN_ANGLE_RANGE_2D.1).abs() < 1e-6, "{hi}");
}

fn check_quality<const D: usize>(mesh: &RedGreenMesh<D>) {
    check_conforming(mesh).unwrap();
    let (lo, hi) = angle_range(mesh);
    let (min, max) = if D == 3 {
        GREEN_DIHEDRAL_RANGE_3D
    } else {
        GREEN_ANGLE_RANGE_2D
    };
    assert!(lo >= min - 1e-9 && hi <= max + 1e-9, "angles {lo} .. {hi}");
}

/// Refinement toward a moving ball, then coarsening as it moves away: after
/// every step the mesh conforms (no T-junction, no gap, no overlap) and every
/// angle is within the documented bound.
fn refine_and_coarsen_any_sequence<const D: usize>() {
    let lattice = Lattice::<D>::new([0.0; D], 0.25, [4; D], if D == 3 { 3 } else { 5 }).unwrap();
    let mut mesh = RedGreenMesh::new(lattice, &sphere([0.3; D], 0.2));
    check_quality(&mesh);
    let mut max_level = 0;
    for step in 0..7 {
        let c = 0.3 + 0.07 * step as f64;
        let r = 0.2 - 0.02 * step as f64;
        let shape = sphere::<D>(std::array::from_fn(|a| c + 0.01 * a as f64), r);
        let band = [0.5, 1.5, 0.2, 1.0, 0.0, 2.0, 0.7][step];
        let before = mesh.elements().len();
        let remesh = mesh.adapt(&near_boundary::<D>(band), NewValues::Exact(&shape));
        // The values at the surviving vertices are the previous shape's; refresh
        // them so the next predicate sees the moving ball.
        for v in mesh.vertex_ids().collect::<Vec<_>>() {
            let x = mesh.position(v);
            mesh.phi_mut()[v as usize] = shape(x);
        }
        for &(v, [a, b]) in &remesh.born {
            assert!(mesh.is_vertex(a) && mesh.is_vertex(b));
            let expected = midpoint(mesh.lattice_point(a), mesh.lattice_point(b));
            assert!(!mesh.is_vertex(v) || mesh.lattice_point(v) == expected);
        }
        for v in &remesh.freed {
            assert!(!mesh.is_vertex(*v));
        }
        check_quality(&mesh);
        max_level = (0..mesh.elements().len())
            .map(|e| mesh.element_level(e))
            .max()
            .unwrap()
            .max(max_level);
        assert!(mesh.elements().len() != before || step == 0 || remesh.born.is_empty());
    }
    assert_eq!(max_level, mesh.lattice().max_level());
    // Coarsen everything: back to the lattice.
    let remesh = mesh.adapt(&|_| false, NewValues::Interpolated);
    assert!(remesh.born.is_empty());
    let (_, roots) = mesh.lattice().simplices();
    assert_eq!(mesh.elements().len(), roots.len());
    check_quality(&mesh);
}

#[test]
fn refinement_and_coarsening_keep_a_conforming_bcs_mesh() {
    refine_and_coarsen_any_sequence::<2>();
}

#[test]
fn refinement_and_coarsening_keep_a_conforming_bcc_mesh() {
    refine_and_coarsen_any_sequence::<3>();
}

/// Elements sharing an edge differ by at most one level; only one level of green.
#[test]
fn edge_neighbours_are_at_most_one_level_apart() {
    let lattice = Lattice::<3>::new([0.0; 3], 0.25, [4; 3], 3).unwrap();
    let shape = sphere([0.5; 3], 0.31);
    let mut mesh = RedGreenMesh::new(lattice, &shape);
    mesh.adapt(&near_boundary::<3>(0.5), NewValues::Exact(&shape));
    let mut level_at: HashMap<[u32; 2], Vec<u8>> = HashMap::new();
    for (e, s) in mesh.elements().iter().enumerate() {
        for &[i, j] in edges::<3>() {
            let key = [s[i].min(s[j]), s[i].max(s[j])];
            level_at.entry(key).or_default().push(mesh.element_level(e));
        }
    }
    for (edge, levels) in &level_at {
        let (lo, hi) = (levels.iter().min().unwrap(), levels.iter().max().unwrap());
        assert!(hi - lo <= 1, "levels {levels:?} meet at edge {edge:?}");
    }
    assert!((0..mesh.elements().len()).any(|e| mesh.element_is_green(e)));
    assert!((0..mesh.elements().len()).any(|e| mesh.element_level(e) == 3));
}

fn volume_error(levels: u8, shape: &(dyn Fn([f64; 3]) -> f64 + Sync), exact: f64) -> (f64, f64) {
    let lattice = Lattice::<3>::new([0.0; 3], 0.125, [8; 3], levels).unwrap();
    let mut mesh = RedGreenMesh::new(lattice, shape);
    mesh.adapt(&near_boundary::<3>(0.75), NewValues::Exact(shape));
    let h = 0.125 / f64::from(1u32 << levels);
    ((material_measure(&mesh) - exact).abs() / exact, h)
}

/// The embedded sphere's and torus's volumes converge to the analytic values at
/// second order in the finest spacing (piecewise linear interpolation of the
/// signed distance).
#[test]
fn sphere_and_torus_volumes_converge_at_second_order() {
    let r = 0.3;
    let ball = sphere([0.5; 3], r);
    let exact_ball = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (big, small) = (0.3, 0.1);
    let ring = torus(big, small);
    let exact_ring = 2.0 * std::f64::consts::PI.powi(2) * big * small * small;
    for (shape, exact, name) in [
        (
            &ball as &(dyn Fn([f64; 3]) -> f64 + Sync),
            exact_ball,
            "sphere",
        ),
        (&ring, exact_ring, "torus"),
    ] {
        let errors: Vec<(f64, f64)> = (1..=3).map(|l| volume_error(l, shape, exact)).collect();
        let order = (errors[1].0 / errors[2].0).log2();
        println!("{name}: relative volume errors {errors:?}, order {order:.2}");
        assert!(order > 1.7, "{name}: order {order}");
        assert!(errors[2].0 < 2.5e-3, "{name}: {errors:?}");
    }
}

/// The embedded surface of a torus is closed and oriented outward: every edge
/// bounds two triangles traversed in opposite directions, and the divergence
/// theorem gives the volume of the marched region. The second torus passes
/// exactly through lattice vertices (zero level set values there).
#[test]
fn the_embedded_surface_is_closed_and_oriented_outward() {
    for (major, minor) in [(0.25, 0.1), (0.25, 0.125)] {
        closed_and_oriented(major, minor);
    }
}

fn closed_and_oriented(major: f64, minor: f64) {
    let lattice = Lattice::<3>::new([0.0; 3], 0.125, [8; 3], 2).unwrap();
    let shape = torus(major, minor);
    let mut mesh = RedGreenMesh::new(lattice, &shape);
    mesh.adapt(&near_boundary::<3>(0.75), NewValues::Exact(&shape));
    let surface = extract(&mesh);
    let positions: Vec<[f64; 3]> = (0..mesh.vertex_capacity() as u32)
        .map(|v| mesh.position(v))
        .collect();
    let x = surface.positions(&positions);
    let mut directed: HashMap<[u32; 2], i32> = HashMap::new();
    let mut enclosed = 0.0;
    for f in &surface.faces {
        for k in 0..3 {
            *directed.entry([f[k], f[(k + 1) % 3]]).or_default() += 1;
        }
        let [a, b, c] = [x[f[0] as usize], x[f[1] as usize], x[f[2] as usize]];
        enclosed += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))
            / 6.0;
    }
    for (&[a, b], &n) in &directed {
        assert_eq!(n, 1, "edge {a}-{b} traversed {n} times one way");
        assert_eq!(directed.get(&[b, a]), Some(&1), "edge {a}-{b} has no twin");
    }
    let volume = material_measure(&mesh);
    assert!((enclosed - volume).abs() < 1e-9, "{enclosed} vs {volume}");
    // Each vertex is a barycentric combination of its element's nodes.
    for v in &surface.vertices {
        let element = mesh.elements()[v.element as usize];
        let w = v.weights::<3>(&element);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let p: [f64; 3] = std::array::from_fn(|d| {
            (0..4)
                .map(|k| w[k] * positions[element[k] as usize][d])
                .sum()
        });
        let q = v.position(&positions);
        assert!((0..3).all(|d| (p[d] - q[d]).abs() < 1e-12));
    }
}

/// 2D: the boundary of a disk is a closed counter-clockwise polygon.
#[test]
fn the_embedded_curve_is_closed_and_counter_clockwise() {
    let lattice = Lattice::<2>::new([0.0; 2], 0.125, [8; 2], 3).unwrap();
    let shape = sphere([0.5, 0.5], 0.3);
    let mut mesh = RedGreenMesh::new(lattice, &shape);
    mesh.adapt(&near_boundary::<2>(0.75), NewValues::Exact(&shape));
    let curve = extract(&mesh);
    let positions: Vec<[f64; 2]> = (0..mesh.vertex_capacity() as u32)
        .map(|v| mesh.position(v))
        .collect();
    let x = curve.positions(&positions);
    let mut next: HashMap<u32, u32> = HashMap::new();
    let mut area = 0.0;
    for &[a, b] in &curve.faces {
        assert!(next.insert(a, b).is_none(), "two segments leave vertex {a}");
        let (p, q) = (x[a as usize], x[b as usize]);
        area += 0.5 * (p[0] * q[1] - p[1] * q[0]);
    }
    let ends: std::collections::HashSet<u32> = next.values().copied().collect();
    assert_eq!(ends.len(), next.len());
    assert!((area - material_measure(&mesh)).abs() < 1e-12);
    let exact = std::f64::consts::PI * 0.09;
    assert!((area - exact).abs() / exact < 2e-3, "{area} vs {exact}");
}

#[test]
fn inside_measure_matches_the_linear_interpolant() {
    // A plane phi = x - 0.25 cuts the unit right tetrahedron.
    let c = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let phi = c.map(|x| x[0] - 0.25);
    let exact = (1.0 - 0.75f64.powi(3)) / 6.0;
    assert!((inside_measure::<3>(&c, &phi) - exact).abs() < 1e-15);
    // Two vertices inside (the origin and z): phi = x + y - 0.5 keeps
    // the integral over s = x + y < 1/2 of s (1 - s) ds = 1/12.
    let phi = c.map(|x| x[0] + x[1] - 0.5);
    assert!((inside_measure::<3>(&c, &phi) - 1.0 / 12.0).abs() < 1e-15);
    let flipped = phi.map(|p| -p);
    let total = inside_measure::<3>(&c, &phi) + inside_measure::<3>(&c, &flipped);
    assert!((total - 1.0 / 6.0).abs() < 1e-15);
    // 2D: one vertex inside, phi = x - 0.5 on the unit right triangle.
    let t = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
    let phi = t.map(|x| 0.5 - x[0] - x[1]).map(|p| -p);
    assert!((inside_measure::<2>(&t, &phi) - 0.125).abs() < 1e-15);
}

/// Two separate balls are two pieces; one ball is one.
#[test]
fn separate_pieces_are_reported() {
    let lattice = Lattice::<3>::new([0.0; 3], 0.125, [8; 3], 2).unwrap();
    let a = sphere([0.3; 3], 0.15);
    let b = sphere([0.7; 3], 0.15);
    let two = move |x: [f64; 3]| a(x).min(b(x));
    let mut mesh = RedGreenMesh::new(lattice, &two);
    mesh.adapt(&near_boundary::<3>(0.5), NewValues::Exact(&two));
    assert_eq!(connected_components(&mesh).1, 2);
    let one = sphere([0.5; 3], 0.3);
    let lattice = Lattice::<3>::new([0.0; 3], 0.125, [8; 3], 1).unwrap();
    let mesh = RedGreenMesh::new(lattice, &one);
    assert_eq!(connected_components(&mesh).1, 1);
}

/// Point location descends from the lattice through the red hierarchy to the
/// element holding the point, whose barycentric weights reproduce it.
#[test]
fn points_are_located_in_the_element_that_holds_them() {
    fn check<const D: usize>() {
        let lattice = Lattice::<D>::new([0.0; D], 0.25, [4; D], 3).unwrap();
        let shape = sphere([0.45; D], 0.3);
        let mut mesh = RedGreenMesh::new(lattice, &shape);
        mesh.adapt(&near_boundary::<D>(0.5), NewValues::Exact(&shape));
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let x: [f64; D] = std::array::from_fn(|_| 0.15 + 0.7 * next());
            let (e, w) = mesh.locate(x).unwrap();
            let s = mesh.elements()[e as usize];
            assert!(w[..=D].iter().all(|&w| w > -1e-9), "{w:?}");
            let back: [f64; D] = std::array::from_fn(|a| {
                (0..=D).map(|k| w[k] * mesh.position(s[k])[a]).sum::<f64>()
            });
            assert!((0..D).all(|a| (back[a] - x[a]).abs() < 1e-12));
        }
        assert!(mesh.locate([-0.1; D]).is_none());
    }
    check::<2>();
    check::<3>();
}
