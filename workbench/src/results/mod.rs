//! A results folder: its files, written and read by one store.

pub mod provenance;
pub mod store;
