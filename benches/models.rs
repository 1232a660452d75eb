//! Model operations of the built-in backends: the text-only language backend (answer to facts,
//! the verification text pipeline, route matching), the entropy gate, and the built-in
//! perception on a 640x480 frame (publishing a frame's truth, detect + segment + verify +
//! describe of one candidate). Every benchmark checks its result once before timing.
//!
//! Run: `CARGO_TARGET_DIR=target cargo bench --bench models`

use std::sync::Arc;

use divan::black_box;
use glam::DVec2;
use sain_models::verification::verify_description;
use sain_models::*;
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::builder::fixtures::{annotation, box_solid, empty_room};
use sain_sim::render::Renderer;
use sain_sim::{Category, Colour, House, Rect, RoomId, RoomType};
use sain_types::{CameraConfig, Pose2, RgbImage};

fn main() {
    divan::main();
}

const ANSWER: &str =
    "The washing machine is a white-gray, rectangular, front-loading unit in the storage room.";

fn target_facts(lang: &BuiltinLanguage) -> TargetFacts {
    lang.answer_to_facts(&AnswerToFactsRequest {
        answer: ANSWER.into(),
        question: None,
        category: Some("washing machine".into()),
    })
    .unwrap()
}

#[divan::bench]
fn language_answer_to_facts(bencher: divan::Bencher) {
    let lang = BuiltinLanguage::new();
    assert_eq!(target_facts(&lang).values(Attribute::Colour).count(), 1);
    let request = AnswerToFactsRequest {
        answer: ANSWER.into(),
        question: None,
        category: Some("washing machine".into()),
    };
    bencher.bench_local(|| lang.answer_to_facts(black_box(&request)));
}

#[divan::bench]
fn language_verify_description(bencher: divan::Bencher) {
    let lang = BuiltinLanguage::new();
    let facts = target_facts(&lang);
    let description = "A large white washing machine. It is rectangular. Its colour is possibly grey. It stands against the wall. It is in the storage room. It is next to the shelf.";
    let config = VerificationConfig::default();
    let out = verify_description(&lang, description, &facts, &config).unwrap();
    assert_eq!(out.label, CandidateLabel::Confirmed);
    bencher.bench_local(|| verify_description(&lang, black_box(description), &facts, &config));
}

#[divan::bench]
fn language_match_route_8_paths(bencher: divan::Bencher) {
    let lang = BuiltinLanguage::new();
    let paths: Vec<PathDescription> = (0..8)
        .map(|k| {
            let turn_deg = -135.0 + 45.0 * k as f64;
            PathDescription {
                id: k,
                text: format!(
                    "turn {turn_deg:.0} degrees, then {:.1} m",
                    2.0 + k as f64 * 0.5
                ),
                cues: Some(PathCues {
                    initial_turn_rad: turn_deg.to_radians(),
                    length_m: 2.0 + k as f64 * 0.5,
                    turns_rad: vec![],
                    rooms: vec![
                        "hallway".into(),
                        if k == 5 { "kitchen" } else { "bedroom" }.into(),
                    ],
                }),
            }
        })
        .collect();
    let request = RouteMatchRequest {
        answer:
            "1. Turn left about ninety degrees. 2. Walk around four meters and enter the kitchen."
                .into(),
        paths,
        current_room: Some("hallway".into()),
        target: Some("refrigerator".into()),
    };
    assert_eq!(lang.match_route(&request).unwrap().path_id, 5);
    bencher.bench_local(|| lang.match_route(black_box(&request)));
}

#[divan::bench]
fn entropy_gate(bencher: divan::Bencher) {
    let v = RegionVerification {
        answer: VerifyAnswer::Yes,
        logprobs: AnswerLogprobs::new(-0.05, -3.5, -4.0),
    };
    let config = GateConfig::default();
    assert!(gate(&v, &config).is_ok_and(|d| d.accepted));
    bencher.bench_local(|| gate(black_box(&v), &config));
}

/// A 8 m x 5 m kitchen with four chairs and a stool, seen from (1, 2.5) facing +x.
fn perception_scene() -> (Arc<House>, CameraConfig, FrameTruth, RgbImage) {
    let mut b = empty_room(8.0, 5.0);
    for (k, (x, y, category, colour)) in [
        (3.0, 1.5, Category::Chair, Colour::Red),
        (3.0, 3.5, Category::Chair, Colour::Blue),
        (5.0, 2.5, Category::Stool, Colour::Black),
        (6.5, 1.0, Category::Chair, Colour::White),
        (6.5, 4.0, Category::Chair, Colour::Green),
    ]
    .into_iter()
    .enumerate()
    {
        let _ = k;
        b.add_object(
            RoomId(0),
            vec![box_solid(
                Rect::from_centre_size(DVec2::new(x, y), DVec2::new(0.5, 0.5)),
                0.0,
                0.9,
                colour,
            )],
            annotation(category, RoomType::Kitchen, colour),
        );
    }
    let house = Arc::new(b.build());
    let camera = CameraConfig::default();
    let pose = Pose2::new(DVec2::new(1.0, 2.5), 0.0);
    let frame = Renderer::new(&house, camera).unwrap().render(pose);
    (house, camera, FrameTruth::new(1, &frame, pose), frame.rgb)
}

#[divan::bench]
fn perception_sim_publish_640x480(bencher: divan::Bencher) {
    let (house, camera, truth, _) = perception_scene();
    let backend = SimPerception::new(house, camera, SimPerceptionConfig::default()).unwrap();
    backend.publish(truth.clone());
    assert!(backend.frame(1).unwrap().views.len() >= 3);
    bencher.bench_local(|| backend.publish(black_box(truth.clone())));
}

#[divan::bench]
fn perception_sim_candidate_pipeline(bencher: divan::Bencher) {
    let (house, camera, truth, image) = perception_scene();
    let backend = SimPerception::new(house, camera, SimPerceptionConfig::default()).unwrap();
    backend.publish(truth);
    let frame = FrameRef::new(&image, 1);
    let run = || {
        let det = backend
            .detect(frame, &DetectionRequest::phrase("chair"))
            .unwrap();
        let mut described = 0;
        for d in det.detections.iter().take(1) {
            let mask = backend
                .segment(frame, &SegmentationRequest { box_px: d.box_px })
                .unwrap()
                .mask;
            let region = MarkedRegion {
                box_px: d.box_px,
                mask,
            };
            let v = backend
                .verify_region(
                    frame,
                    &RegionVerificationRequest {
                        region: region.clone(),
                        target: "chair".into(),
                    },
                )
                .unwrap();
            let text = backend
                .describe_candidate(
                    frame,
                    &DescribeRequest {
                        region,
                        category: "chair".into(),
                    },
                )
                .unwrap()
                .text;
            described += usize::from(!text.is_empty()) + usize::from(v.logprobs.yes <= 0.0);
        }
        described
    };
    assert_eq!(run(), 2);
    bencher.bench_local(run);
}

/// What reading colour from pixels adds to one candidate description: the dominant colour of
/// the red chair's mask (about 9,000 pixels at 640x480, subsampled) and its name.
#[divan::bench]
fn perception_sim_colour_from_pixels(bencher: divan::Bencher) {
    use sain_perception_sim::colour::{name_of, read_region_colour};
    let (_, _, truth, image) = perception_scene();
    let ids = &truth.instance_ids;
    let mut mask = BinaryMask::new(ids.width_px(), ids.height_px());
    let (mut u0, mut v0, mut u1, mut v1) = (u32::MAX, u32::MAX, 0, 0);
    for v in 0..ids.height_px() {
        for u in 0..ids.width_px() {
            if ids.get(u, v) == Some(1) {
                mask.set(u, v, true);
                (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u + 1), v1.max(v + 1));
            }
        }
    }
    let bounds = PixelBox::new(u0 as f32, v0 as f32, u1 as f32, v1 as f32);
    let read = || read_region_colour(&image, &mask, &bounds, 1.35).map(|r| name_of(r.lab));
    let name = read().unwrap();
    assert!(name.contains("red"), "{name}");
    bencher.bench_local(|| black_box(read()));
}
