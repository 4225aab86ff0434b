// The example model `examples/paper-rip-tuned.toml`, included as a module.
rip_macros::include_model!("../examples/paper-rip-tuned.toml");

fn main() {
    let mut c = paper_rip_tuned::Controller::new();
    c.reset();
}
