//! Benchmark (in progress).

fn main() {
    divan::main();
}
