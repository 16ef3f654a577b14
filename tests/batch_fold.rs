//! The batch fold of the effects ([`fold_all`], what a fit evaluates on every interval for
//! every parameter trial) against the fold of one interval at a time ([`fold`]), and the
//! heading vector the wind's head-wind component is taken from.

use ecotwin::effects::{
    fold, fold_all, Adjust, EffectList, Heading, Interval, ModelKind, Nominal, REGISTRY,
};

#[test]
fn the_batch_fold_is_the_fold_of_each_interval() {
    // every registered effect at values away from zero, on intervals of every regime and
    // heading: fold_all gives exactly (bit for bit) what fold gives interval by interval
    let nominal = Nominal {
        kind: ModelKind::SimpleEv,
        mass_kg: 2600.0,
        cda_m2: 4.2,
        crr: 0.008,
        air_density_kg_m3: 1.2,
        aux_power_w: 1500.0,
        drive_efficiency: 0.88,
        regen_efficiency: 0.6,
        battery_resistance_ohm: 0.05,
    };
    let set: EffectList = REGISTRY
        .iter()
        .map(|&e| {
            let p = e
                .params()
                .iter()
                .map(|p| 0.5 * (p.initial + p.upper))
                .collect();
            (e, p)
        })
        .collect();
    let ivs: Vec<Interval> = (0..700)
        .map(|k| {
            let t = k as f64;
            Interval {
                heading: Heading::compass_rad(0.37 * t),
                curvature_1pm: 0.02 * (0.1 * t).sin(),
                ambient_c: -5.0 + 0.05 * t,
                ..Interval::from_speeds(1.0, (0.3 * t).sin().abs() * 12.0, 6.0, 0.1, 2600.0)
            }
        })
        .collect();
    let mut batch = vec![Adjust::default(); ivs.len()];
    fold_all(&set, &ivs, &nominal, &mut batch);
    for (iv, b) in ivs.iter().zip(&batch) {
        assert_eq!(*b, fold(&set, iv, &nominal));
    }
}

#[test]
fn a_heading_gives_the_cosine_to_another_direction() {
    for (psi, theta) in [(0.0, 0.0), (1.0, 0.3), (-2.5, 3.0), (4.0, -1.2)] {
        let h = Heading::compass_rad(psi);
        let got = h.cos_to(f64::sin_cos(theta));
        assert!((got - (psi - theta).cos()).abs() < 1e-15, "{psi} {theta}");
    }
    // north is the default
    assert_eq!(Heading::default().cos_to((0.0, 1.0)), 1.0);
}
