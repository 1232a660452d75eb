//! End-to-end tests of `sain eval` with the `expert` reference runner (fast and deterministic).

mod common;
use common::{episode_file, results, sain, text};

fn eval(args: &[&str]) -> std::process::Output {
    let mut all = vec!["eval"];
    all.extend_from_slice(args);
    sain(&all)
}

#[test]
fn jobs_one_and_two_give_the_same_records_and_full_reports() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let common = ["--set", "ci", "--variants", "expert", "--limit", "3"];
    for (folder, jobs) in [(&one, "1"), (&two, "2")] {
        let mut args = common.to_vec();
        args.extend(["--jobs", jobs, "--out", folder.to_str().unwrap()]);
        let out = eval(&args);
        assert!(out.status.success(), "{}", text(&out));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("| Method | SR ↑ | SPL ↑ |"), "{stdout}");
        assert!(stdout.contains("| Expert"), "{stdout}");
    }
    let a = results(&one);
    assert_eq!(a.len(), 3);
    assert_eq!(a, results(&two));
    assert!(a.iter().all(|r| r.success), "the expert reaches every goal");

    let md = std::fs::read_to_string(one.join("report.md")).unwrap();
    assert!(
        md.contains("95% bootstrap intervals") && md.contains("WD"),
        "{md}"
    );
    let csv = std::fs::read_to_string(one.join("report.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["rows"][0]["metrics"]["sr_pct"], 100.0);
    let plot = image::open(one.join("budget_plot.png")).unwrap();
    assert_eq!((plot.width(), plot.height()), (960, 600));
    // The run's episodes are in its folder: the same run from that file gives the same records.
    let again = dir.path().join("again");
    let out = eval(&[
        "--episodes",
        one.join("episodes.jsonl").to_str().unwrap(),
        "--variants",
        "expert",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(results(&again), a);
}

#[test]
fn a_killed_run_resumes_to_the_clean_result() {
    let dir = tempfile::tempdir().unwrap();
    let episodes = episode_file(dir.path(), 4);
    let eps = episodes.to_str().unwrap();
    let clean = dir.path().join("clean");
    let out = eval(&[
        "--episodes",
        eps,
        "--variants",
        "expert",
        "--out",
        clean.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let expected = results(&clean);
    assert_eq!(expected.len(), 4);

    // Simulate a kill: the last two records never written, the one before cut mid-line.
    let killed = dir.path().join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    std::fs::copy(clean.join("manifest.json"), killed.join("manifest.json")).unwrap();
    std::fs::copy(clean.join("episodes.jsonl"), killed.join("episodes.jsonl")).unwrap();
    let records = std::fs::read_to_string(clean.join("records.jsonl")).unwrap();
    let lines: Vec<&str> = records.lines().collect();
    let damaged = format!("{}\n{}", lines[0], &lines[1][..lines[1].len() / 2]);
    std::fs::write(killed.join("records.jsonl"), damaged).unwrap();
    let k = killed.to_str().unwrap();

    // Without --resume the folder is refused.
    let out = eval(&["--episodes", eps, "--variants", "expert", "--out", k]);
    assert!(!out.status.success());
    assert!(text(&out).contains("--resume"), "{}", text(&out));
    // Resuming with other settings is refused.
    let out = eval(&[
        "--episodes",
        eps,
        "--variants",
        "expert",
        "--limit",
        "2",
        "--out",
        k,
        "--resume",
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("episodes"), "{}", text(&out));

    // Resume with only --out: the rest comes from the manifest.
    let out = eval(&["--out", k, "--resume"]);
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    assert!(t.contains("records.jsonl:2: damaged last record"), "{t}");
    assert!(t.contains("3 to run, 1 already recorded"), "{t}");
    assert_eq!(results(&killed), expected);

    // Resuming a finished run runs nothing.
    let out = eval(&["--out", k, "--resume"]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("0 to run, 4 already recorded"),
        "{}",
        text(&out)
    );

    // Damage before the last line is an error naming file and line.
    let all = std::fs::read_to_string(killed.join("records.jsonl")).unwrap();
    let broken = all.replacen("\"schema_version\":1", "\"schema_version\":", 1);
    std::fs::write(killed.join("records.jsonl"), broken).unwrap();
    let out = eval(&["--out", k, "--resume"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("records.jsonl:1"), "{}", text(&out));
}

#[test]
fn shards_merge_into_the_whole_run() {
    let dir = tempfile::tempdir().unwrap();
    let episodes = episode_file(dir.path(), 3);
    let eps = episodes.to_str().unwrap();
    let whole = dir.path().join("whole");
    let out = eval(&[
        "--episodes",
        eps,
        "--variants",
        "expert",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let mut shard_dirs = Vec::new();
    for k in 1..=2 {
        let d = dir.path().join(format!("shard{k}"));
        let shard = format!("{k}/2");
        let out = eval(&[
            "--episodes",
            eps,
            "--variants",
            "expert",
            "--shard",
            &shard,
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out));
        shard_dirs.push(d);
    }
    assert_eq!(
        results(&shard_dirs[0]).len() + results(&shard_dirs[1]).len(),
        3
    );
    let merged = dir.path().join("merged");
    let out = eval(&[
        "merge",
        shard_dirs[0].to_str().unwrap(),
        shard_dirs[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("merged 3 record(s) from 2 folder(s)"),
        "{}",
        text(&out)
    );
    assert_eq!(results(&merged), results(&whole));
    let whole_md = std::fs::read_to_string(whole.join("report.md")).unwrap();
    let merged_md = std::fs::read_to_string(merged.join("report.md")).unwrap();
    // Same numbers apart from the wall time column.
    let numbers = |md: &str| md.lines().take(8).collect::<Vec<_>>().join("\n");
    assert_eq!(numbers(&whole_md), numbers(&merged_md));
    // Merging into a folder that holds records is refused.
    let out = eval(&[
        "merge",
        shard_dirs[0].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("never overwritten"), "{}", text(&out));
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let o = out_dir.to_str().unwrap();
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "{\"schema_version\": 1, \"episode_id\": 3}\n").unwrap();

    let out = eval(&[
        "--episodes",
        bad.to_str().unwrap(),
        "--variants",
        "expert",
        "--out",
        o,
    ]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(t.contains("bad.jsonl:1") && t.contains("episode_id"), "{t}");

    let out = eval(&[
        "--episodes",
        bad.to_str().unwrap(),
        "--variants",
        "sain-x",
        "--out",
        o,
    ]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(
        t.contains("unknown variant \"sain-x\"") && t.contains("expert"),
        "{t}"
    );

    for shard in ["0/2", "3/2", "two/4"] {
        let out = eval(&["--variants", "expert", "--shard", shard, "--out", o]);
        assert!(!out.status.success());
        assert!(text(&out).contains("bad shard"), "{shard}: {}", text(&out));
    }

    let out = eval(&["--variants", "expert,expert", "--out", o]);
    assert!(!out.status.success());
    assert!(text(&out).contains("listed twice"), "{}", text(&out));

    for (flag, value) in [("--limit", "0"), ("--jobs", "0")] {
        let out = eval(&["--set", "ci", flag, value, "--out", o]);
        assert!(!out.status.success());
        let t = text(&out);
        assert!(t.contains(&format!("{flag} must be at least 1")), "{t}");
    }

    let out = eval(&["--preset", "tables", "--out", o]);
    assert!(!out.status.success());
    assert!(text(&out).contains("unknown preset"), "{}", text(&out));

    let out = eval(&["--variants", "expert"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("--out"), "{}", text(&out));
}
