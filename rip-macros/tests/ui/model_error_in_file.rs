rip_macros::include_model!("tests/ui/models/inverted-limits.toml");
fn main() {}
