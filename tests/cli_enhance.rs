//! End-to-end tests of `turbid enhance`: the built binary on small PNG and EXR files written here.

use std::path::Path;
use std::process::{Command, Output};

use turbid_core::Image;

fn turbid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
        .args(args)
        .output()
        .expect("run turbid")
}

fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "turbid failed: {stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "turbid should have failed; stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A small hazy, blue-green-cast RGB image (linear) with texture and dark specks.
fn test_image(w: usize, h: usize, seed: u32) -> Image {
    let mut img = Image::new(w, h, &["R", "G", "B"]);
    let mut s = seed.wrapping_mul(2654435761).wrapping_add(1);
    for y in 0..h {
        for x in 0..w {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            let n = (s % 1000) as f32 / 1000.0;
            let dark = if s.is_multiple_of(23) { 0.05 } else { 1.0 };
            let t = 0.4 + 0.5 * (x as f32 / w as f32);
            let base = (0.3 + 0.4 * n + 0.2 * ((x as f32 / 5.0).sin() * (y as f32 / 7.0).cos())) * dark;
            let j = [base * 0.9, base, base * 0.8];
            let a = [0.2f32, 0.6, 0.7];
            for c in 0..3 {
                img.set(x, y, c, (j[c] * t + a[c] * (1.0 - t)) * [0.6, 1.0, 1.1][c]);
            }
        }
    }
    img
}

fn mean(p: &[f32]) -> f64 {
    p.iter().map(|&v| v as f64).sum::<f64>() / p.len() as f64
}

#[test]
fn list_shows_every_algorithm_with_its_defaults() {
    let out = ok(&turbid(&["enhance", "--list"]));
    for name in [
        "dcp",
        "udcp",
        "red-channel",
        "bianco",
        "grey-world",
        "white-patch",
        "shades-of-grey",
        "clahe",
        "fusion",
        "sea-thru",
        "sun-flicker",
    ] {
        assert!(out.lines().any(|l| l == name), "{name} missing from:\n{out}");
    }
    assert!(out.contains("omega=0.95"), "{out}");
    assert!(out.contains("p=6"), "{out}");
    assert!(out.contains("clip=2"), "{out}");
}

#[test]
fn png_in_png_out_and_exr_in_exr_out() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let img = test_image(48, 40, 1);
    let png = d.join("in.png");
    let exr = d.join("in.exr");
    img.write_png(&png).unwrap();
    img.write_exr(&exr).unwrap();

    // PNG → PNG, DCP: the veiling light is printed.
    let out_png = d.join("out.png");
    let stdout = ok(&turbid(&[
        "enhance",
        "dcp",
        png.to_str().unwrap(),
        "--out",
        out_png.to_str().unwrap(),
    ]));
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["veiling_light"].as_array().unwrap().len(), 3, "{stdout}");
    let back = Image::read(&out_png).unwrap();
    assert_eq!((back.width(), back.height()), (48, 40));

    // EXR → EXR, DCP with a parameter: linear output with the transmission layer.
    let out_exr = d.join("out.exr");
    ok(&turbid(&[
        "enhance",
        "dcp",
        exr.to_str().unwrap(),
        "--out",
        out_exr.to_str().unwrap(),
        "--param",
        "guide=gray",
        "--param",
        "omega=0.9",
    ]));
    let back = Image::read(&out_exr).unwrap();
    let t = back.plane("transmission.T").expect("transmission layer");
    assert!(t.iter().all(|v| (0.0..=1.0).contains(v)));
    assert!(back.plane("dark.D").is_some() && back.plane("R").is_some());

    // EXR → EXR, grey world: the linear means come out equal (the cast removed, no sRGB round trip).
    let gw = d.join("gw.exr");
    let stdout = ok(&turbid(&[
        "enhance",
        "grey-world",
        exr.to_str().unwrap(),
        "--out",
        gw.to_str().unwrap(),
    ]));
    assert!(stdout.contains("illuminant"), "{stdout}");
    let back = Image::read(&gw).unwrap();
    let m: Vec<f64> = ["R", "G", "B"].iter().map(|c| mean(back.plane(c).unwrap())).collect();
    assert!(
        (m[0] / m[1] - 1.0).abs() < 1e-4 && (m[2] / m[1] - 1.0).abs() < 1e-4,
        "{m:?}"
    );

    // The other single-image algorithms run on the PNG.
    for a in [
        "udcp",
        "red-channel",
        "bianco",
        "white-patch",
        "shades-of-grey",
        "clahe",
        "fusion",
    ] {
        let o = d.join(format!("{a}.png"));
        ok(&turbid(&[
            "enhance",
            a,
            png.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ]));
        assert!(o.exists(), "{a}");
    }
}

#[test]
fn sea_thru_reads_the_range_from_the_exr_or_from_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut img = test_image(40, 32, 2);
    let z: Vec<f32> = (0..40 * 32).map(|i| 2.0 + (i / 40) as f32 * 0.2).collect();
    img.push_plane("Z", z.clone()).unwrap();
    let exr = d.join("scene.exr");
    img.write_exr(&exr).unwrap();
    let out = d.join("st.exr");
    ok(&turbid(&[
        "enhance",
        "sea-thru",
        exr.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let back = Image::read(&out).unwrap();
    for l in ["backscatter.R", "illuminant.G", "attenuation.B", "transmission.R"] {
        assert!(back.plane(l).is_some(), "{l} missing: {:?}", back.channel_names());
    }
    // A PNG has no range: --range gives it.
    let png = d.join("scene.png");
    img.write_png(&png).unwrap();
    let e = fails(&turbid(&[
        "enhance",
        "sea-thru",
        png.to_str().unwrap(),
        "--out",
        d.join("x.png").to_str().unwrap(),
    ]));
    assert!(e.contains("range"), "{e}");
    let range = d.join("range.exr");
    Image::from_planes(40, 32, vec![("Z".into(), z)])
        .unwrap()
        .write_exr(&range)
        .unwrap();
    ok(&turbid(&[
        "enhance",
        "sea-thru",
        png.to_str().unwrap(),
        "--range",
        range.to_str().unwrap(),
        "--out",
        d.join("st.png").to_str().unwrap(),
    ]));
}

fn write_sequence(dir: &Path, n: usize, w: usize, h: usize) {
    std::fs::create_dir_all(dir).unwrap();
    for k in 0..n {
        let mut img = test_image(w, h, 7);
        for y in 0..h {
            for x in 0..w {
                let f = 1.0 + 0.2 * ((x as f32 + y as f32) / 9.0 + k as f32 * 1.7).sin();
                for c in 0..3 {
                    let v = img.get(x, y, c);
                    img.set(x, y, c, v * f);
                }
            }
        }
        img.write_png(&dir.join(format!("f{k:02}.png"))).unwrap();
    }
}

#[test]
fn sun_flicker_takes_a_folder_and_homographies() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let seq = d.join("seq");
    write_sequence(&seq, 5, 32, 24);
    let out = d.join("out");
    ok(&turbid(&[
        "enhance",
        "sun-flicker",
        seq.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    for k in 0..5 {
        assert!(out.join(format!("f{k:02}.png")).exists());
    }
    // Explicit identity homographies (a static camera), as a list of files.
    let homs = d.join("h.json");
    let id = "[1,0,0,0,1,0,0,0,1]";
    std::fs::write(&homs, format!("{{\"homographies\": [{id},{id},{id}]}}")).unwrap();
    let files: Vec<String> = (0..3)
        .map(|k| seq.join(format!("f{k:02}.png")).to_str().unwrap().to_string())
        .collect();
    let out2 = d.join("out2");
    let mut args = vec!["enhance", "sun-flicker"];
    args.extend(files.iter().map(|s| s.as_str()));
    args.extend([
        "--out",
        out2.to_str().unwrap(),
        "--homographies",
        homs.to_str().unwrap(),
    ]);
    ok(&turbid(&args));
    assert!(out2.join("f02.png").exists());
    // Wrong count of homographies.
    std::fs::write(&homs, format!("[{id},{id}]")).unwrap();
    let e = fails(&turbid(&args));
    assert!(e.contains("2 homographies for 3 frames"), "{e}");
}

#[test]
fn bad_input_gets_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("o.png");
    let o = out.to_str().unwrap();
    // Unreadable: missing, and not an image.
    let e = fails(&turbid(&[
        "enhance",
        "dcp",
        d.join("nope.png").to_str().unwrap(),
        "--out",
        o,
    ]));
    assert!(e.contains("nope.png"), "{e}");
    // The operating system's error once, though it is both in the message and its source.
    assert_eq!(e.matches("(os error 2)").count(), 1, "{e}");
    let junk = d.join("junk.png");
    std::fs::write(&junk, b"not a png").unwrap();
    let e = fails(&turbid(&["enhance", "dcp", junk.to_str().unwrap(), "--out", o]));
    assert!(e.contains("junk.png") && e.contains("not a readable image"), "{e}");
    // Wrong channel count: a one-channel EXR.
    let mono = d.join("mono.exr");
    Image::from_planes(8, 8, vec![("Y".into(), vec![0.5; 64])])
        .unwrap()
        .write_exr(&mono)
        .unwrap();
    let e = fails(&turbid(&["enhance", "grey-world", mono.to_str().unwrap(), "--out", o]));
    assert!(
        e.contains("mono.exr") && e.contains("R, G, B") && e.contains("1 channel"),
        "{e}"
    );
    // Mismatched sequence sizes.
    let a = d.join("a.png");
    let b = d.join("b.png");
    test_image(16, 12, 1).write_png(&a).unwrap();
    test_image(18, 12, 1).write_png(&b).unwrap();
    let e = fails(&turbid(&[
        "enhance",
        "sun-flicker",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        d.join("seq").to_str().unwrap(),
    ]));
    assert!(
        e.contains("18x12") && e.contains("16x12") && e.contains("one size"),
        "{e}"
    );
    // Unknown algorithm, unknown parameter, bad value.
    let e = fails(&turbid(&["enhance", "dehaze-o-matic", a.to_str().unwrap(), "--out", o]));
    assert!(
        e.contains("unknown algorithm 'dehaze-o-matic'") && e.contains("dcp"),
        "{e}"
    );
    let e = fails(&turbid(&[
        "enhance",
        "dcp",
        a.to_str().unwrap(),
        "--out",
        o,
        "--param",
        "omgea=0.9",
    ]));
    assert!(e.contains("unknown parameter 'omgea'") && e.contains("omega"), "{e}");
    let e = fails(&turbid(&[
        "enhance",
        "dcp",
        a.to_str().unwrap(),
        "--out",
        o,
        "--param",
        "omega=2",
    ]));
    assert!(e.contains("omega") && e.contains("outside"), "{e}");
    let e = fails(&turbid(&[
        "enhance",
        "dcp",
        a.to_str().unwrap(),
        "--out",
        o,
        "--param",
        "omega",
    ]));
    assert!(e.contains("name=value"), "{e}");
    // Output kind.
    let e = fails(&turbid(&[
        "enhance",
        "dcp",
        a.to_str().unwrap(),
        "--out",
        d.join("o.tiff").to_str().unwrap(),
    ]));
    assert!(e.contains(".png or .exr"), "{e}");
}

/// PSNR in dB of two 8-bit images of equal size.
fn psnr8(a: &[u8], b: &[u8]) -> f64 {
    let mse = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    10.0 * (255.0f64.powi(2) / mse).log10()
}

fn read_rgb8(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

/// A haze made by the formation model I = J·t + A·(1 − t) on the encoded values, as published
/// dehazing benchmarks synthesise it: J is a smooth colour field with dark specks every 5 pixels
/// (so the dark-channel prior holds in every 15 × 15 patch), t rises from 0.25 to 0.9 left to
/// right. Working on the encoded values as stored (the default for a PNG), DCP undoes much of
/// the haze; working on linearised values, where the model does not hold, much less. A plain
/// NumPy DCP (`tools/enhance/plain_dcp.py`: the same steps, grey guide, exact guided filter)
/// gains 8.8 dB encoded and 3.2 dB linear on this image; Turbid's defaults gain 7.7 and 2.8.
#[test]
fn dcp_works_on_encoded_values_by_default_and_on_linear_ones_when_asked() {
    let (w, h) = (96usize, 72usize);
    let a = [0.45f32, 0.75, 0.80];
    let (mut clean, mut hazy) = (Vec::new(), Vec::new());
    for y in 0..h {
        for x in 0..w {
            let t = 0.25 + 0.65 * x as f32 / (w - 1) as f32;
            let speck = if x % 5 == 0 && y % 5 == 0 { 0.05 } else { 1.0 };
            for (c, veil) in a.iter().enumerate() {
                let phase = c as f32;
                let j = (0.5 + 0.3 * (x as f32 / 9.0 + phase).sin() * (y as f32 / 7.0 - phase).cos()) * speck;
                clean.push((j * 255.0).round() as u8);
                hazy.push(((j * t + veil * (1.0 - t)) * 255.0).round() as u8);
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("hazy.png");
    turbid_core::image::write_png_rgb8(&input, w, h, &hazy).unwrap();
    let gain = |space: Option<&str>| {
        let out = dir.path().join(format!("dcp-{}.png", space.unwrap_or("default")));
        let mut args = vec![
            "enhance",
            "dcp",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(s) = space {
            args.extend(["--input-space", s]);
        }
        let stdout = ok(&turbid(&args));
        let used: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        (
            psnr8(&read_rgb8(&out), &clean) - psnr8(&hazy, &clean),
            used["input_space"].as_str().unwrap().to_string(),
        )
    };
    let (default, space) = gain(None);
    let (encoded, _) = gain(Some("encoded"));
    let (linear, linear_name) = gain(Some("linear"));
    eprintln!("DCP gain over the input: default {default:.2} dB, encoded {encoded:.2}, linear {linear:.2}");
    assert_eq!((space.as_str(), linear_name.as_str()), ("encoded", "linear"));
    assert_eq!(default, encoded);
    assert!(encoded > 6.5, "DCP on encoded values gains {encoded:.2} dB");
    assert!(encoded > linear + 3.0, "encoded {encoded:.2} dB, linear {linear:.2} dB");
    let o = turbid(&[
        "enhance",
        "dcp",
        input.to_str().unwrap(),
        "--out",
        "x.png",
        "--input-space",
        "srgb",
    ]);
    assert!(fails(&o).contains("encoded, linear"));
}
