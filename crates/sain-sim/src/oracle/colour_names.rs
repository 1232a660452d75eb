//! The oracle's colour names: those of the xkcd colour survey (`xkcd_colour_survey.tsv`, a
//! published naming source independent of the agent's and of the built-in perception's), for
//! the sRGB paint of an object as its annotation records it.
//!
//! A person names a colour with a name that fits it and that people use: of the survey's
//! names, each within [`MAX_NAME_DELTA_E`] (CIEDE2000) of the paint is scored by its colour
//! difference plus a penalty that grows with its rarity in the survey, and the best few are
//! drawn from.

use std::sync::OnceLock;

use rand::Rng;
use sain_types::colour::parse_hex_rgb;
use sain_types::LabColour;

/// The survey's table, as published.
const SURVEY_TSV: &str = include_str!("xkcd_colour_survey.tsv");

/// Words of survey names this oracle does not say (crude or joking names).
const UNSPOKEN_WORDS: &[&str] = &[
    "poo",
    "poop",
    "puke",
    "vomit",
    "barf",
    "snot",
    "booger",
    "shit",
    "piss",
    "ugly",
    "sick",
    "sickly",
    "nasty",
    "diarrhea",
    "bile",
    "gross",
    "toxic",
    "radioactive",
    "kermit",
    "barney",
];

/// Farthest a name may be from the paint, CIEDE2000.
pub const MAX_NAME_DELTA_E: f32 = 14.0;

/// One name of the survey.
#[derive(Debug, Clone)]
pub struct SurveyColour {
    /// The name ("dusty rose").
    pub name: &'static str,
    /// Its colour.
    pub lab: LabColour,
    /// 0 for the survey's most often named colour, 1 for the next, ...
    pub rarity_rank: usize,
}

/// The survey's names this oracle says, most common first.
pub fn survey() -> &'static [SurveyColour] {
    static SURVEY: OnceLock<Vec<SurveyColour>> = OnceLock::new();
    SURVEY.get_or_init(|| {
        let rows: Vec<(&'static str, [u8; 3])> = SURVEY_TSV
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .filter_map(|l| {
                let (name, hex) = l.split_once('\t')?;
                Some((name.trim(), parse_hex_rgb(hex)?))
            })
            .collect();
        rows.iter()
            .rev()
            .enumerate()
            .filter(|(_, (name, _))| !name.split([' ', '/']).any(|w| UNSPOKEN_WORDS.contains(&w)))
            .map(|(rank, (name, rgb))| SurveyColour {
                name,
                lab: LabColour::from_srgb8(*rgb),
                rarity_rank: rank,
            })
            .collect()
    })
}

/// How a speaker trades a name's fit against how common it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NamingHabit {
    /// Penalty per unit of `ln(1 + rarity rank)`, in CIEDE2000 units (higher: commoner names).
    pub rarity_weight: f32,
    /// How many of the best-scored names the speaker draws from.
    pub choices: usize,
}

impl NamingHabit {
    /// The benchmark oracle's habit: common names, some variety.
    pub const PLAIN: NamingHabit = NamingHabit {
        rarity_weight: 1.6,
        choices: 3,
    };
    /// A speaker who likes specific names (the test phrasing).
    pub const SPECIFIC: NamingHabit = NamingHabit {
        rarity_weight: 0.6,
        choices: 3,
    };
}

/// The survey names that fit `rgb`, best first, with their scores (lower is better).
pub fn fitting_names(rgb: [u8; 3], habit: NamingHabit) -> Vec<(&'static SurveyColour, f32)> {
    let lab = LabColour::from_srgb8(rgb);
    let mut scored: Vec<(&SurveyColour, f32, f32)> = survey()
        .iter()
        .map(|c| (c, c.lab.delta_e_2000(lab)))
        .filter(|(_, de)| *de <= MAX_NAME_DELTA_E)
        .map(|(c, de)| {
            (
                c,
                de,
                de + habit.rarity_weight * (1.0 + c.rarity_rank as f32).ln(),
            )
        })
        .collect();
    if scored.is_empty() {
        // Nothing close: the nearest name, whatever its rarity.
        scored = survey()
            .iter()
            .map(|c| {
                let de = c.lab.delta_e_2000(lab);
                (c, de, de)
            })
            .collect();
        scored.sort_by(|a, b| a.1.total_cmp(&b.1));
        scored.truncate(1);
    }
    scored.sort_by(|a, b| {
        a.2.total_cmp(&b.2)
            .then(a.0.rarity_rank.cmp(&b.0.rarity_rank))
    });
    scored.into_iter().map(|(c, _, s)| (c, s)).collect()
}

/// The name a plain speaker gives `rgb` most often (the best-scored survey name).
pub fn usual_name(rgb: [u8; 3]) -> &'static str {
    fitting_names(rgb, NamingHabit::PLAIN)
        .first()
        .map_or("grey", |(c, _)| c.name)
}

/// A name for the colour `rgb` as a speaker with `habit` says it: the best-scored name half
/// the time, else one of the next best.
pub fn name_colour<R: Rng>(rgb: [u8; 3], habit: NamingHabit, rng: &mut R) -> &'static str {
    let names = fitting_names(rgb, habit);
    let n = names.len().min(habit.choices.max(1));
    let pick = if n <= 1 || rng.random_bool(0.5) {
        0
    } else {
        rng.random_range(1..n)
    };
    names.get(pick).map_or("grey", |(c, _)| c.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::Colour;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_survey_loads_in_order_without_unspoken_names() {
        let s = survey();
        assert!(s.len() > 850 && s.len() < 947, "{}", s.len());
        assert_eq!(s.first().map(|c| c.name), Some("purple"));
        assert!(s.iter().all(|c| !c.name.contains("poo")));
        assert!(s.iter().any(|c| c.name == "dusty rose"));
    }

    #[test]
    fn names_fit_the_paint_and_prefer_common_words() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for c in Colour::ALL {
            let lab = LabColour::from_srgb8(c.rgb());
            for _ in 0..20 {
                let name = name_colour(c.rgb(), NamingHabit::PLAIN, &mut rng);
                let named = survey().iter().find(|s| s.name == name).unwrap();
                assert!(
                    named.lab.delta_e_2000(lab) <= MAX_NAME_DELTA_E,
                    "{c:?} -> {name}"
                );
            }
        }
        let plain = fitting_names([190, 40, 40], NamingHabit::PLAIN);
        let specific = fitting_names([190, 40, 40], NamingHabit::SPECIFIC);
        let mean_rank = |v: &[(&SurveyColour, f32)]| {
            v.iter().take(3).map(|(c, _)| c.rarity_rank).sum::<usize>() as f32 / 3.0
        };
        assert!(mean_rank(&plain) < mean_rank(&specific), "{plain:?}");
    }

    #[test]
    fn a_generated_house_is_named_with_many_more_names_than_the_catalogue_has() {
        let house =
            crate::generator::generate_house(3, &crate::generator::GeneratorConfig::default())
                .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut said = std::collections::BTreeSet::new();
        for o in &house.objects {
            said.insert(name_colour(
                o.annotation.paint_rgb(),
                NamingHabit::PLAIN,
                &mut rng,
            ));
        }
        assert!(
            said.len() >= 2 * Colour::ALL.len(),
            "{} names: {said:?}",
            said.len()
        );
    }

    #[test]
    fn far_colours_still_get_the_nearest_name() {
        let names = fitting_names([0, 255, 0], NamingHabit::PLAIN);
        assert!(!names.is_empty());
    }
}
