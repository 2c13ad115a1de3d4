//! Importers, each against files an independent library wrote: CSV runs (pyarrow), ROS 2
//! bags (Python's `mcap`, `rosbags`), ROS 1 bags, image folders, the per-sample layout,
//! spectral libraries; the manifest's consistency checks on what they produce; and the
//! registry `convert` is driven by.

mod csv_runs;
mod image_folder;
mod manifest_consistency;
mod mcap;
mod per_sample;
mod registry;
mod ros1;
mod spectral_libs;
