//! One module per subcommand: its arguments (clap) and its `run`.

pub mod bench;
pub mod calibrate;
pub mod dataset;
pub mod demo;
pub mod enhance;
pub mod export;
pub mod regress;
pub mod render;
pub mod score;
pub mod water;
