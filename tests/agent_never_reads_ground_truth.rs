//! The agent never reads the world's ground truth: enforced by the crate graph. This test
//! reads the workspace manifests and fails if the agent crate (`sain-core`) or the models crate
//! (`sain-models`) reaches, through any dependency table (normal, dev or build), a crate that
//! holds or reads ground truth.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

const GROUND_TRUTH_CRATES: [&str; 3] = ["sain-sim", "sain-eval", "sain-perception-sim"];

/// Workspace crate name -> the workspace crates it depends on (all dependency tables).
fn workspace_graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut graph = BTreeMap::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let manifest = entry.unwrap().path().join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        let value: toml::Value = toml::from_str(&text).unwrap();
        let name = value["package"]["name"].as_str().unwrap().to_string();
        let mut deps = BTreeSet::new();
        for table in ["dependencies", "dev-dependencies", "build-dependencies"] {
            if let Some(t) = value.get(table).and_then(|t| t.as_table()) {
                deps.extend(t.keys().filter(|k| k.starts_with("sain")).cloned());
            }
        }
        graph.insert(name, deps);
    }
    graph
}

fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(c) = stack.pop() {
        for d in graph.get(&c).into_iter().flatten() {
            if seen.insert(d.clone()) {
                stack.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn agent_and_models_do_not_depend_on_the_world() {
    let graph = workspace_graph();
    assert!(
        graph.contains_key("sain-core") && graph.contains_key("sain-sim"),
        "{graph:?}"
    );
    for agent_side in ["sain-core", "sain-models", "sain-types"] {
        let deps = reachable(&graph, agent_side);
        for forbidden in GROUND_TRUTH_CRATES {
            assert!(
                !deps.contains(forbidden),
                "{agent_side} reaches {forbidden} (its workspace dependencies: {deps:?})"
            );
        }
    }
    // The check itself can fail: the evaluation does reach the world.
    assert!(reachable(&graph, "sain-eval").contains("sain-sim"));
}
