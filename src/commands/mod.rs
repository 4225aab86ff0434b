//! One module per subcommand.

pub mod analyze;
pub mod build;
pub mod check;
pub mod r#gen;
pub mod pil;
pub mod schema;
pub mod sim;
pub mod verify;

use crate::exit::Exit;
use rip_model::{Checked, render};
use std::io::IsTerminal;
use std::path::Path;

/// Loads and checks `path`, printing diagnostics to stderr. `None` (after printing) if the model
/// cannot be used; the caller exits with [`Exit::Invalid`].
pub fn load(path: &Path) -> Result<Checked, Exit> {
    match rip_model::check_file(path) {
        Ok(c) => {
            if !c.diagnostics.is_empty() {
                eprint!("{}", render::render_all(&c.diagnostics, &c.source, color()));
            }
            Ok(c)
        }
        Err(e) => {
            eprintln!("error: {}", rip_model::terminal::safe(&e.to_string()));
            Err(Exit::Invalid)
        }
    }
}

/// Colour diagnostics when stderr is a terminal and `NO_COLOR` is unset.
pub fn color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}
