//! Benchmark of the robot node's own work per step (`sain robot`), models and the agent
//! excluded (the agent's step has its own benchmark, `agent_step`):
//!
//! - **decode**: one 640x480 colour image (`rgb8`) and its aligned depth (`16UC1`, and
//!   `32FC1`) from their CDR payloads to the agent's `RgbImage` and `DepthImage`. Target
//!   (issue 22): within 1 ms.
//! - **node step**: sensor messages in to the velocity command out: the four payloads of a
//!   frame (colour, depth, camera info, odometry) decoded, time-synchronised, turned into the
//!   agent's observation (intrinsics, the mount, the odometry frame), then a move started and
//!   its first command computed, passed through the safety gate and encoded. Target: p99
//!   within 5 ms.
//!
//! Frames: the tour of `sain frames` over episode 0 of `generate_episodes(2, 2026, default)`
//! (640x480), rendered once beforehand. Each sample is timed on its own; the statistics are
//! over every sample of every repeat.
//!
//! Run: `cargo bench --bench robot_node`. Under `cargo test --benches` it runs a few samples
//! only, as a smoke test.

use std::time::Instant;

use sain_eval::tools::frames_tour::tour_action;
use sain_robot::config::RobotConfig;
use sain_robot::motion::{Move, MoveCommand, MoveKind};
use sain_robot::msg::{CameraInfo, Header, Image, Odometry, RosMessage, Time, Twist};
use sain_robot::observe::ObservationBuilder;
use sain_robot::safety::{Freshness, SafetyGate};
use sain_robot::sensors::{
    camera_info_from_intrinsics, depth_from_image, odometry_from_pose, pose_from_odometry,
    rgb_from_image,
};
use sain_robot::sim_robot::{frame_messages, SimRobotSettings};
use sain_robot::sync::FrameSync;
use sain_sim::episode::generate::{generate_episodes, EpisodeGeneratorConfig};
use sain_sim::world::{EpisodeWorld, WorldConfig};

/// One frame's payloads.
struct Payloads {
    rgb: Vec<u8>,
    depth_mm: Vec<u8>,
    depth_m: Vec<u8>,
    info: Vec<u8>,
    odometry: Vec<u8>,
    stamp_ns: u64,
}

fn frames(count: usize) -> Vec<Payloads> {
    let world_config = WorldConfig::default();
    let episodes =
        generate_episodes(2, 2026, &EpisodeGeneratorConfig::default()).unwrap_or_default();
    let Some(episode) = episodes.first() else {
        return Vec::new();
    };
    let Ok(mut world) = EpisodeWorld::new(episode, &world_config) else {
        return Vec::new();
    };
    let mut observation = world.reset();
    let mut out = Vec::new();
    for k in 0..count {
        let stamp_ns = 1_700_000_000_000_000_000 + k as u64 * 100_000_000;
        let stamp = Time::from_ns(stamp_ns);
        let mm = SimRobotSettings {
            depth_encoding: "16UC1",
            ..SimRobotSettings::default()
        };
        let (rgb, depth_mm) = frame_messages(&observation.rgb, &observation.depth_m, stamp, &mm);
        let (_, depth_m) = frame_messages(
            &observation.rgb,
            &observation.depth_m,
            stamp,
            &SimRobotSettings::default(),
        );
        let mut info = camera_info_from_intrinsics(&observation.intrinsics);
        info.header = Header::new(stamp, "camera_color_optical_frame");
        let odometry = odometry_from_pose(observation.odom_pose, stamp);
        out.push(Payloads {
            rgb: rgb.encode(),
            depth_mm: depth_mm.encode(),
            depth_m: depth_m.encode(),
            info: info.encode(),
            odometry: odometry.encode(),
            stamp_ns,
        });
        let Some(action) = tour_action(&world, k) else {
            break;
        };
        match world.step(&action) {
            Ok(step) => observation = step.observation,
            Err(_) => break,
        }
    }
    out
}

/// Median, p99 and max of a sample, milliseconds (nearest rank).
fn summary(name: &str, mut ms: Vec<f64>) {
    if ms.is_empty() {
        println!("{name}: no samples");
        return;
    }
    ms.sort_by(f64::total_cmp);
    let rank = |q: f64| ms[((q * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
    println!(
        "{name:<34} {:>6} samples  median {:.3} ms  p99 {:.3} ms  max {:.3} ms",
        ms.len(),
        rank(0.5),
        rank(0.99),
        ms[ms.len() - 1]
    );
}

fn main() {
    let smoke = !std::env::args().any(|a| a == "--bench");
    let (count, repeats) = if smoke { (4, 1) } else { (120, 5) };
    let payloads = frames(count);
    let config = RobotConfig::default();
    let topics = &config.topics;

    for (name, depth_of) in [
        (
            "decode rgb8 + 16UC1 (640x480)",
            (|p: &Payloads| &p.depth_mm) as fn(&Payloads) -> &Vec<u8>,
        ),
        ("decode rgb8 + 32FC1 (640x480)", |p: &Payloads| &p.depth_m),
    ] {
        let mut ms = Vec::new();
        for _ in 0..repeats {
            for p in &payloads {
                let t0 = Instant::now();
                let rgb = Image::decode(&p.rgb).map(|i| rgb_from_image(&topics.rgb, &i));
                let depth = Image::decode(depth_of(p))
                    .map(|i| depth_from_image(&topics.depth, &i, 0.1, 10.0));
                let elapsed = t0.elapsed().as_secs_f64() * 1e3;
                assert!(
                    matches!(rgb, Ok(Ok(_))) && matches!(depth, Ok(Ok(_))),
                    "decoding failed"
                );
                ms.push(elapsed);
            }
        }
        summary(name, ms);
    }

    let gate = SafetyGate::new(&config.sync, &config.motion);
    let mut ms = Vec::new();
    for _ in 0..repeats {
        let mut sync = FrameSync::new(config.sync.slop_s, config.sync.odometry_slop_s);
        let mut builder = ObservationBuilder::new(topics, &config.camera);
        for (k, p) in payloads.iter().enumerate() {
            let now_s = p.stamp_ns as f64 * 1e-9;
            let t0 = Instant::now();
            let odometry = Odometry::decode(&p.odometry).expect("odometry");
            let pose = pose_from_odometry(&topics.odometry, &odometry).expect("pose");
            sync.add_odometry(odometry.header.stamp, pose);
            sync.set_camera_info(CameraInfo::decode(&p.info).expect("camera info"));
            sync.add_rgb(Image::decode(&p.rgb).expect("rgb"), now_s);
            sync.add_depth(Image::decode(&p.depth_mm).expect("depth"), now_s);
            let frame = sync.take_frame(0.0).expect("a synchronised frame");
            let observation = builder
                .observe(&frame, k as u32, None)
                .expect("observation");
            let m = Move::new(MoveKind::Forward, frame.base_pose, now_s, &config.motion);
            let desired = match m.command(frame.base_pose, now_s, &config.motion) {
                MoveCommand::Drive(t) => t,
                _ => Twist::default(),
            };
            let fresh = Freshness {
                now_s,
                odometry_s: Some(now_s),
                rgb_s: Some(now_s),
                depth_s: Some(now_s),
                emergency_stop: false,
            };
            let (sent, _) = gate.filter(&desired, &fresh);
            let bytes = sent.encode();
            let elapsed = t0.elapsed().as_secs_f64() * 1e3;
            assert!(!bytes.is_empty() && observation.rgb.width_px() == 640);
            ms.push(elapsed);
        }
    }
    summary("node step (messages in, command out)", ms);
}
