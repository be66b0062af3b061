//! The regression gate: compares the gated scores of a run (`results.json`'s `scores`) with a
//! baseline, metric by metric, in the metric's direction (from [`crate::direction_of`]: higher
//! or lower is better), and fails when one is worse by more than its tolerance.
//!
//! A score is **worse** when, with tolerance τ = max(absolute, relative · |baseline|),
//! current < baseline − τ (higher is better) or current > baseline + τ (lower is better);
//! **better** symmetrically; otherwise within tolerance. A key in the baseline but not in the
//! current run is **missing** (an algorithm that stopped producing a score: a failure unless
//! allowed); a key only in the current run is **new** (reported, never a failure). Timings are
//! not scores and are never gated.
//!
//! The tolerance file (TOML):
//!
//! ```toml
//! [default]            # every metric without its own entry
//! absolute = 1e-6
//! relative = 1e-6
//!
//! [metric.psnr]        # by metric name (a Metric or a CalibrationScore)
//! absolute = 0.05      # dB
//!
//! [key."calib/calib-flatport/zhang-brown/rms_px"]   # one score, overriding its metric's entry
//! relative = 0.05
//! ```
//!
//! The verdict can be written for people ([`ReportFormat::Text`], [`ReportFormat::Markdown`],
//! e.g. a pull request comment) or for CI systems ([`ReportFormat::Json`],
//! [`ReportFormat::Junit`]: one test case a score, a failure for each worse, unknown or
//! (unless allowed) missing score). A results file whose `scores` are empty cannot be compared:
//! [`read_scores`] refuses it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use crate::RunError;
use crate::results::Score;
use crate::{Direction, direction_of};

/// One tolerance: τ = max(absolute, relative · |baseline|).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Absolute tolerance, in the metric's unit.
    #[serde(default)]
    pub absolute: f64,
    /// Tolerance relative to the baseline's magnitude.
    #[serde(default)]
    pub relative: f64,
}

impl Tolerance {
    /// τ for a baseline value.
    pub fn at(&self, baseline: f64) -> f64 {
        self.absolute.max(self.relative * baseline.abs())
    }
}

/// The tolerances of a gate: a default, per metric, per key.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// For metrics without their own entry.
    #[serde(default)]
    pub default: Tolerance,
    /// By metric name.
    #[serde(default)]
    pub metric: BTreeMap<String, Tolerance>,
    /// By score key (overrides the metric's).
    #[serde(default)]
    pub key: BTreeMap<String, Tolerance>,
}

impl Tolerances {
    /// Parses a tolerance file's text; unknown keys, negative or non-finite tolerances and
    /// unknown metric names are errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, RunError> {
        let t: Tolerances =
            toml::from_str(text).map_err(|e| RunError::Format(format!("{origin}: not a tolerance file: {e}")))?;
        let all = std::iter::once(("default".to_string(), t.default))
            .chain(t.metric.iter().map(|(k, v)| (format!("metric.{k}"), *v)))
            .chain(t.key.iter().map(|(k, v)| (format!("key.{k}"), *v)));
        for (k, v) in all {
            if !(v.absolute >= 0.0 && v.absolute.is_finite() && v.relative >= 0.0 && v.relative.is_finite()) {
                return Err(RunError::Format(format!(
                    "{origin}: {k}: tolerances must be finite and non-negative"
                )));
            }
        }
        if let Some(m) = t.metric.keys().find(|m| direction_of(m).is_none()) {
            return Err(RunError::Format(format!("{origin}: metric.{m}: no such metric")));
        }
        Ok(t)
    }

    /// Reads a tolerance file.
    pub fn read(path: &Path) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path).map_err(|e| RunError::io(path, e))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The tolerance of one score.
    pub fn of(&self, key: &str, metric: &str) -> Tolerance {
        self.key
            .get(key)
            .or_else(|| self.metric.get(metric))
            .copied()
            .unwrap_or(self.default)
    }
}

/// How one score changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// Worse beyond tolerance: fails the gate.
    Worse,
    /// In the baseline, not in the current run: fails unless allowed.
    Missing,
    /// The metric name has no direction (not in the registry): fails.
    UnknownMetric,
    /// Better beyond tolerance.
    Better,
    /// Only in the current run.
    New,
    /// Within tolerance (possibly changed a little).
    Within,
}

impl Status {
    /// A short word for the table.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Worse => "WORSE",
            Status::Missing => "MISSING",
            Status::UnknownMetric => "UNKNOWN",
            Status::Better => "better",
            Status::New => "new",
            Status::Within => "ok",
        }
    }
}

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The score's key.
    pub key: String,
    /// Its metric.
    pub metric: String,
    /// Baseline value.
    pub baseline: Option<f64>,
    /// Current value.
    pub current: Option<f64>,
    /// The tolerance applied.
    pub tolerance: f64,
    /// The verdict.
    pub status: Status,
}

/// The whole comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Every key of either side, worst first.
    pub changes: Vec<Change>,
}

impl Comparison {
    /// How many rows have this status.
    pub fn count(&self, s: Status) -> usize {
        self.changes.iter().filter(|c| c.status == s).count()
    }

    /// Whether the gate passes: nothing worse, no unknown metric, nothing missing (unless
    /// `allow_missing`).
    pub fn passed(&self, allow_missing: bool) -> bool {
        self.count(Status::Worse) == 0
            && self.count(Status::UnknownMetric) == 0
            && (allow_missing || self.count(Status::Missing) == 0)
    }

    /// The table of what changed: every worse, missing, unknown, better and new score, and
    /// (with `all`) the ones within tolerance that moved; then a summary line.
    pub fn table(&self, all: bool) -> String {
        let fmt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.6}"));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<8} {:<64} {:>14} {:>14} {:>12} {:>10}",
            "status", "score", "baseline", "current", "change", "tolerance"
        );
        for c in &self.changes {
            let moved = matches!((c.baseline, c.current), (Some(a), Some(b)) if a != b);
            if c.status == Status::Within && !(all && moved) {
                continue;
            }
            let delta = match (c.baseline, c.current) {
                (Some(a), Some(b)) => format!("{:+.6}", b - a),
                _ => "–".into(),
            };
            let _ = writeln!(
                s,
                "{:<8} {:<64} {:>14} {:>14} {:>12} {:>10.3e}",
                c.status.as_str(),
                c.key,
                fmt(c.baseline),
                fmt(c.current),
                delta,
                c.tolerance
            );
        }
        let _ = writeln!(
            s,
            "{} scores: {} worse, {} better, {} within tolerance, {} missing from the current run, {} new, {} unknown metric",
            self.changes.len(),
            self.count(Status::Worse),
            self.count(Status::Better),
            self.count(Status::Within),
            self.count(Status::Missing),
            self.count(Status::New),
            self.count(Status::UnknownMetric)
        );
        s
    }
}

/// How [`Comparison::render`] writes the verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReportFormat {
    /// The aligned table of [`Comparison::table`].
    Text,
    /// `{ "passed", "counts": {status: n}, "changes": [{key, metric, baseline, current, change,
    /// tolerance, status}] }`.
    Json,
    /// A JUnit XML `<testsuite>`: a test case a score.
    Junit,
    /// A Markdown summary line and table.
    Markdown,
}

impl ReportFormat {
    /// The format of this name (`text`, `json`, `junit`, `markdown`).
    pub fn from_name(name: &str) -> Result<ReportFormat, RunError> {
        match name {
            "text" => Ok(ReportFormat::Text),
            "json" => Ok(ReportFormat::Json),
            "junit" => Ok(ReportFormat::Junit),
            "markdown" | "md" => Ok(ReportFormat::Markdown),
            other => Err(RunError::Invalid(format!(
                "unknown report format '{other}' (text, json, junit, markdown)"
            ))),
        }
    }
}

/// `&`, `<`, `>`, `"` and `'` escaped for XML text and attributes.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

impl Comparison {
    /// Whether a row fails the gate.
    fn fails(status: Status, allow_missing: bool) -> bool {
        matches!(status, Status::Worse | Status::UnknownMetric) || (status == Status::Missing && !allow_missing)
    }

    /// The verdict in `format`; `all` also lists (text, Markdown) the scores that moved within
    /// their tolerance; JSON and JUnit always hold every score.
    pub fn render(&self, format: ReportFormat, all: bool, allow_missing: bool) -> String {
        let fmt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.6}"));
        let statuses = [
            Status::Worse,
            Status::Missing,
            Status::UnknownMetric,
            Status::Better,
            Status::New,
            Status::Within,
        ];
        match format {
            ReportFormat::Text => self.table(all),
            ReportFormat::Json => {
                let counts: serde_json::Map<String, serde_json::Value> = statuses
                    .iter()
                    .map(|s| (s.as_str().to_ascii_lowercase(), self.count(*s).into()))
                    .collect();
                let changes: Vec<serde_json::Value> = self
                    .changes
                    .iter()
                    .map(|c| {
                        serde_json::json!({
                            "key": c.key,
                            "metric": c.metric,
                            "baseline": c.baseline,
                            "current": c.current,
                            "change": c.baseline.zip(c.current).map(|(a, b)| b - a),
                            "tolerance": c.tolerance,
                            "status": c.status.as_str().to_ascii_lowercase(),
                        })
                    })
                    .collect();
                let v = serde_json::json!({
                    "passed": self.passed(allow_missing),
                    "counts": counts,
                    "changes": changes,
                });
                serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
            }
            ReportFormat::Junit => {
                let failures = self
                    .changes
                    .iter()
                    .filter(|c| Self::fails(c.status, allow_missing))
                    .count();
                let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
                let _ = writeln!(
                    s,
                    "<testsuite name=\"turbid-regress\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" skipped=\"{}\">",
                    self.changes.len(),
                    if allow_missing { self.count(Status::Missing) } else { 0 }
                );
                for c in &self.changes {
                    let (class, name) = c.key.rsplit_once('/').unwrap_or(("scores", &c.key));
                    let _ = write!(
                        s,
                        "  <testcase classname=\"{}\" name=\"{}\"",
                        xml_escape(&class.replace('/', ".")),
                        xml_escape(name)
                    );
                    let detail = format!(
                        "{} {}: baseline {}, current {}, tolerance {:.3e}",
                        c.status.as_str(),
                        c.key,
                        fmt(c.baseline),
                        fmt(c.current),
                        c.tolerance
                    );
                    if Self::fails(c.status, allow_missing) {
                        let _ = writeln!(
                            s,
                            ">\n    <failure type=\"{}\" message=\"{}\"/>\n  </testcase>",
                            c.status.as_str(),
                            xml_escape(&detail)
                        );
                    } else if c.status == Status::Missing {
                        let _ = writeln!(
                            s,
                            ">\n    <skipped message=\"{}\"/>\n  </testcase>",
                            xml_escape(&detail)
                        );
                    } else {
                        let _ = writeln!(s, "/>");
                    }
                }
                s.push_str("</testsuite>\n");
                s
            }
            ReportFormat::Markdown => {
                let mut s = String::new();
                let _ = writeln!(
                    s,
                    "**Regression gate {}**: {} scores, {} worse, {} missing, {} unknown metric, {} better, {} new\n",
                    if self.passed(allow_missing) { "passed" } else { "failed" },
                    self.changes.len(),
                    self.count(Status::Worse),
                    self.count(Status::Missing),
                    self.count(Status::UnknownMetric),
                    self.count(Status::Better),
                    self.count(Status::New)
                );
                let rows: Vec<&Change> = self
                    .changes
                    .iter()
                    .filter(|c| {
                        let moved = matches!((c.baseline, c.current), (Some(a), Some(b)) if a != b);
                        c.status != Status::Within || (all && moved)
                    })
                    .collect();
                if !rows.is_empty() {
                    s.push_str(
                        "| status | score | baseline | current | change | tolerance |\n|---|---|---:|---:|---:|---:|\n",
                    );
                    for c in rows {
                        let delta = c
                            .baseline
                            .zip(c.current)
                            .map_or("–".into(), |(a, b)| format!("{:+.6}", b - a));
                        let _ = writeln!(
                            s,
                            "| {} | `{}` | {} | {} | {delta} | {:.3e} |",
                            c.status.as_str(),
                            c.key.replace('|', "\\|"),
                            fmt(c.baseline),
                            fmt(c.current),
                            c.tolerance
                        );
                    }
                }
                s
            }
        }
    }
}

/// Compares the current scores with the baseline's.
pub fn compare(baseline: &BTreeMap<String, Score>, current: &BTreeMap<String, Score>, tol: &Tolerances) -> Comparison {
    let mut changes = Vec::new();
    let keys: std::collections::BTreeSet<&String> = baseline.keys().chain(current.keys()).collect();
    for key in keys {
        let (b, c) = (baseline.get(key), current.get(key));
        let metric = c.or(b).map(|s| s.metric.clone()).unwrap_or_default();
        let t = tol.of(key, &metric);
        let (status, tolerance) = match (b, c) {
            (Some(b), None) => (Status::Missing, t.at(b.value)),
            (None, Some(c)) => (Status::New, t.at(c.value)),
            (Some(b), Some(c)) => {
                let tau = t.at(b.value);
                match direction_of(&c.metric) {
                    None => (Status::UnknownMetric, tau),
                    Some(d) if d.is_worse(b.value, c.value, tau) => (Status::Worse, tau),
                    Some(d) => {
                        let flipped = match d {
                            Direction::HigherIsBetter => Direction::LowerIsBetter,
                            Direction::LowerIsBetter => Direction::HigherIsBetter,
                        };
                        if flipped.is_worse(b.value, c.value, tau) {
                            (Status::Better, tau)
                        } else {
                            (Status::Within, tau)
                        }
                    }
                }
            }
            (None, None) => continue,
        };
        changes.push(Change {
            key: key.clone(),
            metric,
            baseline: b.map(|s| s.value),
            current: c.map(|s| s.value),
            tolerance,
            status,
        });
    }
    changes.sort_by(|a, b| a.status.cmp(&b.status).then_with(|| a.key.cmp(&b.key)));
    Comparison { changes }
}

/// The `scores` of a results file (the rest of the file is not read, so the gate keeps working
/// across additions to the format).
pub fn read_scores(path: &Path) -> Result<BTreeMap<String, Score>, RunError> {
    let text = std::fs::read_to_string(path).map_err(|e| RunError::io(path, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| RunError::Format(format!("{}: not JSON: {e}", path.display())))?;
    let scores = v
        .get("scores")
        .ok_or_else(|| RunError::Format(format!("{}: no \"scores\" (not a Turbid results file)", path.display())))?;
    let table = scores
        .as_object()
        .ok_or_else(|| RunError::Format(format!("{}: \"scores\" is not a table of scores", path.display())))?;
    if table.is_empty() {
        return Err(RunError::Format(format!(
            "{}: \"scores\" is empty: a gate over no scores would pass anything",
            path.display()
        )));
    }
    let mut out = BTreeMap::new();
    for (key, entry) in table {
        // A NaN score is written as null; name it rather than failing on the whole table.
        if let Some(v) = entry.get("value")
            && !v.as_f64().is_some_and(f64::is_finite)
        {
            return Err(RunError::Format(format!(
                "{}: scores.\"{key}\".value is {v}, not a finite number",
                path.display()
            )));
        }
        let score: Score = serde_json::from_value(entry.clone())
            .map_err(|e| RunError::Format(format!("{}: scores.\"{key}\": malformed score: {e}", path.display())))?;
        out.insert(key.clone(), score);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scores(v: &[(&str, &str, f64)]) -> BTreeMap<String, Score> {
        v.iter()
            .map(|(k, m, x)| {
                (
                    k.to_string(),
                    Score {
                        metric: m.to_string(),
                        value: *x,
                    },
                )
            })
            .collect()
    }

    #[test]
    fn direction_and_tolerance_decide() {
        let tol = Tolerances::parse("[default]\nabsolute = 0.1\n[metric.ciede2000]\nrelative = 0.5\n", "t").unwrap();
        let base = scores(&[
            ("a", "psnr", 30.0),
            ("b", "ciede2000", 2.0),
            ("c", "psnr", 30.0),
            ("d", "ssim", 0.9),
        ]);
        let cur = scores(&[
            ("a", "psnr", 29.85),
            ("b", "ciede2000", 2.9),
            ("c", "psnr", 30.5),
            ("e", "ssim", 0.5),
        ]);
        let cmp = compare(&base, &cur, &tol);
        let st = |k: &str| cmp.changes.iter().find(|c| c.key == k).unwrap().status;
        assert_eq!(st("a"), Status::Worse); // 0.15 dB lower, τ = 0.1
        assert_eq!(st("b"), Status::Within); // lower is better, 0.9 worse, τ = 1.0
        assert_eq!(st("c"), Status::Better);
        assert_eq!(st("d"), Status::Missing);
        assert_eq!(st("e"), Status::New);
        assert!(!cmp.passed(true));
        assert_eq!(cmp.changes[0].status, Status::Worse);
        let t = cmp.table(false);
        assert!(
            t.contains("WORSE") && t.contains("MISSING") && t.contains("better") && t.contains("new"),
            "{t}"
        );
    }

    #[test]
    fn identical_scores_pass_and_missing_can_be_allowed() {
        let base = scores(&[("a", "psnr", 30.0), ("b", "rms_px", 0.2)]);
        assert!(compare(&base, &base, &Tolerances::default()).passed(false));
        let cur = scores(&[("a", "psnr", 30.0)]);
        let cmp = compare(&base, &cur, &Tolerances::default());
        assert!(!cmp.passed(false));
        assert!(cmp.passed(true));
    }

    #[test]
    fn every_format_carries_the_verdict() {
        let base = scores(&[("enhance/d/dcp/all/psnr", "psnr", 30.0), ("b<&>", "ssim", 0.9)]);
        let cur = scores(&[("enhance/d/dcp/all/psnr", "psnr", 29.0)]);
        let cmp = compare(&base, &cur, &Tolerances::default());
        let json: serde_json::Value = serde_json::from_str(&cmp.render(ReportFormat::Json, false, false)).unwrap();
        assert_eq!(json["passed"], false);
        assert_eq!(json["counts"]["worse"], 1);
        assert_eq!(json["changes"][0]["change"], -1.0);
        let junit = cmp.render(ReportFormat::Junit, false, false);
        assert!(junit.contains("tests=\"2\" failures=\"2\""), "{junit}");
        assert!(
            junit.contains("classname=\"enhance.d.dcp.all\" name=\"psnr\""),
            "{junit}"
        );
        assert!(
            junit.contains("name=\"b&lt;&amp;&gt;\"") && !junit.contains("b<&>"),
            "{junit}"
        );
        let allowed = cmp.render(ReportFormat::Junit, false, true);
        assert!(
            allowed.contains("failures=\"1\"") && allowed.contains("<skipped"),
            "{allowed}"
        );
        let md = cmp.render(ReportFormat::Markdown, false, false);
        assert!(
            md.starts_with("**Regression gate failed**") && md.contains("| WORSE | `enhance/d/dcp/all/psnr`"),
            "{md}"
        );
        assert_eq!(cmp.render(ReportFormat::Text, false, false), cmp.table(false));
        assert!(ReportFormat::from_name("xml").is_err());
    }

    #[test]
    fn empty_or_malformed_scores_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in [
            ("empty.json", r#"{"scores": {}}"#),
            ("none.json", r#"{"suite": "quick"}"#),
            ("bad.json", r#"{"scores": {"a": {"metric": "psnr"}}}"#),
            ("text.json", "not json"),
        ] {
            let p = dir.path().join(name);
            std::fs::write(&p, text).unwrap();
            let e = read_scores(&p).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }

    #[test]
    fn unknown_metrics_fail_and_bad_files_are_refused() {
        let base = scores(&[("a", "seconds", 1.0)]);
        assert!(!compare(&base, &base, &Tolerances::default()).passed(false));
        assert!(Tolerances::parse("[default]\nabsolut = 1\n", "t").is_err());
        assert!(Tolerances::parse("[default]\nabsolute = -1\n", "t").is_err());
        assert!(Tolerances::parse("[metric.psnrr]\nabsolute = 1\n", "t").is_err());
    }
}
