//! A floating-point image of named planes, with EXR and PNG input/output.
//!
//! Turbid keeps every image as separate `f32` planes (one per channel), each named as an EXR
//! channel is named: `R`, `G`, `B` for the default layer and `layer.R`, `layer.G`, ... for the
//! others (`direct.R`, `normal.X`, `Z`). This is exactly the single-part, dotted-name layout that
//! Blender, Nuke, OpenImageIO and Python's `OpenEXR` read as layers.
//!
//! Pixel (x, y) is column x, row y, with (0, 0) the top-left pixel and rows running downwards,
//! as in OpenCV and in image files. Pixel centres are at (x + 0.5, y + 0.5).

use std::path::Path;

use crate::color;
use crate::error::CoreError;

/// A `width` × `height` image whose channels are named, planar `f32` buffers.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: usize,
    height: usize,
    names: Vec<String>,
    planes: Vec<Vec<f32>>,
}

impl Image {
    /// An image with the given channel names, every sample zero.
    pub fn new(width: usize, height: usize, names: &[&str]) -> Self {
        Self {
            width,
            height,
            names: names.iter().map(|s| s.to_string()).collect(),
            planes: names.iter().map(|_| vec![0.0; width * height]).collect(),
        }
    }

    /// An `R,G,B` image from interleaved RGB samples (row-major, 3 per pixel).
    ///
    /// Returns an error if `rgb.len() != 3 * width * height`.
    pub fn from_interleaved_rgb(width: usize, height: usize, rgb: &[f32]) -> Result<Self, CoreError> {
        if rgb.len() != 3 * width * height {
            return Err(CoreError::Shape(format!(
                "{} samples for a {width}x{height} RGB image (expected {})",
                rgb.len(),
                3 * width * height
            )));
        }
        let mut img = Self::new(width, height, &["R", "G", "B"]);
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            for (plane, &v) in img.planes.iter_mut().zip(px) {
                plane[i] = v;
            }
        }
        Ok(img)
    }

    /// An image from planes that are already laid out; every plane must hold `width * height` samples.
    pub fn from_planes(width: usize, height: usize, channels: Vec<(String, Vec<f32>)>) -> Result<Self, CoreError> {
        let mut img = Self {
            width,
            height,
            names: Vec::new(),
            planes: Vec::new(),
        };
        for (name, plane) in channels {
            img.push_plane(&name, plane)?;
        }
        Ok(img)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of pixels, `width * height`.
    pub fn pixel_count(&self) -> usize {
        self.width * self.height
    }

    /// The channel names, in the order the planes are stored.
    pub fn channel_names(&self) -> &[String] {
        &self.names
    }

    /// Number of channels.
    pub fn channel_count(&self) -> usize {
        self.names.len()
    }

    /// Index of the channel with this name.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The plane of the channel with this name.
    pub fn plane(&self, name: &str) -> Option<&[f32]> {
        self.channel_index(name).map(|i| self.planes[i].as_slice())
    }

    /// The plane of the channel with this name, mutable.
    pub fn plane_mut(&mut self, name: &str) -> Option<&mut [f32]> {
        self.channel_index(name).map(|i| self.planes[i].as_mut_slice())
    }

    /// The plane at channel index `c`.
    pub fn plane_at(&self, c: usize) -> &[f32] {
        &self.planes[c]
    }

    /// The plane at channel index `c`, mutable.
    pub fn plane_at_mut(&mut self, c: usize) -> &mut [f32] {
        &mut self.planes[c]
    }

    /// Sample of channel index `c` at pixel (x, y).
    #[inline]
    pub fn get(&self, x: usize, y: usize, c: usize) -> f32 {
        self.planes[c][y * self.width + x]
    }

    /// Sets the sample of channel index `c` at pixel (x, y).
    #[inline]
    pub fn set(&mut self, x: usize, y: usize, c: usize, v: f32) {
        self.planes[c][y * self.width + x] = v;
    }

    /// Appends a channel. Errors if the name exists already or the plane has the wrong length.
    pub fn push_plane(&mut self, name: &str, plane: Vec<f32>) -> Result<(), CoreError> {
        if plane.len() != self.width * self.height {
            return Err(CoreError::Shape(format!(
                "channel '{name}' has {} samples, the image has {}x{} pixels",
                plane.len(),
                self.width,
                self.height
            )));
        }
        if self.channel_index(name).is_some() {
            return Err(CoreError::Shape(format!("channel '{name}' exists already")));
        }
        self.names.push(name.to_string());
        self.planes.push(plane);
        Ok(())
    }

    /// A new image holding the channels `prefix.R`, `prefix.G`, `prefix.B` of this one (or
    /// `R`, `G`, `B` when `prefix` is empty), renamed to `R`, `G`, `B`.
    pub fn rgb_layer(&self, prefix: &str) -> Result<Image, CoreError> {
        let mut out = Image {
            width: self.width,
            height: self.height,
            names: Vec::new(),
            planes: Vec::new(),
        };
        for c in ["R", "G", "B"] {
            let name = if prefix.is_empty() {
                c.to_string()
            } else {
                format!("{prefix}.{c}")
            };
            let plane = self
                .plane(&name)
                .ok_or_else(|| CoreError::Shape(format!("no channel '{name}' in the image")))?;
            out.push_plane(c, plane.to_vec())?;
        }
        Ok(out)
    }

    /// Interleaved RGB samples of the channels `R`, `G`, `B` (row-major, 3 per pixel).
    pub fn to_interleaved_rgb(&self) -> Result<Vec<f32>, CoreError> {
        let idx: Vec<usize> = ["R", "G", "B"]
            .iter()
            .map(|n| {
                self.channel_index(n)
                    .ok_or_else(|| CoreError::Shape(format!("no channel '{n}' in the image")))
            })
            .collect::<Result<_, _>>()?;
        let mut out = Vec::with_capacity(self.pixel_count() * 3);
        for i in 0..self.pixel_count() {
            for &c in &idx {
                out.push(self.planes[c][i]);
            }
        }
        Ok(out)
    }

    /// Reads every channel of the first layer of an OpenEXR file (f16 and u32 samples become f32).
    pub fn read_exr(path: &Path) -> Result<Image, CoreError> {
        use exr::prelude::{FlatSamples, ReadChannels, ReadLayers};
        let file = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map_err(|e| CoreError::Decode {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        let layer = file.layer_data;
        let (w, h) = (layer.size.width(), layer.size.height());
        let mut img = Self {
            width: w,
            height: h,
            names: Vec::new(),
            planes: Vec::new(),
        };
        for ch in layer.channel_data.list.iter() {
            let plane: Vec<f32> = match &ch.sample_data {
                FlatSamples::F16(v) => v.iter().map(|s| s.to_f32()).collect(),
                FlatSamples::F32(v) => v.clone(),
                FlatSamples::U32(v) => v.iter().map(|&s| s as f32).collect(),
            };
            img.push_plane(&ch.name.to_string(), plane)?;
        }
        Ok(img)
    }

    /// Refuses NaN in any channel and infinities outside `Z` (whose +∞ means "no surface"):
    /// no file Turbid writes carries them, so every EXR written, by a user or a test, is checked.
    fn check_finite(&self, path: &Path) -> Result<(), CoreError> {
        for (name, plane) in self.names.iter().zip(&self.planes) {
            let bad = |v: f32| v.is_nan() || (v.is_infinite() && !(name == "Z" && v > 0.0));
            if let Some(i) = plane.iter().position(|&v| bad(v)) {
                return Err(CoreError::Encode {
                    path: path.to_path_buf(),
                    reason: format!(
                        "channel {name} is {} at pixel ({}, {}); no EXR may hold NaN, nor infinity outside Z",
                        plane[i],
                        i % self.width.max(1),
                        i / self.width.max(1)
                    ),
                });
            }
        }
        Ok(())
    }

    /// Writes all channels as one single-part f32 OpenEXR file (channels sorted by name, as the
    /// format requires), through a temporary file that is renamed into place. An image with NaN,
    /// or with an infinity outside `Z`, is refused before anything is written.
    pub fn write_exr(&self, path: &Path) -> Result<(), CoreError> {
        use exr::prelude::{
            AnyChannel, AnyChannels, Encoding, FlatSamples, Layer, LayerAttributes, SmallVec, WritableImage,
        };
        if self.planes.is_empty() {
            return Err(CoreError::Shape("an EXR needs at least one channel".into()));
        }
        self.check_finite(path)?;
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = self
            .names
            .iter()
            .zip(&self.planes)
            .map(|(n, p)| AnyChannel::new(n.as_str(), FlatSamples::F32(p.clone())))
            .collect();
        let channels = AnyChannels::sort(list);
        let layer = Layer::new(
            (self.width, self.height),
            LayerAttributes::default(),
            Encoding::SMALL_LOSSLESS,
            channels,
        );
        let exr_image = exr::prelude::Image::from_layer(layer);
        write_atomically(path, |tmp| {
            // ZIP16 scan lines in increasing order: compressed in parallel, written sorted, so the
            // bytes do not depend on the thread count.
            exr_image.write().to_file(tmp).map_err(|e| CoreError::Encode {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })
        })
    }

    /// Reads a PNG, JPEG or HDR file as `R,G,B` in linear units: 8/16-bit files are decoded from
    /// the sRGB transfer curve to linear [0, 1]; HDR (Radiance) files are linear already.
    pub fn read_ldr(path: &Path) -> Result<Image, CoreError> {
        let dynimg = image::ImageReader::open(path)
            .map_err(|e| CoreError::Io {
                path: path.to_path_buf(),
                source: e,
            })?
            .with_guessed_format()
            .map_err(|e| CoreError::Io {
                path: path.to_path_buf(),
                source: e,
            })?
            .decode()
            .map_err(|e| CoreError::Decode {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?;
        let linear_input = matches!(
            dynimg,
            image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_)
        );
        let rgb = dynimg.to_rgb32f();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        let mut samples = rgb.into_raw();
        if !linear_input {
            for s in &mut samples {
                *s = color::srgb_decode(*s);
            }
        }
        Image::from_interleaved_rgb(w, h, &samples)
    }

    /// Reads any image Turbid accepts: `.exr` as stored (linear), anything else through [`Image::read_ldr`].
    pub fn read(path: &Path) -> Result<Image, CoreError> {
        let is_exr = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        if is_exr {
            Self::read_exr(path)
        } else {
            Self::read_ldr(path)
        }
    }

    /// 8-bit sRGB-encoded interleaved RGB of the `R,G,B` channels (linear values clamped to [0, 1],
    /// encoded with the sRGB transfer curve, rounded to nearest).
    pub fn to_srgb8(&self) -> Result<Vec<u8>, CoreError> {
        Ok(self
            .to_interleaved_rgb()?
            .iter()
            .map(|&v| color::quantize_u8(color::srgb_encode(v)))
            .collect())
    }

    /// Writes the `R,G,B` channels as an 8-bit sRGB PNG, through a temporary file renamed into place.
    pub fn write_png(&self, path: &Path) -> Result<(), CoreError> {
        let bytes = self.to_srgb8()?;
        write_png_rgb8(path, self.width, self.height, &bytes)
    }
}

/// Writes interleaved 8-bit RGB as a PNG, through a temporary file renamed into place.
pub fn write_png_rgb8(path: &Path, width: usize, height: usize, rgb: &[u8]) -> Result<(), CoreError> {
    let buf = image::RgbImage::from_raw(width as u32, height as u32, rgb.to_vec())
        .ok_or_else(|| CoreError::Shape(format!("{} bytes for a {width}x{height} RGB image", rgb.len())))?;
    write_atomically(path, |tmp| {
        buf.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| CoreError::Encode {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })
    })
}

/// Writes same-sized interleaved 8-bit RGB frames as a looping animated GIF (each frame quantised to
/// its own 256-colour palette by the `gif` crate's NeuQuant), `frame_ms` milliseconds per frame
/// (GIF stores centiseconds: rounded, at least 2), through a temporary file renamed into place.
pub fn write_animated_gif(
    path: &Path,
    width: usize,
    height: usize,
    frames: &[Vec<u8>],
    frame_ms: u32,
) -> Result<(), CoreError> {
    use image::codecs::gif::{GifEncoder, Repeat};
    if width == 0 || height == 0 || width > u16::MAX as usize || height > u16::MAX as usize {
        return Err(CoreError::Shape(format!("a {width}x{height} GIF")));
    }
    if let Some(f) = frames.iter().find(|f| f.len() != width * height * 3) {
        return Err(CoreError::Shape(format!(
            "{} bytes for a {width}x{height} RGB frame",
            f.len()
        )));
    }
    let encode_error = |e: image::ImageError| CoreError::Encode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let delay = image::Delay::from_numer_denom_ms(frame_ms.div_ceil(10).max(2) * 10, 1);
    write_atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| CoreError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
        encoder.set_repeat(Repeat::Infinite).map_err(encode_error)?;
        for rgb in frames {
            let rgba: Vec<u8> = rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
            let buf = image::RgbaImage::from_raw(width as u32, height as u32, rgba)
                .ok_or_else(|| CoreError::Shape(format!("a {width}x{height} RGBA frame")))?;
            encoder
                .encode_frame(image::Frame::from_parts(buf, 0, 0, delay))
                .map_err(encode_error)?;
        }
        Ok(())
    })
}

/// Runs `write` on a temporary path beside `path`, then renames it to `path`. If `write` fails,
/// the temporary file is removed and whatever was at `path` before is left untouched.
pub fn write_atomically<F>(path: &Path, write: F) -> Result<(), CoreError>
where
    F: FnOnce(&Path) -> Result<(), CoreError>,
{
    let file_name = path.file_name().ok_or_else(|| CoreError::Encode {
        path: path.to_path_buf(),
        reason: "not a file path".into(),
    })?;
    // Keep the extension last so that encoders choosing a format by extension still work.
    let tmp = path.with_file_name(format!(".{}.{}.tmp", std::process::id(), file_name.to_string_lossy()));
    let tmp = match path.extension() {
        Some(ext) => tmp.with_extension(format!("tmp.{}", ext.to_string_lossy())),
        None => tmp,
    };
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            CoreError::Io {
                path: path.to_path_buf(),
                source: e,
            }
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The census of every EXR written: NaN anywhere and infinity outside `Z` are refused, the
    /// message names the file, the channel and the pixel, and nothing is left behind.
    #[test]
    fn exr_with_nan_or_infinity_outside_z_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        for (channel, value) in [
            ("R", f32::NAN),
            ("clean.G", f32::INFINITY),
            ("Z", f32::NAN),
            ("Z", f32::NEG_INFINITY),
        ] {
            let mut img = Image::new(3, 2, &["R", "clean.G", "Z"]);
            img.plane_mut(channel).unwrap()[4] = value;
            let path = dir.path().join("bad.exr");
            let err = img.write_exr(&path).unwrap_err().to_string();
            assert!(
                err.contains("bad.exr") && err.contains(channel) && err.contains("(1, 1)"),
                "{err}"
            );
            assert_eq!(
                std::fs::read_dir(dir.path()).unwrap().count(),
                0,
                "a file was left behind"
            );
        }
        let mut img = Image::new(3, 2, &["R", "Z"]);
        img.plane_mut("Z").unwrap()[0] = f32::INFINITY;
        img.write_exr(&dir.path().join("ok.exr")).unwrap();
    }

    #[test]
    fn exr_round_trip_keeps_every_layer_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame.exr");
        let (w, h) = (7, 5);
        let mut img = Image::new(w, h, &["R", "G", "B", "direct.R", "Z"]);
        for c in 0..img.channel_count() {
            for (i, v) in img.plane_at_mut(c).iter_mut().enumerate() {
                *v = (i as f32 * 0.37 + c as f32).sin() * 10.0;
            }
        }
        img.plane_mut("Z").unwrap()[3] = f32::INFINITY;
        img.write_exr(&path).unwrap();
        let back = Image::read_exr(&path).unwrap();
        assert_eq!(back.width(), w);
        assert_eq!(back.height(), h);
        for name in img.channel_names() {
            assert_eq!(img.plane(name).unwrap(), back.plane(name).unwrap(), "channel {name}");
        }
    }

    #[test]
    fn png_round_trip_is_within_one_code_value() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        let rgb: Vec<f32> = (0..4 * 3 * 3).map(|i| i as f32 / 36.0).collect();
        let img = Image::from_interleaved_rgb(4, 3, &rgb).unwrap();
        img.write_png(&path).unwrap();
        let back = Image::read(&path).unwrap();
        let a = img.to_srgb8().unwrap();
        let b = back.to_srgb8().unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keep.txt");
        std::fs::write(&path, "old").unwrap();
        let r = write_atomically(&path, |tmp| {
            std::fs::write(tmp, "half").unwrap();
            Err(CoreError::Shape("boom".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "temporary file removed"
        );
    }

    #[test]
    fn a_corrupt_exr_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.exr");
        std::fs::write(&path, b"not an exr").unwrap();
        let err = Image::read(&path).unwrap_err().to_string();
        assert!(err.contains("bad.exr"), "{err}");
    }
}
