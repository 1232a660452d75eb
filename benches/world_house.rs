//! Benchmark: generating one procedural house (`sain_sim::generator::generate_house`).
//!
//! Run with `cargo bench --bench world_house`. Each seed's house is checked once before
//! timing (room count, objects, target categories) so the benchmark cannot measure nothing.

use sain_sim::generator::{generate_house, target_categories, GeneratorConfig};
use sain_sim::geodesic::GeodesicField;
use sain_sim::navigation::{NavigationConfig, Navigator};

fn main() {
    let config = GeneratorConfig::default();
    for seed in SEEDS {
        let house = generate_house(seed, &config).expect("house generates");
        assert!((4..=24).contains(&house.rooms.len()), "seed {seed}: rooms");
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

/// The largest default houses: 24 rooms.
#[divan::bench(args = SEEDS)]
fn generate_24_rooms(bencher: divan::Bencher, seed: u64) {
    let config = GeneratorConfig {
        min_rooms: 24,
        max_rooms: 24,
        ..GeneratorConfig::default()
    };
    bencher.bench(|| generate_house(divan::black_box(seed), &config));
}

/// The house the navigation benches use: the first 24-room house (seed 0).
fn large_house() -> sain_sim::House {
    let config = GeneratorConfig {
        min_rooms: 24,
        max_rooms: 24,
        ..GeneratorConfig::default()
    };
    generate_house(0, &config).expect("house generates")
}

/// The navigation grid of a 24-room house.
#[divan::bench]
fn navgrid_24_rooms(bencher: divan::Bencher) {
    let house = large_house();
    bencher.bench(|| Navigator::new(divan::black_box(&house), NavigationConfig::default()));
}

/// One geodesic field over a 24-room house, from the free cell nearest its centre.
#[divan::bench]
fn geodesic_field_24_rooms(bencher: divan::Bencher) {
    let house = large_house();
    let nav = Navigator::new(&house, NavigationConfig::default()).expect("navigator");
    let grid = nav.grid();
    let centre = house.bounds.centre();
    let source = (0..grid.height_cells())
        .flat_map(|row| (0..grid.width_cells()).map(move |col| (col, row)))
        .filter(|&cell| grid.is_free(cell))
        .map(|cell| grid.cell_centre_m(cell))
        .min_by(|a, b| a.distance(centre).total_cmp(&b.distance(centre)))
        .expect("a free cell");
    let field = GeodesicField::from_sources(grid, &[source]).expect("field");
    assert!(
        field.distance_m(source).is_some_and(|d| d < 0.1),
        "source reached"
    );
    bencher.bench(|| GeodesicField::from_sources(divan::black_box(grid), &[source]));
}
