//! The JSON Schema printed by `rip schema` accepts every example, so an editor using it never flags
//! a valid model; and it flags a few mistakes it can see without elaboration.

use std::path::Path;

fn validator() -> jsonschema::Validator {
    let schema = rip_model::spec::json_schema::schema();
    jsonschema::validator_for(&schema).expect("the schema is a valid draft-07 schema")
}

fn as_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_schema_accepts_every_example() {
    let v = validator();
    let mut n = 0;
    for entry in std::fs::read_dir("examples").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let model = as_json(&path);
        let errors: Vec<String> = v.iter_errors(&model).map(|e| format!("{} at {}", e, e.instance_path())).collect();
        assert!(errors.is_empty(), "{} fails the schema:\n{}", path.display(), errors.join("\n"));
        n += 1;
    }
    assert!(n >= 3);
}

#[test]
fn the_schema_flags_unknown_keys_kinds_and_types() {
    let v = validator();
    for bad in [
        "unknown-key-kpp",
        "unknown-kind-pdi",
        "wrong-type-bits-string",
        "missing-period",
        "uppercase-block-id",
        "pin-name-with-newline-and-fence",
        "channel-name-with-escape-sequence",
    ] {
        let model = as_json(&Path::new("tests/bad").join(format!("{bad}.toml")));
        assert!(!v.is_valid(&model), "the schema accepts tests/bad/{bad}.toml");
    }
}
