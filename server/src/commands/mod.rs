//! One file per subcommand; each is a thin shell over `footfall`.

pub mod analyze;
pub mod bake;
pub mod eval;
pub mod export_demo;
pub mod inspect;
