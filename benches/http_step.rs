//! The HTTP path's cost per agent step: one SAIN-D episode at the default camera (640x480)
//! with every model trait served over HTTP by local servers that answer at once (the test
//! servers of `tests/common/model_servers.rs`, no faults), beside the same episode on the
//! built-in models. Divan's throughput is steps per second. Each sample builds its models
//! afresh, so no request is answered from a previous sample's cache or encoded frames.
//!
//! After Divan's table a summary gives the medians per step over the samples: the step on
//! built-in models, the step on HTTP models, the servers' handling time (parsing the request,
//! computing the answer and its JSON, as the servers measure it), and the client's overhead:
//! HTTP step - built-in step - server time, i.e. what the HTTP path itself costs (encoding
//! frames, JSON, sockets, parsing answers). The two episodes take different decisions (the
//! test servers answer differently from the built-in models), so the built-in step stands for
//! the agent's own work per step (rendering, maps, planning). Server time of a request that
//! overlaps the client's work (the image-text score runs beside the detection) is subtracted
//! all the same, so the overhead is slightly understated then, by at most that request's
//! server time. A last line gives the client's overhead in CPU time (the process's, all
//! threads, less the servers' handling time and the built-in step's CPU time): on a busy
//! machine the wall times also hold the waits for a free core that each request's hand-over
//! to a server thread and back adds, which CPU time leaves out.
//!
//! Run: `CARGO_TARGET_DIR=target cargo bench --bench http_step`

#[path = "../tests/common/model_servers.rs"]
#[allow(dead_code)]
mod model_servers;

use std::sync::atomic::Ordering;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use divan::counter::ItemsCount;
use sain_core::agent::AgentConfig;
use sain_eval::run::agent_run::{run_agent_with, RunOptions};
use sain_eval::run::model_set::{ModelSource, ModelsConfig};
use sain_sim::episode::{generate_episodes, Episode, EpisodeGeneratorConfig};
use sain_sim::world::WorldConfig;

use model_servers::{models_config, serve_with_stats, with_patient_timeouts, Faults, ServerStats};

/// The client's overhead per step this benchmark is meant to stay within, milliseconds.
const CLIENT_OVERHEAD_TARGET_MS: f64 = 15.0;

fn main() {
    divan::main();
    print_summary(&RUNS.lock().unwrap_or_else(|p| p.into_inner()));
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

/// One measured episode.
struct Run {
    http: bool,
    steps: u64,
    wall: Duration,
    /// Server handling time during the episode.
    server: Duration,
    /// Requests and new connections the server saw during the episode.
    requests: u64,
    connections: u64,
    /// CPU time of the process (all threads, the servers' included) during the episode.
    cpu: Option<Duration>,
}

/// CPU time of the whole process so far (all its threads), where the platform reports it.
fn process_cpu() -> Option<Duration> {
    #[cfg(unix)]
    {
        // SAFETY: `rusage` is plain data, for which all zeroes is a valid value, and
        // `getrusage` only writes into the struct it is given.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let done = unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } == 0;
        let time = |t: libc::timeval| {
            Duration::from_secs(t.tv_sec.max(0) as u64)
                + Duration::from_micros(t.tv_usec.max(0) as u64)
        };
        done.then(|| time(usage.ru_utime) + time(usage.ru_stime))
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// Every measured episode, for the summary.
static RUNS: Mutex<Vec<Run>> = Mutex::new(Vec::new());

/// Benches whole episodes on models from `config`, counting steps; `stats` are those of the
/// server behind `config`, if any.
fn bench_episode(bencher: divan::Bencher, config: &ModelsConfig, stats: Option<&ServerStats>) {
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
    let counters = || {
        stats.map_or((Duration::ZERO, 0, 0), |s| {
            (
                s.handling(),
                s.requests.load(Ordering::SeqCst),
                s.connections.load(Ordering::SeqCst),
            )
        })
    };
    bencher
        .counter(ItemsCount::new(checked.log.steps as usize))
        .bench_local(|| {
            let (server, requests, connections) = counters();
            let cpu = process_cpu();
            let started = Instant::now();
            let outcome = run();
            let wall = started.elapsed();
            let cpu = process_cpu()
                .zip(cpu)
                .map(|(after, before)| after.saturating_sub(before));
            let (server_after, requests_after, connections_after) = counters();
            RUNS.lock().unwrap_or_else(|p| p.into_inner()).push(Run {
                http: stats.is_some(),
                steps: u64::from(outcome.log.steps),
                wall,
                server: server_after - server,
                requests: requests_after - requests,
                connections: connections_after - connections,
                cpu,
            });
            outcome
        });
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn episode_on_builtin_models(bencher: divan::Bencher) {
    bench_episode(bencher, &ModelsConfig::default(), None);
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn episode_on_http_models(bencher: divan::Bencher) {
    let camera = world().camera;
    let (base, stats) = serve_with_stats(Faults::None, camera.width_px, camera.height_px);
    bench_episode(
        bencher,
        &with_patient_timeouts(models_config(&base, 1.0, 0)),
        Some(&stats),
    );
}

/// Median and smallest of `values` (`None` when empty).
fn median_and_least(mut values: Vec<f64>) -> Option<(f64, f64)> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let median = match n {
        0 => return None,
        _ if n % 2 == 1 => values[n / 2],
        _ => (values[n / 2 - 1] + values[n / 2]) / 2.0,
    };
    Some((median, values[0]))
}

/// Per step, milliseconds.
fn per_step_ms(duration: Duration, steps: u64) -> f64 {
    duration.as_secs_f64() * 1e3 / steps.max(1) as f64
}

fn print_summary(runs: &[Run]) {
    let of = |http: bool| runs.iter().filter(move |r| r.http == http);
    let steps = |http: bool| of(http).map(|r| r.steps).max().unwrap_or(0);
    let builtin = median_and_least(of(false).map(|r| per_step_ms(r.wall, r.steps)).collect());
    let http = median_and_least(of(true).map(|r| per_step_ms(r.wall, r.steps)).collect());
    let server = median_and_least(of(true).map(|r| per_step_ms(r.server, r.steps)).collect());
    println!();
    println!("Per step at 640x480 over the samples, ms:    median   fastest");
    if let Some((median, least)) = builtin {
        println!(
            "  built-in models                           {median:7.2}   {least:7.2}   ({} steps)",
            steps(false)
        );
    }
    let (Some((http_median, http_least)), Some((server_median, server_least))) = (http, server)
    else {
        return;
    };
    let requests: u64 = of(true).map(|r| r.requests).sum();
    let connections: u64 = of(true).map(|r| r.connections).sum();
    let all_steps: u64 = of(true).map(|r| r.steps).sum();
    println!(
        "  HTTP models                               {http_median:7.2}   {http_least:7.2}   ({} \
         steps; {:.1} requests/step, {requests} requests over {connections} connections)",
        steps(true),
        requests as f64 / all_steps.max(1) as f64
    );
    println!(
        "  server handling                           {server_median:7.2}   {server_least:7.2}"
    );
    let Some((builtin_median, builtin_least)) = builtin else {
        return;
    };
    // Each HTTP sample's own server time, less the built-in step.
    let overhead = |builtin_ms: f64| {
        median_and_least(
            of(true)
                .map(|r| per_step_ms(r.wall, r.steps) - per_step_ms(r.server, r.steps) - builtin_ms)
                .collect(),
        )
        .map_or(f64::NAN, |(median, _)| median)
    };
    let least = median_and_least(
        of(true)
            .map(|r| per_step_ms(r.wall, r.steps) - per_step_ms(r.server, r.steps))
            .collect(),
    )
    .map_or(f64::NAN, |(_, least)| least - builtin_least);
    let median = overhead(builtin_median);
    let verdict = if median <= CLIENT_OVERHEAD_TARGET_MS {
        "within"
    } else {
        "ABOVE"
    };
    println!(
        "  client overhead (HTTP - built-in - server) {median:6.2}   {least:7.2}   ({verdict} the \
         {CLIENT_OVERHEAD_TARGET_MS} ms target, median)"
    );
    // The same in CPU time, which waiting for a core on a busy machine does not inflate.
    let cpu_ms = |r: &Run| r.cpu.map(|cpu| per_step_ms(cpu, r.steps));
    let builtin_cpu = median_and_least(of(false).filter_map(cpu_ms).collect());
    let client_cpu = builtin_cpu.and_then(|(builtin_cpu, _)| {
        median_and_least(
            of(true)
                .filter_map(|r| Some(cpu_ms(r)? - per_step_ms(r.server, r.steps) - builtin_cpu))
                .collect(),
        )
    });
    if let Some((median, least)) = client_cpu {
        println!("  client CPU (as above, in CPU time)        {median:7.2}   {least:7.2}");
    }
}
