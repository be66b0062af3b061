//! `turbid bench --suite` and `turbid regress`: the gate passes on the committed baseline itself,
//! fails on a deliberately worsened copy (in either metric direction) and on a missing score,
//! reports improvements without failing; a tiny suite run twice (the second time on the first
//! run's dataset folder, rendering nothing) gives identical scores.

use std::path::Path;
use std::process::{Command, Output};

fn turbid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn baseline() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/baseline.json")
}

fn regress(current: &Path, extra: &[&str]) -> Output {
    turbid()
        .arg("regress")
        .arg("--baseline")
        .arg(baseline())
        .arg("--current")
        .arg(current)
        .args(extra)
        .output()
        .expect("turbid runs")
}

/// The baseline with the score at `key` replaced by `f(value)`, or removed when `f` is `None`.
fn edited(dir: &Path, key: &str, f: Option<&dyn Fn(f64) -> f64>) -> std::path::PathBuf {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(baseline()).expect("baseline readable")).expect("baseline JSON");
    let scores = v["scores"].as_object_mut().expect("scores");
    assert!(scores.contains_key(key), "the baseline has no score {key}");
    match f {
        Some(f) => {
            let old = scores[key]["value"].as_f64().expect("a number");
            scores[key]["value"] = serde_json::json!(f(old));
        }
        None => {
            scores.remove(key);
        }
    }
    let p = dir.join(format!("edited-{}.json", key.replace(['/', ' ', '@', '='], "_")));
    std::fs::write(&p, serde_json::to_string(&v).expect("serialise")).expect("write");
    p
}

#[test]
fn the_gate_passes_on_the_baseline_itself() {
    let o = regress(&baseline(), &[]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("0 worse") && t.contains("regression gate passed"), "{t}");
}

#[test]
fn the_gate_fails_on_a_worsened_result_in_either_direction() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Higher is better: PSNR 0.5 dB lower (tolerance 0.05 dB).
    let key = "enhance/enhance-small/dcp/all/psnr";
    let worse = edited(dir.path(), key, Some(&|v| v - 0.5));
    let o = regress(&worse, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("WORSE") && t.contains(key) && t.contains("1 worse"), "{t}");
    // The same verdict for CI: JUnit XML (one failing test case) and JSON, exit status 1.
    let junit = dir.path().join("gate.xml");
    let o = regress(&worse, &["--format", "junit", "--report", junit.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("failures=\"1\"") && xml.contains("<failure type=\"WORSE\""),
        "{xml}"
    );
    assert!(
        xml.contains("classname=\"enhance.enhance-small.dcp.all\" name=\"psnr\""),
        "{xml}"
    );
    let o = regress(&worse, &["--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(
        (v["passed"].as_bool(), v["counts"]["worse"].as_u64()),
        (Some(false), Some(1))
    );
    let o = regress(&baseline(), &["--format", "markdown"]);
    assert!(
        o.status.success() && text(&o).contains("**Regression gate passed**"),
        "{}",
        text(&o)
    );
    // Lower is better: the flat-port re-projection error at 2 m doubled.
    let key = "calib/calib-flatport/flatport/reprojection_px@2 m";
    let o = regress(&edited(dir.path(), key, Some(&|v| 2.0 * v + 0.05)), &[]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains(key), "{}", text(&o));
    // Within tolerance: 0.01 dB lower passes.
    let key = "enhance/enhance-small/grey-world/all/psnr";
    let o = regress(&edited(dir.path(), key, Some(&|v| v - 0.01)), &[]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn improvements_pass_and_are_listed_missing_scores_fail() {
    let dir = tempfile::tempdir().expect("tempdir");
    let key = "enhance/enhance-small/dcp/all/ciede2000";
    let o = regress(&edited(dir.path(), key, Some(&|v| v - 3.0)), &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("better") && text(&o).contains(key), "{}", text(&o));
    let missing = edited(dir.path(), key, None);
    let o = regress(&missing, &[]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("MISSING"), "{}", text(&o));
    let o = regress(&missing, &["--allow-missing"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_tolerance_file_changes_the_verdict_and_bad_files_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let key = "enhance/enhance-small/dcp/all/psnr";
    let worse = edited(dir.path(), key, Some(&|v| v - 0.5));
    let loose = dir.path().join("loose.toml");
    std::fs::write(&loose, "[metric.psnr]\nabsolute = 1.0\n").expect("write");
    let o = regress(&worse, &["--tolerance", loose.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", text(&o));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[metric.psnrr]\nabsolute = 1.0\n").expect("write");
    let o = regress(&worse, &["--tolerance", bad.to_str().expect("utf-8")]);
    assert!(!o.status.success());
    assert!(text(&o).contains("psnrr"), "{}", text(&o));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // Could not compare: exit status 2, naming the file.
    let o = regress(&dir.path().join("nope.json"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("nope.json"), "{}", text(&o));
    let empty = dir.path().join("empty.json");
    std::fs::write(&empty, r#"{"format": "turbid-bench/1", "scores": {}}"#).expect("write");
    let o = regress(&empty, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("empty.json") && text(&o).contains("empty"),
        "{}",
        text(&o)
    );
    let o = regress(&baseline(), &["--format", "xml"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("junit"), "{}", text(&o));
}

#[test]
fn unknown_algorithms_and_suites_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = turbid()
        .args(["bench", "--suite", "tiny", "--algorithms", "dcp,dpc", "--out"])
        .arg(dir.path())
        .output()
        .expect("turbid runs");
    assert!(!o.status.success());
    assert!(
        text(&o).contains("dpc") && text(&o).contains("sea-thru"),
        "{}",
        text(&o)
    );
    let o = turbid()
        .args(["bench", "--suite", "huge", "--out"])
        .arg(dir.path())
        .output()
        .expect("turbid runs");
    assert!(!o.status.success());
}

#[test]
fn a_tiny_suite_rerun_on_its_own_dataset_folder_scores_identically() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let algs = "grey-world,dcp,sun-flicker,zhang-brown,flatport";
    let o = turbid()
        .args(["bench", "--suite", "tiny", "--replicate", "--algorithms", algs, "--out"])
        .arg(&a)
        .output()
        .expect("turbid runs");
    assert!(o.status.success(), "{}", text(&o));
    // The replicate: each single-image dataset rendered from the next seed, a τ per metric.
    let first: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("results.json")).expect("results")).expect("JSON");
    let taus = first["ranking_stability"].as_array().expect("ranking_stability");
    for ds in ["enhance-small", "colorchecker-ranges"] {
        let psnr = taus
            .iter()
            .find(|t| t["dataset"] == ds && t["metric"] == "psnr")
            .unwrap_or_else(|| panic!("{ds}: no psnr tau in {taus:?}"));
        let tau = psnr["kendall_tau"].as_f64().expect("tau");
        assert!((-1.0..=1.0).contains(&tau) && psnr["methods"] == 3, "{psnr}");
    }
    assert!(a.join("datasets/enhance-small-replicate/manifest.json").exists());
    let report = std::fs::read_to_string(a.join("report.md")).expect("report");
    assert!(report.contains("## Ranking stability across seeds"), "{report}");
    let o = turbid()
        .args([
            "bench",
            "--suite",
            "tiny",
            "--threads",
            "1",
            "--algorithms",
            algs,
            "--out",
        ])
        .arg(&b)
        .arg("--dataset")
        .arg(a.join("datasets/enhance-small"))
        .arg("--dataset")
        .arg(a.join("datasets/colorchecker-ranges"))
        .arg("--dataset")
        .arg(a.join("datasets/flicker-seq"))
        .arg("--dataset")
        .arg(a.join("datasets/calib-flatport"))
        .output()
        .expect("turbid runs");
    assert!(o.status.success(), "{}", text(&o));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("results.json")).expect("results")).expect("JSON");
    let datasets = results["datasets"].as_array().expect("datasets");
    assert_eq!(datasets.len(), 4, "{datasets:?}");
    for d in datasets {
        assert_eq!(d["rendered"], 0, "{d}");
    }
    // The chart's frames are scored by their patches, the sequence against its flicker-free truth.
    let records = results["enhancement"].as_array().expect("records");
    let scored = |dataset: &str, metric: &str| {
        records
            .iter()
            .filter(|r| r["dataset"] == dataset)
            .any(|r| r["metrics"][metric].as_f64().is_some_and(f64::is_finite))
    };
    assert!(scored("colorchecker-ranges", "checker_ciede2000_d65"));
    assert!(scored("colorchecker-ranges", "checker_grey_angular_error"));
    assert!(scored("flicker-seq", "psnr_flicker_free"));
    // The formation model inverted with the true layers recovers J on every frame (≥ 40 dB),
    // and every frame of the enhancement sets carries its visibility in (0, 1].
    for ds in ["enhance-small", "colorchecker-ranges"] {
        let frames: Vec<_> = records.iter().filter(|r| r["dataset"] == ds).collect();
        let oracle: Vec<f64> = frames
            .iter()
            .filter(|r| r["algorithm"] == "oracle")
            .map(|r| r["metrics"]["psnr"].as_f64().unwrap_or(f64::NAN))
            .collect();
        assert!(
            !oracle.is_empty() && oracle.iter().all(|p| *p >= 40.0),
            "{ds}: oracle {oracle:?}"
        );
        assert!(
            frames
                .iter()
                .all(|r| r["visibility"].as_f64().is_some_and(|v| v > 0.0 && v <= 1.0)),
            "{ds}: visibility"
        );
        assert!(
            frames
                .iter()
                .all(|r| r["dark_prior"].as_f64().is_some_and(|v| (0.0..=1.0).contains(&v))),
            "{ds}: dark_prior"
        );
        assert!(
            frames.iter().all(|r| r["input_dark_channel"]
                .as_f64()
                .is_some_and(|v| (0.0..=1.0).contains(&v))),
            "{ds}: input_dark_channel"
        );
        // Each frame's render noise, copied from its sidecar.
        assert!(
            frames.iter().all(|r| {
                let n = &r["render_noise"];
                n["spp"].as_u64().is_some_and(|s| s >= 2)
                    && [&n["image"], &n["clean"]]
                        .iter()
                        .all(|v| v.as_f64().is_some_and(|v| v >= 0.0))
            }),
            "{ds}: render_noise"
        );
    }
    let report = std::fs::read_to_string(b.join("report.md")).expect("report.md");
    assert!(report.contains("## Monte Carlo noise of the frames"), "{report}");
    assert!(report.contains("## Where the dark-channel prior holds"), "{report}");
    let plots = results["plots"].to_string();
    assert!(plots.contains("enhance-small-psnr-gain-vs-visibility.svg"), "{plots}");
    let algorithms: Vec<&str> = results["enhancement"]
        .as_array()
        .expect("records")
        .iter()
        .filter_map(|r| r["algorithm"].as_str())
        .collect();
    assert!(
        algorithms.contains(&"dcp") && !algorithms.contains(&"fusion"),
        "{algorithms:?}"
    );
    let methods: Vec<&str> = results["calibration"]
        .as_array()
        .expect("records")
        .iter()
        .filter_map(|r| r["method"].as_str())
        .collect();
    assert_eq!(methods, ["zhang-brown", "flatport"]);
    // Identical scores: the gate with zero tolerance passes both ways.
    let zero = dir.path().join("zero.toml");
    std::fs::write(&zero, "[default]\nabsolute = 0.0\nrelative = 0.0\n").expect("write");
    for (x, y) in [(&a, &b), (&b, &a)] {
        let o = turbid()
            .arg("regress")
            .arg("--baseline")
            .arg(x.join("results.json"))
            .arg("--current")
            .arg(y.join("results.json"))
            .arg("--tolerance")
            .arg(&zero)
            .output()
            .expect("turbid runs");
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains(" 0 better"), "{}", text(&o));
    }
}
