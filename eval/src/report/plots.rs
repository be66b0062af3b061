//! The report's plots, as SVG (plotters' SVG backend: no fonts or system libraries needed):
//! a metric against the camera range and against the water type (one line per algorithm, from
//! the group means), and the calibration's multi-depth re-projection error against depth (one
//! line per method, both axes logarithmic).

use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;

use crate::RunError;
use crate::results::BenchResults;

fn colour(i: usize) -> RGBColor {
    // Okabe & Ito's colour-blind-safe palette, then greys.
    const C: [(u8, u8, u8); 8] = [
        (0, 114, 178),
        (230, 159, 0),
        (0, 158, 115),
        (213, 94, 0),
        (204, 121, 167),
        (86, 180, 233),
        (240, 228, 66),
        (0, 0, 0),
    ];
    let (r, g, b) = C[i % C.len()];
    if i < C.len() {
        RGBColor(r, g, b)
    } else {
        let v = (60 + 25 * (i - C.len())).min(200) as u8;
        RGBColor(v, v, v)
    }
}

/// Named lines: (label, points).
type Series = Vec<(String, Vec<(f64, f64)>)>;

fn plot_err<E: std::fmt::Debug>(e: E) -> RunError {
    RunError::Plot(format!("{e:?}"))
}

/// One line per series over x; `x_names` labels integer x positions (categorical axis).
struct LinePlot<'a> {
    title: String,
    x_desc: &'a str,
    y_desc: String,
    series: Series,
    x_names: Option<Vec<String>>,
    log: bool,
    /// Points only, no lines (a scatter of frames).
    scatter: bool,
}

fn draw(p: &LinePlot, path: &Path) -> Result<(), RunError> {
    let pts = p.series.iter().flat_map(|(_, v)| v.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() || !y0.is_finite() {
        return Err(RunError::Plot(format!("{}: no points", p.title)));
    }
    let root = SVGBackend::new(path, (760, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64);
    let legend = |chart_series: &mut dyn FnMut(usize, &str, RGBColor) -> Result<(), RunError>| -> Result<(), RunError> {
        for (i, (name, _)) in p.series.iter().enumerate() {
            chart_series(i, name, colour(i))?;
        }
        Ok(())
    };
    if p.log {
        let (lx0, lx1) = (x0 * 0.8, x1 * 1.25);
        let (ly0, ly1) = ((y0.max(1e-6)) * 0.5, y1.max(1e-5) * 2.0);
        let mut chart = builder
            .build_cartesian_2d((lx0..lx1).log_scale(), (ly0..ly1).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(p.x_desc)
            .y_desc(&p.y_desc)
            .draw()
            .map_err(plot_err)?;
        legend(&mut |i, name, c| {
            let v = &p.series[i].1;
            let v: Vec<(f64, f64)> = v.iter().map(|&(x, y)| (x, y.max(ly0))).collect();
            chart
                .draw_series(LineSeries::new(v.clone(), c.stroke_width(2)))
                .map_err(plot_err)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            chart
                .draw_series(v.into_iter().map(|q| Circle::new(q, 3, c.filled())))
                .map_err(plot_err)?;
            Ok(())
        })?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)?;
    } else {
        let pad_x = if x1 > x0 { 0.08 * (x1 - x0) } else { 0.5 };
        let pad_y = if y1 > y0 { 0.1 * (y1 - y0) } else { 0.5 };
        let mut chart = builder
            .build_cartesian_2d((x0 - pad_x)..(x1 + pad_x), (y0 - pad_y)..(y1 + pad_y))
            .map_err(plot_err)?;
        let names = p.x_names.clone();
        let fmt = move |x: &f64| match &names {
            Some(n) => {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    n.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
            None => format!("{x:.2}"),
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(p.x_desc).y_desc(&p.y_desc).x_label_formatter(&fmt);
        if let Some(n) = &p.x_names {
            mesh.x_labels(n.len().max(2) * 4 - 3);
        }
        mesh.draw().map_err(plot_err)?;
        legend(&mut |i, name, c| {
            let v = p.series[i].1.clone();
            let line = if p.scatter { Vec::new() } else { v.clone() };
            chart
                .draw_series(LineSeries::new(line, c.stroke_width(2)))
                .map_err(plot_err)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            chart
                .draw_series(v.into_iter().map(|q| Circle::new(q, 3, c.filled())))
                .map_err(plot_err)?;
            Ok(())
        })?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(if p.scatter {
                SeriesLabelPosition::LowerMiddle
            } else {
                SeriesLabelPosition::UpperRight
            })
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn enhancement_datasets(results: &BenchResults) -> Vec<&str> {
    results
        .datasets
        .iter()
        .filter(|d| d.role == "enhancement")
        .map(|d| d.name.as_str())
        .collect()
}

/// A scatter of every frame of dataset `ds`: each algorithm's PSNR gain over the input against
/// the frame's visibility ΣY(D) / ΣY(I); `None` when no frame has both.
fn gain_vs_visibility(results: &BenchResults, ds: &str, out: &Path) -> Result<Option<(String, String)>, RunError> {
    let records: Vec<_> = results.enhancement.iter().filter(|r| r.dataset == ds).collect();
    let input: BTreeMap<&str, f64> = records
        .iter()
        .filter(|r| r.algorithm == crate::runner::enhancement::INPUT)
        .filter_map(|r| Some((r.frame.as_str(), *r.metrics.get("psnr")?)))
        .collect();
    let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for r in &records {
        if r.algorithm == crate::runner::enhancement::INPUT || r.algorithm == crate::runner::enhancement::ORACLE {
            continue;
        }
        if let (Some(v), Some(p), Some(base)) = (r.visibility, r.metrics.get("psnr"), input.get(r.frame.as_str())) {
            series.entry(r.algorithm.clone()).or_default().push((v, p - base));
        }
    }
    if series.is_empty() {
        return Ok(None);
    }
    let title = format!("{ds}: PSNR gain over the input vs visibility");
    let file = format!("plots/{ds}-psnr-gain-vs-visibility.svg");
    draw(
        &LinePlot {
            title: title.clone(),
            x_desc: "visibility ΣY(D) / ΣY(I) over the surface",
            y_desc: "PSNR gain over the input (dB)".into(),
            series: series.into_iter().collect(),
            x_names: None,
            log: false,
            scatter: true,
        },
        &out.join(&file),
    )?;
    Ok(Some((title, file)))
}

/// Writes every plot under `out/plots/`; returns (title, path relative to `out`).
pub fn write_plots(results: &BenchResults, out: &Path) -> Result<Vec<(String, String)>, RunError> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(|e| RunError::io(&dir, e))?;
    let mut written = Vec::new();
    for ds in enhancement_datasets(results) {
        for metric in ["psnr", "ciede2000"] {
            let unit = crate::Metric::from_name(metric).map_or("", |m| m.unit());
            for by in ["range", "water"] {
                // algorithm → (group, mean), in the order groups first appear in the frames.
                let mut groups: Vec<String> = Vec::new();
                for r in results.enhancement.iter().filter(|r| r.dataset == ds) {
                    let g = match by {
                        "range" => r.range_m.map(crate::results::range_label),
                        _ => (r.water != "-").then(|| r.water.clone()),
                    };
                    if let Some(g) = g
                        && !groups.contains(&g)
                    {
                        groups.push(g);
                    }
                }
                if groups.len() < 2 {
                    continue;
                }
                if by == "range" {
                    groups.sort_by(|a, b| {
                        let num = |s: &str| s.trim_end_matches(" m").parse::<f64>().unwrap_or(0.0);
                        num(a).total_cmp(&num(b))
                    });
                }
                let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
                for a in results
                    .aggregates
                    .iter()
                    .filter(|a| a.dataset == ds && a.group_by == by && a.metric == metric)
                {
                    let Some(gi) = groups.iter().position(|g| *g == a.group) else {
                        continue;
                    };
                    let x = if by == "range" {
                        a.group.trim_end_matches(" m").parse::<f64>().unwrap_or(gi as f64)
                    } else {
                        gi as f64
                    };
                    series.entry(a.algorithm.clone()).or_default().push((x, a.mean));
                }
                for v in series.values_mut() {
                    v.sort_by(|a, b| a.0.total_cmp(&b.0));
                }
                let title = format!("{ds}: {metric} vs {by}");
                let file = format!("plots/{ds}-{}-vs-{by}.svg", metric.replace(':', "-"));
                draw(
                    &LinePlot {
                        title: title.clone(),
                        x_desc: if by == "range" {
                            "camera range (m)"
                        } else {
                            "water type"
                        },
                        y_desc: if unit.is_empty() {
                            metric.to_string()
                        } else {
                            format!("{metric} ({unit})")
                        },
                        series: series.into_iter().collect(),
                        x_names: (by == "water").then_some(groups),
                        log: false,
                        scatter: false,
                    },
                    &out.join(&file),
                )?;
                written.push((title, file));
            }
        }
    }
    for ds in enhancement_datasets(results) {
        if let Some(w) = gain_vs_visibility(results, ds, out)? {
            written.push(w);
        }
    }
    let mut by_dataset: BTreeMap<&str, Series> = BTreeMap::new();
    for c in &results.calibration {
        by_dataset.entry(&c.dataset).or_default().push((
            c.method.clone(),
            c.per_depth.iter().map(|d| (d.depth_m, d.mean_px)).collect(),
        ));
    }
    for (ds, series) in by_dataset {
        let title = format!("{ds}: re-projection error vs depth");
        let file = format!("plots/{ds}-reprojection-vs-depth.svg");
        draw(
            &LinePlot {
                title: title.clone(),
                x_desc: "plane distance (m)",
                y_desc: "mean re-projection error (px)".into(),
                series,
                x_names: None,
                log: true,
                scatter: false,
            },
            &out.join(&file),
        )?;
        written.push((title, file));
    }
    Ok(written)
}
