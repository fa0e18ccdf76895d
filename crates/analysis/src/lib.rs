pub mod summary;
pub mod sweep;
