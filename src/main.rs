//! The `sain` command-line tool.

fn main() {
    println!("sain");
}
