//! Opens `report.html` in a real headless browser (Debian's Chromium, `chromium`; another
//! binary with `SAIN_CHROMIUM`) and checks that the episode table renders, sorts and filters:
//! the page's script applies the state given in the address fragment on load, and the DOM the
//! browser dumps afterwards is read back. Without a browser the test fails, unless
//! `SAIN_SKIP_BROWSER_TESTS=1` says to skip it (CI installs Chromium).

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::path::Path;
use std::process::Command;

use sain_eval::report::report_html::{report_html, HtmlInputs};
use sain_eval::report::tables::{build_report, ReportOptions};
use sain_eval::store::records::{EpisodeRecord, RecordQuestions, RECORD_SCHEMA_VERSION};
use sain_eval::FailureKind;

fn record(variant: &str, episode: &str, spl: f64, steps: u32) -> EpisodeRecord {
    let success = spl > 0.0;
    EpisodeRecord {
        schema_version: RECORD_SCHEMA_VERSION,
        variant: variant.into(),
        episode_id: episode.into(),
        house_seed: 1,
        target_category: if steps.is_multiple_of(2) {
            "chair"
        } else {
            "bed"
        }
        .into(),
        success,
        spl,
        oracle_success: success,
        ne_m: Some(if success { 0.2 } else { 3.0 }),
        steps,
        questions: RecordQuestions {
            information: 1,
            route: 0,
            disambiguation: 0,
            total: 1,
        },
        failure: (!success).then_some(FailureKind::Exploration),
        called_stop: success,
        start_distance_m: 4.0,
        path_length_m: 5.0,
        collisions: 0,
        model_calls: 3,
        wall_ms: 10,
        dialogue: Vec::new(),
        heading_fallbacks: 0,
        model_cost: Default::default(),
    }
}

fn browser() -> Option<String> {
    if let Ok(b) = std::env::var("SAIN_CHROMIUM") {
        return Some(b);
    }
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .map(str::to_string)
}

/// The DOM of `page#fragment` after its script ran.
fn dump_dom(browser: &str, page: &Path, fragment: &str, profile: &Path) -> String {
    let url = format!("file://{}#{fragment}", page.display());
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-dev-shm-usage",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("running the browser");
    assert!(
        out.status.success(),
        "{browser} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// (variant, episode, SPL text, hidden) of the episode rows, in DOM order.
fn rows(dom: &str) -> Vec<(String, String, String, bool)> {
    let body = dom
        .split("<table id=\"episodes\">")
        .nth(1)
        .and_then(|t| t.split("<tbody>").nth(1))
        .and_then(|t| t.split("</tbody>").next())
        .expect("the episode table");
    body.split("<tr ")
        .skip(1)
        .map(|row| {
            let open = row.split('>').next().unwrap_or("");
            let hidden = open.contains("hidden");
            let cells: Vec<String> = row
                .split("<td")
                .skip(1)
                .map(|c| {
                    let text = c.split_once('>').map_or("", |(_, t)| t);
                    text.split('<').next().unwrap_or("").to_string()
                })
                .collect();
            (cells[0].clone(), cells[1].clone(), cells[6].clone(), hidden)
        })
        .collect()
}

fn shown(dom: &str) -> String {
    dom.split("<span id=\"shown\">")
        .nth(1)
        .and_then(|t| t.split('<').next())
        .unwrap_or("")
        .to_string()
}

#[test]
fn the_episode_table_renders_sorts_and_filters_in_a_browser() {
    let Some(browser) = browser() else {
        if std::env::var("SAIN_SKIP_BROWSER_TESTS").as_deref() == Ok("1") {
            eprintln!("skipped: no Chromium (SAIN_SKIP_BROWSER_TESTS=1)");
            return;
        }
        panic!("no headless browser: install Debian's chromium (apt-get install chromium), set SAIN_CHROMIUM, or SAIN_SKIP_BROWSER_TESTS=1 to skip");
    };
    let records = vec![
        record("fbe", "ep-b", 0.0, 40),
        record("fbe", "ep-a", 0.5, 31),
        record("sain-d", "ep-a", 0.9, 22),
        record("sain-d", "ep-b", 0.25, 17),
        record("sain-d", "ep-c", 0.0, 50),
    ];
    let variants = vec!["fbe".to_string(), "sain-d".to_string()];
    let ids: Vec<String> = ["ep-a", "ep-b", "ep-c"].map(String::from).to_vec();
    let report = build_report(&records, &variants, &ids, None, &ReportOptions::default());
    let html = report_html(
        &report,
        &HtmlInputs {
            records: &records,
            plot: None,
            pictures: Vec::new(),
        },
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let page = dir.path().join("report.html");
    std::fs::write(&page, html).expect("writing the page");
    let profile = dir.path().join("profile");

    // Renders: every record a visible row, in the report's order; the script ran.
    let dom = dump_dom(&browser, &page, "", &profile);
    assert!(
        dom.contains("data-ready=\"yes\""),
        "the page's script did not run"
    );
    let all = rows(&dom);
    assert_eq!(all.len(), 5);
    assert!(all.iter().all(|r| !r.3));
    assert_eq!(
        all.iter()
            .map(|r| (r.0.as_str(), r.1.as_str()))
            .collect::<Vec<_>>(),
        [
            ("fbe", "ep-a"),
            ("fbe", "ep-b"),
            ("sain-d", "ep-a"),
            ("sain-d", "ep-b"),
            ("sain-d", "ep-c")
        ]
    );
    assert_eq!(shown(&dom), "5 of 5 episodes");

    // Sorts: by SPL, descending and ascending.
    let dom = dump_dom(&browser, &page, "sort=spl&dir=desc", &profile);
    let spl: Vec<String> = rows(&dom).into_iter().map(|r| r.2).collect();
    assert_eq!(spl, ["0.900", "0.500", "0.250", "0.000", "0.000"]);
    assert!(dom.contains("data-col=\"spl\" data-type=\"number\" data-dir=\"desc\""));
    let dom = dump_dom(&browser, &page, "sort=spl&dir=asc", &profile);
    let spl: Vec<String> = rows(&dom).into_iter().map(|r| r.2).collect();
    assert_eq!(spl, ["0.000", "0.000", "0.250", "0.500", "0.900"]);

    // Filters: by variant and outcome, and by text.
    let dom = dump_dom(&browser, &page, "variant=sain-d&outcome=fail", &profile);
    let visible: Vec<_> = rows(&dom).into_iter().filter(|r| !r.3).collect();
    assert_eq!(visible.len(), 1);
    assert_eq!(
        (visible[0].0.as_str(), visible[0].1.as_str()),
        ("sain-d", "ep-c")
    );
    assert_eq!(shown(&dom), "1 of 5 episodes");
    let dom = dump_dom(&browser, &page, "q=ep-b&sort=steps&dir=asc", &profile);
    let visible: Vec<_> = rows(&dom).into_iter().filter(|r| !r.3).collect();
    assert_eq!(
        visible.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
        ["sain-d", "fbe"]
    );
    assert_eq!(shown(&dom), "2 of 5 episodes");
}
