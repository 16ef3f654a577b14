//! Bad input gives one clear error naming the file and the line or key, exits non-zero,
//! does not panic and writes no output file. One test per case.

use std::path::{Path, PathBuf};
use std::process::Command;

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        Case {
            dir: tempfile::tempdir().unwrap(),
        }
    }
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
    /// Runs `ecotwin simulate` with the args and `--out trace.csv`; returns stderr.
    fn fails(&self, args: &[&str]) -> String {
        let out_path = self.dir.path().join("trace.csv");
        let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
            .arg("simulate")
            .args(args)
            .arg("--out")
            .arg(&out_path)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(
            !out.status.success(),
            "expected failure, got: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one error line: {stderr}");
        assert!(!out_path.exists(), "no partial output");
        stderr
    }
}

fn sem_uc() -> String {
    ecotwin::vehicle::presets::vehicle_toml("sem-uc")
        .unwrap()
        .to_string()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn missing_column() {
    let c = Case::new();
    let f = c.file("cycle.csv", "time_s,elevation_m\n0,1\n1,1\n");
    let e = c.fails(&["--vehicle", "compact-bev", "--cycle", p(&f)]);
    assert!(
        e.contains("cycle.csv") && e.contains("missing column `speed_mps`"),
        "{e}"
    );
}

#[test]
fn nan_value() {
    let c = Case::new();
    let f = c.file("cycle.csv", "time_s,speed_mps\n0,0\n1,NaN\n2,3\n");
    let e = c.fails(&["--vehicle", "compact-bev", "--cycle", p(&f)]);
    assert!(
        e.contains("cycle.csv:3: column `speed_mps`: `NaN` is not a finite number"),
        "{e}"
    );
}

#[test]
fn negative_mass() {
    let c = Case::new();
    let f = c.file(
        "car.toml",
        &sem_uc().replace("vehicle_mass_kg = 92.0", "vehicle_mass_kg = -92.0"),
    );
    let e = c.fails(&["--vehicle", p(&f)]);
    assert!(
        e.contains("car.toml")
            && e.contains("`vehicle_mass_kg` = -92")
            && e.contains("in [10, 60000]"),
        "{e}"
    );
}

/// A standby current beyond what a car's electronics draw (5 A) is refused by key and range.
#[test]
fn standby_current_out_of_range() {
    let c = Case::new();
    let f = c.file(
        "car.toml",
        &sem_uc().replacen(
            "[controller]\n",
            "[controller]\nstandby_current_a = 7.0\n",
            1,
        ),
    );
    let e = c.fails(&["--vehicle", p(&f)]);
    assert!(
        e.contains("car.toml") && e.contains("`standby_current_a` = 7") && e.contains("in [0, 5]"),
        "{e}"
    );
}

#[test]
fn non_monotonic_distance() {
    let c = Case::new();
    c.file("t.csv", "distance_m,elevation_m\n0,0\n10,0\n5,0\n20,0\n");
    let t = c.file(
        "t.toml",
        "name='t'\nprofile_csv='t.csv'\nclosed_loop=false\nlap_length_m=20\n",
    );
    let e = c.fails(&["--track", p(&t)]);
    assert!(
        e.contains("t.csv:4: column `distance_m`") && e.contains("strictly increasing"),
        "{e}"
    );
}

#[test]
fn unknown_key() {
    let c = Case::new();
    let f = c.file(
        "car.toml",
        &sem_uc().replace("crr = 0.0020", "crr = 0.0020\nwind_speed = 3.0"),
    );
    let e = c.fails(&["--vehicle", p(&f)]);
    assert!(
        e.contains("car.toml: line 11: unknown field `wind_speed`"),
        "{e}"
    );
}

#[test]
fn empty_file() {
    let c = Case::new();
    let f = c.file("empty.toml", "");
    let e = c.fails(&["--strategy", p(&f)]);
    assert!(e.contains("empty.toml") && e.contains("empty"), "{e}");
}

#[test]
fn efficiency_above_one() {
    let c = Case::new();
    let f = c.file(
        "car.toml",
        &sem_uc().replace("[0.6233, 0.7706", "[1.6233, 0.7706"),
    );
    let e = c.fails(&["--vehicle", p(&f)]);
    assert!(
        e.contains("car.toml") && e.contains("map.efficiency[0][0]") && e.contains("(0, 1]"),
        "{e}"
    );
}

#[test]
fn unknown_preset() {
    let c = Case::new();
    let e = c.fails(&["--track", "nowhere"]);
    assert!(
        e.contains("unknown track preset `nowhere`") && e.contains("sem-london-2017"),
        "{e}"
    );
}
