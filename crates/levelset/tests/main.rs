//! The integration tests of meltburn-levelset, in one binary so that the crate's
//! generic code is compiled once for all of them.

mod material;
mod particle_level_set;
