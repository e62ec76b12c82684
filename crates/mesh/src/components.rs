//! Connected pieces of the material: elements holding material that share a
//! facet belong to the same piece.

use crate::RedGreenMesh;
use crate::boundary::is_material;
use crate::simplex::{NONE, facets};
use rustc_hash::FxHashMap;

/// The piece of each element (`NONE` for elements without material) and the
/// number of pieces; pieces are numbered in order of their first element.
pub fn connected_components<const D: usize>(mesh: &RedGreenMesh<D>) -> (Vec<u32>, usize) {
    let elements = mesh.elements();
    let phi = mesh.phi();
    let mut parent: Vec<u32> = (0..elements.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    let mut first_on: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for (e, s) in elements.iter().enumerate() {
        if !is_material::<D>(phi, s) {
            continue;
        }
        for facet in facets::<D>() {
            let mut key = [
                s[facet[0]],
                s[facet[1]],
                if D == 3 { s[facet[2]] } else { NONE },
            ];
            key.sort_unstable();
            match first_on.get(&key) {
                Some(&other) => {
                    let (a, b) = (root(&mut parent, e as u32), root(&mut parent, other));
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
                None => {
                    first_on.insert(key, e as u32);
                }
            }
        }
    }
    let mut label = vec![NONE; elements.len()];
    let mut names: FxHashMap<u32, u32> = FxHashMap::default();
    for (e, s) in elements.iter().enumerate() {
        if !is_material::<D>(phi, s) {
            continue;
        }
        let r = root(&mut parent, e as u32);
        let next = names.len() as u32;
        label[e] = *names.entry(r).or_insert(next);
    }
    let count = names.len();
    (label, count)
}
