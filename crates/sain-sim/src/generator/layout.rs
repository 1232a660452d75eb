//! Room types and the floor plan: an axis-aligned outline tiled with room rectangles by
//! recursive binary splits, sometimes around a hallway strip along the long axis.

use glam::DVec2;
use rand::seq::SliceRandom;
use rand::Rng;

use super::GeneratorConfig;
use crate::catalogue::RoomType;
use crate::geometry::Rect;

/// One room of the plan.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PlannedRoom {
    /// Its type.
    pub room_type: RoomType,
    /// Rectangle between wall centre lines, metres.
    pub rect: Rect,
    /// Floor colour.
    pub floor_rgb: [u8; 3],
    /// Wall colour.
    pub wall_rgb: [u8; 3],
}

/// A floor plan.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Layout {
    /// Outline, metres, with its minimum corner at the origin.
    pub bounds: Rect,
    /// Rooms tiling the outline.
    pub rooms: Vec<PlannedRoom>,
    /// Pairs of rooms (indices, ascending) that form one L-shaped room: same type, and the
    /// wall between them is left out entirely.
    pub merged: Vec<[usize; 2]>,
}

/// Plan coordinates are rounded to this grid, metres.
const SNAP_M: f64 = 0.05;
/// Longest side over shortest side allowed for a room that is not a hallway.
const MAX_ASPECT: f64 = 2.8;

fn snap(x: f64) -> f64 {
    (x / SNAP_M).round() * SNAP_M
}

/// Typical floor area of a room type, `[min, max]` square metres.
fn area_range_m2(room_type: RoomType) -> (f64, f64) {
    match room_type {
        RoomType::LivingRoom => (20.0, 40.0),
        RoomType::Kitchen => (9.0, 18.0),
        RoomType::Bedroom => (10.0, 20.0),
        RoomType::Bathroom => (4.5, 9.0),
        RoomType::DiningRoom => (10.0, 20.0),
        RoomType::Office => (7.0, 14.0),
        RoomType::Hallway => (4.0, 10.0),
        RoomType::Laundry => (4.5, 8.0),
        RoomType::Storage => (4.0, 8.0),
    }
}

/// Most rooms of a type in one house.
fn max_count(room_type: RoomType) -> usize {
    match room_type {
        RoomType::LivingRoom | RoomType::Kitchen | RoomType::Hallway => 1,
        RoomType::DiningRoom => 1,
        RoomType::Laundry => 2,
        RoomType::Storage | RoomType::Office => 3,
        RoomType::Bathroom => 5,
        RoomType::Bedroom => 8,
    }
}

/// Room types beyond the essential four, with their relative weights.
const EXTRA_ROOMS: [(RoomType, f64); 6] = [
    (RoomType::Bedroom, 3.0),
    (RoomType::DiningRoom, 2.0),
    (RoomType::Office, 2.0),
    (RoomType::Bathroom, 1.5),
    (RoomType::Laundry, 1.0),
    (RoomType::Storage, 1.0),
];

/// Draws `count` room types: living room, kitchen, bedroom, bathroom first, then weighted
/// extras within the per-type caps.
pub(super) fn draw_room_types<R: Rng>(rng: &mut R, count: usize) -> Vec<RoomType> {
    let essentials = [
        RoomType::LivingRoom,
        RoomType::Kitchen,
        RoomType::Bedroom,
        RoomType::Bathroom,
    ];
    let mut types: Vec<RoomType> = essentials.iter().copied().take(count).collect();
    while types.len() < count {
        let open: Vec<(RoomType, f64)> = EXTRA_ROOMS
            .iter()
            .copied()
            .filter(|(t, _)| types.iter().filter(|x| *x == t).count() < max_count(*t))
            .collect();
        let total: f64 = open.iter().map(|(_, w)| w).sum();
        if open.is_empty() || total <= 0.0 {
            types.push(RoomType::Bedroom);
            continue;
        }
        let mut pick = rng.random_range(0.0..total);
        let mut chosen = RoomType::Bedroom;
        for (t, w) in &open {
            chosen = *t;
            if pick < *w {
                break;
            }
            pick -= w;
        }
        types.push(chosen);
    }
    types
}

/// Floor colour of a room type: a base colour with a per-room variation.
fn floor_rgb<R: Rng>(rng: &mut R, room_type: RoomType) -> [u8; 3] {
    let choices: &[[u8; 3]] = match room_type {
        RoomType::LivingRoom | RoomType::Bedroom | RoomType::Office | RoomType::DiningRoom => &[
            [150, 110, 75],
            [175, 135, 95],
            [120, 85, 60],
            [190, 160, 120],
        ],
        RoomType::Hallway => &[[160, 120, 85], [140, 140, 135], [185, 150, 110]],
        RoomType::Kitchen => &[[200, 200, 195], [170, 165, 155], [215, 205, 185]],
        RoomType::Bathroom | RoomType::Laundry => {
            &[[225, 225, 225], [190, 205, 215], [205, 200, 190]]
        }
        RoomType::Storage => &[[135, 135, 130], [155, 150, 140]],
    };
    let base = pick(rng, choices).unwrap_or([160, 140, 120]);
    jitter_rgb(rng, base, 10)
}

/// Wall colour of a room type, seen from inside.
fn wall_rgb<R: Rng>(rng: &mut R, room_type: RoomType) -> [u8; 3] {
    let choices: &[[u8; 3]] = match room_type {
        RoomType::LivingRoom => &[
            [235, 228, 210],
            [220, 230, 235],
            [240, 235, 220],
            [225, 215, 200],
        ],
        RoomType::Bedroom => &[
            [215, 225, 240],
            [240, 225, 225],
            [230, 235, 215],
            [235, 230, 240],
        ],
        RoomType::Kitchen => &[[240, 240, 225], [225, 240, 230], [245, 235, 215]],
        RoomType::Bathroom => &[[210, 230, 240], [235, 240, 240], [220, 235, 225]],
        RoomType::DiningRoom => &[[240, 225, 205], [230, 220, 230], [225, 235, 220]],
        RoomType::Office => &[[220, 225, 215], [230, 230, 235], [235, 225, 210]],
        RoomType::Hallway => &[[235, 235, 230], [230, 225, 215]],
        RoomType::Laundry | RoomType::Storage => &[[225, 225, 225], [215, 220, 225]],
    };
    let base = pick(rng, choices).unwrap_or([230, 230, 230]);
    jitter_rgb(rng, base, 6)
}

fn pick<R: Rng, T: Copy>(rng: &mut R, items: &[T]) -> Option<T> {
    if items.is_empty() {
        return None;
    }
    items.get(rng.random_range(0..items.len())).copied()
}

/// `rgb` with each channel moved by the same random offset in `[-amount, amount]`.
pub(super) fn jitter_rgb<R: Rng>(rng: &mut R, rgb: [u8; 3], amount: i32) -> [u8; 3] {
    let d = rng.random_range(-amount..=amount);
    rgb.map(|c| (c as i32 + d).clamp(0, 255) as u8)
}

/// Splits `rect` among `items` (type, weight) by recursive binary splits along the longer
/// axis, at weight-proportional positions. Returns `false` when a split would leave a part
/// narrower than `min_w`.
fn split_rooms(
    rect: Rect,
    items: &[(RoomType, f64)],
    min_w: f64,
    out: &mut Vec<(RoomType, Rect)>,
) -> bool {
    match items {
        [] => return true,
        [(t, _)] => {
            out.push((*t, rect));
            return true;
        }
        _ => {}
    }
    let total: f64 = items.iter().map(|(_, w)| w).sum();
    // The prefix whose weight is closest to half.
    let mut best = (1, f64::INFINITY);
    let mut acc = 0.0;
    for (i, (_, w)) in items.iter().enumerate().take(items.len() - 1) {
        acc += w;
        let d = (acc - total / 2.0).abs();
        if d < best.1 {
            best = (i + 1, d);
        }
    }
    let k = best.0;
    let (left, right) = items.split_at(k);
    let frac = left.iter().map(|(_, w)| w).sum::<f64>() / total;
    let size = rect.size();
    let along_x_first = size.x >= size.y;
    for along_x in [along_x_first, !along_x_first] {
        let (lo, hi) = if along_x {
            (rect.min.x, rect.max.x)
        } else {
            (rect.min.y, rect.max.y)
        };
        if hi - lo < 2.0 * min_w {
            continue;
        }
        let cut = snap(lo + (hi - lo) * frac).clamp(lo + min_w, hi - min_w);
        let (a, b) = if along_x {
            (
                Rect::from_corners(rect.min, DVec2::new(cut, rect.max.y)),
                Rect::from_corners(DVec2::new(cut, rect.min.y), rect.max),
            )
        } else {
            (
                Rect::from_corners(rect.min, DVec2::new(rect.max.x, cut)),
                Rect::from_corners(DVec2::new(rect.min.x, cut), rect.max),
            )
        };
        return split_rooms(a, left, min_w, out) && split_rooms(b, right, min_w, out);
    }
    false
}

fn plausible(room_type: RoomType, rect: &Rect, min_w: f64) -> bool {
    let s = rect.size();
    let (short, long) = (s.x.min(s.y), s.x.max(s.y));
    room_type == RoomType::Hallway || (short >= min_w - 1e-9 && long <= MAX_ASPECT * short)
}

/// One attempt at a floor plan; `None` when the drawn plan is implausible (the caller
/// retries with the continuing RNG stream).
pub(super) fn draw_layout<R: Rng>(rng: &mut R, config: &GeneratorConfig) -> Option<Layout> {
    let count = draw_room_count(rng, config.min_rooms, config.max_rooms);
    let hallway = count >= 5 && rng.random_bool(config.hallway_probability);
    let mut types = draw_room_types(rng, count - usize::from(hallway));
    types.shuffle(rng);
    let items: Vec<(RoomType, f64)> = types
        .iter()
        .map(|&t| {
            let (a, b) = area_range_m2(t);
            (t, rng.random_range(a..=b))
        })
        .collect();
    let total_m2: f64 = items.iter().map(|(_, w)| w).sum();
    // Houses with a corridor are longer: rooms line both sides of it. Large houses get the
    // longest corridors (single-storey homes of 15-24 rooms run 25-40 m along one axis).
    let aspect = if hallway {
        let stretch = (count as f64 - 5.0).max(0.0) / 19.0;
        rng.random_range(1.3..2.8 + 3.0 * stretch)
    } else {
        rng.random_range(1.0..1.8)
    };
    let long_m = snap((total_m2 * aspect).sqrt()).min(config.max_extent_m);
    let min_w = config.min_room_width_m;
    let mut rects = Vec::with_capacity(count);
    let (bounds, long_along_x) = if hallway {
        // Two sides of balanced weight around the strip.
        let mut sides: [Vec<(RoomType, f64)>; 2] = [Vec::new(), Vec::new()];
        for item in &items {
            let w0: f64 = sides[0].iter().map(|(_, w)| w).sum();
            let w1: f64 = sides[1].iter().map(|(_, w)| w).sum();
            sides[usize::from(w1 < w0)].push(*item);
        }
        let [hw_lo, hw_hi] = config.hallway_width_m;
        let hall_w = snap(rng.random_range(hw_lo..=hw_hi));
        let depth = |side: &[(RoomType, f64)]| -> f64 {
            snap((side.iter().map(|(_, w)| w).sum::<f64>() / long_m).max(min_w + 0.5))
        };
        let (d0, d1) = (depth(&sides[0]), depth(&sides[1]));
        let short_m = d0 + hall_w + d1;
        if short_m > config.max_extent_m {
            return None;
        }
        // Local plan with the long axis along x, swapped afterwards if needed.
        let side0 = Rect::from_corners(DVec2::ZERO, DVec2::new(long_m, d0));
        let hall = Rect::from_corners(DVec2::new(0.0, d0), DVec2::new(long_m, d0 + hall_w));
        let side1 = Rect::from_corners(DVec2::new(0.0, d0 + hall_w), DVec2::new(long_m, short_m));
        rects.push((RoomType::Hallway, hall));
        if !split_rooms(side0, &sides[0], min_w, &mut rects)
            || !split_rooms(side1, &sides[1], min_w, &mut rects)
        {
            return None;
        }
        (
            Rect::from_corners(DVec2::ZERO, DVec2::new(long_m, short_m)),
            rng.random_bool(0.5),
        )
    } else {
        let short_m = snap(total_m2 / long_m);
        if short_m > config.max_extent_m {
            return None;
        }
        let outline = Rect::from_corners(DVec2::ZERO, DVec2::new(long_m, short_m));
        if !split_rooms(outline, &items, min_w, &mut rects) {
            return None;
        }
        (outline, rng.random_bool(0.5))
    };
    let swap = |r: Rect| -> Rect {
        if long_along_x {
            r
        } else {
            Rect::from_corners(DVec2::new(r.min.y, r.min.x), DVec2::new(r.max.y, r.max.x))
        }
    };
    if !rects.iter().all(|(t, r)| plausible(*t, r, min_w)) {
        return None;
    }
    let rooms = rects
        .into_iter()
        .map(|(room_type, rect)| PlannedRoom {
            room_type,
            rect: swap(rect),
            floor_rgb: floor_rgb(rng, room_type),
            wall_rgb: wall_rgb(rng, room_type),
        })
        .collect();
    let mut layout = Layout {
        bounds: swap(bounds),
        rooms,
        merged: Vec::new(),
    };
    merge_alcoves(rng, &mut layout, config);
    Some(layout)
}

/// Draws a room count in `[min, max]` skewed towards the lower middle, like the benchmark's
/// scenes: many mid-sized houses, a few very large ones (`u^1.4` of the mean of two uniforms).
pub(super) fn draw_room_count<R: Rng>(rng: &mut R, min: usize, max: usize) -> usize {
    let u = (rng.random_range(0.0..1.0) + rng.random_range(0.0..1.0)) / 2.0_f64;
    let span = (max - min) as f64 + 1.0;
    (min + (u.powf(1.4) * span) as usize).min(max)
}

/// Room types that may grow an alcove (become L-shaped).
fn takes_alcove(t: RoomType) -> bool {
    matches!(
        t,
        RoomType::LivingRoom | RoomType::Bedroom | RoomType::Kitchen | RoomType::Office
    )
}

/// Room types that may become another room's alcove.
fn spare(t: RoomType) -> bool {
    matches!(
        t,
        RoomType::Storage | RoomType::Office | RoomType::DiningRoom
    )
}

/// Turns some spare rooms into alcoves of a neighbour: the spare room takes the neighbour's
/// type and colours, and the wall between them is removed later (see [`Layout::merged`]),
/// so that the pair is one L-shaped room. Only pairs whose union is not a rectangle qualify.
fn merge_alcoves<R: Rng>(rng: &mut R, layout: &mut Layout, config: &GeneratorConfig) {
    let rects: Vec<Rect> = layout.rooms.iter().map(|r| r.rect).collect();
    let walls = super::doors::shared_walls(&rects, config.min_room_width_m);
    let mut used = vec![false; layout.rooms.len()];
    for wall in walls {
        let [i, j] = wall.rooms;
        let (Some(a), Some(b)) = (layout.rooms.get(i), layout.rooms.get(j)) else {
            continue;
        };
        let (host, alcove) = if takes_alcove(a.room_type) && spare(b.room_type) {
            (i, j)
        } else if takes_alcove(b.room_type) && spare(a.room_type) {
            (j, i)
        } else {
            continue;
        };
        if used[host] || used[alcove] || !rng.random_bool(config.l_shape_probability) {
            continue;
        }
        // The union is a rectangle when the shared wall is a full side of both rooms.
        let full_side = |r: &Rect| {
            let (lo, hi) = if wall.along_x {
                (r.min.x, r.max.x)
            } else {
                (r.min.y, r.max.y)
            };
            (lo - wall.lo).abs() < 1e-6 && (hi - wall.hi).abs() < 1e-6
        };
        if full_side(&rects[i]) && full_side(&rects[j]) {
            continue;
        }
        let Some(h) = layout.rooms.get(host).cloned() else {
            continue;
        };
        if let Some(room) = layout.rooms.get_mut(alcove) {
            room.room_type = h.room_type;
            room.floor_rgb = h.floor_rgb;
            room.wall_rgb = h.wall_rgb;
        }
        used[host] = true;
        used[alcove] = true;
        layout.merged.push([i.min(j), i.max(j)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn layouts(n: usize) -> Vec<Layout> {
        let config = GeneratorConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..n * 4)
            .filter_map(|_| draw_layout(&mut rng, &config))
            .take(n)
            .collect()
    }

    #[test]
    fn rooms_tile_the_outline_without_overlap() {
        let all = layouts(200);
        assert_eq!(all.len(), 200, "too many rejected plans");
        for layout in &all {
            let area: f64 = layout.rooms.iter().map(|r| r.rect.area_m2()).sum();
            assert!((area - layout.bounds.area_m2()).abs() < 1e-6);
            for (i, a) in layout.rooms.iter().enumerate() {
                assert!(layout.bounds.expanded(1e-9).contains(a.rect.min));
                assert!(layout.bounds.expanded(1e-9).contains(a.rect.max));
                for b in &layout.rooms[i + 1..] {
                    assert!(!a.rect.expanded(-1e-6).overlaps(&b.rect));
                }
            }
        }
    }

    #[test]
    fn rooms_are_plausible_and_extents_bounded() {
        let config = GeneratorConfig::default();
        let mut hallways = 0;
        for layout in layouts(200) {
            let s = layout.bounds.size();
            assert!(s.x <= config.max_extent_m + 1e-9 && s.y <= config.max_extent_m + 1e-9);
            for room in &layout.rooms {
                let r = room.rect.size();
                if room.room_type == RoomType::Hallway {
                    hallways += 1;
                    let w = r.x.min(r.y);
                    assert!((1.4 - 1e-9..=2.0 + 1e-9).contains(&w), "hallway width {w}");
                } else {
                    assert!(r.x.min(r.y) >= 2.0 - 1e-9, "{:?} {r}", room.room_type);
                }
            }
            let types: Vec<_> = layout.rooms.iter().map(|r| r.room_type).collect();
            assert!(types.contains(&RoomType::LivingRoom) && types.contains(&RoomType::Kitchen));
        }
        assert!(hallways > 20, "hallways are too rare: {hallways}");
        let longest = layouts(200)
            .iter()
            .map(|l| l.bounds.size().max_element())
            .fold(0.0, f64::max);
        assert!(
            longest > 30.0,
            "the largest houses are only {longest} m long"
        );
    }

    #[test]
    fn room_types_respect_caps() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let types = draw_room_types(&mut rng, 12);
            assert_eq!(types.len(), 12);
            for t in RoomType::ALL {
                let n = types.iter().filter(|x| *x == t).count();
                assert!(n <= max_count(*t) || *t == RoomType::Bedroom, "{t:?} x{n}");
            }
        }
    }
}
