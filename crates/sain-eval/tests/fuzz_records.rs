//! Property tests with large generated inputs for the records reader: whatever a records file
//! holds, reading it returns records, a damaged tail or an error naming the line, never a
//! panic; and a valid file cut at any byte reads back as its whole lines plus a damaged tail.

#![allow(clippy::unwrap_used, clippy::expect_used)] // An integration test may unwrap.

use std::io::Write;

use proptest::prelude::*;
use sain_eval::store::records::{parse_record_line, read_records, RecordError};

const GOOD: &str = r#"{"schema_version":1,"variant":"sain-d","episode_id":"e1","house_seed":7,"target_category":"chair","success":true,"spl":0.5,"oracle_success":true,"ne_m":0.4,"steps":10,"questions":{"information":1,"route":1,"disambiguation":1,"total":3},"failure":null,"called_stop":true,"start_distance_m":4.0,"path_length_m":8.0,"collisions":0,"model_calls":5,"wall_ms":12,"dialogue":[]}"#;

fn good_line(episode: usize) -> String {
    GOOD.replace("\"e1\"", &format!("\"e{episode}\""))
}

fn read_bytes(bytes: &[u8]) -> Result<sain_eval::store::records::RecordScan, RecordError> {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(bytes).unwrap();
    file.flush().unwrap();
    read_records(file.path())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn a_cut_file_reads_as_its_whole_lines(n in 1usize..30, cut_permille in 0u64..1000) {
        let text: String = (0..n).map(|i| good_line(i) + "\n").collect();
        let cut = (text.len() as u64 * cut_permille / 1000) as usize;
        let scan = read_bytes(&text.as_bytes()[..cut]).unwrap();
        let whole = text[..cut].matches('\n').count();
        prop_assert_eq!(scan.records.len(), whole);
        let partial = cut > 0 && !text[..cut].ends_with('\n');
        prop_assert_eq!(scan.damaged_tail.is_some(), partial);
    }

    #[test]
    fn mutated_lines_never_panic(at in 0..GOOD.len(), cut in 0..30usize, with in prop::collection::vec(any::<u8>(), 0..30), lines in 1usize..6) {
        let mut line = GOOD.as_bytes().to_vec();
        let end = (at + cut).min(line.len());
        line.splice(at..end, with);
        if let Ok(text) = std::str::from_utf8(&line) {
            let _ = parse_record_line(text);
        }
        let mut bytes = Vec::new();
        for i in 0..lines {
            bytes.extend_from_slice(good_line(i + 100).as_bytes());
            bytes.push(b'\n');
        }
        bytes.extend_from_slice(&line);
        bytes.push(b'\n');
        let _ = read_bytes(&bytes);
    }

    #[test]
    fn large_noise_never_panics(chunk in prop::collection::vec(any::<u8>(), 1..512), repeat in 1usize..12_000) {
        // Up to 6 MB, past the line bound.
        let _ = read_bytes(&chunk.repeat(repeat));
    }
}
