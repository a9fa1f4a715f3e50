//! The five IEEE Std 952 noise coefficients in practical units, shared by the
//! fit (its result) and the simulator (its input).

use serde::{Deserialize, Serialize};

/// IEEE Std 952 coefficients in practical units: Q arcsec, N deg/sqrt(h),
/// B deg/h, K deg/h/sqrt(h), R deg/h^2.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Coefficients {
    /// Quantization noise, arcsec.
    #[serde(rename = "Q")]
    pub q: f64,
    /// Angle random walk, deg/sqrt(h).
    #[serde(rename = "N")]
    pub n: f64,
    /// Bias instability, deg/h.
    #[serde(rename = "B")]
    pub b: f64,
    /// Rate random walk, deg/h/sqrt(h).
    #[serde(rename = "K")]
    pub k: f64,
    /// Rate ramp, deg/h^2.
    #[serde(rename = "R")]
    pub r: f64,
}

/// The coefficient a request means when it names none: N, the angle
/// random walk, the figure a gyro's datasheet leads with.
pub const DEFAULT_TERM: Term = Term::N;

/// One of the five terms, in model order (short tau to long tau).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Term {
    Q,
    N,
    B,
    K,
    R,
}

impl Term {
    /// All terms in model order.
    pub const ALL: [Term; 5] = [Term::Q, Term::N, Term::B, Term::K, Term::R];

    /// Column index in the design matrix.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The practical unit the coefficient is reported in.
    pub fn unit(self) -> &'static str {
        match self {
            Term::Q => "arcsec",
            Term::N => "deg/sqrt(h)",
            Term::B => "deg/h",
            Term::K => "deg/h/sqrt(h)",
            Term::R => "deg/h^2",
        }
    }

    /// The letter used in serialized output and error messages.
    pub fn name(self) -> &'static str {
        match self {
            Term::Q => "Q",
            Term::N => "N",
            Term::B => "B",
            Term::K => "K",
            Term::R => "R",
        }
    }
}

impl Coefficients {
    /// The coefficient of `term`.
    pub fn get(&self, term: Term) -> f64 {
        match term {
            Term::Q => self.q,
            Term::N => self.n,
            Term::B => self.b,
            Term::K => self.k,
            Term::R => self.r,
        }
    }

    /// Sets the coefficient of `term`.
    pub fn set(&mut self, term: Term, value: f64) {
        match term {
            Term::Q => self.q = value,
            Term::N => self.n = value,
            Term::B => self.b = value,
            Term::K => self.k = value,
            Term::R => self.r = value,
        }
    }

    /// Coefficients as an array in model order.
    pub fn to_array(&self) -> [f64; 5] {
        Term::ALL.map(|t| self.get(t))
    }

    /// Coefficients from an array in model order.
    pub fn from_array(values: [f64; 5]) -> Self {
        let mut c = Self::default();
        for t in Term::ALL {
            c.set(t, values[t.index()]);
        }
        c
    }
}

impl std::str::FromStr for Term {
    type Err = String;

    /// Parses the letter (any case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Term::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("{s:?} is not one of Q, N, B, K, R"))
    }
}
