//! Allan deviation against allantools 2024.6 (fixtures written by
//! scripts/reference/allan_fixtures.py), the other deviations of
//! `--deviation` against it too (scripts/reference/deviation_fixtures.py),
//! the NIST SP 1065 NBS14 test set, and properties (scaling, offset,
//! phase/rate equivalence, noise types).

use gyrocast::allan::{
    Deviation, Series, TauSpec, adev, averaging_factors, deviation_curve, greenhall_edf,
    identify_noise, mdev, oadev, oadev_curve, phase_from_rate,
};
use proptest::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
    edf_greenhall: Vec<EdfCase>,
    nbs14_check_sum: f64,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    kind: String,
    seed: u64,
    n: usize,
    offset: f64,
    data_type: String,
    tau0_s: f64,
    spec: String,
    check_sum: f64,
    first: f64,
    m: Vec<usize>,
    oadev: Dev,
    adev: Dev,
}

#[derive(Deserialize)]
struct Dev {
    tau_s: Vec<f64>,
    dev: Vec<f64>,
    n: Vec<usize>,
}

#[derive(Deserialize)]
struct EdfCase {
    alpha: i32,
    m: usize,
    n_phase: usize,
    overlapping: bool,
    edf: f64,
}

fn fixture() -> Fixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/allan/allantools.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

/// The documented generator of the fixture script (Knuth MMIX LCG).
fn uniforms(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 11) as f64 * 2f64.powi(-53)
        })
        .collect()
}

fn generate(kind: &str, seed: u64, n: usize, offset: f64) -> Vec<f64> {
    let v: Vec<f64> = match kind {
        "white" => uniforms(seed, n).into_iter().map(|u| u - 0.5).collect(),
        "walk" => uniforms(seed, n)
            .into_iter()
            .scan(0.0, |acc, u| {
                *acc += u - 0.5;
                Some(*acc)
            })
            .collect(),
        "flicker" => {
            let rhos = [0.9, 0.99, 0.999, 0.9999];
            let gains = rhos.map(|r: f64| (1.0 - r * r).sqrt());
            let mut state = [0.0; 4];
            let u = uniforms(seed, n * 4);
            (0..n)
                .map(|t| {
                    let mut total = 0.0;
                    for k in 0..4 {
                        state[k] = rhos[k] * state[k] + gains[k] * (u[t * 4 + k] - 0.5);
                        total += state[k];
                    }
                    total
                })
                .collect()
        }
        other => panic!("unknown kind {other}"),
    };
    v.into_iter().map(|x| x + offset).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn oadev_and_adev_match_allantools() {
    for case in fixture().cases {
        let data = generate(&case.kind, case.seed, case.n, case.offset);
        let sum: f64 = data.iter().sum();
        // serde_json parses decimals to within an ulp, not always exactly.
        assert!(
            (sum - case.check_sum).abs() <= 1e-12 * case.check_sum.abs().max(1.0),
            "{}: generator",
            case.name
        );
        assert!(rel(data[0], case.first) < 1e-15, "{}: generator", case.name);
        let series = if case.data_type == "freq" {
            Series::Rate(&data)
        } else {
            Series::Phase(&data)
        };
        let phase = series.to_phase(case.tau0_s).unwrap();
        let spec: TauSpec = case.spec.parse().unwrap();
        let ms = averaging_factors(&spec, phase.len(), case.tau0_s).unwrap();
        assert_eq!(ms, case.m, "{}: averaging factors", case.name);
        let curve = oadev_curve(series, case.tau0_s, &ms).unwrap();

        // allantools keeps exactly our taus except those with a single term.
        let kept: Vec<usize> = (0..ms.len()).filter(|&i| curve.n_terms[i] > 1).collect();
        assert_eq!(
            kept.len(),
            case.oadev.tau_s.len(),
            "{}: oadev taus",
            case.name
        );
        for (j, &i) in kept.iter().enumerate() {
            assert!(
                rel(curve.tau_s[i], case.oadev.tau_s[j]) < 1e-12,
                "{}: tau",
                case.name
            );
            assert_eq!(
                curve.n_terms[i], case.oadev.n[j],
                "{} m={}: n",
                case.name, ms[i]
            );
            let r = rel(curve.adev[i], case.oadev.dev[j]);
            assert!(r < 1e-9, "{} m={}: oadev off by {r:e}", case.name, ms[i]);
        }

        let mut j = 0;
        for &m in &ms {
            let (dev, terms) = adev(&phase, case.tau0_s, m).unwrap();
            if terms <= 1 {
                continue;
            }
            assert!(rel(m as f64 * case.tau0_s, case.adev.tau_s[j]) < 1e-12);
            assert_eq!(terms, case.adev.n[j], "{} m={m}: adev n", case.name);
            let r = rel(dev, case.adev.dev[j]);
            assert!(r < 1e-9, "{} m={m}: adev off by {r:e}", case.name);
            j += 1;
        }
        assert_eq!(j, case.adev.dev.len(), "{}: adev taus", case.name);
    }
}

#[test]
fn greenhall_edf_matches_allantools() {
    let cases = fixture().edf_greenhall;
    assert!(cases.len() > 100);
    for c in cases {
        let ours = greenhall_edf(c.alpha, 2, c.m, c.n_phase, c.overlapping, false);
        assert!(
            rel(ours, c.edf) < 1e-9,
            "alpha {} m {} N {} overlapping {}: {ours} vs {}",
            c.alpha,
            c.m,
            c.n_phase,
            c.overlapping,
            c.edf
        );
    }
}

#[derive(Deserialize)]
struct DeviationFixture {
    cases: Vec<DeviationCase>,
    edf: Vec<DeviationEdf>,
}

#[derive(Deserialize)]
struct DeviationCase {
    name: String,
    kind: String,
    seed: u64,
    n: usize,
    slope: f64,
    data_type: String,
    tau0_s: f64,
    spec: String,
    check_sum: f64,
    #[serde(flatten)]
    deviations: BTreeMap<String, Dev>,
}

#[derive(Deserialize)]
struct DeviationEdf {
    deviation: String,
    alpha: i32,
    m: usize,
    n_phase: usize,
    edf: f64,
}

fn deviation_fixture() -> DeviationFixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/allan/deviations.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture present");
    serde_json::from_str(&text).expect("fixture parses")
}

#[test]
fn every_deviation_matches_allantools_at_its_taus() {
    let fixture = deviation_fixture();
    assert_eq!(fixture.cases.len(), 5);
    for case in fixture.cases {
        let data: Vec<f64> = generate(&case.kind, case.seed, case.n, 0.0)
            .into_iter()
            .enumerate()
            .map(|(i, x)| x + case.slope * i as f64)
            .collect();
        let sum: f64 = data.iter().sum();
        assert!(
            (sum - case.check_sum).abs() <= 1e-12 * case.check_sum.abs().max(1.0),
            "{}: generator",
            case.name
        );
        let series = if case.data_type == "freq" {
            Series::Rate(&data)
        } else {
            Series::Phase(&data)
        };
        let spec: TauSpec = case.spec.parse().unwrap();
        let ms = averaging_factors(&spec, series.n_phase(), case.tau0_s).unwrap();
        assert_eq!(case.deviations.len(), Deviation::ALL.len(), "{}", case.name);
        for deviation in Deviation::ALL {
            let want = &case.deviations[deviation.as_str()];
            let got = deviation_curve(series, case.tau0_s, &ms, deviation).unwrap();
            let what = format!("{} {deviation}", case.name);
            assert_eq!(got.n_terms, want.n, "{what}: taus kept and their terms");
            for i in 0..got.m.len() {
                assert!(rel(got.tau_s[i], want.tau_s[i]) < 1e-12, "{what}: tau");
                let r = rel(got.dev[i], want.dev[i]);
                assert!(r < 1e-9, "{what} m={}: off by {r:e}", got.m[i]);
                assert!(got.lo[i] < got.dev[i] && got.dev[i] < got.hi[i], "{what}");
            }
        }
    }
}

#[test]
fn every_deviation_edf_matches_allantools() {
    let cases = deviation_fixture().edf;
    assert!(cases.len() > 400);
    for c in cases {
        let deviation: Deviation = c.deviation.parse().unwrap();
        let ours = deviation.edf(c.alpha, c.m, c.n_phase);
        assert!(
            rel(ours, c.edf) < 1e-9,
            "{} alpha {} m {} N {}: {ours} vs {}",
            c.deviation,
            c.alpha,
            c.m,
            c.n_phase,
            c.edf
        );
    }
}

/// NIST SP 1065 p. 108: n0 = 1234567890, n(i+1) = 16807 n(i) mod (2^31 - 1);
/// the 1000 values n(0..999) / (2^31 - 1) as frequency data, tau0 = 1.
fn nbs14() -> Vec<f64> {
    let mut n: u64 = 1_234_567_890;
    (0..1000)
        .map(|_| {
            let v = n as f64 / 2_147_483_647.0;
            n = 16_807 * n % 2_147_483_647;
            v
        })
        .collect()
}

#[test]
fn nbs14_published_values() {
    let y = nbs14();
    assert!(rel(y.iter().sum(), fixture().nbs14_check_sum) < 1e-12);
    let x = phase_from_rate(&y, 1.0);
    let published = [
        (1, 2.922319e-01, 2.922319e-01, 2.922319e-01),
        (10, 9.159953e-02, 9.965736e-02, 6.172376e-02),
        (100, 3.241343e-02, 3.897804e-02, 2.170921e-02),
    ];
    for (m, o, a, md) in published {
        assert!(rel(oadev(&x, 1.0, m).unwrap().0, o) < 1e-6, "OADEV tau {m}");
        assert!(rel(adev(&x, 1.0, m).unwrap().0, a) < 1e-6, "ADEV tau {m}");
        assert!(rel(mdev(&x, 1.0, m).unwrap().0, md) < 1e-6, "MDEV tau {m}");
    }
}

#[test]
fn noise_types_of_generated_series() {
    let white = generate("white", 11, 20_000, 0.0);
    let walk = generate("walk", 12, 20_000, 0.0);
    for m in [1, 4, 16] {
        assert_eq!(
            identify_noise(Series::Rate(&white), m, true),
            Ok(0),
            "white FM m={m}"
        );
        assert_eq!(
            identify_noise(Series::Phase(&white), m, true),
            Ok(2),
            "white PM m={m}"
        );
        assert_eq!(
            identify_noise(Series::Rate(&walk), m, true),
            Ok(-2),
            "RW FM m={m}"
        );
    }
}

#[test]
fn curve_bounds_bracket_the_deviation() {
    let white = generate("white", 13, 20_000, 0.0);
    let ms = averaging_factors(&TauSpec::Octave, white.len() + 1, 1.0).unwrap();
    let c = oadev_curve(Series::Rate(&white), 1.0, &ms).unwrap();
    for (i, m) in ms.iter().enumerate() {
        assert!(
            c.adev_lo[i] < c.adev[i] && c.adev[i] < c.adev_hi[i],
            "m={m}"
        );
        assert!(c.edf[i] > 0.0, "m={m}");
    }
    // White FM: sigma(tau) ~ tau^-1/2.
    let ratio = c.adev[4] / c.adev[0];
    assert!((ratio - 0.25).abs() < 0.02, "sigma(16)/sigma(1) = {ratio}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert!(oadev_curve(Series::Rate(&[1.0, f64::NAN, 2.0, 3.0]), 1.0, &[1]).is_err());
    assert!(oadev_curve(Series::Rate(&[1.0, 2.0, 3.0]), 1.0, &[2]).is_err());
    assert!(oadev_curve(Series::Rate(&[1.0, 2.0, 3.0]), -1.0, &[1]).is_err());
    assert!(oadev_curve(Series::Rate(&[1.0, 2.0, 3.0]), 1.0, &[0]).is_err());
    assert!(identify_noise(Series::Phase(&[]), 1, true).is_err());
    assert!(averaging_factors(&TauSpec::Octave, 2, 1.0).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn scaling_offset_and_phase_equivalence(
        seed in 1u64..1_000_000,
        scale in 1e-3f64..1e3,
        offset in -1e7f64..1e7,
        tau0 in 1e-3f64..10.0,
    ) {
        let rate = generate("flicker", seed, 600, 0.0);
        let ms = averaging_factors(&TauSpec::PerDecade(5), rate.len() + 1, tau0).unwrap();
        let base = oadev_curve(Series::Rate(&rate), tau0, &ms).unwrap();

        let scaled: Vec<f64> = rate.iter().map(|r| r * scale).collect();
        let s = oadev_curve(Series::Rate(&scaled), tau0, &ms).unwrap();
        let shifted: Vec<f64> = rate.iter().map(|r| r + offset).collect();
        let o = oadev_curve(Series::Rate(&shifted), tau0, &ms).unwrap();
        // Phase by a plain running sum, without the mean removal.
        let mut phase = vec![0.0];
        for r in &rate {
            let last = phase[phase.len() - 1];
            phase.push(last + r * tau0);
        }
        let p = oadev_curve(Series::Phase(&phase), tau0, &ms).unwrap();

        for i in 0..ms.len() {
            prop_assert!(rel(s.adev[i], scale * base.adev[i]) < 1e-10);
            prop_assert!(rel(s.adev_hi[i], scale * base.adev_hi[i]) < 1e-10);
            prop_assert_eq!(s.alpha[i], base.alpha[i]);
            // |offset| up to 1e7 on O(1) values keeps ~9 digits of the input.
            prop_assert!(rel(o.adev[i], base.adev[i]) < 1e-5);
            prop_assert!(rel(p.adev[i], base.adev[i]) < 1e-9);
        }
    }
}

/// Release-mode timing of the brief's workload: 930 000 samples, the default
/// log grid (10 per decade). Run with
/// `cargo test --release --test allan_allantools -- --ignored --nocapture`.
#[test]
#[ignore]
fn speed_930k_samples() {
    let rate = generate("white", 99, 930_000, 0.0);
    let ms = averaging_factors(&TauSpec::default(), rate.len() + 1, 0.002).unwrap();
    // Best of 5 runs: the machine is shared.
    let best = |f: &dyn Fn() -> f64| {
        (0..5)
            .map(|_| {
                let start = std::time::Instant::now();
                std::hint::black_box(f());
                start.elapsed()
            })
            .min()
            .unwrap()
    };
    let phase = phase_from_rate(&rate, 0.002);
    let oadev_only = best(&|| ms.iter().map(|&m| oadev(&phase, 0.002, m).unwrap().0).sum());
    let full = best(&|| oadev_curve(Series::Rate(&rate), 0.002, &ms).unwrap().adev[0]);
    eprintln!(
        "{} taus: oadev {oadev_only:?}, full curve from rate {full:?}",
        ms.len()
    );
    assert!(oadev_only.as_millis() < 100, "oadev took {oadev_only:?}");
}
