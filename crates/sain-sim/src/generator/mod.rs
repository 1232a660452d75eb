//! The procedural house generator of the built-in IIGN world.
//!
//! [`generate_house`] turns a seed and a [`GeneratorConfig`] into a furnished, annotated
//! [`House`]: the same seed and config always give the identical house (every random choice
//! comes from one `ChaCha8Rng::seed_from_u64(seed)`).
//!
//! Pipeline, one file per step:
//! 1. [`layout`]: a room count skewed towards mid-sized houses (4 to 24 rooms by default),
//!    room types and an axis-aligned outline tiled by recursive binary splits, often around a
//!    corridor strip that many rooms open onto; some spare rooms become alcoves of a
//!    neighbour (one L-shaped room made of two rectangles of the same type).
//! 2. [`doors`]: doorways on shared walls, a spanning tree over room adjacency plus a few
//!    extra doors, so every room is reachable; the wall between the two parts of an L-shaped
//!    room, and often between living room, dining room and kitchen (open plan), is left out.
//! 3. [`furnish`]: furniture groups from room-type priors ([`priors`]) with solids from
//!    [`models`] and attributes from [`attributes`], plus clutter passes over the small
//!    items, kept traversable with a coarse occupancy [`grid`].
//! 4. [`distractors`]: target categories with two or three mutually distinguishable
//!    instances, often near duplicates (the same finish, differing in one or two attributes).
//! 5. [`annotate`]: placement words, nearby objects and captions.
//!
//! Compass words are relative to the world frame: north is `+y`, east is `+x`.

mod annotate;
mod attributes;
mod compass;
mod distractors;
mod doors;
mod furnish;
mod grid;
mod layout;
mod models;
mod priors;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::builder::HouseBuilder;
use crate::catalogue::Category;
use crate::house::House;

/// Parameters of the house generator. Lengths in metres, probabilities in `[0, 1]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorConfig {
    /// Fewest rooms of a house (hallway included).
    pub min_rooms: usize,
    /// Most rooms of a house (hallway included).
    pub max_rooms: usize,
    /// Ceiling height, metres.
    pub ceiling_height_m: f64,
    /// Wall thickness, metres.
    pub wall_thickness_m: f64,
    /// Clear width of an ordinary doorway, `[min, max]`, metres.
    pub door_width_m: [f64; 2],
    /// Height of the lintel above an ordinary doorway, metres.
    pub lintel_height_m: f64,
    /// Width of a wide open passage (no lintel), `[min, max]`, metres.
    pub open_passage_width_m: [f64; 2],
    /// Chance that a doorway between two open-plan rooms (living, dining, kitchen, hallway)
    /// is a wide open passage.
    pub open_passage_probability: f64,
    /// Smallest distance from a doorway edge to the end of its wall segment, in addition to
    /// the wall thickness, metres.
    pub door_end_margin_m: f64,
    /// Chance of an extra doorway on each shared wall not used by the spanning tree.
    pub extra_door_probability: f64,
    /// Chance that a house of at least 5 rooms gets a hallway strip.
    pub hallway_probability: f64,
    /// Width of the hallway strip, `[min, max]`, metres.
    pub hallway_width_m: [f64; 2],
    /// Smallest width of any room but the hallway, metres.
    pub min_room_width_m: f64,
    /// Largest extent of the outline along either axis, metres.
    pub max_extent_m: f64,
    /// Depth of the free zone kept in front of every doorway, metres.
    pub door_clearance_m: f64,
    /// Half of the narrowest free strip kept between furniture and walls, metres (the
    /// furnishing check inflates obstacles by this much).
    pub walkway_half_width_m: f64,
    /// Fewest target categories (with distractors) per house.
    pub min_target_categories: usize,
    /// Most target categories per house.
    pub max_target_categories: usize,
    /// Chance that a spare room (storage, office, dining room) next to a living room,
    /// bedroom, kitchen or office becomes its alcove: same type, no wall between, one
    /// L-shaped room.
    pub l_shape_probability: f64,
    /// Chance that the wall between two open-plan rooms (living room, dining room, kitchen)
    /// is left out entirely, so that the room labels of the joined space are ambiguous.
    pub open_plan_probability: f64,
    /// Extra passes over the small, frequent items of each room's prior (plants, lamps,
    /// pictures, stools, chairs, cabinets, mirrors, nightstands), for clutter.
    pub clutter_passes: usize,
    /// Chance that an added instance of a target category copies the finish (colour,
    /// material, texture) of an earlier instance, so that it differs from it only in shape,
    /// size, room or one re-drawn colour.
    pub near_duplicate_probability: f64,
    /// Chance that an instance of a target category standing on the floor gets a plant,
    /// stool, chair, armchair or lamp in front of it that hides part of it (chosen: HM3D
    /// rooms are furnished densely enough that goals are often seen past other furniture;
    /// no published rate exists for the benchmark's goals).
    pub partly_hidden_probability: f64,
}

impl Default for GeneratorConfig {
    fn default() -> Self {
        Self {
            min_rooms: 4,
            max_rooms: 24,
            ceiling_height_m: 2.5,
            wall_thickness_m: 0.1,
            door_width_m: [0.9, 1.2],
            lintel_height_m: 2.1,
            open_passage_width_m: [1.6, 2.4],
            open_passage_probability: 0.35,
            door_end_margin_m: 0.3,
            extra_door_probability: 0.25,
            hallway_probability: 0.7,
            hallway_width_m: [1.4, 2.0],
            min_room_width_m: 2.0,
            max_extent_m: 40.0,
            door_clearance_m: 0.8,
            walkway_half_width_m: 0.25,
            min_target_categories: 3,
            max_target_categories: 6,
            l_shape_probability: 0.5,
            open_plan_probability: 0.5,
            clutter_passes: 1,
            near_duplicate_probability: 0.6,
            partly_hidden_probability: 0.4,
        }
    }
}

/// Errors of the house generator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeneratorError {
    /// A configuration value is out of range.
    #[error("invalid generator config: `{field}` {reason}")]
    InvalidConfig {
        /// Name of the offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// No valid house was found within the attempt budget (the config is too tight).
    #[error(
        "no valid house for seed {seed} after {attempts} attempts; relax the generator config"
    )]
    Exhausted {
        /// The seed.
        seed: u64,
        /// Attempts made.
        attempts: usize,
    },
}

fn invalid(field: &'static str, reason: impl Into<String>) -> GeneratorError {
    GeneratorError::InvalidConfig {
        field,
        reason: reason.into(),
    }
}

fn check_range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), GeneratorError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("= {value} must lie in [{lo}, {hi}]"),
        ))
    }
}

fn check_pair(field: &'static str, pair: [f64; 2], lo: f64, hi: f64) -> Result<(), GeneratorError> {
    let [a, b] = pair;
    if !(a.is_finite() && b.is_finite() && lo <= a && a <= b && b <= hi) {
        return Err(invalid(
            field,
            format!("= [{a}, {b}] must satisfy {lo} <= min <= max <= {hi}"),
        ));
    }
    Ok(())
}

impl GeneratorConfig {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), GeneratorError> {
        if self.min_rooms < 1 {
            return Err(invalid("min_rooms", "must be at least 1"));
        }
        if self.max_rooms < self.min_rooms {
            return Err(invalid("max_rooms", "must be at least min_rooms"));
        }
        if self.max_rooms > 32 {
            return Err(invalid("max_rooms", "must be at most 32"));
        }
        check_range("ceiling_height_m", self.ceiling_height_m, 2.2, 4.0)?;
        check_range("wall_thickness_m", self.wall_thickness_m, 0.02, 0.4)?;
        check_pair("door_width_m", self.door_width_m, 0.7, 2.0)?;
        check_range(
            "lintel_height_m",
            self.lintel_height_m,
            1.9,
            self.ceiling_height_m,
        )?;
        check_pair("open_passage_width_m", self.open_passage_width_m, 0.7, 4.0)?;
        check_range(
            "open_passage_probability",
            self.open_passage_probability,
            0.0,
            1.0,
        )?;
        check_range("door_end_margin_m", self.door_end_margin_m, 0.0, 1.0)?;
        check_range(
            "extra_door_probability",
            self.extra_door_probability,
            0.0,
            1.0,
        )?;
        check_range("hallway_probability", self.hallway_probability, 0.0, 1.0)?;
        check_pair("hallway_width_m", self.hallway_width_m, 1.0, 3.0)?;
        check_range("min_room_width_m", self.min_room_width_m, 1.5, 4.0)?;
        check_range("max_extent_m", self.max_extent_m, 8.0, 60.0)?;
        check_range("door_clearance_m", self.door_clearance_m, 0.3, 2.0)?;
        check_range("walkway_half_width_m", self.walkway_half_width_m, 0.1, 0.6)?;
        let narrowest_door_m = self.door_width_m[0].min(self.open_passage_width_m[0]);
        if 2.0 * self.walkway_half_width_m >= narrowest_door_m {
            return Err(invalid(
                "walkway_half_width_m",
                "must leave the narrowest doorway passable (2 x value < door width)",
            ));
        }
        if self.min_target_categories < 1 {
            return Err(invalid("min_target_categories", "must be at least 1"));
        }
        if self.max_target_categories < self.min_target_categories {
            return Err(invalid(
                "max_target_categories",
                "must be at least min_target_categories",
            ));
        }
        check_range("l_shape_probability", self.l_shape_probability, 0.0, 1.0)?;
        check_range(
            "open_plan_probability",
            self.open_plan_probability,
            0.0,
            1.0,
        )?;
        if self.clutter_passes > 4 {
            return Err(invalid("clutter_passes", "must be at most 4"));
        }
        check_range(
            "near_duplicate_probability",
            self.near_duplicate_probability,
            0.0,
            1.0,
        )?;
        check_range(
            "partly_hidden_probability",
            self.partly_hidden_probability,
            0.0,
            1.0,
        )?;
        if self.max_target_categories > 8 {
            return Err(invalid("max_target_categories", "must be at most 8"));
        }
        Ok(())
    }
}

/// Whole-house attempts before giving up (each attempt continues the same RNG stream).
const MAX_ATTEMPTS: usize = 64;

/// Generates the house of `seed`. Same seed and config give the identical house.
///
/// Every room is reachable through doorways, every target category (see
/// [`target_categories`]) has at least two instances that differ in an attribute, and every
/// object carries a complete [`crate::house::Annotation`].
///
/// ```
/// use sain_sim::generator::{generate_house, target_categories, GeneratorConfig};
/// let config = GeneratorConfig::default();
/// let house = generate_house(7, &config).unwrap();
/// assert!((4..=24).contains(&house.rooms.len()));
/// assert_eq!(house, generate_house(7, &config).unwrap());
/// assert!(target_categories(&house).len() >= 3);
/// ```
pub fn generate_house(seed: u64, config: &GeneratorConfig) -> Result<House, GeneratorError> {
    config.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..MAX_ATTEMPTS {
        let Some(layout) = layout::draw_layout(&mut rng, config) else {
            continue;
        };
        let Some(doorways) = doors::choose_doorways(&mut rng, &layout, config) else {
            continue;
        };
        let mut furnisher = furnish::Furnisher::new(&layout, &doorways, config);
        furnisher.furnish_rooms(&mut rng, config.clutter_passes);
        let Some(targets) = distractors::ensure_targets(&mut rng, &mut furnisher, config) else {
            continue;
        };
        distractors::hide_some_targets(
            &mut rng,
            &mut furnisher,
            &targets,
            config.partly_hidden_probability,
        );
        let mut builder = HouseBuilder::new(
            seed,
            layout.bounds,
            config.ceiling_height_m,
            config.wall_thickness_m,
        );
        for room in &layout.rooms {
            builder.add_room(room.room_type, room.rect, room.floor_rgb, room.wall_rgb);
        }
        for doorway in doorways {
            builder.add_doorway(doorway);
        }
        furnisher.finish(&mut builder);
        return Ok(builder.build());
    }
    Err(GeneratorError::Exhausted {
        seed,
        attempts: MAX_ATTEMPTS,
    })
}

/// The categories an episode may ask for: every category with at least two instances in the
/// house whose instances pairwise differ in at least one of colour, material, texture, shape,
/// size or room type. The generator guarantees at least
/// [`GeneratorConfig::min_target_categories`] of them. Sorted in catalogue order.
pub fn target_categories(house: &House) -> Vec<Category> {
    Category::ALL
        .iter()
        .copied()
        .filter(|&category| {
            let keys: Vec<_> = house
                .objects_of(category)
                .map(|o| distractors::AttributeKey::of(&o.annotation))
                .collect();
            keys.len() >= 2 && distractors::pairwise_distinct(&keys)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::RoomType;
    use crate::geometry::{Footprint, Rect};
    use crate::house::Solid;
    use glam::DVec2;

    const SEEDS: u64 = 60;

    fn houses() -> Vec<House> {
        let config = GeneratorConfig::default();
        (0..SEEDS)
            .map(|s| generate_house(s, &config).unwrap())
            .collect()
    }

    #[test]
    fn same_seed_same_house_different_seeds_differ() {
        let config = GeneratorConfig::default();
        let a = generate_house(42, &config).unwrap();
        let b = generate_house(42, &config).unwrap();
        assert_eq!(a, b);
        let c = generate_house(43, &config).unwrap();
        assert_ne!(a, c);
        assert_eq!(a.seed, 42);
    }

    #[test]
    fn room_counts_within_bounds_and_all_counts_occur() {
        let config = GeneratorConfig {
            min_rooms: 5,
            max_rooms: 7,
            ..GeneratorConfig::default()
        };
        let mut seen = [false; 8];
        for seed in 0..40 {
            let h = generate_house(seed, &config).unwrap();
            assert!((5..=7).contains(&h.rooms.len()), "{} rooms", h.rooms.len());
            seen[h.rooms.len()] = true;
        }
        assert!(seen[5] && seen[6] && seen[7]);
        for h in houses() {
            assert!((4..=24).contains(&h.rooms.len()));
            let s = h.bounds.size();
            assert!(s.x <= 40.0 + 1e-9 && s.y <= 40.0 + 1e-9);
            for (i, r) in h.rooms.iter().enumerate() {
                assert_eq!(r.id.0 as usize, i);
            }
        }
    }

    /// Blocked cells of a 0.05 m grid over the house for a disc agent of `radius_m`: every
    /// solid starting below 1.8 m counts (only lintels are passed under).
    struct FreeSpace {
        origin: DVec2,
        cell_m: f64,
        nx: usize,
        ny: usize,
        free: Vec<bool>,
    }

    impl FreeSpace {
        fn new(house: &House, radius_m: f64) -> Self {
            let cell_m = 0.05;
            let origin = house.bounds.min - DVec2::splat(0.5);
            let size = house.bounds.size() + DVec2::splat(1.0);
            let (nx, ny) = (
                (size.x / cell_m) as usize + 1,
                (size.y / cell_m) as usize + 1,
            );
            let mut free = vec![true; nx * ny];
            let solids: Vec<&Solid> = house
                .solids()
                .filter(|s| House::blocks_body(s, 1.8))
                .collect();
            for s in solids {
                let b = s.prism.footprint.bounds().expanded(radius_m);
                let ix0 = ((b.min.x - origin.x) / cell_m).floor().max(0.0) as usize;
                let iy0 = ((b.min.y - origin.y) / cell_m).floor().max(0.0) as usize;
                let ix1 = (((b.max.x - origin.x) / cell_m).ceil() as usize).min(nx - 1);
                let iy1 = (((b.max.y - origin.y) / cell_m).ceil() as usize).min(ny - 1);
                for iy in iy0..=iy1 {
                    for ix in ix0..=ix1 {
                        let p = origin + DVec2::new(ix as f64 + 0.5, iy as f64 + 0.5) * cell_m;
                        if s.prism.footprint.distance_to(p) < radius_m {
                            free[iy * nx + ix] = false;
                        }
                    }
                }
            }
            // Outside the outline is not part of the house.
            for iy in 0..ny {
                for ix in 0..nx {
                    let p = origin + DVec2::new(ix as f64 + 0.5, iy as f64 + 0.5) * cell_m;
                    if !house.bounds.contains(p) {
                        free[iy * nx + ix] = false;
                    }
                }
            }
            Self {
                origin,
                cell_m,
                nx,
                ny,
                free,
            }
        }

        fn centre(&self, c: usize) -> DVec2 {
            self.origin
                + DVec2::new((c % self.nx) as f64 + 0.5, (c / self.nx) as f64 + 0.5) * self.cell_m
        }

        fn flood(&self, start: usize) -> Vec<bool> {
            let mut seen = vec![false; self.free.len()];
            let mut stack = vec![start];
            seen[start] = true;
            while let Some(c) = stack.pop() {
                let (x, y) = (c % self.nx, c / self.nx);
                let mut n = Vec::with_capacity(4);
                if x > 0 {
                    n.push(c - 1);
                }
                if x + 1 < self.nx {
                    n.push(c + 1);
                }
                if y > 0 {
                    n.push(c - self.nx);
                }
                if y + 1 < self.ny {
                    n.push(c + self.nx);
                }
                for m in n {
                    if self.free[m] && !seen[m] {
                        seen[m] = true;
                        stack.push(m);
                    }
                }
            }
            seen
        }
    }

    #[test]
    fn every_room_and_every_object_is_reachable() {
        for h in houses() {
            let space = FreeSpace::new(&h, 0.1);
            // The largest 4-connected free component is the house's walkable floor.
            let mut label = vec![false; space.free.len()];
            let mut reached = Vec::new();
            let mut best = 0;
            for c in 0..space.free.len() {
                if space.free[c] && !label[c] {
                    let comp = space.flood(c);
                    let n = comp.iter().filter(|x| **x).count();
                    for (l, x) in label.iter_mut().zip(&comp) {
                        *l |= *x;
                    }
                    if n > best {
                        best = n;
                        reached = comp;
                    }
                }
            }
            let cells: Vec<usize> = (0..space.free.len()).filter(|&c| reached[c]).collect();
            for room in &h.rooms {
                assert!(
                    cells.iter().any(|&c| room.rect.contains(space.centre(c))),
                    "seed {}: {:?} {:?} unreachable",
                    h.seed,
                    room.id,
                    room.room_type
                );
            }
            for o in &h.objects {
                let near = cells
                    .iter()
                    .any(|&c| o.floor_distance_to(space.centre(c)) < 1.0);
                assert!(
                    near,
                    "seed {}: {} cannot be approached",
                    h.seed, o.annotation.caption
                );
            }
        }
    }

    fn overlap(a: &Footprint, b: &Footprint) -> bool {
        const TOL: f64 = 1e-9;
        match (a, b) {
            (Footprint::Rect(r), Footprint::Rect(s)) => r.expanded(-TOL).overlaps(s),
            (Footprint::Rect(r), Footprint::Circle { centre, radius_m })
            | (Footprint::Circle { centre, radius_m }, Footprint::Rect(r)) => {
                r.distance_to(*centre) < radius_m - TOL
            }
            (
                Footprint::Circle {
                    centre: c1,
                    radius_m: r1,
                },
                Footprint::Circle {
                    centre: c2,
                    radius_m: r2,
                },
            ) => c1.distance(*c2) < r1 + r2 - TOL,
        }
    }

    #[test]
    fn objects_do_not_overlap_and_stay_in_their_rooms() {
        for h in houses() {
            for (i, a) in h.objects.iter().enumerate() {
                let room = h.room(a.room).unwrap();
                let inner: Rect = room.rect.expanded(-h.wall_thickness_m / 2.0 + 1e-9);
                for part in &a.parts {
                    let b = part.prism.footprint.bounds();
                    assert!(
                        inner.contains(b.min) && inner.contains(b.max),
                        "seed {} {}",
                        h.seed,
                        a.annotation.caption
                    );
                    assert!(part.prism.z_max_m <= h.ceiling_height_m);
                }
                for b in &h.objects[i + 1..] {
                    if !a.footprint_bounds().overlaps(&b.footprint_bounds()) {
                        continue;
                    }
                    for p in &a.parts {
                        for q in &b.parts {
                            assert!(
                                !overlap(&p.prism.footprint, &q.prism.footprint),
                                "seed {}: {} / {}",
                                h.seed,
                                a.annotation.caption,
                                b.annotation.caption
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn some_targets_stand_partly_hidden_behind_furniture() {
        // Floor instances of target categories with an object "in front of" them within 0.7 m.
        let count = |probability: f64| {
            let config = GeneratorConfig {
                partly_hidden_probability: probability,
                ..GeneratorConfig::default()
            };
            let (mut floor_targets, mut hidden) = (0, 0);
            for seed in 0..6 {
                let h = generate_house(seed, &config).unwrap();
                for c in target_categories(&h) {
                    let words = format!("in front of the {c}");
                    for o in h.objects_of(c).filter(|o| o.bbox_min_m.z < 0.5) {
                        floor_targets += 1;
                        let near = o.footprint_bounds().expanded(0.7);
                        if h.objects.iter().any(|x| {
                            x.annotation.placement == words && x.footprint_bounds().overlaps(&near)
                        }) {
                            hidden += 1;
                        }
                    }
                }
            }
            (floor_targets, hidden)
        };
        let (all, hidden_all) = count(1.0);
        let (_, hidden_none) = count(0.0);
        assert!(all > 20, "too few floor targets: {all}");
        assert!(
            hidden_all * 3 > all,
            "only {hidden_all} of {all} floor targets got an object in front"
        );
        assert!(
            hidden_none * 3 < hidden_all,
            "without the pass {hidden_none}, with it {hidden_all}"
        );
    }

    #[test]
    fn doorways_stay_clear_of_furniture() {
        for h in houses() {
            for d in &h.doorways {
                // A zone across the opening, 0.7 m deep on both sides, is free of floor objects.
                let (half_w, depth) = (d.width_m / 2.0 + 0.05, 0.7);
                let zone = if d.wall_along_x {
                    Rect::from_centre_size(d.centre_m, DVec2::new(2.0 * half_w, 2.0 * depth))
                } else {
                    Rect::from_centre_size(d.centre_m, DVec2::new(2.0 * depth, 2.0 * half_w))
                };
                for o in h.objects.iter().filter(|o| o.bbox_min_m.z < 0.5) {
                    for p in &o.parts {
                        let b = p.prism.footprint.bounds();
                        assert!(
                            !b.overlaps(&zone),
                            "seed {}: {}",
                            h.seed,
                            o.annotation.caption
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn target_categories_have_distinct_distractors() {
        let mut across_rooms = 0;
        let mut total = 0;
        for h in houses() {
            let targets = target_categories(&h);
            assert!(targets.len() >= 3, "seed {}: {targets:?}", h.seed);
            for c in targets {
                let objs: Vec<_> = h.objects_of(c).collect();
                assert!(objs.len() >= 2);
                for (i, a) in objs.iter().enumerate() {
                    for b in &objs[i + 1..] {
                        let (x, y) = (&a.annotation, &b.annotation);
                        assert!(
                            x.colour != y.colour
                                || x.material != y.material
                                || x.texture != y.texture
                                || x.shape != y.shape
                                || x.size != y.size
                                || x.room_type != y.room_type,
                            "seed {}: two identical {c}",
                            h.seed
                        );
                    }
                }
                total += 1;
                if objs.iter().any(|o| o.room != objs[0].room) {
                    across_rooms += 1;
                }
            }
        }
        assert!(
            across_rooms * 3 >= total,
            "distractors rarely in other rooms: {across_rooms}/{total}"
        );
    }

    #[test]
    fn annotations_are_complete_and_priors_hold() {
        let mut counts = std::collections::BTreeMap::new();
        for h in houses() {
            assert!(h.objects.len() >= h.rooms.len());
            for o in &h.objects {
                let a = &o.annotation;
                let room = h.room(o.room).unwrap();
                assert_eq!(a.room_type, room.room_type);
                assert!(a.caption.contains(a.category.name()), "{}", a.caption);
                assert!(a.caption.contains(a.room_type.name()));
                assert!(a.caption.contains(a.colour.name()));
                assert!(!a.placement.is_empty() && a.caption.contains(&a.placement));
                assert!(
                    a.nearby.len() <= 3 && !a.nearby.is_empty()
                        || h.objects.iter().filter(|p| p.room == o.room).count() == 1
                );
                assert!(o.parts.len() >= 2, "{}", a.caption);
                // The main surface is painted with the annotation's paint, which stays near
                // the catalogue colour.
                let paint = a.paint_rgb();
                assert!(a.paint.is_some());
                assert!(o.parts.iter().any(|p| p.rgb == paint), "{}", a.caption);
                let reference = sain_types::LabColour::from_srgb8(a.colour.rgb());
                let de = sain_types::LabColour::from_srgb8(paint).delta_e_2000(reference);
                assert!(de < 12.0, "{:?} painted {paint:?}: {de}", a.colour);
                if a.category == Category::Sink && room.room_type == RoomType::Kitchen {
                    assert_eq!(
                        a.shape,
                        crate::catalogue::Shape::Rectangular,
                        "kitchen sinks sit in a counter"
                    );
                }
                *counts.entry((room.room_type, a.category)).or_insert(0) += 1;
            }
        }
        let n = |t, c| counts.get(&(t, c)).copied().unwrap_or(0);
        assert_eq!(n(RoomType::Kitchen, Category::Bed), 0);
        assert_eq!(n(RoomType::LivingRoom, Category::Toilet), 0);
        assert!(n(RoomType::Bedroom, Category::Bed) > 0);
        assert!(n(RoomType::Bathroom, Category::Toilet) > 0);
        assert!(n(RoomType::Kitchen, Category::Refrigerator) > 0);
        assert!(n(RoomType::DiningRoom, Category::Chair) > 0);
    }

    #[test]
    fn extreme_room_counts_still_generate() {
        for rooms in [4, 24] {
            let config = GeneratorConfig {
                min_rooms: rooms,
                max_rooms: rooms,
                ..GeneratorConfig::default()
            };
            let mut hallways = 0;
            for seed in 100..130 {
                let h = generate_house(seed, &config).unwrap();
                assert_eq!(h.rooms.len(), rooms);
                assert!(target_categories(&h).len() >= 3);
                hallways += usize::from(h.rooms.iter().any(|r| r.room_type == RoomType::Hallway));
            }
            if rooms == 24 {
                assert!(
                    hallways >= 5,
                    "24-room houses rarely get a hallway: {hallways}"
                );
            } else {
                assert_eq!(hallways, 0, "4-room houses have no hallway");
            }
        }
    }

    #[test]
    fn tvs_mostly_face_the_sofa() {
        // The wall an object is closest to: 0 east, 1 north, 2 west, 3 south.
        fn wall_of(inner: &Rect, b: &Rect) -> usize {
            let gaps = [
                inner.max.x - b.max.x,
                inner.max.y - b.max.y,
                b.min.x - inner.min.x,
                b.min.y - inner.min.y,
            ];
            (0..4).min_by(|&i, &j| gaps[i].total_cmp(&gaps[j])).unwrap()
        }
        let (mut facing, mut total) = (0, 0);
        for h in houses() {
            for tv in h.objects_of(Category::Tv) {
                let Some(sofa) = h.objects_of(Category::Sofa).find(|s| s.room == tv.room) else {
                    continue;
                };
                let inner = h
                    .room(tv.room)
                    .unwrap()
                    .rect
                    .expanded(-h.wall_thickness_m / 2.0);
                total += 1;
                // The sofa's back is its tallest part; the tv hangs on the wall it faces.
                let back = sofa
                    .parts
                    .iter()
                    .max_by(|a, b| a.prism.z_max_m.total_cmp(&b.prism.z_max_m))
                    .unwrap();
                let d = back.prism.footprint.centre() - sofa.footprint_bounds().centre();
                let sofa_faces = if d.x.abs() > d.y.abs() {
                    if d.x < 0.0 {
                        0
                    } else {
                        2
                    }
                } else if d.y < 0.0 {
                    1
                } else {
                    3
                };
                facing += usize::from(wall_of(&inner, &tv.footprint_bounds()) == sofa_faces);
            }
        }
        assert!(
            total > 5 && facing * 2 > total,
            "{facing} of {total} tvs face the sofa"
        );
    }

    #[test]
    fn bad_config_errors_name_the_field() {
        let cases: Vec<(&str, GeneratorConfig)> = vec![
            (
                "max_rooms",
                GeneratorConfig {
                    min_rooms: 6,
                    max_rooms: 5,
                    ..Default::default()
                },
            ),
            (
                "min_rooms",
                GeneratorConfig {
                    min_rooms: 0,
                    ..Default::default()
                },
            ),
            (
                "door_width_m",
                GeneratorConfig {
                    door_width_m: [1.2, 0.9],
                    ..Default::default()
                },
            ),
            (
                "ceiling_height_m",
                GeneratorConfig {
                    ceiling_height_m: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "hallway_probability",
                GeneratorConfig {
                    hallway_probability: 1.5,
                    ..Default::default()
                },
            ),
            (
                "max_target_categories",
                GeneratorConfig {
                    min_target_categories: 4,
                    max_target_categories: 3,
                    ..Default::default()
                },
            ),
        ];
        for (field, config) in cases {
            let err = generate_house(1, &config).unwrap_err();
            assert!(
                matches!(&err, GeneratorError::InvalidConfig { field: f, .. } if *f == field),
                "{err}"
            );
            assert!(err.to_string().contains(field));
        }
        assert!(GeneratorConfig::default().validate().is_ok());
        let parsed: Result<GeneratorConfig, _> =
            serde_json::from_str(r#"{"min_rooms": 5, "rooms": 3}"#);
        assert!(parsed.unwrap_err().to_string().contains("rooms"));
        let parsed: GeneratorConfig = serde_json::from_str(r#"{"min_rooms": 5}"#).unwrap();
        assert_eq!(parsed.min_rooms, 5);
        assert_eq!(parsed.max_rooms, 24);
    }

    #[test]
    fn furniture_is_three_dimensional() {
        let h = houses();
        let tables = h.iter().flat_map(|h| h.objects_of(Category::Table));
        let mut n = 0;
        for t in tables {
            let top = t.parts.iter().map(|p| p.prism.z_min_m).fold(0.0, f64::max);
            assert!(top > 0.6, "a table top is raised");
            let c = t.footprint_bounds().centre();
            // Nothing of the table below its top at its centre, except a pedestal.
            let below = t
                .parts
                .iter()
                .filter(|p| p.prism.z_max_m < top && p.prism.footprint.distance_to(c) == 0.0);
            assert!(below.count() <= 2);
            n += 1;
        }
        assert!(n > 10);
        for o in h.iter().flat_map(|h| h.objects.iter()) {
            if matches!(
                o.annotation.category,
                Category::Picture | Category::Mirror | Category::Tv
            ) {
                assert!(o.bbox_min_m.z >= 0.9 - 1e-9 && o.bbox_max_m.z <= 1.8 + 1e-9);
                assert!(
                    o.annotation.placement.starts_with("on the")
                        || o.annotation.placement.starts_with("above the")
                );
            }
        }
    }
}
