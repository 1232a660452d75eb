//! Doorways: shared walls between rooms, a random spanning tree over them (hallway and
//! living-room walls first) plus a few extra doors, so every room is reachable.

use glam::DVec2;
use rand::Rng;

use super::layout::Layout;
use super::GeneratorConfig;
use crate::catalogue::RoomType;
use crate::geometry::Rect;
use crate::house::{Doorway, RoomId};

/// A wall segment shared by two rooms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SharedWall {
    /// The two rooms (indices into the layout).
    pub rooms: [usize; 2],
    /// Whether the wall runs along x (it lies on `y = coord`).
    pub along_x: bool,
    /// The wall's fixed coordinate, metres.
    pub coord: f64,
    /// The shared interval along the wall, metres.
    pub lo: f64,
    /// End of the shared interval, metres.
    pub hi: f64,
}

const EPS: f64 = 1e-6;

/// Every pair of rectangles that share a wall segment of at least `min_len_m`.
pub(super) fn shared_walls(rects: &[Rect], min_len_m: f64) -> Vec<SharedWall> {
    let mut out = Vec::new();
    for (i, a) in rects.iter().enumerate() {
        for (j, b) in rects.iter().enumerate().skip(i + 1) {
            let mut push = |along_x: bool, coord: f64, lo: f64, hi: f64| {
                if hi - lo >= min_len_m {
                    out.push(SharedWall {
                        rooms: [i, j],
                        along_x,
                        coord,
                        lo,
                        hi,
                    });
                }
            };
            let (ylo, yhi) = (a.min.y.max(b.min.y), a.max.y.min(b.max.y));
            let (xlo, xhi) = (a.min.x.max(b.min.x), a.max.x.min(b.max.x));
            if (a.max.x - b.min.x).abs() < EPS {
                push(false, a.max.x, ylo, yhi);
            } else if (b.max.x - a.min.x).abs() < EPS {
                push(false, a.min.x, ylo, yhi);
            } else if (a.max.y - b.min.y).abs() < EPS {
                push(true, a.max.y, xlo, xhi);
            } else if (b.max.y - a.min.y).abs() < EPS {
                push(true, a.min.y, xlo, xhi);
            }
        }
    }
    out
}

/// Minimal union-find over room indices.
struct Components(Vec<usize>);

impl Components {
    fn root(&mut self, mut i: usize) -> usize {
        while let Some(&p) = self.0.get(i) {
            if p == i {
                break;
            }
            let gp = self.0.get(p).copied().unwrap_or(p);
            if let Some(slot) = self.0.get_mut(i) {
                *slot = gp;
            }
            i = p;
        }
        i
    }

    /// Joins the components of `a` and `b`; `false` when they already were one.
    fn join(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.root(a), self.root(b));
        if ra == rb {
            return false;
        }
        if let Some(slot) = self.0.get_mut(ra) {
            *slot = rb;
        }
        true
    }
}

/// A random spanning tree (randomised Kruskal): walls sorted by `(class, random key)`.
/// Returns the indices of the tree walls, or `None` if the rooms are not connected.
pub(super) fn spanning_tree<R: Rng>(
    rng: &mut R,
    room_count: usize,
    walls: &[SharedWall],
    class: impl Fn(&SharedWall) -> u8,
) -> Option<Vec<usize>> {
    let mut order: Vec<(u8, u64, usize)> = walls
        .iter()
        .enumerate()
        .map(|(i, w)| (class(w), rng.random::<u64>(), i))
        .collect();
    order.sort_unstable();
    let mut comps = Components((0..room_count).collect());
    let mut tree = Vec::new();
    for (_, _, i) in order {
        if let Some(w) = walls.get(i) {
            if comps.join(w.rooms[0], w.rooms[1]) {
                tree.push(i);
            }
        }
    }
    (tree.len() + 1 == room_count).then_some(tree)
}

fn open_plan(t: RoomType) -> bool {
    matches!(
        t,
        RoomType::LivingRoom | RoomType::DiningRoom | RoomType::Kitchen | RoomType::Hallway
    )
}

fn private(t: RoomType) -> bool {
    matches!(
        t,
        RoomType::Bathroom | RoomType::Laundry | RoomType::Storage
    )
}

/// Chooses the doorways of a plan; `None` when the rooms cannot all be joined.
pub(super) fn choose_doorways<R: Rng>(
    rng: &mut R,
    layout: &Layout,
    config: &GeneratorConfig,
) -> Option<Vec<Doorway>> {
    let margin_m = config.wall_thickness_m + config.door_end_margin_m;
    let min_len_m = config.door_width_m[0] + 2.0 * margin_m;
    let rects: Vec<Rect> = layout.rooms.iter().map(|r| r.rect).collect();
    let types: Vec<RoomType> = layout.rooms.iter().map(|r| r.room_type).collect();
    let type_of = |i: usize| types.get(i).copied().unwrap_or(RoomType::Storage);
    let walls = shared_walls(&rects, min_len_m);
    let tree = spanning_tree(rng, rects.len(), &walls, |w| {
        let [a, b] = w.rooms.map(type_of);
        if layout.merged.contains(&w.rooms) || a == RoomType::Hallway || b == RoomType::Hallway {
            0
        } else if a == RoomType::LivingRoom || b == RoomType::LivingRoom {
            1
        } else if private(a) || private(b) {
            3
        } else {
            2
        }
    })?;
    let mut doorways = Vec::new();
    for (i, wall) in walls.iter().enumerate() {
        let [a, b] = wall.rooms.map(type_of);
        // The whole wall is left out between the two parts of an L-shaped room, and often
        // between living room, dining room and kitchen.
        let wall_len_m = wall.hi - wall.lo - 2.0 * config.wall_thickness_m;
        // (Only walls longer than the widest passage, so that a left-out wall is always
        // wider than any doorway.)
        let no_wall = wall_len_m > config.open_passage_width_m[1] + 0.05
            && (layout.merged.contains(&wall.rooms)
                || (open_plan(a)
                    && open_plan(b)
                    && a != RoomType::Hallway
                    && b != RoomType::Hallway
                    && rng.random_bool(config.open_plan_probability)));
        if no_wall {
            let along = (wall.lo + wall.hi) / 2.0;
            doorways.push(Doorway {
                rooms: wall.rooms.map(|r| RoomId(r as u32)),
                centre_m: if wall.along_x {
                    DVec2::new(along, wall.coord)
                } else {
                    DVec2::new(wall.coord, along)
                },
                width_m: wall_len_m,
                wall_along_x: wall.along_x,
                lintel_height_m: None,
            });
            continue;
        }
        let in_tree = tree.contains(&i);
        if !in_tree && (private(a) || private(b) || !rng.random_bool(config.extra_door_probability))
        {
            continue;
        }
        let avail_m = wall.hi - wall.lo - 2.0 * margin_m;
        let [olo, ohi] = config.open_passage_width_m;
        let open = open_plan(a)
            && open_plan(b)
            && avail_m >= olo
            && rng.random_bool(config.open_passage_probability);
        let (wlo, whi) = if open {
            (olo, ohi.min(avail_m))
        } else {
            (config.door_width_m[0], config.door_width_m[1].min(avail_m))
        };
        if whi < wlo {
            continue;
        }
        let width_m = rng.random_range(wlo..=whi);
        let (clo, chi) = (
            wall.lo + margin_m + width_m / 2.0,
            wall.hi - margin_m - width_m / 2.0,
        );
        let along = if chi > clo {
            rng.random_range(clo..=chi)
        } else {
            clo
        };
        let centre_m = if wall.along_x {
            DVec2::new(along, wall.coord)
        } else {
            DVec2::new(wall.coord, along)
        };
        doorways.push(Doorway {
            rooms: wall.rooms.map(|r| RoomId(r as u32)),
            centre_m,
            width_m,
            wall_along_x: wall.along_x,
            lintel_height_m: (!open).then_some(config.lintel_height_m),
        });
    }
    Some(doorways)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::layout::draw_layout;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn shared_walls_of_three_rooms() {
        // [0,4]x[0,3] | [4,8]x[0,3], and [0,8]x[3,6] on top.
        let rects = [
            Rect::from_corners(DVec2::ZERO, DVec2::new(4.0, 3.0)),
            Rect::from_corners(DVec2::new(4.0, 0.0), DVec2::new(8.0, 3.0)),
            Rect::from_corners(DVec2::new(0.0, 3.0), DVec2::new(8.0, 6.0)),
        ];
        let walls = shared_walls(&rects, 1.0);
        assert_eq!(walls.len(), 3);
        assert!(walls
            .iter()
            .any(|w| w.rooms == [0, 1] && !w.along_x && w.coord == 4.0 && w.hi - w.lo == 3.0));
        assert!(walls
            .iter()
            .any(|w| w.rooms == [1, 2] && w.along_x && w.lo == 4.0 && w.hi == 8.0));
        assert_eq!(shared_walls(&rects, 3.5).len(), 2);
    }

    #[test]
    fn spanning_tree_respects_classes_and_detects_disconnection() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let wall = |a, b| SharedWall {
            rooms: [a, b],
            along_x: true,
            coord: 0.0,
            lo: 0.0,
            hi: 1.0,
        };
        let walls = [wall(0, 1), wall(1, 2), wall(0, 2)];
        // Class 0 for the walls touching room 2: both are chosen, the 0-1 wall is not.
        let tree = spanning_tree(&mut rng, 3, &walls, |w| u8::from(!w.rooms.contains(&2))).unwrap();
        assert_eq!(tree.len(), 2);
        assert!(!tree.contains(&0));
        assert!(spanning_tree(&mut rng, 4, &walls, |_| 0).is_none());
    }

    #[test]
    fn doorways_join_all_rooms_and_keep_away_from_wall_ends() {
        let config = GeneratorConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut open = 0;
        let mut no_wall = 0;
        let mut tested = 0;
        while tested < 100 {
            let Some(layout) = draw_layout(&mut rng, &config) else {
                continue;
            };
            let Some(doors) = choose_doorways(&mut rng, &layout, &config) else {
                continue;
            };
            tested += 1;
            let mut comps = Components((0..layout.rooms.len()).collect());
            for d in &doors {
                comps.join(d.rooms[0].0 as usize, d.rooms[1].0 as usize);
                let [a, b] = d.rooms.map(|r| layout.rooms[r.0 as usize].rect);
                // The opening lies within both rooms' edges, away from the ends.
                let margin = if d.width_m > 2.4 + 1e-9 {
                    config.wall_thickness_m - 1e-9
                } else {
                    config.wall_thickness_m + config.door_end_margin_m - 1e-9
                };
                for r in [a, b] {
                    let (lo, hi, c) = if d.wall_along_x {
                        (r.min.x, r.max.x, d.centre_m.x)
                    } else {
                        (r.min.y, r.max.y, d.centre_m.y)
                    };
                    assert!(
                        c - d.width_m / 2.0 >= lo + margin && c + d.width_m / 2.0 <= hi - margin,
                        "{d:?} {lo} {hi} {margin}"
                    );
                }
                match d.lintel_height_m {
                    Some(h) => {
                        assert_eq!(h, 2.1);
                        assert!((0.9..=1.2).contains(&d.width_m));
                    }
                    None if d.width_m > 2.4 + 1e-9 => {
                        // A left-out wall: the whole shared wall between the wall ends.
                        no_wall += 1;
                        let [ta, tb] = d.rooms.map(|r| layout.rooms[r.0 as usize].room_type);
                        let merged = layout.merged.contains(&d.rooms.map(|r| r.0 as usize));
                        assert!(merged || (open_plan(ta) && open_plan(tb)), "{ta:?} {tb:?}");
                    }
                    None => {
                        open += 1;
                        assert!((1.6..=2.4).contains(&d.width_m));
                    }
                }
            }
            let root = comps.root(0);
            assert!((0..layout.rooms.len()).all(|i| comps.root(i) == root));
        }
        assert!(open > 0);
        assert!(no_wall > 10, "walls are rarely left out: {no_wall}");
    }
}
