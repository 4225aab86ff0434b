//! The build cache: compiled SIL libraries, keyed by a hash of everything that went into them.
//!
//! Folder: `$RIP_CACHE_DIR` if set, else `$XDG_CACHE_HOME/rip/sil`, else `$HOME/.cache/rip/sil`,
//! else `<temp>/rip-cache/sil`. A library is `<kind>-<hash>.so`, where the hash covers the kind,
//! the compiler's path, size and modification time, the flags and every source byte. Builds write
//! into a private temporary folder and `rename` the result into place, so concurrent builders
//! (tests in parallel, two `rip build`s) never see half a file: the last rename wins, and every
//! rename installs a complete, identical library.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The cache folder (created on demand by [`install`]).
pub fn dir() -> PathBuf {
    if let Some(d) = std::env::var_os("RIP_CACHE_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("rip/sil");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(h).join(".cache/rip/sil");
    }
    std::env::temp_dir().join("rip-cache/sil")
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

/// A fresh private folder for one build, inside the cache folder (so the final rename stays on
/// one file system).
pub fn scratch(tag: &str) -> std::io::Result<PathBuf> {
    static N: AtomicU64 = AtomicU64::new(0);
    let d = dir().join(format!(".build-{tag}-{}-{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

/// Moves a built file into the cache as `name`, atomically, and returns its path.
pub fn install(built: &Path, name: &str) -> std::io::Result<PathBuf> {
    let dest = dir().join(name);
    std::fs::rename(built, &dest)?;
    Ok(dest)
}

/// A private copy of a cached library, for code with global state (the firmware): `dlopen` of one
/// path twice gives one instance, so each controller loads its own copy. The copy is unlinked
/// once loaded.
pub fn private_copy(lib: &Path) -> std::io::Result<PathBuf> {
    static N: AtomicU64 = AtomicU64::new(0);
    let stem = lib.file_stem().and_then(|s| s.to_str()).unwrap_or("lib");
    let d = dir().join(format!(".{stem}-{}-{}.so", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
    std::fs::copy(lib, &d)?;
    Ok(d)
}
