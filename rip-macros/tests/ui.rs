//! Compile-fail cases, each with its reviewed `.stderr`, and compile-pass cases for every example.
//! Regenerate the expected output with `TRYBUILD=overwrite cargo test -p rip-macros --test ui`,
//! then read every changed `.stderr` before committing it.

#[test]
fn ui() {
    // trybuild builds the cases in a scratch crate; point the macros back at this one, so that
    // `include_model!` paths resolve as they would in a user's crate.
    // SAFETY: set before any thread that reads the environment is started.
    unsafe { std::env::set_var("RIP_MANIFEST_DIR_OVERRIDE", env!("CARGO_MANIFEST_DIR")) };
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/pass/*.rs");
}

/// The README's macro example is `tests/pass/readme_example.rs`, which the `ui` test compiles.
#[test]
fn readme_example_is_the_compiled_one() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let start = readme.find("```rust\n").expect("the README has a Rust example") + "```rust\n".len();
    let end = start + readme[start..].find("```\n").expect("the example ends");
    let compiled =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/pass/readme_example.rs")).unwrap();
    assert_eq!(&readme[start..end], compiled, "update tests/pass/readme_example.rs with the README's example");
}
