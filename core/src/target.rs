//! Calibration targets: their exact 3D points and their printed patterns, shared by the
//! renderer (which draws them as textures) and turbid-calib (which detects them), so the
//! pattern rendered and the points calibrated against can never disagree.
//!
//! # Board frame (OpenCV's)
//! Every target lies on its plane Z = 0; seen from the front (the printed side), X points right
//! and Y down, and Z points into the board (away from the viewer). Metres.
//!
//! # Targets
//! - [`Checkerboard`]: `cols` × `rows` inner corners (OpenCV's pattern size), squares of side
//!   `square_m`; corner (i, j) at (i s, j s, 0), row by row (i fastest), as OpenCV's
//!   `findChessboardCorners` orders them. The square centred at (−s/2, −s/2) is dark, and so is
//!   every square of the same parity.
//! - [`CircleGrid`]: dark discs on a light ground, OpenCV's `findCirclesGrid` layouts.
//!   Symmetric: `cols` × `rows` centres at (i d, j d, 0). Asymmetric (OpenCV's
//!   `CALIB_CB_ASYMMETRIC_GRID`, e.g. 4 × 11): row j holds `cols` centres at
//!   ((2i + j mod 2) d, j d, 0) — the object points of OpenCV's calibration sample.
//! - [`CharucoBoard`]: a checkerboard of `squares_x` × `squares_y` squares whose light squares
//!   carry n × n-bit coded markers of a [`Dictionary`] (a black border of one cell, (n + 2)²
//!   cells in all), so every corner is identified even in a partial view. The layout is OpenCV's
//!   (`cv2.aruco.CharucoBoard`, OpenCV ≥ 4.6, not the legacy pattern): the outer corner of
//!   square (0, 0) is the origin, that square is dark, the inner corners are at
//!   ((i + 1) s, (j + 1) s, 0) with id i + j (squares_x − 1), and the light squares are numbered
//!   row by row: the k-th carries marker id k, centred in the square, of side `marker_m`, its
//!   bit rows running along board Y.
//!
//! # Dictionaries
//! A code packs n × n bits: bit r·n + c is the cell in row r from the top, column c from the
//! left, 1 = light. [`Dictionary::TURBID_4X4`] (`"turbid-4x4"`, the default) is
//! [`MARKERS_4X4`]: 32 codes of 16 bits chosen greedily by `calib/tools/make_dictionary.py` so
//! that any two codes, under every rotation, and any code and its own rotations differ in at
//! least [`MARKER_MIN_HAMMING_DISTANCE`] = 5 bits: up to 2 wrong bits are corrected, and a
//! marker's orientation is unique. OpenCV's predefined dictionaries (`"DICT_4X4_50"`,
//! `"DICT_5X5_100"`, `"DICT_6X6_250"`, … the 4 × 4 to 7 × 7 ones, AprilTag 16h5, 25h9 and 36h11,
//! and ARUCO_MIP_36h12) are read from OpenCV itself by `calib/tools/opencv_dictionaries.py`
//! (the table in `target/opencv_dictionaries.rs`), so `cv2.aruco.CharucoDetector` detects a
//! board drawn with them.
//!
//! # Raster
//! [`Target::raster`] draws the pattern as a grey texture (1 = light, 0 = dark) over a rectangle
//! of the board frame, each texel the mean of 4 × 4 samples (the area coverage, so that a
//! bilinearly filtered texture puts each edge where it is on the board).

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

mod opencv_dictionaries;
use opencv_dictionaries::OPENCV_DICTIONARIES;

/// A target whose parameters are impossible.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("calibration target: {0}")]
pub struct TargetError(pub String);

/// The marker codes of [`CharucoBoard`] (see the module doc).
pub const MARKERS_4X4: [u16; 32] = [
    0xc6e5, 0x6c0e, 0x3f26, 0x93a0, 0x046e, 0x563f, 0x2a8d, 0x1a9b, 0x4295, 0xd29e, 0x2451, 0xbe1e, 0xfecc, 0x6bc8,
    0x9f8f, 0xdcd5, 0xbda8, 0xd483, 0x6f83, 0xa78c, 0xe36e, 0x7f52, 0x0932, 0x5514, 0x6119, 0x104d, 0x12a7, 0xea61,
    0x342b, 0x5a44, 0x2fde, 0x50b8,
];

/// The least Hamming distance between any two codes of [`MARKERS_4X4`] under all rotations.
pub const MARKER_MIN_HAMMING_DISTANCE: u32 = 5;

/// A 4 × 4 code rotated by 90° clockwise (as the marker seen turned a quarter clockwise).
pub fn rotate_code(code: u16) -> u16 {
    rotate_bits(code as u64, 4) as u16
}

/// An n × n code rotated by 90° clockwise (as the marker seen turned a quarter clockwise).
pub fn rotate_bits(code: u64, n: usize) -> u64 {
    let mut out = 0u64;
    for r in 0..n {
        for c in 0..n {
            // new[r][c] = old[n - 1 - c][r]
            let bit = (code >> ((n - 1 - c) * n + r)) & 1;
            out |= bit << (r * n + c);
        }
    }
    out
}

/// The codes of one dictionary (see the module doc).
#[derive(Debug)]
struct DictionaryData {
    /// The name scene files use (OpenCV's enum name for its dictionaries).
    name: &'static str,
    /// Marker side n, bits.
    bits: usize,
    /// Codes in the dictionary: the first `count` of `codes`.
    count: usize,
    codes: &'static [u64],
    /// The least Hamming distance between codes under all rotations.
    min_distance: u32,
    /// The fewest light bits of a code.
    min_light_bits: u32,
}

const fn widen<const N: usize>(codes: [u16; N]) -> [u64; N] {
    let mut out = [0u64; N];
    let mut i = 0;
    while i < N {
        out[i] = codes[i] as u64;
        i += 1;
    }
    out
}

static TURBID_4X4_CODES: [u64; 32] = widen(MARKERS_4X4);

static TURBID_4X4: DictionaryData = DictionaryData {
    name: "turbid-4x4",
    bits: 4,
    count: 32,
    codes: &TURBID_4X4_CODES,
    min_distance: MARKER_MIN_HAMMING_DISTANCE,
    min_light_bits: 5,
};

/// A marker dictionary of [`CharucoBoard`]: Turbid's own ([`Dictionary::TURBID_4X4`], the
/// default) or one of OpenCV's predefined ones, named as in scene files (`"turbid-4x4"`,
/// `"DICT_5X5_100"`, …; see the module doc).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Dictionary(u8);

impl Dictionary {
    /// Turbid's own 4 × 4 dictionary, [`MARKERS_4X4`].
    pub const TURBID_4X4: Dictionary = Dictionary(0);

    fn data(self) -> &'static DictionaryData {
        match self.0 {
            0 => &TURBID_4X4,
            k => &OPENCV_DICTIONARIES[k as usize - 1],
        }
    }

    /// Every dictionary, Turbid's first.
    pub fn all() -> impl Iterator<Item = Dictionary> {
        (0..=OPENCV_DICTIONARIES.len() as u8).map(Dictionary)
    }

    /// The dictionary of this name; the error lists the known names.
    pub fn from_name(name: &str) -> Result<Self, TargetError> {
        Self::all().find(|d| d.name() == name).ok_or_else(|| {
            let known: Vec<&str> = Self::all().map(|d| d.name()).collect();
            TargetError(format!(
                "unknown marker dictionary `{name}`; known: {}",
                known.join(", ")
            ))
        })
    }

    /// Its name (OpenCV's enum name for OpenCV's dictionaries).
    pub fn name(self) -> &'static str {
        self.data().name
    }

    /// Whether it is one of OpenCV's predefined dictionaries.
    pub fn is_opencv(self) -> bool {
        self.0 > 0
    }

    /// Marker side n in bits (the marker is n + 2 cells wide with its border).
    pub fn marker_bits(self) -> usize {
        self.data().bits
    }

    /// The codes, by marker id.
    pub fn codes(self) -> &'static [u64] {
        let d = self.data();
        &d.codes[..d.count]
    }

    /// The least Hamming distance between any two codes under all rotations, and between a
    /// code and its own rotations.
    pub fn min_distance(self) -> u32 {
        self.data().min_distance
    }

    /// Bits a decoder may correct and still identify a code and its rotation uniquely:
    /// ⌊(d − 1) / 2⌋ for the least distance d.
    pub fn correctable_bits(self) -> u32 {
        self.min_distance().saturating_sub(1) / 2
    }

    /// The fewest light bits of a code.
    pub fn min_light_bits(self) -> u32 {
        self.data().min_light_bits
    }
}

impl std::fmt::Debug for Dictionary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Dictionary({})", self.name())
    }
}

impl std::fmt::Display for Dictionary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Dictionary {
    type Err = TargetError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

impl Serialize for Dictionary {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Dictionary {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::from_name(&name).map_err(|e| serde::de::Error::custom(e.0))
    }
}

fn is_default_dictionary(d: &Dictionary) -> bool {
    *d == Dictionary::default()
}

fn positive(name: &str, v: f64) -> Result<(), TargetError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(TargetError(format!("{name} = {v} must be positive and finite")))
    }
}

/// A checkerboard of `cols` × `rows` inner corners and square side `square_m` metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkerboard {
    /// Inner corners along x (per row).
    pub cols: usize,
    /// Inner corners along y.
    pub rows: usize,
    /// Square side, metres.
    pub square_m: f64,
}

impl Checkerboard {
    /// A board, validated: at least 2 × 2 inner corners (3 × 3 squares), positive square.
    pub fn new(cols: usize, rows: usize, square_m: f64) -> Result<Self, TargetError> {
        if cols < 2 || rows < 2 {
            return Err(TargetError(format!(
                "a checkerboard needs at least 2x2 inner corners, not {cols}x{rows}"
            )));
        }
        positive("square size (m)", square_m)?;
        Ok(Self { cols, rows, square_m })
    }

    /// Number of inner corners.
    pub fn corner_count(&self) -> usize {
        self.cols * self.rows
    }

    /// The inner corners in the board frame, row by row.
    pub fn object_points(&self) -> Vec<DVec3> {
        (0..self.rows)
            .flat_map(|j| {
                (0..self.cols).map(move |i| DVec3::new(i as f64 * self.square_m, j as f64 * self.square_m, 0.0))
            })
            .collect()
    }

    /// Whether the square centred at board coordinates (x, y) metres is dark (see the module doc).
    pub fn is_dark_at(&self, x: f64, y: f64) -> bool {
        let i = (x / self.square_m).floor() as i64;
        let j = (y / self.square_m).floor() as i64;
        (i + j).rem_euclid(2) == 0
    }

    /// Reflectance (0 dark, 1 light) at board point (x, y): the (cols + 1) × (rows + 1) squares,
    /// light outside.
    pub fn reflectance_at(&self, x: f64, y: f64) -> f32 {
        let s = self.square_m;
        let inside = x >= -s && y >= -s && x < self.cols as f64 * s && y < self.rows as f64 * s;
        if inside && self.is_dark_at(x, y) { 0.0 } else { 1.0 }
    }
}

/// The arrangement of a [`CircleGrid`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CircleLayout {
    /// Rows and columns aligned (OpenCV `CALIB_CB_SYMMETRIC_GRID`).
    Symmetric,
    /// Odd rows shifted by half the column pitch (OpenCV `CALIB_CB_ASYMMETRIC_GRID`).
    Asymmetric,
}

/// A grid of dark discs on a light ground (see the module doc for the layouts).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleGrid {
    /// Circles per row.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Grid pitch d, metres: the spacing of a symmetric grid; half the column pitch (and the row
    /// pitch) of an asymmetric one.
    pub spacing_m: f64,
    /// Disc diameter, metres.
    pub diameter_m: f64,
    /// Symmetric or asymmetric.
    pub layout: CircleLayout,
}

impl CircleGrid {
    /// A grid, validated: at least 2 × 2 (asymmetric: 2 × 3) circles that do not touch.
    pub fn new(
        cols: usize,
        rows: usize,
        spacing_m: f64,
        diameter_m: f64,
        layout: CircleLayout,
    ) -> Result<Self, TargetError> {
        let min_rows = if layout == CircleLayout::Asymmetric { 3 } else { 2 };
        if cols < 2 || rows < min_rows {
            return Err(TargetError(format!(
                "a {layout:?} circle grid needs at least 2x{min_rows} circles, not {cols}x{rows}"
            )));
        }
        positive("circle spacing (m)", spacing_m)?;
        positive("circle diameter (m)", diameter_m)?;
        // Nearest neighbours: d (symmetric) or d √2 (asymmetric).
        let nearest = match layout {
            CircleLayout::Symmetric => spacing_m,
            CircleLayout::Asymmetric => spacing_m * std::f64::consts::SQRT_2,
        };
        if diameter_m >= 0.9 * nearest {
            return Err(TargetError(format!(
                "circles of diameter {diameter_m} m at a neighbour distance of {nearest} m (nearly) touch"
            )));
        }
        Ok(Self {
            cols,
            rows,
            spacing_m,
            diameter_m,
            layout,
        })
    }

    /// Number of circles.
    pub fn circle_count(&self) -> usize {
        self.cols * self.rows
    }

    /// The grid position (column, row in units of the pitch d) of circle (i, j).
    pub fn grid_position(&self, i: usize, j: usize) -> DVec2 {
        match self.layout {
            CircleLayout::Symmetric => DVec2::new(i as f64, j as f64),
            CircleLayout::Asymmetric => DVec2::new((2 * i + j % 2) as f64, j as f64),
        }
    }

    /// The circle centres in the board frame, row by row (OpenCV's order).
    pub fn object_points(&self) -> Vec<DVec3> {
        (0..self.rows)
            .flat_map(|j| (0..self.cols).map(move |i| (self.grid_position(i, j) * self.spacing_m).extend(0.0)))
            .collect()
    }

    /// Reflectance (0 dark, 1 light) at board point (x, y).
    pub fn reflectance_at(&self, x: f64, y: f64) -> f32 {
        let d = self.spacing_m;
        let r2 = 0.25 * self.diameter_m * self.diameter_m;
        // The nearest centres: row j round(y/d), and the rows beside it for the asymmetric shift.
        let j0 = (y / d).round() as i64;
        for j in [j0 - 1, j0, j0 + 1] {
            if j < 0 || j >= self.rows as i64 {
                continue;
            }
            let shift = match self.layout {
                CircleLayout::Symmetric => 0.0,
                CircleLayout::Asymmetric => (j % 2) as f64,
            };
            let pitch = if self.layout == CircleLayout::Asymmetric {
                2.0
            } else {
                1.0
            };
            let i0 = ((x / d - shift) / pitch).round() as i64;
            for i in [i0 - 1, i0, i0 + 1] {
                if i < 0 || i >= self.cols as i64 {
                    continue;
                }
                let c = DVec2::new((pitch * i as f64 + shift) * d, j as f64 * d);
                if (DVec2::new(x, y) - c).length_squared() <= r2 {
                    return 0.0;
                }
            }
        }
        1.0
    }
}

/// One marker of a [`CharucoBoard`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerPlacement {
    /// Marker id (index into the board's [`Dictionary::codes`]).
    pub id: usize,
    /// The square (column, row) that carries it.
    pub square: [usize; 2],
    /// Its outer corners in the board frame: top-left, top-right, bottom-right, bottom-left
    /// (X right, Y down), metres.
    pub corners: [DVec3; 4],
}

/// A ChArUco-like self-identifying board (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CharucoBoard {
    /// Squares along x.
    pub squares_x: usize,
    /// Squares along y.
    pub squares_y: usize,
    /// Square side, metres.
    pub square_m: f64,
    /// Marker side (its black border included), metres.
    pub marker_m: f64,
    /// The markers' dictionary (default [`Dictionary::TURBID_4X4`]; left out of serialised
    /// boards when it is the default, so their files stay as they were).
    #[serde(default, skip_serializing_if = "is_default_dictionary")]
    pub dictionary: Dictionary,
}

impl CharucoBoard {
    /// A board of [`Dictionary::TURBID_4X4`] markers, validated (see [`Self::with_dictionary`]).
    pub fn new(squares_x: usize, squares_y: usize, square_m: f64, marker_m: f64) -> Result<Self, TargetError> {
        Self::with_dictionary(squares_x, squares_y, square_m, marker_m, Dictionary::default())
    }

    /// A board, validated: at least 3 × 3 squares, markers inside their squares, enough codes.
    pub fn with_dictionary(
        squares_x: usize,
        squares_y: usize,
        square_m: f64,
        marker_m: f64,
        dictionary: Dictionary,
    ) -> Result<Self, TargetError> {
        if squares_x < 3 || squares_y < 3 {
            return Err(TargetError(format!(
                "a coded board needs at least 3x3 squares, not {squares_x}x{squares_y}"
            )));
        }
        positive("square size (m)", square_m)?;
        positive("marker size (m)", marker_m)?;
        if marker_m > 0.9 * square_m {
            return Err(TargetError(format!(
                "marker side {marker_m} m leaves no light margin in a {square_m} m square"
            )));
        }
        let b = Self {
            squares_x,
            squares_y,
            square_m,
            marker_m,
            dictionary,
        };
        if b.marker_count() > dictionary.codes().len() {
            return Err(TargetError(format!(
                "{squares_x}x{squares_y} squares need {} markers; the dictionary {dictionary} has {}",
                b.marker_count(),
                dictionary.codes().len()
            )));
        }
        Ok(b)
    }

    /// Inner corners per row.
    pub fn corner_cols(&self) -> usize {
        self.squares_x - 1
    }

    /// Number of inner (chessboard) corners.
    pub fn corner_count(&self) -> usize {
        (self.squares_x - 1) * (self.squares_y - 1)
    }

    /// Whether square (i, j) is dark.
    pub fn is_dark_square(&self, i: usize, j: usize) -> bool {
        (i + j).is_multiple_of(2)
    }

    /// Number of markers (light squares).
    pub fn marker_count(&self) -> usize {
        (self.squares_x * self.squares_y) / 2
    }

    /// Every marker, by id.
    pub fn markers(&self) -> Vec<MarkerPlacement> {
        let s = self.square_m;
        let h = 0.5 * self.marker_m;
        let mut out = Vec::new();
        for j in 0..self.squares_y {
            for i in 0..self.squares_x {
                if self.is_dark_square(i, j) {
                    continue;
                }
                let c = DVec2::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
                let corners = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| DVec3::new(c.x + x, c.y + y, 0.0));
                out.push(MarkerPlacement {
                    id: out.len(),
                    square: [i, j],
                    corners,
                });
            }
        }
        out
    }

    /// The inner corner `id` in the board frame.
    pub fn corner_point(&self, id: usize) -> DVec3 {
        let (i, j) = (id % self.corner_cols(), id / self.corner_cols());
        DVec3::new((i + 1) as f64 * self.square_m, (j + 1) as f64 * self.square_m, 0.0)
    }

    /// All inner corners, by id.
    pub fn object_points(&self) -> Vec<DVec3> {
        (0..self.corner_count()).map(|k| self.corner_point(k)).collect()
    }

    /// Reflectance (0 dark, 1 light) at board point (x, y): the squares, the markers' black
    /// borders and bits; light outside the squares.
    pub fn reflectance_at(&self, x: f64, y: f64) -> f32 {
        let s = self.square_m;
        if x < 0.0 || y < 0.0 {
            return 1.0;
        }
        let (i, j) = ((x / s).floor() as usize, (y / s).floor() as usize);
        if i >= self.squares_x || j >= self.squares_y {
            return 1.0;
        }
        if self.is_dark_square(i, j) {
            return 0.0;
        }
        // Cell (column, row) of the (n + 2) × (n + 2) marker grid.
        let n = self.dictionary.marker_bits();
        let cells = (n + 2) as f64;
        let cell = self.marker_m / cells;
        let u = (x - (i as f64 + 0.5) * s + 0.5 * self.marker_m) / cell;
        let v = (y - (j as f64 + 0.5) * s + 0.5 * self.marker_m) / cell;
        if !(0.0..cells).contains(&u) || !(0.0..cells).contains(&v) {
            return 1.0;
        }
        let (cu, cv) = (u.floor() as usize, v.floor() as usize);
        if cu == 0 || cv == 0 || cu == n + 1 || cv == n + 1 {
            return 0.0;
        }
        let id = (j * self.squares_x + i) / 2;
        let bit = (self.dictionary.codes()[id] >> ((cv - 1) * n + (cu - 1))) & 1;
        bit as f32
    }
}

/// Any of the targets, as scene files and dataset specs name them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Target {
    /// A checkerboard.
    Checkerboard(Checkerboard),
    /// A symmetric or asymmetric circle grid.
    CircleGrid(CircleGrid),
    /// A coded (ChArUco-like) board.
    Charuco(CharucoBoard),
}

/// A target drawn as a grey texture over a rectangle of the board frame.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardRaster {
    /// Texels along x.
    pub width: usize,
    /// Texels along y.
    pub height: usize,
    /// Row-major reflectance factors in [0, 1] (1 = light); row 0 at the smallest board Y.
    pub texels: Vec<f32>,
    /// Board coordinates of the raster's corner (smallest X and Y), metres.
    pub origin_m: DVec2,
    /// Texel side, metres.
    pub texel_m: f64,
}

impl Target {
    /// Checks the parameters (as the constructors do), for targets read from files.
    pub fn validate(&self) -> Result<(), TargetError> {
        match self {
            Target::Checkerboard(b) => Checkerboard::new(b.cols, b.rows, b.square_m).map(|_| ()),
            Target::CircleGrid(g) => CircleGrid::new(g.cols, g.rows, g.spacing_m, g.diameter_m, g.layout).map(|_| ()),
            Target::Charuco(c) => {
                CharucoBoard::with_dictionary(c.squares_x, c.squares_y, c.square_m, c.marker_m, c.dictionary)
                    .map(|_| ())
            }
        }
    }

    /// The points a detector reports (corners or circle centres), in the board frame.
    pub fn object_points(&self) -> Vec<DVec3> {
        match self {
            Target::Checkerboard(b) => b.object_points(),
            Target::CircleGrid(g) => g.object_points(),
            Target::Charuco(c) => c.object_points(),
        }
    }

    /// Reflectance (0 dark, 1 light) at board point (x, y).
    pub fn reflectance_at(&self, x: f64, y: f64) -> f32 {
        match self {
            Target::Checkerboard(b) => b.reflectance_at(x, y),
            Target::CircleGrid(g) => g.reflectance_at(x, y),
            Target::Charuco(c) => c.reflectance_at(x, y),
        }
    }

    /// The centre of the pattern: the middle of the bounding box of its points (for a
    /// checkerboard or coded board also the middle of its squares).
    pub fn centre(&self) -> DVec2 {
        let p = self.object_points();
        let (lo, hi) = p.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(l, h), q| (l.min(q.truncate()), h.max(q.truncate())),
        );
        0.5 * (lo + hi)
    }

    /// The pattern over the rectangle of `size_m` (x, y) centred on [`Target::centre`], at
    /// `texels_per_metre`; each texel is the mean of 4 × 4 samples.
    pub fn raster(&self, size_m: [f64; 2], texels_per_metre: f64) -> Result<BoardRaster, TargetError> {
        self.validate()?;
        positive("raster width (m)", size_m[0])?;
        positive("raster height (m)", size_m[1])?;
        positive("texels per metre", texels_per_metre)?;
        let width = (size_m[0] * texels_per_metre).round() as usize;
        let height = (size_m[1] * texels_per_metre).round() as usize;
        // `as usize` saturates a huge product, and a wrapped `width * height` could pass.
        if width < 2 || height < 2 || width.checked_mul(height).is_none_or(|n| n > 64 << 20) {
            return Err(TargetError(format!(
                "a raster of {width}x{height} texels (between 2x2 and 64 Mi texels)"
            )));
        }
        let texel_m = size_m[0] / width as f64;
        let texel_y = size_m[1] / height as f64;
        let origin_m = self.centre() - 0.5 * DVec2::new(size_m[0], size_m[1]);
        let mut texels = vec![0.0f32; width * height];
        for ty in 0..height {
            for tx in 0..width {
                let mut acc = 0.0f32;
                for sy in 0..4 {
                    for sx in 0..4 {
                        let x = origin_m.x + (tx as f64 + (sx as f64 + 0.5) / 4.0) * texel_m;
                        let y = origin_m.y + (ty as f64 + (sy as f64 + 0.5) / 4.0) * texel_y;
                        acc += self.reflectance_at(x, y);
                    }
                }
                texels[ty * width + tx] = acc / 16.0;
            }
        }
        Ok(BoardRaster {
            width,
            height,
            texels,
            origin_m,
            texel_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distance(a: u16, b: u16) -> u32 {
        (a ^ b).count_ones()
    }

    /// The committed dictionary has the stated minimum distance, counted independently here
    /// over all pairs and all rotations (and each code against its own rotations).
    #[test]
    fn dictionary_has_the_stated_minimum_hamming_distance() {
        let mut least = u32::MAX;
        for (a, &ca) in MARKERS_4X4.iter().enumerate() {
            let mut r = ca;
            for k in 0..4 {
                if k > 0 {
                    least = least.min(distance(ca, r));
                }
                for &cb in &MARKERS_4X4[a + 1..] {
                    least = least.min(distance(r, cb));
                }
                r = rotate_code(r);
            }
            assert_eq!(r, ca, "four quarter turns are the identity");
        }
        assert_eq!(least, MARKER_MIN_HAMMING_DISTANCE);
    }

    /// Each dictionary's stated least distance (under rotations) and fewest light bits,
    /// recounted; OpenCV's `maxCorrectionBits` of the same dictionaries is ⌊(d − 1) / 2⌋ as
    /// well (4X4_50: 1, 5X5_100: 3, 6X6_250: 5).
    #[test]
    fn every_dictionary_has_its_stated_distance_and_light_bits() {
        for d in Dictionary::all() {
            let n = d.marker_bits();
            let rots: Vec<[u64; 4]> = d
                .codes()
                .iter()
                .map(|&c| {
                    let r1 = rotate_bits(c, n);
                    let r2 = rotate_bits(r1, n);
                    [c, r1, r2, rotate_bits(r2, n)]
                })
                .collect();
            let mut least = u32::MAX;
            for (a, ra) in rots.iter().enumerate() {
                assert_eq!(rotate_bits(ra[3], n), ra[0], "{d}: four quarter turns are the identity");
                for k in 1..4 {
                    least = least.min((ra[0] ^ ra[k]).count_ones());
                }
                for rb in &rots[a + 1..] {
                    for x in ra {
                        least = least.min((x ^ rb[0]).count_ones());
                    }
                }
            }
            assert_eq!(least, d.min_distance(), "{d}");
            let light = d.codes().iter().map(|c| c.count_ones()).min().unwrap();
            assert_eq!(light, d.min_light_bits(), "{d}");
            assert!(d.codes().iter().all(|c| c >> (n * n) == 0), "{d}: codes fit n x n bits");
        }
        let named = |s: &str| Dictionary::from_name(s).unwrap();
        assert_eq!(named("DICT_4X4_50").correctable_bits(), 1);
        assert_eq!(named("DICT_5X5_100").correctable_bits(), 3);
        assert_eq!(named("DICT_6X6_250").correctable_bits(), 5);
        assert_eq!(Dictionary::default().correctable_bits(), 2);
        // OpenCV's DICT_4X4_50 marker 0, as cv2.aruco.generateImageMarker draws it (rows from the top).
        let rows = [[1, 0, 1, 1], [0, 1, 0, 1], [0, 0, 1, 1], [0, 0, 1, 0]];
        let want: u64 = (0..16).map(|k| (rows[k / 4][k % 4] as u64) << k).sum();
        assert_eq!(named("DICT_4X4_50").codes()[0], want);
    }

    #[test]
    fn dictionaries_are_read_by_name_and_an_unknown_name_lists_the_known_ones() {
        let b: Target = toml::from_str(
            "type = \"charuco\"\nsquares_x = 5\nsquares_y = 7\nsquare_m = 0.04\nmarker_m = 0.03\ndictionary = \"DICT_5X5_100\"",
        )
        .unwrap();
        let Target::Charuco(c) = b else {
            panic!("a charuco board")
        };
        assert_eq!(c.dictionary.name(), "DICT_5X5_100");
        assert_eq!(c.dictionary.marker_bits(), 5);
        assert_eq!(c.dictionary.codes().len(), 100);
        // The default is Turbid's dictionary, and it is left out when serialised.
        let plain: Target =
            toml::from_str("type = \"charuco\"\nsquares_x = 5\nsquares_y = 7\nsquare_m = 0.04\nmarker_m = 0.03")
                .unwrap();
        let Target::Charuco(p) = plain else {
            panic!("a charuco board")
        };
        assert_eq!(p.dictionary, Dictionary::TURBID_4X4);
        assert!(!serde_json::to_string(&plain).unwrap().contains("dictionary"));
        assert!(
            serde_json::to_string(&b)
                .unwrap()
                .contains("\"dictionary\":\"DICT_5X5_100\"")
        );
        let e = toml::from_str::<Target>(
            "type = \"charuco\"\nsquares_x = 5\nsquares_y = 7\nsquare_m = 0.04\nmarker_m = 0.03\ndictionary = \"DICT_9X9\"",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("DICT_9X9") && e.contains("turbid-4x4") && e.contains("DICT_6X6_250"),
            "{e}"
        );
        let e = toml::from_str::<Target>(
            "type = \"charuco\"\nsquares_x = 5\nsquares_y = 7\nsquare_m = 0.04\nmarker_m = 0.03\ndictonary = \"DICT_4X4_50\"",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("dictonary"), "{e}");
        assert!("DICT_4X4_50".parse::<Dictionary>().is_ok());
        // 8 x 8 squares need 32 markers: more than DICT_APRILTAG_16h5's 30.
        let tag = Dictionary::from_name("DICT_APRILTAG_16h5").unwrap();
        assert!(CharucoBoard::with_dictionary(8, 8, 0.04, 0.03, tag).is_err());
        assert!(CharucoBoard::with_dictionary(7, 8, 0.04, 0.03, tag).is_ok());
    }

    #[test]
    fn opencv_markers_are_drawn_with_their_n_by_n_bits() {
        for name in ["DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_7X7_50"] {
            let d = Dictionary::from_name(name).unwrap();
            let n = d.marker_bits();
            let b = CharucoBoard::with_dictionary(5, 4, 0.04, 0.03, d).unwrap();
            for m in b.markers() {
                let cell = b.marker_m / (n + 2) as f64;
                let mut code = 0u64;
                for cv in 0..n + 2 {
                    for cu in 0..n + 2 {
                        let p =
                            m.corners[0].truncate() + DVec2::new((cu as f64 + 0.5) * cell, (cv as f64 + 0.5) * cell);
                        let v = b.reflectance_at(p.x, p.y);
                        if cu == 0 || cv == 0 || cu == n + 1 || cv == n + 1 {
                            assert_eq!(v, 0.0, "{name}: the border is black");
                        } else if v > 0.5 {
                            code |= 1 << ((cv - 1) * n + cu - 1);
                        }
                    }
                }
                assert_eq!(code, d.codes()[m.id], "{name} marker {}", m.id);
            }
        }
    }

    #[test]
    fn rotation_moves_the_top_left_cell_to_the_top_right() {
        assert_eq!(rotate_code(1), 1 << 3);
        assert_eq!(rotate_code(1 << 3), 1 << 15);
    }

    #[test]
    fn asymmetric_grid_matches_opencv_object_points() {
        // OpenCV's sample: Point3f((2j + i % 2) s, i s, 0) for row i, column j.
        let g = CircleGrid::new(4, 11, 0.02, 0.015, CircleLayout::Asymmetric).unwrap();
        let p = g.object_points();
        assert_eq!(p.len(), 44);
        for i in 0..11 {
            for j in 0..4 {
                let want = DVec3::new((2 * j + i % 2) as f64 * 0.02, i as f64 * 0.02, 0.0);
                assert!(p[i * 4 + j].abs_diff_eq(want, 1e-15));
            }
        }
        // Each centre is dark, the midpoint between two in a row light.
        for q in &p {
            assert_eq!(g.reflectance_at(q.x, q.y), 0.0);
        }
        assert_eq!(g.reflectance_at(0.02, 0.0), 1.0);
    }

    #[test]
    fn charuco_markers_sit_in_light_squares_and_raster_reproduces_the_codes() {
        let b = CharucoBoard::new(5, 4, 0.04, 0.03).unwrap();
        assert_eq!(b.marker_count(), 10);
        assert_eq!(b.corner_count(), 12);
        assert!(b.corner_point(6).abs_diff_eq(DVec3::new(0.12, 0.08, 0.0), 1e-15));
        let t = Target::Charuco(b);
        let r = t.raster([0.2, 0.16], 600.0).unwrap();
        assert_eq!((r.width, r.height), (120, 96));
        for m in b.markers() {
            assert!(!b.is_dark_square(m.square[0], m.square[1]));
            // Sample the raster at each bit cell's centre and read the code back.
            let cell = b.marker_m / 6.0;
            let mut code = 0u16;
            for cv in 0..4 {
                for cu in 0..4 {
                    let p = m.corners[0].truncate() + DVec2::new((cu as f64 + 1.5) * cell, (cv as f64 + 1.5) * cell);
                    let tx = ((p.x - r.origin_m.x) / r.texel_m) as usize;
                    let ty = ((p.y - r.origin_m.y) / r.texel_m) as usize;
                    if r.texels[ty * r.width + tx] > 0.5 {
                        code |= 1 << (cv * 4 + cu);
                    }
                }
            }
            assert_eq!(code, MARKERS_4X4[m.id], "marker {}", m.id);
        }
    }

    #[test]
    fn raster_coverage_puts_a_disc_of_the_right_area() {
        let g = CircleGrid::new(3, 3, 0.05, 0.03, CircleLayout::Symmetric).unwrap();
        let r = Target::CircleGrid(g).raster([0.2, 0.2], 1000.0).unwrap();
        let dark: f64 = r.texels.iter().map(|v| 1.0 - *v as f64).sum::<f64>() * r.texel_m * r.texel_m;
        let want = 9.0 * std::f64::consts::PI * 0.015 * 0.015;
        assert!((dark / want - 1.0).abs() < 1e-3, "{dark} vs {want}");
    }

    #[test]
    fn bad_targets_are_errors() {
        assert!(Checkerboard::new(1, 5, 0.02).is_err());
        assert!(Checkerboard::new(5, 5, -0.02).is_err());
        assert!(CircleGrid::new(4, 2, 0.02, 0.01, CircleLayout::Asymmetric).is_err());
        assert!(CircleGrid::new(4, 4, 0.02, 0.019, CircleLayout::Symmetric).is_err());
        assert!(CharucoBoard::new(9, 9, 0.02, 0.015).is_err(), "40 markers > 32 codes");
        assert!(CharucoBoard::new(5, 5, 0.02, 0.02).is_err());
        let t = Target::Charuco(CharucoBoard::new(5, 5, 0.02, 0.015).unwrap());
        assert!(t.raster([0.1, 0.1], f64::NAN).is_err());
        assert!(t.raster([0.0, 0.1], 100.0).is_err());
    }
}
