//! Same model, same bytes: `rip gen` run twice, from two working directories with different
//! environments, writes byte-identical trees.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).expect("the output folder exists") {
            let p = entry.expect("an entry").path();
            if p.is_dir() {
                todo.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                files.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

#[test]
fn two_runs_from_different_places_give_identical_trees() {
    let exe = common::rip_exe();
    let base = rip_codegen::private::temp_dir("rip-determinism-").expect("a private folder").keep();
    let (a, b) = (base.join("one"), base.join("two/deeper"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let model = common::root().join("examples/paper-rip.toml");
    // Run one: absolute model path. Run two: a relative path, other locale, time zone, user.
    std::fs::copy(&model, b.join("paper-rip.toml")).unwrap();
    for target in common::TARGETS {
        common::run(
            Command::new(&exe)
                .current_dir(&a)
                .env("TZ", "UTC")
                .env("LANG", "C")
                .arg("gen")
                .arg(&model)
                .args(["--target", target, "--out", "gen"]),
        );
        common::run(
            Command::new(&exe)
                .current_dir(&b)
                .env("TZ", "Asia/Jakarta")
                .env("LANG", "id_ID.UTF-8")
                .env("USER", "someone-else")
                .env("SOURCE_DATE_EPOCH", "1")
                .args(["gen", "paper-rip.toml", "--target", target, "--out", "gen"]),
        );
        let (ta, tb) = (tree(&a.join("gen")), tree(&b.join("gen")));
        assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>());
        for (name, bytes) in &ta {
            assert!(bytes == &tb[name], "{target}: {name} differs between the two runs");
        }
        std::fs::remove_dir_all(a.join("gen")).unwrap();
        std::fs::remove_dir_all(b.join("gen")).unwrap();
    }
    let _ = std::fs::remove_dir_all(&base);
}
