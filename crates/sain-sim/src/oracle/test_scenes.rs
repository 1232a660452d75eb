//! Hand-made houses shared by the oracle's tests.

use glam::DVec2;

use crate::builder::fixtures;
use crate::catalogue::{Category, Colour, Material, RoomType, Shape, SizeClass, Texture};
use crate::geometry::Rect;
use crate::house::{House, ObjectId, RoomId};

/// The two-room fixture (living room `x < 4`, kitchen `x > 4`, doorway at `(4, 2)`) with:
/// 1. the target: a small round striped red wooden chair in the kitchen corner at `(6.5, 0.5)`,
///    next to a sofa;
/// 2. a distractor: a large square checkered blue metal chair in the living room at `(2, 3.5)`,
///    next to a table;
/// 3. a green sofa at `(7, 1.6)` in the kitchen;
/// 4. a brown table at `(1, 3.5)` in the living room.
pub(crate) fn two_chairs() -> (House, ObjectId, ObjectId) {
    let mut b = fixtures::two_rooms(4.0);
    let kitchen = RoomId(1);
    let living = RoomId(0);
    let mut target_ann = fixtures::annotation(Category::Chair, RoomType::Kitchen, Colour::Red);
    target_ann.material = Material::Wood;
    target_ann.shape = Shape::Round;
    target_ann.size = SizeClass::Small;
    target_ann.texture = Texture::Striped;
    target_ann.placement = "in the corner".into();
    target_ann.nearby = vec![Category::Sofa];
    let target = b.add_object(
        kitchen,
        vec![fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(6.5, 0.5), DVec2::splat(0.5)),
            0.0,
            0.9,
            Colour::Red,
        )],
        target_ann,
    );
    let mut other_ann = fixtures::annotation(Category::Chair, RoomType::LivingRoom, Colour::Blue);
    other_ann.material = Material::Metal;
    other_ann.shape = Shape::Square;
    other_ann.size = SizeClass::Large;
    other_ann.texture = Texture::Checkered;
    other_ann.placement = "against the north wall".into();
    other_ann.nearby = vec![Category::Table];
    let distractor = b.add_object(
        living,
        vec![fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(2.0, 3.5), DVec2::splat(0.5)),
            0.0,
            0.9,
            Colour::Blue,
        )],
        other_ann,
    );
    b.add_object(
        kitchen,
        vec![fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(7.0, 1.6), DVec2::new(1.6, 0.8)),
            0.0,
            0.8,
            Colour::Green,
        )],
        fixtures::annotation(Category::Sofa, RoomType::Kitchen, Colour::Green),
    );
    b.add_object(
        living,
        vec![fixtures::box_solid(
            Rect::from_centre_size(DVec2::new(1.0, 3.5), DVec2::splat(0.8)),
            0.0,
            0.75,
            Colour::Brown,
        )],
        fixtures::annotation(Category::Table, RoomType::LivingRoom, Colour::Brown),
    );
    (b.build(), target, distractor)
}
