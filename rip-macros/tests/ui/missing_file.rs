rip_macros::include_model!("tests/ui/models/no-such-model.toml");
fn main() {}
