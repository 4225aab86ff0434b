// The example model `examples/paper-rip.toml`, included as a module.
rip_macros::include_model!("../examples/paper-rip.toml");

fn main() {
    let mut c = paper_rip::Controller::new();
    c.reset();
}
