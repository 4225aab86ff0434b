// The example model `examples/encoder-cascade.toml`, included as a module.
rip_macros::include_model!("../examples/encoder-cascade.toml");

fn main() {
    let mut c = encoder_cascade::Controller::new();
    c.reset();
}
