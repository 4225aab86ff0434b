//! `rip`: the command line. It parses arguments and dispatches; the work is in the libraries.

mod cli;
mod commands;
mod exit;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    let code = match cli.command {
        cli::Command::Check(a) => commands::check::run(&a),
        cli::Command::Schema => commands::schema::run(),
        cli::Command::Build(a) => commands::build::run(&a),
        cli::Command::Sim(a) => commands::sim::run(&a),
        cli::Command::Analyze(a) => commands::analyze::run(&a),
        cli::Command::Gen(a) => commands::r#gen::run(&a),
        cli::Command::Verify(a) => commands::verify::run(&a),
        cli::Command::Pil(a) => commands::pil::run(&a),
    };
    // The private SIL build folder of this run, if there was no private cache folder.
    rip_codegen::sil::cache::cleanup();
    std::process::exit(code as i32);
}
