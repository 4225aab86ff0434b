//! Files and folders other users of the machine cannot plant, swap or redirect.
//!
//! - [`check_dir`]: a folder is *private* when it belongs to us (the effective user) and nobody
//!   else may write to it, and every folder above it belongs to us or to root and is not writable
//!   by others either, unless it is sticky (as `/tmp`: others may add entries there but not
//!   rename or delete ours). Only then can nobody else put a file in it, or swap it for theirs.
//! - [`check_file`]: a file is *ours* when it is a regular file (not a link), belongs to us and
//!   nobody else may write to it.
//! - [`temp_dir`], [`temp_dir_in`]: fresh folders with random names, mode 0700.
//! - [`write_new`], [`replace_file`], [`create_dir_new`]: writers that never follow a symbolic
//!   link (or write through a hard link) found where they write: they create the entry with
//!   `O_CREAT | O_EXCL`, which fails on any existing entry, links included.

use std::fs::{self, OpenOptions, Permissions};
use std::io::{self, Write};
use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// The effective user id of this process.
pub fn euid() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// Group- or other-writable.
const SHARED_WRITE: u32 = 0o022;
/// The sticky bit.
const STICKY: u32 = 0o1000;

fn who(uid: u32) -> String {
    if uid == 0 { "root (uid 0)".to_string() } else { format!("uid {uid}") }
}

/// Checks that `dir` is private (see the module docs) and returns its canonical path, which the
/// caller should use from then on, so that a link on the way cannot be re-pointed later.
///
/// # Errors
/// Why it is not private, in words: which folder, whose it is, or its mode.
pub fn check_dir(dir: &Path) -> Result<PathBuf, String> {
    let real = fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let me = euid();
    let meta = fs::metadata(&real).map_err(|e| format!("{}: {e}", real.display()))?;
    if !meta.is_dir() {
        return Err(format!("{} is not a folder", real.display()));
    }
    if meta.uid() != me {
        return Err(format!("{} belongs to {}, not to this user ({})", real.display(), who(meta.uid()), who(me)));
    }
    let mode = meta.mode() & 0o7777;
    if mode & SHARED_WRITE != 0 {
        return Err(format!("{} is writable by other users (mode {mode:04o})", real.display()));
    }
    for up in real.ancestors().skip(1) {
        let m = fs::metadata(up).map_err(|e| format!("{}: {e}", up.display()))?;
        let mode = m.mode() & 0o7777;
        if m.uid() != me && m.uid() != 0 {
            return Err(format!(
                "{} (above {}) belongs to {}, who could replace what is below it",
                up.display(),
                real.display(),
                who(m.uid())
            ));
        }
        if mode & SHARED_WRITE != 0 && mode & STICKY == 0 {
            return Err(format!(
                "{} (above {}) is writable by other users and not sticky (mode {mode:04o})",
                up.display(),
                real.display()
            ));
        }
    }
    Ok(real)
}

/// Checks that `path` is a regular file of ours that nobody else may write to; returns its size.
///
/// # Errors
/// Why not, in words.
pub fn check_file(path: &Path) -> Result<u64, String> {
    let meta = fs::symlink_metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !meta.file_type().is_file() {
        return Err(format!("{} is not a regular file", path.display()));
    }
    let me = euid();
    if meta.uid() != me {
        return Err(format!("{} belongs to {}, not to this user ({})", path.display(), who(meta.uid()), who(me)));
    }
    let mode = meta.mode() & 0o7777;
    if mode & SHARED_WRITE != 0 {
        return Err(format!("{} is writable by other users (mode {mode:04o})", path.display()));
    }
    Ok(meta.len())
}

/// Creates `dir` and any missing parents, each new one with mode 0700. Existing ones are left
/// as they are (check them with [`check_dir`]).
///
/// # Errors
/// As [`std::fs::DirBuilder::create`].
pub fn create_dir_all(dir: &Path) -> io::Result<()> {
    fs::DirBuilder::new().recursive(true).mode(0o700).create(dir)
}

/// A fresh folder with a random name starting with `prefix`, mode 0700, in the system's
/// temporary folder; removed when dropped.
///
/// # Errors
/// When it cannot be created.
pub fn temp_dir(prefix: &str) -> io::Result<tempfile::TempDir> {
    temp_dir_in(&std::env::temp_dir(), prefix)
}

/// [`temp_dir`] inside `parent`.
///
/// # Errors
/// When it cannot be created.
pub fn temp_dir_in(parent: &Path, prefix: &str) -> io::Result<tempfile::TempDir> {
    tempfile::Builder::new().prefix(prefix).permissions(Permissions::from_mode(0o700)).tempdir_in(parent)
}

/// Creates the file `path` with `bytes`; fails if anything, a link included, is already there.
/// New files get mode 0666 less the umask, as `std::fs::write` gives them.
///
/// # Errors
/// [`io::ErrorKind::AlreadyExists`] when the entry exists; other I/O errors.
pub fn write_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(rustix::fs::OFlags::NOFOLLOW.bits() as i32)
        .open(path)?;
    f.write_all(bytes)
}

/// Writes `bytes` as the file `path`: an existing file or link there is removed first (a link,
/// not what it points to), then the file is created as by [`write_new`]. A folder there is an
/// error.
///
/// # Errors
/// I/O errors; [`io::ErrorKind::AlreadyExists`] if something reappears between the two steps.
pub fn replace_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    remove_entry(path)?;
    write_new(path, bytes)
}

/// Removes the file or link `path`, never what a link points to; nothing there is fine, a
/// folder there is an error.
///
/// # Errors
/// I/O errors, and a folder in the way.
pub fn remove_entry(path: &Path) -> io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            Err(io::Error::new(io::ErrorKind::AlreadyExists, format!("{} is a folder, not a file", path.display())))
        }
        Ok(_) => fs::remove_file(path),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Creates the folder `dir` (its parent must exist), or accepts one that is already there if it
/// is a real folder, not a link to one.
///
/// # Errors
/// I/O errors, and anything but a folder in the way.
pub fn create_dir_new(dir: &Path) -> io::Result<()> {
    match fs::create_dir(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => match fs::symlink_metadata(dir) {
            Ok(m) if m.is_dir() => Ok(()),
            _ => Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("{} exists and is not a folder (a link is not followed)", dir.display()),
            )),
        },
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chmod(p: &Path, mode: u32) {
        fs::set_permissions(p, Permissions::from_mode(mode)).unwrap();
    }

    #[test]
    fn a_folder_others_can_write_to_is_not_private() {
        let t = temp_dir("rip-private-test-").unwrap();
        let d = t.path().join("cache");
        create_dir_all(&d).unwrap();
        assert_eq!(fs::metadata(&d).unwrap().mode() & 0o777, 0o700, "created 0700");
        assert_eq!(check_dir(&d).unwrap(), fs::canonicalize(&d).unwrap());
        chmod(&d, 0o777);
        let e = check_dir(&d).unwrap_err();
        assert!(e.contains("writable by other users (mode 0777)"), "{e}");
        chmod(&d, 0o1777);
        assert!(check_dir(&d).is_err(), "sticky is not enough for the folder itself");
        chmod(&d, 0o755);
        check_dir(&d).unwrap();
        // A parent others can write to, not sticky: what is below it can be swapped.
        chmod(t.path(), 0o777);
        let e = check_dir(&d).unwrap_err();
        assert!(e.contains("not sticky"), "{e}");
        // Sticky, as /tmp: fine.
        chmod(t.path(), 0o1777);
        check_dir(&d).unwrap();
        chmod(t.path(), 0o700);
    }

    #[test]
    fn a_folder_or_file_of_another_user_is_not_ours() {
        if euid() != 0 {
            println!("skipped: needs root to give a file to another user");
            return;
        }
        let t = temp_dir("rip-private-test-").unwrap();
        let d = t.path().join("theirs");
        create_dir_all(&d).unwrap();
        std::os::unix::fs::chown(&d, Some(65534), Some(65534)).unwrap();
        let e = check_dir(&d).unwrap_err();
        assert!(e.contains("belongs to uid 65534"), "{e}");
        let below = d.join("below");
        create_dir_all(&below).unwrap();
        std::os::unix::fs::chown(&below, Some(0), Some(0)).unwrap();
        let e = check_dir(&below).unwrap_err();
        assert!(e.contains("who could replace what is below it"), "{e}");
        let f = t.path().join("lib.so");
        fs::write(&f, b"x").unwrap();
        chmod(&f, 0o755);
        assert_eq!(check_file(&f).unwrap(), 1);
        std::os::unix::fs::chown(&f, Some(65534), None).unwrap();
        assert!(check_file(&f).unwrap_err().contains("belongs to uid 65534"));
    }

    #[test]
    fn files_are_checked_without_following_links() {
        let t = temp_dir("rip-private-test-").unwrap();
        let f = t.path().join("lib.so");
        fs::write(&f, b"x").unwrap();
        chmod(&f, 0o644);
        check_file(&f).unwrap();
        chmod(&f, 0o666);
        assert!(check_file(&f).unwrap_err().contains("writable by other users"));
        chmod(&f, 0o644);
        let link = t.path().join("link.so");
        std::os::unix::fs::symlink(&f, &link).unwrap();
        assert!(check_file(&link).unwrap_err().contains("not a regular file"));
    }

    #[test]
    fn temporary_folders_are_0700_with_random_names() {
        let (a, b) = (temp_dir("rip-x-").unwrap(), temp_dir("rip-x-").unwrap());
        assert_ne!(a.path(), b.path());
        for d in [&a, &b] {
            assert_eq!(fs::metadata(d.path()).unwrap().mode() & 0o7777, 0o700);
        }
    }

    #[test]
    fn writers_never_follow_a_planted_link() {
        let t = temp_dir("rip-private-test-").unwrap();
        let victim = t.path().join("victim");
        fs::write(&victim, b"precious").unwrap();
        let link = t.path().join("out.c");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        assert_eq!(write_new(&link, b"evil").unwrap_err().kind(), io::ErrorKind::AlreadyExists);
        // A dangling link is refused too (O_EXCL does not create its target).
        let dangling = t.path().join("dangling.c");
        std::os::unix::fs::symlink(t.path().join("nowhere"), &dangling).unwrap();
        assert!(write_new(&dangling, b"evil").is_err());
        assert!(!t.path().join("nowhere").exists());
        // Replacing removes the link itself and writes a plain file in its place.
        replace_file(&link, b"generated").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert_eq!(fs::read(&link).unwrap(), b"generated");
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_file());
        // A hard link is replaced, not written through.
        let hard = t.path().join("hard.c");
        fs::hard_link(&victim, &hard).unwrap();
        replace_file(&hard, b"generated").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        // A link to a folder is not a folder.
        let dir_link = t.path().join("src");
        std::os::unix::fs::symlink(t.path(), &dir_link).unwrap();
        assert!(create_dir_new(&dir_link).is_err());
        create_dir_new(&t.path().join("real")).unwrap();
        create_dir_new(&t.path().join("real")).unwrap();
    }
}
