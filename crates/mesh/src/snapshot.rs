//! A red-green mesh written out as bytes and read back exactly, vertex ids and
//! free lists included, so that a run resumed from a checkpoint refines,
//! coarsens and numbers its vertices as the run it continues would have.
//!
//! The bytes are a sequence of little-endian 64-bit words: a tag, the lattice
//! (so that a snapshot is not read into another body's lattice), then each of
//! the mesh's arrays as its length and its entries. Reading checks every
//! length and every vertex or simplex id it finds against what it refers to;
//! the root octahedra's numbering is recomputed from the lattice.

use crate::red_green::{Red, RedGreenMesh};
use crate::simplex::NONE;
use crate::{Lattice, MeshError};

/// The first word of a snapshot: "RGMESH" and a format version.
const TAG: u64 = u64::from_le_bytes(*b"RGMESH\x00\x01");

/// Writes little-endian 64-bit words.
#[derive(Debug, Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    /// One word.
    pub fn word(&mut self, w: u64) {
        self.0.extend_from_slice(&w.to_le_bytes());
    }

    /// Raw bytes: their length, then the bytes, padded to whole words.
    pub fn bytes(&mut self, bytes: &[u8]) {
        self.word(bytes.len() as u64);
        self.0.extend_from_slice(bytes);
        self.0.resize(self.0.len().next_multiple_of(8), 0);
    }

    /// A list: its length, then `each` of its items.
    pub fn list<T>(&mut self, items: &[T], mut each: impl FnMut(&mut Self, &T)) {
        self.word(items.len() as u64);
        for item in items {
            each(self, item);
        }
    }
}

/// Reads what a [`Writer`] wrote, refusing to read past the end.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

/// The error of a snapshot that cannot be read, saying what was wrong.
pub fn corrupt(what: &str) -> MeshError {
    MeshError::Snapshot(what.to_string())
}

impl<'a> Reader<'a> {
    /// Reads `bytes` from their start.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// Whether every byte has been read.
    pub fn at_end(&self) -> bool {
        self.at == self.bytes.len()
    }

    /// The next word.
    pub fn word(&mut self) -> Result<u64, MeshError> {
        let end = self.at + 8;
        let chunk = self
            .bytes
            .get(self.at..end)
            .ok_or_else(|| corrupt("it ends early"))?;
        self.at = end;
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        Ok(u64::from_le_bytes(word))
    }

    /// Bytes a [`Writer::bytes`] wrote.
    pub fn bytes(&mut self) -> Result<&'a [u8], MeshError> {
        let n = self.word()?;
        let left = (self.bytes.len() - self.at) as u64;
        if n > left {
            return Err(corrupt("a length is larger than the snapshot"));
        }
        let start = self.at;
        let n = n as usize;
        self.at += n.next_multiple_of(8).min(left as usize);
        Ok(&self.bytes[start..start + n])
    }

    /// The next word, which must be below `below` (else `what` is corrupt).
    pub fn small(&mut self, below: u64, what: &str) -> Result<u64, MeshError> {
        let w = self.word()?;
        if w < below { Ok(w) } else { Err(corrupt(what)) }
    }

    /// An id below `count`, or the "none" id.
    pub fn id(&mut self, count: usize, what: &str) -> Result<u32, MeshError> {
        let w = self.word()?;
        if w == u64::from(NONE) || w < count as u64 {
            Ok(w as u32)
        } else {
            Err(corrupt(what))
        }
    }

    /// A list: its length, then `each` item.
    pub fn list<T>(
        &mut self,
        mut each: impl FnMut(&mut Self) -> Result<T, MeshError>,
    ) -> Result<Vec<T>, MeshError> {
        let n = self.word()?;
        // Every entry takes at least one word: a length beyond the bytes left
        // is corrupt, not a reason to allocate.
        if n > ((self.bytes.len() - self.at) / 8) as u64 {
            return Err(corrupt("a length is larger than the snapshot"));
        }
        (0..n).map(|_| each(self)).collect()
    }
}

impl<const D: usize> RedGreenMesh<D> {
    /// The mesh as bytes, for [`RedGreenMesh::from_snapshot`].
    pub fn snapshot(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.word(TAG);
        w.word(D as u64);
        let lattice = &self.lattice;
        for a in 0..D {
            w.word(lattice.origin()[a].to_bits());
            w.word(lattice.cells()[a] as u64);
        }
        w.word(lattice.spacing().to_bits());
        w.word(u64::from(lattice.max_level()));
        w.list(&self.points, |w, p| {
            p.iter().for_each(|&c| w.word(c as u64))
        });
        w.list(&self.phi, |w, v| w.word(v.to_bits()));
        w.list(&self.alive, |w, &b| w.word(u64::from(b)));
        w.list(&self.red_uses, |w, &n| w.word(u64::from(n)));
        w.list(&self.green, |w, &b| w.word(u64::from(b)));
        w.list(&self.free_vertices, |w, &v| w.word(u64::from(v)));
        w.list(&self.red, |w, r| {
            r.vertices.iter().for_each(|&v| w.word(u64::from(v)));
            w.word(u64::from(r.level));
            w.word(u64::from(r.children));
        });
        w.list(&self.free_blocks, |w, &b| w.word(u64::from(b)));
        w.list(&self.elements, |w, e| {
            e.iter().for_each(|&v| w.word(u64::from(v)))
        });
        w.list(&self.element_red, |w, &t| w.word(u64::from(t)));
        w.list(&self.red_elements, |w, &(first, n)| {
            w.word(u64::from(first));
            w.word(u64::from(n));
        });
        let mut index: Vec<([i64; D], u32)> = self.index.iter().map(|(&p, &v)| (p, v)).collect();
        index.sort_unstable_by_key(|&(_, v)| v);
        w.list(&index, |w, (p, v)| {
            p.iter().for_each(|&c| w.word(c as u64));
            w.word(u64::from(*v));
        });
        w.0
    }

    /// The mesh a [`RedGreenMesh::snapshot`] of a mesh over `lattice` wrote.
    /// Refuses bytes of another lattice or dimension, and bytes whose lengths
    /// or ids do not fit together.
    pub fn from_snapshot(lattice: Lattice<D>, bytes: &[u8]) -> Result<Self, MeshError> {
        let mut r = Reader::new(bytes);
        if r.word()? != TAG {
            return Err(corrupt("it is not a mesh snapshot of this version"));
        }
        if r.word()? != D as u64 {
            return Err(corrupt("it is of another dimension"));
        }
        let mut same = true;
        for a in 0..D {
            same &= r.word()? == lattice.origin()[a].to_bits();
            same &= r.word()? == lattice.cells()[a] as u64;
        }
        same &= r.word()? == lattice.spacing().to_bits();
        same &= r.word()? == u64::from(lattice.max_level());
        if !same {
            return Err(corrupt(
                "it is of another lattice (another shape or spacing)",
            ));
        }
        let point = |r: &mut Reader| -> Result<[i64; D], MeshError> {
            let mut p = [0i64; D];
            for c in &mut p {
                *c = r.word()? as i64;
            }
            Ok(p)
        };
        let flag = |r: &mut Reader| Ok(r.small(2, "a flag is neither 0 nor 1")? == 1);
        let points = r.list(point)?;
        let n = points.len();
        let phi = r.list(|r| Ok(f64::from_bits(r.word()?)))?;
        let alive = r.list(flag)?;
        let red_uses = r.list(|r| Ok(r.small(u64::from(u32::MAX), "a use count")? as u32))?;
        let green = r.list(flag)?;
        let free_vertices = r.list(|r| r.id(n, "a free vertex id"))?;
        let red_raw = r.list(|r| {
            let mut vertices = [0u32; 4];
            for v in &mut vertices {
                *v = r.id(n, "a red simplex's vertex")?;
            }
            let level = r.small(u64::from(lattice.max_level()) + 1, "a level")? as u8;
            let children = r.word()?;
            Ok((vertices, level, children))
        })?;
        let reds = red_raw.len();
        let red: Vec<Red> = red_raw
            .into_iter()
            .map(|(vertices, level, children)| {
                if children == u64::from(NONE) || children < reds as u64 {
                    Ok(Red {
                        vertices,
                        level,
                        children: children as u32,
                    })
                } else {
                    Err(corrupt("a red simplex's children"))
                }
            })
            .collect::<Result<_, _>>()?;
        let free_blocks = r.list(|r| r.id(reds, "a free block"))?;
        let elements = r.list(|r| {
            let mut e = [0u32; 4];
            for v in &mut e {
                *v = r.id(n, "an element's vertex")?;
            }
            Ok(e)
        })?;
        let element_red = r.list(|r| r.id(reds, "an element's red simplex"))?;
        let red_elements = r.list(|r| {
            let first = r.id(elements.len() + 1, "a red simplex's first element")?;
            let count = r.small(256, "a red simplex's element count")? as u8;
            Ok((first, count))
        })?;
        let index = r.list(|r| Ok((point(r)?, r.id(n, "an indexed vertex")?)))?;
        if !r.at_end() {
            return Err(corrupt("it runs on past its end"));
        }
        let lengths_agree = phi.len() == n
            && alive.len() == n
            && red_uses.len() == n
            && green.len() == n
            && element_red.len() == elements.len()
            && red_elements.len() == reds;
        let ids_in_use = elements
            .iter()
            .chain(red.iter().filter(|t| t.is_alive()).map(|t| &t.vertices))
            .all(|e| e[..=D].iter().all(|&v| v != NONE))
            && element_red.iter().all(|&t| t != NONE);
        if !(lengths_agree && ids_in_use) {
            return Err(corrupt("its arrays do not fit together"));
        }
        let mut mesh = Self {
            lattice,
            points,
            index: index.into_iter().collect(),
            phi,
            alive,
            red_uses,
            green,
            free_vertices,
            red,
            free_blocks,
            octahedra: Vec::new(),
            elements,
            element_red,
            red_elements,
        };
        mesh.index_roots();
        Ok(mesh)
    }
}

#[cfg(test)]
mod tests {
    use crate::{Lattice, NewValues, RedGreenMesh, inside_boundary};

    fn eroded_ball() -> RedGreenMesh<3> {
        let lattice = Lattice::new([-1.2; 3], 0.4, [6; 3], 2).expect("lattice");
        let ball = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() - 0.9;
        let mut mesh = RedGreenMesh::new(lattice, &ball);
        mesh.adapt(&inside_boundary::<3>(1.0), NewValues::Exact(&ball));
        // Shrink it, so that vertices are freed and their ids queued for reuse.
        let smaller = |x: [f64; 3]| ball(x) + 0.3;
        mesh.adapt(&inside_boundary::<3>(1.0), NewValues::Exact(&smaller));
        mesh
    }

    #[test]
    fn a_snapshot_reads_back_as_the_same_mesh() {
        let mesh = eroded_ball();
        let bytes = mesh.snapshot();
        let back = RedGreenMesh::from_snapshot(mesh.lattice().clone(), &bytes).expect("read");
        assert_eq!(back.snapshot(), bytes);
        assert_eq!(back.elements(), mesh.elements());
        // Both go on refining alike: the same new vertices with the same ids.
        let (mut a, mut b) = (mesh, back);
        let ball = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() - 0.5;
        let ra = a.adapt(&inside_boundary::<3>(1.0), NewValues::Exact(&ball));
        let rb = b.adapt(&inside_boundary::<3>(1.0), NewValues::Exact(&ball));
        assert_eq!(ra, rb);
        assert_eq!(a.snapshot(), b.snapshot());
    }

    #[test]
    fn damaged_or_foreign_snapshots_are_refused() {
        let mesh = eroded_ball();
        let bytes = mesh.snapshot();
        let lattice = mesh.lattice().clone();
        for cut in [0, 7, 8, bytes.len() / 2, bytes.len() - 1] {
            assert!(RedGreenMesh::<3>::from_snapshot(lattice.clone(), &bytes[..cut]).is_err());
        }
        let other = Lattice::new([-1.2; 3], 0.5, [6; 3], 2).expect("lattice");
        assert!(RedGreenMesh::<3>::from_snapshot(other, &bytes).is_err());
        let word = |at: usize, w: u64| {
            let mut b = bytes.clone();
            b[at * 8..at * 8 + 8].copy_from_slice(&w.to_le_bytes());
            b
        };
        // Word 2 is the lattice's first origin coordinate; word 10 the number
        // of vertices; the last word the id of the last indexed vertex.
        let last = bytes.len() / 8 - 1;
        for bad in [
            word(2, 0),
            word(10, u64::MAX),
            word(10, 3),
            word(last, 1 << 40),
        ] {
            assert!(RedGreenMesh::<3>::from_snapshot(lattice.clone(), &bad).is_err());
        }
        let mut longer = bytes;
        longer.extend_from_slice(&[0; 8]);
        assert!(RedGreenMesh::<3>::from_snapshot(lattice, &longer).is_err());
    }
}
