//! The build cache: compiled SIL libraries, keyed by a hash of everything that went into them.
//!
//! A library in the cache is code this process will run, so the cache must be a folder nobody
//! else can write to ([`crate::private::check_dir`]), and every library is checked again before
//! it is loaded.
//!
//! - **Folder.** `$RIP_CACHE_DIR` if set; it must be private, else every SIL build fails with
//!   [`SilError::Cache`] (exit code 2) saying why. Else `$XDG_CACHE_HOME/rip/sil`, else
//!   `$HOME/.cache/rip/sil`, created with mode 0700 and used if private. If neither variable is
//!   set, or that folder is not private, libraries are built in a fresh private temporary folder
//!   for this run only (removed by [`cleanup`]), with one `note:` line on stderr: there is no
//!   shared fallback such as `/tmp/rip-cache`, which any user could fill.
//! - **Names.** `<kind>-<key>-<sha256>.so`: the key ([`key`]) covers the kind, the compiler's
//!   path, size and modification time, the flags and every source byte; the sha256 is of the
//!   library's own bytes, taken when it was built. [`find`] and [`load`] accept a file only if it
//!   is a regular file of this user that nobody else may write to ([`crate::private::check_file`])
//!   and its bytes hash to its name, so a file planted or copied in under the expected name, or
//!   a corrupted one, is rebuilt rather than loaded.
//! - **Builds** happen in a private scratch folder with a random name ([`scratch`]) and are
//!   renamed into place, so concurrent builders (tests in parallel, two `rip build`s) never see
//!   half a file; each rename installs a complete library under its own content hash.

use super::SilError;
use crate::private;
use libloading::Library;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// The private temporary folder used when there is no private cache folder.
static PRIVATE: Mutex<Option<tempfile::TempDir>> = Mutex::new(None);

/// The cache folder, resolved (and created) once per process.
///
/// # Errors
/// [`SilError::Cache`] when `$RIP_CACHE_DIR` is set but not private, or no private folder can be
/// made at all.
pub fn dir() -> Result<&'static Path, SilError> {
    static DIR: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match DIR.get_or_init(resolve) {
        Ok(p) => Ok(p.as_path()),
        Err(e) => Err(SilError::Cache(e.clone())),
    }
}

fn var(name: &str) -> Option<std::ffi::OsString> {
    std::env::var_os(name).filter(|v| !v.is_empty())
}

fn prepare(d: &Path) -> Result<PathBuf, String> {
    private::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    private::check_dir(d)
}

fn resolve() -> Result<PathBuf, String> {
    if let Some(d) = var("RIP_CACHE_DIR") {
        return prepare(Path::new(&d)).map_err(|why| {
            format!(
                "RIP_CACHE_DIR={} cannot hold libraries rip will load: {why}; point it at a folder only you can write to",
                Path::new(&d).display()
            )
        });
    }
    let default = var("XDG_CACHE_HOME")
        .map(|d| PathBuf::from(d).join("rip/sil"))
        .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache/rip/sil")));
    let why = match &default {
        Some(d) => match prepare(d) {
            Ok(p) => return Ok(p),
            Err(why) => format!("the cache folder cannot be used ({why})"),
        },
        None => "neither HOME nor XDG_CACHE_HOME is set".to_string(),
    };
    let tmp = private::temp_dir("rip-sil-").map_err(|e| format!("cannot create a private temporary folder: {e}"))?;
    let path = private::check_dir(tmp.path()).map_err(|e| format!("the temporary folder is not private: {e}"))?;
    eprintln!(
        "note: SIL libraries are not cached: {why}; building them in {} for this run (set RIP_CACHE_DIR to a private folder to cache them)",
        path.display()
    );
    *PRIVATE.lock().unwrap_or_else(|p| p.into_inner()) = Some(tmp);
    Ok(path)
}

/// Removes the private temporary folder of this run, if one was made (see the module docs).
/// Libraries already loaded stay loaded; call it just before the process exits.
pub fn cleanup() {
    drop(PRIVATE.lock().unwrap_or_else(|p| p.into_inner()).take());
}

/// The key of a build: kind, tool identity, flags and sources.
pub fn key(kind: &str, tool: &Path, flags: &[&str], sources: &[(&str, &[u8])]) -> String {
    let mut bytes = Vec::new();
    let mut put = |b: &[u8]| {
        bytes.extend_from_slice(&(b.len() as u64).to_le_bytes());
        bytes.extend_from_slice(b);
    };
    put(kind.as_bytes());
    put(tool.as_os_str().as_encoded_bytes());
    if let Ok(m) = std::fs::metadata(tool) {
        put(&m.len().to_le_bytes());
        let t = m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok());
        put(&t.map_or(0, |d| d.as_nanos()).to_le_bytes());
    }
    for f in flags {
        put(f.as_bytes());
    }
    for (name, src) in sources {
        put(name.as_bytes());
        put(src);
    }
    crate::sha256_hex(&bytes)[..24].to_string()
}

/// The sha256 a cached library's name says its bytes have, if the name has the cache's form.
fn named_hash(lib: &Path) -> Option<&str> {
    let name = lib.file_name()?.to_str()?.strip_suffix(".so")?;
    let (_, hash) = name.rsplit_once('-')?;
    (hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))).then_some(hash)
}

/// Reads the cached library `lib` if it may be loaded: a private file in a private folder, whose
/// bytes hash to its name.
///
/// # Errors
/// Why it may not, in words.
pub fn verified(lib: &Path) -> Result<Vec<u8>, String> {
    let folder = lib.parent().ok_or_else(|| format!("{} is not in a folder", lib.display()))?;
    private::check_dir(folder)?;
    private::check_file(lib)?;
    let want = named_hash(lib).ok_or_else(|| format!("{} is not named by its content hash", lib.display()))?;
    let bytes = std::fs::read(lib).map_err(|e| format!("{}: {e}", lib.display()))?;
    if crate::sha256_hex(&bytes) != want {
        return Err(format!("{} does not have the content it was built with", lib.display()));
    }
    Ok(bytes)
}

/// The cached library of `kind` under `key`, if there is one that passes [`verified`]. A file
/// under that key that fails is removed (the folder is ours), so that it is rebuilt.
pub fn find(kind: &str, key: &str) -> Result<Option<PathBuf>, SilError> {
    let dir = dir()?;
    let prefix = format!("{kind}-{key}-");
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(None) };
    let mut candidates: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".so")))
        .map(|e| e.path())
        .collect();
    candidates.sort();
    for c in candidates {
        match verified(&c) {
            Ok(_) => return Ok(Some(c)),
            Err(_) => {
                let _ = private::remove_entry(&c);
            }
        }
    }
    Ok(None)
}

/// A fresh private folder for one build, inside the cache folder (so the final rename stays on
/// one file system), with a random name; removed when dropped.
///
/// # Errors
/// [`SilError::Cache`], or [`SilError::Build`] when it cannot be created.
pub fn scratch(tag: &str) -> Result<tempfile::TempDir, SilError> {
    let dir = dir()?;
    private::temp_dir_in(dir, &format!(".build-{tag}-"))
        .map_err(|e| SilError::Build(format!("cannot create a build folder in {}: {e}", dir.display())))
}

/// Moves the library `built` into the cache as the library of `kind` under `key`, named by its
/// content hash, atomically, and returns its path.
///
/// # Errors
/// [`SilError::Cache`], or [`SilError::Build`] when it cannot be read or moved.
pub fn install(built: &Path, kind: &str, key: &str) -> Result<PathBuf, SilError> {
    let dir = dir()?;
    let bytes = std::fs::read(built).map_err(|e| SilError::Build(format!("cannot read {}: {e}", built.display())))?;
    let dest = dir.join(format!("{kind}-{key}-{}.so", crate::sha256_hex(&bytes)));
    std::fs::rename(built, &dest).map_err(|e| SilError::Build(format!("cannot install {}: {e}", dest.display())))?;
    Ok(dest)
}

/// Loads the cached library `lib` after checking it ([`verified`]).
///
/// # Errors
/// Why it was refused, or the loader's message.
pub fn load(lib: &Path) -> Result<Library, String> {
    verified(lib).map_err(|why| format!("refusing to load {}: {why}", lib.display()))?;
    // SAFETY: a library this user built from generated code, in a folder only this user can
    // write to, with the bytes it was built with; its initialisers do nothing.
    unsafe { Library::new(lib) }.map_err(|e| format!("cannot load {}: {e}", lib.display()))
}

/// Loads a private copy of the cached library `lib`, for code with global state (the firmware):
/// `dlopen` of one path twice gives one instance, so each controller loads its own copy. The copy
/// is written from the bytes just checked ([`verified`]) into a new file with a random name, and
/// unlinked once loaded.
///
/// # Errors
/// Why it was refused, or the loader's message.
pub fn load_private_copy(lib: &Path) -> Result<Library, String> {
    let bytes = verified(lib).map_err(|why| format!("refusing to load {}: {why}", lib.display()))?;
    let dir = lib.parent().unwrap_or(Path::new("."));
    let stem = lib.file_stem().and_then(|s| s.to_str()).unwrap_or("lib");
    let mut copy = tempfile::Builder::new()
        .prefix(&format!(".{stem}-"))
        .suffix(".so")
        .tempfile_in(dir)
        .map_err(|e| format!("cannot copy {}: {e}", lib.display()))?;
    copy.write_all(&bytes).and_then(|()| copy.flush()).map_err(|e| format!("cannot copy {}: {e}", lib.display()))?;
    // SAFETY: as `load`; the copy is a new file of ours (mode 0600) holding the checked bytes.
    let l = unsafe { Library::new(copy.path()) };
    drop(copy);
    l.map_err(|e| format!("cannot load {}: {e}", lib.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn a_library_is_accepted_only_if_its_bytes_hash_to_its_name() {
        let t = private::temp_dir("rip-cache-test-").unwrap();
        let good = b"built bytes";
        let name = format!("core-0123-{}.so", crate::sha256_hex(good));
        let lib = t.path().join(&name);
        std::fs::write(&lib, good).unwrap();
        assert_eq!(verified(&lib).unwrap(), good);
        // The right name, the wrong content.
        std::fs::write(&lib, b"planted bytes").unwrap();
        assert!(verified(&lib).unwrap_err().contains("does not have the content"));
        // Not named by a hash at all (the old `<kind>-<key>.so`).
        let old = t.path().join("core-0123.so");
        std::fs::write(&old, good).unwrap();
        assert!(verified(&old).unwrap_err().contains("not named by its content hash"));
        // Content and name agree, but others may write to the file or to its folder.
        std::fs::write(&lib, good).unwrap();
        std::fs::set_permissions(&lib, std::fs::Permissions::from_mode(0o666)).unwrap();
        assert!(verified(&lib).unwrap_err().contains("writable by other users"));
        std::fs::set_permissions(&lib, std::fs::Permissions::from_mode(0o644)).unwrap();
        std::fs::set_permissions(t.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
        assert!(verified(&lib).unwrap_err().contains("writable by other users (mode 0777)"));
        std::fs::set_permissions(t.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
        assert!(load(&t.path().join("core-0123.so")).unwrap_err().starts_with("refusing to load"));
    }

    #[test]
    fn names_carry_a_full_content_hash() {
        let h = "ab".repeat(32);
        assert_eq!(named_hash(Path::new(&format!("/c/core-0123-{h}.so"))), Some(h.as_str()));
        for bad in ["/c/core-0123.so", "/c/core-0123-abc.so", "/c/x.so", "/c/core-0123-{h}.dll"] {
            assert_eq!(named_hash(Path::new(bad)), None, "{bad}");
        }
        assert_eq!(named_hash(Path::new(&format!("/c/core-0123-{}.so", "AB".repeat(32)))), None);
    }
}
