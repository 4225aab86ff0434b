rip_macros::include_model!("tests/ui/models/toml-error.toml");
fn main() {}
