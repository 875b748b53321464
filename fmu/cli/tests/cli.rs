//! The `psu6` binary end to end: files, CSV values against the numeric model, native against
//! FMU, and clear failures. `--via fmu` needs the `importer` feature and
//! `target/fmu/wind_tunnel.fmu` (tests/run.sh builds it); without them that test skips.

use std::path::Path;
use std::process::{Command, Output};

use psu6::simulate::csv_header;
use psu6_model::{motion, Rig, Wrench};

fn psu6(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_psu6")).args(args).current_dir(root()).output().expect("psu6 runs")
}

mod common;

use common::root;

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    (header, rows)
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn simulate(out: &Path, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut args = vec!["simulate", "--out", out.to_str().unwrap()];
    args.extend(extra);
    let output = psu6(&args);
    assert!(output.status.success(), "{}", stderr(&output));
    let printed = String::from_utf8_lossy(&output.stdout);
    let files: Vec<&str> = printed.lines().collect();
    assert_eq!(files.len(), 3, "{printed}");
    for png in &files[1..] {
        let bytes = std::fs::read(png).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000, "{png} is a picture");
    }
    read_csv(Path::new(files[0]))
}

#[test]
fn pitch_csv_has_the_columns_and_the_numeric_models_values() {
    let dir = tempfile::tempdir().unwrap();
    let (header, rows) = simulate(dir.path(), &[]);
    assert_eq!(header, csv_header());
    assert_eq!(rows.len(), 2001);
    let rig = Rig::wind_tunnel();
    for row in &rows {
        let t = row[0];
        let m = motion::pure_pitch(10f64.to_radians(), 1.0, t);
        let inputs: Vec<f64> = m.q.iter().chain(m.qd.iter()).chain(m.qdd.iter()).copied().collect();
        assert_eq!(&row[1..19], inputs.as_slice(), "t = {t}: the inputs are the paper's pitch law");
        let kin = rig.kinematics(&m).unwrap();
        let forces = rig.inverse_dynamics(&rig.platform, &kin, &Wrench::default()).unwrap();
        let want: Vec<f64> = [kin.slider_positions(), kin.slider_velocities(), kin.slider_accelerations(), forces]
            .iter()
            .flat_map(|v| v.iter().copied())
            .collect();
        for (group, (got, want)) in row[19..].chunks(6).zip(want.chunks(6)).enumerate() {
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() <= 1e-9 * scale, "t = {t}, group {group}: {g} vs {w}");
            }
        }
    }
}

#[test]
#[cfg(feature = "importer")]
fn native_and_fmu_paths_agree() {
    if common::built_fmu("wind_tunnel.fmu").is_none() {
        return;
    }
    let (native, fmu) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for motion in [&["--motion", "pitch"][..], &["--motion", "sine6", "--duration", "0.5"][..]] {
        let (_, a) = simulate(native.path(), motion);
        let mut args = motion.to_vec();
        args.extend(["--via", "fmu"]);
        let (_, b) = simulate(fmu.path(), &args);
        assert_eq!(a.len(), b.len());
        let scale = a.iter().flat_map(|r| r[19..].iter()).fold(0.0f64, |m, v| m.max(v.abs()));
        for (ra, rb) in a.iter().zip(&b) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() <= 1e-9 * scale, "{motion:?}: {x} vs {y}");
            }
        }
    }
}

#[test]
#[cfg(not(feature = "importer"))]
fn without_the_importer_via_fmu_says_how_to_get_it() {
    let output = psu6(&["simulate", "--via", "fmu", "--fmu", "Cargo.toml"]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("--features importer"), "{}", stderr(&output));
}

#[test]
fn a_motion_file_gives_the_same_as_the_built_in_law() {
    let dir = tempfile::tempdir().unwrap();
    let (_, reference) = simulate(dir.path(), &["--duration", "0.2"]);
    let file = dir.path().join("recorded.csv");
    let mut text = String::from("time, pitch_dot,pitch,pitch_ddot\n");
    for row in &reference {
        text += &format!("{:?},{:?},{:?},{:?}\n", row[0], row[11], row[5], row[17]);
    }
    std::fs::write(&file, text).unwrap();
    let (_, replay) = simulate(dir.path(), &["--motion", file.to_str().unwrap()]);
    assert_eq!(replay, reference);
}

#[test]
fn check_reports_mobility_home_forces_and_extremes() {
    let output = psu6(&["check"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let report = String::from_utf8_lossy(&output.stdout);
    for expected in [
        "= 6; numeric: loop-closure null space of dimension 6",
        "F = -45.2149 N",
        "F = +34.0545 N",
        "minimum strut-to-rail angle",
        "stroke used",
    ] {
        assert!(report.contains(expected), "{expected:?} in\n{report}");
    }
}

#[test]
fn bad_arguments_fail_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.toml");
    let text = psu6_model::geometry::DEFAULT_GEOMETRY.replacen("branch = -1", "branch = 3", 1);
    std::fs::write(&broken, text).unwrap();
    let unknown_column = dir.path().join("motion.csv");
    std::fs::write(&unknown_column, "time,pitch,flap\n0,0,0\n").unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["simulate", "--geometry", broken.to_str().unwrap()], "chain 2: `branch`: must be +1 or -1, found 3"),
        (&["check", "--geometry", broken.to_str().unwrap()], "broken.toml: chain 2: `branch`"),
        (&["simulate", "--motion", "wobble"], "unknown motion \"wobble\""),
        (&["simulate", "--duration", "-2"], "the duration must be positive, got -2 s"),
        (&["simulate", "--motion", unknown_column.to_str().unwrap()], "unknown column `flap`"),
    ];
    for (args, message) in cases {
        let output = psu6(args);
        assert!(!output.status.success(), "{args:?} must fail");
        assert!(stderr(&output).contains(message), "{args:?}: {:?} in {}", message, stderr(&output));
    }
}

#[test]
fn an_unreachable_sample_names_the_time_and_chain() {
    let dir = tempfile::tempdir().unwrap();
    let output = psu6(&["simulate", "--motion", "sine6", "--amplitude", "30", "--out", dir.path().to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("t = 0 s: chain 5: unreachable"), "{}", stderr(&output));
}

#[test]
fn a_motion_beyond_the_stroke_fails_check_and_simulate_naming_the_slider() {
    let dir = tempfile::tempdir().unwrap();
    let motion = dir.path().join("beyond.csv");
    std::fs::write(&motion, "time,pitch\n0,0\n0.001,0.52\n0.002,0\n").unwrap();
    let expected = "slider 2 leaves its stroke [-1.3, -0.6] m, by up to 36.3 mm (t = 0.001 s)";
    let check = psu6(&["check", "--motion", motion.to_str().unwrap()]);
    assert!(!check.status.success() && stderr(&check).contains(expected), "{}", stderr(&check));
    assert!(String::from_utf8_lossy(&check.stdout).contains("OUTSIDE [-1.3, -0.6]"), "the report is printed");
    let out = dir.path().join("out");
    let simulate = psu6(&["simulate", "--motion", motion.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!simulate.status.success() && stderr(&simulate).contains(expected), "{}", stderr(&simulate));
    assert!(out.join("wind_tunnel_beyond.csv").exists(), "the results are written all the same");
    let inside = psu6(&["check", "--motion", "pitch", "--amplitude", "10"]);
    assert!(inside.status.success(), "{}", stderr(&inside));
}

#[test]
fn motion_files_as_fmpy_writes_them_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let (_, reference) = simulate(dir.path(), &["--duration", "0.01"]);
    let file = dir.path().join("fmpy.csv");
    let mut text = String::from("\u{feff}# written by a tool\n\"time\",\"pitch\",\"pitch_dot\",\"pitch_ddot\"\n");
    for row in &reference {
        text += &format!("{:?},{:?},{:?},{:?}\n", row[0], row[5], row[11], row[17]);
    }
    std::fs::write(&file, text).unwrap();
    let (_, replay) = simulate(dir.path(), &["--motion", file.to_str().unwrap()]);
    assert_eq!(replay, reference);
}

#[test]
fn bad_motion_files_and_options_name_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let cases = [
        (vec![file("twice.csv", "time,pitch,pitch\n0,0,0\n")], "twice.csv line 1: column `pitch` appears twice"),
        (vec![file("extra.csv", "time,pitch\n0,0\n0.001,0,7\n")], "extra.csv line 3: 3 cells, the header has 2"),
        (
            vec![file("nan.csv", "time,pitch\n0,0\nNaN,0\n")],
            "nan.csv line 3, column `time`: \"NaN\" is not a finite number",
        ),
        (vec![file("inf.csv", "time,roll\n0,inf\n")], "inf.csv line 2, column `roll`: \"inf\" is not a finite number"),
        (
            vec![file("ok.csv", "time,pitch\n0,0\n"), "--amplitude".into(), "5".into()],
            "--amplitude is for the built-in motions",
        ),
    ];
    for (motion, message) in cases {
        let mut args = vec!["check".to_string(), "--motion".to_string()];
        args.extend(motion);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = psu6(&args);
        assert!(!output.status.success(), "{args:?} must fail");
        assert!(stderr(&output).contains(message), "{args:?}: {message:?} in {}", stderr(&output));
    }
}

#[test]
fn help_explains_every_option_and_ends_with_examples() {
    for command in [&["--help"][..], &["simulate", "--help"], &["fmu", "--help"], &["check", "--help"]] {
        let output = psu6(command);
        let help = String::from_utf8_lossy(&output.stdout);
        assert!(output.status.success() && help.trim_end().contains("Examples:\n  psu6 fmu"), "{help}");
        let undocumented: Vec<&str> =
            help.lines().filter(|l| l.trim_start().starts_with("--") && !l.trim_start().contains("  ")).collect();
        assert!(undocumented.is_empty(), "{command:?}: {undocumented:?}");
    }
    let simulate = String::from_utf8_lossy(&psu6(&["simulate", "--help"]).stdout).into_owned();
    for unit in ["time` column (s", "(rad)", "(N·m)"] {
        assert!(simulate.contains(unit), "{unit} in {simulate}");
    }
}

#[test]
fn outside_a_checkout_check_works_and_fmu_says_what_it_needs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_psu6"))
            .args(args)
            .current_dir(dir.path())
            .env_remove("PSU6_WORKSPACE")
            .output()
            .unwrap()
    };
    let check = run(&["check"]);
    assert!(check.status.success(), "the built-in rig needs no checkout: {}", stderr(&check));
    let fmu = run(&["fmu"]);
    assert!(!fmu.status.success());
    assert!(stderr(&fmu).contains("pass --workspace DIR"), "{}", stderr(&fmu));
    let wrong = run(&["--workspace", dir.path().to_str().unwrap(), "fmu"]);
    assert!(stderr(&wrong).contains("is not a psu6 source tree"), "{}", stderr(&wrong));
}

#[test]
fn unbounded_work_and_overflowing_results_are_errors_not_hangs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let long = psu6(&["simulate", "--duration", "1e5", "--out", out]);
    assert!(!long.status.success());
    assert!(stderr(&long)
        .contains("more than the limit of 1000000: shorten --duration or raise the limit with --max-samples"));
    let huge = dir.path().join("huge.csv");
    std::fs::write(&huge, "time,pitch_ddot\n0,1e308\n0.001,1e308\n").unwrap();
    let output = psu6(&["simulate", "--motion", huge.to_str().unwrap(), "--out", out]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("t = 0 s: F1 = NaN: the inputs are too large"), "{}", stderr(&output));
}

#[test]
fn a_one_sample_motion_is_a_clear_error_for_the_plots() {
    let dir = tempfile::tempdir().unwrap();
    let motion = dir.path().join("one.csv");
    std::fs::write(&motion, "time,pitch\n0,0.1\n").unwrap();
    let output = psu6(&["simulate", "--motion", motion.to_str().unwrap(), "--out", dir.path().to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("a plot needs two samples or more, the motion has one"), "{}", stderr(&output));
    assert!(dir.path().join("wind_tunnel_one.csv").exists(), "the CSV is written first");
}

#[test]
fn psu6_check_on_mutated_geometry_files_exits_cleanly_and_briefly() {
    use psu6_model::sample::{mutated_geometry, SplitMix64};
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let mut rng = SplitMix64::new(14);
    let (mut passed, mut failed) = (0, 0);
    for case in 0..60 {
        let path = dir.path().join(format!("mutated_{case}.toml"));
        std::fs::write(&path, mutated_geometry(&mut rng)).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_psu6"))
            .args(["check", "--geometry", path.to_str().unwrap(), "--duration", "0.2"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if start.elapsed() > Duration::from_secs(20) {
                child.kill().unwrap();
                panic!("psu6 check hangs on {}", path.display());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let output = child.wait_with_output().unwrap();
        let error = stderr(&output);
        match output.status.code() {
            Some(0) => passed += 1,
            Some(1) => {
                failed += 1;
                assert!(error.starts_with("error: ") && error.lines().count() == 1, "case {case}: {error}");
                assert!(error.len() < 1000, "case {case}: {} bytes", error.len());
            }
            other => panic!("case {case}: exit {other:?}: {error}"),
        }
    }
    assert!(passed > 5 && failed > 20, "{passed} passed, {failed} failed");
}

#[test]
fn elastic_pitch_csv_has_the_elastic_outputs_and_starts_at_the_numeric_equilibrium() {
    use psu6_model::elastic::{Spring, State};
    let dir = tempfile::tempdir().unwrap();
    let (header, rows) = simulate(dir.path(), &["--model", "elastic"]);
    assert_eq!(header, psu6::simulate::elastic_csv_header());
    assert_eq!(rows.len(), 2001);
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    // At t = 0 the quasi-static start, as the numeric Newton–Euler model finds it.
    let rig = Rig::wind_tunnel();
    let spring = Spring::of(&rig).unwrap();
    let start = motion::pure_pitch(10f64.to_radians(), 1.0, 0.0);
    let q = rig.quasi_static_pose(&rig.platform, &spring, &start, &Wrench::default()).unwrap();
    let sliders = rig.slider_command(&start).unwrap();
    let state = State { q, q_dot: start.qd };
    let want = rig.elastic_response(&rig.platform, &spring, &state, &sliders, &Wrench::default()).unwrap();
    for i in 0..6 {
        let got = rows[0][column(&format!("F{}", i + 1))];
        assert!((got - want.forces[i]).abs() <= 1e-9 * want.forces.amax(), "F{}: {got} vs {}", i + 1, want.forces[i]);
        let error = rows[0][column(&format!("pose_error_{}", ["x", "y", "z", "roll", "pitch", "yaw"][i]))];
        assert!((error - (q[i] - start.q[i])).abs() < 1e-12, "pose error {i}: {error}");
    }
    for row in &rows {
        // Mirror symmetry under pure pitch, but for rounding, which the integrator's stage
        // weights (up to ±207) carry into lateral deviations of 1e-12 m and rad: times a
        // stiffness of 3e7 N/m, up to 4e-7 of the forces. Steel struts ripple by well under a
        // newton.
        for i in 1..=3 {
            assert!((row[column(&format!("F{i}"))] - row[column(&format!("F{}", i + 3))]).abs() < 1e-6 * 70.0);
        }
        let ripple = (1..=6).map(|i| (row[column(&format!("F{i}"))] - row[column(&format!("F{i}_rigid"))]).abs());
        assert!(ripple.fold(0.0, f64::max) < 1.0);
        assert!(row[column("pose_error_y")].abs() < 2e-12 && row[column("pose_error_roll")].abs() < 1e-11);
        assert!(row[column("natural_frequency_1")] > 50.0);
    }
}

#[test]
fn check_reports_the_elastic_struts() {
    let output = psu6(&["check"]);
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{}", stderr(&output));
    for part in
        ["natural frequencies at home (Hz): 119.", "lowest natural frequency", "peak pose error", "peak |F − F_rigid|"]
    {
        assert!(text.contains(part), "{part:?} in:\n{text}");
    }
}

#[test]
fn a_rigid_only_rig_has_no_elastic_model() {
    let dir = tempfile::tempdir().unwrap();
    let text = psu6_model::geometry::DEFAULT_GEOMETRY
        .lines()
        .filter(|l| !["youngs_modulus", "section_area", "axial_damping"].iter().any(|k| l.starts_with(k)))
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.path().join("rigid_only.toml");
    std::fs::write(&path, text).unwrap();
    let output = psu6(&["simulate", "--model", "elastic", "--geometry", path.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("youngs_modulus and section_area"), "{}", stderr(&output));
}

#[test]
fn payloads_that_cannot_be_parameter_sets_stop_the_build_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fmu");
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let platform = "[platform]\nmass = 30.0\ncom = [0.0, 0.0, 0.0]\ninertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n";
    let fmu = |payloads: &[&str]| {
        let mut args = vec!["fmu", "--out", out.to_str().unwrap()];
        for p in payloads {
            args.extend(["--payload", p]);
        }
        psu6(&args)
    };
    let bad = write("bad.toml", &platform.replace("mass = 30.0", "mass = 0.0"));
    let output = fmu(&[&bad]);
    assert!(!output.status.success());
    assert!(stderr(&output).contains("bad.toml") && stderr(&output).contains("`platform.mass`"), "{}", stderr(&output));
    let same_as_rig = write("wind_tunnel.toml", platform);
    let output = fmu(&[&same_as_rig]);
    assert!(stderr(&output).contains("\"wind_tunnel\" is also the rig's own payload's"), "{}", stderr(&output));
    let (a, b) = (
        write("a.toml", &format!("name = \"glider\"\n{platform}")),
        write("b.toml", &format!("name = \"glider\"\n{platform}")),
    );
    let output = fmu(&[&a, &b]);
    assert!(
        stderr(&output).contains("b.toml: payload name \"glider\" is also") && stderr(&output).contains("a.toml"),
        "{}",
        stderr(&output)
    );
    let reserved = write("nested.toml", &format!("name = \"Subsystem\"\n{platform}"));
    let output = fmu(&[&reserved]);
    assert!(stderr(&output).contains("variant Subsystem.ssd"), "{}", stderr(&output));
    let missing = dir.path().join("missing.toml");
    let output = fmu(&[missing.to_str().unwrap()]);
    assert!(stderr(&output).contains("missing.toml") && stderr(&output).contains("cannot read"), "{}", stderr(&output));
    assert!(!out.exists(), "nothing was built or written");
}
