//! Disambiguation answers: "yes" if and only if the target is visible in the agent's current
//! frame (at least `min_visible_pixels` target pixels in the instance-id image) and the
//! navigable path to it is shorter than `disambiguation_max_path_m`. Every answer starts with
//! "Yes" or "No" so that a parser can read it; the rest of the wording is seeded.

use rand::Rng;

use super::config::OracleConfig;
use super::phrasing::pick_index;

/// The truth behind a disambiguation answer.
pub(crate) fn target_confirmed(
    config: &OracleConfig,
    target_visible_pixels: usize,
    distance_to_target_m: f64,
) -> bool {
    target_visible_pixels >= config.min_visible_pixels
        && distance_to_target_m < config.disambiguation_max_path_m
}

/// Words for a yes or a no. `category` names the target ("chair").
pub(crate) fn phrase_disambiguation<R: Rng>(yes: bool, category: &str, rng: &mut R) -> String {
    if yes {
        match pick_index(rng, 5) {
            0 => "Yes, that is it.".to_string(),
            1 => "Yes, that's the one I mean.".to_string(),
            2 => format!("Yes, this is the {category} I want."),
            3 => "Yes, you found it.".to_string(),
            _ => format!("Yes, that is the right {category}."),
        }
    } else {
        match pick_index(rng, 5) {
            0 => "No, that is not it.".to_string(),
            1 => "No, keep looking.".to_string(),
            2 => format!("No, that's not the {category} I mean."),
            3 => "No, it is not that one.".to_string(),
            _ => format!("No, I am looking for a different {category}."),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn truth_table() {
        let c = OracleConfig::default();
        let cases = [
            (150, 2.99, true),
            (10_000, 0.0, true),
            (149, 1.0, false),
            (0, 1.0, false),
            (5_000, 3.0, false),
            (5_000, 7.5, false),
            (0, 7.5, false),
            (5_000, f64::INFINITY, false),
            (5_000, f64::NAN, false),
        ];
        for (pixels, distance_m, expected) in cases {
            assert_eq!(
                target_confirmed(&c, pixels, distance_m),
                expected,
                "{pixels} px, {distance_m} m"
            );
        }
    }

    #[test]
    fn answers_start_with_yes_or_no_and_vary() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut yes = std::collections::BTreeSet::new();
        let mut no = std::collections::BTreeSet::new();
        for _ in 0..50 {
            let y = phrase_disambiguation(true, "chair", &mut rng);
            let n = phrase_disambiguation(false, "chair", &mut rng);
            assert!(y.starts_with("Yes,"), "{y}");
            assert!(n.starts_with("No,"), "{n}");
            yes.insert(y);
            no.insert(n);
        }
        assert!(yes.len() >= 4 && no.len() >= 4, "{yes:?} {no:?}");
    }
}
