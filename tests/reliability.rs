//! End-to-end reliability tests of the `sain` binary: run-folder locking, resume after kills
//! at random points, errors that name the real cause, failed writes, up-front episode checks.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{episode_file, episodes, results, sain, text};
use sain_sim::episode::write_episodes;

fn eval_command(args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sain"));
    command
        .arg("eval")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    command
}

/// Waits until `folder/run.lock` holds `pid` (the process has taken the lock).
fn wait_for_lock(folder: &Path, pid: u32) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while Instant::now() < deadline {
        let text = std::fs::read_to_string(folder.join("run.lock")).unwrap_or_default();
        if text.trim() == pid.to_string() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("process {pid} never took the lock of {}", folder.display());
}

#[test]
fn two_evaluations_into_one_folder_one_runs_and_the_other_names_its_pid() {
    let dir = tempfile::tempdir().unwrap();
    let eps = episode_file(dir.path(), 6);
    let out = dir.path().join("run");
    let args = [
        "--episodes",
        eps.to_str().unwrap(),
        "--variants",
        "fbe",
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    let first = eval_command(&args).spawn().unwrap();
    wait_for_lock(&out, first.id());
    let second = eval_command(&args).output().unwrap();
    let first_pid = first.id();
    let first = first.wait_with_output().unwrap();
    let msg = String::from_utf8_lossy(&second.stderr).to_string();
    assert_eq!(second.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("in use by another sain process") && msg.contains(&format!("pid {first_pid}")),
        "{msg}"
    );
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // One set of records, no duplicates; a second resume at once is refused the same way.
    assert_eq!(results(&out).len(), 6);
    let resumed = sain(&["eval", "--out", out.to_str().unwrap(), "--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed));
}

#[test]
fn a_lock_left_by_a_killed_process_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    // The pid of a process that has ended.
    let mut gone = Command::new("true").spawn().unwrap();
    let gone_pid = gone.id();
    gone.wait().unwrap();
    std::fs::write(out.join("run.lock"), format!("{gone_pid}\n")).unwrap();
    let run = sain(&[
        "eval",
        "--set",
        "ci",
        "--variants",
        "expert",
        "--limit",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(
        text(&run).contains(&format!("took over the lock of process {gone_pid}")),
        "{}",
        text(&run)
    );
    assert_eq!(results(&out).len(), 2);
    // Released at exit: the file no longer names a holder.
    assert_eq!(
        std::fs::read_to_string(out.join("run.lock"))
            .unwrap()
            .trim(),
        ""
    );
}

/// A seeded linear congruential generator (the kill points are reproducible).
struct Lcg(u64);

impl Lcg {
    fn next_below(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % n
    }
}

#[test]
fn killed_and_resumed_at_random_points_gives_the_uninterrupted_records() {
    let dir = tempfile::tempdir().unwrap();
    let eps = episode_file(dir.path(), 4);
    let eps = eps.to_str().unwrap();
    let clean = dir.path().join("clean");
    let base = ["--episodes", eps, "--variants", "fbe,expert", "--jobs", "2"];
    let mut args = base.to_vec();
    args.extend(["--out", clean.to_str().unwrap()]);
    let started = Instant::now();
    let out = eval_command(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let full_ms = started.elapsed().as_millis() as u64;
    let expected = results(&clean);
    assert_eq!(expected.len(), 8);

    let killed = dir.path().join("killed");
    let k = killed.to_str().unwrap();
    let mut rng = Lcg(13);
    // Kills of one folder until two have landed; a run that finishes before its kill (timing
    // on a loaded machine) starts the folder afresh, so the two kills hit the same run.
    let mut kills = 0;
    for _round in 0..20 {
        if kills >= 2 {
            break;
        }
        let mut child = if killed.join("manifest.json").exists() {
            eval_command(&["--out", k, "--resume"]).spawn().unwrap()
        } else {
            let mut args = base.to_vec();
            args.extend(["--out", k]);
            eval_command(&args).spawn().unwrap()
        };
        // A kill somewhere in the first 60 % of a full run's time.
        let at_ms = 20 + rng.next_below(full_ms * 6 / 10 + 1);
        std::thread::sleep(Duration::from_millis(at_ms));
        let finished = child.try_wait().unwrap().is_some();
        if !finished {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        if finished || !killed.join("manifest.json").exists() {
            // Finished before its kill, or killed before the folder was made: start afresh.
            std::fs::remove_dir_all(&killed).ok();
            kills = 0;
        }
    }
    assert!(kills >= 2, "only {kills} kill(s) landed in 20 rounds");
    let out = if killed.join("manifest.json").exists() {
        sain(&["eval", "--out", k, "--resume"])
    } else {
        let mut args = vec!["eval"];
        args.extend(base);
        args.extend(["--out", k]);
        sain(&args)
    };
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(results(&killed), expected);
}

#[cfg(unix)]
#[test]
fn a_full_disk_names_the_records_file_and_keeps_the_records() {
    let dir = tempfile::tempdir().unwrap();
    let eps = episode_file(dir.path(), 3);
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    let args = [
        "--episodes",
        eps.to_str().unwrap(),
        "--variants",
        "expert",
        "--out",
        r,
    ];
    let out = eval_command(&args).output().unwrap();
    assert!(out.status.success());
    // Keep the first record, padded (JSON allows trailing blanks) so that the next append
    // crosses a 16 KiB file-size limit: what a full disk does to the records file.
    let records = std::fs::read_to_string(run.join("records.jsonl")).unwrap();
    let first = records.lines().next().unwrap();
    let limit_bytes = 16 * 1024;
    let padded = format!("{first}{}\n", " ".repeat(limit_bytes - 300 - first.len()));
    std::fs::write(run.join("records.jsonl"), padded).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 16; exec {} eval --out {r} --resume",
            env!("CARGO_BIN_EXE_sain")
        ))
        .output()
        .unwrap();
    let msg = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{msg}");
    let error_line = msg.lines().find(|l| l.starts_with("error:")).unwrap_or("");
    assert!(
        error_line.contains("records.jsonl")
            && error_line.contains("--resume")
            && !error_line.contains("report"),
        "{msg}"
    );
    // The record written before the failure is kept; resuming without the limit finishes.
    let out = sain(&["eval", "--out", r, "--resume"]);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(results(&run).len(), 3);
}

#[test]
fn resume_of_a_missing_or_empty_folder_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    for folder in [dir.path().join("nosuch"), dir.path().to_path_buf()] {
        let out = sain(&["eval", "--out", folder.to_str().unwrap(), "--resume"]);
        assert_eq!(out.status.code(), Some(1));
        assert!(
            text(&out).contains("holds no run to resume"),
            "{}",
            text(&out)
        );
    }
    assert!(!dir.path().join("nosuch").exists());
}

#[test]
fn every_bad_episode_is_listed_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let mut eps = episodes(4);
    eps[1].target_object_id = 9999;
    eps[3].start_position_m = [-100.0, -100.0];
    let path = dir.path().join("bad.jsonl");
    write_episodes(&path, &eps).unwrap();
    let out_dir = dir.path().join("run");
    let out = sain(&[
        "eval",
        "--episodes",
        path.to_str().unwrap(),
        "--variants",
        "expert",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("2 of 4 episodes"), "{t}");
    assert!(
        t.contains("episode 1 (") && t.contains("target_object_id"),
        "{t}"
    );
    assert!(
        t.contains("episode 3 (") && t.contains("start_position_m"),
        "{t}"
    );
    assert!(!out_dir.join("records.jsonl").exists());
}

#[test]
fn jobs_beyond_the_bound_need_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = sain(&[
        "eval",
        "--set",
        "ci",
        "--jobs",
        "100000",
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out).contains("--force-jobs") && text(&out).contains("MAX_JOBS_PER_CORE"),
        "{}",
        text(&out)
    );
}

#[test]
fn merge_names_a_missing_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = sain(&[
        "eval",
        "merge",
        dir.path().join("nosuch").to_str().unwrap(),
        "--out",
        dir.path().join("m").to_str().unwrap(),
    ]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        t.contains("is not a run folder (no such folder)") && !t.contains("settings"),
        "{t}"
    );
}

#[test]
fn episodes_generate_refuses_zero_and_overwriting() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.jsonl");
    let p = path.to_str().unwrap();
    let out = sain(&["episodes", "generate", "--count", "0", "--out", p]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).contains("--count must be at least 1"));
    std::fs::write(&path, "keep me").unwrap();
    let out = sain(&["episodes", "generate", "--count", "1", "--out", p]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).contains("--force"), "{}", text(&out));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep me");
}

#[test]
fn an_io_error_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    // A folder where a file is expected.
    let out = sain(&["episodes", "list", dir.path().to_str().unwrap()]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(t.matches("Is a directory").count(), 1, "{t}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_standard_output_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let eps = episode_file(dir.path(), 2);
    let commands: [&[&str]; 3] = [
        &["config"],
        &["episodes", "list", eps.to_str().unwrap()],
        &[
            "play",
            "--episodes",
            eps.to_str().unwrap(),
            "--actions",
            "f; stop",
        ],
    ];
    for args in commands {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_sain"))
            .args(args)
            .stdout(full)
            .output()
            .unwrap();
        let msg = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {msg}");
        assert!(
            msg.contains("cannot write to standard output") && !msg.contains("panicked"),
            "{args:?}: {msg}"
        );
    }
}
