//! The integration tests of meltburn-pressure, in one binary so that the crate's
//! generic code is compiled once for all of them.

mod poisson_accuracy;
mod solvers_agree;
