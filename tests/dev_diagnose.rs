//! The diagnosis on `shared/data/hidden-effects-dev`: top-1 correct in all three cases,
//! including "nothing significant". The data live outside the repository: each test skips
//! with a message when they are absent. Nothing in the tool is tuned to the answers; the
//! answers are read only to check.

use std::path::{Path, PathBuf};

use ecotwin::measure::campaign::{read_campaign, CampaignSettings};
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::vehicle::Vehicle;

fn dev_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/hidden-effects-dev");
    if d.exists() {
        Some(d)
    } else {
        eprintln!(
            "skipped: {} not found (the development data live outside the repository)",
            d.display()
        );
        None
    }
}

fn case(dir: &Path, n: &str) -> (ecotwin::measure::diagnose::Diagnosis, serde_json::Value) {
    let Vehicle::SimpleEv(ev) =
        Vehicle::from_file(&dir.join(format!("case_{n}/vehicle.json"))).unwrap()
    else {
        panic!("dev vehicle is a simple EV")
    };
    let model = ecotwin::measure::model::Model::simple(ev).unwrap();
    let files: Vec<_> = (1..=3)
        .map(|k| dir.join(format!("case_{n}/trip_{k:02}.csv")))
        .collect();
    let trips = read_campaign(&files, &model, &CampaignSettings::default())
        .unwrap()
        .trips;
    let answers: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("answers/case_{n}.json"))).unwrap(),
    )
    .unwrap();
    (
        diagnose(&model, &trips, &DiagnoseSettings::default()),
        answers,
    )
}

fn expected(answers: &serde_json::Value) -> Option<String> {
    match answers["effect"].as_str().unwrap() {
        "none" => None,
        e => Some(e.to_string()),
    }
}

#[test]
fn case_01_is_diagnosed() {
    let Some(dir) = dev_dir() else { return };
    let (d, a) = case(&dir, "01");
    assert_eq!(d.top, expected(&a), "{}", d.verdict);
}

#[test]
fn case_02_is_diagnosed() {
    let Some(dir) = dev_dir() else { return };
    let (d, a) = case(&dir, "02");
    assert_eq!(d.top, expected(&a), "{}", d.verdict);
}

#[test]
fn case_03_is_diagnosed() {
    let Some(dir) = dev_dir() else { return };
    let (d, a) = case(&dir, "03");
    assert_eq!(d.top, expected(&a), "{}", d.verdict);
}
