// The example model `examples/state-feedback.toml`, included as a module.
rip_macros::include_model!("../examples/state-feedback.toml");

fn main() {
    let mut c = state_feedback::Controller::new();
    c.reset();
}
