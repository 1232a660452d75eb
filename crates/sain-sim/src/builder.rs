//! Assembles a [`House`] from room rectangles, doorways and objects; builds the walls.
//!
//! Used by the procedural generator and by tests that need a hand-made scene.

use glam::{DVec2, DVec3};

use crate::catalogue::RoomType;
use crate::catalogue::Texture;
use crate::geometry::{Footprint, Prism, Rect};
use crate::house::{Doorway, House, Object, ObjectId, Room, RoomId, Solid, SolidOwner};

/// Colour of the wall solids themselves (the renderer tints them per room).
pub const WALL_RGB: [u8; 3] = [225, 222, 214];

/// Builds a house step by step.
#[derive(Debug, Clone)]
pub struct HouseBuilder {
    house: House,
}

impl HouseBuilder {
    /// A house with no rooms yet. `bounds` is the outline on the wall centre lines.
    pub fn new(seed: u64, bounds: Rect, ceiling_height_m: f64, wall_thickness_m: f64) -> Self {
        Self {
            house: House {
                seed,
                bounds,
                ceiling_height_m,
                wall_thickness_m,
                rooms: Vec::new(),
                doorways: Vec::new(),
                walls: Vec::new(),
                objects: Vec::new(),
            },
        }
    }

    /// The seed the house was built from.
    pub fn seed(&self) -> u64 {
        self.house.seed
    }

    /// Adds a room and returns its id.
    pub fn add_room(
        &mut self,
        room_type: RoomType,
        rect: Rect,
        floor_rgb: [u8; 3],
        wall_rgb: [u8; 3],
    ) -> RoomId {
        let id = RoomId(self.house.rooms.len() as u32);
        self.house.rooms.push(Room {
            id,
            room_type,
            rect,
            floor_rgb,
            wall_rgb,
        });
        id
    }

    /// Adds a doorway.
    pub fn add_doorway(&mut self, doorway: Doorway) {
        self.house.doorways.push(doorway);
    }

    /// The rooms added so far.
    pub fn rooms(&self) -> &[Room] {
        &self.house.rooms
    }

    /// The objects added so far.
    pub fn objects(&self) -> &[Object] {
        &self.house.objects
    }

    /// Adds an object from its parts (their owner is overwritten) and returns its id. The
    /// bounding box is computed from the parts.
    pub fn add_object(
        &mut self,
        room: RoomId,
        mut parts: Vec<Solid>,
        annotation: crate::house::Annotation,
    ) -> ObjectId {
        let id = ObjectId(self.house.objects.len() as u32 + 1);
        let mut min = DVec3::splat(f64::INFINITY);
        let mut max = DVec3::splat(f64::NEG_INFINITY);
        for part in &mut parts {
            part.owner = SolidOwner::Object(id);
            let b = part.prism.footprint.bounds();
            min = min.min(b.min.extend(part.prism.z_min_m));
            max = max.max(b.max.extend(part.prism.z_max_m));
        }
        if parts.is_empty() {
            min = DVec3::ZERO;
            max = DVec3::ZERO;
        }
        self.house.objects.push(Object {
            id,
            room,
            parts,
            bbox_min_m: min,
            bbox_max_m: max,
            annotation,
        });
        id
    }

    /// Mutable access to an added object (e.g. to fill in annotations that need the others).
    pub fn object_mut(&mut self, id: ObjectId) -> Option<&mut Object> {
        self.house.objects.get_mut(id.index())
    }

    /// Builds the walls along every room edge, leaving the doorways open, and returns the house.
    pub fn build(mut self) -> House {
        self.house.walls = build_walls(&self.house);
        self.house
    }
}

/// One wall line: a coordinate and the covered intervals along the other axis.
struct WallLine {
    /// `true`: the line is `y = coord` and runs along x.
    along_x: bool,
    coord: f64,
    intervals: Vec<(f64, f64)>,
}

const EPS: f64 = 1e-6;

fn build_walls(house: &House) -> Vec<Solid> {
    let mut lines: Vec<WallLine> = Vec::new();
    let mut push = |along_x: bool, coord: f64, a: f64, b: f64| {
        if let Some(line) = lines
            .iter_mut()
            .find(|l| l.along_x == along_x && (l.coord - coord).abs() < EPS)
        {
            line.intervals.push((a.min(b), a.max(b)));
        } else {
            lines.push(WallLine {
                along_x,
                coord,
                intervals: vec![(a.min(b), a.max(b))],
            });
        }
    };
    for room in &house.rooms {
        let r = room.rect;
        push(true, r.min.y, r.min.x, r.max.x);
        push(true, r.max.y, r.min.x, r.max.x);
        push(false, r.min.x, r.min.y, r.max.y);
        push(false, r.max.x, r.min.y, r.max.y);
    }
    let half = house.wall_thickness_m / 2.0;
    let mut walls = Vec::new();
    for line in &mut lines {
        let merged = merge_intervals(&mut line.intervals);
        let doors: Vec<&Doorway> = house
            .doorways
            .iter()
            .filter(|d| {
                d.wall_along_x == line.along_x
                    && (if line.along_x {
                        d.centre_m.y
                    } else {
                        d.centre_m.x
                    } - line.coord)
                        .abs()
                        < 1e-3
            })
            .collect();
        for (start, end) in merged {
            // Pieces of wall as (from, to, extend_at_from, extend_at_to).
            let mut cuts: Vec<(f64, f64)> = doors
                .iter()
                .map(|d| {
                    let c = if line.along_x {
                        d.centre_m.x
                    } else {
                        d.centre_m.y
                    };
                    (c - d.width_m / 2.0, c + d.width_m / 2.0)
                })
                .filter(|(a, b)| *b > start && *a < end)
                .collect();
            cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut cursor = start;
            let mut cursor_is_end = true;
            let mut pieces = Vec::new();
            for (a, b) in &cuts {
                if *a > cursor + EPS {
                    pieces.push((cursor, *a, cursor_is_end, false));
                }
                cursor = cursor.max(*b);
                cursor_is_end = false;
            }
            if end > cursor + EPS {
                pieces.push((cursor, end, cursor_is_end, true));
            }
            for (a, b, ext_a, ext_b) in pieces {
                let a = if ext_a { a - half } else { a };
                let b = if ext_b { b + half } else { b };
                walls.push(wall_solid(
                    line.along_x,
                    line.coord,
                    a,
                    b,
                    half,
                    0.0,
                    house.ceiling_height_m,
                ));
            }
            for door in &doors {
                if let Some(lintel) = door.lintel_height_m {
                    let c = if line.along_x {
                        door.centre_m.x
                    } else {
                        door.centre_m.y
                    };
                    if c > start && c < end && lintel < house.ceiling_height_m {
                        walls.push(wall_solid(
                            line.along_x,
                            line.coord,
                            c - door.width_m / 2.0,
                            c + door.width_m / 2.0,
                            half,
                            lintel,
                            house.ceiling_height_m,
                        ));
                    }
                }
            }
        }
    }
    walls
}

fn wall_solid(along_x: bool, coord: f64, a: f64, b: f64, half: f64, z0: f64, z1: f64) -> Solid {
    let rect = if along_x {
        Rect::from_corners(DVec2::new(a, coord - half), DVec2::new(b, coord + half))
    } else {
        Rect::from_corners(DVec2::new(coord - half, a), DVec2::new(coord + half, b))
    };
    Solid {
        prism: Prism {
            footprint: Footprint::Rect(rect),
            z_min_m: z0,
            z_max_m: z1,
        },
        rgb: WALL_RGB,
        texture: Texture::Smooth,
        owner: SolidOwner::Wall,
    }
}

fn merge_intervals(intervals: &mut [(f64, f64)]) -> Vec<(f64, f64)> {
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in intervals.iter() {
        match out.last_mut() {
            Some(last) if a <= last.1 + EPS => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Test scenes shared by the world's unit tests and benchmarks.
pub mod fixtures {
    use super::*;
    use crate::catalogue::{Category, Colour, Material, Shape, SizeClass};
    use crate::house::Annotation;

    /// A plain annotation for hand-made objects.
    pub fn annotation(category: Category, room_type: RoomType, colour: Colour) -> Annotation {
        Annotation {
            category,
            room_type,
            colour,
            paint: None,
            texture: Texture::Smooth,
            material: Material::Wood,
            shape: Shape::Rectangular,
            size: SizeClass::Medium,
            placement: "in the middle of the room".into(),
            nearby: Vec::new(),
            caption: format!("a {} {}", colour.name(), category.name()),
        }
    }

    /// A box-shaped solid on the floor.
    pub fn box_solid(rect: Rect, z_min_m: f64, z_max_m: f64, colour: Colour) -> Solid {
        Solid {
            prism: Prism {
                footprint: Footprint::Rect(rect),
                z_min_m,
                z_max_m,
            },
            rgb: colour.rgb(),
            texture: Texture::Smooth,
            owner: SolidOwner::Wall,
        }
    }

    /// One empty rectangular room of `width_m` x `depth_m` with its corner at the origin.
    pub fn empty_room(width_m: f64, depth_m: f64) -> HouseBuilder {
        let rect = Rect::from_corners(DVec2::ZERO, DVec2::new(width_m, depth_m));
        let mut b = HouseBuilder::new(0, rect, 2.5, 0.1);
        b.add_room(RoomType::LivingRoom, rect, [150, 120, 90], [220, 220, 210]);
        b
    }

    /// Two rooms side by side along x (each `room_m` square), joined by a 1 m doorway in the
    /// middle of the shared wall at `x = room_m`.
    pub fn two_rooms(room_m: f64) -> HouseBuilder {
        let bounds = Rect::from_corners(DVec2::ZERO, DVec2::new(2.0 * room_m, room_m));
        let mut b = HouseBuilder::new(0, bounds, 2.5, 0.1);
        let a = b.add_room(
            RoomType::LivingRoom,
            Rect::from_corners(DVec2::ZERO, DVec2::new(room_m, room_m)),
            [150, 120, 90],
            [220, 220, 210],
        );
        let k = b.add_room(
            RoomType::Kitchen,
            Rect::from_corners(DVec2::new(room_m, 0.0), DVec2::new(2.0 * room_m, room_m)),
            [200, 200, 200],
            [230, 230, 200],
        );
        b.add_doorway(Doorway {
            rooms: [a, k],
            centre_m: DVec2::new(room_m, room_m / 2.0),
            width_m: 1.0,
            wall_along_x: false,
            lintel_height_m: Some(2.1),
        });
        b
    }

    /// `empty_room` with a 1 m cube in the middle, `Category::Cabinet`.
    pub fn room_with_cube(width_m: f64, depth_m: f64) -> House {
        let mut b = empty_room(width_m, depth_m);
        let centre = DVec2::new(width_m / 2.0, depth_m / 2.0);
        b.add_object(
            RoomId(0),
            vec![box_solid(
                Rect::from_centre_size(centre, DVec2::ONE),
                0.0,
                1.0,
                Colour::Red,
            )],
            annotation(Category::Cabinet, RoomType::LivingRoom, Colour::Red),
        );
        b.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_room_has_four_closed_walls() {
        let house = fixtures::empty_room(4.0, 3.0).build();
        assert_eq!(house.walls.len(), 4);
        // The corners are covered: the point just outside a corner lies inside some wall.
        let corner = DVec2::new(-0.04, -0.04);
        assert!(house
            .walls
            .iter()
            .any(|w| w.prism.footprint.distance_to(corner) == 0.0));
    }

    #[test]
    fn doorway_leaves_a_gap_and_a_lintel() {
        let house = fixtures::two_rooms(4.0).build();
        let door_centre = DVec2::new(4.0, 2.0);
        let full_height: Vec<_> = house
            .walls
            .iter()
            .filter(|w| w.prism.z_min_m == 0.0)
            .collect();
        assert!(full_height
            .iter()
            .all(|w| w.prism.footprint.distance_to(door_centre) > 0.4));
        let lintels: Vec<_> = house
            .walls
            .iter()
            .filter(|w| w.prism.z_min_m > 0.0)
            .collect();
        assert_eq!(lintels.len(), 1);
        assert_eq!(lintels[0].prism.footprint.distance_to(door_centre), 0.0);
        // The wall next to the doorway is still there.
        assert!(full_height
            .iter()
            .any(|w| w.prism.footprint.distance_to(DVec2::new(4.0, 1.0)) == 0.0));
    }

    #[test]
    fn objects_get_ids_and_bounds() {
        let house = fixtures::room_with_cube(4.0, 4.0);
        assert_eq!(house.objects.len(), 1);
        let o = &house.objects[0];
        assert_eq!(o.id, ObjectId(1));
        assert_eq!(house.object(ObjectId(1)).map(|o| o.id), Some(ObjectId(1)));
        assert!(house.object(ObjectId(0)).is_none());
        assert!((o.centre_m() - DVec3::new(2.0, 2.0, 0.5)).length() < 1e-12);
        assert!(o
            .parts
            .iter()
            .all(|p| p.owner == SolidOwner::Object(ObjectId(1))));
    }
}
