//! The built-in IIGN world.
//!
//! A faithful, fast, deterministic stand-in for the public Interactive Instance Goal Navigation
//! setting: procedural houses with same-category distractors ([`generator`]), a renderer
//! ([`render`]), navigation with sliding ([`navigation`]), geodesic distances ([`geodesic`]),
//! view points ([`viewpoints`]), episodes ([`episode`]) and the oracle ([`oracle`]).
//!
//! Frames: see `sain_types`; the world frame has `z` up and the floor at `z = 0`.

pub mod builder;
pub mod catalogue;
pub mod episode;

pub mod generator;
pub mod geodesic;
pub mod geometry;
pub mod habitat_frame;
pub mod house;
pub mod navgrid;
pub mod navigation;
pub mod oracle;
pub mod render;
pub mod topdown;
pub mod viewpoints;
pub mod visibility;
pub mod world;

pub use builder::HouseBuilder;
pub use catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
pub use geometry::{Footprint, Prism, Rect};
pub use house::{Annotation, Doorway, House, Object, ObjectId, Room, RoomId, Solid, SolidOwner};
