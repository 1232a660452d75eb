//! The backend's own commonsense of which objects make which room, and room recognition
//! from the objects a frame shows.
//!
//! The typicality table is this crate's own, written from everyday experience of homes; it
//! is not the world generator's furnishing table (which the backend never reads), so the two
//! disagree in places, as a real VLM's priors and a real house do.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sain_sim::{Category, RoomType};

use crate::config::SceneConfig;
use crate::frame_truth::{AnalysedFrame, ObjectView};
use crate::seeding::gaussian;

/// Typicality below which an object argues against a room (it is still possible there).
const UNUSUAL: f64 = 0.08;

/// How typical seeing `category` is in a `room`, in `(0, 1]`: 1 for the objects that define
/// the room (a bed in a bedroom), about 0.5 for common ones, small for unusual ones.
pub fn typicality(category: Category, room: RoomType) -> f64 {
    use Category as C;
    use RoomType as R;
    let t = match (room, category) {
        (R::Bedroom, C::Bed | C::Wardrobe | C::Nightstand) => 1.0,
        (R::Bedroom, C::Dresser) => 0.8,
        (R::Bedroom, C::Lamp | C::Mirror | C::Picture) => 0.5,
        (R::Bedroom, C::Chair | C::Desk | C::Armchair | C::Plant | C::Tv) => 0.3,
        (R::Bedroom, C::Bookshelf | C::Cabinet | C::Stool) => 0.2,
        (R::LivingRoom, C::Sofa | C::CoffeeTable | C::Tv) => 1.0,
        (R::LivingRoom, C::Armchair) => 0.8,
        (R::LivingRoom, C::Bookshelf | C::Lamp | C::Plant | C::Picture) => 0.6,
        (R::LivingRoom, C::Cabinet | C::Chair | C::Table) => 0.3,
        (R::LivingRoom, C::Mirror | C::Stool | C::Desk | C::Dresser) => 0.15,
        (R::DiningRoom, C::Table | C::Chair) => 1.0,
        (R::DiningRoom, C::Cabinet) => 0.5,
        (R::DiningRoom, C::Picture | C::Plant | C::Lamp) => 0.4,
        (R::DiningRoom, C::Stool | C::Mirror | C::Bookshelf | C::Armchair) => 0.15,
        (R::Kitchen, C::Refrigerator | C::Oven) => 1.0,
        (R::Kitchen, C::Sink | C::Cabinet) => 0.8,
        (R::Kitchen, C::Stool | C::Table | C::Chair) => 0.45,
        (R::Kitchen, C::Plant | C::WashingMachine) => 0.2,
        (R::Bathroom, C::Toilet | C::Bathtub) => 1.0,
        (R::Bathroom, C::Sink | C::Mirror) => 0.8,
        (R::Bathroom, C::Cabinet) => 0.4,
        (R::Bathroom, C::WashingMachine | C::Plant | C::Stool) => 0.15,
        (R::Office, C::Desk) => 1.0,
        (R::Office, C::Chair | C::Bookshelf) => 0.7,
        (R::Office, C::Cabinet | C::Lamp) => 0.5,
        (R::Office, C::Plant | C::Picture | C::Armchair) => 0.3,
        (R::Office, C::Tv | C::Sofa) => 0.12,
        (R::Hallway, C::Picture | C::Mirror) => 0.6,
        (R::Hallway, C::Cabinet | C::Plant | C::Lamp) => 0.4,
        (R::Hallway, C::Stool | C::Chair | C::Wardrobe) => 0.15,
        (R::Laundry, C::WashingMachine) => 1.0,
        (R::Laundry, C::Sink | C::Cabinet) => 0.5,
        (R::Laundry, C::Stool) => 0.15,
        (R::Storage, C::Cabinet | C::Bookshelf) => 0.5,
        (R::Storage, C::WashingMachine | C::Stool | C::Chair | C::Wardrobe) => 0.2,
        _ => 0.0,
    };
    // Nothing is impossible anywhere; the floor keeps one odd object from ruling a room out.
    if t > 0.0 {
        t
    } else {
        UNUSUAL * 0.5
    }
}

/// How often a view shows each room type before anything in it is recognised (share of
/// views, roughly by floor area in ordinary homes). Chosen.
pub fn base_rate(room: RoomType) -> f64 {
    match room {
        RoomType::LivingRoom => 0.2,
        RoomType::Bedroom => 0.2,
        RoomType::Kitchen => 0.12,
        RoomType::Hallway => 0.14,
        RoomType::DiningRoom => 0.1,
        RoomType::Bathroom => 0.08,
        RoomType::Office => 0.08,
        RoomType::Laundry => 0.04,
        RoomType::Storage => 0.04,
        #[allow(unreachable_patterns)]
        _ => 0.04,
    }
}

/// One visible object as room evidence: its category and weight (evidence, closeness).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cue {
    /// The category the model sees (its true category; the look-alike confusions of the
    /// detector are not repeated here).
    pub category: Category,
    /// Weight in `[0, 1]`.
    pub weight: f64,
}

/// The cues of a whole frame: every visible object with its evidence as weight.
pub fn frame_cues(frame: &AnalysedFrame) -> Vec<Cue> {
    frame
        .views
        .iter()
        .map(|v| Cue {
            category: v.category,
            weight: v.evidence,
        })
        .collect()
}

/// The cues around a candidate: itself at full weight and the other visible objects weighted
/// by their evidence and by closeness in depth (half weight at `half_weight_m`).
pub fn cues_around(frame: &AnalysedFrame, candidate: &ObjectView, half_weight_m: f64) -> Vec<Cue> {
    frame
        .views
        .iter()
        .map(|v| {
            let weight = if v.id == candidate.id {
                v.evidence.max(0.3)
            } else {
                let gap = (v.distance_m - candidate.distance_m).abs();
                v.evidence * half_weight_m / (half_weight_m + gap)
            };
            Cue {
                category: v.category,
                weight,
            }
        })
        .collect()
}

/// Median z-depth of the image's centre column, metres (0 when nothing is measured).
pub fn centre_depth_m(frame: &AnalysedFrame) -> f64 {
    let depth = &frame.truth.depth_m;
    let u = depth.width_px() / 2;
    let mut column: Vec<f32> = (0..depth.height_px())
        .filter_map(|v| depth.get_m(u, v))
        .filter(|d| d.is_finite())
        .collect();
    if column.is_empty() {
        return 0.0;
    }
    let mid = column.len() / 2;
    let (_, m, _) = column.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}

/// The room posterior over [`RoomType::ALL`] (same order) from cues and the view's centre
/// depth, with log-probability noise from `rng` (see [`SceneConfig`]).
pub fn room_posterior(
    cues: &[Cue],
    centre_depth_m: f64,
    config: &SceneConfig,
    rng: &mut ChaCha8Rng,
) -> Vec<f64> {
    let total_weight: f64 = cues.iter().map(|c| c.weight).sum();
    let logits: Vec<f64> = RoomType::ALL
        .iter()
        .map(|&room| {
            let mut z = base_rate(room).ln();
            for cue in cues {
                z += config.context_gain * cue.weight * typicality(cue.category, room).ln();
            }
            // A long, empty view down a corridor is the one cue that is not an object.
            if room == RoomType::Hallway && centre_depth_m >= config.open_view_m {
                let emptiness = (1.0 - total_weight).clamp(0.0, 1.0);
                z += config.open_view_weight * emptiness;
            }
            z + config.logit_noise_sd * gaussian(rng)
        })
        .collect();
    softmax(&logits)
}

/// A room drawn from a posterior sharpened by `sharpness` (1 samples it, more is greedier).
pub fn draw_room(posterior: &[f64], sharpness: f64, rng: &mut ChaCha8Rng) -> RoomType {
    let powered: Vec<f64> = posterior
        .iter()
        .map(|p| p.max(0.0).powf(sharpness))
        .collect();
    let total: f64 = powered.iter().sum();
    let mut x = rng.random::<f64>() * total;
    for (room, p) in RoomType::ALL.iter().zip(&powered) {
        if x < *p {
            return *room;
        }
        x -= p;
    }
    RoomType::ALL
        .iter()
        .zip(posterior)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(RoomType::LivingRoom, |(r, _)| *r)
}

/// Softmax of logits.
pub fn softmax(logits: &[f64]) -> Vec<f64> {
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let exp: Vec<f64> = logits.iter().map(|z| (z - max).exp()).collect();
    let sum: f64 = exp.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    exp.into_iter().map(|e| e / sum).collect()
}

/// How typical `category` is for the rooms of a posterior (expected typicality).
pub fn expected_typicality(posterior: &[f64], category: Category) -> f64 {
    RoomType::ALL
        .iter()
        .zip(posterior)
        .map(|(room, p)| p * typicality(category, *room))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding::{stream, Stream};

    fn best(posterior: &[f64]) -> RoomType {
        RoomType::ALL
            .iter()
            .zip(posterior)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(r, _)| *r)
            .unwrap()
    }

    #[test]
    fn defining_objects_make_the_room_and_mixed_views_are_ambiguous() {
        let cfg = SceneConfig {
            logit_noise_sd: 0.0,
            ..SceneConfig::default()
        };
        let mut rng = stream(0, 0, Stream::Room, 0, 0);
        let cue = |category, weight| Cue { category, weight };
        let bedroom = room_posterior(
            &[cue(Category::Bed, 1.0), cue(Category::Nightstand, 0.8)],
            2.0,
            &cfg,
            &mut rng,
        );
        assert_eq!(best(&bedroom), RoomType::Bedroom);
        assert!(bedroom[2] > 0.8, "{bedroom:?}");
        // Open plan: a sofa and a dining table in one view.
        let open = room_posterior(
            &[
                cue(Category::Sofa, 1.0),
                cue(Category::Table, 1.0),
                cue(Category::Chair, 1.0),
            ],
            5.0,
            &cfg,
            &mut rng,
        );
        let top = open.iter().copied().fold(0.0, f64::max);
        assert!(top < 0.8, "open plan should stay ambiguous: {open:?}");
        // Nothing in view: close to the base rates.
        let empty = room_posterior(&[], 2.0, &cfg, &mut rng);
        assert!(empty.iter().all(|p| *p < 0.3), "{empty:?}");
        let corridor = room_posterior(&[], 6.0, &cfg, &mut rng);
        assert_eq!(best(&corridor), RoomType::Hallway);
    }

    #[test]
    fn typicality_is_positive_everywhere() {
        for room in RoomType::ALL {
            for category in Category::ALL {
                let t = typicality(*category, *room);
                assert!(t > 0.0 && t <= 1.0);
            }
        }
    }
}
