//! `lightseek-lab simulate` end to end: files, columns, summary, errors.

use std::time::Duration;

use lightseek_testkit::process::Spawn;
use lightseek_testkit::temp_dir;

/// Long enough for a 30 s simulation with figures on a loaded debug build.
const RUN_TIMEOUT: Duration = Duration::from_secs(600);

#[test]
fn simulate_compare_writes_trace_summary_and_figures() {
    let tmp = temp_dir("lightseek-cli-compare");
    let dir = tmp.path().join("out");
    let out = Spawn::bin("lightseek-lab")
        .args(["simulate", "--preset", "seed-sim", "--compare", "--duration", "30", "--out"])
        .arg(&dir)
        .run(RUN_TIMEOUT);
    assert!(out.status.success(), "{}", out.stderr);
    let stdout = out.stdout;
    assert!(stdout.contains("seed-sim / gekf") && stdout.contains("seed-sim / classic"), "{stdout}");
    for design in ["gekf", "classic"] {
        let csv = std::fs::read_to_string(dir.join(format!("trace_{design}.csv"))).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(header.starts_with("t,x,y,f,a_x,a_y,src_x,src_y,theta"), "{header}");
        // 30 s at 100 rows per second, plus the header.
        assert_eq!(csv.lines().count(), 3001);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.as_array().unwrap().len(), 2);
    assert!(summary[0]["final_distance_m"].as_f64().unwrap().is_finite());
    for fig in ["x.png", "y.png", "path.png", "f.png", "a_x.png", "a_y.png", "j_x.png", "j_y.png"] {
        let len = std::fs::metadata(dir.join(fig)).unwrap().len();
        assert!(len > 10_000, "{fig} is only {len} bytes");
    }
}

#[test]
fn bad_preset_is_refused_naming_the_key() {
    let tmp = temp_dir("lightseek-cli-bad");
    let dir = tmp.path();
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../presets/seed-sim.toml"))
        .unwrap()
        .replace("r = 0.5", "r = -0.5");
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = Spawn::bin("lightseek-lab")
        .args(["simulate", "--no-plots", "--preset"])
        .arg(&path)
        .arg("--out")
        .arg(dir.join("o"))
        .run(RUN_TIMEOUT);
    assert_eq!(out.code(), Some(2));
    let stderr = out.stderr;
    assert!(stderr.contains("gekf.r") && stderr.contains("> 0"), "{stderr}");
}
