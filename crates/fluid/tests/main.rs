//! The integration tests of meltburn-fluid, in one binary so that the crate's
//! generic code is compiled once for all of them.

mod coupled_solve;
mod fire;
mod liquid;
mod moving_solids;
mod smoke;
