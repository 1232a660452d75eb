//! The world's vocabulary: room types, object categories and object attributes.
//!
//! These tables belong to the world generator. The agent never sees them; the built-in language
//! backend keeps its own, independently written lexicon.

use serde::{Deserialize, Serialize};

/// Declares a plain enum with snake_case names, a list of all values and `name()`.
macro_rules! named_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident => $text:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $name {
            $($(#[$vmeta])* $variant),+
        }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// Human-readable name, as used in annotations and answers.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }

            /// Parses the human-readable name (or the snake_case serde name).
            pub fn from_name(text: &str) -> Option<Self> {
                let t = text.trim().to_ascii_lowercase().replace('_', " ");
                Self::ALL.iter().copied().find(|v| v.name() == t)
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

named_enum! {
    /// The type of a room.
    RoomType {
        /// Living room.
        LivingRoom => "living room",
        /// Kitchen.
        Kitchen => "kitchen",
        /// Bedroom.
        Bedroom => "bedroom",
        /// Bathroom.
        Bathroom => "bathroom",
        /// Dining room.
        DiningRoom => "dining room",
        /// Office or study.
        Office => "office",
        /// Hallway or corridor.
        Hallway => "hallway",
        /// Laundry room.
        Laundry => "laundry room",
        /// Storage room.
        Storage => "storage room",
    }
}

named_enum! {
    /// An object category of the furniture catalogue.
    Category {
        /// Chair.
        Chair => "chair",
        /// Armchair.
        Armchair => "armchair",
        /// Stool.
        Stool => "stool",
        /// Table (dining or side table).
        Table => "table",
        /// Coffee table.
        CoffeeTable => "coffee table",
        /// Desk.
        Desk => "desk",
        /// Cabinet.
        Cabinet => "cabinet",
        /// Dresser (chest of drawers).
        Dresser => "dresser",
        /// Nightstand.
        Nightstand => "nightstand",
        /// Wardrobe.
        Wardrobe => "wardrobe",
        /// Bookshelf.
        Bookshelf => "bookshelf",
        /// Bed.
        Bed => "bed",
        /// Sofa.
        Sofa => "sofa",
        /// Toilet.
        Toilet => "toilet",
        /// Sink.
        Sink => "sink",
        /// Bathtub.
        Bathtub => "bathtub",
        /// Refrigerator.
        Refrigerator => "refrigerator",
        /// Oven.
        Oven => "oven",
        /// Washing machine.
        WashingMachine => "washing machine",
        /// Television.
        Tv => "tv",
        /// Potted plant.
        Plant => "plant",
        /// Framed picture on a wall.
        Picture => "picture",
        /// Mirror on a wall.
        Mirror => "mirror",
        /// Floor lamp.
        Lamp => "lamp",
    }
}

named_enum! {
    /// A colour name with a reference RGB value.
    Colour {
        /// White.
        White => "white",
        /// Black.
        Black => "black",
        /// Grey.
        Grey => "grey",
        /// Brown.
        Brown => "brown",
        /// Dark brown.
        DarkBrown => "dark brown",
        /// Beige.
        Beige => "beige",
        /// Red.
        Red => "red",
        /// Blue.
        Blue => "blue",
        /// Navy.
        Navy => "navy",
        /// Green.
        Green => "green",
        /// Yellow.
        Yellow => "yellow",
        /// Orange.
        Orange => "orange",
        /// Pink.
        Pink => "pink",
        /// Purple.
        Purple => "purple",
        /// Silver.
        Silver => "silver",
    }
}

impl Colour {
    /// Reference sRGB value of the colour.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Colour::White => [236, 236, 232],
            Colour::Black => [35, 35, 38],
            Colour::Grey => [128, 128, 128],
            Colour::Brown => [139, 94, 60],
            Colour::DarkBrown => [84, 54, 34],
            Colour::Beige => [215, 196, 158],
            Colour::Red => [190, 40, 40],
            Colour::Blue => [50, 90, 200],
            Colour::Navy => [30, 40, 100],
            Colour::Green => [60, 140, 60],
            Colour::Yellow => [225, 200, 50],
            Colour::Orange => [230, 130, 40],
            Colour::Pink => [230, 150, 180],
            Colour::Purple => [120, 60, 150],
            Colour::Silver => [192, 195, 200],
        }
    }
}

named_enum! {
    /// The main material of an object.
    Material {
        /// Wood.
        Wood => "wood",
        /// Metal.
        Metal => "metal",
        /// Plastic.
        Plastic => "plastic",
        /// Fabric.
        Fabric => "fabric",
        /// Leather.
        Leather => "leather",
        /// Glass.
        Glass => "glass",
        /// Ceramic.
        Ceramic => "ceramic",
        /// Marble.
        Marble => "marble",
        /// Wicker.
        Wicker => "wicker",
    }
}

impl Material {
    /// The adjective before a noun, in catalogue words ("wooden" for wood, else the name).
    pub fn adjective(self) -> &'static str {
        match self {
            Material::Wood => "wooden",
            other => other.name(),
        }
    }
}

named_enum! {
    /// The surface pattern of an object, drawn by the renderer.
    Texture {
        /// Smooth, one colour.
        Smooth => "smooth",
        /// Parallel stripes.
        Striped => "striped",
        /// Checkered squares.
        Checkered => "checkered",
        /// Wood grain.
        WoodGrain => "wood grain",
        /// Dots.
        Dotted => "dotted",
    }
}

named_enum! {
    /// The overall shape of an object.
    Shape {
        /// Rectangular.
        Rectangular => "rectangular",
        /// Square.
        Square => "square",
        /// Round.
        Round => "round",
        /// Tall and narrow.
        Tall => "tall",
        /// Low and wide.
        Low => "low",
    }
}

named_enum! {
    /// A coarse size class.
    SizeClass {
        /// Small.
        Small => "small",
        /// Medium.
        Medium => "medium",
        /// Large.
        Large => "large",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for c in Category::ALL {
            assert_eq!(Category::from_name(c.name()), Some(*c));
        }
        assert_eq!(
            Category::from_name("washing_machine"),
            Some(Category::WashingMachine)
        );
        assert_eq!(
            RoomType::from_name("Living Room"),
            Some(RoomType::LivingRoom)
        );
        assert_eq!(Colour::from_name("mauve"), None);
        assert!(Category::ALL.len() >= 20);
    }
}
