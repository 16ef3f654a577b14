//! Regime-aware evidence (issue 9, item 2): effects that act in one regime only are named on
//! synthetic data of realistic size with the development set's sensor trouble, through the
//! normal path (CSV files, import, corrections, trips).
//!
//! * A deceleration-dependent regen loss (VT-CPEM α = 0.35 m/s², the size of the v2
//!   development cases) is named `regen_decel`, not a constant `aux` load, and fitted within
//!   ±25 %.
//! * A case with two effects (aux 1 800 W and that regen loss): the loop names one effect at
//!   the first step, the other at the second, and says that nothing is significant at the
//!   third; both sizes within ±25 %.

use ecotwin::effects::EffectSpec;
use ecotwin::measure::campaign::{read_campaign, CampaignSettings};
use ecotwin::measure::corrections::Corrections;
use ecotwin::measure::diagnose::{diagnose, DiagnoseSettings};
use ecotwin::measure::explain::explain;
use ecotwin::measure::model::Model;
use ecotwin::measure::synth::{effect_with_params, synthesize, write_dataset, SynthSettings};
use ecotwin::measure::trip::Trip;
use ecotwin::vehicle::{presets, SimpleEv, Vehicle};

const ALPHA_MPS2: f64 = 0.35;
const AUX_W: f64 = 1_800.0;

fn minibus() -> SimpleEv {
    match presets::vehicle("minibus-ev").unwrap() {
        Vehicle::SimpleEv(ev) => ev,
        _ => unreachable!("minibus-ev is a simple EV"),
    }
}

fn spec(ev: &SimpleEv, name: &str, key: &str, value: f64) -> EffectSpec {
    let given = [(key.to_string(), value)].into_iter().collect();
    effect_with_params(name, &given, ev).unwrap()
}

/// Four trips of `seed` whose truth is the nominal minibus with `hidden` effects, imported and
/// corrected as a user's logs are; the model is the nominal minibus.
fn trips(hidden: &[EffectSpec], seed: u64) -> (Model, Vec<Trip>) {
    let ev = minibus();
    let mut truth = ev.clone();
    truth.effects = hidden.to_vec();
    let settings = SynthSettings {
        trips: 4,
        seed,
        ..SynthSettings::default()
    };
    let synth = synthesize(&truth, &settings).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = write_dataset(dir.path(), &ev, &settings, &synth).unwrap();
    let model = Model::simple(ev).unwrap();
    let mut corr = Corrections::default();
    corr.elevation_smoothing.sigma_m = 30.0;
    let settings = CampaignSettings {
        corrections: corr,
        ..CampaignSettings::default()
    };
    let trips = read_campaign(&files[..4], &model, &settings).unwrap().trips;
    (model, trips)
}

fn within(what: &str, got: f64, truth: f64) {
    assert!(
        (got / truth - 1.0).abs() <= 0.25,
        "{what}: fitted {got:.4}, truth {truth:.4} (allowed ±25 %)"
    );
}

#[test]
fn a_braking_only_loss_is_named_regen_decel_not_aux() {
    let ev = minibus();
    for seed in [1, 2] {
        let hidden = [spec(&ev, "regen_decel", "alpha_mps2", ALPHA_MPS2)];
        let (model, trips) = trips(&hidden, seed);
        let d = diagnose(&model, &trips, &DiagnoseSettings::default());
        let rows: Vec<String> = d
            .effects
            .iter()
            .map(|c| format!("{} ΔBIC {:.1} {}", c.name, c.delta_bic, c.significant))
            .collect();
        assert_eq!(
            d.top.as_deref(),
            Some("regen_decel"),
            "seed {seed}: {rows:?}"
        );
        let aux = d.effects.iter().find(|c| c.name == "aux").unwrap();
        let regen = &d.effects[0];
        assert!(
            aux.delta_bic < regen.delta_bic - 10.0,
            "seed {seed}: aux is not clearly behind: {rows:?}"
        );
        within("alpha_mps2", regen.values[0], ALPHA_MPS2);
    }
}

#[test]
fn the_loop_names_both_effects_of_a_two_effect_case_then_nothing() {
    let ev = minibus();
    let hidden = [
        spec(&ev, "aux", "extra_w", AUX_W),
        spec(&ev, "regen_decel", "alpha_mps2", ALPHA_MPS2),
    ];
    let (model, trips) = trips(&hidden, 3);
    let x = explain(&model, &trips, &[], &DiagnoseSettings::default(), 3).unwrap();
    let named: Vec<&str> = x.steps.iter().map(|s| s.effect.as_str()).collect();
    let mut sorted = named.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        ["aux", "regen_decel"],
        "steps {named:?}; {}",
        x.stopped
    );
    assert!(
        x.stopped.starts_with("nothing significant"),
        "the third step should find nothing: {}",
        x.stopped
    );
    let last = &x.steps[1].fitted;
    let value = |p: &str| last.iter().find(|f| f.parameter == p).unwrap().value;
    within("aux extra_w", value("extra_w"), AUX_W);
    within("regen alpha_mps2", value("alpha_mps2"), ALPHA_MPS2);
}
