//! Under sun and sky, DCP beats the input where the dark-channel prior holds for J and the
//! input shows the haze to the prior, as He, Sun and Tang (2009) report for hazy daylight; where
//! the water has taken a channel from the input as well (red in oceanic water), the input's dark
//! channel is near 0 and DCP returns the input. The frames are enhance-small's three sunlit ones
//! (oceanic at 0.5, coastal at 1.5, harbour at 3 attenuation lengths) at 8 spp.

use std::path::Path;
use std::process::{Command, Output};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn dcp_beats_the_input_under_sunlight_where_the_prior_holds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().expect("tempdir");
    let spec = std::fs::read_to_string(root.join("scenes/datasets/enhance-small.toml")).expect("spec");
    let base = root.join("scenes/enhance-seafloor.toml");
    let spec = spec
        .replace(
            "scene = \"../enhance-seafloor.toml\"",
            &format!("scene = {:?}", base.to_str().expect("UTF-8 path")),
        )
        .replace("count = 9", "count = 3")
        .replace("spp = 16", "spp = 8");
    assert!(spec.contains("count = 3") && spec.contains("spp = 8"), "{spec}");
    let spec_path = tmp.path().join("sunlit.toml");
    std::fs::write(&spec_path, spec).expect("write spec");
    let (frames, run) = (tmp.path().join("frames"), tmp.path().join("run"));
    let o = Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(["-q", "dataset"])
        .arg(&spec_path)
        .arg("--out")
        .arg(&frames)
        .output()
        .expect("turbid runs");
    assert!(o.status.success(), "{}", text(&o));
    let o = Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(["-q", "bench", "--suite", "quick", "--algorithms", "dcp", "--dataset"])
        .arg(&frames)
        .arg("--out")
        .arg(&run)
        .output()
        .expect("turbid runs");
    assert!(o.status.success(), "{}", text(&o));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("results.json")).expect("results")).expect("JSON");
    let records: Vec<&serde_json::Value> = results["enhancement"]
        .as_array()
        .expect("records")
        .iter()
        .filter(|r| r["dataset"] == "frames")
        .collect();
    let score = |frame: &str, algorithm: &str, metric: &str| {
        records
            .iter()
            .find(|r| r["frame"] == frame && r["algorithm"] == algorithm)
            .and_then(|r| r["metrics"][metric].as_f64())
            .unwrap_or_else(|| panic!("{frame} {algorithm} {metric}"))
    };
    let (mut holds, mut blind) = (0, 0);
    for input in records.iter().filter(|r| r["algorithm"] == "input") {
        assert_eq!(input["light"], "sun-sky", "{input}");
        let frame = input["frame"].as_str().expect("frame");
        let prior = input["dark_prior"].as_f64().expect("dark_prior");
        let haze = input["input_dark_channel"].as_f64().expect("input_dark_channel");
        let gain = score(frame, "dcp", "psnr") - score(frame, "input", "psnr");
        let de = score(frame, "dcp", "ciede2000") - score(frame, "input", "ciede2000");
        let water = &input["water"];
        if prior >= 0.5 && haze >= 0.05 {
            // Both better, PSNR by at least 0.5 dB (the quick suite at 16 spp: +2.09 dB and −1.33 on harbour).
            assert!(
                gain > 0.5 && de < 0.0,
                "{water}: prior {prior}, haze {haze}: PSNR {gain:+}, ΔE00 {de:+}"
            );
            holds += 1;
        } else if haze < 0.02 {
            assert!(
                gain.abs() < 1.0,
                "{water}: haze {haze}: DCP changed PSNR by {gain:+} dB"
            );
            blind += 1;
        }
    }
    assert!(
        holds >= 1 && blind >= 1,
        "frames where the prior holds {holds}, blind {blind}"
    );
}
