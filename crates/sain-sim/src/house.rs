//! The house data model: rooms, walls, doorways and furnished objects with annotations.
//!
//! Everything here is ground truth: the world, the oracle, the built-in perception backend and
//! the evaluation may read it; the agent never does.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
use crate::geometry::{Footprint, Prism, Rect};

/// Index of a room in [`House::rooms`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RoomId(pub u32);

/// Instance id of an object: its index in [`House::objects`] plus one. Zero is reserved for
/// "no object" (walls, floor, ceiling, nothing) in instance-id images.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ObjectId(pub u32);

impl ObjectId {
    /// Index of this object in [`House::objects`].
    pub fn index(self) -> usize {
        (self.0 as usize).saturating_sub(1)
    }
}

/// A room: an axis-aligned rectangle of the floor plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Room {
    /// Its id.
    pub id: RoomId,
    /// Its type.
    pub room_type: RoomType,
    /// Floor area between the wall centre lines, world frame, metres.
    pub rect: Rect,
    /// Colour of its floor.
    pub floor_rgb: [u8; 3],
    /// Colour of its walls, seen from inside.
    pub wall_rgb: [u8; 3],
}

/// An opening in a wall between two rooms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Doorway {
    /// The two rooms it joins.
    pub rooms: [RoomId; 2],
    /// Centre of the opening on the wall centre line, world frame, metres.
    pub centre_m: DVec2,
    /// Clear width of the opening, metres.
    pub width_m: f64,
    /// Whether the wall runs along x (the doorway is crossed moving along y).
    pub wall_along_x: bool,
    /// Height of the opening; the wall above it is a lintel. `None` for a full-height opening.
    pub lintel_height_m: Option<f64>,
}

/// What a solid belongs to, for the instance-id buffer and for colouring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "id", rename_all = "snake_case")]
pub enum SolidOwner {
    /// A wall or lintel (instance id 0).
    Wall,
    /// Part of an object.
    Object(ObjectId),
}

/// A solid block of the scene: a vertical prism with a colour and a surface pattern.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Solid {
    /// Geometry.
    pub prism: Prism,
    /// Base colour.
    pub rgb: [u8; 3],
    /// Surface pattern.
    pub texture: Texture,
    /// Owner.
    pub owner: SolidOwner,
}

/// Per-object annotations, like the public benchmark's (kept by the oracle, never shown to
/// the agent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Annotation {
    /// Object category.
    pub category: Category,
    /// Type of the room the object stands in.
    pub room_type: RoomType,
    /// Main colour, as the catalogue names it (the bin the generator drew).
    pub colour: Colour,
    /// The 8-bit sRGB paint of the object's main surface (the catalogue colour varied per
    /// instance), before lighting; `None` in hand-made houses, where it is the catalogue's
    /// reference value ([`Annotation::paint_rgb`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paint: Option<[u8; 3]>,
    /// Surface pattern.
    pub texture: Texture,
    /// Main material.
    pub material: Material,
    /// Overall shape.
    pub shape: Shape,
    /// Size class.
    pub size: SizeClass,
    /// Where in the room it is, e.g. "against the north wall", "in the corner".
    pub placement: String,
    /// Categories of the nearest other objects, nearest first.
    pub nearby: Vec<Category>,
    /// A one-line caption.
    pub caption: String,
}

impl Annotation {
    /// The sRGB paint of the main surface: [`Annotation::paint`], or the catalogue colour's
    /// reference value.
    pub fn paint_rgb(&self) -> [u8; 3] {
        self.paint.unwrap_or_else(|| self.colour.rgb())
    }
}

/// A furnished object instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// Instance id (1-based).
    pub id: ObjectId,
    /// The room it stands in.
    pub room: RoomId,
    /// Solid parts (a table is a top and legs); all owned by this object.
    pub parts: Vec<Solid>,
    /// Axis-aligned bounding box, minimum corner, world frame, metres.
    pub bbox_min_m: DVec3,
    /// Axis-aligned bounding box, maximum corner, world frame, metres.
    pub bbox_max_m: DVec3,
    /// Annotations.
    pub annotation: Annotation,
}

impl Object {
    /// Centre of the bounding box, world frame, metres.
    pub fn centre_m(&self) -> DVec3 {
        (self.bbox_min_m + self.bbox_max_m) * 0.5
    }

    /// Floor-plane bounding rectangle.
    pub fn footprint_bounds(&self) -> Rect {
        Rect {
            min: self.bbox_min_m.truncate(),
            max: self.bbox_max_m.truncate(),
        }
    }

    /// Distance on the floor plane from `p` to the nearest part footprint, metres.
    pub fn floor_distance_to(&self, p: DVec2) -> f64 {
        self.parts
            .iter()
            .map(|s| s.prism.footprint.distance_to(p))
            .fold(f64::INFINITY, f64::min)
    }
}

/// A whole house: the ground truth of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct House {
    /// The seed it was generated from.
    pub seed: u64,
    /// Outer bounds of the floor plan (wall centre lines), metres.
    pub bounds: Rect,
    /// Height of the ceiling above the floor, metres.
    pub ceiling_height_m: f64,
    /// Thickness of every wall, metres.
    pub wall_thickness_m: f64,
    /// Rooms; `rooms[i].id == RoomId(i)`.
    pub rooms: Vec<Room>,
    /// Openings between rooms.
    pub doorways: Vec<Doorway>,
    /// Wall and lintel solids (owner [`SolidOwner::Wall`]).
    pub walls: Vec<Solid>,
    /// Objects; `objects[i].id == ObjectId(i + 1)`.
    pub objects: Vec<Object>,
}

impl House {
    /// The room containing `p`, if any (points on a wall centre line belong to the first room
    /// listed).
    pub fn room_at(&self, p: DVec2) -> Option<&Room> {
        self.rooms.iter().find(|r| r.rect.contains(p))
    }

    /// The object with this instance id.
    pub fn object(&self, id: ObjectId) -> Option<&Object> {
        self.objects.get(id.index()).filter(|o| o.id == id)
    }

    /// The room with this id.
    pub fn room(&self, id: RoomId) -> Option<&Room> {
        self.rooms.get(id.0 as usize)
    }

    /// Every solid of the scene: walls first, then object parts.
    pub fn solids(&self) -> impl Iterator<Item = &Solid> {
        self.walls
            .iter()
            .chain(self.objects.iter().flat_map(|o| o.parts.iter()))
    }

    /// Objects of one category.
    pub fn objects_of(&self, category: Category) -> impl Iterator<Item = &Object> {
        self.objects
            .iter()
            .filter(move |o| o.annotation.category == category)
    }

    /// Whether the solid's footprint is taller than `z_m` at its bottom, i.e. whether a body
    /// from the floor up to `body_height_m` collides with it.
    pub fn blocks_body(solid: &Solid, body_height_m: f64) -> bool {
        solid.prism.z_min_m < body_height_m && solid.prism.z_max_m > 0.0
    }

    /// Footprints of all solids a body of `body_height_m` collides with.
    pub fn obstacle_footprints(&self, body_height_m: f64) -> Vec<Footprint> {
        self.solids()
            .filter(|s| Self::blocks_body(s, body_height_m))
            .map(|s| s.prism.footprint)
            .collect()
    }
}
