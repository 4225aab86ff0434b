//! `rip schema`.

use crate::exit::Exit;

/// Prints the JSON Schema.
pub fn run() -> Exit {
    let schema = rip_model::spec::json_schema::schema();
    println!("{}", serde_json::to_string_pretty(&schema).expect("a JSON value serialises"));
    Exit::Ok
}
