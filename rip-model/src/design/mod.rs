//! Controller design: tuning the model's own blocks, on `analyze`'s linear loop and on `explore`'s
//! closed-loop runs of the nonlinear plant.

pub mod pid_tune;
