//! The bounded fuzz run of CI: a few thousand mutations of the shipped scenes (a number replaced
//! by NaN, an infinity, 3e38, 1e-30, …; a list lengthened; a key removed), each parsed and built,
//! and one in eight that builds rendered at 8 × 6 pixels and 1 spp. Every mutation must either be
//! refused with an error or build; none may panic, and every rendered layer must be free of NaN
//! and of infinities outside `Z` (the NaN census of the renders). The cargo-fuzz targets in
//! `fuzz/` run the same harness without bounds.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use toml::Value;
use turbid_render::build::{build_scene, parse_description};
use turbid_render::render::{RenderOptions, render};

/// Mutations of a shipped scene: 200, or 20 for the scenes whose build alone takes a tenth of a
/// second (wave spectra, Preetham sky, circle-grid rasters); `TURBID_MUTATIONS` multiplies them
/// (a longer local run).
fn mutations_of(path: &Path) -> u64 {
    let slow = [
        "calib-circles",
        "calib-charuco",
        "sun-jonswap-preetham",
        "sun-waves-8m",
        "sun-waves",
    ];
    let stem = path.file_stem().unwrap().to_string_lossy();
    let n = if slow.contains(&stem.as_ref()) { 20 } else { 200 };
    n * std::env::var("TURBID_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1)
}

const NASTY_FLOATS: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    3e38,
    -3e38,
    1e38,
    1e21,
    1e10,
    1e-30,
    -1e-30,
    0.9999999,
    1.0000001,
    179.99999,
];
const NASTY_INTEGERS: [i64; 6] = [0, -1, 4097, 1 << 32, i64::MAX, i64::MIN];

/// SplitMix64: a deterministic stream per mutation.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Paths (table keys and array indices) of every node, depth first.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn nodes(v: &Value, path: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(path.clone());
    match v {
        Value::Table(t) => {
            for (k, c) in t {
                path.push(Step::Key(k.clone()));
                nodes(c, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                path.push(Step::Index(i));
                nodes(c, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match (s, v) {
        (Step::Key(k), Value::Table(t)) => t.get_mut(k).unwrap(),
        (Step::Index(i), Value::Array(a)) => &mut a[*i],
        _ => unreachable!(),
    })
}

/// One mutation of `scene`: most often a number replaced (by a nasty value, or scaled, so that
/// many mutations still build and render), else a list, a table or any node changed.
fn mutate(scene: &Value, rng: &mut Rng) -> Value {
    let mut v = scene.clone();
    let mut all = Vec::new();
    nodes(&v, &mut Vec::new(), &mut all);
    let numbers: Vec<&Vec<Step>> = all
        .iter()
        .filter(|p| matches!(at(&mut scene.clone(), p), Value::Float(_) | Value::Integer(_)))
        .collect();
    if !numbers.is_empty() && rng.below(10) < 7 {
        let path = numbers[rng.below(numbers.len())].clone();
        let node = at(&mut v, &path);
        *node = match (rng.below(3), &*node) {
            (0, Value::Float(x)) => Value::Float(x * [0.5, 2.0, -1.0, 10.0][rng.below(4)]),
            (0, Value::Integer(i)) => Value::Integer(i.saturating_mul([2, -1, 3][rng.below(3)])),
            (1, _) if rng.below(4) == 0 => Value::Integer(NASTY_INTEGERS[rng.below(NASTY_INTEGERS.len())]),
            _ => Value::Float(NASTY_FLOATS[rng.below(NASTY_FLOATS.len())]),
        };
        return v;
    }
    let path = all[rng.below(all.len())].clone();
    let node = at(&mut v, &path);
    match (rng.below(5), &mut *node) {
        (0..=2, Value::Float(_) | Value::Integer(_)) => {
            *node = if rng.below(4) == 0 {
                Value::Integer(NASTY_INTEGERS[rng.below(NASTY_INTEGERS.len())])
            } else {
                Value::Float(NASTY_FLOATS[rng.below(NASTY_FLOATS.len())])
            };
        }
        (_, Value::Array(a)) if !a.is_empty() => {
            if rng.below(2) == 0 {
                let last = a[a.len() - 1].clone();
                a.push(last);
            } else {
                a.pop();
            }
        }
        (_, Value::Table(t)) if !t.is_empty() => {
            let key = t.keys().nth(rng.below(t.len())).unwrap().clone();
            t.remove(&key);
        }
        (3, _) => *node = Value::Float(NASTY_FLOATS[rng.below(NASTY_FLOATS.len())]),
        _ => *node = Value::String("nonsense".into()),
    }
    v
}

/// Makes a shipped scene cheap to build and render before it is mutated: 8 × 6 pixels, 1 spp,
/// 1000 photons, coarse meshes and caustics.
fn shrink(v: &mut Value) {
    if let Value::Table(t) = v {
        for (k, c) in t.iter_mut() {
            match (k.as_str(), &mut *c) {
                ("resolution", Value::Integer(r)) => *r = (*r).min(8),
                ("resolution", Value::Array(a)) => *a = vec![Value::Integer(8), Value::Integer(6)],
                ("spp", Value::Integer(n)) => *n = 1,
                ("count", Value::Integer(n)) => *n = (*n).min(4),
                ("cells", Value::Integer(n)) => *n = 4,
                ("levels", Value::Integer(n)) => *n = 2,
                ("photons_per_cell", Value::Integer(n)) => *n = 1,
                ("max_wave_index", Value::Integer(n)) => *n = (*n).min(8),
                _ => shrink(c),
            }
        }
    } else if let Value::Array(a) = v {
        a.iter_mut().for_each(shrink);
    }
    if let Value::Table(t) = v
        && let Some(Value::Table(r)) = t.get_mut("render")
    {
        r.insert(
            "resolution".into(),
            Value::Array(vec![Value::Integer(8), Value::Integer(6)]),
        );
        r.insert("spp".into(), Value::Integer(1));
        r.remove("target_noise");
        if r.contains_key("estimator") {
            r.insert("photons".into(), Value::Integer(1000));
        }
    }
}

fn shipped_scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// The first sample that is NaN, or infinite outside `Z`.
fn non_finite(img: &turbid_core::Image) -> Option<(String, f32)> {
    img.channel_names().iter().enumerate().find_map(|(c, name)| {
        img.plane_at(c)
            .iter()
            .find(|v| v.is_nan() || (v.is_infinite() && !(name == "Z" && **v == f32::INFINITY)))
            .map(|v| (name.clone(), *v))
    })
}

/// Parses, builds and (when `render_it`) renders one scene text; `Err` names a panic or a
/// non-finite sample.
fn exercise(text: &str, path: &Path, render_it: bool) -> Result<bool, String> {
    let run = || -> Result<bool, String> {
        let Ok(desc) = parse_description(text, path) else {
            return Ok(false);
        };
        if build_scene(&desc, path).is_err() {
            return Ok(false);
        }
        if render_it {
            // A mutation may drop `[render]` (the defaults are 320 × 240 at 64 spp) or raise its
            // photons: render at most 8 × 6 pixels, 1 spp and 1000 photons whatever it did.
            let mut small = desc.clone();
            let [w, h] = small.render.resolution;
            small.render.resolution = [w.min(8), h.min(6)];
            small.render.spp = small.render.spp.min(1);
            small.render.target_noise = None;
            small.render.photons = small.render.photons.min(1000);
            let Ok(scene) = build_scene(&small, path) else {
                return Ok(true);
            };
            let options = RenderOptions::from_section(&small.render, Some(1), false);
            if let Ok(frame) = render(&scene, &options)
                && let Some((layer, v)) = non_finite(&frame.image)
            {
                return Err(format!("layer {layer} holds {v}"));
            }
        }
        Ok(true)
    };
    catch_unwind(AssertUnwindSafe(run)).unwrap_or_else(|p| {
        let m = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(format!("panicked: {m}"))
    })
}

#[test]
fn mutated_shipped_scenes_are_refused_or_built_never_a_panic_or_nan() {
    let start = std::time::Instant::now();
    let (mut built, mut total) = (0, 0);
    let mut failures = Vec::new();
    // `TURBID_MUTATION_SCENE=reef` limits a local run to the scenes whose name holds it.
    let only = std::env::var("TURBID_MUTATION_SCENE").unwrap_or_default();
    for path in shipped_scenes()
        .into_iter()
        .filter(|p| p.to_string_lossy().contains(&only))
    {
        let scene_start = std::time::Instant::now();
        let mut base: Value = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        shrink(&mut base);
        let base_text = toml::to_string(&base).unwrap();
        assert!(
            exercise(&base_text, &path, true).unwrap(),
            "{}: the shrunk scene must build",
            path.display()
        );
        for k in 0..mutations_of(&path) {
            let mut rng = Rng(k.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ path.to_string_lossy().len() as u64);
            let mut v = base.clone();
            for _ in 0..1 + rng.below(3) {
                v = mutate(&v, &mut rng);
            }
            let Ok(text) = toml::to_string(&v) else { continue };
            total += 1;
            let t = std::time::Instant::now();
            let result = exercise(&text, &path, k % 8 == 0);
            if t.elapsed().as_secs_f64() > 1.0 {
                eprintln!(
                    "{} mutation {k}: {:.1} s\n{text}",
                    path.display(),
                    t.elapsed().as_secs_f64()
                );
            }
            match result {
                Ok(b) => built += b as u32,
                Err(e) => failures.push(format!("{} mutation {k}: {e}\n{text}", path.display())),
            }
        }
        eprintln!("{}: {:.2} s", path.display(), scene_start.elapsed().as_secs_f64());
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n---\n")
    );
    // Not vacuous: both refusals and builds occur.
    assert!(built > 0 && built < total, "{built} of {total} built");
    eprintln!(
        "{total} mutations, {built} built, {:.1} s",
        start.elapsed().as_secs_f64()
    );
}
