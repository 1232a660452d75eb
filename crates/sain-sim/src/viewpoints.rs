//! View points of an object: navigable places close to it from which it can be seen.
//!
//! A view point is the centre of a free navigation-grid cell that passes the exact
//! navigability test, lies within `max_distance_m` of the object's footprint on the floor
//! plane, and sees the object: a straight segment from the sensor (at `sensor_height_m` above
//! the point) to at least one sample point of the object passes through no other solid. The
//! sample points are the top centre and the four side-face centres (at mid-height) of the
//! object's bounding box, and the box centre. The heading is free (the agent can turn), so
//! the camera's field of view is not checked.
//!
//! Candidates are visited row by row (lowest `y` first, then lowest `x`) and kept greedily
//! when no kept point lies closer than `spacing_m`, so the result is deterministic.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::house::{House, Object, ObjectId};
use crate::navigation::{check_range, NavError, Navigator};
use crate::visibility::segment_is_clear;

/// Parameters of [`view_points`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViewPointConfig {
    /// Largest floor-plane distance from the object's footprint, metres.
    pub max_distance_m: f64,
    /// Smallest distance between two kept view points, metres (thins out the grid cells).
    pub spacing_m: f64,
    /// Height of the sensor above the floor, metres.
    pub sensor_height_m: f64,
}

impl Default for ViewPointConfig {
    fn default() -> Self {
        Self {
            max_distance_m: 1.0,
            spacing_m: 0.25,
            sensor_height_m: 1.25,
        }
    }
}

impl ViewPointConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), NavError> {
        check_range("max_distance_m", self.max_distance_m, 0.0, 20.0)?;
        if !(self.spacing_m.is_finite() && (0.0..=20.0).contains(&self.spacing_m)) {
            return Err(NavError::InvalidConfig {
                field: "spacing_m",
                reason: format!("must lie in [0, 20], got {}", self.spacing_m),
            });
        }
        check_range("sensor_height_m", self.sensor_height_m, 0.0, 10.0)?;
        Ok(())
    }
}

/// The points of an object a viewer tries to see: top centre, side-face centres at
/// mid-height, box centre (world frame, metres).
pub fn object_sample_points(object: &Object) -> [DVec3; 6] {
    let (lo, hi) = (object.bbox_min_m, object.bbox_max_m);
    let c = (lo + hi) * 0.5;
    [
        DVec3::new(c.x, c.y, hi.z),
        DVec3::new(lo.x, c.y, c.z),
        DVec3::new(hi.x, c.y, c.z),
        DVec3::new(c.x, lo.y, c.z),
        DVec3::new(c.x, hi.y, c.z),
        c,
    ]
}

/// Whether `object` is visible from a sensor at `sensor_height_m` above `p_m`.
pub fn object_visible_from(
    house: &House,
    object: &Object,
    p_m: DVec2,
    sensor_height_m: f64,
) -> bool {
    let eye = p_m.extend(sensor_height_m);
    object_sample_points(object)
        .iter()
        .any(|&target| segment_is_clear(house, eye, target, Some(object.id)))
}

/// Share of `object`'s sample points ([`object_sample_points`]) that something else (other
/// objects, walls) hides from a sensor at `sensor_height_m` above `p_m`, in `[0, 1]`.
pub fn object_hidden_share(
    house: &House,
    object: &Object,
    p_m: DVec2,
    sensor_height_m: f64,
) -> f64 {
    let eye = p_m.extend(sensor_height_m);
    let points = object_sample_points(object);
    let hidden = points
        .iter()
        .filter(|&&target| !segment_is_clear(house, eye, target, Some(object.id)))
        .count();
    hidden as f64 / points.len() as f64
}

/// The view points of `object`, in a deterministic order (see the module docs). Empty when
/// no navigable point near the object sees it. Errors for an unknown object or a bad
/// configuration.
pub fn view_points(
    house: &House,
    navigator: &Navigator,
    object: ObjectId,
    config: &ViewPointConfig,
) -> Result<Vec<DVec2>, NavError> {
    config.validate()?;
    let object = house
        .object(object)
        .ok_or(NavError::UnknownObject(object))?;
    let grid = navigator.grid();
    let area = object.footprint_bounds().expanded(config.max_distance_m);
    let cell = grid.cell_m();
    let to_index = |v: f64| -> usize { v.max(0.0) as usize };
    let q0 = (area.min - grid.origin_m()) / cell;
    let q1 = (area.max - grid.origin_m()) / cell;
    if !(q0.is_finite() && q1.is_finite()) {
        return Ok(Vec::new());
    }
    let (i0, j0) = (to_index(q0.x.floor()), to_index(q0.y.floor()));
    let i1 = to_index(q1.x.ceil() + 1.0).min(grid.width_cells());
    let j1 = to_index(q1.y.ceil() + 1.0).min(grid.height_cells());
    let mut kept: Vec<DVec2> = Vec::new();
    for j in j0..j1 {
        for i in i0..i1 {
            if !grid.is_free((i, j)) {
                continue;
            }
            let p = grid.cell_centre_m((i, j));
            if object.floor_distance_to(p) > config.max_distance_m
                || !navigator.is_navigable(p)
                || kept.iter().any(|k| (*k - p).length() < config.spacing_m)
                || !object_visible_from(house, object, p, config.sensor_height_m)
            {
                continue;
            }
            kept.push(p);
        }
    }
    Ok(kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::fixtures;
    use crate::catalogue::{Category, Colour, RoomType};
    use crate::geometry::Rect;
    use crate::house::{RoomId, Solid};
    use crate::navigation::NavigationConfig;

    fn navigator(house: &House) -> Navigator {
        Navigator::new(house, NavigationConfig::default()).unwrap()
    }

    fn wall(rect: Rect) -> Solid {
        fixtures::box_solid(rect, 0.0, 2.5, Colour::White)
    }

    #[test]
    fn view_points_around_a_cube() {
        let house = fixtures::room_with_cube(6.0, 6.0);
        let nav = navigator(&house);
        let cfg = ViewPointConfig::default();
        let points = view_points(&house, &nav, ObjectId(1), &cfg).unwrap();
        let object = house.object(ObjectId(1)).unwrap();
        assert!(points.len() >= 20, "{}", points.len());
        for (k, p) in points.iter().enumerate() {
            assert!(nav.is_navigable(*p));
            assert!(object.floor_distance_to(*p) <= 1.0 + 1e-9);
            assert!(object_visible_from(&house, object, *p, 1.25));
            for q in &points[k + 1..] {
                assert!((*p - *q).length() >= 0.25 - 1e-9);
            }
        }
        // All four sides are covered.
        let c = DVec2::new(3.0, 3.0);
        for dir in [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y] {
            assert!(points.iter().any(|p| (*p - c).dot(dir) > 0.6), "{dir}");
        }
        assert_eq!(
            points,
            view_points(&house, &nav, ObjectId(1), &cfg).unwrap()
        );
        assert!(matches!(
            view_points(&house, &nav, ObjectId(9), &cfg),
            Err(NavError::UnknownObject(ObjectId(9)))
        ));
        let bad = ViewPointConfig {
            max_distance_m: -1.0,
            ..cfg
        };
        assert!(view_points(&house, &nav, ObjectId(1), &bad).is_err());
    }

    #[test]
    fn walls_hide_the_object_from_the_other_room() {
        let mut b = fixtures::two_rooms(4.0);
        let ann = fixtures::annotation(Category::Cabinet, RoomType::Kitchen, Colour::Blue);
        b.add_object(
            RoomId(1),
            vec![fixtures::box_solid(
                Rect::from_centre_size(DVec2::new(4.35, 0.8), DVec2::splat(0.5)),
                0.0,
                0.9,
                Colour::Blue,
            )],
            ann,
        );
        let house = b.build();
        let nav = navigator(&house);
        let points = view_points(&house, &nav, ObjectId(1), &ViewPointConfig::default()).unwrap();
        assert!(points.iter().any(|p| p.x > 4.0));
        // Behind the shared wall (x < 4, away from the doorway at y in [1.5, 2.5]): hidden.
        assert!(points.iter().all(|p| p.x > 4.0 || p.y > 1.3), "{points:?}");
    }

    #[test]
    fn none_for_an_enclosed_object() {
        let mut house = fixtures::room_with_cube(6.0, 6.0);
        // A closed box of full-height walls 0.15 m around the cube [2.5, 3.5]^2.
        house.walls.extend([
            wall(Rect::from_corners(
                DVec2::new(2.2, 2.2),
                DVec2::new(3.8, 2.35),
            )),
            wall(Rect::from_corners(
                DVec2::new(2.2, 3.65),
                DVec2::new(3.8, 3.8),
            )),
            wall(Rect::from_corners(
                DVec2::new(2.2, 2.2),
                DVec2::new(2.35, 3.8),
            )),
            wall(Rect::from_corners(
                DVec2::new(3.65, 2.2),
                DVec2::new(3.8, 3.8),
            )),
        ]);
        let nav = navigator(&house);
        let points = view_points(&house, &nav, ObjectId(1), &ViewPointConfig::default()).unwrap();
        assert!(points.is_empty(), "{points:?}");
    }
}
