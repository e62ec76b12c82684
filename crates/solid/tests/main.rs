//! The integration tests of meltburn-solid, in one binary so that the crate's
//! generic code is compiled once for all of them.

mod cloth;
mod deformable;
mod rigid;
