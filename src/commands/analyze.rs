//! `rip analyze MODEL [--json]`.

use crate::cli::AnalyzeArgs;
use crate::exit::Exit;
use rip_model::terminal;

/// Runs the command. Exits 0 with a report (whatever its verdict), 2 for an invalid model or one
/// without a plant.
pub fn run(args: &AnalyzeArgs) -> Exit {
    let (_, model) = match super::load_model(&args.model, &args.overrides, args.json) {
        Ok(l) => l,
        Err(code) => return code,
    };
    match rip_model::analyze::analyze(&model) {
        Ok(a) if args.json => {
            let json = serde_json::to_string_pretty(&a.to_json()).expect("a JSON value serialises");
            println!("{}", terminal::safe_json(&json));
            Exit::Ok
        }
        Ok(a) => {
            print!("{}", terminal::safe(&a.text()));
            Exit::Ok
        }
        Err(e) => {
            eprintln!("error: {}", terminal::safe(&e.to_string()));
            Exit::Invalid
        }
    }
}
