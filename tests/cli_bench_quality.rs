//! `turbid bench --quality` end to end: this build with photons and the backscatter kernel against
//! a "baseline" (the same binary on the plain path tracer's scene) in one run; quality.json and
//! quality.md name each binary's settings, and the kernel's B is less noisy between two seeds.

use std::process::Command;

fn turbid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
}

#[test]
fn quality_bench_names_its_settings_and_the_kernel_lowers_the_noise_of_b() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("q");
    let o = turbid()
        .args([
            "bench",
            "--quality",
            "--scenes",
            "spot-seafloor",
            "--spp",
            "2",
            "--resolution",
            "48x36",
            "--estimator",
            "photons",
            "--backscatter-kernel",
            "6",
            "--baseline-binary",
            env!("CARGO_BIN_EXE_turbid"),
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("turbid runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("quality.json")).expect("quality.json")).expect("JSON");
    let results = report["results"].as_array().expect("results");
    let by = |label: &str| {
        results
            .iter()
            .find(|r| r["binary"] == label)
            .unwrap_or_else(|| panic!("no {label} in {results:?}"))
    };
    let (current, baseline) = (by("current"), by("baseline"));
    assert_eq!(current["settings"], "photons, B kernel 6 px", "{current}");
    assert!(baseline.get("settings").is_none(), "{baseline}");
    // ρ of B (layer 2 of I, direct, backscatter, clean) at 4N = 8 spp, fixed seeds: at 48 × 36 the
    // image borders and the floor's range changes cut the 6-px kernel's reach, and it measured
    // 13.1 % against the path tracer's 46.7 % (3.6×).
    let rho_b = |r: &serde_json::Value| r["measurements"][1]["noise"][2]["rho"].as_f64().expect("rho");
    let (k, p) = (rho_b(current), rho_b(baseline));
    assert!(3.0 * k < p, "rho of B: {k:.3} with the kernel, {p:.3} without");
    let md = std::fs::read_to_string(out.join("quality.md")).expect("quality.md");
    assert!(md.contains("current (photons, B kernel 6 px)"), "{md}");

    let o = turbid()
        .args(["bench", "--quality", "--backscatter-kernel", "0.5", "--out"])
        .arg(dir.path().join("bad"))
        .output()
        .expect("turbid runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--backscatter-kernel"), "{err}");
}
