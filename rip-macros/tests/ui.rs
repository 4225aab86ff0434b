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
