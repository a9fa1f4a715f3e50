//! The command-line contract, run as a user would: the real binary on real
//! files, JSON on stdout, one `error:` line and a non-zero exit on bad input.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn gyrocast(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json_ok(args: &[&str]) -> Value {
    let out = gyrocast(args);
    assert!(
        out.status.success(),
        "gyrocast {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Runs a command that must fail cleanly: exit code 1 (not a panic's 101),
/// one `error:` line containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = gyrocast(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "gyrocast {args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

#[test]
fn simulate_then_analyze_recovers_the_coefficients() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.f64le");
    let truth = json_ok(&[
        "simulate",
        "--out",
        path_str(&file),
        "--rate",
        "100",
        "--duration-s",
        "1200",
        "--axes",
        "x,y",
        "--n",
        "0.2",
        "--b",
        "5",
        "--seed",
        "11",
        "--input",
        "rate",
        "--unit",
        "deg/s",
    ]);
    assert_eq!(truth["n_samples"], 120_000);
    assert_eq!(truth["truth"]["coefficients"]["N"], 0.2);
    assert_eq!(truth["units"]["N"], "deg/sqrt(h)");

    let report = json_ok(&[
        "analyze",
        path_str(&file),
        "--rate",
        "100",
        "--input",
        "rate",
        "--unit",
        "deg/s",
        "--format",
        "f64le",
        "--axes",
        "2",
        "--frame-s",
        "60",
    ]);
    assert_eq!(report["sample_rate_hz"], 100.0);
    assert_eq!(report["n_samples"], 120_000);
    assert_eq!(report["units"]["adev"], "deg/h");
    assert_eq!(report["units"]["N"], "deg/sqrt(h)");
    let axes = report["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 2);
    assert_eq!(axes[0]["name"], "x");
    for axis in axes {
        let allan = &axis["allan"];
        let n_tau = allan["tau_s"].as_array().unwrap().len();
        assert!(n_tau > 20, "dense default grid, got {n_tau}");
        for key in ["adev", "adev_lo", "adev_hi"] {
            assert_eq!(allan[key].as_array().unwrap().len(), n_tau);
        }
        let n = axis["coefficients"]["N"].as_f64().unwrap();
        let b = axis["coefficients"]["B"].as_f64().unwrap();
        assert!((n / 0.2 - 1.0).abs() < 0.05, "N = {n}");
        assert!((b / 5.0 - 1.0).abs() < 0.25, "B = {b}");
        let frames = axis["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 20);
        assert_eq!(frames[3]["start_s"], 180.0);
        assert_eq!(frames[3]["end_s"], 240.0);
        for f in frames {
            let n = f["coefficients"]["N"].as_f64().unwrap();
            assert!((n / 0.2 - 1.0).abs() < 0.2, "frame N = {n}");
        }
    }
}

#[test]
fn a_logger_csv_gives_its_rate_from_the_time_column_and_its_axes_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("log.csv");
    let mut text = String::from("Time (s),gx,gy,gz,temp\n");
    for i in 0..6000 {
        let v = hashed_noise(i as u64);
        text.push_str(&format!(
            "{:.3},{v},{},{},21.{}\n",
            f64::from(i) * 0.01,
            -v * 0.5,
            v * 0.25 + 0.01,
            i % 10
        ));
    }
    std::fs::write(&file, text).unwrap();
    let args = |extra: &[&'static str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "analyze",
            path_str(&file),
            "--input",
            "rate",
            "--unit",
            "deg/s",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |extra: &[&'static str]| {
        let a = args(extra);
        json_ok(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let report = run(&["--columns", "gx,gy,gz"]);
    let names: Vec<&str> = report["axes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["gx", "gy", "gz"]);
    assert_eq!(report["sample_rate_hz"], 100.0);
    assert_eq!(report["timing"]["rate_source"], "time_column");
    assert_eq!(report["units"]["timing.measured_rate_hz"], "Hz");
    // The Allan table of every axis, one row per tau, as in the JSON.
    let table_path = dir.path().join("allan.csv");
    let a = args(&["--columns", "gx,gy,gz", "--curve-csv"]);
    let mut a: Vec<&str> = a.iter().map(String::as_str).collect();
    a.push(path_str(&table_path));
    let with_table = json_ok(&a);
    let table = std::fs::read_to_string(&table_path).unwrap();
    let rows: Vec<&str> = table.split("\r\n").filter(|l| !l.is_empty()).collect();
    assert_eq!(
        rows[0],
        "axis,tau_s,m,n,alpha,edf,adev_deg_h,adev_lo_deg_h,adev_hi_deg_h"
    );
    let taus = with_table["axes"][0]["allan"]["tau_s"].as_array().unwrap();
    assert_eq!(rows.len(), 1 + 3 * taus.len());
    let first: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(first[0], "gx");
    assert_eq!(first[1].parse::<f64>().unwrap(), taus[0].as_f64().unwrap());
    assert_eq!(
        first[6].parse::<f64>().unwrap(),
        with_table["axes"][0]["allan"]["adev"][0].as_f64().unwrap()
    );
    // The same with the rate given: the same coefficients.
    let given = run(&["--columns", "gx,gy,gz", "--rate", "100"]);
    assert_eq!(given["timing"]["rate_source"], "declared");
    assert_eq!(given["axes"], report["axes"]);
    let a = args(&["--columns", "gx,gq"]);
    fails_with(
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        "columns: there is no column \"gq\"; the header has \"Time (s)\", \"gx\"",
    );
    let a = args(&["--rate", "200", "--columns", "gx"]);
    fails_with(
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        "the time column gives 100",
    );
}

#[test]
fn every_input_kind_and_unit_gives_the_same_curve() {
    let dir = tempfile::tempdir().unwrap();
    let mut adevs: Vec<(&str, Vec<f64>)> = Vec::new();
    for (kind, unit, format) in [
        ("rate", "deg/h", "csv"),
        ("rate", "rad/s", "f64le"),
        ("increment", "urad", "f32le"),
        ("increment", "arcsec", "csv"),
        ("angle", "deg", "f64le"),
    ] {
        let file = dir.path().join(format!("run_{kind}.{format}"));
        json_ok(&[
            "simulate",
            "--out",
            path_str(&file),
            "--rate",
            "50",
            "--duration-s",
            "200",
            "--axes",
            "x",
            "--n",
            "0.5",
            "--seed",
            "3",
            "--input",
            kind,
            "--unit",
            unit,
            "--format",
            format,
        ]);
        let report = json_ok(&[
            "analyze",
            path_str(&file),
            "--rate",
            "50",
            "--input",
            kind,
            "--unit",
            unit,
            "--format",
            format,
            "--taus",
            "1,2,5,10",
            "--frame-s",
            "100",
        ]);
        let adev: Vec<f64> = report["axes"][0]["allan"]["adev"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(adev.len(), 4, "{kind} {unit}");
        adevs.push((kind, adev));
    }
    for (kind, other) in &adevs[1..] {
        // n accumulated angles hold only n - 1 increments: one sample less.
        let tolerance = if *kind == "angle" { 1e-3 } else { 1e-6 };
        for (a, b) in adevs[0].1.iter().zip(other) {
            assert!((a / b - 1.0).abs() < tolerance, "{kind}: {a} vs {b}");
        }
    }
}

#[test]
fn bad_input_names_the_line_column_or_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    let analyze = |file: &Path, extra: &[&str]| {
        let mut args = vec!["analyze", path_str(file)];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let rate = ["--rate", "100", "--input", "rate", "--unit", "deg/s"];
    let mut good = String::from("t,x\n");
    for i in 0..3000 {
        good.push_str(&format!("{},{}\n", i as f64 / 100.0, (i % 7) as f64));
    }
    let good = write("good.csv", good.as_bytes());
    let text = write("text.csv", b"x,y\n1,2\n3,abc\n");
    let ragged = write("ragged.csv", b"x,y\n1,2\n3\n");
    let nan = write("nan.csv", b"x\n1\nNaN\n");
    let short = write("short.csv", b"x\n1\n2\n3\n");
    let truncated = write("trunc.f64le", &[0u8; 8 * 3 * 10 + 5]);

    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            analyze(&text, &rate),
            "line 3, column \"y\": \"abc\" is not a number",
        ),
        (
            analyze(&ragged, &rate),
            "line 3: 1 fields, but the header has 2",
        ),
        (analyze(&nan, &rate), "line 3, column \"x\""),
        (analyze(&short, &rate), "too few samples"),
        (
            analyze(
                &truncated,
                &[
                    "--rate", "100", "--input", "rate", "--unit", "deg/s", "--axes", "3",
                ],
            ),
            "truncated binary: 245 bytes",
        ),
        (
            analyze(
                &good,
                &["--rate", "0", "--input", "rate", "--unit", "deg/s"],
            ),
            "--rate",
        ),
        (
            analyze(&good, &["--rate=-5", "--input", "rate", "--unit", "deg/s"]),
            "--rate",
        ),
        (
            analyze(
                &good,
                &["--rate", "100", "--input", "angle", "--unit", "deg/s"],
            ),
            "use one of arcsec, deg, rad",
        ),
        (
            analyze(
                &good,
                &["--rate", "200", "--input", "rate", "--unit", "deg/s"],
            ),
            "time column gives 100",
        ),
        (
            analyze(
                &good,
                &[
                    "--rate",
                    "100",
                    "--input",
                    "rate",
                    "--unit",
                    "deg/s",
                    "--frame-s",
                    "60",
                ],
            ),
            "shorter than one frame",
        ),
        (
            analyze(
                &good,
                &[
                    "--rate", "100", "--input", "rate", "--unit", "deg/s", "--taus", "0.5,-1",
                ],
            ),
            "-1",
        ),
        (
            analyze(&dir.path().join("missing.csv"), &rate),
            "missing.csv",
        ),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&args, needle);
    }
    // Unknown kinds, units and formats are refused while parsing the flags
    // (clap's usage error, exit 2), naming the value.
    for (flag, value) in [
        ("--input", "speed"),
        ("--unit", "furlong"),
        ("--format", "f16le"),
    ] {
        let mut args = vec!["analyze", path_str(&good), "--rate", "100"];
        for (f, v) in [
            ("--input", "rate"),
            ("--unit", "deg/s"),
            ("--format", "csv"),
        ] {
            args.extend_from_slice(&[f, if f == flag { value } else { v }]);
        }
        let out = gyrocast(&args);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(value), "{stderr}");
    }
}

#[test]
fn forecast_prints_the_contract_fields() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("series.json");
    // Deng's textbook series (ANCHORS.md): a = -0.0372044, next = 3.75066.
    std::fs::write(&file, "[2.874, 3.278, 3.337, 3.390, 3.679]").unwrap();
    let r = json_ok(&["forecast", path_str(&file), "--horizon", "2"]);
    assert_eq!(r["model"], "classic");
    assert!((r["a"].as_f64().unwrap() + 0.0372044).abs() < 2e-6);
    assert_eq!(r["fitted"].as_array().unwrap().len(), 5);
    assert_eq!(r["fitted"][0], 2.874);
    assert!((r["forecast"][0].as_f64().unwrap() - 3.75066).abs() < 2e-5);
    assert_eq!(r["grade"], 1);
    assert!(r["validation"].is_null());

    let lines = dir.path().join("series.txt");
    let values: Vec<String> = (0..40)
        .map(|k| format!("{}", 1.0 + 0.01 * k as f64 + 0.002 * ((k * 7) % 5) as f64))
        .collect();
    std::fs::write(&lines, format!("# N per frame\n{}\n", values.join("\n"))).unwrap();
    for model in ["classic", "improved"] {
        let r = json_ok(&[
            "forecast",
            path_str(&lines),
            "--model",
            model,
            "--holdout",
            "10",
            "--horizon",
            "10",
        ]);
        assert_eq!(r["model"], model);
        assert_eq!(r["chosen_model"], model);
        // Fitted to the whole series, forecast past its end.
        assert_eq!(r["fitted"].as_array().unwrap().len(), 40);
        assert_eq!(r["forecast"].as_array().unwrap().len(), 10);
        for level in ["80", "95"] {
            assert_eq!(r["intervals"][level]["lo"].as_array().unwrap().len(), 10);
        }
        let v = &r["validation"];
        assert_eq!(v["against"], "raw");
        let c = v["c_ratio"].as_f64().unwrap();
        let grade = v["grade"].as_u64().unwrap();
        let expected = if c < 0.35 {
            1
        } else if c < 0.5 {
            2
        } else if c < 0.65 {
            3
        } else {
            4
        };
        assert_eq!(grade, expected, "{model}: C = {c}");
    }

    std::fs::write(&lines, "1\n2\nabc\n").unwrap();
    fails_with(&["forecast", path_str(&lines)], "line 3");
    std::fs::write(&lines, "1\n2\n").unwrap();
    fails_with(&["forecast", path_str(&lines)], "");
}

#[test]
fn forecast_with_standard_errors_and_a_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("n.csv");
    // A drift of 60 % over 60 frames with 11 % estimation noise, as
    // value,std_error pairs.
    let rows: Vec<String> = (0..60)
        .map(|k| {
            let truth = 0.005 * (1.0 + 0.01 * k as f64);
            let noise = 0.11 * truth * (((k * 37) % 11) as f64 - 5.0) / 5.0;
            format!("{},{}", truth + noise, 0.11 * truth)
        })
        .collect();
    std::fs::write(&file, rows.join("\n")).unwrap();
    let r = json_ok(&[
        "forecast",
        path_str(&file),
        "--model",
        "auto",
        "--horizon",
        "20",
        "--holdout",
        "20",
        "--threshold",
        "0.0095",
    ]);
    assert_eq!(r["model"], "auto");
    assert!(r["chosen_model"].is_string() && r["chosen_model"] != "auto");
    assert_eq!(r["auto"]["scores"].as_array().unwrap().len(), 5);
    assert!(r["interval_basis"]["point_se_rms"].as_f64().unwrap() > 0.0);
    let f = r["forecast"].as_array().unwrap();
    for (k, v) in f.iter().enumerate() {
        let v = v.as_f64().unwrap();
        let (lo80, hi80) = (
            &r["intervals"]["80"]["lo"][k],
            &r["intervals"]["80"]["hi"][k],
        );
        let (lo95, hi95) = (
            &r["intervals"]["95"]["lo"][k],
            &r["intervals"]["95"]["hi"][k],
        );
        assert!(lo95.as_f64() < lo80.as_f64() && lo80.as_f64() < Some(v));
        assert!(Some(v) < hi80.as_f64() && hi80.as_f64() < hi95.as_f64());
    }
    // The truth reaches 0.0095 deg/sqrt(h) about 30 frames on: likely but
    // not certain within 20 steps of a noisy 60-frame history.
    let p = r["threshold"]["p_exceed"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p), "{p}");
    let v = &r["validation"];
    assert_eq!(v["predicted"].as_array().unwrap().len(), 20);
    assert!(v["baselines"]["linear"]["mae"].as_f64().unwrap() > 0.0);
    assert!(v["skill"].is_number());
    assert!(v["signal"]["grade_label"].is_string());
    // Mixed points (some with a standard error, some without) are refused.
    std::fs::write(&file, "1,0.1\n2\n3,0.1\n4,0.1\n").unwrap();
    fails_with(
        &["forecast", path_str(&file)],
        "point 2 has no standard error",
    );
}

/// Rows of a Stable32 table: (AF, sigma, min sigma, max sigma).
fn stable32_table(name: &str) -> Vec<(usize, f64, f64, f64)> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/stable32")
            .join(name),
    )
    .unwrap();
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
            (f[0] as usize, f[5], f[4], f[6])
        })
        .collect()
}

/// The published reference files through the command line, exactly as a
/// user would feed them: bare columns of numbers, the OCXO's raw Hz (with
/// its 1e7 offset) as a rate, PHASE.DAT as an accumulated angle. With
/// `--noise-types data` the bands take the noise type the data name at
/// every tau, as Stable32 does.
#[test]
fn stable32_reference_files_through_the_cli() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/stable32");
    for (file, kind, table, scale, tol) in [
        ("ocxo_frequency.txt", "rate", "oadev_octave.txt", 1e7, 2e-3),
        (
            "PHASE.DAT",
            "angle",
            "phase_dat_oadev_octave.txt",
            1.0,
            1e-4,
        ),
    ] {
        let unit = if kind == "rate" { "deg/h" } else { "arcsec" };
        let path = dir.join(file);
        let report = json_ok(&[
            "analyze",
            path_str(&path),
            "--rate",
            "1",
            "--input",
            kind,
            "--unit",
            unit,
            "--taus",
            "octave",
            "--noise-types",
            "data",
        ]);
        assert_eq!(report["noise_types"], "data");
        assert!(report["axes"][0]["frames"].as_array().unwrap().is_empty());
        assert!(report["warnings"][0].as_str().unwrap().contains("frame"));
        let allan = &report["axes"][0]["allan"];
        let get = |k: &str, i: usize| allan[k][i].as_f64().unwrap() / scale;
        let m: Vec<u64> = allan["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        for (af, sigma, lo, hi) in stable32_table(table) {
            let i = m
                .iter()
                .position(|&x| x == af as u64)
                .unwrap_or_else(|| panic!("{file}: no m = {af}"));
            assert!(
                (get("adev", i) / sigma - 1.0).abs() < tol,
                "{file} m={af}: {} vs {sigma}",
                get("adev", i)
            );
            let bound_tol = if af <= 512 { 0.01 } else { 0.1 } * sigma;
            assert!(
                (get("adev_lo", i) - lo).abs() < bound_tol,
                "{file} m={af} lo {} vs {lo}",
                get("adev_lo", i)
            );
            assert!(
                (get("adev_hi", i) - hi).abs() < bound_tol,
                "{file} m={af} hi {} vs {hi}",
                get("adev_hi", i)
            );
        }
    }
}

/// By default a band's noise type departs from the data's only where fewer
/// than 30 averages named it and the fitted model does not support it. On
/// the OCXO's longest taus (4-8 averages), Stable32's B1 ratio names white
/// FM, a type the fitted model gives no share there.
#[test]
fn default_bands_depart_from_stable32_only_where_few_averages_named_the_type() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/stable32/ocxo_frequency.txt");
    let run = |noise_types: &str| {
        json_ok(&[
            "analyze",
            path_str(&path),
            "--rate",
            "1",
            "--input",
            "rate",
            "--unit",
            "deg/h",
            "--taus",
            "octave",
            "--noise-types",
            noise_types,
        ])
    };
    let (model, data) = (run("model"), run("data"));
    assert_eq!(model["noise_types"], "model");
    let (a, b) = (&model["axes"][0]["allan"], &data["axes"][0]["allan"]);
    assert_eq!(a["adev"], b["adev"]);
    let n_phase = a["n_phase"].as_u64().unwrap();
    let mut departed = Vec::new();
    for (i, m) in a["m"].as_array().unwrap().iter().enumerate() {
        let m = m.as_u64().unwrap();
        if a["alpha"][i] == b["alpha"][i] {
            assert_eq!(a["adev_lo"][i], b["adev_lo"][i], "m = {m}");
            assert_eq!(a["adev_hi"][i], b["adev_hi"][i], "m = {m}");
        } else {
            assert!(
                (n_phase - 1) / m < 30,
                "m = {m}: {} averages",
                (n_phase - 1) / m
            );
            departed.push((m, b["alpha"][i].as_i64().unwrap()));
        }
    }
    assert!(departed.contains(&(2048, 0)), "{departed:?}");
    assert!(departed.contains(&(4096, 0)), "{departed:?}");
}

#[test]
fn deviation_prints_the_chosen_deviation_beside_the_fit_and_as_a_table() {
    use gyrocast::allan::{Deviation, Series, TauSpec, averaging_factors, deviation_curve};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ramp.f64le");
    // A rate ramp of 200 deg/h^2 on white noise, written in deg/h (the
    // internal unit, so the file's values are the analysed ones).
    simulate(
        &file,
        "50",
        "1800",
        &[
            "--axes", "x", "--n", "0.05", "--r", "200", "--unit", "deg/h",
        ],
    );
    let table_path = dir.path().join("ohdev.csv");
    let analyze = |extra: &[&str]| {
        let mut a = vec![
            "analyze",
            path_str(&file),
            "--rate",
            "50",
            "--input",
            "rate",
            "--unit",
            "deg/h",
            "--taus",
            "octave",
        ];
        a.extend_from_slice(extra);
        json_ok(&a)
    };
    let report = analyze(&["--deviation", "ohdev", "--curve-csv", path_str(&table_path)]);
    let axis = &report["axes"][0];
    let got = &axis["deviation"];
    assert_eq!(got["deviation"], "ohdev");
    assert_eq!(got["unit"], "deg/h");

    // The same numbers as the library's curve of the file's samples.
    let bytes = std::fs::read(&file).unwrap();
    let rate: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let ms = averaging_factors(&TauSpec::Octave, rate.len() + 1, 0.02).unwrap();
    let want = deviation_curve(Series::Rate(&rate), 0.02, &ms, Deviation::Ohdev).unwrap();
    let values = |key: &str| -> Vec<f64> {
        got[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    for (key, want) in [("dev", &want.dev), ("lo", &want.lo), ("hi", &want.hi)] {
        let got = values(key);
        assert_eq!(got.len(), want.len(), "{key}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-12 * w.abs(), "{key}: {g} vs {w}");
        }
    }
    // The ramp lifts the fit's OADEV at the longest taus; OHDEV does not
    // see it.
    let adev = axis["allan"]["adev"].as_array().unwrap();
    let last = want.dev.len() - 1;
    let oadev_last = adev[last].as_f64().unwrap();
    assert!(
        oadev_last > 5.0 * want.dev[last],
        "oadev {oadev_last} vs ohdev {}",
        want.dev[last]
    );

    // The table: ohdev's columns, one row per tau.
    let table = std::fs::read_to_string(&table_path).unwrap();
    let rows: Vec<&str> = table.split("\r\n").filter(|l| !l.is_empty()).collect();
    assert_eq!(
        rows[0],
        "axis,tau_s,m,n,alpha,edf,ohdev_deg_h,ohdev_lo_deg_h,ohdev_hi_deg_h"
    );
    assert_eq!(rows.len(), 1 + want.dev.len());
    let first: Vec<f64> = rows[1]
        .split(',')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(first[5], want.dev[0]);

    // TDEV is tau MDEV / sqrt 3, in arcsec (deg/h times s).
    let mdev = analyze(&["--deviation", "mdev"]);
    let tdev = analyze(&["--deviation", "tdev"]);
    let tdev = &tdev["axes"][0]["deviation"];
    assert_eq!(tdev["unit"], "arcsec");
    let mdev = &mdev["axes"][0]["deviation"];
    for i in 0..mdev["dev"].as_array().unwrap().len() {
        let tau = mdev["tau_s"][i].as_f64().unwrap();
        let expected = tau * mdev["dev"][i].as_f64().unwrap() / 3f64.sqrt();
        let t = tdev["dev"][i].as_f64().unwrap();
        assert!(
            (t - expected).abs() <= 1e-12 * expected,
            "{t} vs {expected}"
        );
    }
    // Without the flag, no deviation: the report is as before.
    assert!(analyze(&[])["axes"][0].get("deviation").is_none());
}

#[test]
fn export_kalibr_writes_the_largest_axis_in_kalibrs_units() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.f64le");
    simulate(
        &file,
        "100",
        "600",
        &["--axes", "x,y", "--n", "0.1", "--seed", "3"],
    );
    let out = gyrocast(&[
        "analyze",
        path_str(&file),
        "--rate",
        "100",
        "--axes",
        "2",
        "--input",
        "rate",
        "--unit",
        "deg/s",
        "--json",
    ]);
    assert!(out.status.success());
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let json_path = dir.path().join("run.json");
    std::fs::write(&json_path, &out.stdout).unwrap();
    let yaml_path = dir.path().join("imu.yaml");
    let out = gyrocast(&[
        "export",
        "kalibr",
        path_str(&json_path),
        "--topic",
        "/imu/data",
        "--out",
        path_str(&yaml_path),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let yaml = std::fs::read_to_string(&yaml_path).unwrap();
    let value = |key: &str| -> f64 {
        yaml.lines()
            .find_map(|l| l.strip_prefix(&format!("{key}: ")))
            .unwrap_or_else(|| panic!("no {key}: {yaml}"))
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let largest_n = (0..2)
        .map(|i| report["axes"][i]["coefficients"]["N"].as_f64().unwrap())
        .fold(0.0, f64::max);
    // By hand: deg/sqrt(h) x (pi / 180) rad/deg / 60 sqrt(s)/sqrt(h).
    let n = value("gyroscope_noise_density");
    assert!((n / (largest_n * 0.017_453_292_519_943_3 / 60.0) - 1.0).abs() < 1e-6);
    assert_eq!(value("update_rate"), 100.0);
    assert!(yaml.contains("rostopic: /imu/data\n"));
    // K is not resolved in 10 minutes of white noise: a bound, said so.
    assert!(value("gyroscope_random_walk") > 0.0);
    assert!(
        yaml.contains("K not resolved by this run; at most"),
        "{yaml}"
    );

    fails_with(
        &["export", "kalibr", path_str(&file)],
        "not the JSON of `gyrocast analyze --json`",
    );
}

#[test]
fn gaps_are_refused_by_default_and_split_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("gappy.csv");
    // 100 Hz: 2500 samples, 3 s missing, 2500 samples, 1 s missing, 100
    // samples (under one 20 s frame).
    let mut text = String::from("t,x\n");
    let mut t = 0.0;
    for i in 0..5100u32 {
        if i == 2500 {
            t += 3.0;
        }
        if i == 5000 {
            t += 1.0;
        }
        let v = hashed_noise(u64::from(i));
        text.push_str(&format!("{t:.2},{v}\n"));
        t += 0.01;
    }
    std::fs::write(&file, text).unwrap();
    let base = [
        "analyze",
        path_str(&file),
        "--input",
        "rate",
        "--unit",
        "deg/s",
    ];
    fails_with(
        &base,
        "2 gap(s) longer than 1.5 sample periods, the first 3",
    );
    fails_with(&base, "after sample 2499 (at 24.99 s)");
    fails_with(&base, "Give --gaps split");
    let table = dir.path().join("allan.csv");
    let mut split = base.to_vec();
    split.extend(["--gaps", "split", "--curve-csv", path_str(&table)]);
    let out = json_ok(&split);
    let stretches = out["stretches"].as_array().unwrap();
    let offsets: Vec<f64> = stretches
        .iter()
        .map(|s| s["offset_s"].as_f64().unwrap())
        .collect();
    assert_eq!(offsets.len(), 2);
    assert!(
        (offsets[0] - 0.0).abs() < 1e-9 && (offsets[1] - 28.0).abs() < 1e-9,
        "{offsets:?}"
    );
    for s in stretches {
        assert_eq!(s["report"]["n_samples"], 2500);
        assert_eq!(
            s["report"]["axes"][0]["frames"].as_array().unwrap().len(),
            1
        );
    }
    assert_eq!(out["dropped"][0]["n_samples"], 100);
    // One table per stretch, numbered.
    for k in [1, 2] {
        let t = std::fs::read_to_string(dir.path().join(format!("allan-{k}.csv"))).unwrap();
        assert!(t.starts_with("axis,tau_s,"), "{t:.40}");
    }
    assert!(!table.exists());
}

/// A frame of noise whose curve the likelihood-ratio selection fits with Q
/// and N, each within two standard errors of zero: the two bases are
/// nearly collinear over the taus of a 10 s frame. Before method 7 both
/// were unresolved and the frame had no coefficient at all; now Q is
/// dropped and N refitted, and it agrees with the other frame's.
#[test]
fn collinear_terms_that_are_insignificant_alone_are_not_all_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("noise.csv");
    let mut text = String::from("time,gx\n");
    for i in 0..2000u64 {
        text.push_str(&format!("{:.2},{}\n", i as f64 * 0.01, hashed_noise(i)));
    }
    std::fs::write(&path, text).unwrap();
    let report = json_ok(&[
        "analyze",
        path_str(&path),
        "--input",
        "rate",
        "--unit",
        "deg/s",
        "--frame-s",
        "10",
        "--json",
    ]);
    assert_eq!(report["method"]["version"], 7);
    let frames = report["axes"][0]["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    let n: Vec<(f64, f64)> = frames
        .iter()
        .map(|f| {
            let n = f["coefficients"]["N"].as_f64();
            assert!(
                n.is_some(),
                "N unresolved in frame {}: {}",
                f["index"],
                f["unresolved"]
            );
            (n.unwrap(), f["std_error"]["N"].as_f64().unwrap())
        })
        .collect();
    assert_eq!(frames[1]["selected_terms"], serde_json::json!(["N"]));
    let (a, b) = (n[0], n[1]);
    assert!(
        (a.0 - b.0).abs() < 2.0 * (a.1 * a.1 + b.1 * b.1).sqrt(),
        "{n:?}"
    );
}

#[test]
fn export_from_a_database_that_is_not_there_creates_none() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("typo.db");
    let url = format!("sqlite://{}", db.display());
    fails_with(
        &["export", "kalibr", "3", "--db", &url],
        "there is no database at",
    );
    assert!(!db.exists());
}

/// A hash of `i` in [-0.5, 0.5): noise without a period, the same in
/// every run.
fn hashed_noise(i: u64) -> f64 {
    let h = (i ^ 0x9e37_79b9_7f4a_7c15).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// `gyrocast simulate --out FILE --rate HZ --duration-s S` with `extra`.
fn simulate(file: &Path, rate: &str, duration_s: &str, extra: &[&str]) -> Value {
    let mut args = vec![
        "simulate",
        "--out",
        path_str(file),
        "--rate",
        rate,
        "--duration-s",
        duration_s,
    ];
    args.extend_from_slice(extra);
    json_ok(&args)
}
