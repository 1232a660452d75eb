//! Checks that the built-in perception keeps honest on a fixed, seeded set of frames from
//! generated houses: descriptions are not copies of the annotation, rooms are guessed (not
//! read), masks are imperfect, the direct judge is not the similarity verifier, and the yes/no
//! check leans to "yes" on look-alikes.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::sync::Arc;

use glam::DVec2;
use sain_models::verification::{judge_directly, verify_candidate, VerificationConfig};
use sain_models::{
    Attribute, BuiltinLanguage, Fact, FrameRef, MarkedRegion, RegionVerificationRequest,
    TargetFacts, VerifyAnswer, Vlm,
};
use sain_perception_sim::frame_truth::AnalysedFrame;
use sain_perception_sim::segment::{exact_mask, segment};
use sain_perception_sim::stats::{measure_frame, PerceptionStats};
use sain_perception_sim::{FrameTruth, SimPerception, SimPerceptionConfig};
use sain_sim::generator::{generate_house, GeneratorConfig};
use sain_sim::render::Renderer;
use sain_sim::{Category, House, ObjectId};
use sain_types::{CameraConfig, Pose2, RgbImage};

fn camera() -> CameraConfig {
    CameraConfig {
        width_px: 320,
        height_px: 240,
        ..CameraConfig::default()
    }
}

/// One fixture frame: the backend it is published to, its id and the object it looks at.
struct Shot {
    backend: Arc<SimPerception>,
    frame_id: u64,
    object: ObjectId,
}

/// Frames looking at objects of a few seeded houses from 1.5 m or 3 m, from inside the
/// object's room, kept when the object shows at least 300 pixels. Runs `f` on every such
/// frame while it is still published (each backend keeps only
/// its last frames, so frames are measured as they are made).
fn for_each_shot(mut f: impl FnMut(&Shot, &AnalysedFrame, &House)) -> usize {
    let mut frame_id = 0u64;
    let mut count = 0;
    for seed in [11u64, 12, 13] {
        let Ok(house) = generate_house(seed, &GeneratorConfig::default()) else {
            continue;
        };
        let house = Arc::new(house);
        let backend = Arc::new(
            SimPerception::new(house.clone(), camera(), SimPerceptionConfig::default()).unwrap(),
        );
        let renderer = Renderer::new(&house, camera()).unwrap();
        for object in house.objects.iter().take(24) {
            let centre = object.centre_m().truncate();
            'pose: for range_m in [1.5, 3.0] {
                for k in 0..8 {
                    let dir = DVec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_4);
                    let p = centre + dir * range_m;
                    if house.room_at(p).map(|r| r.id) != Some(object.room) {
                        continue;
                    }
                    let pose = Pose2::new(p, (-dir).to_angle());
                    let frame = renderer.render(pose);
                    if frame.instance_ids.count_of(object.id) < 300 {
                        continue;
                    }
                    frame_id += 1;
                    backend.publish(FrameTruth::new(frame_id, &frame, pose));
                    let shot = Shot {
                        backend: backend.clone(),
                        frame_id,
                        object: object.id,
                    };
                    let analysed = backend.frame(frame_id).unwrap();
                    f(&shot, &analysed, &house);
                    count += 1;
                    break 'pose;
                }
            }
        }
    }
    count
}

fn image() -> RgbImage {
    RgbImage::new(camera().width_px, camera().height_px)
}

#[test]
fn fixture_is_deterministic_and_large_enough() {
    let ids = || {
        let mut out: Vec<(u64, ObjectId, usize)> = Vec::new();
        for_each_shot(|shot, frame, _| {
            let px = frame.view(shot.object).map_or(0, |v| v.visible_px);
            out.push((shot.frame_id, shot.object, px));
        });
        out
    };
    let (a, b) = (ids(), ids());
    assert_eq!(a, b);
    assert!(a.len() >= 30, "only {} fixture frames", a.len());
}

#[test]
fn descriptions_rarely_copy_every_attribute_and_rooms_are_guessed() {
    let mut stats = PerceptionStats::default();
    let mut full_evidence = PerceptionStats::default();
    for_each_shot(|shot, frame, house| {
        let Some(view) = frame.view(shot.object) else {
            return;
        };
        let category = view.category;
        measure_frame(&shot.backend, shot.frame_id, category, &mut stats).unwrap();
        // The same object described from its exact mask, among the well-seen ones.
        if view.evidence >= 0.9 {
            let mask = exact_mask(frame, &view.box_px, 0.1);
            let region = MarkedRegion {
                box_px: view.box_px,
                mask,
            };
            let p = shot
                .backend
                .perceive_region(shot.frame_id, &region, category.name())
                .unwrap()
                .unwrap();
            let object = house.object(shot.object).unwrap();
            let room = house.room(object.room).map(|r| r.room_type);
            full_evidence.record_description(view.distance_m, &p, &object.annotation, room);
        }
    });
    let all = stats.total();
    let full = full_evidence.total();
    assert!(all.descriptions >= 20, "{all:?}");
    assert!(full.descriptions >= 15, "{full:?}");
    // Stated bound: under 40 % exact copies even at full evidence, and some do occur.
    let share = full.exact_copy_share().unwrap();
    eprintln!(
        "exact copies: full evidence {share:.3} of {}, all {:.3}; room accuracy {:.3}; attribute accuracy {:.3}",
        full.descriptions,
        all.exact_copy_share().unwrap_or(0.0),
        all.room_accuracy().unwrap_or(0.0),
        all.attribute_accuracy().unwrap_or(0.0)
    );
    assert!(share < 0.4, "exact-copy share at full evidence {share:.3}");
    assert!(all.exact_copy_share().unwrap() < 0.4);
    assert!(all.exact_copies > 0, "{all:?}");
    // Rooms are inferred from the view: right more often than chance (1 of 9 room types),
    // wrong often enough to matter.
    let room = all.room_accuracy().unwrap();
    assert!(
        room > 0.25 && room < 0.95,
        "room accuracy {room:.3} ({all:?})"
    );
    let attrs = all.attribute_accuracy().unwrap();
    assert!(attrs > 0.6 && attrs < 0.97, "attribute accuracy {attrs:.3}");
}

#[test]
fn masks_are_imperfect_but_reasonable() {
    let cfg = SimPerceptionConfig::default();
    let mut ious = Vec::new();
    for_each_shot(|shot, frame, _| {
        let Some(view) = frame.view(shot.object) else {
            return;
        };
        let exact = exact_mask(frame, &view.box_px, 0.1);
        let noisy = segment(frame, &cfg, &view.box_px);
        ious.push(f64::from(noisy.iou(&exact)));
    });
    ious.sort_by(f64::total_cmp);
    let n = ious.len();
    assert!(n >= 30);
    let median = ious[n / 2];
    eprintln!(
        "mask IoU of {n}: median {median:.3}, 10th percentile {:.3}",
        ious[n / 10]
    );
    let perfect = ious.iter().filter(|i| **i >= 0.999).count();
    assert!(perfect * 2 < n, "{perfect} of {n} masks are exact");
    assert!(median > 0.6 && median < 0.97, "median IoU {median:.3}");
    assert!(
        ious[n / 10] > 0.3,
        "10th percentile IoU {:.3}",
        ious[n / 10]
    );
}

/// The facts a user could give: the target's category and colour and material, or those
/// of a same-category object with a different colour.
fn facts_for(category: Category, colour: &str, material: &str) -> TargetFacts {
    TargetFacts::for_category(category.name())
        .with(Fact::new(Attribute::Colour, colour))
        .with(Fact::new(Attribute::Material, material))
}

#[test]
fn direct_judge_and_similarity_verifier_disagree() {
    let language = BuiltinLanguage::new();
    let cfg = VerificationConfig::default();
    let img = image();
    let (mut compared, mut disagree) = (0usize, 0usize);
    for_each_shot(|shot, frame, house| {
        let Some(view) = frame.view(shot.object) else {
            return;
        };
        let object = house.object(shot.object).unwrap();
        let a = &object.annotation;
        let mask = segment(frame, shot.backend.config(), &view.box_px);
        let region = MarkedRegion {
            box_px: view.box_px,
            mask,
        };
        let fref = FrameRef::new(&img, shot.frame_id);
        let wrong_colour = sain_sim::Colour::ALL
            .iter()
            .find(|c| **c != a.colour)
            .map_or("red", |c| c.name());
        for facts in [
            facts_for(a.category, a.colour.name(), a.material.name()),
            facts_for(a.category, wrong_colour, a.material.name()),
        ] {
            let similarity = verify_candidate(
                shot.backend.as_ref(),
                &language,
                fref,
                &region,
                a.category.name(),
                &facts,
                &cfg,
            )
            .unwrap();
            let (direct, _) = judge_directly(shot.backend.as_ref(), fref, &region, &facts).unwrap();
            compared += 1;
            disagree += usize::from(similarity.label != direct);
        }
    });
    assert!(compared >= 60);
    let share = disagree as f64 / compared as f64;
    eprintln!("judges disagree on {disagree} of {compared}");
    assert!(
        share > 0.1,
        "the judges disagree on only {share:.3} of {compared}"
    );
}

#[test]
fn yes_bias_on_look_alikes() {
    let cfg = SimPerceptionConfig::default();
    let img = image();
    let (mut look_alike_yes, mut look_alike_n) = (0usize, 0usize);
    let (mut unrelated_yes, mut unrelated_n) = (0usize, 0usize);
    for_each_shot(|shot, frame, _| {
        let Some(view) = frame.view(shot.object) else {
            return;
        };
        let mask = exact_mask(frame, &view.box_px, 0.1);
        let region = MarkedRegion {
            box_px: view.box_px,
            mask,
        };
        let fref = FrameRef::new(&img, shot.frame_id);
        let ask = |target: Category| {
            shot.backend
                .verify_region(
                    fref,
                    &RegionVerificationRequest {
                        region: region.clone(),
                        target: target.name().into(),
                    },
                )
                .unwrap()
                .answer
                == VerifyAnswer::Yes
        };
        for other in Category::ALL
            .iter()
            .copied()
            .filter(|c| *c != view.category)
        {
            if cfg.look_alike_rate(view.category, other) > 0.0 {
                look_alike_n += 1;
                look_alike_yes += usize::from(ask(other));
            } else if matches!(other, Category::Toilet | Category::Bed | Category::Oven) {
                unrelated_n += 1;
                unrelated_yes += usize::from(ask(other));
            }
        }
    });
    assert!(look_alike_n >= 20 && unrelated_n >= 20);
    let la = look_alike_yes as f64 / look_alike_n as f64;
    let un = unrelated_yes as f64 / unrelated_n as f64;
    eprintln!("yes rate: look-alike {la:.3} of {look_alike_n}, unrelated {un:.3} of {unrelated_n}");
    assert!(la > 0.15, "look-alike yes rate {la:.3}");
    assert!(la > un + 0.1, "look-alike {la:.3} vs unrelated {un:.3}");
}
