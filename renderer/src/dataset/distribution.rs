//! A distribution of one scalar parameter of a dataset spec: a number (fixed),
//! `{ uniform = [lo, hi] }`, `{ log_uniform = [lo, hi] }` (lo > 0) or `{ levels = [...] }`, read
//! from TOML and checked against the domain of its parameter.

use std::path::Path;

use serde::Serialize;

use super::DatasetError;

/// A distribution of one scalar parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Distribution {
    /// Always this value.
    Fixed(f64),
    /// Uniform on [lo, hi].
    Uniform(f64, f64),
    /// Log-uniform on [lo, hi], 0 < lo.
    LogUniform(f64, f64),
    /// One of these values (an axis of the design).
    Levels(Vec<f64>),
}

impl Distribution {
    /// Parses a number or a one-key table; `key` and `path` are for messages.
    pub fn parse(value: &toml::Value, path: &Path, key: &str) -> Result<Self, DatasetError> {
        let err = |message: String| DatasetError::Value {
            path: path.to_path_buf(),
            key: key.to_string(),
            message,
        };
        let number = |v: &toml::Value| -> Result<f64, DatasetError> {
            let x = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => return Err(err(format!("expected a number, found {other}"))),
            };
            if x.is_finite() {
                Ok(x)
            } else {
                Err(err(format!("{x} is not finite")))
            }
        };
        let pair = |v: &toml::Value, what: &str| -> Result<(f64, f64), DatasetError> {
            match v.as_array().map(Vec::as_slice) {
                Some([a, b]) => {
                    let (a, b) = (number(a)?, number(b)?);
                    if a > b {
                        Err(err(format!("{what} range [{a}, {b}] is empty: lo must not exceed hi")))
                    } else {
                        Ok((a, b))
                    }
                }
                _ => Err(err(format!("`{what}` needs [lo, hi]"))),
            }
        };
        match value {
            toml::Value::Float(_) | toml::Value::Integer(_) => Ok(Self::Fixed(number(value)?)),
            toml::Value::Table(t) => {
                if t.len() != 1 {
                    return Err(err(
                        "a distribution is one of { uniform = [lo, hi] }, { log_uniform = [lo, hi] }, \
                         { levels = [...] }"
                            .into(),
                    ));
                }
                let (name, v) = t.iter().next().ok_or_else(|| err("empty distribution".into()))?;
                match name.as_str() {
                    "uniform" => pair(v, "uniform").map(|(a, b)| Self::Uniform(a, b)),
                    "log_uniform" => {
                        let (a, b) = pair(v, "log_uniform")?;
                        if a <= 0.0 {
                            return Err(err(format!("log_uniform needs lo > 0, got {a}")));
                        }
                        Ok(Self::LogUniform(a, b))
                    }
                    "levels" => {
                        let levels = v
                            .as_array()
                            .ok_or_else(|| err("`levels` needs a list of numbers".into()))?
                            .iter()
                            .map(number)
                            .collect::<Result<Vec<_>, _>>()?;
                        if levels.is_empty() {
                            return Err(err("`levels` is empty".into()));
                        }
                        Ok(Self::Levels(levels))
                    }
                    other => Err(err(format!(
                        "unknown distribution `{other}` (uniform, log_uniform, levels)"
                    ))),
                }
            }
            other => Err(err(format!("expected a number or a distribution table, found {other}"))),
        }
    }

    /// The smallest and largest value it can take.
    pub fn support(&self) -> (f64, f64) {
        match self {
            Self::Fixed(x) => (*x, *x),
            Self::Uniform(a, b) | Self::LogUniform(a, b) => (*a, *b),
            Self::Levels(v) => v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(*x), hi.max(*x))
            }),
        }
    }

    /// The number of levels (1 unless `Levels`).
    pub fn level_count(&self) -> usize {
        match self {
            Self::Levels(v) => v.len(),
            _ => 1,
        }
    }

    /// The value for a uniform random number `u` in [0, 1) and, for levels, the level index.
    pub fn value(&self, u: f64, level: usize) -> f64 {
        match self {
            Self::Fixed(x) => *x,
            Self::Uniform(a, b) => a + u * (b - a),
            Self::LogUniform(a, b) => (a.ln() + u * (b.ln() - a.ln())).exp(),
            Self::Levels(v) => v[level % v.len()],
        }
    }
}

/// Domain of a scalar parameter: `(lo, hi, lo inclusive, hi inclusive)`.
pub(super) struct Domain(pub f64, pub f64, pub bool, pub bool);

impl Domain {
    pub(super) fn check(&self, d: &Distribution, path: &Path, key: &str) -> Result<(), DatasetError> {
        let (lo, hi) = d.support();
        let ok_lo = if self.2 { lo >= self.0 } else { lo > self.0 };
        let ok_hi = if self.3 { hi <= self.1 } else { hi < self.1 };
        if ok_lo && ok_hi {
            return Ok(());
        }
        let open = |inc: bool, a: &str, b: &str| if inc { a.to_string() } else { b.to_string() };
        Err(DatasetError::Value {
            path: path.to_path_buf(),
            key: key.to_string(),
            message: format!(
                "values from {lo} to {hi} leave the allowed range {}{}, {}{}",
                open(self.2, "[", "("),
                self.0,
                self.1,
                open(self.3, "]", ")")
            ),
        })
    }
}
