//! The problems meltburn's benchmarks time, shared by the criterion benches
//! (`cargo bench -p meltburn-bench`) and the `poisson_benchmark` example that
//! `benches/pressure.py` runs.

pub mod pressure;
