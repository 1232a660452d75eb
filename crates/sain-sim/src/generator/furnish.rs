//! Furnishing: furniture groups from the room priors placed against walls, in corners, in the
//! middle of rooms or on walls, without overlaps, clear of doorways, and only where the room
//! stays traversable (checked on a coarse occupancy grid with inflated obstacles).

use glam::{DVec2, DVec3};
use rand::Rng;

use super::annotate;
use super::attributes::{draw_attributes, Attributes};
use super::compass::{Dir, Frame};
use super::grid::Grid;
use super::layout::Layout;
use super::models::{build_parts, draw_dims, local_bounds, wall_mounted, LocalPart, Tint};
use super::priors::{room_prior, Item, Style};
use super::GeneratorConfig;
use crate::builder::HouseBuilder;
use crate::catalogue::{Category, Colour, Material, RoomType, Shape, Texture};
use crate::geometry::{Prism, Rect};
use crate::house::{Annotation, Doorway, RoomId, Solid, SolidOwner};

/// How an object relates to a neighbour, for its placement words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Relation {
    /// Placement follows from the walls.
    None,
    /// Beside another object ("next to the bed").
    NextTo(Category),
    /// In front of another object ("in front of the sofa").
    InFrontOf(Category),
    /// On the wall above another object ("above the sink").
    Above(Category),
}

/// An object placed in the world, before colours and annotations are final.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Planned {
    /// Room index.
    pub room: usize,
    /// Category.
    pub category: Category,
    /// Attributes (the finish may be re-drawn for distractors).
    pub attrs: Attributes,
    /// Per-instance brightness factor.
    pub shade: f64,
    /// World prisms with their colouring.
    pub parts: Vec<(Prism, Tint)>,
    /// Floor-plane bounds of the parts.
    pub bounds: Rect,
    /// Relation to a neighbour.
    pub relation: Relation,
    /// The wall it hangs on, for wall-mounted objects.
    pub mounted_on: Option<Dir>,
    /// The direction its front faces.
    pub facing: Dir,
}

/// Per-room furnishing state.
#[derive(Debug, Clone)]
struct RoomState {
    room_type: RoomType,
    /// Floor inside the wall faces.
    inner: Rect,
    /// Zones kept free in front of doorways.
    keepouts: Vec<Rect>,
    /// Points just inside each doorway, where the traversal check starts.
    entries: Vec<DVec2>,
    /// Doorway openings as (wall, from, to) along the wall.
    openings: Vec<(Dir, f64, f64)>,
    /// Indices of the room's objects in [`Furnisher::objects`].
    objects: Vec<usize>,
    /// Occupancy with inflated obstacles.
    grid: Grid,
}

/// One member of a group, in the group's local frame.
#[derive(Debug, Clone)]
struct Member {
    category: Category,
    attrs: Attributes,
    shade: f64,
    parts: Vec<LocalPart>,
    u: f64,
    v: f64,
    turn: u8,
    relation: Relation,
}

/// A group of members occupying `[-width/2, width/2] x [0, depth]` in its local frame.
#[derive(Debug, Clone)]
struct Group {
    members: Vec<Member>,
    width: f64,
    depth: f64,
    style: Style,
}

/// Gap between floor furniture and walls, metres (wall-mounted slabs are thinner).
const WALL_GAP_M: f64 = 0.04;
/// Spacing kept between separate floor objects, metres.
const OBJECT_GAP_M: f64 = 0.03;
/// Occupancy grid cell, metres.
const CELL_M: f64 = 0.1;
/// Placement attempts per group.
const ATTEMPTS: usize = 14;
/// Every object must have a reachable cell within this distance of its bounds, metres.
const APPROACH_M: f64 = 0.8;
/// Share of the free floor that must be reachable from the doorways.
const MIN_REACHED_SHARE: f64 = 0.8;
/// Placement attempts for an object standing in front of a target to hide part of it.
const OCCLUDER_ATTEMPTS: usize = 24;
/// Gap between a target's front and an object placed to hide part of it, `[min, max]`,
/// metres.
const OCCLUDER_GAP_M: [f64; 2] = [0.1, 0.6];

/// Furnishes the rooms of one layout.
#[derive(Debug, Clone)]
pub(super) struct Furnisher {
    rooms: Vec<RoomState>,
    /// Every placed object, in placement order.
    pub objects: Vec<Planned>,
    inflate_m: f64,
}

/// Whether an item is a small, frequent one that clutter passes add again.
fn is_clutter(item: Item) -> bool {
    matches!(
        item,
        Item::Single(
            Category::Plant
                | Category::Lamp
                | Category::Picture
                | Category::Stool
                | Category::Chair
                | Category::Cabinet
                | Category::Mirror
                | Category::Nightstand,
            _
        )
    )
}

fn wall_of_doorway(room: &Rect, d: &Doorway) -> Option<(Dir, f64)> {
    let eps = 1e-6;
    if d.wall_along_x {
        if (d.centre_m.y - room.max.y).abs() < eps {
            Some((Dir::North, d.centre_m.x))
        } else if (d.centre_m.y - room.min.y).abs() < eps {
            Some((Dir::South, d.centre_m.x))
        } else {
            None
        }
    } else if (d.centre_m.x - room.max.x).abs() < eps {
        Some((Dir::East, d.centre_m.y))
    } else if (d.centre_m.x - room.min.x).abs() < eps {
        Some((Dir::West, d.centre_m.y))
    } else {
        None
    }
}

/// A point at `along` on the `wall` side of `rect`, moved `depth` into the rect.
fn wall_point(rect: &Rect, wall: Dir, along: f64, depth: f64) -> DVec2 {
    let side = wall.side_of(rect);
    let inward = wall.opposite().vec() * depth;
    if wall.is_x() {
        DVec2::new(side, along) + inward
    } else {
        DVec2::new(along, side) + inward
    }
}

/// The extent of `rect` along a wall in direction `wall` (x for north/south walls).
fn along_range(rect: &Rect, wall: Dir) -> (f64, f64) {
    if wall.is_x() {
        (rect.min.y, rect.max.y)
    } else {
        (rect.min.x, rect.max.x)
    }
}

fn union(a: Rect, b: Rect) -> Rect {
    Rect {
        min: a.min.min(b.min),
        max: a.max.max(b.max),
    }
}

fn inside(outer: &Rect, r: &Rect) -> bool {
    r.min.x >= outer.min.x - 1e-9
        && r.min.y >= outer.min.y - 1e-9
        && r.max.x <= outer.max.x + 1e-9
        && r.max.y <= outer.max.y + 1e-9
}

impl Furnisher {
    /// Empty rooms of `layout` with their doorways.
    pub(super) fn new(layout: &Layout, doorways: &[Doorway], config: &GeneratorConfig) -> Self {
        let inflate_m = config.walkway_half_width_m;
        let half_wall = config.wall_thickness_m / 2.0;
        let rooms = layout
            .rooms
            .iter()
            .enumerate()
            .map(|(index, room)| {
                let inner = room.rect.expanded(-half_wall);
                let mut grid = Grid::new(inner, CELL_M);
                grid.block_outside(inner.expanded(-inflate_m));
                let mut state = RoomState {
                    room_type: room.room_type,
                    inner,
                    keepouts: Vec::new(),
                    entries: Vec::new(),
                    openings: Vec::new(),
                    objects: Vec::new(),
                    grid,
                };
                for d in doorways
                    .iter()
                    .filter(|d| d.rooms.contains(&RoomId(index as u32)))
                {
                    let Some((wall, along)) = wall_of_doorway(&room.rect, d) else {
                        continue;
                    };
                    let half = d.width_m / 2.0;
                    state.openings.push((wall, along - half, along + half));
                    state.keepouts.push(Rect::from_corners(
                        wall_point(&inner, wall, along - half - 0.1, 0.0),
                        wall_point(&inner, wall, along + half + 0.1, config.door_clearance_m),
                    ));
                    state
                        .entries
                        .push(wall_point(&inner, wall, along, inflate_m + 0.1));
                }
                state
            })
            .collect();
        Self {
            rooms,
            objects: Vec::new(),
            inflate_m,
        }
    }

    /// Number of rooms.
    pub(super) fn room_count(&self) -> usize {
        self.rooms.len()
    }

    /// Type of room `index`.
    pub(super) fn room_type(&self, index: usize) -> Option<RoomType> {
        self.rooms.get(index).map(|r| r.room_type)
    }

    /// Furnishes every room from its prior: floor groups first, then wall-mounted objects;
    /// then `clutter_passes` more passes over the prior's small items ([`is_clutter`]).
    pub(super) fn furnish_rooms<R: Rng>(&mut self, rng: &mut R, clutter_passes: usize) {
        for pass in 0..=clutter_passes {
            self.furnish_pass(rng, pass > 0);
        }
    }

    fn furnish_pass<R: Rng>(&mut self, rng: &mut R, clutter_only: bool) {
        for index in 0..self.rooms.len() {
            let Some(room_type) = self.room_type(index) else {
                continue;
            };
            let mut floor = Vec::new();
            let mut mounted = Vec::new();
            for line in room_prior(room_type) {
                if clutter_only && !is_clutter(line.item) {
                    continue;
                }
                if !rng.random_bool(line.probability) {
                    continue;
                }
                let copies = rng.random_range(line.min..=line.max);
                let list = if matches!(line.item, Item::Single(_, Style::Mounted)) {
                    &mut mounted
                } else {
                    &mut floor
                };
                list.extend(std::iter::repeat_n(line.item, copies as usize));
            }
            for item in floor.into_iter().chain(mounted) {
                self.place_item(rng, index, item);
            }
        }
    }

    /// Draws a group for `item` and tries to place it in room `index`.
    pub(super) fn place_item<R: Rng>(&mut self, rng: &mut R, index: usize, item: Item) -> bool {
        let room_type = self.room_type(index);
        let group = build_group(rng, item, room_type);
        self.place_group(rng, index, &group)
    }

    fn place_group<R: Rng>(&mut self, rng: &mut R, index: usize, group: &Group) -> bool {
        for attempt in 0..ATTEMPTS {
            let Some(room) = self.rooms.get(index) else {
                return false;
            };
            let placed = if group.style == Style::Mounted {
                self.mounted_candidate(rng, room, group, attempt)
            } else {
                floor_candidate(rng, room, group)
                    .and_then(|frame| self.check_floor(room, group, frame))
            };
            if let Some((planned, grid)) = placed {
                self.commit(index, planned, grid);
                return true;
            }
        }
        false
    }

    /// Adds placed objects to room `index`, with the room's updated occupancy grid.
    fn commit(&mut self, index: usize, planned: Vec<Planned>, grid: Option<Grid>) {
        let first = self.objects.len();
        if let Some(room) = self.rooms.get_mut(index) {
            if let Some(grid) = grid {
                room.grid = grid;
            }
            room.objects.extend(first..first + planned.len());
        }
        self.objects.extend(planned.into_iter().map(|mut p| {
            p.room = index;
            p
        }));
    }

    /// Tries to stand one object of `occluders` in front of the floor object `index`, its
    /// back to it, 0.1-0.6 m from its front (or another side) and off-centre along it, or on
    /// the way from it to the middle of the room, so that it hides part of the object from the room (the object stays approachable: the usual traversal check
    /// applies). The new object is "in front of" it. `true` when one was placed.
    pub(super) fn hide_partly<R: Rng>(
        &mut self,
        rng: &mut R,
        index: usize,
        occluders: &[Category],
    ) -> bool {
        let Some(target) = self.objects.get(index) else {
            return false;
        };
        if target.mounted_on.is_some() || occluders.is_empty() {
            return false;
        }
        let (room_index, facing, bounds, category) =
            (target.room, target.facing, target.bounds, target.category);
        let room_type = self.room_type(room_index);
        for attempt in 0..OCCLUDER_ATTEMPTS {
            let Some(&occluder) = occluders.get(rng.random_range(0..occluders.len())) else {
                return false;
            };
            let mut group = build_group(rng, Item::Single(occluder, Style::Middle), room_type);
            if group.style == Style::Mounted {
                continue;
            }
            if let Some(m) = group.members.first_mut() {
                m.relation = Relation::InFrontOf(category);
            }
            let Some(room) = self.rooms.get(room_index) else {
                return false;
            };
            let gap = rng.random_range(OCCLUDER_GAP_M[0]..=OCCLUDER_GAP_M[1]);
            let frame = if attempt % 3 != 2 {
                // Before its front (or, when that is taken, another side), off-centre.
                let facing = if attempt < 3 {
                    facing
                } else {
                    Dir::ALL[rng.random_range(0..4)]
                };
                let (lo, hi) = along_range(&bounds, facing);
                let along = rng.random_range(lo..=hi.max(lo));
                let front = facing.side_of(&bounds) + facing.vec().dot(DVec2::ONE) * gap;
                let origin = if facing.is_x() {
                    DVec2::new(front, along)
                } else {
                    DVec2::new(along, front)
                };
                Frame { origin, facing }
            } else {
                // Between it and the middle of the room, where most views come from.
                let towards = room.inner.centre() - bounds.centre();
                let Some(unit) = towards.try_normalize() else {
                    continue;
                };
                let facing = Dir::ALL
                    .into_iter()
                    .max_by(|a, b| a.vec().dot(unit).total_cmp(&b.vec().dot(unit)))
                    .unwrap_or(facing);
                let reach = (bounds.size().max_element() / 2.0 + gap).min(towards.length());
                Frame {
                    origin: bounds.centre() + unit * reach,
                    facing,
                }
            };
            if let Some((planned, grid)) = self.check_floor(room, &group, frame) {
                self.commit(room_index, planned, grid);
                return true;
            }
        }
        false
    }

    /// The world objects of `group` in `frame`.
    fn realise(group: &Group, frame: Frame) -> Vec<Planned> {
        group
            .members
            .iter()
            .map(|m| {
                let f = frame.child(m.u, m.v, m.turn);
                let parts: Vec<(Prism, Tint)> =
                    m.parts.iter().map(|p| (p.prism(&f), p.tint)).collect();
                let bounds = parts
                    .iter()
                    .map(|(p, _)| p.footprint.bounds())
                    .reduce(union)
                    .unwrap_or(Rect::from_corners(f.origin, f.origin));
                Planned {
                    room: 0,
                    category: m.category,
                    attrs: m.attrs,
                    shade: m.shade,
                    parts,
                    bounds,
                    relation: m.relation,
                    mounted_on: None,
                    facing: f.facing,
                }
            })
            .collect()
    }

    /// Validates a floor placement; returns the objects and the updated grid.
    fn check_floor(
        &self,
        room: &RoomState,
        group: &Group,
        frame: Frame,
    ) -> Option<(Vec<Planned>, Option<Grid>)> {
        let planned = Self::realise(group, frame);
        for p in &planned {
            if !inside(&room.inner.expanded(-WALL_GAP_M + 1e-6), &p.bounds)
                || room.keepouts.iter().any(|k| k.overlaps(&p.bounds))
                || room.objects.iter().any(|&i| {
                    self.objects.get(i).is_some_and(|o| {
                        o.mounted_on.is_none()
                            && o.bounds.expanded(OBJECT_GAP_M).overlaps(&p.bounds)
                    })
                })
            {
                return None;
            }
        }
        let mut grid = room.grid.clone();
        for p in &planned {
            grid.block_rect(p.bounds.expanded(self.inflate_m));
        }
        let extra: Vec<Rect> = planned.iter().map(|p| p.bounds).collect();
        self.traversable(room, &grid, &extra)
            .then_some((planned, Some(grid)))
    }

    /// Whether the doorways are joined, most free floor is reachable, and every object of the
    /// room (and every rectangle of `extra`) can be approached.
    fn traversable(&self, room: &RoomState, grid: &Grid, extra: &[Rect]) -> bool {
        let start = match room.entries.first() {
            Some(p) => grid.cell_of(*p),
            None => grid.nearest_free(room.inner.centre()),
        };
        let Some(start) = start else {
            return false;
        };
        let reached = grid.flood(start);
        let entries_ok = room.entries.iter().all(|p| {
            grid.cell_of(*p)
                .is_some_and(|c| reached.get(c) == Some(&true))
        });
        if !entries_ok {
            return false;
        }
        let count = reached.iter().filter(|r| **r).count();
        if (count as f64) < MIN_REACHED_SHARE * grid.free_count() as f64 {
            return false;
        }
        let near = |r: &Rect| grid.any_reached_in(&reached, r.expanded(APPROACH_M));
        room.objects
            .iter()
            .filter_map(|&i| self.objects.get(i))
            .all(|o| near(&o.bounds))
            && extra.iter().all(near)
    }

    /// For a tv: the wall opposite the room's sofa and the sofa's centre along it.
    fn sofa_view(&self, room: &RoomState, group: &Group) -> Option<(Dir, f64)> {
        if group.members.first()?.category != Category::Tv {
            return None;
        }
        let sofa = room
            .objects
            .iter()
            .filter_map(|&i| self.objects.get(i))
            .find(|o| o.category == Category::Sofa)?;
        let wall = sofa.facing;
        let (a, b) = along_range(&sofa.bounds, wall);
        Some((wall, (a + b) / 2.0))
    }

    fn mounted_candidate<R: Rng>(
        &self,
        rng: &mut R,
        room: &RoomState,
        group: &Group,
        attempt: usize,
    ) -> Option<(Vec<Planned>, Option<Grid>)> {
        let random_wall = Dir::ALL[rng.random_range(0..4)];
        // A tv first tries the wall facing the sofa, centred on it.
        let facing_sofa = (attempt < ATTEMPTS / 2)
            .then(|| self.sofa_view(room, group))
            .flatten();
        let wall = facing_sofa.map_or(random_wall, |(w, _)| w);
        let (lo, hi) = along_range(&room.inner, wall);
        let half = group.width / 2.0;
        let (tlo, thi) = (lo + 0.15 + half, hi - 0.15 - half);
        if tlo > thi {
            return None;
        }
        let near_wall = |o: &Planned| {
            let side = wall.side_of(&room.inner);
            let face = wall.side_of(&o.bounds);
            o.mounted_on.is_none() && (side - face).abs() < 0.12
        };
        let span_of = |r: &Rect| along_range(r, wall);
        // Early attempts centre the object above a low piece of furniture on that wall.
        let anchors: Vec<f64> = room
            .objects
            .iter()
            .filter_map(|&i| self.objects.get(i))
            .filter(|o| near_wall(o))
            .map(|o| {
                let (a, b) = span_of(&o.bounds);
                (a + b) / 2.0
            })
            .filter(|t| (tlo..=thi).contains(t))
            .collect();
        let t = if let Some((_, t)) = facing_sofa {
            (t + rng.random_range(-0.25..=0.25) * attempt as f64).clamp(tlo, thi)
        } else if attempt < ATTEMPTS / 2 && !anchors.is_empty() {
            anchors.get(rng.random_range(0..anchors.len())).copied()?
        } else {
            rng.random_range(tlo..=thi)
        };
        let frame = Frame {
            origin: wall_point(&room.inner, wall, t, 0.0),
            facing: wall.opposite(),
        };
        let mut planned = Self::realise(group, frame);
        let p = planned.first_mut()?;
        p.mounted_on = Some(wall);
        let z_min = p
            .parts
            .iter()
            .map(|(q, _)| q.z_min_m)
            .fold(f64::INFINITY, f64::min);
        let (a, b) = (t - half, t + half);
        let overlaps = |x: f64, y: f64, margin: f64| x < b + margin && a - margin < y;
        if room
            .openings
            .iter()
            .any(|&(w, x, y)| w == wall && overlaps(x, y, 0.1))
        {
            return None;
        }
        let mut above: Option<(f64, Category)> = None;
        for o in room.objects.iter().filter_map(|&i| self.objects.get(i)) {
            let (x, y) = span_of(&o.bounds);
            if o.mounted_on == Some(wall) && overlaps(x, y, 0.15) {
                return None;
            }
            if near_wall(o) && overlaps(x, y, 0.0) {
                let top = o.parts.iter().map(|(q, _)| q.z_max_m).fold(0.0, f64::max);
                if top > z_min - 0.05 {
                    return None;
                }
                let shared = b.min(y) - a.max(x);
                if above.is_none_or(|(s, _)| shared > s) {
                    above = Some((shared, o.category));
                }
            }
        }
        if let Some((_, category)) = above {
            p.relation = Relation::Above(category);
        }
        let bounds = [p.bounds];
        self.traversable(room, &room.grid, &bounds)
            .then_some((planned, None))
    }

    /// Colours, annotations and solids of every object, added to `builder`.
    pub(super) fn finish(&self, builder: &mut HouseBuilder) {
        let seed = builder.seed();
        for (i, p) in self.objects.iter().enumerate() {
            let base_paint = instance_paint(p.attrs.colour.rgb(), seed, i);
            let Some(room) = self.rooms.get(p.room) else {
                continue;
            };
            let others: Vec<(Category, Rect)> = room
                .objects
                .iter()
                .filter(|&&j| j != i)
                .filter_map(|&j| self.objects.get(j))
                .map(|o| (o.category, o.bounds))
                .collect();
            let nearby = annotate::nearby(&p.bounds, &others);
            let placement = annotate::placement(&p.bounds, &room.inner, p.relation, p.mounted_on);
            let caption = annotate::caption(
                p.category,
                &p.attrs,
                room.room_type,
                &placement,
                p.relation,
                &nearby,
            );
            let annotation = Annotation {
                category: p.category,
                room_type: room.room_type,
                colour: p.attrs.colour,
                paint: Some(scale(base_paint, p.shade)),
                texture: p.attrs.texture,
                material: p.attrs.material,
                shape: p.attrs.shape,
                size: p.attrs.size,
                placement,
                nearby,
                caption,
            };
            let parts = p
                .parts
                .iter()
                .map(|(prism, tint)| Solid {
                    prism: *prism,
                    rgb: part_rgb(p.category, &p.attrs, base_paint, p.shade, *tint),
                    texture: if *tint == Tint::Primary {
                        p.attrs.texture
                    } else {
                        Texture::Smooth
                    },
                    owner: SolidOwner::Wall,
                })
                .collect();
            builder.add_object(RoomId(p.room as u32), parts, annotation);
        }
    }
}

fn scale(rgb: [u8; 3], f: f64) -> [u8; 3] {
    rgb.map(|c| (c as f64 * f).round().clamp(0.0, 255.0) as u8)
}

/// Largest change of an instance's paint from its catalogue colour: lightness (L*), chroma
/// (relative) and hue (degrees). Two "red" chairs are seldom the same red.
const PAINT_JITTER: (f32, f32, f32) = (5.0, 0.15, 8.0);

/// The paint of object `index` of the house built from `seed`: its catalogue colour `reference`
/// varied in CIELAB by [`PAINT_JITTER`], from a stream of its own (so the rest of the house is
/// drawn as without it).
fn instance_paint(reference: [u8; 3], seed: u64, index: usize) -> [u8; 3] {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
        seed ^ 0x7061_696e_7400_0000 ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let (dl, dc, dh) = PAINT_JITTER;
    let lab = sain_types::LabColour::from_srgb8(reference);
    let hue = rng.random_range(-dh..=dh).to_radians();
    let (sin, cos) = hue.sin_cos();
    let chroma = 1.0 + rng.random_range(-dc..=dc);
    sain_types::LabColour {
        l: (lab.l + rng.random_range(-dl..=dl)).clamp(0.0, 100.0),
        a: (lab.a * cos - lab.b * sin) * chroma,
        b: (lab.a * sin + lab.b * cos) * chroma,
    }
    .to_srgb8()
}

/// The colour of a part from the object's attributes and the paint of its main surface
/// (`primary`, before the instance's `shade`).
fn part_rgb(
    category: Category,
    attrs: &Attributes,
    primary: [u8; 3],
    shade: f64,
    tint: Tint,
) -> [u8; 3] {
    match tint {
        Tint::Primary => scale(primary, shade),
        Tint::Dark => scale(primary, 0.62 * shade),
        Tint::Fixed(rgb) => rgb,
        Tint::Secondary => {
            let light_metal = [175, 177, 182];
            let rgb = match (category, attrs.material) {
                (Category::Plant, Material::Ceramic) => [176, 96, 62],
                (Category::Plant, Material::Plastic) => [70, 70, 72],
                (Category::Plant, _) => [190, 160, 110],
                (Category::Picture, Material::Wood) => [105, 72, 45],
                (Category::Picture, _) => light_metal,
                (Category::Sink, Material::Metal) => [150, 110, 75],
                (Category::Sink, _) => [228, 226, 220],
                (Category::Bed, _) => [115, 80, 52],
                (_, Material::Wood) => scale(primary, 0.72),
                (_, Material::Metal) => match attrs.colour {
                    Colour::Silver | Colour::White | Colour::Grey => [55, 55, 60],
                    _ => light_metal,
                },
                (_, Material::Glass) => light_metal,
                (_, Material::Marble) => [60, 60, 62],
                (_, Material::Plastic) => scale(primary, 0.7),
                (_, Material::Ceramic) => scale(primary, 0.85),
                (_, Material::Fabric | Material::Leather | Material::Wicker) => [85, 60, 40],
            };
            scale(rgb, shade)
        }
    }
}

/// A candidate frame for a floor group in `room`, following the group's style.
fn floor_candidate<R: Rng>(rng: &mut R, room: &RoomState, group: &Group) -> Option<Frame> {
    let inner = room.inner;
    let g = WALL_GAP_M;
    match group.style {
        Style::Wall | Style::Corner => {
            let wall = Dir::ALL[rng.random_range(0..4)];
            let (lo, hi) = along_range(&inner, wall);
            let across = if wall.is_x() {
                inner.size().x
            } else {
                inner.size().y
            };
            if group.depth + 2.0 * g > across {
                return None;
            }
            // Along-wall centre range; `u` runs along the wall.
            let (tlo, thi) = (lo + g + group.width / 2.0, hi - g - group.width / 2.0);
            if tlo > thi {
                return None;
            }
            let t = if group.style == Style::Corner {
                if rng.random_bool(0.5) {
                    tlo
                } else {
                    thi
                }
            } else {
                rng.random_range(tlo..=thi)
            };
            Some(Frame {
                origin: wall_point(&inner, wall, t, g),
                facing: wall.opposite(),
            })
        }
        Style::Middle | Style::Mounted => {
            let facing = Dir::ALL[rng.random_range(0..4)];
            let size = if facing.is_x() {
                DVec2::new(group.depth, group.width)
            } else {
                DVec2::new(group.width, group.depth)
            };
            let slack = (inner.size() - size) / 2.0 - DVec2::splat(g);
            if slack.x < 0.0 || slack.y < 0.0 {
                return None;
            }
            let jitter = DVec2::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
            let centre = inner.centre() + jitter * slack * 0.4;
            Some(Frame {
                origin: centre - facing.vec() * (group.depth / 2.0),
                facing,
            })
        }
    }
}

/// A shape forced by the room: kitchen and laundry sinks sit in a counter, hallway cabinets
/// are low.
fn room_shape(category: Category, room_type: Option<RoomType>) -> Option<Shape> {
    match (category, room_type?) {
        (Category::Sink, RoomType::Kitchen | RoomType::Laundry) => Some(Shape::Rectangular),
        (Category::Cabinet, RoomType::Hallway) => Some(Shape::Low),
        _ => None,
    }
}

/// Draws one object: attributes, size and parts. Returns the member at the local origin and
/// its size.
fn draw_member<R: Rng>(rng: &mut R, category: Category) -> (Member, DVec3) {
    draw_member_in(rng, category, None)
}

/// [`draw_member`] for a room of `room_type`, which may force the shape.
fn draw_member_in<R: Rng>(
    rng: &mut R,
    category: Category,
    room_type: Option<RoomType>,
) -> (Member, DVec3) {
    let s = rng.random_range(0.0..1.0);
    let mut attrs = draw_attributes(rng, category, s);
    if let Some(shape) = room_shape(category, room_type) {
        attrs.shape = shape;
    }
    let dims = draw_dims(rng, category, attrs.shape, s);
    let parts = build_parts(rng, category, &attrs, dims);
    let shade = rng.random_range(0.92..1.08);
    (
        Member {
            category,
            attrs,
            shade,
            parts,
            u: 0.0,
            v: 0.0,
            turn: 0,
            relation: Relation::None,
        },
        dims,
    )
}

/// Local size of a member's parts.
fn member_size(m: &Member) -> DVec2 {
    let (lo, hi) = m
        .parts
        .iter()
        .map(local_bounds)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
        .unwrap_or((DVec2::ZERO, DVec2::ZERO));
    hi - lo
}

/// Draws the members and local layout of a group.
fn build_group<R: Rng>(rng: &mut R, item: Item, room_type: Option<RoomType>) -> Group {
    match item {
        Item::Single(category, style) => {
            let (m, dims) = draw_member_in(rng, category, room_type);
            let style = if wall_mounted(category) {
                Style::Mounted
            } else {
                style
            };
            Group {
                members: vec![m],
                width: dims.x,
                depth: dims.y,
                style,
            }
        }
        Item::DiningSet(style) => dining_set(rng, style),
        Item::BedSet => {
            let (bed, bd) = draw_member(rng, Category::Bed);
            let count = match rng.random_range(0..10) {
                0..=1 => 0,
                2..=4 => 1,
                _ => 2,
            };
            let (stand, nd) = draw_member(rng, Category::Nightstand);
            let gap = 0.05;
            let mut row: Vec<(Member, f64)> = vec![(bed, bd.x)];
            for k in 0..count {
                let mut s = stand.clone();
                s.relation = Relation::NextTo(Category::Bed);
                if k == 0 {
                    row.push((s, nd.x));
                } else {
                    row.insert(0, (s, nd.x));
                }
            }
            let width = row.iter().map(|(_, w)| w).sum::<f64>() + gap * (row.len() as f64 - 1.0);
            let mut cursor = -width / 2.0;
            let mut members = Vec::new();
            for (mut m, w) in row {
                m.u = cursor + w / 2.0;
                cursor += w + gap;
                members.push(m);
            }
            Group {
                members,
                width,
                depth: bd.y.max(nd.y),
                style: Style::Wall,
            }
        }
        Item::DeskSet => {
            let (desk, dd) = draw_member(rng, Category::Desk);
            let (mut chair, cd) = draw_member(rng, Category::Chair);
            chair.relation = Relation::InFrontOf(Category::Desk);
            chair.turn = 2;
            chair.v = dd.y + 0.1 + cd.y;
            Group {
                width: dd.x.max(cd.x),
                depth: chair.v,
                members: vec![desk, chair],
                style: Style::Wall,
            }
        }
        Item::SofaSet => {
            let (sofa, sd) = draw_member(rng, Category::Sofa);
            let mut members = vec![sofa];
            let mut width = sd.x;
            let mut depth = sd.y;
            if rng.random_bool(0.8) {
                let (mut table, td) = draw_member(rng, Category::CoffeeTable);
                table.relation = Relation::InFrontOf(Category::Sofa);
                table.v = sd.y + rng.random_range(0.35..0.45);
                depth = table.v + td.y;
                width = width.max(td.x);
                members.push(table);
            }
            Group {
                members,
                width,
                depth,
                style: Style::Wall,
            }
        }
    }
}

/// A table with chairs around it. Against a wall (`Style::Wall`) no chair sits on the wall
/// side.
fn dining_set<R: Rng>(rng: &mut R, style: Style) -> Group {
    let (mut table, td) = draw_member(rng, Category::Table);
    let (chair, cd) = draw_member(rng, Category::Chair);
    let chair_size = member_size(&chair);
    let (cw, cdepth) = (chair_size.x.max(cd.x), cd.y);
    let gap = 0.06;
    let long = table.attrs.shape == Shape::Rectangular;
    let per_side = if long && td.x >= 1.4 { 2 } else { 1 };
    let ends = if long {
        td.x >= 1.3 && rng.random_bool(0.6)
    } else {
        rng.random_bool(0.7)
    };
    let back = style != Style::Wall;
    let vb = if back { cdepth + gap } else { 0.0 };
    table.v = vb;
    let mut members = vec![table];
    let mut add = |u: f64, v: f64, turn: u8| {
        let mut c = chair.clone();
        c.u = u;
        c.v = v;
        c.turn = turn;
        c.relation = Relation::NextTo(Category::Table);
        members.push(c);
    };
    let us: Vec<f64> = if per_side == 2 {
        vec![-td.x / 4.0, td.x / 4.0]
    } else {
        vec![0.0]
    };
    for &u in &us {
        add(u, vb + td.y + gap + cdepth, 2);
        if back {
            add(u, vb - gap - cdepth, 0);
        }
    }
    let mid_v = vb + td.y / 2.0;
    let mut width = td.x.max(cw);
    if ends && cw <= td.y + 2.0 * gap + 2.0 * cdepth {
        add(td.x / 2.0 + gap + cdepth, mid_v, 1);
        add(-(td.x / 2.0 + gap + cdepth), mid_v, 3);
        width = td.x + 2.0 * (gap + cdepth);
    }
    Group {
        members,
        width,
        depth: vb + td.y + gap + cdepth,
        style,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn groups_fit_their_local_bounds_without_inner_overlaps() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let items = [
            Item::DiningSet(Style::Middle),
            Item::DiningSet(Style::Wall),
            Item::BedSet,
            Item::DeskSet,
            Item::SofaSet,
            Item::Single(Category::Lamp, Style::Corner),
        ];
        for _ in 0..30 {
            for item in items {
                let g = build_group(&mut rng, item, None);
                let frame = Frame {
                    origin: DVec2::ZERO,
                    facing: Dir::North,
                };
                let objects = Furnisher::realise(&g, frame);
                let local = Rect::from_corners(
                    DVec2::new(-g.width / 2.0, 0.0),
                    DVec2::new(g.width / 2.0, g.depth),
                );
                for (i, a) in objects.iter().enumerate() {
                    assert!(inside(&local, &a.bounds), "{item:?} {:?}", a.category);
                    for b in &objects[i + 1..] {
                        assert!(
                            !a.bounds.overlaps(&b.bounds),
                            "{item:?}: {:?} / {:?}",
                            a.category,
                            b.category
                        );
                    }
                }
                if matches!(item, Item::DiningSet(_)) {
                    assert!(
                        objects
                            .iter()
                            .filter(|o| o.category == Category::Chair)
                            .count()
                            >= 1
                    );
                }
            }
        }
    }
}
