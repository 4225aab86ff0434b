//! Local security (issue 11): what another user of the machine can plant must not run inside or be
//! written by a `rip` they do not own, and model text must not act on the terminal.
//!
//! Where the tests run as root (as CI does), the attacker's part runs as `nobody` through
//! `setpriv`, as it would on a shared machine; otherwise it runs as the same user, and the planted
//! folders are world-writable instead.

use rip_codegen::sil::{self, Kind, Unit};
use rip_codegen::tools::{self, Tool};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SETPRIV: Tool = Tool::program("setpriv", "util-linux");
/// The attacker's uid and gid when the tests run as root.
const NOBODY: u32 = 65534;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rip() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rip"));
    c.current_dir(root()).env("NO_COLOR", "1");
    c
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

/// A fresh folder that every user may write into, like `/tmp` (mode 1777).
fn shared_tmp() -> tempfile::TempDir {
    let d = tempfile::Builder::new().prefix("rip-security-").tempdir().expect("a temporary folder");
    std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o1777)).unwrap();
    d
}

fn running_as_root(probe_dir: &Path) -> bool {
    let probe = probe_dir.join(".whoami");
    std::fs::write(&probe, b"").unwrap();
    let uid = std::fs::metadata(&probe).unwrap().uid();
    std::fs::remove_file(&probe).unwrap();
    uid == 0
}

/// `setpriv`, when we are root and can become `nobody` with it.
fn drop_privileges(dir: &Path) -> Option<PathBuf> {
    if running_as_root(dir) { tools::require_or_skip(SETPRIV) } else { None }
}

/// Runs `script` with `sh` as the attacker: `nobody` when we are root (and have `setpriv`), else
/// ourselves, planting into world-writable folders.
fn as_attacker(dir: &Path, script: &str) {
    let mut cmd = match drop_privileges(dir) {
        Some(setpriv) => {
            let mut c = Command::new(setpriv);
            c.args(["--reuid", &NOBODY.to_string(), "--regid", &NOBODY.to_string(), "--clear-groups", "sh", "-c"]);
            c
        }
        None => {
            let mut c = Command::new("sh");
            c.arg("-c");
            c
        }
    };
    let out = cmd.arg(script).current_dir(dir).output().expect("the attacker's shell runs");
    assert!(out.status.success(), "planting failed: {}", text(&out));
}

/// A shared library whose constructor writes `marker`: it proves it ran if the marker appears.
fn evil_library(dir: &Path, marker: &Path) -> PathBuf {
    let cc = sil::build::c_compiler().expect("a C compiler");
    let src = dir.join("evil.c");
    std::fs::write(
        &src,
        format!(
            "#include <stdio.h>\n__attribute__((constructor)) static void planted(void) {{\n  FILE *f = fopen(\"{}\", \"w\");\n  if (f) {{ fputs(\"pwned\\n\", f); fclose(f); }}\n}}\n",
            marker.display()
        ),
    )
    .unwrap();
    let lib = dir.join("evil.so");
    let out = Command::new(cc).args(["-shared", "-fPIC", "-o"]).arg(&lib).arg(&src).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    std::fs::set_permissions(&lib, std::fs::Permissions::from_mode(0o755)).unwrap();
    lib
}

/// The model the cache tests verify, and the cache key its C core is built under.
fn model_and_key(file: &str) -> (PathBuf, String) {
    let path = root().join(file);
    let checked = rip_model::check_file(&path).unwrap();
    let model = checked.model.expect("a valid example");
    let unit = Unit::generate(&model, checked.source.text.as_bytes(), Kind::C).unwrap();
    let name = &unit.program.name;
    let find = |p: &str| unit.files.iter().find(|f| f.path == p).unwrap();
    let (c, h) = (find(&format!("{name}.c")), find(&format!("{name}.h")));
    let cc = sil::build::c_compiler().unwrap();
    let key = sil::cache::key(
        "core",
        &cc,
        sil::build::C_FLAGS,
        &[(c.path.as_str(), c.contents.as_slice()), (h.path.as_str(), h.contents.as_slice())],
    );
    (path, key)
}

/// Shell commands that plant `lib` in `dir` under every name the cache could look `key` up by.
fn plant_script(dir: &Path, lib: &Path, key: &str, content_hash: &str) -> String {
    let d = dir.display();
    let l = lib.display();
    format!(
        "mkdir -p {d} && {{ chmod 777 {d} 2>/dev/null || true; }} && cp {l} {d}/core-{key}.so && cp {l} {d}/core-{key}-{content_hash}.so && chmod 777 {d}/*.so"
    )
}

fn sha256_hex(bytes: &[u8]) -> String {
    rip_codegen::sha256_hex(bytes)
}

/// With `HOME` and `XDG_CACHE_HOME` unset, rip used to fall back to a shared `<tmp>/rip-cache/sil`
/// and load whatever library it found there under the expected name.
#[test]
fn a_library_planted_in_the_shared_fallback_cache_never_runs() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let tmp = shared_tmp();
    let marker = tmp.path().join("marker");
    let lib = evil_library(tmp.path(), &marker);
    let (model, key) = model_and_key("examples/paper-rip-m4.toml");
    let hash = sha256_hex(&std::fs::read(&lib).unwrap());
    let fallback = tmp.path().join("rip-cache/sil");
    as_attacker(tmp.path(), &plant_script(&fallback, &lib, &key, &hash));
    let out = rip()
        .args(["verify", "--no-pil", "--json"])
        .arg(&model)
        .env_remove("HOME")
        .env_remove("XDG_CACHE_HOME")
        .env_remove("RIP_CACHE_DIR")
        .env("TMPDIR", tmp.path())
        .output()
        .unwrap();
    assert!(!marker.exists(), "rip loaded a library another user planted in {}:\n{}", fallback.display(), text(&out));
    // 0 or 1: verify ran to its verdicts (the paper model's own requirement fails, exit 1).
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().filter(|l| l.starts_with("note:") && l.contains("cache")).count(), 1, "{err}");
}

/// An explicit `RIP_CACHE_DIR` that other users can write to is an invalid argument.
#[test]
fn a_world_writable_rip_cache_dir_is_refused_with_exit_2() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let tmp = shared_tmp();
    let marker = tmp.path().join("marker");
    let lib = evil_library(tmp.path(), &marker);
    let (model, key) = model_and_key("examples/paper-rip-m4.toml");
    let hash = sha256_hex(&std::fs::read(&lib).unwrap());
    // The user's own folder, left writable by everyone.
    let cache = tmp.path().join("cache");
    std::fs::create_dir(&cache).unwrap();
    std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o777)).unwrap();
    as_attacker(tmp.path(), &plant_script(&cache, &lib, &key, &hash));
    let out = rip().args(["verify", "--no-pil"]).arg(&model).env("RIP_CACHE_DIR", &cache).output().unwrap();
    assert!(!marker.exists(), "rip loaded a library from a world-writable RIP_CACHE_DIR:\n{}", text(&out));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("RIP_CACHE_DIR") && err.contains("writable by other users (mode 0777)"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line, with the reason: {err}");
    // A folder of another user is refused too, whatever its mode.
    if drop_privileges(tmp.path()).is_some() {
        let theirs = tmp.path().join("theirs");
        as_attacker(tmp.path(), &format!("mkdir -m 755 {}", theirs.display()));
        let out = rip().args(["verify", "--no-pil"]).arg(&model).env("RIP_CACHE_DIR", &theirs).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("belongs to uid 65534"), "{err}");
    }
}

/// In the user's own cache folder, a file under the expected name whose content is not what was
/// built (planted, copied in, or corrupted) is rebuilt, never loaded.
#[test]
fn a_cached_library_whose_content_does_not_match_is_rebuilt_not_loaded() {
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let marker = tmp.path().join("marker");
    let lib = evil_library(tmp.path(), &marker);
    let (model, key) = model_and_key("examples/paper-rip-m4.toml");
    let cache = tmp.path().join("cache");
    std::fs::create_dir(&cache).unwrap();
    std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o700)).unwrap();
    // The right names, the wrong content: the name's hash is not the file's.
    std::fs::copy(&lib, cache.join(format!("core-{key}.so"))).unwrap();
    std::fs::copy(&lib, cache.join(format!("core-{key}-{}.so", "0".repeat(64)))).unwrap();
    let out = rip().args(["verify", "--no-pil", "--json"]).arg(&model).env("RIP_CACHE_DIR", &cache).output().unwrap();
    assert!(!marker.exists(), "rip loaded a cached library whose content was not the one it built:\n{}", text(&out));
    // 0 or 1: verify ran to its verdicts (the paper model's own requirement fails, exit 1).
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
}

/// `rip verify` built its PIL firmware in a predictable `<tmp>/rip-verify-pil-<pid>/` and wrote
/// through whatever it found there: symbolic links planted by another user pointed its writes at
/// a victim file.
#[test]
fn verify_does_not_write_through_links_planted_in_its_scratch_folder() {
    for tool in rip_codegen::pil::Chip::CortexM4.tools() {
        if tools::require_or_skip(*tool).is_none() {
            return;
        }
    }
    let tmp = shared_tmp();
    let victim = tmp.path().join("victim.txt");
    std::fs::write(&victim, "precious\n").unwrap();
    std::fs::set_permissions(&victim, std::fs::Permissions::from_mode(0o644)).unwrap();
    let model = root().join("examples/paper-rip-m4.toml");
    let checked = rip_model::check_file(&model).unwrap();
    let m = checked.model.expect("a valid example");
    let chip = rip_codegen::pil::Chip::CortexM4;
    let (program, files) = rip_codegen::pil::files(&m, checked.source.text.as_bytes(), chip).unwrap();
    let mut names: Vec<String> = files.into_iter().map(|(p, _)| p).collect();
    names.extend([format!("{}.o", program.name), "firmware-pil.elf".into()]);
    // rip waits for the go-ahead, so its pid is known before it runs (`exec` keeps the pid).
    let go = tmp.path().join("go");
    let child = Command::new("sh")
        .arg("-c")
        .arg("while [ ! -e \"$GO\" ]; do sleep 0.01; done; exec \"$RIP\" verify --json \"$MODEL\"")
        .env("GO", &go)
        .env("RIP", env!("CARGO_BIN_EXE_rip"))
        .env("MODEL", &model)
        .env("TMPDIR", tmp.path())
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let scratch = tmp.path().join(format!("rip-verify-pil-{}", child.id()));
    let mut script = String::new();
    for chip in rip_codegen::pil::Chip::ALL {
        let d = scratch.join(format!("pil-{chip}"));
        script.push_str(&format!("mkdir -p {} && ", d.display()));
        for n in &names {
            script.push_str(&format!("ln -s {} {}/{n} && ", victim.display(), d.display()));
        }
    }
    script.push_str(&format!("chmod -R 777 {}", scratch.display()));
    as_attacker(tmp.path(), &script);
    std::fs::write(&go, b"").unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "precious\n",
        "rip wrote through a planted link into the victim file:\n{}",
        text(&out)
    );
    // 0 or 1: verify ran to its verdicts (the paper model's own requirement fails, exit 1).
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
}

/// Pin and channel names land in the generated code's comments and in the Rust crate's docs: a
/// line break and a fence there would open a code block that `cargo test` runs as a doctest.
#[test]
fn a_pin_name_with_a_newline_and_a_fence_is_refused_at_its_line() {
    let o = rip().args(["check", "tests/bad/pin-name-with-newline-and-fence.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--> tests/bad/pin-name-with-newline-and-fence.toml:15:"), "{err}");
    assert!(err.contains("not a valid pin name"), "{err}");
    let o = rip().args(["check", "tests/bad/channel-name-with-escape-sequence.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--> tests/bad/channel-name-with-escape-sequence.toml:11:"), "{err}");
    assert!(err.contains("not a valid channel name"), "{err}");
}

/// A character that acts on a terminal instead of printing: C0 controls but line feed and tab,
/// DEL, C1 controls, and the Unicode bidirectional overrides and isolates.
fn acts_on_a_terminal(c: char) -> bool {
    (c < ' ' && c != '\n' && c != '\t')
        || ('\u{7f}'..='\u{9f}').contains(&c)
        || ('\u{202a}'..='\u{202e}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

fn assert_inert(what: &str, o: &Output) {
    for (stream, bytes) in [("stdout", &o.stdout), ("stderr", &o.stderr)] {
        let s = String::from_utf8_lossy(bytes);
        if let Some(c) = s.chars().find(|&c| acts_on_a_terminal(c)) {
            panic!("`{what}` printed {c:?} on {stream}:\n{}", s.escape_debug());
        }
    }
}

/// Model text with ESC [31m (colour), an OSC sequence (window title, hyperlink), a C1 CSI and a
/// bidi override, in every free-text field; and the same in a channel and a scenario name, which
/// are refused.
#[test]
fn model_text_never_reaches_the_terminal_as_control_characters() {
    let tmp = tempfile::tempdir().unwrap();
    let evil = r"\u001b[31mred\u001b[0m \u001b]0;owned\u0007 \u001b]8;;http://x\u0007link\u001b]8;;\u0007 \u009b2J \u202egnirts";
    let src = std::fs::read_to_string(root().join("examples/paper-rip-m4.toml")).unwrap();
    // Short runs: every scenario 0.5 s (the requirements may fail; the exit code is not the point).
    let short: String = src
        .lines()
        .map(|l| if l.starts_with("duration") { "duration = \"0.5 s\"".to_string() } else { l.to_string() })
        .map(|l| l.replace("description = \"", &format!("description = \"{evil} ")))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(short.matches(evil).count() >= 4, "the model, its blocks and scenarios have descriptions");
    let valid = tmp.path().join("evil-text.toml");
    std::fs::write(&valid, &short).unwrap();
    let channel = tmp.path().join("evil-channel.toml");
    std::fs::write(&channel, short.replace("\"ADC0\"", &format!("\"ADC0{evil}\""))).unwrap();
    let scenario = tmp.path().join("evil-scenario.toml");
    std::fs::write(&scenario, short.replace("name = \"tap\"", &format!("name = \"tap{evil}\""))).unwrap();
    let out = tmp.path().join("out");
    let m = |p: &Path| p.display().to_string();
    let cc = tools::require_or_skip(tools::GCC).is_some();
    for (model, valid) in [(&valid, true), (&channel, false), (&scenario, false)] {
        let runs: Vec<Vec<String>> = vec![
            vec!["check".into(), m(model)],
            vec!["check".into(), "--json".into(), m(model)],
            vec!["analyze".into(), m(model)],
            vec!["sim".into(), m(model)],
            vec!["sim".into(), "--json".into(), m(model)],
            vec!["sim".into(), m(model), "--scenario".into(), format!("nope\u{1b}[31m")],
            vec!["build".into(), "--no-pil".into(), m(model), "--out".into(), m(&out)],
        ];
        for args in runs {
            if args[0] == "build" && !cc {
                continue;
            }
            let o = rip().args(&args).output().unwrap();
            let what = args.join(" ");
            assert_inert(&what, &o);
            let expected: &[i32] = match (valid, args[0].as_str()) {
                (false, _) => &[2],
                (true, "check" | "analyze") => &[0],
                (true, _) if args.iter().any(|a| a == "--scenario") => &[2],
                // Half-second runs may fail their requirements.
                (true, _) => &[0, 1],
            };
            let code = o.status.code().unwrap_or(-1);
            assert!(expected.contains(&code), "{what}: exit {code}\n{}", text(&o));
        }
    }
    // The report drops them too.
    if !cc {
        return;
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!html.chars().any(acts_on_a_terminal), "report.html keeps control characters");
}

/// A victim file and a folder everyone may write to (as a shared `--out` under `/tmp`), where the
/// attacker plants links to the victim under `names`.
fn planted_out_folder(tmp: &Path, names: &[String]) -> (PathBuf, PathBuf) {
    let victim = tmp.join("victim.txt");
    std::fs::write(&victim, "precious\n").unwrap();
    std::fs::set_permissions(&victim, std::fs::Permissions::from_mode(0o644)).unwrap();
    let out = tmp.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o777)).unwrap();
    let links: Vec<String> =
        names.iter().map(|n| format!("ln -s {} {}/{n}", victim.display(), out.display())).collect();
    as_attacker(tmp, &links.join(" && "));
    (victim, out)
}

/// `rip pil --out DIR` writes its sources and the compilers' outputs by name into DIR: a link
/// planted at one of those names is replaced, not written through (the folder is not rip's, so
/// it takes `--force`, and is then replaced whole).
#[test]
fn pil_replaces_links_planted_in_its_output_folder() {
    for tool in rip_codegen::pil::Chip::CortexM4.tools() {
        if tools::require_or_skip(*tool).is_none() {
            return;
        }
    }
    let tmp = shared_tmp();
    let model = root().join("examples/paper-rip-m4.toml");
    let checked = rip_model::check_file(&model).unwrap();
    let m = checked.model.expect("a valid example");
    let chip = rip_codegen::pil::Chip::CortexM4;
    let (program, files) = rip_codegen::pil::files(&m, checked.source.text.as_bytes(), chip).unwrap();
    let mut names: Vec<String> = files.into_iter().map(|(p, _)| p).collect();
    names.extend([format!("{}.o", program.name), "firmware-pil.elf".into()]);
    let (victim, out) = planted_out_folder(tmp.path(), &names);
    let o = rip()
        .args(["pil", "--target", "cortex-m4", "--duration", "0.2 s", "--json", "--force"])
        .arg(&model)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n", "written through a link:\n{}", text(&o));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    for n in &names {
        assert!(std::fs::symlink_metadata(out.join(n)).unwrap().file_type().is_file(), "{n} is a plain file now");
    }
}

/// `rip sim --out DIR` and `rip build --out DIR` wrote `DIR/.NAME.tmp` and renamed it: a link
/// planted under that predictable name pointed the write at a victim file.
#[test]
fn sim_and_build_outputs_are_not_written_through_planted_links() {
    let tmp = shared_tmp();
    let names: Vec<String> =
        [".trace.csv.tmp", ".sim.svg.tmp", ".model.json.tmp", ".report.html.tmp"].map(String::from).to_vec();
    let (victim, out) = planted_out_folder(tmp.path(), &names);
    let o = rip()
        .args(["sim", "examples/paper-rip-m4.toml", "--scenario", "tap", "--duration", "0.5 s", "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(out.join("trace.csv").is_file(), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n", "rip sim wrote through a link:\n{}", text(&o));
    if tools::require_or_skip(tools::GCC).is_none() {
        return;
    }
    // The folder holds rip sim's files and the planted links, so it needs --force: rip build then
    // replaces the folder whole, removing the links, never writing through them.
    let o =
        rip().args(["build", "--no-pil", "--force", "examples/paper-rip-m4.toml", "--out"]).arg(&out).output().unwrap();
    assert!(out.join("report.html").is_file(), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "precious\n",
        "rip build wrote through a link:\n{}",
        text(&o)
    );
}
