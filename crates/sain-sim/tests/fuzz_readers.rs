//! Property tests with large generated inputs for the world's readers of outside text: the
//! episode file reader and the oracle's question classifier.
//! Each returns a value or a typed error, never panics, within a bounded number of cases.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::io::Write;

use proptest::prelude::*;
use sain_sim::episode::{read_episodes, EpisodeFileError};
use sain_sim::oracle::classify_question;

const GOOD: &str = r#"{"schema_version":1,"episode_id":"h0-e0","house_seed":7,"house_fingerprint":"0123456789abcdef","start_position_m":[1.0,2.0],"start_yaw_rad":0.5,"target_object_id":3,"target_category":"chair","instruction":"Search for the chair.","start_distance_m":4.5,"view_points_m":[[3.0,3.0]]}"#;

/// A valid line with a byte range replaced by arbitrary bytes.
fn mutated_line() -> impl Strategy<Value = Vec<u8>> {
    (
        0..GOOD.len(),
        0..40usize,
        prop::collection::vec(any::<u8>(), 0..40),
    )
        .prop_map(|(at, cut, with)| {
            let mut bytes = GOOD.as_bytes().to_vec();
            let end = (at + cut).min(bytes.len());
            bytes.splice(at..end, with);
            bytes
        })
}

fn read_bytes(bytes: &[u8]) -> Result<usize, EpisodeFileError> {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(bytes).unwrap();
    file.flush().unwrap();
    read_episodes(file.path()).map(|e| e.len())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn the_episode_reader_never_panics_on_mutated_lines(lines in prop::collection::vec(mutated_line(), 1..20)) {
        let mut bytes = Vec::new();
        for line in lines {
            bytes.extend(line);
            bytes.push(b'\n');
        }
        let _ = read_bytes(&bytes);
    }

    #[test]
    fn the_episode_reader_never_panics_on_large_noise(chunk in prop::collection::vec(any::<u8>(), 1..256), repeat in 1usize..8192) {
        // Up to 2 MB, past the line bound: errors, never a panic or unbounded memory.
        let bytes = chunk.repeat(repeat);
        let _ = read_bytes(&bytes);
    }

    #[test]
    fn the_question_classifier_never_panics(words in prop::collection::vec(prop_oneof![
        Just("where"), Just("what"), Just("which"), Just("is"), Just("it"), Just("the"),
        Just("colour"), Just("go"), Just("this"), Just("?"), Just("not"), Just("one"),
    ], 0..60), noise in "\\PC{0,200}", repeat in 1usize..200) {
        let question = format!("{} {noise}", words.join(" ")).repeat(repeat);
        let _ = classify_question(&question);
    }
}

#[test]
fn a_valid_line_reads() {
    assert_eq!(read_bytes(format!("{GOOD}\n").as_bytes()).unwrap(), 1);
}
