//! `rip build MODEL [--out DIR]`: the whole flow. Today: check, then summarise.

use crate::cli::BuildArgs;
use crate::exit::Exit;
use rip_model::summary;
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run(args: &BuildArgs) -> Exit {
    let Ok(checked) = super::load(&args.model) else { return Exit::Invalid };
    let Some(model) = checked.model else { return Exit::Invalid };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&model.name));
    print!("{}", summary::text(&model));
    let json = serde_json::to_string_pretty(&summary::json(&model)).expect("a JSON value serialises") + "\n";
    match write_atomically(&out, "model.json", json.as_bytes()) {
        Ok(path) => {
            println!("\nwrote {} ({} bytes)", path.display(), json.len());
            Exit::Ok
        }
        Err(e) => {
            eprintln!("error: cannot write to {}: {e}", out.display());
            Exit::Invalid
        }
    }
}

/// Writes `dir/name` through a temporary file and a rename, so a reader never sees half a file.
fn write_atomically(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes)?;
    let dest = dir.join(name);
    std::fs::rename(&tmp, &dest)?;
    Ok(dest)
}
