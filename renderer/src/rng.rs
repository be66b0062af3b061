//! Random numbers of the paths: every number is a function of (seed, pixel, sample, dimension),
//! so an image is bit-identical whatever the number of threads or the order rows are rendered in.
//!
//! The first [`SOBOL_DIMENSIONS`] numbers of a path come from an Owen-scrambled Sobol sequence
//! over the samples of its pixel (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4),
//! through the `sobol_burley` crate), padded in sets of four: each set of four dimensions is a
//! 4-D Sobol sequence with its own scramble and index shuffle, seeded by a hash of (seed, pixel,
//! set). So the wavelength, the position in the pixel, the time and the first light and bounce
//! choices of a pixel's samples are stratified against each other, and the error of those
//! low-dimensional integrals falls faster than 1/√N, while every single point stays uniformly
//! distributed (the randomisation keeps every estimator unbiased). Later dimensions, and samples
//! past the sequence's 2¹⁶ points, use a hash: a 64-bit finaliser of the SplitMix64 /
//! MurmurHash3 family (Steele, Lea & Flood 2014, OOPSLA) of the four counters.

/// How many leading dimensions of a path are Sobol points.
pub const SOBOL_DIMENSIONS: u64 = 32;

/// The numbers a camera sample draws before its subpaths: wavelength, position in the pixel, time.
pub const CAMERA_DIMENSIONS: u64 = 4;

/// The longest Sobol sequence: samples with a higher index are hashed in every dimension.
const SOBOL_SAMPLES: u64 = 1 << 16;

/// The random-number stream of one path: a key fixed by (seed, pixel, sample), and a
/// dimension counter that advances with each number drawn.
#[derive(Clone, Debug)]
pub struct Sampler {
    key: u64,
    /// The pixel's scramble seed (from seed and pixel).
    scramble: u64,
    /// The sample's index in its pixel's Sobol sequence, or `None` past its length.
    index: Option<u32>,
    dimension: u64,
}

#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Sampler {
    /// The stream of independent numbers (hashed in every dimension) of sample `sample` of
    /// pixel `pixel` (a linear index) under `seed`: for Monte Carlo work that is not a pixel's
    /// samples (photons, tables, tests).
    pub fn new(seed: u64, pixel: u64, sample: u64) -> Self {
        let scramble = mix64(mix64(seed ^ 0x9e37_79b9_7f4a_7c15).wrapping_add(pixel));
        Self {
            key: mix64(scramble.wrapping_add(sample)),
            scramble,
            index: None,
            dimension: 0,
        }
    }

    /// The stream of sample `sample` of pixel `pixel` of a render. A pixel's even and odd samples
    /// are two independent Owen-scrambled Sobol sequences (so the two halves of a render are
    /// independent estimates, whose difference measures its noise): sample s is point ⌊s/2⌋ of
    /// sequence s mod 2, in its first [`SOBOL_DIMENSIONS`] numbers (module doc); the rest are
    /// as [`Self::new`]'s.
    pub fn pixel_sample(seed: u64, pixel: u64, sample: u64) -> Self {
        let half = mix64(seed ^ 0x9e37_79b9_7f4a_7c15).wrapping_add(sample & 1);
        let scramble = mix64(mix64(half).wrapping_add(pixel));
        let index = sample >> 1;
        Self {
            scramble,
            index: (index < SOBOL_SAMPLES).then_some(index as u32),
            ..Self::new(seed, pixel, sample)
        }
    }

    /// Starts subpath `k` ≥ 1 of the same camera sample: the numbers continue from the dimension
    /// after the camera's [`CAMERA_DIMENSIONS`], in a stream of their own (other scrambles and
    /// hashes), so that every subpath draws its first numbers from the leading Sobol dimensions,
    /// independent of the other subpaths and of how many numbers they drew.
    pub fn begin_subpath(&mut self, k: u64) {
        let salt = k.wrapping_mul(0xd1b5_4a32_d192_ed03);
        self.scramble = mix64(self.scramble ^ salt);
        self.key = mix64(self.key ^ salt);
        self.dimension = CAMERA_DIMENSIONS;
    }

    /// The next number, uniform in [0, 1).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        let d = self.dimension;
        self.dimension += 1;
        if let Some(index) = self.index.filter(|_| d < SOBOL_DIMENSIONS) {
            let set_seed = mix64(self.scramble ^ (d / 4).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            return sobol_burley::sample(index, (d % 4) as u32, set_seed as u32);
        }
        let h = mix64(self.key.wrapping_add(d.wrapping_mul(0x9e37_79b9_7f4a_7c15)));
        // The top 24 bits give every float in [0, 1) with spacing 2^-24.
        (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Two numbers.
    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        glam::Vec2::new(self.next_f32(), self.next_f32())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_uniform_by_a_chi_square_test() {
        // 20 bins, 200 000 draws: chi-square with 19 degrees of freedom; the 0.999 quantile is 43.8.
        let n = 200_000;
        let mut bins = [0u32; 20];
        for i in 0..n {
            let mut s = Sampler::new(7, i as u64, 3);
            let u = s.next_f32();
            assert!((0.0..1.0).contains(&u));
            bins[(u * 20.0) as usize] += 1;
        }
        let e = n as f64 / 20.0;
        let chi2: f64 = bins.iter().map(|&o| (o as f64 - e).powi(2) / e).sum();
        assert!(chi2 < 43.8, "chi2 = {chi2}");
    }

    /// The first dimension of a pixel's first 64 samples has one point in each of 64 equal
    /// intervals (a (0, 1)-sequence in base 2, which Owen scrambling keeps), and so does every
    /// pair of the first four dimensions in each of the 8 × 8 cells (a (0, 2)-sequence); past the
    /// Sobol dimensions the numbers are hashed and not stratified.
    #[test]
    fn a_pixels_samples_are_stratified_in_the_leading_dimensions() {
        let draws: Vec<Vec<f32>> = (0..64)
            .map(|s| {
                // The even samples: one of the pixel's two sequences.
                let mut r = Sampler::pixel_sample(5, 1234, 2 * s);
                (0..SOBOL_DIMENSIONS + 1).map(|_| r.next_f32()).collect()
            })
            .collect();
        let mut bins = [0u32; 64];
        for d in &draws {
            bins[(d[0] * 64.0) as usize] += 1;
        }
        assert!(bins.iter().all(|&b| b == 1), "{bins:?}");
        let mut cells = [0u32; 64];
        for d in &draws {
            cells[(d[1] * 8.0) as usize * 8 + (d[2] * 8.0) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
        let mut hashed = [0u32; 64];
        for d in &draws {
            hashed[(d[SOBOL_DIMENSIONS as usize] * 64.0) as usize] += 1;
        }
        assert!(
            hashed.iter().any(|&b| b != 1),
            "the hashed dimension is stratified too: {hashed:?}"
        );
    }

    /// Over many pixels (independent scrambles), every Sobol dimension of a fixed sample index is
    /// uniform by a chi-square test, as is the first dimension past them.
    #[test]
    fn scrambled_points_are_uniform_over_pixels() {
        for d in [0, 1, 5, SOBOL_DIMENSIONS - 1, SOBOL_DIMENSIONS] {
            let n = 100_000;
            let mut bins = [0u32; 20];
            for i in 0..n {
                let mut s = Sampler::pixel_sample(9, i as u64, 3);
                let u = (0..=d).map(|_| s.next_f32()).last().unwrap();
                assert!((0.0..1.0).contains(&u));
                bins[(u * 20.0) as usize] += 1;
            }
            let e = n as f64 / 20.0;
            let chi2: f64 = bins.iter().map(|&o| (o as f64 - e).powi(2) / e).sum();
            // 19 degrees of freedom: the 0.999 quantile is 43.8.
            assert!(chi2 < 43.8, "dimension {d}: chi2 = {chi2}");
        }
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f32> = (0..8)
            .map({
                let mut s = Sampler::new(1, 2, 3);
                move |_| s.next_f32()
            })
            .collect();
        let b: Vec<f32> = (0..8)
            .map({
                let mut s = Sampler::new(1, 2, 3);
                move |_| s.next_f32()
            })
            .collect();
        let c: Vec<f32> = (0..8)
            .map({
                let mut s = Sampler::new(1, 2, 4);
                move |_| s.next_f32()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
