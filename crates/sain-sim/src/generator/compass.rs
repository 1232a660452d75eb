//! Compass directions of the world frame (north is `+y`, east is `+x`) and the four
//! axis-aligned facings of furniture.

use glam::DVec2;

use crate::geometry::Rect;

/// One of the four axis directions, counter-clockwise from east.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Dir {
    /// `+x`.
    East,
    /// `+y`.
    North,
    /// `-x`.
    West,
    /// `-y`.
    South,
}

impl Dir {
    /// All four, counter-clockwise from east.
    pub(super) const ALL: [Dir; 4] = [Dir::East, Dir::North, Dir::West, Dir::South];

    fn index(self) -> usize {
        match self {
            Dir::East => 0,
            Dir::North => 1,
            Dir::West => 2,
            Dir::South => 3,
        }
    }

    /// Unit vector in the world frame.
    pub(super) fn vec(self) -> DVec2 {
        match self {
            Dir::East => DVec2::X,
            Dir::North => DVec2::Y,
            Dir::West => DVec2::NEG_X,
            Dir::South => DVec2::NEG_Y,
        }
    }

    /// This direction turned counter-clockwise by `quarter_turns` x 90 degrees.
    pub(super) fn turned(self, quarter_turns: u8) -> Dir {
        Dir::ALL[(self.index() + quarter_turns as usize) % 4]
    }

    /// The opposite direction.
    pub(super) fn opposite(self) -> Dir {
        self.turned(2)
    }

    /// The direction to the right of someone facing `self` (clockwise by 90 degrees).
    pub(super) fn right(self) -> Dir {
        self.turned(3)
    }

    /// Whether the direction runs along x.
    pub(super) fn is_x(self) -> bool {
        matches!(self, Dir::East | Dir::West)
    }

    /// Compass word.
    pub(super) fn word(self) -> &'static str {
        match self {
            Dir::East => "east",
            Dir::North => "north",
            Dir::West => "west",
            Dir::South => "south",
        }
    }

    /// Coordinate of the side of `rect` that lies in this direction.
    pub(super) fn side_of(self, rect: &Rect) -> f64 {
        match self {
            Dir::East => rect.max.x,
            Dir::North => rect.max.y,
            Dir::West => rect.min.x,
            Dir::South => rect.min.y,
        }
    }
}

/// Corner word for two perpendicular directions, north/south first ("north-east").
pub(super) fn corner_word(a: Dir, b: Dir) -> &'static str {
    let ns = if a.is_x() { b } else { a };
    let ew = if a.is_x() { a } else { b };
    match (ns, ew) {
        (Dir::North, Dir::East) => "north-east",
        (Dir::North, Dir::West) => "north-west",
        (Dir::South, Dir::East) => "south-east",
        (Dir::South, Dir::West) => "south-west",
        _ => "",
    }
}

/// A furniture frame: the centre of the object's back edge and the direction its front faces.
/// Local coordinates: `u` to the right of the facing, `v` forward from the back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Frame {
    /// Centre of the back edge, world frame, metres.
    pub origin: DVec2,
    /// Direction the front faces.
    pub facing: Dir,
}

impl Frame {
    /// World point of local `(u, v)`.
    pub(super) fn point(&self, u: f64, v: f64) -> DVec2 {
        self.origin + self.facing.right().vec() * u + self.facing.vec() * v
    }

    /// World rectangle of the local box `[u0, u1] x [v0, v1]`.
    pub(super) fn rect(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Rect {
        Rect::from_corners(self.point(u0, v0), self.point(u1, v1))
    }

    /// The frame of a child placed at local `(u, v)` and turned by `quarter_turns`.
    pub(super) fn child(&self, u: f64, v: f64, quarter_turns: u8) -> Frame {
        Frame {
            origin: self.point(u, v),
            facing: self.facing.turned(quarter_turns),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_and_right() {
        assert_eq!(Dir::North.right(), Dir::East);
        assert_eq!(Dir::East.right(), Dir::South);
        assert_eq!(Dir::South.opposite(), Dir::North);
        assert_eq!(Dir::West.turned(1), Dir::South);
        assert_eq!(corner_word(Dir::East, Dir::North), "north-east");
        assert_eq!(corner_word(Dir::South, Dir::West), "south-west");
    }

    #[test]
    fn frame_maps_local_boxes() {
        // Facing south from a back edge at y = 5: the box extends to smaller y.
        let f = Frame {
            origin: DVec2::new(2.0, 5.0),
            facing: Dir::South,
        };
        let r = f.rect(-0.5, 0.5, 0.0, 1.0);
        assert!((r.min - DVec2::new(1.5, 4.0)).length() < 1e-12);
        assert!((r.max - DVec2::new(2.5, 5.0)).length() < 1e-12);
        let c = f.child(0.0, 1.0, 2);
        assert_eq!(c.facing, Dir::North);
        assert!((c.origin - DVec2::new(2.0, 4.0)).length() < 1e-12);
    }
}
