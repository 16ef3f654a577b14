//! Figures: SVG structure, nice ticks, non-finite data, PNG output and rejected input.
//!
//! `ECOTWIN_PLOT_DIR=/some/dir cargo test --test plot` also keeps an SVG and a PNG of every
//! builder's figure there, to look at.

use std::path::PathBuf;

use ecotwin::plot::ticks::nice_ticks;
use ecotwin::plot::{
    before_after, lap_comparison, measured_vs_model, residual_by_regime, Axis, BarGroup, Content,
    Figure, Line, Panel,
};
use resvg::usvg::roxmltree;

// ---------------------------------------------------------------- fixtures

/// A 10-minute trip: speed, noisy measured power, smoother model power, and both cumulative
/// energies, at 1 s.
struct Trip {
    time_s: Vec<f64>,
    distance_m: Vec<f64>,
    speed_mps: Vec<f64>,
    power_measured_w: Vec<f64>,
    power_model_w: Vec<f64>,
    cumulative_measured_j: Vec<f64>,
    cumulative_model_j: Vec<f64>,
}

fn trip() -> Trip {
    let n = 601;
    let mut t = Trip {
        time_s: Vec::with_capacity(n),
        distance_m: Vec::with_capacity(n),
        speed_mps: Vec::with_capacity(n),
        power_measured_w: Vec::with_capacity(n),
        power_model_w: Vec::with_capacity(n),
        cumulative_measured_j: Vec::with_capacity(n),
        cumulative_model_j: Vec::with_capacity(n),
    };
    let (mut s, mut em, mut es) = (0.0, 0.0, 0.0);
    let mut v_prev = 0.0;
    for k in 0..n {
        let time = k as f64;
        // three stop-to-stop legs
        let phase = (time % 200.0) / 200.0;
        let v = 14.0 * (std::f64::consts::PI * phase).sin().powf(0.6) + 0.8 * (time / 9.0).sin();
        let v = v.max(0.0);
        let a = v - v_prev;
        v_prev = v;
        let p_model = 1500.0 * a * v + 18.0 * v + 0.4 * v * v * v;
        let noise = 900.0 * ((time * 1.7).sin() * (time * 0.31).cos());
        let p_meas = p_model * 1.06 + noise + 300.0;
        s += v;
        em += p_meas;
        es += p_model;
        t.time_s.push(time);
        t.distance_m.push(s);
        t.speed_mps.push(v);
        t.power_measured_w.push(p_meas);
        t.power_model_w.push(p_model);
        t.cumulative_measured_j.push(em);
        t.cumulative_model_j.push(es);
    }
    t
}

fn trip_figure(t: &Trip) -> Figure {
    measured_vs_model(
        &t.time_s,
        &t.distance_m,
        &t.speed_mps,
        &t.power_measured_w,
        &t.power_model_w,
        &t.cumulative_measured_j,
        &t.cumulative_model_j,
        "Trip 2024-05-01 — measured vs model",
    )
    .unwrap()
}

/// A pulse-and-glide lap: throttle on below `v_low`, off above `v_high` [m/s].
fn lap(label: &str, v_low: f64, v_high: f64) -> (String, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut s, mut v, mut on) = (0.0f64, 0.0f64, true);
    let (mut ds, mut vs, mut us) = (Vec::new(), Vec::new(), Vec::new());
    let dt = 0.5;
    while s < 1600.0 {
        if v < v_low {
            on = true;
        }
        if v > v_high {
            on = false;
        }
        let u = if on { 1.0 } else { 0.0 };
        let grade = 0.3 * (s / 250.0).sin();
        let accel = if on { 0.35 } else { 0.0 } - 0.012 * v - 0.0007 * v * v - 0.098 * grade;
        v = (v + accel * dt).max(0.0);
        s += v * dt;
        ds.push(s);
        vs.push(v);
        us.push(u);
    }
    (label.to_string(), ds, vs, us)
}

fn regimes() -> Vec<(String, f64)> {
    [
        ("stopped", 1_200.0),
        ("corner", -8_400.0),
        ("climb", 36_000.0),
        ("descend", -21_000.0),
        ("accelerate", 15_500.0),
        ("brake", -4_000.0),
        ("coast", 700.0),
        ("cruise", -12_300.0),
    ]
    .into_iter()
    .map(|(n, r)| (n.to_string(), r))
    .collect()
}

fn trips_before_after() -> Vec<(String, f64, f64)> {
    [
        ("bus_2024-03-04.csv", 12.4, 1.8),
        ("bus_2024-03-05.csv", 9.1, -2.2),
        ("bus_2024-03-06.csv", 15.0, 3.1),
        ("bus_2024-03-11.csv", -4.2, -0.6),
        ("bus_2024-03-12.csv", 7.7, 0.4),
        ("minibus_city_loop.csv", 18.9, 4.7),
    ]
    .into_iter()
    .map(|(n, b, a)| (n.to_string(), b, a))
    .collect()
}

/// Keeps the figure in `ECOTWIN_PLOT_DIR`, when set, as `<name>.svg` and `<name>.png`.
fn keep(name: &str, figure: &Figure) {
    if let Some(dir) = std::env::var_os("ECOTWIN_PLOT_DIR") {
        let dir = PathBuf::from(dir);
        figure.write_svg(&dir.join(format!("{name}.svg"))).unwrap();
        figure.to_png(&dir.join(format!("{name}.png"))).unwrap();
    }
}

// ---------------------------------------------------------------- SVG checks

/// Element names of `svg`, checking that every start tag has its end tag in order.
fn balanced_tags(svg: &str) -> Result<Vec<String>, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find('<') {
        let end = rest[start..].find('>').ok_or_else(|| {
            format!(
                "unclosed `<` at …{}",
                &rest[start..(start + 40).min(rest.len())]
            )
        })?;
        let tag = &rest[start + 1..start + end];
        rest = &rest[start + end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            match stack.pop() {
                Some(open) if open == name.trim() => {}
                other => return Err(format!("`</{name}>` closes {other:?}")),
            }
        } else {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            names.push(name.clone());
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
    }
    if stack.is_empty() {
        Ok(names)
    } else {
        Err(format!("unclosed elements {stack:?}"))
    }
}

fn texts_of_class<'a>(doc: &'a roxmltree::Document, class: &str) -> Vec<&'a str> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("class") == Some(class))
        .filter_map(|n| n.text())
        .collect()
}

fn series_paths(doc: &roxmltree::Document) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name("path") && n.attribute("class") == Some("series"))
        .count()
}

fn parse_label(label: &str) -> f64 {
    label.replace('−', "-").parse().unwrap()
}

fn assert_nice(step: f64) {
    let exponent = step.log10().floor();
    let mantissa = step / 10f64.powf(exponent);
    assert!(
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .any(|m| (mantissa - m).abs() < 1e-6),
        "step {step} is not 1, 2 or 5 × 10^k"
    );
}

// ---------------------------------------------------------------- tests

#[test]
fn svg_is_well_formed_with_labels_legend_and_one_path_per_series() {
    let figure = trip_figure(&trip());
    let svg = figure.to_svg();
    let names = balanced_tags(&svg).unwrap();
    assert_eq!(names.first().map(String::as_str), Some("svg"));
    let doc = roxmltree::Document::parse(&svg).unwrap();

    let axis = texts_of_class(&doc, "axis-label");
    for label in [
        "time [s]",
        "speed [m/s]",
        "battery power [W]",
        "distance [m]",
        "cumulative energy [kJ]",
    ] {
        assert!(
            axis.contains(&label),
            "axis label `{label}` missing from {axis:?}"
        );
    }
    let legend = texts_of_class(&doc, "legend-label");
    assert_eq!(
        legend,
        vec!["measured", "measured", "model", "measured", "model", "measured", "model"]
    );
    let expected: usize = figure.panels.iter().map(Panel::series_count).sum();
    assert_eq!(expected, 7);
    assert_eq!(series_paths(&doc), expected);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
}

#[test]
fn labels_are_escaped() {
    let figure = Figure::new("a <b> & \"c\"").with_panel(Panel::lines(
        Axis::new("x <1>", "m&m"),
        Axis::new("y", "'q'"),
        vec![Line::new("</text>", &[0.0, 1.0], &[1.0, 2.0])],
    ));
    let svg = figure.to_svg();
    balanced_tags(&svg).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(texts_of_class(&doc, "legend-label"), vec!["</text>"]);
    assert_eq!(texts_of_class(&doc, "axis-label")[1], "x <1> [m&m]");
}

#[test]
fn ticks_are_one_two_five_and_cover_the_data() {
    let ranges = [
        (0.0, 523.0),
        (-0.13, 0.92),
        (1.0e-4, 3.7e-4),
        (-48_213.0, 12_950.0),
        (99.9, 100.1),
        (0.0, 1.0),
        (3.3, 3.3),
        (-7.0, -2.5),
        (0.0, 1.0e7),
        (12.5, 13.75),
    ];
    for (lo, hi) in ranges {
        for max in 1..=10 {
            let t = nice_ticks(lo, hi, max);
            assert_nice(t.step);
            assert!([1, 2, 5].contains(&t.mantissa));
            let tol = 1e-9 * t.step;
            assert!(
                t.lo() <= lo + tol && t.hi() >= hi - tol,
                "{t:?} does not cover [{lo}, {hi}]"
            );
            assert!(
                t.values.len() >= 2 && t.values.len() <= max + 1,
                "{max} intervals: {t:?}"
            );
            for w in t.values.windows(2) {
                assert!(((w[1] - w[0]) - t.step).abs() <= 1e-9 * t.step.max(1.0));
            }
            for v in &t.values {
                let k = v / t.step;
                assert!(
                    (k - k.round()).abs() < 1e-6,
                    "{v} is not a multiple of {}",
                    t.step
                );
            }
            // the labels read back as the tick values
            for (v, label) in t.values.iter().zip(t.labels()) {
                assert!(
                    (parse_label(&label) - v).abs() <= 1e-9 * t.step.max(v.abs()),
                    "{label} ≠ {v}"
                );
            }
        }
    }
}

#[test]
fn drawn_ticks_are_nice_and_cover_each_panel() {
    let t = trip();
    let svg = trip_figure(&t).to_svg();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let speed_max = t.speed_mps.iter().copied().fold(0.0, f64::max);
    let panel = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("panel-0"))
        .unwrap();
    let labels: Vec<f64> = panel
        .descendants()
        .filter(|n| {
            n.attribute("class") == Some("tick") && n.attribute("text-anchor") == Some("end")
        })
        .filter_map(|n| n.text())
        .map(parse_label)
        .collect();
    assert!(labels.len() >= 3, "{labels:?}");
    let step = labels[1] - labels[0];
    assert_nice(step);
    assert!(
        labels[0] <= 0.0 && *labels.last().unwrap() >= speed_max,
        "{labels:?}"
    );
    // tick labels of the x axis do not overlap: at 13 px a digit is < 9 px wide
    let xs: Vec<(f64, usize)> = panel
        .descendants()
        .filter(|n| {
            n.attribute("class") == Some("tick") && n.attribute("text-anchor") == Some("middle")
        })
        .map(|n| {
            (
                n.attribute("x").unwrap().parse().unwrap(),
                n.text().unwrap().chars().count(),
            )
        })
        .collect();
    for w in xs.windows(2) {
        let gap = w[1].0 - w[0].0;
        assert!(
            gap > 4.5 * (w[0].1 + w[1].1) as f64 + 8.0,
            "x tick labels overlap: {xs:?}"
        );
    }
}

#[test]
fn non_finite_values_are_skipped() {
    let x = [0.0, 1.0, 2.0, f64::NAN, 4.0, 5.0, f64::INFINITY, 7.0];
    let y = [1.0, f64::NAN, 3.0, 4.0, f64::NEG_INFINITY, 2.0, 1.0, 5.0];
    let figure = Figure::new("gaps")
        .with_panel(Panel::lines(
            Axis::new("x", "m"),
            Axis::new("y", "W"),
            vec![Line::new("gappy", &x, &y)],
        ))
        .with_panel(Panel::bars(
            Axis::new("trip", ""),
            Axis::new("error", "%"),
            vec!["a".into(), "b".into(), "c".into()],
            vec![BarGroup::new("before", &[1.0, f64::NAN, -2.0])],
        ));
    figure.validate().unwrap();
    let svg = figure.to_svg();
    balanced_tags(&svg).unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let d = doc
        .descendants()
        .find(|n| n.attribute("data-series") == Some("gappy"))
        .and_then(|n| n.attribute("d"))
        .unwrap();
    // finite points 0, 2, 5, 7 in runs [0], [2], [5], [7]: four moves, no line segment
    assert_eq!(d.matches('M').count(), 4, "{d}");
    // y axis from the finite values only (1..5)
    let y_ticks: Vec<f64> = doc
        .descendants()
        .find(|n| n.attribute("id") == Some("panel-0"))
        .unwrap()
        .descendants()
        .filter(|n| {
            n.attribute("class") == Some("tick") && n.attribute("text-anchor") == Some("end")
        })
        .filter_map(|n| n.text())
        .map(parse_label)
        .collect();
    assert_eq!(y_ticks.first(), Some(&1.0));
    assert_eq!(y_ticks.last(), Some(&5.0));
    let png = figure.to_png_bytes().unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

/// Width and height from the PNG's IHDR chunk.
fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&png[16..20]), be(&png[20..24]))
}

#[test]
fn png_has_the_signature_and_the_requested_size() {
    let figure = trip_figure(&trip()).with_size(640, 720);
    let png = figure.to_png_bytes().unwrap();
    assert_eq!(png_size(&png), (640, 720));

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/trip.png");
    figure.to_png(&path).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), png);
}

#[test]
fn png_draws_text_and_lines() {
    // the measured line is blue (#0072b2), the model vermillion (#d55e00): both are in the
    // image, and so is dark text
    let png = trip_figure(&trip()).to_png_bytes().unwrap();
    let pixmap = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    let count = |f: &dyn Fn(u8, u8, u8) -> bool| {
        pixmap
            .pixels()
            .iter()
            .filter(|p| f(p.red(), p.green(), p.blue()))
            .count()
    };
    assert!(count(&|r, g, b| r < 30 && g > 90 && g < 130 && b > 160) > 500);
    assert!(count(&|r, g, b| r > 190 && g > 70 && g < 110 && b < 30) > 500);
    assert!(count(&|r, g, b| r < 60 && g < 60 && b < 60) > 2000);
}

#[test]
fn every_builder_renders() {
    let t = trip();
    let figures = [
        ("measured_vs_model", trip_figure(&t)),
        (
            "residual_by_regime",
            residual_by_regime(&regimes(), "Where the model misses: bus, 6 trips").unwrap(),
        ),
        (
            "before_after",
            before_after(&trips_before_after(), "Calibration: trip energy error").unwrap(),
        ),
        (
            "lap_comparison",
            lap_comparison(
                &[lap("reference", 6.5, 8.0), lap("optimised", 5.2, 8.6)],
                "SEM London 2017: reference vs optimised",
            )
            .unwrap(),
        ),
    ];
    for (name, figure) in &figures {
        let svg = figure.to_svg();
        balanced_tags(&svg).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let expected: usize = figure.panels.iter().map(Panel::series_count).sum();
        assert_eq!(series_paths(&doc), expected, "{name}");
        let (w, h) = figure.size_px();
        assert_eq!(png_size(&figure.to_png_bytes().unwrap()), (w, h), "{name}");
        keep(name, figure);
    }
}

#[test]
fn builders_choose_readable_units() {
    let fig = residual_by_regime(&regimes(), "r").unwrap();
    assert_eq!(fig.panels[0].y.title(), "model − measured energy [kJ]");
    let Content::SignedBars { values, .. } = &fig.panels[0].content else {
        panic!("signed bars expected");
    };
    assert_eq!(values[2], 36.0);
    let fig = before_after(&trips_before_after(), "b").unwrap();
    let Content::Bars { groups, .. } = &fig.panels[0].content else {
        panic!("bars expected");
    };
    assert_eq!(groups[0].label, "before calibration (mean |error| 11.2 %)");
    assert_eq!(groups[1].label, "after calibration (mean |error| 2.1 %)");
}

#[test]
fn a_narrow_figure_with_many_categories_stays_legible() {
    let trips: Vec<(String, f64, f64)> = (0..24)
        .map(|k| {
            let k = f64::from(k);
            (
                format!("depot_route_{k:02}_2024-06.csv"),
                20.0 * (k / 3.0).sin(),
                3.0 * (k / 2.0).cos(),
            )
        })
        .collect();
    let figure = before_after(&trips, "24 trips at 480 px")
        .unwrap()
        .with_size(480, 420);
    let svg = figure.to_svg();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let rotated: Vec<f64> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("tick") && n.attribute("transform").is_some())
        .map(|n| n.attribute("x").unwrap().parse().unwrap())
        .collect();
    // too narrow for labels side by side or at 35°: they stand upright, a line apart, and
    // those that would touch are left out
    assert!(!rotated.is_empty(), "no rotated label");
    assert!(svg.contains("rotate(-90 "));
    for w in rotated.windows(2) {
        assert!(w[1] - w[0] >= 13.0, "{rotated:?}");
    }
    // every label and axis title lies inside the canvas
    for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let x: f64 = n.attribute("x").unwrap().parse().unwrap();
        let y: f64 = n.attribute("y").unwrap().parse().unwrap();
        assert!(
            (0.0..=480.0).contains(&x) && (0.0..=420.0).contains(&y),
            "{:?} at {x}, {y}",
            n.text()
        );
    }
    keep("narrow_many_trips", &figure);

    let runs = [
        lap("reference", 6.5, 8.0),
        lap("GA best", 5.2, 8.6),
        lap("GA 2nd", 5.6, 8.3),
        lap("hand-tuned", 6.0, 7.6),
    ];
    let figure = lap_comparison(&runs, "Four strategies")
        .unwrap()
        .with_size(640, 560);
    assert_eq!(
        series_paths(&roxmltree::Document::parse(&figure.to_svg()).unwrap()),
        8
    );
    keep("lap_four_runs_640px", &figure);
}

#[test]
fn large_values_get_prefixed_units() {
    // a 2-hour bus trip: 40 km, 120 kW peaks, 90 MJ
    let n = 7201;
    let time_s: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let distance_m: Vec<f64> = time_s.iter().map(|t| t * 5.6).collect();
    let speed: Vec<f64> = time_s
        .iter()
        .map(|t| 5.6 + 5.0 * (t / 60.0).sin())
        .collect();
    let p_meas: Vec<f64> = time_s
        .iter()
        .map(|t| 12_500.0 + 110_000.0 * (t / 47.0).sin().powi(9))
        .collect();
    let p_model: Vec<f64> = p_meas.iter().map(|p| 0.95 * p).collect();
    let cum = |p: &[f64]| {
        p.iter()
            .scan(0.0, |e, p| {
                *e += p;
                Some(*e)
            })
            .collect::<Vec<f64>>()
    };
    let figure = measured_vs_model(
        &time_s,
        &distance_m,
        &speed,
        &p_meas,
        &p_model,
        &cum(&p_meas),
        &cum(&p_model),
        "Bus, 2 h",
    )
    .unwrap();
    let titles: Vec<String> = figure
        .panels
        .iter()
        .flat_map(|p| [p.x.title(), p.y.title()])
        .collect();
    assert_eq!(
        titles,
        [
            "time [s]",
            "speed [m/s]",
            "time [s]",
            "battery power [kW]",
            "distance [km]",
            "cumulative energy [MJ]",
            "time [s]",
            "cumulative energy [MJ]"
        ]
    );
    // 7201 points per line: the path is thinned to the pixel columns
    let svg = figure.to_svg();
    assert!(svg.len() < 400_000, "{} bytes", svg.len());
    keep("bus_two_hours", &figure);
}

// ---------------------------------------------------------------- rejected input

fn error_of(figure: &Figure) -> String {
    let message = figure.validate().unwrap_err().to_string();
    assert_eq!(figure.to_png_bytes().unwrap_err().to_string(), message);
    message
}

#[test]
fn an_empty_series_is_rejected() {
    let figure = Figure::new("empty").with_panel(Panel::lines(
        Axis::new("time", "s"),
        Axis::new("speed", "m/s"),
        vec![Line::new("measured", &[], &[])],
    ));
    assert_eq!(
        error_of(&figure),
        "plot `empty`, panel 1 (speed [m/s]): series `measured`: no finite point (it is empty or all NaN/infinite)"
    );
    // the SVG is still drawn, saying so
    assert!(figure.to_svg().contains(">no data</text>"));
}

#[test]
fn an_all_nan_series_is_rejected() {
    let figure = Figure::new("nan").with_panel(Panel::lines(
        Axis::new("time", "s"),
        Axis::new("power", "W"),
        vec![Line::new("model", &[0.0, 1.0], &[f64::NAN, f64::INFINITY])],
    ));
    assert!(error_of(&figure)
        .ends_with("series `model`: no finite point (it is empty or all NaN/infinite)"));
}

#[test]
fn a_panel_without_series_is_rejected() {
    let figure = Figure::new("none").with_panel(Panel::lines(
        Axis::new("x", "m"),
        Axis::new("y", "m"),
        vec![],
    ));
    assert_eq!(
        error_of(&figure),
        "plot `none`, panel 1 (y [m]): no series (the panel is empty)"
    );
}

#[test]
fn a_figure_without_panels_is_rejected() {
    assert_eq!(
        error_of(&Figure::new("bare")),
        "plot `bare`: the figure has no panel"
    );
}

#[test]
fn mismatched_lengths_are_rejected() {
    let figure = Figure::new("m").with_panel(Panel::lines(
        Axis::new("x", "m"),
        Axis::new("y", "m"),
        vec![Line::new("l", &[0.0, 1.0, 2.0], &[0.0, 1.0])],
    ));
    assert_eq!(
        error_of(&figure),
        "plot `m`, panel 1 (y [m]): series `l`: 3 x values but 2 y values"
    );

    let t = trip();
    let err = measured_vs_model(
        &t.time_s,
        &t.distance_m,
        &t.speed_mps,
        &t.power_measured_w,
        &t.power_model_w[1..],
        &t.cumulative_measured_j,
        &t.cumulative_model_j,
        "trip",
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "plot `trip`: `power_model_w` has 600 values but `time_s` has 601"
    );

    let (label, d, v, mut u) = lap("opt", 5.0, 8.0);
    u.pop();
    let err = lap_comparison(&[(label, d, v, u)], "lap")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("plot `lap`: `opt: throttle` has "), "{err}");
}

#[test]
fn empty_builder_input_is_rejected() {
    assert_eq!(
        lap_comparison(&[], "lap").unwrap_err().to_string(),
        "plot `lap`, panel 1 (speed [m/s]): no series (the panel is empty)"
    );
    assert_eq!(
        before_after(&[], "ba").unwrap_err().to_string(),
        "plot `ba`, panel 1 (energy error [%]): no categories (the bar chart is empty)"
    );
    assert_eq!(
        residual_by_regime(&[("cruise".into(), f64::NAN)], "r")
            .unwrap_err()
            .to_string(),
        "plot `r`, panel 1 (model − measured energy [J]): no finite bar value (all NaN/infinite)"
    );
}

#[test]
fn a_bad_size_is_rejected() {
    let figure = trip_figure(&trip()).with_size(100, 900);
    assert_eq!(
        error_of(&figure),
        "plot `Trip 2024-05-01 — measured vs model`: `width_px` = 100: expected 240 to 8192 px"
    );
    let figure = trip_figure(&trip()).with_size(960, 300);
    assert!(error_of(&figure)
        .contains("`height_px` = 300: expected at least 60 + 140 px per panel for 4 panels"));
}

#[test]
fn an_unwritable_path_names_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let target = file.join("figure.png");
    let err = trip_figure(&trip()).to_png(&target).unwrap_err();
    assert!(matches!(err, ecotwin::Error::Io { .. }), "{err}");
    assert!(err.to_string().contains("a-file"), "{err}");
}
