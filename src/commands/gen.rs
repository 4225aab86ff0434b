//! `rip gen MODEL [--target TARGET] [--out DIR]`: generate code, atomically.

use crate::cli::GenArgs;
use crate::exit::Exit;
use rip_codegen::{CodegenError, emit};
use std::path::PathBuf;

/// Runs the command.
pub fn run(args: &GenArgs) -> Exit {
    let (checked, model) = match super::load_model(&args.model, &args.overrides, false) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let name = match (&args.target, &model.target) {
        (Some(t), _) => t.clone(),
        (None, Some(t)) => t.name.clone(),
        (None, None) => {
            eprintln!(
                "error: the model names no `[target]`; choose one with --target (f2812, cortex-m4, atmega328p, c or rust)"
            );
            return Exit::Invalid;
        }
    };
    let Some(target) = rip_model::target::find(&name) else {
        let known: Vec<&str> = rip_model::target::all().iter().map(|t| t.name.as_str()).collect();
        eprintln!("error: unknown target `{}`; known targets: {}", name.escape_debug(), known.join(", "));
        return Exit::Invalid;
    };
    let generated = match rip_codegen::generate(&model, checked.source.text.as_bytes(), target) {
        Ok(g) => g,
        Err(e) => return fail(&format!("{}: ", args.model.display()), &e),
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name).join(&target.name));
    match emit::write_tree(&out, &generated.files) {
        Ok(written) => {
            println!("generated `{}` for {} in {}:", model.name, target.name, out.display());
            let width = written.iter().map(|w| w.path.display().to_string().len()).max().unwrap_or(0);
            for w in &written {
                println!("  {:width$}  {:>7} bytes", w.path.display().to_string(), w.bytes);
            }
            Exit::Ok
        }
        Err(e) => fail("", &e),
    }
}

fn fail(context: &str, e: &CodegenError) -> Exit {
    eprintln!("error: {}", rip_model::terminal::safe(&format!("{context}{e}")));
    Exit::Invalid
}
