//! Target categories and their distractors: each target category gets at least two instances,
//! and instances of one category are re-drawn until they differ in at least one attribute.

use rand::seq::SliceRandom;
use rand::Rng;

use super::attributes::{redraw_colour, redraw_finish};
use super::furnish::Furnisher;
use super::priors::extra_item;
use super::GeneratorConfig;
use crate::catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
use crate::house::Annotation;

/// The attributes that tell two instances of a category apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct AttributeKey {
    colour: Colour,
    material: Material,
    texture: Texture,
    shape: Shape,
    size: SizeClass,
    room_type: RoomType,
}

impl AttributeKey {
    /// The key of an annotation.
    pub(super) fn of(a: &Annotation) -> Self {
        Self {
            colour: a.colour,
            material: a.material,
            texture: a.texture,
            shape: a.shape,
            size: a.size,
            room_type: a.room_type,
        }
    }
}

/// Whether no two keys are equal.
pub(super) fn pairwise_distinct<T: PartialEq>(keys: &[T]) -> bool {
    keys.iter()
        .enumerate()
        .all(|(i, a)| keys.iter().skip(i + 1).all(|b| a != b))
}

/// Categories that may become targets (common, visible furniture).
const CANDIDATES: [Category; 20] = [
    Category::Chair,
    Category::Table,
    Category::Cabinet,
    Category::Bed,
    Category::Sofa,
    Category::Plant,
    Category::Picture,
    Category::Lamp,
    Category::Tv,
    Category::Stool,
    Category::Desk,
    Category::Bookshelf,
    Category::Sink,
    Category::Toilet,
    Category::Dresser,
    Category::Nightstand,
    Category::Armchair,
    Category::Mirror,
    Category::CoffeeTable,
    Category::Wardrobe,
];

/// Re-draws to try per instance before giving a category up.
const REDRAWS: usize = 24;

fn key_of(f: &Furnisher, i: usize) -> Option<AttributeKey> {
    let o = f.objects.get(i)?;
    Some(AttributeKey {
        colour: o.attrs.colour,
        material: o.attrs.material,
        texture: o.attrs.texture,
        shape: o.attrs.shape,
        size: o.attrs.size,
        room_type: f.room_type(o.room)?,
    })
}

fn instances(f: &Furnisher, category: Category) -> Vec<usize> {
    (0..f.objects.len())
        .filter(|&i| f.objects.get(i).is_some_and(|o| o.category == category))
        .collect()
}

/// Makes `category` a target: adds instances until there are `wanted_instances`, makes some
/// of them near duplicates of an earlier one (the same finish, with probability
/// `near_duplicate_probability`), then re-draws until all instances differ: first the colour
/// only, then the whole finish. `false` when fewer than two instances can be placed or they
/// cannot be made distinct.
fn make_target<R: Rng>(
    rng: &mut R,
    f: &mut Furnisher,
    category: Category,
    wanted_instances: usize,
    near_duplicate_probability: f64,
) -> bool {
    while instances(f, category).len() < wanted_instances {
        let mut rooms: Vec<usize> = (0..f.room_count())
            .filter(|&r| {
                f.room_type(r)
                    .and_then(|t| extra_item(category, t))
                    .is_some()
            })
            .collect();
        rooms.shuffle(rng);
        let mut added = false;
        for r in rooms {
            let Some(item) = f.room_type(r).and_then(|t| extra_item(category, t)) else {
                continue;
            };
            let before = instances(f, category).len();
            if f.place_item(rng, r, item) && instances(f, category).len() > before {
                added = true;
                break;
            }
        }
        if !added {
            if instances(f, category).len() >= 2 {
                break;
            }
            return false;
        }
    }
    let ids = instances(f, category);
    for (n, &i) in ids.iter().enumerate() {
        if n > 0 && rng.random_bool(near_duplicate_probability) {
            let model = ids.get(rng.random_range(0..n)).copied();
            let finish = model.and_then(|j| f.objects.get(j)).map(|o| o.attrs);
            if let (Some(finish), Some(o)) = (finish, f.objects.get_mut(i)) {
                o.attrs.colour = finish.colour;
                o.attrs.material = finish.material;
                o.attrs.texture = finish.texture;
            }
        }
        let clashes = |f: &Furnisher| {
            let k = key_of(f, i);
            ids.iter().take(n).any(|&j| key_of(f, j) == k)
        };
        let mut tries = 0;
        while clashes(f) {
            if tries == REDRAWS {
                return false;
            }
            tries += 1;
            if let Some(o) = f.objects.get_mut(i) {
                if tries <= REDRAWS / 2 {
                    redraw_colour(rng, category, &mut o.attrs);
                } else {
                    redraw_finish(rng, category, &mut o.attrs);
                }
            }
        }
    }
    true
}

/// Chooses between `min_target_categories` and `max_target_categories` target categories
/// (favouring those already present) and makes each a proper target. Returns the target
/// categories, or `None` when fewer than the minimum succeed.
pub(super) fn ensure_targets<R: Rng>(
    rng: &mut R,
    f: &mut Furnisher,
    config: &GeneratorConfig,
) -> Option<Vec<Category>> {
    let wanted = rng.random_range(config.min_target_categories..=config.max_target_categories);
    let mut remaining: Vec<Category> = CANDIDATES
        .iter()
        .copied()
        .filter(|&c| {
            !instances(f, c).is_empty()
                || (0..f.room_count())
                    .any(|r| f.room_type(r).and_then(|t| extra_item(c, t)).is_some())
        })
        .collect();
    let mut done = Vec::new();
    while done.len() < wanted && !remaining.is_empty() {
        let weights: Vec<f64> = remaining
            .iter()
            .map(|&c| match instances(f, c).len() {
                0 => 1.0,
                1 => 2.0,
                _ => 4.0,
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let mut pick = rng.random_range(0.0..total);
        let mut index = 0;
        for (i, w) in weights.iter().enumerate() {
            index = i;
            if pick < *w {
                break;
            }
            pick -= w;
        }
        let category = remaining.swap_remove(index.min(remaining.len() - 1));
        let wanted_instances = 2 + usize::from(rng.random_bool(0.4));
        if make_target(
            rng,
            f,
            category,
            wanted_instances,
            config.near_duplicate_probability,
        ) {
            done.push(category);
        }
    }
    (done.len() >= config.min_target_categories).then_some(done)
}

/// Categories that may stand in front of a target to hide part of it.
const OCCLUDERS: [Category; 5] = [
    Category::Plant,
    Category::Stool,
    Category::Armchair,
    Category::Chair,
    Category::Lamp,
];

/// Hides part of some possible goals: each floor instance of a category that may be a
/// target ([`CANDIDATES`] with at least two instances) gets, with probability
/// `partly_hidden_probability`, an object standing in front of it (see
/// [`Furnisher::hide_partly`]). Occluders are never of a category in `targets`, so the
/// instances of those and their distinctness stay as [`ensure_targets`] left them.
pub(super) fn hide_some_targets<R: Rng>(
    rng: &mut R,
    f: &mut Furnisher,
    targets: &[Category],
    partly_hidden_probability: f64,
) {
    let occluders: Vec<Category> = OCCLUDERS
        .iter()
        .copied()
        .filter(|c| !targets.contains(c))
        .collect();
    let ids: Vec<usize> = CANDIDATES
        .iter()
        .map(|&c| instances(f, c))
        .filter(|ids| ids.len() >= 2)
        .flatten()
        .collect();
    for i in ids {
        if rng.random_bool(partly_hidden_probability) {
            f.hide_partly(rng, i, &occluders);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairwise_distinct_finds_duplicates() {
        assert!(pairwise_distinct(&[1, 2, 3]));
        assert!(!pairwise_distinct(&[1, 2, 1]));
        assert!(pairwise_distinct::<u8>(&[]));
    }
}
