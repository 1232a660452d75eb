//! Annotation text: placement words (compass words in the world frame: north `+y`, east
//! `+x`), nearby objects and one-line captions.

use super::attributes::Attributes;
use super::compass::{corner_word, Dir};
use super::furnish::Relation;
use crate::catalogue::{Category, RoomType, Texture};
use crate::geometry::Rect;

/// An object counts as against a wall when its bounds are this close to the wall face.
const NEAR_WALL_M: f64 = 0.15;

/// Gap between two rectangles, metres (0 when they touch or overlap).
pub(super) fn rect_gap(a: &Rect, b: &Rect) -> f64 {
    let d = (a.min - b.max).max(b.min - a.max).max(glam::DVec2::ZERO);
    d.length()
}

/// Where an object is in its room: a relation to a neighbour if it has one, otherwise the
/// wall it hangs on, the corner or wall it stands against, or "in the middle of the room".
pub(super) fn placement(
    bounds: &Rect,
    inner: &Rect,
    relation: Relation,
    mounted_on: Option<Dir>,
) -> String {
    match relation {
        Relation::NextTo(c) => return format!("next to the {c}"),
        Relation::InFrontOf(c) => return format!("in front of the {c}"),
        Relation::Above(c) => return format!("above the {c}"),
        Relation::None => {}
    }
    if let Some(wall) = mounted_on {
        return format!("on the {} wall", wall.word());
    }
    let gap = |d: Dir| (d.side_of(inner) - d.side_of(bounds)).abs();
    let mut near: Vec<(f64, Dir)> = Dir::ALL
        .iter()
        .map(|&d| (gap(d), d))
        .filter(|(g, _)| *g <= NEAR_WALL_M)
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first = near.first().map(|n| n.1);
    let perpendicular = first.and_then(|f| near.iter().map(|n| n.1).find(|d| d.is_x() != f.is_x()));
    match (first, perpendicular) {
        (Some(a), Some(b)) => format!("in the {} corner", corner_word(a, b)),
        (Some(a), None) => format!("against the {} wall", a.word()),
        _ => "in the middle of the room".to_string(),
    }
}

/// Distinct categories of the nearest other objects of the room (by floor-plane gap between
/// bounds, nearest first, at most 3). `others` lists `(category, bounds)` in placement order;
/// ties keep that order.
pub(super) fn nearby(bounds: &Rect, others: &[(Category, Rect)]) -> Vec<Category> {
    let mut sorted: Vec<(f64, usize, Category)> = others
        .iter()
        .enumerate()
        .map(|(i, (c, r))| (rect_gap(bounds, r), i, *c))
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out: Vec<Category> = Vec::with_capacity(3);
    for (_, _, c) in sorted {
        if !out.contains(&c) {
            out.push(c);
            if out.len() == 3 {
                break;
            }
        }
    }
    out
}

/// A one-line caption, e.g. "A medium brown wooden rectangular table in the dining room,
/// in the middle of the room, near the chair."
pub(super) fn caption(
    category: Category,
    attrs: &Attributes,
    room_type: RoomType,
    placement: &str,
    relation: Relation,
    nearby: &[Category],
) -> String {
    let pattern = match attrs.texture {
        Texture::Striped | Texture::Checkered | Texture::Dotted => format!("{} ", attrs.texture),
        Texture::Smooth | Texture::WoodGrain => String::new(),
    };
    let near = match (relation, nearby.first()) {
        (Relation::None, Some(c)) => format!(", near the {c}"),
        _ => String::new(),
    };
    format!(
        "A {} {} {}{} {} {} in the {}, {}{}.",
        attrs.size,
        attrs.colour,
        pattern,
        attrs.material.adjective(),
        attrs.shape,
        category,
        room_type,
        placement,
        near
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::{Colour, Material, Shape, SizeClass};
    use glam::DVec2;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect::from_corners(DVec2::new(x0, y0), DVec2::new(x1, y1))
    }

    #[test]
    fn placement_words_follow_the_world_frame() {
        let inner = rect(0.0, 0.0, 5.0, 4.0);
        // Touching the top edge (+y): north.
        assert_eq!(
            placement(&rect(2.0, 3.5, 3.0, 3.96), &inner, Relation::None, None),
            "against the north wall"
        );
        assert_eq!(
            placement(&rect(4.5, 0.04, 4.96, 0.5), &inner, Relation::None, None),
            "in the south-east corner"
        );
        assert_eq!(
            placement(&rect(2.0, 1.5, 3.0, 2.5), &inner, Relation::None, None),
            "in the middle of the room"
        );
        assert_eq!(
            placement(
                &rect(0.0, 1.0, 0.03, 2.0),
                &inner,
                Relation::None,
                Some(Dir::West)
            ),
            "on the west wall"
        );
        assert_eq!(
            placement(
                &rect(0.0, 0.0, 1.0, 1.0),
                &inner,
                Relation::NextTo(Category::Bed),
                None
            ),
            "next to the bed"
        );
    }

    #[test]
    fn nearby_is_nearest_first_and_distinct() {
        let me = rect(0.0, 0.0, 1.0, 1.0);
        let others = [
            (Category::Lamp, rect(5.0, 0.0, 5.5, 0.5)),
            (Category::Chair, rect(1.2, 0.0, 1.6, 0.4)),
            (Category::Chair, rect(1.1, 0.5, 1.5, 0.9)),
            (Category::Table, rect(2.0, 0.0, 3.0, 1.0)),
            (Category::Plant, rect(8.0, 0.0, 8.5, 0.5)),
        ];
        assert_eq!(
            nearby(&me, &others),
            vec![Category::Chair, Category::Table, Category::Lamp]
        );
        assert!(nearby(&me, &[]).is_empty());
    }

    #[test]
    fn caption_mentions_the_attributes() {
        let attrs = Attributes {
            colour: Colour::Brown,
            material: Material::Wood,
            texture: Texture::WoodGrain,
            shape: Shape::Rectangular,
            size: SizeClass::Large,
        };
        let c = caption(
            Category::Table,
            &attrs,
            RoomType::DiningRoom,
            "in the middle of the room",
            Relation::None,
            &[Category::Chair],
        );
        assert_eq!(c, "A large brown wooden rectangular table in the dining room, in the middle of the room, near the chair.");
    }
}
