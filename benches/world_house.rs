//! Benchmark: generating one procedural house (`sain_sim::generator::generate_house`).
//!
//! Run with `cargo bench --bench world_house`. Each seed's house is checked once before
//! timing (room count, objects, target categories) so the benchmark cannot measure nothing.

use sain_sim::generator::{generate_house, target_categories, GeneratorConfig};

fn main() {
    let config = GeneratorConfig::default();
    for seed in SEEDS {
        let house = generate_house(seed, &config).expect("house generates");
        assert!((4..=12).contains(&house.rooms.len()), "seed {seed}: rooms");
        assert!(
            house.objects.len() >= house.rooms.len(),
            "seed {seed}: objects"
        );
        assert!(target_categories(&house).len() >= 3, "seed {seed}: targets");
    }
    divan::main();
}

const SEEDS: [u64; 4] = [0, 1, 7, 1234];

/// One house per seed, default config.
#[divan::bench(args = SEEDS)]
fn generate(bencher: divan::Bencher, seed: u64) {
    let config = GeneratorConfig::default();
    bencher.bench(|| generate_house(divan::black_box(seed), &config));
}

/// The largest houses: 12 rooms.
#[divan::bench(args = SEEDS)]
fn generate_twelve_rooms(bencher: divan::Bencher, seed: u64) {
    let config = GeneratorConfig {
        min_rooms: 12,
        max_rooms: 12,
        ..GeneratorConfig::default()
    };
    bencher.bench(|| generate_house(divan::black_box(seed), &config));
}
