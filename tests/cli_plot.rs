//! `gyrocast analyze --plot`: the Allan chart of one axis as an SVG file;
//! and the progress bars of `analyze` and `simulate`, which a pipe (as
//! here: a `Command`'s stderr) never sees.

mod common;

use std::process::Command;

fn analyze(file: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("analyze")
        .arg(file)
        .args([
            "--rate",
            "100",
            "--input",
            "rate",
            "--unit",
            "deg/s",
            "--frame-s",
            "20",
        ])
        .args(extra)
        .output()
        .expect("analyze runs")
}

fn no_bar(stderr: &[u8]) {
    let text = String::from_utf8_lossy(stderr);
    for c in ['\r', '\u{1b}', '█', '░', '▏', '=', '#'] {
        assert!(!text.contains(c), "progress output on a pipe: {text:?}");
    }
}

#[test]
fn plot_writes_the_allan_chart_and_pipes_get_no_progress_bar() {
    let dir = tempfile::tempdir().unwrap();
    let sim = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .arg("simulate")
        .arg("--out")
        .arg(dir.path().join("g.csv"))
        .args([
            "--rate",
            "100",
            "--duration-s",
            "120",
            "--axes",
            "roll,pitch",
        ])
        .args(["--n", "0.01", "--b", "0.004", "--seed", "9"])
        .output()
        .expect("simulate runs");
    assert!(sim.status.success());
    no_bar(&sim.stderr);
    let file = dir.path().join("g.csv");

    for (axis, extra) in [("roll", vec![]), ("pitch", vec!["--plot-axis", "pitch"])] {
        let svg_path = dir.path().join(format!("{axis}.svg"));
        let mut args = vec!["--plot", svg_path.to_str().unwrap()];
        args.extend(extra);
        let out = analyze(&file, &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(report["axes"].as_array().unwrap().len(), 2);

        let svg = std::fs::read_to_string(&svg_path).expect("plot written");
        let doc = roxmltree::Document::parse(&svg).expect("the plot is XML");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let text: String = doc
            .descendants()
            .filter(|n| n.is_text())
            .filter_map(|n| n.text())
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            text.contains(&format!("axis {axis}")),
            "title names the axis: {text}"
        );
        assert!(text.contains("(s)"), "tau axis label with its unit: {text}");
        assert!(
            text.contains("deg/h"),
            "deviation axis label with its unit: {text}"
        );
    }

    let out = analyze(&file, &["--plot", "x.svg", "--plot-axis", "yaw"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--plot-axis") && stderr.contains("roll, pitch"),
        "{stderr}"
    );
}
