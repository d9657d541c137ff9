//! `report.html` in a real browser: the CLI writes the page of a run and of a two-case sweep of
//! the lane change, headless Chromium opens each with `#selftest`, and the page's own self-test
//! (draw the diagram, open a subsystem, click a block, select `chassis.euler[0]` in the tree,
//! check that the plot holds data, one series per case, toggle a case, sort the sweep table,
//! draw the x–y plots, search the tree, no console error) must report `SELFTEST OK`.
//!
//! Without Chromium (`chromium`, `chromium-browser` or `google-chrome` on `PATH`) the tests print
//! "skipped: no Chromium" and pass on a developer's machine; in CI (`CI=true`, where `.ci/run`
//! installs Chromium) they fail instead, so they cannot pass by skipping. With `BLOCKSIM_SCREENSHOT=1` they also save `docs/report.png`
//! and `docs/report_sweep.png`.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// One browser at a time: the machines that run the tests are small.
static BROWSER: Mutex<()> = Mutex::new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The first Chromium on `PATH`; none is a failure in CI (`CI=true`).
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |dir| dir.join(name)))
        .find(|p| p.is_file());
    if found.is_none() && std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but no Chromium on PATH: .ci/run installs it (apt-get install chromium)");
    }
    found
}

/// Runs the CLI from the repository root; it must succeed.
fn blocksim(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("the blocksim binary runs");
    assert!(
        out.status.success(),
        "blocksim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `file://` URL of an absolute path, with a hash.
fn url(page: &Path, hash: &str) -> String {
    let mut url = String::from("file://");
    for b in page.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/._-~".contains(&b) {
            url.push(char::from(b));
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    format!("{url}#{hash}")
}

/// What one headless Chromium run printed.
struct Browsed {
    stdout: String,
    stderr: String,
}

/// Opens `page#hash` in headless Chromium with `extra` flags (`--dump-dom`, `--screenshot=…`).
fn browse(chrome: &Path, page: &Path, hash: &str, extra: &[String]) -> Browsed {
    let _one = BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().expect("temp dir");
    let profile = dir.path().join("profile");
    let (out_path, err_path) = (dir.path().join("stdout"), dir.path().join("stderr"));
    let mut child = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=20000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url(page, hash))
        .stdin(Stdio::null())
        .stdout(File::create(&out_path).expect("stdout file"))
        .stderr(File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("Chromium starts");
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        match child.try_wait().expect("waiting for Chromium") {
            Some(_) => break,
            None if Instant::now() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("Chromium did not finish within 120 s on {}", page.display());
            }
            None => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    Browsed {
        stdout: read(&out_path),
        stderr: read(&err_path),
    }
}

/// Runs the page's self-test and returns its verdict (`SELFTEST OK …`), failing on anything else
/// or on an uncaught error in Chromium's console log.
fn selftest(chrome: &Path, page: &Path) -> String {
    assert!(page.is_file(), "{} was not written", page.display());
    let run = browse(chrome, page, "selftest", &["--dump-dom".to_string()]);
    let uncaught: Vec<&str> = run
        .stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") && l.contains("Uncaught"))
        .collect();
    assert!(
        uncaught.is_empty(),
        "console errors:\n{}",
        uncaught.join("\n")
    );
    let verdict = run
        .stdout
        .split_once("<title>")
        .and_then(|(_, rest)| rest.split_once("</title>"))
        .map(|(title, _)| title.trim().to_string())
        .unwrap_or_default();
    assert!(
        verdict.starts_with("SELFTEST OK"),
        "self-test of {}: {}\n(Chromium's log:\n{})",
        page.display(),
        if verdict.is_empty() {
            "no verdict"
        } else {
            &verdict
        },
        run.stderr
            .lines()
            .filter(|l| l.contains("CONSOLE"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    verdict
}

/// The number before `what` in the verdict (`2036 points` → 2036).
fn count(verdict: &str, what: &str) -> usize {
    verdict
        .split_once(&format!(" {what}"))
        .and_then(|(before, _)| {
            before
                .rsplit(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no `{what}` count in `{verdict}`"))
}

/// Saves a 1400×900 screenshot of `page#hash` as `docs/<name>` when BLOCKSIM_SCREENSHOT=1.
fn screenshot(chrome: &Path, page: &Path, hash: &str, name: &str) {
    if std::env::var("BLOCKSIM_SCREENSHOT").as_deref() != Ok("1") {
        return;
    }
    let target = root().join("docs").join(name);
    let _ = std::fs::remove_file(&target);
    browse(
        chrome,
        page,
        hash,
        &[
            format!("--screenshot={}", target.display()),
            "--window-size=1400,900".to_string(),
            "--hide-scrollbars".to_string(),
        ],
    );
    assert!(target.is_file(), "no screenshot at {}", target.display());
}

#[test]
fn run_report_passes_its_self_test_in_chromium() {
    let Some(chrome) = chromium() else {
        println!("skipped: no Chromium (chromium, chromium-browser or google-chrome on PATH)");
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run");
    let out_arg = out.to_string_lossy();
    blocksim(&["run", "diagrams/dlc.yaml", "--report", "--out", &out_arg]);
    let page = out.join("report.html");
    let verdict = selftest(&chrome, &page);
    assert!(count(&verdict, "points") > 1000, "{verdict}");
    assert_eq!(count(&verdict, "series"), 1, "{verdict}");
    assert!(count(&verdict, "diagram nodes") > 10, "{verdict}");
    // the trajectory: the CG, the four contact points and the footprint every 6 m
    assert_eq!(count(&verdict, "x–y series"), 5, "{verdict}");
    assert!(count(&verdict, "footprint outlines") > 20, "{verdict}");
    screenshot(
        &chrome,
        &page,
        "select=chassis.euler[0],chassis.euler[1]&cursor=8.3",
        "report.png",
    );
}

#[test]
fn sweep_report_overlays_the_cases_in_chromium() {
    let Some(chrome) = chromium() else {
        println!("skipped: no Chromium (chromium, chromium-browser or google-chrome on PATH)");
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("sweep");
    let out_arg = out.to_string_lossy();
    blocksim(&[
        "sweep",
        "diagrams/dlc.yaml",
        "--set",
        "speed_kmh=60",
        "--variant",
        "suspension=passive,mr",
        "--report",
        "--out",
        &out_arg,
    ]);
    let page = out.join("report.html");
    let verdict = selftest(&chrome, &page);
    assert_eq!(
        count(&verdict, "series"),
        2,
        "one roll curve per case: {verdict}"
    );
    assert_eq!(count(&verdict, "sweep rows"), 2, "{verdict}");
    assert!(count(&verdict, "points") > 2000, "{verdict}");
    // the trajectory: the CG of each case in its own colour and dash, the worst one's footprint
    assert_eq!(count(&verdict, "x–y series"), 2, "{verdict}");
    assert_eq!(count(&verdict, "x–y styles"), 2, "{verdict}");
    assert!(count(&verdict, "footprint outlines") > 20, "{verdict}");
    screenshot(
        &chrome,
        &page,
        "select=chassis.euler[0]&zoom=6,12&cursor=6.75",
        "report_sweep.png",
    );
}
