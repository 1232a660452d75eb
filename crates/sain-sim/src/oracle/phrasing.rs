//! Small wording helpers shared by the answer builders: seeded choice among synonyms,
//! articles, lists, rounded distances and angles.

use rand::Rng;

/// One of `options`, chosen by `rng`; the empty string when there are none.
pub(crate) fn pick<'a, R: Rng>(rng: &mut R, options: &[&'a str]) -> &'a str {
    if options.is_empty() {
        return "";
    }
    let k = rng.random_range(0..options.len());
    options.get(k).copied().unwrap_or("")
}

/// An index in `0..n` chosen by `rng` (0 when `n` is 0).
pub(crate) fn pick_index<R: Rng>(rng: &mut R, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        rng.random_range(0..n)
    }
}

/// `true` with probability `p`.
pub(crate) fn chance<R: Rng>(rng: &mut R, p: f64) -> bool {
    rng.random_bool(p.clamp(0.0, 1.0))
}

/// "a" or "an" for the word that follows.
pub(crate) fn article(next_word: &str) -> &'static str {
    match next_word.chars().next() {
        Some(c) if "aeiouAEIOU".contains(c) => "an",
        _ => "a",
    }
}

/// `phrase` with "a"/"an" in front.
pub(crate) fn with_article(phrase: &str) -> String {
    format!("{} {phrase}", article(phrase))
}

/// The text with its first letter in upper case.
pub(crate) fn capitalise(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// "a", "a and b", "a, b and c".
pub(crate) fn join_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// A distance rounded to half metres for speech, at least half a metre: "1 meter",
/// "2.5 meters".
pub(crate) fn metres_phrase(distance_m: f64) -> String {
    let halves = (distance_m * 2.0).round().max(1.0);
    let value = halves / 2.0;
    if (value - 1.0).abs() < 1e-9 {
        "1 meter".to_string()
    } else if halves % 2.0 == 0.0 {
        format!("{value:.0} meters")
    } else {
        format!("{value:.1} meters")
    }
}

/// An angle rounded to the nearest 10 degrees (at least 10), in degrees.
pub(crate) fn rounded_degrees(angle_rad: f64) -> u32 {
    let deg = angle_rad.abs().to_degrees();
    let tens = (deg / 10.0).round().max(1.0);
    (tens * 10.0).min(180.0) as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn pick_covers_all_options_and_handles_none() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let options = ["a", "b", "c"];
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..100 {
            seen.insert(pick(&mut rng, &options));
        }
        assert_eq!(seen.len(), 3);
        assert_eq!(pick(&mut rng, &[]), "");
        assert_eq!(pick_index(&mut rng, 0), 0);
        assert!(pick_index(&mut rng, 4) < 4);
    }

    #[test]
    fn articles_lists_and_capitals() {
        assert_eq!(with_article("orange chair"), "an orange chair");
        assert_eq!(with_article("red chair"), "a red chair");
        assert_eq!(capitalise("it is"), "It is");
        assert_eq!(capitalise(""), "");
        let items: Vec<String> = ["a sofa", "a lamp", "a tv"].map(String::from).to_vec();
        assert_eq!(join_list(&items), "a sofa, a lamp and a tv");
        assert_eq!(join_list(&items[..1]), "a sofa");
        assert_eq!(join_list(&[]), "");
    }

    #[test]
    fn distances_and_angles_are_rounded_for_speech() {
        assert_eq!(metres_phrase(0.1), "0.5 meters");
        assert_eq!(metres_phrase(1.1), "1 meter");
        assert_eq!(metres_phrase(1.3), "1.5 meters");
        assert_eq!(metres_phrase(3.9), "4 meters");
        assert_eq!(rounded_degrees(std::f64::consts::FRAC_PI_2), 90);
        assert_eq!(rounded_degrees(-0.5), 30);
        assert_eq!(rounded_degrees(0.01), 10);
        assert_eq!(rounded_degrees(std::f64::consts::PI), 180);
    }
}
