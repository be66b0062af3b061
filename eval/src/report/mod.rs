//! The reports of a benchmark run: `report.md` and a self-contained `report.html` (its images
//! and plots are files beside it, under `images/` and `plots/`; a few lines of inline
//! JavaScript sort every table by the column clicked; nothing is fetched from elsewhere).
//!
//! Both hold the same tables: per dataset, every algorithm × metric (mean over all frames,
//! arrows give the better direction), the same means by water type, range, light and light in
//! each water for PSNR and ΔE00, the calibration methods (RMS, parameter errors, re-projection
//! error per depth), the target detection, the timings and the environment. The HTML adds image grids (input,
//! each algorithm's output, truth, heat maps of the ΔE00 of J and of |t̂ − t|) and the plots.

pub mod images;
pub mod plots;

use std::fmt::Write as _;

use crate::results::BenchResults;
use crate::{Direction, Metric};

/// A table: a header row and body rows of cells (text, sort value).
pub struct Table {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows of (shown text, numeric sort key where the cell is a number).
    pub rows: Vec<Vec<(String, Option<f64>)>>,
}

fn num(v: Option<f64>, digits: usize) -> (String, Option<f64>) {
    match v {
        Some(x) if x.is_finite() => (format!("{x:.digits$}"), Some(x)),
        _ => ("–".into(), None),
    }
}

fn digits_of(metric: &str) -> usize {
    match metric {
        "psnr"
        | "ciede2000"
        | "psnr_reflectance"
        | "ciede2000_reflectance"
        | "psnr_flicker_free"
        | "angular_error"
        | "angular_error_map" => 2,
        _ => 4,
    }
}

fn metric_title(name: &str) -> String {
    match Metric::from_name(name) {
        Some(m) => {
            let arrow = if m.direction() == Direction::HigherIsBetter {
                "↑"
            } else {
                "↓"
            };
            let against = m.reference().map(|r| format!(" vs {r}")).unwrap_or_default();
            if m.unit().is_empty() {
                format!("{name}{against} {arrow}")
            } else {
                format!("{name}{against} ({}) {arrow}", m.unit())
            }
        }
        None => name.to_string(),
    }
}

/// The metrics present in a dataset's records, in registry order.
fn metrics_of(results: &BenchResults, dataset: &str) -> Vec<&'static str> {
    Metric::ALL
        .iter()
        .map(|m| m.name())
        .filter(|n| {
            results
                .aggregates
                .iter()
                .any(|a| a.dataset == dataset && a.group_by == "all" && a.metric == *n)
        })
        .collect()
}

fn algorithms_of(results: &BenchResults, dataset: &str) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in results.enhancement.iter().filter(|r| r.dataset == dataset) {
        if !v.contains(&r.algorithm) {
            v.push(r.algorithm.clone());
        }
    }
    v
}

fn mean(results: &BenchResults, ds: &str, alg: &str, by: &str, group: &str, metric: &str) -> Option<f64> {
    results
        .aggregates
        .iter()
        .find(|a| a.dataset == ds && a.algorithm == alg && a.group_by == by && a.group == group && a.metric == metric)
        .map(|a| a.mean)
}

/// Per dataset: algorithm × metric (means over all frames) and seconds per frame.
pub fn headline_tables(results: &BenchResults) -> Vec<(String, Table)> {
    let mut out = Vec::new();
    for d in results.datasets.iter().filter(|d| d.role != "calibration") {
        let metrics = metrics_of(results, &d.name);
        let mut header = vec!["algorithm".to_string()];
        header.extend(metrics.iter().map(|m| metric_title(m)));
        header.push("s / frame".into());
        let rows = algorithms_of(results, &d.name)
            .iter()
            .map(|alg| {
                let mut row = vec![(alg.clone(), None)];
                for m in &metrics {
                    row.push(num(mean(results, &d.name, alg, "all", "all", m), digits_of(m)));
                }
                let secs: Vec<f64> = results
                    .enhancement
                    .iter()
                    .filter(|r| r.dataset == d.name && &r.algorithm == alg)
                    .map(|r| r.seconds)
                    .collect();
                row.push(num(Some(secs.iter().sum::<f64>() / secs.len().max(1) as f64), 4));
                row
            })
            .collect();
        out.push((
            format!("{} ({} frames): mean over all frames", d.name, d.frames),
            Table { header, rows },
        ));
    }
    out
}

/// Per dataset and grouping (water, range, light, light and water) with more than one group:
/// algorithm × group for PSNR and ΔE00.
pub fn group_tables(results: &BenchResults) -> Vec<(String, Table)> {
    let mut out = Vec::new();
    for d in results.datasets.iter().filter(|d| d.role != "calibration") {
        for by in ["water", "range", "light", "light_water"] {
            let mut groups: Vec<String> = Vec::new();
            for a in results
                .aggregates
                .iter()
                .filter(|a| a.dataset == d.name && a.group_by == by)
            {
                if !groups.contains(&a.group) {
                    groups.push(a.group.clone());
                }
            }
            if groups.len() < 2 {
                continue;
            }
            for metric in ["psnr", "ciede2000"] {
                let mut header = vec!["algorithm".to_string()];
                header.extend(groups.iter().cloned());
                let rows = algorithms_of(results, &d.name)
                    .iter()
                    .map(|alg| {
                        let mut row = vec![(alg.clone(), None)];
                        for g in &groups {
                            row.push(num(mean(results, &d.name, alg, by, g, metric), 2));
                        }
                        row
                    })
                    .collect();
                out.push((
                    format!(
                        "{}: {} by {}",
                        d.name,
                        metric_title(metric),
                        if by == "light_water" { "light and water" } else { by }
                    ),
                    Table { header, rows },
                ));
            }
        }
    }
    out
}

/// With `--replicate`: metric × dataset, Kendall's τ-b between the methods' rankings on two
/// spec seeds; `None` without a replicate.
pub fn ranking_table(results: &BenchResults) -> Option<Table> {
    let r = &results.ranking_stability;
    if r.is_empty() {
        return None;
    }
    let mut datasets: Vec<&str> = r.iter().map(|x| x.dataset.as_str()).collect();
    datasets.dedup();
    let mut metrics: Vec<&str> = r.iter().map(|x| x.metric.as_str()).collect();
    metrics.sort();
    metrics.dedup();
    let mut header = vec!["metric".to_string()];
    header.extend(datasets.iter().map(|d| format!("τ on {d}")));
    let rows = metrics
        .iter()
        .map(|m| {
            let mut row = vec![(m.to_string(), None)];
            for d in &datasets {
                let x = r.iter().find(|x| x.dataset == *d && x.metric == *m);
                row.push(match x {
                    Some(x) => (
                        format!(
                            "{:.2}{} ({} methods)",
                            x.kendall_tau,
                            if x.kendall_tau >= RANKING_STABLE_TAU {
                                ""
                            } else {
                                " ✗"
                            },
                            x.methods
                        ),
                        Some(x.kendall_tau),
                    ),
                    None => ("–".into(), None),
                });
            }
            row
        })
        .collect();
    Some(Table { header, rows })
}

/// The τ-b from which a metric's ranking counts as stable across seeds.
pub const RANKING_STABLE_TAU: f64 = 0.8;

const RANKING_TEXT: &str = "Kendall's τ-b between the methods' rankings (mean over all frames) on this seed and on a \
     second spec seed of the same design; ✗ marks τ < 0.8, a ranking that the frames' noise or content \
     can reorder.";

/// Calibration method × error: RMS on the views, re-projection per depth, parameter errors.
pub fn calibration_table(results: &BenchResults) -> Option<Table> {
    if results.calibration.is_empty() {
        return None;
    }
    let mut depths: Vec<f64> = Vec::new();
    for c in &results.calibration {
        for d in &c.per_depth {
            if !depths.iter().any(|x| (x - d.depth_m).abs() < 1e-12) {
                depths.push(d.depth_m);
            }
        }
    }
    depths.sort_by(f64::total_cmp);
    let mut header: Vec<String> = ["dataset", "method", "input", "rms (px) ↓"].map(String::from).to_vec();
    header.extend(depths.iter().map(|d| format!("@{d} m (px) ↓")));
    header.extend(["parameter errors", "s"].map(String::from));
    let rows = results
        .calibration
        .iter()
        .map(|c| {
            let mut row = vec![
                (c.dataset.clone(), None),
                (c.method.clone(), None),
                (c.input.clone(), None),
                num(Some(c.rms_px), 4),
            ];
            for d in &depths {
                row.push(num(
                    c.per_depth
                        .iter()
                        .find(|x| (x.depth_m - d).abs() < 1e-12)
                        .map(|x| x.mean_px),
                    4,
                ));
            }
            let p: Vec<String> = c
                .parameters
                .iter()
                .map(|p| format!("{} {:+.3e}", p.name, p.error))
                .collect();
            row.push((if p.is_empty() { "–".into() } else { p.join(", ") }, None));
            row.push(num(Some(c.seconds), 3));
            row
        })
        .collect();
    Some(Table { header, rows })
}

fn detection_table(results: &BenchResults) -> Option<Table> {
    (!results.detection.is_empty()).then(|| Table {
        header: ["dataset", "detected", "views", "corner RMS (px) ↓", "failures"]
            .map(String::from)
            .to_vec(),
        rows: results
            .detection
            .iter()
            .map(|d| {
                vec![
                    (d.dataset.clone(), None),
                    num(Some(d.detected as f64), 0),
                    num(Some(d.views as f64), 0),
                    num(Some(d.rms_px), 4),
                    (
                        if d.failures.is_empty() {
                            "–".into()
                        } else {
                            d.failures.join("; ")
                        },
                        None,
                    ),
                ]
            })
            .collect(),
    })
}

/// The text above [`noise_table`].
const NOISE_TEXT: &str = "Each frame's relative Monte Carlo noise ρ of I and of J, as its render estimated it from \
    the two halves of its samples (the sidecar's `stats.noise`), and the spp it took; a frame renders until both are \
    at most its spec's `target_noise` or its spp cap is reached. Scores of frames whose ρ is far above a few per cent \
    rank noise as much as the methods.";

const DARK_PRIOR_TEXT: &str = "The dark-channel prior assumes that every patch of the clean image J holds a dark \
    pixel (He, Sun and Tang 2009: in haze-free outdoor images about 90 % of the dark channel's pixels are below \
    25/255). `prior holds` is that fraction for each frame's J over its surface pixels, `input dark channel` the \
    median of the input's dark channel (the haze the prior can see), beside DCP's gain over the input. Where the \
    prior holds and the input's dark channel is well above 0, DCP removes haze and beats the input. Where the \
    fraction is small, bright sand fills the view: DCP takes the scene's own brightness for haze, its t̂ is too low, \
    and it darkens and tints J instead of restoring it. Where the input's dark channel is near 0, the water has \
    taken a channel from I as well as from J (red in oceanic water, whose blue-green light lies outside sRGB's red): \
    DCP reads t̂ ≈ 1 and returns the input, whether or not the prior holds for J, which is why UDCP (Drews et al. \
    2013) leaves red out. Under lamps the formation model I = J·t + A·(1 − t) fails as well: the lamps light the \
    scene unevenly and B is no veiling light A(1 − t).";

/// Per frame of each enhancement dataset scored with DCP: how far the dark-channel prior holds
/// for its J, the haze the prior sees in its input, and DCP's PSNR and ΔE00 against the input's; `None` when no frame has both.
fn dark_prior_table(results: &BenchResults) -> Option<Table> {
    let find = |frame: &crate::results::EnhancementRecord, algorithm: &str| {
        results
            .enhancement
            .iter()
            .find(|r| r.dataset == frame.dataset && r.frame == frame.frame && r.algorithm == algorithm)
    };
    let mut rows = Vec::new();
    for input in results.enhancement.iter().filter(|r| r.algorithm == "input") {
        let (Some(prior), Some(dcp)) = (input.dark_prior, find(input, "dcp")) else {
            continue;
        };
        let gain = |m: &str| Some(dcp.metrics.get(m)? - input.metrics.get(m)?);
        rows.push(vec![
            (input.dataset.clone(), None),
            (input.frame.clone(), None),
            (input.water.clone(), None),
            (input.light.clone(), None),
            num(Some(prior), 2),
            num(input.input_dark_channel, 3),
            num(gain("psnr"), 2),
            num(gain("ciede2000"), 2),
        ]);
    }
    (!rows.is_empty()).then(|| Table {
        header: [
            "dataset",
            "frame",
            "water",
            "light",
            "prior holds",
            "input dark channel",
            "DCP − input PSNR (dB)",
            "DCP − input ΔE00",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    })
}

/// Per dataset with recorded render noise: frames, spp range, and the median and largest ρ of I
/// and of J over its frames.
fn noise_table(results: &BenchResults) -> Option<Table> {
    let mut rows = Vec::new();
    for d in results.datasets.iter().filter(|d| d.role != "calibration") {
        let noise: Vec<_> = results
            .enhancement
            .iter()
            .filter(|r| r.dataset == d.name && r.algorithm == "input")
            .filter_map(|r| r.render_noise.map(|n| (r.frame.as_str(), n)))
            .collect();
        if noise.is_empty() {
            continue;
        }
        let spp = |f: fn(u32, u32) -> u32| noise.iter().map(|(_, n)| n.spp).reduce(f).unwrap_or(0);
        let layer = |get: fn(&crate::results::RenderNoise) -> f64| {
            let mut v: Vec<f64> = noise.iter().map(|(_, n)| get(n)).collect();
            v.sort_by(f64::total_cmp);
            let (median, largest) = (v[v.len() / 2], v[v.len() - 1]);
            let worst = noise.iter().find(|(_, n)| get(n) == largest).map_or("", |(f, _)| *f);
            [
                (format!("{:.1} %", 100.0 * median), Some(median)),
                (format!("{:.1} % ({worst})", 100.0 * largest), Some(largest)),
            ]
        };
        let mut row = vec![
            (d.name.clone(), None),
            (noise.len().to_string(), Some(noise.len() as f64)),
            (format!("{}–{}", spp(u32::min), spp(u32::max)), None),
        ];
        row.extend(layer(|n| n.image));
        row.extend(layer(|n| n.clean));
        rows.push(row);
    }
    (!rows.is_empty()).then(|| Table {
        header: [
            "dataset",
            "frames",
            "spp",
            "median ρ I",
            "largest ρ I",
            "median ρ J",
            "largest ρ J",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    })
}

fn timing_table(results: &BenchResults) -> Table {
    let t = &results.timings;
    let mut rows: Vec<Vec<(String, Option<f64>)>> = [
        ("total", t.total_s),
        ("rendering", t.render_s),
        ("enhancement (load, run, score)", t.enhancement_s),
        ("calibration", t.calibration_s),
        ("plots", t.report_s),
    ]
    .iter()
    .map(|(k, v)| vec![(k.to_string(), None), num(Some(*v), 3)])
    .collect();
    for (k, v) in &t.per_algorithm_s {
        rows.push(vec![(format!("  {k}"), None), num(Some(*v), 3)]);
    }
    Table {
        header: vec!["stage / algorithm".into(), "seconds".into()],
        rows,
    }
}

fn environment_rows(results: &BenchResults) -> Vec<(String, String)> {
    let e = &results.environment;
    vec![
        ("suite".into(), results.suite.clone()),
        ("turbid".into(), e.turbid_version.clone()),
        ("git commit".into(), e.git_commit.clone()),
        ("machine".into(), format!("{} ({}, {})", e.hostname, e.os, e.cpu)),
        ("CPUs / threads".into(), format!("{} / {}", e.cpus, e.threads)),
        ("started (Unix s)".into(), e.started_unix_s.to_string()),
    ]
}

fn md_table(t: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", t.header.join(" | "));
    let _ = writeln!(s, "|{}|", vec!["---"; t.header.len()].join("|"));
    for r in &t.rows {
        let cells: Vec<String> = r.iter().map(|(c, _)| c.replace('|', "\\|")).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    s
}

/// Which values the algorithms worked on, for the report's first paragraph.
fn input_space_sentence(space: &str) -> String {
    match space {
        "encoded" => "The algorithms worked on sRGB-encoded values, as their published implementations \
                      take 8-bit images; their outputs were decoded to linear before scoring."
            .into(),
        _ => "The algorithms worked on linear radiance (the EXR's I), where the formation model \
              I = J·t + A·(1 − t) holds; `--input-space encoded` gives them sRGB values instead."
            .into(),
    }
}

/// `report.md`.
pub fn markdown(results: &BenchResults) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Turbid benchmark: suite `{}`\n", results.suite);
    let _ = writeln!(
        s,
        "Scores against exact ground truth (mean over frames; ↑ higher is better, ↓ lower). Each column \
         names its reference: `vs J`, the clean layer (what dehazing restores), or `vs ρ`, the reflectance \
         under a white, uniform illuminant after one exposure scalar (what colour restoration aims at). \
         `input` is the degraded image itself; `oracle` inverts the formation model with the true \
         transmission and backscatter, Ĵ = (I − B) / t, a check of the truth layers and the metrics \
         (below 40 dB PSNR on a frame it is listed as a failure). {} Open `report.html` for image grids and sortable tables.\n",
        input_space_sentence(&results.input_space)
    );
    for (title, t) in headline_tables(results) {
        let _ = writeln!(s, "## {title}\n\n{}", md_table(&t));
    }
    if let Some(t) = noise_table(results) {
        let _ = writeln!(
            s,
            "## Monte Carlo noise of the frames\n\n{NOISE_TEXT}\n\n{}",
            md_table(&t)
        );
    }
    if let Some(t) = dark_prior_table(results) {
        let _ = writeln!(
            s,
            "## Where the dark-channel prior holds\n\n{DARK_PRIOR_TEXT}\n\n{}",
            md_table(&t)
        );
    }
    if let Some(t) = ranking_table(results) {
        let _ = writeln!(
            s,
            "## Ranking stability across seeds\n\n{RANKING_TEXT}\n\n{}",
            md_table(&t)
        );
    }
    if let Some(t) = calibration_table(results) {
        let _ = writeln!(
            s,
            "## Calibration: method × error (multi-depth re-projection, mean px per plane)\n\n{}",
            md_table(&t)
        );
        for c in &results.calibration {
            let _ = writeln!(s, "- `{}`: {}", c.method, c.note);
        }
        let _ = writeln!(s);
    }
    if let Some(t) = detection_table(results) {
        let _ = writeln!(s, "## Target detection\n\n{}", md_table(&t));
    }
    for (title, t) in group_tables(results) {
        let _ = writeln!(s, "## {title}\n\n{}", md_table(&t));
    }
    if !results.plots.is_empty() {
        let _ = writeln!(s, "## Plots\n");
        for (title, file) in &results.plots {
            let _ = writeln!(s, "![{title}]({file})\n");
        }
    }
    let _ = writeln!(s, "## Timings\n\n{}", md_table(&timing_table(results)));
    let _ = writeln!(s, "## Environment\n");
    for (k, v) in environment_rows(results) {
        let _ = writeln!(s, "- {k}: {v}");
    }
    if !results.failures.is_empty() {
        let _ = writeln!(s, "\n## Failures ({})\n", results.failures.len());
        for f in &results.failures {
            let _ = writeln!(s, "- {f}");
        }
    }
    s
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Escapes Markdown-flavoured text for HTML, with `code` spans as `<code>`.
fn esc_prose(s: &str) -> String {
    esc(s)
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            if i % 2 == 1 {
                format!("<code>{part}</code>")
            } else {
                part.to_string()
            }
        })
        .collect()
}

fn html_table(t: &Table) -> String {
    let mut s = String::from("<table class=\"sortable\"><thead><tr>");
    for h in &t.header {
        let _ = write!(s, "<th title=\"click to sort\">{}</th>", esc(h));
    }
    s.push_str("</tr></thead><tbody>");
    for r in &t.rows {
        s.push_str("<tr>");
        for (text, v) in r {
            match v {
                Some(x) => {
                    let _ = write!(s, "<td class=\"n\" data-v=\"{x}\">{}</td>", esc(text));
                }
                None => {
                    let _ = write!(s, "<td>{}</td>", esc(text));
                }
            }
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>\n");
    s
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:24px;color:#222;max-width:1400px}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:8px 0;font-size:13px}th,td{border:1px solid #ccc;padding:3px 7px}\
th{background:#eef;cursor:pointer;user-select:none}th.asc::after{content:' ▲'}th.desc::after{content:' ▼'}\
td.n{text-align:right;font-variant-numeric:tabular-nums}tr:nth-child(even){background:#fafafa}\
.grid{display:flex;flex-wrap:wrap;gap:6px;align-items:flex-start}\
figure{margin:0;text-align:center;font-size:11px}figure img{width:160px;image-rendering:pixelated;display:block}\
.plots{display:flex;flex-wrap:wrap;gap:8px}.plots img{width:660px;max-width:100%}.muted{color:#666;font-size:13px}";

const SCRIPT: &str = "document.querySelectorAll('table.sortable').forEach(function(table){\
var ths=table.tHead.rows[0].cells;Array.prototype.forEach.call(ths,function(th,idx){\
th.addEventListener('click',function(){var asc=!th.classList.contains('asc');\
Array.prototype.forEach.call(ths,function(h){h.classList.remove('asc','desc');});\
th.classList.add(asc?'asc':'desc');var body=table.tBodies[0];var rows=Array.prototype.slice.call(body.rows);\
function key(r){var c=r.cells[idx];if(!c)return '';var v=c.getAttribute('data-v');\
if(v!==null){var x=parseFloat(v);return isNaN(x)?Infinity:x;}return c.textContent;}\
rows.sort(function(a,b){var x=key(a),y=key(b);var d=(typeof x==='number'&&typeof y==='number')?x-y:\
String(x).localeCompare(String(y));return asc?d:-d;});rows.forEach(function(r){body.appendChild(r);});});});});";

fn figure(src: &str, caption: &str) -> String {
    format!(
        "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
        esc(src),
        esc(caption),
        esc(caption)
    )
}

/// `report.html`.
pub fn html(results: &BenchResults) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><link rel=\"icon\" href=\"data:,\">\
         <title>Turbid benchmark: {suite}</title><style>{STYLE}</style></head><body>\n\
         <h1>Turbid benchmark: suite <code>{suite}</code></h1>\n<p class=\"muted\">Scores against exact ground truth (each column names its reference: vs J, the clean layer, \
         what dehazing restores; vs ρ, the reflectance under a white, uniform illuminant after one exposure scalar, \
         what colour restoration aims at), \
         mean over frames; ↑ higher is better, ↓ lower. <code>input</code> is the degraded image itself; \
         <code>oracle</code> inverts the formation model with the true transmission and backscatter, \
         Ĵ = (I − B) / t, a check of the truth layers and the metrics (below 40 dB PSNR on a frame it \
         is listed as a failure). {space} Click a column to sort.</p>\n",
        suite = esc(&results.suite),
        space = esc_prose(&input_space_sentence(&results.input_space))
    );
    for (title, t) in headline_tables(results) {
        let _ = write!(s, "<h2>{}</h2>\n{}", esc(&title), html_table(&t));
    }
    if let Some(t) = noise_table(results) {
        let _ = write!(
            s,
            "<h2 id=\"noise\">Monte Carlo noise of the frames</h2>\n<p class=\"muted\">{}</p>\n{}",
            esc_prose(NOISE_TEXT),
            html_table(&t)
        );
    }
    if let Some(t) = dark_prior_table(results) {
        let _ = write!(
            s,
            "<h2 id=\"dark-prior\">Where the dark-channel prior holds</h2>\n<p class=\"muted\">{}</p>\n{}",
            esc_prose(DARK_PRIOR_TEXT),
            html_table(&t)
        );
    }
    if let Some(t) = ranking_table(results) {
        let _ = write!(
            s,
            "<h2 id=\"ranking\">Ranking stability across seeds</h2>\n<p class=\"muted\">{}</p>\n{}",
            esc(RANKING_TEXT),
            html_table(&t)
        );
    }
    if let Some(t) = calibration_table(results) {
        let _ = write!(
            s,
            "<h2 id=\"calibration\">Calibration: method × error</h2>\n<p class=\"muted\">RMS on the calibration views and mean multi-depth \
             re-projection error per plane (true rays onto planes, projected through the estimate after one rigid refit).</p>\n{}<ul>",
            html_table(&t)
        );
        for c in &results.calibration {
            let _ = write!(s, "<li><code>{}</code>: {}</li>", esc(&c.method), esc(&c.note));
        }
        s.push_str("</ul>\n");
    }
    if let Some(t) = detection_table(results) {
        let _ = write!(s, "<h2>Target detection</h2>\n{}", html_table(&t));
    }
    if !results.plots.is_empty() {
        s.push_str("<h2 id=\"plots\">Plots</h2>\n<div class=\"plots\">");
        for (title, file) in &results.plots {
            let _ = write!(s, "<img src=\"{}\" alt=\"{}\">", esc(file), esc(title));
        }
        s.push_str("</div>\n");
    }
    if !results.showcase.is_empty() {
        let _ = write!(
            s,
            "<h2 id=\"images\">Images</h2>\n<p class=\"muted\">Per frame: the input I, the clean image J and the true transmission t; \
             then per algorithm its output, the per-pixel ΔE00 against J (viridis, 0 to {} ΔE00) and, where it \
             estimates t, |t̂ − t| (0 to {}).</p>\n",
            images::J_ERROR_FULL_SCALE,
            images::T_ERROR_FULL_SCALE
        );
        for f in &results.showcase {
            let _ = write!(
                s,
                "<h3>{} / {} <span class=\"muted\">{}</span></h3>\n<div class=\"grid\">{}{}{}</div>\n<div class=\"grid\">",
                esc(&f.dataset),
                esc(&f.frame),
                esc(&f.caption),
                figure(&f.input, "input I"),
                figure(&f.clean, "truth J"),
                figure(&f.transmission, "truth t")
            );
            for a in &f.algorithms {
                s.push_str(&figure(&a.image, &a.algorithm));
                s.push_str(&figure(&a.j_error, &format!("{} ΔE00", a.algorithm)));
                if let Some(t) = &a.t_error {
                    s.push_str(&figure(t, &format!("{} |t̂−t|", a.algorithm)));
                }
            }
            s.push_str("</div>\n");
        }
    }
    for (title, t) in group_tables(results) {
        let _ = write!(s, "<h2>{}</h2>\n{}", esc(&title), html_table(&t));
    }
    let _ = write!(s, "<h2>Timings</h2>\n{}", html_table(&timing_table(results)));
    s.push_str("<h2>Environment</h2>\n<table><tbody>");
    for (k, v) in environment_rows(results) {
        let _ = write!(s, "<tr><th>{}</th><td>{}</td></tr>", esc(&k), esc(&v));
    }
    s.push_str("</tbody></table>\n");
    if !results.failures.is_empty() {
        let _ = write!(s, "<h2>Failures ({})</h2>\n<ul>", results.failures.len());
        for f in &results.failures {
            let _ = write!(s, "<li>{}</li>", esc(f));
        }
        s.push_str("</ul>\n");
    }
    let _ = write!(s, "<script>{SCRIPT}</script>\n</body></html>\n");
    s
}

/// The headline numbers as plain text for a terminal: algorithm × the main metrics of every
/// non-calibration dataset and calibration method × error at depth.
pub fn terminal_summary(results: &BenchResults) -> String {
    let mut s = String::new();
    for (title, t) in headline_tables(results) {
        let _ = writeln!(s, "{title}\n{}", md_table(&t));
    }
    if let Some(t) = calibration_table(results) {
        let _ = writeln!(s, "calibration\n{}", md_table(&t));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prose_code_spans_become_code_elements() {
        assert_eq!(esc_prose("a `x<y` b `c`"), "a <code>x&lt;y</code> b <code>c</code>");
    }
}
