//! Datasets of grasps and queries, and their generator.

pub mod dataset;
pub mod generate;
