//! Benchmark of one agent step at the IIGN sensor's 640x480 with the built-in backends, model
//! calls excluded, over whole episodes, on one core (the agent is single-threaded).
//!
//! Each step times `SainAgent::step` and subtracts the model-call latency the `CostMeter`
//! recorded during it, so what remains is the agent's own work: maps, graph and room refresh,
//! candidate bookkeeping, scoring, planning and control. World stepping, rendering and the
//! publication of the frame's ground truth to the built-in perception are not timed.
//!
//! Episodes: the first 3 of `generate_episodes(3, 2026, default)` with the default
//! `WorldConfig` (640x480, at most 500 counted steps), run with the `sain-d` preset and, for
//! comparison, `fbe`. Target (issue 5): median at most 3 ms, 99th percentile at most 15 ms.
//!
//! Run: `cargo bench --bench agent_step`. Under `cargo test --benches` (no `--bench` flag) it
//! runs one short episode only, as a smoke test.

use std::time::Instant;

use sain_core::agent::{variant_config, Phase, Policy, SainAgent};
use sain_eval::run::agent_run::{builtin_models, BuiltinModels};
use sain_perception_sim::{FrameTruth, SimPerceptionConfig};
use sain_sim::episode::generate::{generate_episodes, EpisodeGeneratorConfig};
use sain_sim::episode::Episode;
use sain_sim::world::{EpisodeWorld, WorldConfig};
use sain_types::Action;

/// Seed of the benchmark's episode set.
const EPISODE_SEED: u64 = 2026;
/// Runs of every episode; each step's time is the minimum over the runs (the runs are
/// deterministic, so the same step is timed each time, and the minimum removes most of the
/// interference of other processes on the shared cores).
const REPEATS: usize = 3;
/// Slowest steps listed per variant.
const SLOWEST_SHOWN: usize = 8;
/// Consecutive questions allowed without a counted action (as in `sain_eval::run::agent_run`).
const MAX_QUESTIONS_IN_A_ROW: u32 = 50;

/// What kind of work a step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StepKind {
    /// A new frame with the graph and room refresh (every `refresh_every_steps` frames).
    RefreshFrame,
    /// A new frame without the refresh.
    Frame,
    /// No new frame (the step after a question: the answer is compiled).
    NoFrame,
}

/// One timed step.
#[derive(Debug, Clone)]
struct StepTiming {
    /// Wall-clock time of `agent.step`, milliseconds.
    step_ms: f64,
    /// Model-call latency recorded during the step, milliseconds.
    model_ms: f64,
    kind: StepKind,
    phase: Phase,
    /// The action chosen (to check that repeated runs are identical).
    action: Action,
    /// Episode and step index, and what the step saw, for the slowest-steps list.
    episode_id: String,
    step_index: u32,
    frontiers: usize,
    proposals: usize,
    verifications: usize,
    answered: bool,
}

impl StepTiming {
    /// The agent's own work, milliseconds.
    fn agent_ms(&self) -> f64 {
        (self.step_ms - self.model_ms).max(0.0)
    }
}

/// Runs one episode with the preset `variant`, timing every agent step.
fn run_timed(
    episode: &Episode,
    variant: &str,
    world_config: &WorldConfig,
) -> anyhow::Result<Vec<StepTiming>> {
    let config = variant_config(variant)?;
    let refresh_every = config.maps.refresh_every_steps;
    let refreshes = config.policy == Policy::Sain;
    let mut world = EpisodeWorld::new(episode, world_config)?;
    let BuiltinModels {
        models,
        perception: sim,
        meter,
    } = builtin_models(
        &world,
        world_config.camera,
        episode,
        &SimPerceptionConfig::default(),
    )?;
    let mut agent = SainAgent::new(config, models)?;
    agent.reset(&episode.instruction)?;
    let mut observation = world.reset();
    let mut published = None;
    let mut last_frame = None;
    let mut frames = 0u32;
    let mut questions_in_a_row = 0;
    let mut timings = Vec::new();
    while !world.is_done() {
        if published != Some(world.frame_id()) {
            sim.publish(FrameTruth::new(
                world.frame_id(),
                world.frame(),
                world.pose_in_world(),
            ));
            published = Some(world.frame_id());
        }
        let kind = if last_frame == Some(observation.frame_id) {
            StepKind::NoFrame
        } else {
            last_frame = Some(observation.frame_id);
            frames += 1;
            if refreshes && frames.is_multiple_of(refresh_every) {
                StepKind::RefreshFrame
            } else {
                StepKind::Frame
            }
        };
        let model_before_ms = meter.snapshot().total().total_latency_ms;
        let start = Instant::now();
        let step = agent.step(&observation)?;
        let step_ms = start.elapsed().as_secs_f64() * 1000.0;
        let model_ms = meter.snapshot().total().total_latency_ms - model_before_ms;
        timings.push(StepTiming {
            step_ms,
            model_ms,
            kind,
            phase: step.trace.phase,
            action: step.action.clone(),
            episode_id: episode.episode_id.clone(),
            step_index: step.trace.step_index,
            frontiers: step.trace.frontier_count,
            proposals: step.trace.proposals.len(),
            verifications: step.trace.verifications.len(),
            answered: step.trace.answer_effect.is_some(),
        });
        if step.action.is_counted_step() {
            questions_in_a_row = 0;
        } else {
            questions_in_a_row += 1;
            anyhow::ensure!(
                questions_in_a_row <= MAX_QUESTIONS_IN_A_ROW,
                "{variant}: {questions_in_a_row} questions in a row without acting"
            );
        }
        observation = world.step(&step.action)?.observation;
    }
    Ok(timings)
}

/// Runs the episode `repeats` times (which must take identical actions) and keeps, per step,
/// the run with the least agent-only time; also returns the first run's agent-only times.
fn run_repeated(
    episode: &Episode,
    variant: &str,
    world_config: &WorldConfig,
    repeats: usize,
) -> anyhow::Result<(Vec<StepTiming>, Vec<f64>)> {
    let mut best = run_timed(episode, variant, world_config)?;
    let first: Vec<f64> = best.iter().map(StepTiming::agent_ms).collect();
    for _ in 1..repeats {
        let again = run_timed(episode, variant, world_config)?;
        anyhow::ensure!(
            again.len() == best.len() && again.iter().zip(&best).all(|(a, b)| a.action == b.action),
            "{variant}, {}: repeated runs differ, so steps cannot be matched",
            episode.episode_id
        );
        for (b, a) in best.iter_mut().zip(again) {
            if a.agent_ms() < b.agent_ms() {
                *b = a;
            }
        }
    }
    Ok((best, first))
}

/// Median, p90, p99 and max of a sample, milliseconds (nearest rank).
#[derive(Debug, Clone, Copy)]
struct Summary {
    count: usize,
    median_ms: f64,
    p90_ms: f64,
    p99_ms: f64,
    max_ms: f64,
    mean_ms: f64,
}

fn summarize(values: impl IntoIterator<Item = f64>) -> Option<Summary> {
    let mut v: Vec<f64> = values.into_iter().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = |q: f64| {
        let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
        v[i]
    };
    Some(Summary {
        count: v.len(),
        median_ms: rank(0.5),
        p90_ms: rank(0.9),
        p99_ms: rank(0.99),
        max_ms: v[v.len() - 1],
        mean_ms: v.iter().sum::<f64>() / v.len() as f64,
    })
}

fn row(label: &str, s: &Summary) {
    println!(
        "  {label:<22} {:>6} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3}",
        s.count, s.median_ms, s.p90_ms, s.p99_ms, s.max_ms, s.mean_ms
    );
}

fn report(variant: &str, episodes: usize, timings: &[StepTiming]) {
    let Some(all) = summarize(timings.iter().map(StepTiming::agent_ms)) else {
        return;
    };
    let step_total: f64 = timings.iter().map(|t| t.step_ms).sum();
    let model_total: f64 = timings.iter().map(|t| t.model_ms).sum();
    let model_share = if step_total > 0.0 {
        100.0 * model_total / step_total
    } else {
        0.0
    };
    println!(
        "agent step ({variant}, {episodes} episodes, {} steps): median {:.3} ms, p90 {:.3} ms, \
         p99 {:.3} ms, max {:.3} ms; model calls excluded ({model_share:.1}% of step time)",
        all.count, all.median_ms, all.p90_ms, all.p99_ms, all.max_ms
    );
    println!(
        "  {:<22} {:>6} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "agent-only ms by", "steps", "median", "p90", "p99", "max", "mean"
    );
    row("all steps", &all);
    for (name, kind) in [
        ("new frame + refresh", StepKind::RefreshFrame),
        ("new frame", StepKind::Frame),
        ("no new frame", StepKind::NoFrame),
    ] {
        let s = summarize(
            timings
                .iter()
                .filter(|t| t.kind == kind)
                .map(StepTiming::agent_ms),
        );
        if let Some(s) = s {
            row(name, &s);
        }
    }
    for phase in [
        Phase::Spin,
        Phase::Ask,
        Phase::Explore,
        Phase::VerifyPending,
        Phase::Approach,
        Phase::Recover,
        Phase::Fallback,
        Phase::Stop,
    ] {
        let s = summarize(
            timings
                .iter()
                .filter(|t| t.phase == phase)
                .map(StepTiming::agent_ms),
        );
        if let Some(s) = s {
            row(&format!("phase {phase:?}"), &s);
        }
    }
    if let Some(s) = summarize(timings.iter().map(|t| t.model_ms)) {
        row("(model calls)", &s);
    }
    let mut slowest: Vec<&StepTiming> = timings.iter().collect();
    slowest.sort_by(|a, b| b.agent_ms().total_cmp(&a.agent_ms()));
    println!("  slowest steps (agent-only ms, model ms, episode/step, kind, phase, frontiers, proposals, verifications, answer):");
    for t in slowest.iter().take(SLOWEST_SHOWN) {
        println!(
            "    {:>7.3} {:>7.3}  {}/{:<4} {:?} {:?} f={} p={} v={} a={}",
            t.agent_ms(),
            t.model_ms,
            t.episode_id,
            t.step_index,
            t.kind,
            t.phase,
            t.frontiers,
            t.proposals,
            t.verifications,
            t.answered
        );
    }
}

fn main() -> anyhow::Result<()> {
    // `cargo bench` passes `--bench`; `cargo test --benches` does not: then a smoke run.
    let full = std::env::args().any(|a| a == "--bench");
    let (episode_count, max_steps, repeats) = if full { (3, 500, REPEATS) } else { (1, 20, 1) };
    let world_config = WorldConfig {
        max_steps,
        ..WorldConfig::default()
    };
    let episodes = generate_episodes(
        episode_count,
        EPISODE_SEED,
        &EpisodeGeneratorConfig::default(),
    )?;
    println!(
        "agent step benchmark: {}x{} sensor, built-in backends, {} episodes (seed {EPISODE_SEED}), \
         at most {max_steps} steps each, each step timed as the minimum over {repeats} runs",
        world_config.camera.width_px,
        world_config.camera.height_px,
        episodes.len()
    );
    for variant in ["sain-d", "fbe"] {
        let wall = Instant::now();
        let mut timings = Vec::new();
        let mut first_run = Vec::new();
        for episode in &episodes {
            let (best, first) = run_repeated(episode, variant, &world_config, repeats)?;
            timings.extend(best);
            first_run.extend(first);
        }
        // Check once that something was measured.
        anyhow::ensure!(!timings.is_empty(), "{variant}: no agent step ran");
        anyhow::ensure!(
            timings
                .iter()
                .all(|t| t.step_ms.is_finite() && t.model_ms.is_finite() && t.model_ms >= 0.0),
            "{variant}: non-finite or negative step timings"
        );
        anyhow::ensure!(
            timings.iter().any(|t| t.kind != StepKind::NoFrame),
            "{variant}: no step integrated a frame"
        );
        report(variant, episodes.len(), &timings);
        if let Some(s) = summarize(first_run) {
            println!(
                "  first run alone (no minimum over runs): median {:.3} ms, p90 {:.3} ms, p99 {:.3} ms, \
                 max {:.3} ms",
                s.median_ms, s.p90_ms, s.p99_ms, s.max_ms
            );
        }
        println!("  (episodes run in {:.1} s)", wall.elapsed().as_secs_f64());
    }
    Ok(())
}
