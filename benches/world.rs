//! Benchmarks of the built-in world.

fn main() {
    divan::main();
}
