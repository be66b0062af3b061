//! The environment a benchmark ran in: Turbid's version, the git commit, the machine and the
//! threads, recorded in `results.json` and printed in the reports so that timings are read
//! against the machine that made them.

use std::time::{SystemTime, UNIX_EPOCH};

use crate::results::Environment;

/// The git commit Turbid was built from (`git rev-parse HEAD` of the source tree at build time,
/// with `-dirty` when tracked files differed from it; `unknown` without git), recorded by
/// `eval/build.rs`: the binary's provenance, whatever folder it runs in.
pub fn git_commit() -> String {
    env!("TURBID_GIT_COMMIT").to_string()
}

fn hostname() -> String {
    std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The environment now, for a run with `threads` threads.
pub fn capture(threads: usize) -> Environment {
    Environment {
        turbid_version: env!("CARGO_PKG_VERSION").into(),
        git_commit: git_commit(),
        hostname: hostname(),
        os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        cpu: cpu_model(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        threads,
        started_unix_s: SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()),
    }
}
