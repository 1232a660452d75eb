//! Plausible attribute sets per category (colour, material, texture, shape) and drawing them.

use rand::Rng;

use crate::catalogue::{Category, Colour, Material, Shape, SizeClass, Texture};

/// The drawn attributes of one object instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Attributes {
    /// Main colour.
    pub colour: Colour,
    /// Main material.
    pub material: Material,
    /// Surface pattern.
    pub texture: Texture,
    /// Overall shape.
    pub shape: Shape,
    /// Size class.
    pub size: SizeClass,
}

/// One material with the colours and textures that go with it (repeats weight a choice).
struct Finish {
    material: Material,
    colours: &'static [Colour],
    textures: &'static [Texture],
}

use Colour as C;
use Texture as T;

const WOOD: Finish = Finish {
    material: Material::Wood,
    colours: &[
        C::Brown,
        C::Brown,
        C::DarkBrown,
        C::DarkBrown,
        C::Beige,
        C::White,
        C::Black,
    ],
    textures: &[T::WoodGrain, T::WoodGrain, T::Smooth],
};
const METAL: Finish = Finish {
    material: Material::Metal,
    colours: &[C::Silver, C::Silver, C::Black, C::Grey, C::White],
    textures: &[T::Smooth],
};
const PLASTIC: Finish = Finish {
    material: Material::Plastic,
    colours: &[
        C::White,
        C::Black,
        C::Red,
        C::Blue,
        C::Green,
        C::Yellow,
        C::Orange,
        C::Grey,
    ],
    textures: &[T::Smooth, T::Smooth, T::Dotted],
};
const FABRIC: Finish = Finish {
    material: Material::Fabric,
    colours: &[
        C::Grey,
        C::Beige,
        C::Blue,
        C::Navy,
        C::Red,
        C::Green,
        C::Yellow,
        C::Pink,
        C::Purple,
        C::Brown,
        C::Orange,
    ],
    textures: &[T::Smooth, T::Smooth, T::Striped, T::Checkered, T::Dotted],
};
const LEATHER: Finish = Finish {
    material: Material::Leather,
    colours: &[C::Black, C::Brown, C::DarkBrown, C::White, C::Red],
    textures: &[T::Smooth],
};
const GLASS: Finish = Finish {
    material: Material::Glass,
    colours: &[C::Grey, C::White, C::Black],
    textures: &[T::Smooth],
};
const MARBLE: Finish = Finish {
    material: Material::Marble,
    colours: &[C::White, C::Grey, C::Black, C::Beige],
    textures: &[T::Smooth],
};
const BEDDING: Finish = Finish {
    material: Material::Fabric,
    colours: &[
        C::White,
        C::Grey,
        C::Beige,
        C::Blue,
        C::Navy,
        C::Pink,
        C::Green,
        C::Purple,
        C::Yellow,
    ],
    textures: &[T::Smooth, T::Striped, T::Checkered, T::Dotted],
};
const PORCELAIN: Finish = Finish {
    material: Material::Ceramic,
    colours: &[C::White, C::White, C::White, C::Beige, C::Grey],
    textures: &[T::Smooth],
};
const STEEL: Finish = Finish {
    material: Material::Metal,
    colours: &[C::Silver, C::Silver, C::Grey],
    textures: &[T::Smooth],
};
const APPLIANCE: Finish = Finish {
    material: Material::Metal,
    colours: &[C::Silver, C::White, C::White, C::Black, C::Grey],
    textures: &[T::Smooth],
};
const APPLIANCE_PLASTIC: Finish = Finish {
    material: Material::Plastic,
    colours: &[C::White, C::White, C::Grey, C::Silver],
    textures: &[T::Smooth],
};
const SCREEN_PLASTIC: Finish = Finish {
    material: Material::Plastic,
    colours: &[C::Black, C::Black, C::Grey, C::Silver, C::White],
    textures: &[T::Smooth],
};
const SCREEN_METAL: Finish = Finish {
    material: Material::Metal,
    colours: &[C::Black, C::Silver, C::Grey],
    textures: &[T::Smooth],
};
const POT_CERAMIC: Finish = Finish {
    material: Material::Ceramic,
    colours: &[C::Green],
    textures: &[T::Smooth, T::Dotted, T::Striped],
};
const POT_PLASTIC: Finish = Finish {
    material: Material::Plastic,
    colours: &[C::Green],
    textures: &[T::Smooth, T::Dotted],
};
const POT_WICKER: Finish = Finish {
    material: Material::Wicker,
    colours: &[C::Green],
    textures: &[T::Checkered, T::Smooth],
};
const ART_WOOD: Finish = Finish {
    material: Material::Wood,
    colours: &[
        C::Blue,
        C::Red,
        C::Yellow,
        C::Green,
        C::Orange,
        C::Purple,
        C::Pink,
        C::Navy,
        C::Beige,
    ],
    textures: &[T::Striped, T::Checkered, T::Dotted, T::Smooth],
};
const ART_METAL: Finish = Finish {
    material: Material::Metal,
    colours: &[
        C::Blue,
        C::Red,
        C::Yellow,
        C::Green,
        C::Orange,
        C::Purple,
        C::Black,
        C::White,
    ],
    textures: &[T::Striped, T::Checkered, T::Dotted, T::Smooth],
};
const MIRROR_GLASS: Finish = Finish {
    material: Material::Glass,
    colours: &[C::Silver],
    textures: &[T::Smooth],
};
const SHADE_FABRIC: Finish = Finish {
    material: Material::Fabric,
    colours: &[
        C::White,
        C::Beige,
        C::Beige,
        C::Yellow,
        C::Red,
        C::Blue,
        C::Green,
        C::Grey,
    ],
    textures: &[T::Smooth, T::Smooth, T::Striped, T::Dotted],
};
const SHADE_METAL: Finish = Finish {
    material: Material::Metal,
    colours: &[C::Black, C::Silver, C::White],
    textures: &[T::Smooth],
};
const WICKER: Finish = Finish {
    material: Material::Wicker,
    colours: &[C::Beige, C::Brown],
    textures: &[T::Checkered],
};

/// The finishes a category comes in.
fn finishes(category: Category) -> &'static [Finish] {
    match category {
        Category::Chair => &[WOOD, WOOD, METAL, PLASTIC, FABRIC, LEATHER],
        Category::Armchair => &[FABRIC, FABRIC, LEATHER, WICKER],
        Category::Stool => &[WOOD, METAL, PLASTIC],
        Category::Table => &[WOOD, WOOD, GLASS, MARBLE, METAL],
        Category::CoffeeTable => &[WOOD, WOOD, GLASS, MARBLE],
        Category::Desk => &[WOOD, WOOD, METAL, GLASS],
        Category::Cabinet => &[WOOD, WOOD, METAL, PLASTIC],
        Category::Dresser | Category::Nightstand | Category::Wardrobe => &[WOOD],
        Category::Bookshelf => &[WOOD, WOOD, METAL],
        Category::Bed => &[BEDDING],
        Category::Sofa => &[FABRIC, FABRIC, LEATHER],
        Category::Toilet => &[PORCELAIN],
        Category::Sink => &[PORCELAIN, STEEL, MARBLE],
        Category::Bathtub => &[PORCELAIN],
        Category::Refrigerator | Category::Oven => &[APPLIANCE],
        Category::WashingMachine => &[APPLIANCE, APPLIANCE_PLASTIC],
        Category::Tv => &[SCREEN_PLASTIC, SCREEN_METAL],
        Category::Plant => &[POT_CERAMIC, POT_PLASTIC, POT_WICKER],
        Category::Picture => &[ART_WOOD, ART_METAL],
        Category::Mirror => &[MIRROR_GLASS],
        Category::Lamp => &[SHADE_FABRIC, SHADE_METAL],
    }
}

/// The shapes a category comes in.
pub(super) fn shapes(category: Category) -> &'static [Shape] {
    use Shape as S;
    match category {
        Category::Chair => &[S::Square, S::Square, S::Tall],
        Category::Armchair => &[S::Square, S::Low],
        Category::Stool => &[S::Round, S::Square],
        Category::Table => &[S::Rectangular, S::Rectangular, S::Square, S::Round],
        Category::CoffeeTable => &[S::Rectangular, S::Round, S::Square],
        Category::Desk | Category::Bed | Category::Bathtub | Category::Tv => &[S::Rectangular],
        Category::Cabinet => &[S::Rectangular, S::Tall, S::Low],
        Category::Dresser => &[S::Rectangular, S::Low],
        Category::Nightstand => &[S::Square, S::Rectangular],
        Category::Wardrobe => &[S::Tall, S::Rectangular],
        Category::Bookshelf => &[S::Tall, S::Tall, S::Low],
        Category::Sofa => &[S::Rectangular, S::Low],
        Category::Toilet | Category::Sink => &[S::Round, S::Rectangular],
        Category::Refrigerator | Category::Lamp => &[S::Tall],
        Category::Oven | Category::WashingMachine => &[S::Square],
        Category::Plant => &[S::Round, S::Tall],
        Category::Picture => &[S::Rectangular, S::Square],
        Category::Mirror => &[S::Rectangular, S::Tall],
    }
}

fn choose<R: Rng, T: Copy>(rng: &mut R, items: &[T], fallback: T) -> T {
    if items.is_empty() {
        return fallback;
    }
    items
        .get(rng.random_range(0..items.len()))
        .copied()
        .unwrap_or(fallback)
}

/// The size class of a size parameter `s` in `[0, 1]`.
pub(super) fn size_class(s: f64) -> SizeClass {
    if s < 1.0 / 3.0 {
        SizeClass::Small
    } else if s < 2.0 / 3.0 {
        SizeClass::Medium
    } else {
        SizeClass::Large
    }
}

/// Draws material, colour and texture of `category` (shape and size are kept).
pub(super) fn redraw_finish<R: Rng>(rng: &mut R, category: Category, attrs: &mut Attributes) {
    let list = finishes(category);
    let Some(finish) = list.get(rng.random_range(0..list.len().max(1))) else {
        return;
    };
    attrs.material = finish.material;
    attrs.colour = choose(rng, finish.colours, Colour::Grey);
    attrs.texture = choose(rng, finish.textures, Texture::Smooth);
}

/// Draws another colour of the same material for `category` (texture and material kept
/// where the material's finish allows it).
pub(super) fn redraw_colour<R: Rng>(rng: &mut R, category: Category, attrs: &mut Attributes) {
    let Some(finish) = finishes(category)
        .iter()
        .find(|f| f.material == attrs.material && f.textures.contains(&attrs.texture))
    else {
        return;
    };
    attrs.colour = choose(rng, finish.colours, attrs.colour);
}

/// Draws all attributes of `category` with size parameter `s` in `[0, 1]`.
pub(super) fn draw_attributes<R: Rng>(rng: &mut R, category: Category, s: f64) -> Attributes {
    let mut attrs = Attributes {
        colour: Colour::Grey,
        material: Material::Wood,
        texture: Texture::Smooth,
        shape: choose(rng, shapes(category), Shape::Rectangular),
        size: size_class(s),
    };
    redraw_finish(rng, category, &mut attrs);
    attrs
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn attributes_are_plausible() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            for &c in Category::ALL {
                let s = rng.random_range(0.0..1.0);
                let a = draw_attributes(&mut rng, c, s);
                assert!(shapes(c).contains(&a.shape));
                if a.texture == Texture::WoodGrain {
                    assert_eq!(a.material, Material::Wood, "{c:?}");
                }
                match c {
                    Category::Toilet => assert_eq!(a.material, Material::Ceramic),
                    Category::Plant => assert_eq!(a.colour, Colour::Green),
                    Category::Bed => assert_eq!(a.material, Material::Fabric),
                    Category::Mirror => assert_eq!(a.material, Material::Glass),
                    _ => {}
                }
            }
        }
    }

    #[test]
    fn size_classes_split_the_unit_interval() {
        assert_eq!(size_class(0.1), SizeClass::Small);
        assert_eq!(size_class(0.5), SizeClass::Medium);
        assert_eq!(size_class(0.9), SizeClass::Large);
    }
}
