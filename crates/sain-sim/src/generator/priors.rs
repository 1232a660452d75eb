//! Room-type priors: which furniture groups a room of each type gets, how likely and how many.

use crate::catalogue::{Category, RoomType};

/// Where a group goes in its room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Style {
    /// Back against a wall, anywhere along it.
    Wall,
    /// Back against a wall and one side against the adjacent wall.
    Corner,
    /// Free-standing, near the middle of the room.
    Middle,
    /// Hanging on a wall (thin slab between 0.9 and 1.8 m).
    Mounted,
}

/// A furniture group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Item {
    /// One object.
    Single(Category, Style),
    /// A table with chairs around it.
    DiningSet(Style),
    /// A bed against a wall with nightstands beside it.
    BedSet,
    /// A desk against a wall with a chair in front.
    DeskSet,
    /// A sofa against a wall, often with a coffee table in front.
    SofaSet,
}

impl Item {
    /// Whether this group can contain an object of `category`.
    pub(super) fn contains(self, category: Category) -> bool {
        match self {
            Item::Single(c, _) => c == category,
            Item::DiningSet(_) => matches!(category, Category::Table | Category::Chair),
            Item::BedSet => matches!(category, Category::Bed | Category::Nightstand),
            Item::DeskSet => matches!(category, Category::Desk | Category::Chair),
            Item::SofaSet => matches!(category, Category::Sofa | Category::CoffeeTable),
        }
    }
}

/// One line of a room prior: an item, its chance and how many times it is tried.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Prior {
    /// The group.
    pub item: Item,
    /// Chance that the room gets it at all.
    pub probability: f64,
    /// Fewest copies when it is chosen.
    pub min: u8,
    /// Most copies when it is chosen.
    pub max: u8,
}

const fn p(item: Item, probability: f64, min: u8, max: u8) -> Prior {
    Prior {
        item,
        probability,
        min,
        max,
    }
}

use Category as C;
use Item::{BedSet, DeskSet, DiningSet, Single, SofaSet};
use Style::{Corner, Middle, Mounted, Wall};

const LIVING: &[Prior] = &[
    p(SofaSet, 1.0, 1, 1),
    p(Single(C::Armchair, Corner), 0.6, 1, 2),
    p(Single(C::Tv, Mounted), 0.75, 1, 1),
    p(Single(C::Bookshelf, Wall), 0.5, 1, 1),
    p(Single(C::Cabinet, Wall), 0.4, 1, 1),
    p(Single(C::Table, Corner), 0.25, 1, 1),
    p(Single(C::Plant, Corner), 0.8, 1, 2),
    p(Single(C::Lamp, Corner), 0.6, 1, 1),
    p(Single(C::Picture, Mounted), 0.85, 1, 2),
];
const KITCHEN: &[Prior] = &[
    p(Single(C::Refrigerator, Corner), 0.95, 1, 1),
    p(Single(C::Oven, Wall), 0.9, 1, 1),
    p(Single(C::Sink, Wall), 0.95, 1, 1),
    p(Single(C::Cabinet, Wall), 0.9, 1, 3),
    p(DiningSet(Wall), 0.4, 1, 1),
    p(Single(C::Stool, Wall), 0.4, 1, 2),
    p(Single(C::Plant, Corner), 0.3, 1, 1),
    p(Single(C::Picture, Mounted), 0.3, 1, 1),
];
const BEDROOM: &[Prior] = &[
    p(BedSet, 1.0, 1, 1),
    p(Single(C::Wardrobe, Corner), 0.8, 1, 1),
    p(Single(C::Dresser, Wall), 0.55, 1, 1),
    p(DeskSet, 0.2, 1, 1),
    p(Single(C::Armchair, Corner), 0.15, 1, 1),
    p(Single(C::Chair, Corner), 0.3, 1, 1),
    p(Single(C::Lamp, Corner), 0.35, 1, 1),
    p(Single(C::Plant, Corner), 0.3, 1, 1),
    p(Single(C::Mirror, Mounted), 0.3, 1, 1),
    p(Single(C::Picture, Mounted), 0.6, 1, 2),
    p(Single(C::Tv, Mounted), 0.2, 1, 1),
];
const BATHROOM: &[Prior] = &[
    p(Single(C::Bathtub, Corner), 0.65, 1, 1),
    p(Single(C::Toilet, Wall), 1.0, 1, 1),
    p(Single(C::Sink, Wall), 1.0, 1, 1),
    p(Single(C::Mirror, Mounted), 0.9, 1, 1),
    p(Single(C::Cabinet, Wall), 0.35, 1, 1),
    p(Single(C::WashingMachine, Wall), 0.1, 1, 1),
    p(Single(C::Plant, Corner), 0.2, 1, 1),
];
const DINING: &[Prior] = &[
    p(DiningSet(Middle), 1.0, 1, 1),
    p(Single(C::Cabinet, Wall), 0.6, 1, 1),
    p(Single(C::Bookshelf, Wall), 0.2, 1, 1),
    p(Single(C::Plant, Corner), 0.6, 1, 2),
    p(Single(C::Lamp, Corner), 0.3, 1, 1),
    p(Single(C::Picture, Mounted), 0.8, 1, 2),
];
const OFFICE: &[Prior] = &[
    p(DeskSet, 1.0, 1, 1),
    p(Single(C::Bookshelf, Wall), 0.9, 1, 2),
    p(Single(C::Cabinet, Wall), 0.5, 1, 1),
    p(Single(C::Armchair, Corner), 0.3, 1, 1),
    p(Single(C::Plant, Corner), 0.5, 1, 1),
    p(Single(C::Lamp, Corner), 0.5, 1, 1),
    p(Single(C::Picture, Mounted), 0.5, 1, 1),
];
const HALLWAY: &[Prior] = &[
    p(Single(C::Cabinet, Wall), 0.3, 1, 1),
    p(Single(C::Plant, Corner), 0.6, 1, 2),
    p(Single(C::Lamp, Corner), 0.2, 1, 1),
    p(Single(C::Mirror, Mounted), 0.3, 1, 1),
    p(Single(C::Picture, Mounted), 0.9, 1, 3),
];
const LAUNDRY: &[Prior] = &[
    p(Single(C::WashingMachine, Wall), 1.0, 1, 2),
    p(Single(C::Cabinet, Wall), 0.8, 1, 2),
    p(Single(C::Sink, Wall), 0.5, 1, 1),
    p(Single(C::Bookshelf, Wall), 0.3, 1, 1),
];
const STORAGE: &[Prior] = &[
    p(Single(C::Cabinet, Corner), 0.9, 1, 3),
    p(Single(C::Bookshelf, Wall), 0.6, 1, 2),
    p(Single(C::Wardrobe, Wall), 0.3, 1, 1),
    p(Single(C::Stool, Corner), 0.2, 1, 1),
];

/// The prior of a room type, largest groups first.
pub(super) fn room_prior(room_type: RoomType) -> &'static [Prior] {
    match room_type {
        RoomType::LivingRoom => LIVING,
        RoomType::Kitchen => KITCHEN,
        RoomType::Bedroom => BEDROOM,
        RoomType::Bathroom => BATHROOM,
        RoomType::DiningRoom => DINING,
        RoomType::Office => OFFICE,
        RoomType::Hallway => HALLWAY,
        RoomType::Laundry => LAUNDRY,
        RoomType::Storage => STORAGE,
    }
}

/// The group to add when a room of `room_type` needs one more `category` (a distractor):
/// the prior's own single item if it has one, otherwise a group holding the category, and a
/// lone chair or table where the prior only has them in sets.
pub(super) fn extra_item(category: Category, room_type: RoomType) -> Option<Item> {
    let prior = room_prior(room_type);
    if let Some(line) = prior
        .iter()
        .find(|l| matches!(l.item, Single(c, _) if c == category))
    {
        return Some(line.item);
    }
    let in_group = prior.iter().any(|l| l.item.contains(category));
    match category {
        C::Chair if in_group => Some(Single(C::Chair, Corner)),
        C::Table if in_group => Some(Single(C::Table, Corner)),
        C::Nightstand if in_group => Some(Single(C::Nightstand, Wall)),
        C::CoffeeTable if in_group => Some(Single(C::CoffeeTable, Middle)),
        _ => prior
            .iter()
            .find(|l| l.item.contains(category))
            .map(|l| l.item),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priors_follow_room_types() {
        assert!(room_prior(RoomType::Bedroom)
            .iter()
            .any(|l| l.item.contains(C::Bed)));
        assert!(room_prior(RoomType::Bathroom)
            .iter()
            .any(|l| l.item.contains(C::Toilet)));
        assert!(!room_prior(RoomType::Bathroom)
            .iter()
            .any(|l| l.item.contains(C::Bed)));
        for t in RoomType::ALL {
            for l in room_prior(*t) {
                assert!(l.min >= 1 && l.max >= l.min && (0.0..=1.0).contains(&l.probability));
            }
        }
    }

    #[test]
    fn extra_items_for_distractors() {
        assert_eq!(
            extra_item(C::Chair, RoomType::DiningRoom),
            Some(Single(C::Chair, Corner))
        );
        assert_eq!(extra_item(C::Bed, RoomType::Bedroom), Some(BedSet));
        assert_eq!(
            extra_item(C::Plant, RoomType::Hallway),
            Some(Single(C::Plant, Corner))
        );
        assert_eq!(extra_item(C::Toilet, RoomType::Kitchen), None);
    }
}
