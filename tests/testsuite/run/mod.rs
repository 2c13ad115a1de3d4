//! Runs: the task runner and its one engine, the audit, resume and sharding (on a live
//! Slurm cluster too), staged outputs, external predictions, and the models end to end.

mod audit_strict;
mod bench_classical;
mod blend;
mod external;
mod neural;
mod one_engine;
mod outputs;
mod replace;
mod resume;
mod runner;
mod self_supervised;
mod slurm;
