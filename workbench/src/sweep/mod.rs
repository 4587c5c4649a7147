//! The sweep: a configuration grid run into a results folder, and the merge of its shards.

pub mod config;
pub mod merge;
pub mod reference;
pub mod run;
pub mod trace;

pub use run::run;
