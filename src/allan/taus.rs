//! Averaging-time grids: which averaging factors m (tau = m tau0) an Allan
//! curve is evaluated at.
//!
//! The usable range is 1 <= m with at least one second difference,
//! N - 2m >= 1 (NIST SP 1065 eq. 11 needs x(i), x(i+m), x(i+2m)). Explicit
//! taus round to m like allantools' `tau_generator` (round half to even).

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::AllanError;

/// Most points per decade `log:N` may ask for.
pub const MAX_PER_DECADE: u32 = 1000;

/// How to choose the averaging times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TauSpec {
    /// m = 1, 2, 4, 8, ...
    Octave,
    /// m = 1, 2, 4, 10, 20, 40, 100, ... (Stable32 / allantools "decade").
    Decade,
    /// m = round(10^(k/N)), k = 0, 1, ..., deduplicated.
    PerDecade(u32),
    /// Explicit averaging times in seconds.
    Seconds(Vec<f64>),
}

impl Default for TauSpec {
    /// Dense log grid suited to fitting the IEEE 952 model.
    fn default() -> Self {
        TauSpec::PerDecade(10)
    }
}

impl FromStr for TauSpec {
    type Err = AllanError;

    /// Parses `"octave"`, `"decade"`, `"log:N"` or a comma-separated list of
    /// seconds such as `"0.1,1,10"`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let spec = s.trim();
        let bad = |reason: &str| AllanError::InvalidTauSpec {
            spec: s.to_string(),
            reason: reason.to_string(),
        };
        let lower = spec.to_ascii_lowercase();
        match lower.as_str() {
            "octave" => return Ok(TauSpec::Octave),
            "decade" => return Ok(TauSpec::Decade),
            _ => {}
        }
        if let Some(n) = lower.strip_prefix("log:") {
            let n: u32 = n
                .trim()
                .parse()
                .map_err(|_| bad("log:N needs a positive integer N"))?;
            if !(1..=MAX_PER_DECADE).contains(&n) {
                return Err(bad("log:N needs N from 1 to 1000"));
            }
            return Ok(TauSpec::PerDecade(n));
        }
        let taus = spec
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| bad("expected octave, decade, log:N or comma-separated seconds"))?;
        Ok(TauSpec::Seconds(taus))
    }
}

/// Sorted, unique averaging factors m >= 1 with `n_phase - 2m >= 1` for the
/// grid `spec` over a record of `n_phase` phase points spaced `tau0_s`.
pub fn averaging_factors(
    spec: &TauSpec,
    n_phase: usize,
    tau0_s: f64,
) -> Result<Vec<usize>, AllanError> {
    if !(tau0_s.is_finite() && tau0_s > 0.0) {
        return Err(AllanError::InvalidTau0(tau0_s));
    }
    if n_phase < 3 {
        return Err(AllanError::TooShort {
            what: "an Allan deviation",
            needed: 3,
            got: n_phase,
        });
    }
    let m_max = (n_phase - 1) / 2;
    let mut ms: Vec<usize> = match spec {
        TauSpec::Octave => std::iter::successors(Some(1usize), |m| m.checked_mul(2))
            .take_while(|&m| m <= m_max)
            .collect(),
        TauSpec::Decade => std::iter::successors(Some(1usize), |m| m.checked_mul(10))
            .take_while(|&m| m <= m_max)
            .flat_map(|d| [d, 2 * d, 4 * d])
            .filter(|&m| m <= m_max)
            .collect(),
        TauSpec::PerDecade(per) => {
            if *per == 0 {
                return Err(AllanError::InvalidTauSpec {
                    spec: "log:0".to_string(),
                    reason: "points per decade must be >= 1".to_string(),
                });
            }
            (0u32..)
                .map(|k| 10f64.powf(f64::from(k) / f64::from(*per)).round() as usize)
                .take_while(|&m| m <= m_max)
                .collect()
        }
        TauSpec::Seconds(taus) => taus
            .iter()
            .map(|&tau_s| seconds_to_m(tau_s, tau0_s, m_max))
            .collect::<Result<_, _>>()?,
    };
    ms.sort_unstable();
    ms.dedup();
    Ok(ms)
}

fn seconds_to_m(tau_s: f64, tau0_s: f64, m_max: usize) -> Result<usize, AllanError> {
    let bad = |reason: String| AllanError::InvalidTau { tau_s, reason };
    if !(tau_s.is_finite() && tau_s > 0.0) {
        return Err(bad("must be positive and finite".to_string()));
    }
    let m = (tau_s / tau0_s).round_ties_even();
    if m < 1.0 {
        return Err(bad(format!("shorter than the sample interval {tau0_s} s")));
    }
    if m > m_max as f64 {
        return Err(bad(format!(
            "longer than the record allows (at most {} s)",
            m_max as f64 * tau0_s
        )));
    }
    Ok(m as usize)
}

/// A tau grid as a client wrote it, parsed once: the text is kept so that
/// what is stored and shown is what was asked for.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct TauText {
    text: String,
    spec: TauSpec,
}

impl TauText {
    pub fn as_str(&self) -> &str {
        &self.text
    }

    pub fn spec(&self) -> &TauSpec {
        &self.spec
    }
}

impl FromStr for TauText {
    type Err = AllanError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(TauText {
            spec: s.parse()?,
            text: s.to_string(),
        })
    }
}

impl TryFrom<String> for TauText {
    type Error = AllanError;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<TauText> for String {
    fn from(t: TauText) -> String {
        t.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_all_forms() {
        assert_eq!("Octave".parse::<TauSpec>(), Ok(TauSpec::Octave));
        assert_eq!(" decade ".parse::<TauSpec>(), Ok(TauSpec::Decade));
        assert_eq!("log:7".parse::<TauSpec>(), Ok(TauSpec::PerDecade(7)));
        assert_eq!(
            "0.1, 1,10".parse::<TauSpec>(),
            Ok(TauSpec::Seconds(vec![0.1, 1.0, 10.0]))
        );
        assert!("log:0".parse::<TauSpec>().is_err());
        assert!("log:1000".parse::<TauSpec>().is_ok());
        // Beyond 1000 per decade the curve is no finer (taus are whole
        // sample counts) and memory grows with N: refused.
        assert!("log:1001".parse::<TauSpec>().is_err());
        assert!("log:4294967295".parse::<TauSpec>().is_err());
        assert!("fast".parse::<TauSpec>().is_err());
    }

    #[test]
    fn grids_respect_the_record() {
        // 21 phase points: m <= 10.
        assert_eq!(
            averaging_factors(&TauSpec::Octave, 21, 1.0),
            Ok(vec![1, 2, 4, 8])
        );
        assert_eq!(
            averaging_factors(&TauSpec::Decade, 81, 1.0),
            Ok(vec![1, 2, 4, 10, 20, 40])
        );
        assert_eq!(
            averaging_factors(&TauSpec::PerDecade(4), 201, 1.0),
            Ok(vec![1, 2, 3, 6, 10, 18, 32, 56, 100])
        );
    }

    #[test]
    fn explicit_seconds_round_and_are_checked() {
        // Ties round to even like numpy: 2.5 -> 2, 3.5 -> 4; duplicates merge.
        let ms = averaging_factors(&TauSpec::Seconds(vec![10.0, 1.25, 1.75, 1.0]), 101, 0.5);
        assert_eq!(ms, Ok(vec![2, 4, 20]));
        let err = averaging_factors(&TauSpec::Seconds(vec![1.0, -2.0]), 101, 0.1);
        assert!(matches!(err, Err(AllanError::InvalidTau { tau_s, .. }) if tau_s == -2.0));
        let err = averaging_factors(&TauSpec::Seconds(vec![5.1]), 101, 0.1);
        assert!(matches!(err, Err(AllanError::InvalidTau { tau_s, .. }) if tau_s == 5.1));
    }
}
