//! The HTML report and the cue card in a real browser: headless Chromium loads each page with
//! no console message (no script error, no failed resource), and every figure of the result
//! directory is on the page and drawn.
//!
//! Chromium is Debian's `chromium` package (`.ci/run` installs it). Without it the tests skip
//! with a message, unless `ECOTWIN_REQUIRE_BROWSER=1` (set by `.ci/run`), which makes its
//! absence a failure. `ECOTWIN_CHROMIUM` names another binary;
//! `ECOTWIN_SCREENSHOT_DIR=/some/dir` also keeps a screenshot of every page there.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn ecotwin(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "ecotwin {args:?}: {}{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The Chromium binary, or `None` (after saying why) when the test should skip.
fn chromium() -> Option<PathBuf> {
    let candidates = std::env::var_os("ECOTWIN_CHROMIUM")
        .map(|p| vec![PathBuf::from(p)])
        .unwrap_or_else(|| {
            ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
                .map(PathBuf::from)
                .to_vec()
        });
    if let Some(found) = candidates.into_iter().find(|p| p.is_file()) {
        return Some(found);
    }
    let required = std::env::var("ECOTWIN_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "ECOTWIN_REQUIRE_BROWSER=1 but Chromium is not installed (apt-get install -y chromium)"
    );
    eprintln!(
        "skipped: headless Chromium not found (apt-get install -y chromium, or set ECOTWIN_CHROMIUM); .ci/run installs it and sets ECOTWIN_REQUIRE_BROWSER=1"
    );
    None
}

/// What Chromium made of one page.
struct Loaded {
    dom: String,
    /// Console messages (Chromium logs every level as `INFO:CONSOLE`).
    console: Vec<String>,
}

/// Runs headless Chromium with `mode` (`--dump-dom` or `--screenshot=…`) on `page`, killed
/// after 120 s; returns its stdout and stderr (through files: a page is larger than a pipe's
/// buffer). Flags: no sandbox (root), no GPU, and no background networking, which this
/// machine's closed network would refuse.
fn run_chromium(bin: &Path, page: &Path, mode: &str) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let stdout_path = profile.path().join("stdout.txt");
    let stderr_path = profile.path().join("stderr.txt");
    let mut child = Command::new(bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--window-size=1100,1400",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!(
            "--user-data-dir={}",
            profile.path().join("profile").display()
        ))
        .arg(mode)
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_path).unwrap())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!(
                "Chromium did not finish {mode} of {} in 120 s",
                page.display()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    (read(&stdout_path), read(&stderr_path))
}

fn load(bin: &Path, page: &Path) -> Loaded {
    let (dom, stderr) = run_chromium(bin, page, "--dump-dom");
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    if let Some(dir) = std::env::var_os("ECOTWIN_SCREENSHOT_DIR") {
        let name = format!(
            "{}-{}.png",
            page.parent()
                .and_then(Path::file_name)
                .unwrap()
                .to_string_lossy(),
            page.file_stem().unwrap().to_string_lossy()
        );
        let shot = PathBuf::from(dir).join(name);
        run_chromium(bin, page, &format!("--screenshot={}", shot.display()));
    }
    Loaded { dom, console }
}

/// The figure files a report of `dir` must show: every SVG, and every PNG without an SVG.
fn expected_figures(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let svgs: Vec<String> = names
        .iter()
        .filter(|n| n.ends_with(".svg"))
        .cloned()
        .collect();
    names
        .into_iter()
        .filter(|n| {
            n.ends_with(".svg")
                || (n.ends_with(".png") && !svgs.contains(&n.replace(".png", ".svg")))
        })
        .collect()
}

/// Checks a loaded page: no console message, every expected figure present and drawn.
/// Returns every problem found.
fn check(page: &Path, loaded: &Loaded, figures: &[String]) -> Result<(), String> {
    let mut problems = Vec::new();
    if !loaded.console.is_empty() {
        problems.push(format!("console: {:?}", loaded.console));
    }
    if !loaded.dom.contains("</html>") {
        problems.push("the page did not load".to_string());
    }
    for f in figures {
        let tag = format!("data-file=\"{f}\" data-rendered=\"yes\"");
        if !loaded.dom.contains(&tag) {
            problems.push(format!("figure {f} missing or not drawn"));
        }
    }
    let drawn = format!("data-figures-rendered=\"{}\"", figures.len());
    if !loaded.dom.contains(&drawn) {
        problems.push(format!("expected {drawn} (figures {figures:?})"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{}: {}", page.display(), problems.join("; ")))
    }
}

#[test]
fn the_checker_catches_console_errors_and_undrawn_figures() {
    let Some(bin) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    // a report page with a broken PNG and a script error, but otherwise the real markup
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("broken.png"), b"\x89PNG\r\n\x1a\nnot an image").unwrap();
    std::fs::write(out.join("summary.json"), r#"{"energy_j": 1.0}"#).unwrap();
    ecotwin(dir.path(), &["report", "out"]);
    let page = out.join("report.html");
    let loaded = load(&bin, &page);
    let figures = expected_figures(&out);
    let e = check(&page, &loaded, &figures).unwrap_err();
    assert!(e.contains("broken.png missing or not drawn"), "{e}");
    let html = std::fs::read_to_string(&page)
        .unwrap()
        .replace("<body>", "<body><script>nosuchfunction();</script>");
    std::fs::write(&page, html).unwrap();
    let e = check(&page, &load(&bin, &page), &[]).unwrap_err();
    assert!(e.contains("console") && e.contains("nosuchfunction"), "{e}");
}

#[test]
fn every_report_and_the_cue_card_load_cleanly_with_every_figure() {
    let Some(bin) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let repo = env!("CARGO_MANIFEST_DIR");
    let bmw = format!("{repo}/examples/data/bmw-i3/TripA01-15min.csv");
    let synth = format!("{repo}/examples/data/synth-wind");
    let trips: Vec<String> = (1..=4).map(|i| format!("{synth}/trip_0{i}.csv")).collect();
    let vehicle = format!("{synth}/vehicle.json");
    ecotwin(
        d,
        &[
            "optimize",
            "ga",
            "--population",
            "16",
            "--generations",
            "3",
            "--quiet",
            "--out",
            "opt",
        ],
    );
    ecotwin(
        d,
        &[
            "cuesheet",
            "--strategy",
            "opt/best-strategy.toml",
            "--out",
            "cue",
        ],
    );
    ecotwin(
        d,
        &[
            "simulate",
            "--strategy",
            "opt/best-strategy.toml",
            "--plot",
            "sim",
        ],
    );
    ecotwin(
        d,
        &[
            "compare",
            "--vehicle",
            "bmw-i3",
            "--mapping",
            "bmw-i3",
            "--telemetry",
            &bmw,
            "--plot",
            "compare",
        ],
    );
    let mut diagnose = vec![
        "diagnose",
        "--vehicle",
        &vehicle,
        "--plot",
        "diagnose",
        "--telemetry",
    ];
    diagnose.extend(trips.iter().map(String::as_str));
    ecotwin(d, &diagnose);
    let mut calibrate = vec![
        "calibrate",
        "--vehicle",
        &vehicle,
        "--test",
        "4",
        "--out",
        "wind.toml",
        "--plot",
        "calibrate",
        "--telemetry",
    ];
    calibrate.extend(trips.iter().map(String::as_str));
    ecotwin(d, &calibrate);
    for result in ["opt", "cue", "sim", "compare", "diagnose", "calibrate"] {
        let out = d.join(result);
        let figures = expected_figures(&out);
        let printed = ecotwin(d, &["report", result]);
        assert!(
            printed.contains(&format!("{} figure(s)", figures.len())),
            "{printed}"
        );
        assert!(printed.contains("command and inputs"), "{printed}");
        let page = out.join("report.html");
        let loaded = load(&bin, &page);
        check(&page, &loaded, &figures).unwrap();
        // the command line and the inputs are on the page
        assert!(
            loaded.dom.contains("<pre class=\"command\">ecotwin "),
            "{result}"
        );
        assert!(loaded.dom.contains("<td>preset</td>") || loaded.dom.contains("<td>file</td>"));
    }
    let card = d.join("cue/cue-card.html");
    let loaded = load(&bin, &card);
    check(&card, &loaded, &["track-map.svg".to_string()]).unwrap();
    let csv = std::fs::read_to_string(d.join("cue/cue-sheet.csv")).unwrap();
    let pulses = csv.lines().count() - 1;
    assert!(pulses > 0);
    assert_eq!(
        loaded.dom.matches("class=\"marker pulse-start\"").count(),
        pulses
    );
    assert_eq!(
        loaded.dom.matches("class=\"marker pulse-end\"").count(),
        pulses
    );
}
