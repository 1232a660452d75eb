//! The HTTP path's cost per agent step: one SAIN-D episode at the default camera (640x480)
//! with every model trait served over HTTP by local servers that answer at once (the test
//! servers of `tests/common/model_servers.rs`, no faults), beside the same episode on the
//! built-in models. Divan's throughput is steps per second; the difference of the two
//! times per step is the client's overhead (frame encoding, JSON, sockets, parsing), with
//! no model time in it. Each sample builds its models afresh, so no request is answered
//! from a previous sample's cache.
//!
//! Run: `CARGO_TARGET_DIR=target cargo bench --bench http_step`

#[path = "../tests/common/model_servers.rs"]
#[allow(dead_code)]
mod model_servers;

use divan::counter::ItemsCount;
use sain_core::agent::AgentConfig;
use sain_eval::run::agent_run::{run_agent_with, RunOptions};
use sain_eval::run::model_set::{ModelSource, ModelsConfig};
use sain_sim::episode::{generate_episodes, Episode, EpisodeGeneratorConfig};
use sain_sim::world::WorldConfig;

use model_servers::{models_config, serve_frames_of, with_patient_timeouts, Faults};

fn main() {
    divan::main();
}

/// The default camera and a 60-step episode.
fn world() -> WorldConfig {
    WorldConfig {
        max_steps: 60,
        ..WorldConfig::default()
    }
}

fn episode() -> Episode {
    let config = EpisodeGeneratorConfig {
        episodes_per_house: 1,
        ..EpisodeGeneratorConfig::default()
    };
    generate_episodes(1, 5, &config).unwrap().remove(0)
}

/// Benches whole episodes on models from `config`, counting steps.
fn bench_episode(bencher: divan::Bencher, config: &ModelsConfig) {
    let (episode, world) = (episode(), world());
    let run = || {
        let source = ModelSource::new(config).unwrap();
        run_agent_with(
            &episode,
            AgentConfig::default(),
            &world,
            &source,
            &RunOptions::default(),
        )
        .unwrap()
    };
    let checked = run();
    let cost = checked.model_cost.total();
    assert!(checked.log.steps > 0 && cost.calls > 0);
    assert_eq!(cost.failures, 0, "a fault-free server: {cost:?}");
    bencher
        .counter(ItemsCount::new(checked.log.steps as usize))
        .bench_local(run);
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn episode_on_builtin_models(bencher: divan::Bencher) {
    bench_episode(bencher, &ModelsConfig::default());
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn episode_on_http_models(bencher: divan::Bencher) {
    let camera = world().camera;
    let (base, _) = serve_frames_of(Faults::None, camera.width_px, camera.height_px);
    bench_episode(
        bencher,
        &with_patient_timeouts(models_config(&base, 1.0, 0)),
    );
}
