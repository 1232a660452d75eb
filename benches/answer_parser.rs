//! The built-in answer parser on long answers: `answer_to_facts` and route matching over
//! answers of 1 KB to 1 MB, to show that reading an answer takes time linear in its length
//! (the median per byte stays flat as the answer grows a thousand times). The answer repeats
//! a paragraph of everyday phrasing: synonyms, near-colours, negations, hedges, relative
//! phrases, numbers and irrelevant detail. Every benchmark checks its result once.
//!
//! Run: `CARGO_TARGET_DIR=target cargo bench --bench answer_parser`

use divan::black_box;
use sain_models::*;

fn main() {
    divan::main();
}

const PARAGRAPH: &str = "Honestly it's a charcoal settee, not the maroon one, sort of velvet \
    with pinstripes, maybe oval. You'll find it in the lounge by the bay window, next to a \
    mustard armchair; turn left after about two and a half meters. My cousin bought it years \
    ago, no idea where. ";

/// `PARAGRAPH` repeated to at least `bytes` bytes.
fn answer_of(bytes: usize) -> String {
    let mut out = String::with_capacity(bytes + PARAGRAPH.len());
    while out.len() < bytes {
        out.push_str(PARAGRAPH);
    }
    out
}

const SIZES: &[usize] = &[1 << 10, 16 << 10, 128 << 10, 1 << 20];

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn answer_to_facts(bencher: divan::Bencher, bytes: usize) {
    let lang = BuiltinLanguage::new();
    let request = AnswerToFactsRequest {
        answer: answer_of(bytes),
        question: Some("What does it look like?".into()),
        category: Some("couch".into()),
    };
    let facts = lang.answer_to_facts(&request).unwrap();
    assert!(facts.values(Attribute::Colour).any(|c| c == "grey"));
    assert!(facts.negated_values(Attribute::Colour).any(|c| c == "red"));
    bencher
        .counter(divan::counter::BytesCount::new(bytes))
        .bench_local(|| lang.answer_to_facts(black_box(&request)));
}

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn match_route(bencher: divan::Bencher, bytes: usize) {
    let lang = BuiltinLanguage::new();
    let paths: Vec<PathDescription> = [
        "Turn left and walk into the living room.",
        "Go straight ahead into the kitchen.",
    ]
    .iter()
    .zip(0u32..)
    .map(|(t, id)| PathDescription {
        id,
        text: (*t).to_string(),
        cues: None,
    })
    .collect();
    let request = RouteMatchRequest {
        answer: answer_of(bytes),
        paths,
        current_room: None,
        target: Some("sofa".into()),
    };
    assert_eq!(lang.match_route(&request).unwrap().path_id, 0);
    bencher
        .counter(divan::counter::BytesCount::new(bytes))
        .bench_local(|| lang.match_route(black_box(&request)));
}
