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
    rgb: RgbImage,
    object: ObjectId,
}

impl Shot {
    /// The frame as the agent passes it: its colour image and id.
    fn frame(&self) -> FrameRef<'_> {
        FrameRef::new(&self.rgb, self.frame_id)
    }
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
                        rgb: frame.rgb.clone(),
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
        measure_frame(&shot.backend, shot.frame(), category, &mut stats).unwrap();
        // The same object described from its exact mask, among the well-seen ones.
        if view.evidence >= 0.9 {
            let mask = exact_mask(frame, &view.box_px, 0.1);
            let region = MarkedRegion {
                box_px: view.box_px,
                mask,
            };
            let p = shot
                .backend
                .perceive_region(shot.frame(), &region, category.name())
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
    // Stated bound: under 40 % exact copies even at full evidence. (Copies are now rarer
    // still: a material the renderer does not show is never stated plainly.)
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
        let fref = shot.frame();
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
        let fref = shot.frame();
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

/// The frame's image with the pixels of `object` recoloured by rotating their channels
/// (red becomes green, ...): the same shading, another colour.
fn repainted(rgb: &RgbImage, frame: &AnalysedFrame, object: ObjectId) -> RgbImage {
    let mut out = rgb.clone();
    let ids = &frame.truth.instance_ids;
    let w = ids.width_px();
    for v in 0..ids.height_px() {
        for u in 0..w {
            if ids.get(u, v) == Some(object.0) {
                let i = ((v * w + u) * 3) as usize;
                if let Some(px) = out.as_raw_mut().get_mut(i..i + 3) {
                    px.rotate_left(1);
                }
            }
        }
    }
    out
}

/// The colour words of a description, read by the language backend.
fn stated_colours(language: &BuiltinLanguage, text: &str, category: Category) -> Vec<String> {
    use sain_models::{AnswerToFactsRequest, Language};
    language
        .answer_to_facts(&AnswerToFactsRequest {
            answer: text.to_string(),
            question: None,
            category: Some(category.name().to_string()),
        })
        .map(|f| f.values(Attribute::Colour).map(str::to_string).collect())
        .unwrap_or_default()
}

#[test]
fn colour_follows_the_pixels_not_the_annotation() {
    use sain_models::builtin::colour_terms::lab_of;
    use sain_models::DescribeRequest;
    use sain_types::LabColour;
    let language = BuiltinLanguage::new();
    let (mut compared, mut follows, mut changed) = (0usize, 0usize, 0usize);
    for_each_shot(|shot, frame, house| {
        let Some(view) = frame.view(shot.object) else {
            return;
        };
        if view.evidence < 0.8 {
            return;
        }
        let a = &house.object(shot.object).unwrap().annotation;
        let paint = LabColour::from_srgb8(a.paint_rgb());
        let [r, g, b] = a.paint_rgb();
        let rotated = LabColour::from_srgb8([g, b, r]);
        if paint.delta_e_2000(rotated) < 25.0 {
            return; // greys: a channel rotation does not change them enough
        }
        let region = MarkedRegion {
            box_px: view.box_px,
            mask: exact_mask(frame, &view.box_px, 0.1),
        };
        let describe = |rgb: &RgbImage| {
            let text = shot
                .backend
                .describe_candidate(
                    FrameRef::new(rgb, shot.frame_id),
                    &DescribeRequest {
                        region: region.clone(),
                        category: view.category.name().into(),
                    },
                )
                .unwrap()
                .text;
            stated_colours(&language, &text, view.category)
                .first()
                .and_then(|c| lab_of(c))
        };
        let painted = repainted(&shot.rgb, frame, shot.object);
        let (Some(before), Some(after)) = (describe(&shot.rgb), describe(&painted)) else {
            return;
        };
        compared += 1;
        // The description of the repainted frame is nearer the repainted colour than the
        // annotated one.
        follows += usize::from(after.delta_e_2000(rotated) < after.delta_e_2000(paint));
        changed += usize::from(before.delta_e_2000(after) > 10.0);
    });
    eprintln!("repainted: {follows} of {compared} follow the pixels, {changed} changed");
    assert!(compared >= 15, "{compared}");
    assert!(
        follows as f64 > 0.8 * compared as f64,
        "{follows} of {compared}"
    );
    assert!(
        changed as f64 > 0.8 * compared as f64,
        "{changed} of {compared}"
    );
}

#[test]
fn a_room_is_named_from_what_is_in_view_even_against_its_label() {
    use sain_models::{DescribeRequest, Vlm};
    use sain_sim::builder::fixtures::{annotation, box_solid, empty_room};
    use sain_sim::{Colour, Rect, RoomId, RoomType};
    // A room labelled "bedroom" furnished as a kitchen: fridge, oven and sink, no bed.
    let mut b = empty_room(6.0, 4.0);
    for (category, x) in [
        (Category::Refrigerator, 1.0),
        (Category::Oven, 2.5),
        (Category::Sink, 4.0),
    ] {
        b.add_object(
            RoomId(0),
            vec![box_solid(
                Rect::from_centre_size(DVec2::new(x, 3.4), DVec2::new(0.8, 0.6)),
                0.0,
                1.2,
                Colour::White,
            )],
            annotation(category, RoomType::Bedroom, Colour::White),
        );
    }
    let mut house = b.build();
    for room in &mut house.rooms {
        room.room_type = RoomType::Bedroom;
    }
    let house = Arc::new(house);
    let backend =
        SimPerception::new(house.clone(), camera(), SimPerceptionConfig::default()).unwrap();
    let renderer = Renderer::new(&house, camera()).unwrap();
    let language = BuiltinLanguage::new();
    let (mut kitchen, mut bedroom, mut described) = (0usize, 0usize, 0usize);
    for k in 0..24u64 {
        let pose = Pose2::new(
            DVec2::new(1.5 + 0.12 * k as f64, 1.0),
            std::f64::consts::FRAC_PI_2,
        );
        let frame = renderer.render(pose);
        backend.publish(FrameTruth::new(k + 1, &frame, pose));
        let analysed = backend.frame(k + 1).unwrap();
        for view in &analysed.views {
            let region = MarkedRegion {
                box_px: view.box_px,
                mask: exact_mask(&analysed, &view.box_px, 0.1),
            };
            let text = backend
                .describe_candidate(
                    FrameRef::new(&frame.rgb, k + 1),
                    &DescribeRequest {
                        region,
                        category: view.category.name().into(),
                    },
                )
                .unwrap()
                .text;
            let facts = {
                use sain_models::{AnswerToFactsRequest, Language};
                language
                    .answer_to_facts(&AnswerToFactsRequest {
                        answer: text,
                        question: None,
                        category: Some(view.category.name().into()),
                    })
                    .unwrap()
            };
            described += 1;
            kitchen += usize::from(facts.values(Attribute::Room).any(|r| r == "kitchen"));
            bedroom += usize::from(facts.values(Attribute::Room).any(|r| r == "bedroom"));
        }
    }
    eprintln!("counter-cue room: kitchen {kitchen}, bedroom {bedroom} of {described}");
    assert!(described >= 30, "{described}");
    assert!(
        kitchen > 3 * bedroom.max(1),
        "kitchen {kitchen}, bedroom {bedroom}"
    );
}
