//! The material-space tree and the level set equations on it.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use meltburn_levelset::material::{
    MaterialBody, MaterialTree, Resolution, Seeding, extrapolate, reinitialize,
};
use meltburn_levelset::shapes::{SignedDistance, Sphere, Torus};
use meltburn_mesh::boundary::{extract, material_measure};
use meltburn_mesh::quality::check_conforming;
use meltburn_mesh::simplex::NONE;
use meltburn_mesh::{Lattice, NewValues, RedGreenMesh, near_boundary};
use std::collections::HashMap;

fn refined_ball<const D: usize>(levels: u8) -> RedGreenMesh<D> {
    let lattice = Lattice::<D>::new([0.0; D], 0.125, [8; D], levels).unwrap();
    let ball = Sphere::new([0.5; D], 0.3).unwrap();
    let phi = |x: [f64; D]| ball.signed_distance(x);
    let mut mesh = RedGreenMesh::new(lattice, &phi);
    mesh.adapt(&near_boundary::<D>(0.75), NewValues::Exact(&phi));
    mesh
}

/// Losasso et al. 2006, section III: every mesh vertex is a tree node, so data
/// moves between mesh and tree by copying, with no error at all.
fn every_vertex_is_a_tree_node<const D: usize>() {
    let mesh = refined_ball::<D>(3);
    let tree = MaterialTree::new(&mesh);
    for v in mesh.vertex_ids() {
        let node = tree.node_at(mesh.lattice_point(v)).unwrap();
        assert_eq!(tree.mesh_vertex(node as usize), v);
    }
    let values = tree.from_mesh(mesh.phi());
    let mut back = vec![f64::NAN; mesh.vertex_capacity()];
    tree.to_mesh(&values, &mut back);
    for v in mesh.vertex_ids() {
        assert_eq!(back[v as usize].to_bits(), mesh.phi()[v as usize].to_bits());
    }
    // The tree is as fine as the mesh and no finer than one level below it.
    let finest = mesh.lattice().spacing_at(mesh.lattice().max_level());
    assert!((tree.finest_spacing() - finest / 2.0).abs() < 1e-15);
    assert!(tree.node_count() > mesh.vertex_ids().count());
}

#[test]
fn every_quadtree_node_matches_a_bcs_vertex() {
    every_vertex_is_a_tree_node::<2>();
}

#[test]
fn every_octree_node_matches_a_bcc_vertex() {
    every_vertex_is_a_tree_node::<3>();
}

/// Tree nodes that are not mesh vertices interpolate inside an element: exact
/// for a linear field; the few beyond the mesh (outer BCC faces) are
/// extrapolated.
#[test]
fn tree_nodes_inside_elements_interpolate_linear_fields_exactly() {
    let mut mesh = refined_ball::<3>(2);
    let linear = |x: [f64; 3]| 0.3 * x[0] - 1.1 * x[1] + 2.0 * x[2] + 0.25;
    for v in mesh.vertex_ids().collect::<Vec<_>>() {
        let x = mesh.position(v);
        mesh.phi_mut()[v as usize] = linear(x);
    }
    let tree = MaterialTree::new(&mesh);
    let values = tree.from_mesh(mesh.phi());
    let mut extrapolated = 0;
    for i in 0..tree.node_count() {
        let exact = linear(tree.node_position(i));
        let located = tree.mesh_vertex(i) != NONE || mesh.locate(tree.node_position(i)).is_some();
        if located {
            assert!((values[i] - exact).abs() < 1e-12, "node {i}");
        } else {
            extrapolated += 1;
            assert!((values[i] - exact).abs() < 0.5, "node {i}");
        }
    }
    assert!(extrapolated > 0);
    // Sampling anywhere inside follows the same linear field.
    for x in [[0.31, 0.52, 0.47], [0.5, 0.5, 0.5], [0.77, 0.2, 0.61]] {
        assert!((tree.sample(&values, x) - linear(x)).abs() < 1e-12);
    }
}

fn equivalent_radius(body: &MaterialBody<3>) -> f64 {
    (material_measure(body.mesh()) * 3.0 / (4.0 * std::f64::consts::PI)).cbrt()
}

/// Erosion at constant normal speed v shrinks a ball of radius R to R - v t
/// (the exact solution of phi_t = v |grad phi| for a signed distance), within a
/// fraction of the finest cell, with the mesh refined toward the moving
/// boundary and still conforming.
#[test]
fn a_sphere_eroded_at_constant_speed_shrinks_to_r_minus_vt() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 3,
        band: 0.75,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    let h = 0.125 / 8.0;
    let r0 = equivalent_radius(&body);
    assert!((r0 - 0.3).abs() < 0.05 * h, "{r0}");
    let (v, dt) = (0.1, 0.05);
    for step in 1..=20 {
        body.erode(&|_| v, dt);
        let t = step as f64 * dt;
        if step % 5 == 0 {
            let r = equivalent_radius(&body);
            let error = (r - (0.3 - v * t)).abs();
            println!(
                "t = {t:.2}: radius {r:.5}, exact {:.5}, error {:.3} h",
                0.3 - v * t,
                error / h
            );
            assert!(
                error < 0.25 * h,
                "t = {t}: radius {r}, error {} cells",
                error / h
            );
            check_conforming(body.mesh()).unwrap();
        }
    }
    // The surface vertices sit on the shrunken sphere.
    let positions: Vec<[f64; 3]> = (0..body.mesh().vertex_capacity() as u32)
        .map(|v| body.mesh().position(v))
        .collect();
    let surface = extract(body.mesh());
    for x in surface.positions(&positions) {
        let r = ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2) + (x[2] - 0.5).powi(2)).sqrt();
        assert!((r - 0.2).abs() < 0.35 * h, "surface vertex at radius {r}");
    }
}

/// The mesh follows the receding surface (Losasso et al. 2006, section V;
/// the original code refined where -3 v_max dt <= phi <= 0): after every
/// erosion each element holding material within 3 v dt inside the surface
/// is of the finest level, and where the surface has gone the finest
/// elements have gone too (coarsened back). Refinement is decided on the
/// red elements' corners, so a green element the closure makes may hold a
/// sliver of material at a vertex it brought (measured: at most 0.04 of a
/// finest cell deep) until the next erosion refines its parent: the band
/// counts elements holding material a tenth of a finest cell deep.
#[test]
fn refinement_tracks_the_receding_surface() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let levels = 2;
    let resolution = Resolution {
        spacing: 0.125,
        levels,
        band: 1.5,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    let (v, dt) = (0.1, 0.05);
    let finest_where = |body: &MaterialBody<3>, keep: &dyn Fn(f64, f64) -> bool| {
        let mesh = body.mesh();
        let phi = mesh.phi();
        mesh.elements()
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                let values = s.map(|v| phi[v as usize]);
                let low = values.iter().copied().fold(f64::INFINITY, f64::min);
                let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                keep(low, high)
            })
            .map(|(e, _)| mesh.element_level(e) == levels)
            .collect::<Vec<bool>>()
    };
    let started_outside = finest_where(&body, &|low, _| low > -0.02);
    assert!(started_outside.iter().any(|&f| f));
    for _ in 0..30 {
        body.erode(&|_| v, dt);
        let sliver = -0.1 * 0.125 / 4.0;
        let band = finest_where(&body, &|low, high| low < sliver && high >= -3.0 * v * dt);
        let coarse = band.iter().filter(|&&f| !f).count();
        assert!(
            !band.is_empty() && coarse == 0,
            "{coarse} of {} coarse",
            band.len()
        );
    }
    // The surface has moved 0.15 m in: the finest elements that were there
    // (|phi| < 0.02 then, phi > 0.1 now) are gone.
    let left_behind = finest_where(&body, &|low, _| low > 0.1);
    assert!(!left_behind.is_empty() && left_behind.iter().all(|&f| !f));
}

/// A torus erodes too; its level set stays a distance function.
#[test]
fn reinitialisation_on_the_tree_restores_a_distance_keeping_the_boundary() {
    let torus = Torus::new([0.5; 3], 0.25, 0.1, 1).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 3,
        band: 1.0,
    };
    let body = MaterialBody::from_shape(&torus, resolution).unwrap();
    let tree = body.tree();
    let exact: Vec<f64> = (0..tree.node_count())
        .map(|i| torus.signed_distance(tree.node_position(i)))
        .collect();
    // Distort: same zero set, gradient between 0.5 and 1.5.
    let mut phi: Vec<f64> = (0..tree.node_count())
        .map(|i| exact[i] * (1.0 + 0.5 * (7.0 * tree.node_position(i)[0]).sin()))
        .collect();
    reinitialize(tree, &mut phi, 4);
    let h = tree.finest_spacing();
    let mut worst: f64 = 0.0;
    for i in 0..tree.node_count() {
        if exact[i].abs() < 2.0 * h && tree.spacing(i) <= h * 1.001 {
            worst = worst.max((phi[i] - exact[i]).abs());
            assert_eq!(phi[i] < 0.0, exact[i] < 0.0, "node {i} changed side");
        }
    }
    println!("worst error near the torus: {:.3} h", worst / h);
    assert!(worst < 0.5 * h, "{}", worst / h);
}

/// Extrapolation carries a value constant along the normals: cos(polar angle)
/// of a ball, from inside to a band outside.
#[test]
fn extrapolation_on_the_tree_is_constant_along_normals() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 3,
        band: 1.5,
    };
    let body = MaterialBody::from_shape(&ball, resolution).unwrap();
    let tree = body.tree();
    let phi = body.tree_phi();
    let along = |x: [f64; 3]| {
        let d = [x[0] - 0.5, x[1] - 0.5, x[2] - 0.5];
        d[2] / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-12)
    };
    let mut known: Vec<bool> = phi.iter().map(|&p| p < 0.0).collect();
    let mut values: Vec<f64> = (0..tree.node_count())
        .map(|i| {
            if known[i] {
                along(tree.node_position(i))
            } else {
                0.0
            }
        })
        .collect();
    extrapolate(tree, phi, &mut values, &mut known);
    let h = tree.finest_spacing();
    let mut worst: f64 = 0.0;
    for i in 0..tree.node_count() {
        if phi[i] > 0.0 && phi[i] < 3.0 * h && tree.spacing(i) <= 1.001 * h {
            assert!(known[i]);
            worst = worst.max((values[i] - along(tree.node_position(i))).abs());
        }
    }
    // First-order upwinding carries the value from up to a cell off the exact
    // normal: an error of about |grad_tangential q| h per cell travelled.
    println!("worst extrapolation error: {worst:.4}");
    assert!(worst < 0.2, "{worst}");
}

fn seeding(seed: u64) -> Seeding {
    Seeding {
        per_cell: 8.0,
        fluid_dx: 1.0 / 32.0,
        depth: 3.0 / 32.0,
        seed,
    }
}

/// Seeding follows the particle level set's distribution (radii uniform in
/// [0.1, 0.5] dx; Enright et al. 2002) in a band inside the boundary, at the
/// requested density, embedded exactly, and reproducibly.
#[test]
fn particles_are_seeded_in_a_band_inside_the_boundary_reproducibly() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 2,
        band: 1.0,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    body.seed_particles(seeding(7)).unwrap();
    let first = body.particles().clone();
    body.seed_particles(seeding(7)).unwrap();
    assert_eq!(&first, body.particles());
    body.seed_particles(seeding(8)).unwrap();
    assert_ne!(&first, body.particles());
    let p = &first;
    let dx = 1.0 / 32.0;
    for i in 0..p.len() {
        let x = p.positions[i];
        let d = ball.signed_distance(x);
        // The band is judged on the interpolated level set.
        assert!(
            d < 0.1 * dx && d > -3.0 * dx - 0.1 * dx,
            "particle at distance {d}"
        );
        assert!(p.radii[i] >= 0.1 * dx && p.radii[i] <= 0.5 * dx);
        let back: [f64; 3] = std::array::from_fn(|a| {
            (0..4)
                .map(|k| p.weights[i][k] * body.mesh().position(p.vertices[i][k])[a])
                .sum::<f64>()
        });
        assert!((0..3).all(|a| (back[a] - x[a]).abs() < 1e-12));
    }
    let shell = 4.0 / 3.0 * std::f64::consts::PI * (0.3f64.powi(3) - (0.3 - 3.0 * dx).powi(3));
    let expected = 8.0 * shell / dx.powi(3);
    let count = p.len() as f64;
    println!("{count} particles, expected {expected:.0}");
    assert!((count - expected).abs() < 0.05 * expected);
    let mean_radius = p.radii.iter().sum::<f64>() / count;
    assert!((mean_radius - 0.3 * dx).abs() < 0.01 * dx);
}

/// A particle at depth d with radius r is released in the step during which
/// the boundary, eroding at speed v, reaches phi = r there: the level set
/// interpolated at the particle exceeds its radius at release and did not the
/// step before (exact bookkeeping), and the release time is (d + r) / v within
/// the step and the discretisation error of the erosion.
#[test]
fn particles_are_released_when_the_boundary_passes_them_by_their_radius() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 2,
        band: 1.5,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    body.seed_particles(seeding(3)).unwrap();
    let initial = body.particles().clone();
    assert!(initial.len() > 1000);
    let (v, dt) = (0.05, 0.05);
    let key = |x: [f64; 3]| x.map(f64::to_bits);
    let mut last_phi: HashMap<[u64; 3], f64> = (0..initial.len())
        .map(|i| (key(initial.positions[i]), initial.phi(body.mesh().phi(), i)))
        .collect();
    let mut released_at: HashMap<[u64; 3], f64> = HashMap::new();
    let steps = 24;
    for step in 1..=steps {
        let erosion = body.erode(&|_| v, dt);
        let released = &erosion.released;
        for i in 0..released.len() {
            let x = released.positions[i];
            let phi = released.phi(body.mesh().phi(), i);
            assert!(
                phi > released.radii[i],
                "released with phi {phi} below its radius"
            );
            let before = last_phi[&key(x)];
            assert!(
                before <= released.radii[i] + 1e-3 / 32.0,
                "released a step late"
            );
            released_at.insert(key(x), step as f64 * dt);
        }
        let kept = body.particles();
        for i in 0..kept.len() {
            last_phi.insert(key(kept.positions[i]), kept.phi(body.mesh().phi(), i));
        }
    }
    let dx = 1.0 / 32.0;
    let tolerance = 0.15 * dx;
    let mut checked = 0;
    for i in 0..initial.len() {
        let x = initial.positions[i];
        let (d, r) = (-ball.signed_distance(x), initial.radii[i]);
        let exact = (d + r) / v;
        match released_at.get(&key(x)) {
            Some(&t) => {
                assert!(v * t - d > r - tolerance, "released early: {t} vs {exact}");
                assert!(
                    v * (t - dt) - d <= r + tolerance,
                    "released late: {t} vs {exact}"
                );
                checked += 1;
            }
            None => assert!(
                v * steps as f64 * dt - d <= r + tolerance,
                "never released, due at {exact}"
            ),
        }
    }
    println!("{checked} of {} particles released on time", initial.len());
    assert!(checked > initial.len() / 2);
}

/// A shell outline (2D) with a prescore: the prescore is exact at every vertex
/// and the mesh is refined along its zero isocontour too.
#[test]
fn a_shell_outline_carries_its_prescore_level_set() {
    use meltburn_levelset::shapes::{Cuboid, Polygon};
    use std::sync::Arc;
    let outline = Polygon::new(vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 0.6],
        [0.5, 1.0],
        [0.0, 0.6],
    ])
    .unwrap();
    let strip: Arc<dyn SignedDistance<2>> =
        Arc::new(Cuboid::new([0.3, -1.0], [0.45, 2.0]).unwrap());
    let resolution = Resolution {
        spacing: 0.1,
        levels: 3,
        band: 0.75,
    };
    let body = MaterialBody::from_shape_with_prescore(&outline, resolution, strip.clone()).unwrap();
    let mesh = body.mesh();
    let prescore = body.prescore().unwrap();
    let finest = mesh.lattice().max_level();
    let mut fine_on_strip = 0;
    for v in mesh.vertex_ids() {
        assert_eq!(
            prescore[v as usize],
            strip.signed_distance(mesh.position(v))
        );
    }
    for (e, s) in mesh.elements().iter().enumerate() {
        let x = mesh.position(s[0]);
        if (x[0] - 0.3).abs() < 0.005 && x[1] > 0.2 && x[1] < 0.5 {
            assert_eq!(
                mesh.element_level(e),
                finest,
                "coarse element on the prescore edge"
            );
            fine_on_strip += 1;
        }
    }
    assert!(fine_on_strip > 0);
    let area = material_measure(mesh);
    assert!((area - 0.8).abs() < 1e-9, "{area}");
}

/// Without adaptivity (no refinement levels) the same algorithms run on the
/// unrefined lattice: the tree is the lattice's cubes split once (their centres
/// are vertices), and erosion still shrinks a ball to R - v t.
#[test]
fn erosion_runs_on_the_unrefined_lattice_too() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 1.0 / 32.0,
        levels: 0,
        band: 1.0,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    let (_, roots) = body.mesh().lattice().simplices();
    assert_eq!(body.mesh().elements().len(), roots.len());
    assert!((body.tree().finest_spacing() - 1.0 / 64.0).abs() < 1e-15);
    let h = 1.0 / 32.0;
    for _ in 0..10 {
        body.erode(&|_| 0.1, 0.1);
    }
    let r = equivalent_radius(&body);
    println!(
        "unrefined lattice: radius {r:.5}, exact 0.2, error {:.3} h",
        (r - 0.2).abs() / h
    );
    assert!((r - 0.2).abs() < 0.1 * h, "{r}");
    assert_eq!(body.mesh().elements().len(), roots.len());
}

/// Eroding far longer than the material is deep removes it all, in the
/// substeps that crossing its depth needs, not in those of the whole `dt`
/// (a ball of radius 0.3 at 100 m/s for 1 s would otherwise take 4800).
#[test]
fn eroding_past_the_deepest_material_removes_it_in_bounded_substeps() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 1,
        band: 0.75,
    };
    let body = MaterialBody::from_shape(&ball, resolution).unwrap();
    let mut phi = body.tree_phi().to_vec();
    let speeds = vec![100.0; body.tree().node_count()];
    let steps = meltburn_levelset::material::erode(body.tree(), &mut phi, &speeds, 1.0);
    assert!(phi.iter().all(|&p| p > 0.0), "material is left");
    assert!(steps <= 50, "{steps} substeps");
}

/// A body restored from a snapshot taken mid-erosion goes on eroding, remeshing
/// and releasing particles exactly as the body it was taken from.
#[test]
fn a_restored_body_erodes_exactly_as_the_original() {
    let ball = Sphere::new([0.5; 3], 0.3).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 2,
        band: 0.75,
    };
    let mut body = MaterialBody::from_shape(&ball, resolution).unwrap();
    body.seed_particles(seeding(3)).unwrap();
    for _ in 0..3 {
        body.erode(&|_| 0.1, 0.05);
    }
    let snapshot = body.snapshot();
    let mut restored = MaterialBody::from_shape(&ball, resolution).unwrap();
    restored.restore(&snapshot).unwrap();
    assert_eq!(restored.snapshot(), snapshot);
    for _ in 0..3 {
        let a = body.erode(&|_| 0.1, 0.05);
        let b = restored.erode(&|_| 0.1, 0.05);
        assert_eq!(a.remesh, b.remesh);
        assert_eq!(a.released, b.released);
    }
    assert_eq!(restored.snapshot(), body.snapshot());
    // Another body's snapshot, or a damaged one, is refused.
    let other = Sphere::new([0.5; 3], 0.2).unwrap();
    let mut smaller = MaterialBody::from_shape(&other, resolution).unwrap();
    assert!(smaller.restore(&snapshot).is_err());
    assert!(restored.restore(&snapshot[..snapshot.len() - 8]).is_err());
}

/// A torus eroded at constant speed v keeps the exact volume
/// V(t) = 2 pi^2 R (r0 - v t)^2 (the tube shrinks, its centre circle stays)
/// within 2% until its tube is 4.5 of the finest cells thin (Losasso et al.
/// 2006, Figure 7 melts a torus at a constant rate). Thinner, the error
/// grows: -2.1% at 4.2 cells across, -4.9% at 3.2.
#[test]
fn a_torus_eroded_at_constant_speed_keeps_the_exact_volume() {
    let (big, r0) = (0.25, 0.1);
    let torus = Torus::new([0.5; 3], big, r0, 1).unwrap();
    let resolution = Resolution {
        spacing: 0.125,
        levels: 3,
        band: 1.0,
    };
    let mut body = MaterialBody::from_shape(&torus, resolution).unwrap();
    let h = 0.125 / 8.0;
    // Steps of 0.16 finest cells, as melting takes them (`meltburn-sim`'s
    // melting waits for the surface to move 0.15 cells). Measured here at
    // the end: in steps of 0.016 cells the volume was 4% too large (each
    // reinitialisation moves the surface out by a sliver), in steps of 0.32
    // and 0.64 cells 2.7% and 3.1% too small at 6.4 cells across.
    let (v, dt) = (0.1, 0.025);
    let exact = |t: f64| 2.0 * std::f64::consts::PI.powi(2) * big * (r0 - v * t).powi(2);
    let mut worst: f64 = 0.0;
    for step in 1.. {
        let t = step as f64 * dt;
        if 2.0 * (r0 - v * t) < 4.5 * h {
            break;
        }
        body.erode(&|_| v, dt);
        let error = material_measure(body.mesh()) / exact(t) - 1.0;
        println!(
            "t = {t:.3}: tube {:.2} cells across, volume error {error:+.4}",
            2.0 * (r0 - v * t) / h
        );
        worst = worst.max(error.abs());
    }
    assert!(worst < 0.02, "worst volume error {worst}");
}
