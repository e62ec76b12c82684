//! Sets of elements whose energies a body's implicit step minimises.
//!
//! Every element couples at most four vertices (a tetrahedron, a triangle, a
//! bending hinge, a contact point embedded in an element), so each set reports
//! per element its vertex stencil, its energy, the energy's gradient and a
//! 12 x 12 Hessian, and the Newton solver needs nothing else about it.

/// An unused stencil slot.
pub(crate) const NONE: u32 = u32::MAX;

/// The vertices of one element (unused slots hold [`NONE`]).
pub(crate) type Stencil = [u32; 4];

/// `dE/dx` for each stencil vertex.
pub(crate) type Gradient = [[f64; 3]; 4];

/// `d^2E/dx^2`, row and column `3 k + a` for stencil slot `k`, axis `a`.
pub(crate) type Local = [[f64; 12]; 12];

/// A set of elements, each a potential energy of the positions of its stencil.
pub(crate) trait ElementSet: Sync {
    /// How many elements.
    fn count(&self) -> usize;
    /// The vertices of element `e`.
    fn stencil(&self, e: usize) -> Stencil;
    /// The energy of element `e` at positions `x`, J.
    fn energy(&self, e: usize, x: &[[f64; 3]]) -> f64;
    /// Its gradient, N.
    fn gradient(&self, e: usize, x: &[[f64; 3]]) -> Gradient;
    /// Its Hessian: exact where `exact` and the model has one, otherwise a
    /// positive semidefinite approximation.
    fn hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> Local;
    /// The gradient and the Hessian together, for models that share the
    /// work (a decomposition of the deformation) between them.
    fn gradient_and_hessian(&self, e: usize, x: &[[f64; 3]], exact: bool) -> (Gradient, Local) {
        (self.gradient(e, x), self.hessian(e, x, exact))
    }
    /// Two stencil slots whose coupling is weak beside the element's other
    /// terms and would widen the factor's separators (a hinge's two wing
    /// tips, which no triangle joins): the Hessian's preconditioner leaves it
    /// out. `None` for elements whose every coupling counts.
    fn weak_coupling(&self) -> Option<(usize, usize)> {
        None
    }
    /// The largest fraction of the move `direction` (per vertex) from `x`
    /// that keeps element `e` from turning inside out, at most 1.
    fn inversion_free_fraction(&self, _e: usize, _x: &[[f64; 3]], _direction: &[[f64; 3]]) -> f64 {
        1.0
    }
    /// The largest fraction of the move `direction` from `x` that does not
    /// carry element `e` through a collider (in at one side and out at, or
    /// nearer to, another), at most 1: an energy evaluated only at the
    /// move's ends would not see a thin collider crossed whole.
    fn crossing_free_fraction(&self, _e: usize, _x: &[[f64; 3]], _direction: &[[f64; 3]]) -> f64 {
        1.0
    }
}
