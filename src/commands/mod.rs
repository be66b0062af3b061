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

/// The most worker threads `--threads` accepts, for `cores` available cores: four per core.
/// More only adds scheduling overhead, and a huge count spends minutes starting threads.
pub fn max_threads(cores: usize) -> usize {
    4 * cores.max(1)
}

/// Parses `--threads`: 1 to [`max_threads`] of this machine's available cores.
pub fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number of threads"))?;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let max = max_threads(cores);
    if n == 0 || n > max {
        return Err(format!(
            "{n} threads: give 1 to {max} (4 per available core; {cores} cores here)"
        ));
    }
    Ok(n)
}
