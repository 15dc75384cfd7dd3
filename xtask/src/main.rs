//! The gma project runner.
fn main() {}
