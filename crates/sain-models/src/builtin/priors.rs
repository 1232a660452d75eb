//! Commonsense priors: how likely each kind of object is found in each kind of room.
//!
//! Written from everyday experience for this backend, independently of the world generator
//! (which may place things differently); values are rough likelihoods in `[0, 1]`, not a
//! distribution. Rooms and objects not listed get [`DEFAULT_PRIOR`].

/// Prior for a room the table does not list for an object (or an unknown object or room).
pub const DEFAULT_PRIOR: f32 = 0.1;

/// Object -> (room, likelihood). Rooms are the lexicon's canonical room names.
const PRIORS: &[(&str, &[(&str, f32)])] = &[
    (
        "chair",
        &[
            ("dining room", 0.9),
            ("kitchen", 0.6),
            ("office", 0.8),
            ("living room", 0.4),
            ("bedroom", 0.35),
        ],
    ),
    (
        "armchair",
        &[("living room", 0.9), ("bedroom", 0.4), ("office", 0.3)],
    ),
    (
        "stool",
        &[
            ("kitchen", 0.85),
            ("dining room", 0.3),
            ("bathroom", 0.25),
            ("laundry room", 0.2),
        ],
    ),
    (
        "table",
        &[
            ("dining room", 0.9),
            ("kitchen", 0.6),
            ("living room", 0.45),
        ],
    ),
    ("coffee table", &[("living room", 0.95), ("office", 0.15)]),
    (
        "desk",
        &[("office", 0.95), ("bedroom", 0.5), ("living room", 0.15)],
    ),
    (
        "cabinet",
        &[
            ("kitchen", 0.8),
            ("bathroom", 0.5),
            ("storage room", 0.5),
            ("living room", 0.35),
            ("laundry room", 0.4),
            ("office", 0.3),
            ("dining room", 0.3),
        ],
    ),
    ("dresser", &[("bedroom", 0.9), ("hallway", 0.2)]),
    ("nightstand", &[("bedroom", 0.97)]),
    (
        "wardrobe",
        &[("bedroom", 0.9), ("hallway", 0.25), ("storage room", 0.25)],
    ),
    (
        "bookshelf",
        &[
            ("living room", 0.7),
            ("office", 0.85),
            ("bedroom", 0.35),
            ("hallway", 0.15),
        ],
    ),
    ("bed", &[("bedroom", 0.99)]),
    (
        "sofa",
        &[("living room", 0.95), ("office", 0.15), ("bedroom", 0.1)],
    ),
    ("toilet", &[("bathroom", 0.99)]),
    (
        "sink",
        &[("bathroom", 0.85), ("kitchen", 0.85), ("laundry room", 0.4)],
    ),
    ("bathtub", &[("bathroom", 0.99)]),
    ("refrigerator", &[("kitchen", 0.97), ("storage room", 0.1)]),
    ("oven", &[("kitchen", 0.99)]),
    (
        "washing machine",
        &[
            ("laundry room", 0.95),
            ("bathroom", 0.35),
            ("kitchen", 0.3),
            ("storage room", 0.35),
        ],
    ),
    (
        "tv",
        &[
            ("living room", 0.9),
            ("bedroom", 0.5),
            ("office", 0.15),
            ("kitchen", 0.1),
        ],
    ),
    (
        "plant",
        &[
            ("living room", 0.7),
            ("hallway", 0.4),
            ("office", 0.35),
            ("kitchen", 0.3),
            ("bedroom", 0.3),
            ("dining room", 0.35),
        ],
    ),
    (
        "picture",
        &[
            ("living room", 0.7),
            ("hallway", 0.55),
            ("bedroom", 0.5),
            ("dining room", 0.45),
            ("office", 0.35),
        ],
    ),
    (
        "mirror",
        &[("bathroom", 0.9), ("bedroom", 0.55), ("hallway", 0.5)],
    ),
    (
        "lamp",
        &[
            ("living room", 0.7),
            ("bedroom", 0.7),
            ("office", 0.5),
            ("hallway", 0.2),
        ],
    ),
];

/// The prior of finding `category` in `room` (canonical names), in `[0, 1]`.
pub fn room_prior(category: &str, room: &str) -> f32 {
    PRIORS
        .iter()
        .find(|(c, _)| *c == category)
        .and_then(|(_, rooms)| rooms.iter().find(|(r, _)| *r == room))
        .map_or(DEFAULT_PRIOR, |(_, p)| *p)
}

/// Whether the table knows the category at all.
pub fn knows_category(category: &str) -> bool {
    PRIORS.iter().any(|(c, _)| *c == category)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priors_follow_commonsense() {
        assert!(room_prior("bed", "bedroom") > room_prior("bed", "kitchen"));
        assert!(room_prior("oven", "kitchen") > 0.9);
        assert!(room_prior("sofa", "living room") > room_prior("sofa", "bathroom"));
        assert_eq!(room_prior("toilet", "office"), DEFAULT_PRIOR);
        assert_eq!(room_prior("spaceship", "kitchen"), DEFAULT_PRIOR);
        assert!(knows_category("washing machine") && !knows_category("spaceship"));
    }

    #[test]
    fn every_prior_is_a_probability() {
        for (_, rooms) in PRIORS {
            for (_, p) in rooms.iter() {
                assert!((0.0..=1.0).contains(p));
            }
        }
    }
}
