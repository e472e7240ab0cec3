//! `scaffolding tactile`: the object list, the glance's JSON and PNG, recorded datasets, and exit
//! code 2 on bad arguments.

use crate::common::scaffolding;

#[test]
fn objects_lists_every_stimulus_name() {
    let out = scaffolding(&["tactile", "objects"]);
    assert!(out.status.success());
    let names: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split('\t').next().unwrap().to_owned())
        .collect();
    assert_eq!(names, ["flat", "edge", "cylinder", "groove"]);
}

#[test]
fn glance_json_has_the_documented_shape() {
    let out = scaffolding(&[
        "tactile", "glance", "--object", "edge", "--x", "-0.25", "--phi", "0.1", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["object"], "edge");
    assert_eq!(v["x"], -0.25);
    assert!((v["phi"].as_f64().unwrap() - 0.1).abs() < 1e-6);
    assert_eq!(v["event"], "tactile");
    let rows = v["pressure"].as_array().unwrap();
    assert_eq!(rows.len(), 16);
    assert!(rows.iter().all(|r| r.as_array().unwrap().len() == 16));
    let peak = rows
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .map(|p| p.as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!((0.05..=1.0).contains(&peak));
}

#[test]
fn glance_writes_an_upscaled_png() {
    let dir = std::env::temp_dir().join(format!("tactile-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("edge.png");
    let out = scaffolding(&[
        "tactile",
        "glance",
        "--object",
        "edge",
        "--x",
        "0",
        "--phi",
        "0",
        "--model",
        "point",
        "--png",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // Width and height in the IHDR chunk: 16 taxels × 16 pixels.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 256);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 256);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_glance_arguments_exit_with_code_2() {
    for (args, message) in [
        (
            ["--object", "sphere", "--x", "0", "--phi", "0"],
            "unknown object",
        ),
        (["--object", "edge", "--x", "1.5", "--phi", "0"], "x = 1.5"),
        (["--object", "edge", "--x", "0", "--phi", "-1"], "phi = -1"),
    ] {
        let mut all = vec!["tactile", "glance"];
        all.extend(args);
        let out = scaffolding(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(message), "{stderr}");
    }
}

#[test]
fn record_writes_the_simulated_dataset_that_info_and_the_reader_see() {
    use scaffolding::recording::Recording;
    use scaffolding::tactile::{ControllerConfig, Grid, Model, SensorConfig, Simulator};

    let dir = std::env::temp_dir().join(format!("cli-tactile-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("grid.mcap");
    let file = path.to_str().unwrap();
    let out = scaffolding(&[
        "tactile",
        "record",
        "--grid",
        "5x3",
        "--objects",
        "edge,groove",
        "--seed",
        "4",
        "--model",
        "point",
        "--out",
        file,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = scaffolding(&["tactile", "info", file, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(v["glances"], 30);
    assert_eq!(v["objects"]["edge"], 15);
    assert_eq!(v["objects"]["groove"], 15);
    assert_eq!(v["pose_ranges"]["x"]["min"], -1.0);

    let recording = Recording::open(&path).unwrap();
    // A reader can set up a live simulator like the one that recorded the file.
    assert_eq!(recording.metadata()["model"], "point");
    assert_eq!(recording.metadata()["sensor"], "arm");
    let recorded = recording.glances().unwrap();
    let sensor = SensorConfig {
        model: Model::Point,
        ..SensorConfig::default()
    };
    let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
    let expected = sim.dataset(Grid { nx: 5, nphi: 3 }, &[1, 3], 4).unwrap();
    assert_eq!(recorded.len(), expected.len());
    for (i, g) in recorded.iter().enumerate() {
        assert_eq!(g.pressure.as_slice(), expected.pressure_of(i));
        assert_eq!((g.x, g.phi), (expected.pose[i].x, expected.pose[i].phi));
        assert_eq!(g.event, expected.event[i].name());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn record_rejects_bad_grids_and_objects_with_exit_code_2() {
    for args in [
        &["tactile", "record", "--grid", "41", "--out", "unused.mcap"][..],
        &[
            "tactile",
            "record",
            "--grid",
            "1x41",
            "--out",
            "unused.mcap",
        ],
        &["tactile", "record", "--out", "unused.mcap"],
        &[
            "tactile",
            "record",
            "--grid",
            "5x5",
            "--objects",
            "sphere",
            "--out",
            "unused.mcap",
        ],
    ] {
        let out = scaffolding(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}
