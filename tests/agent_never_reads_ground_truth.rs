//! The agent never reads the world's ground truth, and its core does no I/O: enforced by the
//! crate graph as cargo resolves it.
//!
//! - From `cargo metadata` (every package, every dependency kind, every target platform,
//!   renamed packages by their package id): the agent crate (`sain-core`), the models crate
//!   (`sain-models`) and the shared types (`sain-types`) reach no crate that holds or reads
//!   ground truth, through their own normal, dev or build dependencies and everything those
//!   pull in.
//! - From `cargo tree` (features resolved for the crate alone, as `cargo build -p` builds it):
//!   the agent's core and the models crate without features pull in no network, database or
//!   middleware crate; the HTTP backends come only with `sain-models`' `http` feature.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// The crates that hold or read the world's ground truth.
const GROUND_TRUTH_CRATES: [&str; 4] = ["sain-sim", "sain-eval", "sain-perception-sim", "sain"];

/// Crates that talk to the network, a database, a bag file or DDS: none may be built into
/// the agent's core.
const IO_CRATES: [&str; 14] = [
    "ureq",
    "reqwest",
    "hyper",
    "http",
    "tokio",
    "mio",
    "socket2",
    "rustls",
    "native-tls",
    "tiny_http",
    "rusqlite",
    "mcap",
    "rustdds",
    "tempfile",
];

fn cargo() -> Command {
    let mut command = Command::new(env!("CARGO"));
    command.current_dir(env!("CARGO_MANIFEST_DIR"));
    command
}

/// The resolved graph of `cargo metadata`: package name -> the names of the packages it
/// depends on (any kind), and the workspace members' names.
fn resolved_graph() -> (BTreeMap<String, BTreeSet<String>>, BTreeSet<String>) {
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--locked"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: BTreeMap<&str, &str> = metadata["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for node in metadata["resolve"]["nodes"].as_array().unwrap() {
        let from = names[node["id"].as_str().unwrap()].to_string();
        let deps = node["deps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| names[d["pkg"].as_str().unwrap()].to_string());
        graph.entry(from).or_default().extend(deps);
    }
    let members = metadata["workspace_members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|id| names[id.as_str().unwrap()].to_string())
        .collect();
    (graph, members)
}

fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(c) = stack.pop() {
        for d in graph.get(&c).into_iter().flatten() {
            if d != from && seen.insert(d.clone()) {
                stack.push(d.clone());
            }
        }
    }
    seen
}

/// The packages `cargo build -p package` (with `features`) builds, by name.
fn built_with(package: &str, features: &[&str]) -> BTreeSet<String> {
    let mut command = cargo();
    command.args([
        "tree",
        "--locked",
        "-p",
        package,
        "-e",
        "normal,build",
        "--prefix",
        "none",
        "-f",
        "{p}",
    ]);
    if !features.is_empty() {
        command.args(["--features", &features.join(",")]);
    }
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

#[test]
fn agent_and_models_do_not_depend_on_the_world() {
    let (graph, members) = resolved_graph();
    for member in [
        "sain-core",
        "sain-models",
        "sain-types",
        "sain-sim",
        "sain-eval",
    ] {
        assert!(members.contains(member), "{members:?}");
    }
    for agent_side in ["sain-core", "sain-models", "sain-types"] {
        let deps = reachable(&graph, agent_side);
        for forbidden in GROUND_TRUTH_CRATES {
            assert!(
                !deps.contains(forbidden),
                "{agent_side} reaches {forbidden} (through {deps:?})"
            );
        }
    }
    // The check itself can fail: the evaluation does reach the world, and the graph holds
    // external crates too.
    let eval = reachable(&graph, "sain-eval");
    assert!(
        eval.contains("sain-sim") && eval.contains("serde"),
        "{eval:?}"
    );
}

#[test]
fn the_agents_core_builds_without_io_crates() {
    for (package, features) in [("sain-core", &[][..]), ("sain-models", &[][..])] {
        let built = built_with(package, features);
        assert!(built.contains("sain-types"), "{built:?}");
        let io: Vec<&str> = IO_CRATES
            .into_iter()
            .filter(|c| built.contains(*c))
            .collect();
        assert!(
            io.is_empty(),
            "{package} builds I/O crates {io:?}; keep them behind a feature of their own"
        );
    }
    // The HTTP backends are there with the feature, so the check sees them when present.
    assert!(built_with("sain-models", &["http"]).contains("ureq"));
}
