//! Properties of the transforms, thresholds and smoothing: perfect
//! reconstruction, coefficient lengths, shrinkage rules, smoothing that
//! keeps the length and reduces noise, and clear errors on bad input.

use gyrocast::wavelet::{
    SmoothParams, ThresholdMode, ThresholdRule, Wavelet, WaveletError, coeff_len, dwt,
    dwt_max_level, idwt, shrink, smooth_adaptive, sure_min_threshold, sure_risk,
    universal_threshold, wavedec, waverec,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn wavelet_strategy() -> impl Strategy<Value = Wavelet> {
    proptest::sample::select(Wavelet::names())
        .prop_map(|n| Wavelet::by_name(n).expect("listed name"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn waverec_inverts_wavedec_at_every_valid_level(
        w in wavelet_strategy(),
        x in proptest::collection::vec(-10.0f64..10.0, 1..90),
        pick in 0usize..100,
    ) {
        let max = dwt_max_level(x.len(), w.filter_len());
        let level = pick % (max + 1);
        let coeffs = wavedec(&x, &w, Some(level)).expect("wavedec");
        prop_assert_eq!(coeffs.len(), level + 1);
        let rec = waverec(&coeffs, &w).expect("waverec");
        prop_assert!(rec.len() == x.len() || rec.len() == x.len() + 1);
        // The rounding of the filter taps errs in proportion to the whole
        // signal, not to each sample: a zero next to 8.5 came back as
        // -1.0e-10 (sym3, seen in CI).
        let tol = 1e-10 * (1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        for (r, v) in rec.iter().zip(&x) {
            prop_assert!((r - v).abs() <= tol, "{} vs {}", r, v);
        }
    }

    #[test]
    fn idwt_inverts_dwt_and_lengths_follow_the_rule(
        w in wavelet_strategy(),
        x in proptest::collection::vec(-5.0f64..5.0, 1..40),
    ) {
        let (ca, cd) = dwt(&x, &w).expect("dwt");
        let len = coeff_len(x.len(), w.filter_len());
        prop_assert_eq!(ca.len(), len);
        prop_assert_eq!(cd.len(), len);
        prop_assert_eq!(len, (x.len() + w.filter_len() - 1) / 2);
        let rec = idwt(&ca, &cd, &w).expect("idwt");
        prop_assert_eq!(rec.len(), 2 * len + 2 - w.filter_len());
        let tol = 1e-10 * (1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        for (r, v) in rec.iter().zip(&x) {
            prop_assert!((r - v).abs() <= tol);
        }
    }

    #[test]
    fn shrinkage_never_grows_or_flips_a_coefficient(
        c in proptest::collection::vec(-5.0f64..5.0, 0..50),
        t in 0.0f64..3.0,
    ) {
        for mode in [ThresholdMode::Soft, ThresholdMode::Hard] {
            let mut s = c.clone();
            shrink(&mut s, t, mode);
            for (new, old) in s.iter().zip(&c) {
                prop_assert!(new.abs() <= old.abs());
                prop_assert!(*new == 0.0 || new.signum() == old.signum());
                match mode {
                    ThresholdMode::Soft if old.abs() > t =>
                        prop_assert!((old.abs() - new.abs() - t).abs() < 1e-12),
                    ThresholdMode::Hard if old.abs() >= t => prop_assert_eq!(new, old),
                    _ => prop_assert_eq!(*new, 0.0),
                }
            }
        }
    }

    #[test]
    fn sure_minimiser_beats_every_grid_threshold(
        c in proptest::collection::vec(-6.0f64..6.0, 1..60),
        sigma in 0.1f64..3.0,
    ) {
        let t = sure_min_threshold(&c, sigma);
        let best = sure_risk(&c, sigma, t);
        for k in 0..200 {
            let g = k as f64 * 0.05 * sigma;
            prop_assert!(best <= sure_risk(&c, sigma, g) + 1e-9);
        }
    }

    #[test]
    fn smoothing_keeps_length_and_constants(
        n in 4usize..150,
        level in 1.0f64..100.0,
        name in proptest::sample::select(vec!["haar", "db2", "sym4", "coif1", "db10"]),
        rule in proptest::sample::select(vec![ThresholdRule::Universal, ThresholdRule::Sure]),
    ) {
        let p = SmoothParams { wavelet: name.to_string(), rule, ..SmoothParams::default() };
        let s = smooth_adaptive(&vec![level; n], &p).expect("smooth");
        prop_assert_eq!(s.series.len(), n);
        prop_assert_eq!(s.thresholds.len(), s.level);
        for v in &s.series {
            prop_assert!((v - level).abs() <= 1e-9 * level);
        }
    }
}

#[test]
fn max_level_follows_the_log2_rule() {
    for l in [2usize, 4, 6, 8, 10, 20, 30] {
        for n in 1..2000 {
            let expect = if n < l - 1 {
                0
            } else {
                ((n as f64) / ((l - 1) as f64)).log2().floor() as usize
            };
            assert_eq!(dwt_max_level(n, l), expect, "n={n} L={l}");
        }
    }
    assert_eq!(dwt_max_level(10, 0), 0);
    assert_eq!(dwt_max_level(usize::MAX, 2), 63);
}

#[test]
fn universal_threshold_formula_and_edges() {
    assert!((universal_threshold(2.0, 100) - 2.0 * (2.0 * 100f64.ln()).sqrt()).abs() < 1e-15);
    assert_eq!(universal_threshold(2.0, 1), 0.0);
    assert_eq!(universal_threshold(0.0, 100), 0.0);
    assert_eq!(universal_threshold(f64::NAN, 100), 0.0);
}

#[test]
fn adaptive_smoothing_reduces_noise_on_a_trend() {
    // 60 frames (the paper's modelling window) of a slowly rising
    // coefficient with white frame-to-frame noise.
    let (mut raw_err, mut smooth_err) = (0.0, 0.0);
    for seed in 0..200 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth: Vec<f64> = (0..60)
            .map(|i| 0.05 + 0.01 * (i as f64 / 59.0) + 0.004 * (i as f64 / 9.0).sin())
            .collect();
        let x: Vec<f64> = truth
            .iter()
            .map(|t| {
                let e: f64 = StandardNormal.sample(&mut rng);
                t + 0.003 * e
            })
            .collect();
        let s = smooth_adaptive(&x, &SmoothParams::default()).expect("smooth");
        assert_eq!(s.series.len(), 60);
        assert!(s.sigma > 0.001 && s.sigma < 0.006, "sigma {}", s.sigma);
        raw_err += x
            .iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>();
        smooth_err += s
            .series
            .iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>();
    }
    let ratio = (smooth_err / raw_err).sqrt();
    eprintln!("rms error smoothed / raw = {ratio:.3}");
    assert!(ratio < 0.75, "smoothing removed too little noise: {ratio}");
}

#[test]
fn bad_inputs_give_named_errors() {
    let w = Wavelet::by_name("db2").expect("db2");
    assert_eq!(dwt(&[], &w), Err(WaveletError::Empty { param: "x" }));
    assert!(matches!(
        dwt(&[1.0, f64::NAN], &w),
        Err(WaveletError::NonFinite {
            param: "x",
            index: 1
        })
    ));
    assert!(matches!(
        idwt(&[1.0], &[1.0], &w),
        Err(WaveletError::TooShort { param: "ca", .. })
    ));
    assert!(matches!(
        idwt(&[1.0, 2.0], &[1.0], &w),
        Err(WaveletError::LengthMismatch { .. })
    ));
    assert!(matches!(waverec(&[], &w), Err(WaveletError::Empty { .. })));
    assert!(matches!(
        waverec(&[vec![1.0; 5], vec![1.0; 3]], &w),
        Err(WaveletError::LengthMismatch { .. })
    ));
    assert!(matches!(
        wavedec(&[1.0; 8], &w, Some(65)),
        Err(WaveletError::LevelOutOfRange { .. })
    ));
    assert!(matches!(
        Wavelet::by_name("db0"),
        Err(WaveletError::UnknownWavelet { .. })
    ));
    for n in 0..4 {
        assert!(matches!(
            smooth_adaptive(&vec![1.0; n], &SmoothParams::default()),
            Err(WaveletError::TooShort { param: "x", .. })
        ));
    }
    let zero = SmoothParams {
        level: Some(0),
        ..SmoothParams::default()
    };
    assert!(matches!(
        smooth_adaptive(&[1.0; 10], &zero),
        Err(WaveletError::InvalidParameter { param: "level", .. })
    ));
}
