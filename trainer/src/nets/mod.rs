//! The learners' networks on burn. Library code takes a `&Device`; only
//! `main` picks one.

pub mod actor;
pub mod advantage;
pub mod attention;
pub mod critic;
pub mod dissimilarity;
pub mod soft_update;
