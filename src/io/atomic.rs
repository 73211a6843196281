//! Output files: written atomically where that is possible, directly where it is not.
//!
//! [`write_atomic`] first decides what the path names ([`Target`]):
//!
//! - **a regular file, or nothing yet**: the data go to a temporary file in the same directory
//!   (`.NAME.PID.NANOS.K.tmp`, hidden, carrying the writing process's id), which is flushed,
//!   synced and renamed over `NAME`. The rename is atomic on POSIX file systems, so a reader
//!   sees either the old file or the complete new one; a failed run leaves the old file and no
//!   temporary;
//! - **a symbolic link**: it is followed (up to 40 links) and its final target is replaced as
//!   above, so the link stays a link; a dangling link creates its target;
//! - **a device, FIFO or socket** (e.g. `/dev/null`, a named pipe), or a path naming a file
//!   descriptor (`/dev/stdout`, `/dev/stderr`, `/dev/fd/N`, `/proc/PID/fd/N`): it is opened
//!   and written directly (in append mode, so `/dev/stdout` redirected to a file behaves like
//!   standard output); nothing is created or replaced;
//! - a directory is an error.
//!
//! Temporaries are removed when a write fails, and — once the program has called
//! [`remove_temporaries_on_signals`], as the command-line tool does — when the process receives
//! SIGINT, SIGTERM or SIGHUP during the write. A process killed by SIGKILL (or a crash) cannot
//! clean up: the next write to the same target removes temporaries of that target whose
//! process id names no running process (on the same machine).
//!
//! [`write_output`] writes to standard output for `-`: a failed write (a closed standard
//! output, a closed pipe, a full disk) is an error, never silently lost.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use super::is_stdio;
use crate::error::{Error, Result};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Set when the program found standard output closed at start ([`standard_output_was_closed`]).
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Records that standard output was closed when the process started. The Rust runtime
/// replaces a closed standard descriptor by `/dev/null` before `main`, so writes to it would
/// silently succeed; a program that detected the closed descriptor earlier (the command-line
/// tool does, before the runtime starts) calls this so that [`write_output`] to `-` fails.
pub fn standard_output_was_closed() {
    STDOUT_CLOSED.store(true, Ordering::SeqCst);
}

fn io_error(context: String) -> impl FnOnce(io::Error) -> Error {
    move |source| Error::Io { context, source }
}

/// An I/O error of a writer names the output it failed to write (`cannot write PATH: ...`),
/// whatever part of the document the writer was at.
fn naming(shown: &str, e: Error) -> Error {
    match e {
        Error::Io { context, source } if !context.contains(shown) => Error::Io {
            context: format!("cannot write {shown}"),
            source,
        },
        other => other,
    }
}

/// How a path is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// Replace this regular file (or create it) atomically via a temporary beside it.
    Replace(PathBuf),
    /// Open this path and write to it directly (a device, FIFO, socket or file descriptor).
    Direct(PathBuf),
}

/// True for paths that name a file descriptor rather than a file.
fn names_descriptor(p: &Path) -> bool {
    let s = p.to_string_lossy();
    s.starts_with("/dev/fd/")
        || matches!(&*s, "/dev/stdin" | "/dev/stdout" | "/dev/stderr")
        || (s.starts_with("/proc/") && s.contains("/fd/"))
}

/// Decides how `path` is written (see the module documentation): follows symbolic links of the
/// final component, recognises descriptors, devices, FIFOs and sockets.
pub fn resolve_target(path: &Path) -> Result<Target> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        if names_descriptor(&p) {
            return Ok(Target::Direct(p));
        }
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&p)
                    .map_err(io_error(format!("cannot follow the link {}", p.display())))?;
                p = if link.is_absolute() {
                    link
                } else {
                    match p.parent() {
                        Some(d) => d.join(link),
                        None => link,
                    }
                };
            }
            Ok(m) if m.is_file() => return Ok(Target::Replace(p)),
            Ok(m) if m.is_dir() => {
                return Err(Error::Format(format!(
                    "`{}` is a directory, not a file",
                    path.display()
                )))
            }
            Ok(_) => return Ok(Target::Direct(p)),
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Target::Replace(p)),
            Err(e) => return Err(io_error(format!("cannot inspect {}", p.display()))(e)),
        }
    }
    Err(Error::Format(format!(
        "`{}`: too many levels of symbolic links",
        path.display()
    )))
}

fn split_target(path: &Path) -> Result<(PathBuf, &str)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| Error::Format(format!("`{}` is not a file path", path.display())))?;
    Ok((dir, name))
}

/// The process id in the name of a temporary of `name`, if `entry` is one
/// (`.NAME.PID.NANOS.K.tmp`, three decimal fields).
fn temporary_pid(entry: &str, name: &str) -> Option<u32> {
    let rest = entry
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?;
    let fields: Vec<&str> = rest.strip_suffix(".tmp")?.split('.').collect();
    if fields.len() != 3
        || fields
            .iter()
            .any(|f| f.is_empty() || !f.bytes().all(|b| b.is_ascii_digit()))
    {
        return None;
    }
    fields[0].parse().ok()
}

/// True when no process with id `pid` exists (ESRCH from `kill(pid, 0)`); false when it
/// exists or cannot be told.
#[cfg(unix)]
fn process_is_gone(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    if pid <= 0 {
        return false;
    }
    // SAFETY: kill with signal 0 sends nothing; it only checks that `pid` exists and may be
    // signalled. It takes plain integers and touches no memory of this process.
    let r = unsafe { libc::kill(pid, 0) };
    r == -1 && io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
}

#[cfg(not(unix))]
fn process_is_gone(_pid: u32) -> bool {
    false
}

/// Removes temporaries of `path` left by processes that no longer exist (killed during a
/// write); returns how many were removed. Errors are ignored (another process may remove the
/// same file).
pub fn remove_stale_temporaries(path: &Path) -> usize {
    let Ok((dir, name)) = split_target(path) else {
        return 0;
    };
    let Ok(entries) = fs::read_dir(&dir) else {
        return 0;
    };
    let me = std::process::id();
    let mut removed = 0;
    for e in entries.flatten() {
        let file_name = e.file_name();
        let Some(entry) = file_name.to_str() else {
            continue;
        };
        let stale = temporary_pid(entry, name).is_some_and(|pid| pid != me && process_is_gone(pid));
        if stale && e.file_type().is_ok_and(|t| t.is_file()) && fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Creates a fresh temporary file next to `path` (same directory, so the rename cannot cross
/// file systems).
fn create_temp(path: &Path) -> Result<(PathBuf, File)> {
    let (dir, name) = split_target(path)?;
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    for _ in 0..16 {
        let k = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{nanos}.{k}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(io_error(format!(
                    "cannot create a file in {}",
                    dir.display()
                ))(e))
            }
        }
    }
    Err(Error::Format(format!(
        "cannot create a temporary file next to {}",
        path.display()
    )))
}

/// Writes `path`: atomically through a temporary for a regular file (or a new one, or the
/// target of a symbolic link), directly for a device, FIFO, socket or descriptor path (see the
/// module documentation). `write` fills a buffered file. If `write` (or any step) fails, a
/// replaced file is left untouched and the temporary removed.
///
/// ```
/// use std::io::Write;
/// let dir = std::env::temp_dir().join(format!("apprentice-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("out.txt");
/// apprentice::io::write_atomic(&path, |w| {
///     w.write_all(b"complete").map_err(|e| apprentice::Error::Io { context: "x".into(), source: e })
/// })?;
/// assert_eq!(std::fs::read(&path).unwrap(), b"complete");
/// // A failing writer leaves the previous content in place.
/// let failed = apprentice::io::write_atomic(&path, |w| {
///     w.write_all(b"partial").unwrap();
///     Err(apprentice::Error::Format("interrupted".into()))
/// });
/// assert!(failed.is_err());
/// assert_eq!(std::fs::read(&path).unwrap(), b"complete");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let target = match resolve_target(path)? {
        Target::Direct(p) => return write_direct(path, &p, write),
        Target::Replace(p) => p,
    };
    remove_stale_temporaries(&target);
    let (tmp, file) = create_temp(&target)?;
    let registration = cleanup::register(&tmp);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w).map_err(|e| naming(&path.display().to_string(), e))?;
        let file = w
            .into_inner()
            .map_err(|e| io_error(format!("cannot write {}", path.display()))(e.into_error()))?;
        file.sync_all()
            .map_err(io_error(format!("cannot write {}", path.display())))?;
        drop(file);
        fs::rename(&tmp, &target).map_err(io_error(format!("cannot replace {}", path.display())))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    drop(registration);
    result
}

/// Writes a device, FIFO, socket or descriptor path in place.
fn write_direct(
    shown: &Path,
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let file = OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io_error(format!(
            "cannot open {} for writing",
            shown.display()
        )))?;
    let mut w = BufWriter::with_capacity(1 << 16, file);
    write(&mut w).map_err(|e| naming(&shown.display().to_string(), e))?;
    w.flush()
        .map_err(io_error(format!("cannot write {}", shown.display())))
}

/// Writes to standard output for `-`, else to the file `path` ([`write_atomic`]).
///
/// Standard output is written through a duplicate of its descriptor, so that a closed
/// descriptor is reported (Rust's `stdout()` silently discards writes to a closed descriptor)
/// and every failed write or flush (a closed pipe, a full disk) is an error.
pub fn write_output(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    if is_stdio(path) {
        let context = || "cannot write to standard output".to_string();
        if STDOUT_CLOSED.load(Ordering::SeqCst) {
            return Err(Error::Io {
                context: context(),
                source: io::Error::other("descriptor 1 was closed when the program started"),
            });
        }
        io::stdout().flush().map_err(io_error(context()))?;
        let file = stdout_file().map_err(io_error(context()))?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w).map_err(|e| naming("to standard output", e))?;
        w.flush().map_err(io_error(context()))
    } else {
        write_atomic(path, |w| write(w))
    }
}

#[cfg(unix)]
fn stdout_file() -> io::Result<File> {
    use std::os::fd::AsFd;
    Ok(File::from(io::stdout().as_fd().try_clone_to_owned()?))
}

#[cfg(not(unix))]
fn stdout_file() -> io::Result<File> {
    use std::os::windows::io::AsHandle;
    Ok(File::from(io::stdout().as_handle().try_clone_to_owned()?))
}

/// Makes SIGINT, SIGTERM and SIGHUP remove the temporary files of writes in progress before
/// the process ends as the signal asks (the default action is restored and the signal raised
/// again, so the exit status still says which signal ended it). Signals that were ignored when
/// this is called stay ignored. Called once by the command-line tool; calling it again does
/// nothing. Without it, temporaries of killed runs are removed by the next write to the same
/// target.
pub fn remove_temporaries_on_signals() {
    cleanup::install();
}

/// The registry of temporaries in progress and the signal handler that removes them.
#[cfg(unix)]
mod cleanup {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;
    use std::ptr;
    use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering::SeqCst};
    use std::sync::Once;

    /// At most this many writes in progress are registered (more are still removed on
    /// failure, or by the next write's stale sweep).
    const SLOTS: usize = 16;

    /// NUL-terminated paths of temporaries being written; null = free slot. Each non-null
    /// pointer comes from `CString::into_raw` and is freed only by [`Registration::drop`].
    static PATHS: [AtomicPtr<libc::c_char>; SLOTS] =
        [const { AtomicPtr::new(ptr::null_mut()) }; SLOTS];

    /// Incremented (never decremented) by the handler before it reads any slot.
    static IN_HANDLER: AtomicUsize = AtomicUsize::new(0);

    static INSTALL: Once = Once::new();

    /// A registered temporary; dropping it unregisters the path.
    pub(super) struct Registration(Option<usize>);

    pub(super) fn register(path: &Path) -> Registration {
        let Ok(c) = CString::new(path.as_os_str().as_bytes()) else {
            return Registration(None);
        };
        let raw = c.into_raw();
        for (i, slot) in PATHS.iter().enumerate() {
            if slot
                .compare_exchange(ptr::null_mut(), raw, SeqCst, SeqCst)
                .is_ok()
            {
                return Registration(Some(i));
            }
        }
        // SAFETY: `raw` came from `CString::into_raw` above and was published nowhere.
        drop(unsafe { CString::from_raw(raw) });
        Registration(None)
    }

    impl Drop for Registration {
        fn drop(&mut self) {
            let Some(i) = self.0 else { return };
            let raw = PATHS[i].swap(ptr::null_mut(), SeqCst);
            // A handler that could still read `raw` incremented IN_HANDLER before loading the
            // slot, and that load preceded the swap above (it saw `raw`), so in the SeqCst
            // order the increment precedes this load: IN_HANDLER == 0 proves no handler holds
            // `raw`. Otherwise the string is leaked (the process is ending anyway).
            if !raw.is_null() && IN_HANDLER.load(SeqCst) == 0 {
                // SAFETY: `raw` came from `CString::into_raw` in `register`, was removed from
                // the registry by the swap (so no later handler can load it), and by the
                // argument above no running handler holds it; it is freed exactly once.
                drop(unsafe { CString::from_raw(raw) });
            }
        }
    }

    /// Removes every registered temporary, then re-raises the signal with its default action.
    /// Only async-signal-safe operations: atomic loads and stores, `unlink`, `raise`.
    extern "C" fn handler(sig: libc::c_int) {
        IN_HANDLER.fetch_add(1, SeqCst);
        for slot in &PATHS {
            let p = slot.load(SeqCst);
            if !p.is_null() {
                // SAFETY: `p` is a NUL-terminated string from `CString::into_raw` that stays
                // allocated while this handler runs (see `Registration::drop`); unlink is
                // async-signal-safe and only reads it.
                unsafe { libc::unlink(p) };
            }
        }
        // The handler was installed with SA_RESETHAND, so the disposition is the default
        // again; the signal is blocked while the handler runs and is delivered on return.
        // SAFETY: raise is async-signal-safe and takes a plain integer.
        unsafe { libc::raise(sig) };
    }

    pub(super) fn install() {
        INSTALL.call_once(|| {
            for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                // SAFETY: `sigaction` structs are plain data for which all-zero is a valid
                // value; `old` is written by the first call, which only queries (null new
                // action). The handler is an `extern "C" fn(c_int)` as `sa_sigaction` expects
                // without SA_SIGINFO, and does only async-signal-safe work.
                unsafe {
                    let mut old: libc::sigaction = std::mem::zeroed();
                    if libc::sigaction(sig, ptr::null(), &mut old) != 0
                        || old.sa_sigaction == libc::SIG_IGN
                    {
                        continue;
                    }
                    let mut action: libc::sigaction = std::mem::zeroed();
                    action.sa_sigaction = handler as extern "C" fn(libc::c_int) as usize;
                    action.sa_flags = libc::SA_RESETHAND | libc::SA_RESTART;
                    libc::sigemptyset(&mut action.sa_mask);
                    libc::sigaction(sig, &action, ptr::null_mut());
                }
            }
        });
    }
}

#[cfg(not(unix))]
mod cleanup {
    pub(super) struct Registration;
    pub(super) fn register(_: &std::path::Path) -> Registration {
        Registration
    }
    pub(super) fn install() {}
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("apprentice-atomic-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// A successful write creates exactly the target (no temporary file left); a failing
    /// writer leaves an existing target byte-for-byte unchanged and removes its temporary.
    #[test]
    fn failure_keeps_old_file_and_cleans_up() {
        let dir = scratch("keep");
        let path = dir.join("model.json");
        write_atomic(&path, |w| {
            w.write_all(b"old").unwrap();
            Ok(())
        })
        .unwrap();
        assert_eq!(entries(&dir), vec!["model.json".to_string()]);
        let r = write_atomic(&path, |w| {
            w.write_all(&[b'x'; 100_000]).unwrap();
            Err(Error::Format("stop".into()))
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(&dir), vec!["model.json".to_string()]);
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A symbolic link is followed: its target is replaced and the link stays a link; a
    /// dangling link creates its target; a chain of links is followed to the end.
    #[cfg(unix)]
    #[test]
    fn symlinks_are_written_through() {
        use std::os::unix::fs::symlink;
        let dir = scratch("symlink");
        fs::write(dir.join("real.json"), b"old").unwrap();
        symlink("real.json", dir.join("link.json")).unwrap();
        symlink(dir.join("link.json"), dir.join("link2.json")).unwrap();
        write_atomic(&dir.join("link2.json"), |w| {
            w.write_all(b"new").unwrap();
            Ok(())
        })
        .unwrap();
        assert_eq!(fs::read(dir.join("real.json")).unwrap(), b"new");
        for l in ["link.json", "link2.json"] {
            assert!(fs::symlink_metadata(dir.join(l))
                .unwrap()
                .file_type()
                .is_symlink());
        }
        symlink("missing.json", dir.join("dangling.json")).unwrap();
        write_atomic(&dir.join("dangling.json"), |w| {
            w.write_all(b"created").unwrap();
            Ok(())
        })
        .unwrap();
        assert_eq!(fs::read(dir.join("missing.json")).unwrap(), b"created");
        assert!(fs::symlink_metadata(dir.join("dangling.json"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(
            entries(&dir),
            [
                "dangling.json",
                "link.json",
                "link2.json",
                "missing.json",
                "real.json"
            ]
        );
        // A loop of links is an error, not a hang.
        symlink("loop-b", dir.join("loop-a")).unwrap();
        symlink("loop-a", dir.join("loop-b")).unwrap();
        let e = write_atomic(&dir.join("loop-a"), |_| Ok(())).unwrap_err();
        assert!(
            e.to_string().contains("too many levels of symbolic links"),
            "{e}"
        );
        // A directory is refused.
        let e = write_atomic(&dir, |_| Ok(())).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }

    /// Descriptor paths are written directly; devices, FIFOs and sockets are detected from
    /// the file type (tested end to end in tests/cli.rs with mknod and mkfifo).
    #[test]
    fn descriptor_paths_are_direct() {
        for p in ["/dev/stdout", "/dev/stderr", "/dev/fd/1", "/proc/self/fd/1"] {
            assert_eq!(
                resolve_target(Path::new(p)).unwrap(),
                Target::Direct(PathBuf::from(p))
            );
        }
    }

    /// Temporary names parse back to their pid only in the exact form `.NAME.PID.NANOS.K.tmp`.
    #[test]
    fn temporary_names() {
        assert_eq!(temporary_pid(".m.json.123.456.7.tmp", "m.json"), Some(123));
        assert_eq!(temporary_pid(".m.json.123.456.tmp", "m.json"), None);
        assert_eq!(temporary_pid(".m.json.5.123.456.7.tmp", "m.json"), None);
        assert_eq!(temporary_pid(".m.json.x.456.7.tmp", "m.json"), None);
        assert_eq!(temporary_pid("m.json.123.456.7.tmp", "m.json"), None);
        assert_eq!(temporary_pid(".m.json.123.456.7.tmp", "m"), None);
    }

    /// A temporary of a process that has exited (a child that was waited for) is removed by
    /// the next write to the same target; those of live processes (this one, pid 1) and
    /// files of other names are kept.
    #[cfg(unix)]
    #[test]
    fn stale_temporaries_are_removed() {
        let dir = scratch("stale");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let me = std::process::id();
        let names = [
            format!(".out.json.{dead}.1.0.tmp"),
            format!(".out.json.{me}.1.0.tmp"),
            ".out.json.1.1.0.tmp".to_string(),
            format!(".other.json.{dead}.1.0.tmp"),
        ];
        for n in &names {
            fs::write(dir.join(n), b"partial").unwrap();
        }
        write_atomic(&dir.join("out.json"), |w| {
            w.write_all(b"x").unwrap();
            Ok(())
        })
        .unwrap();
        let mut expected: Vec<String> = names[1..].to_vec();
        expected.push("out.json".into());
        expected.sort();
        assert_eq!(entries(&dir), expected);
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A target in a missing directory is an I/O error naming the directory, not a panic.
    #[test]
    fn missing_directory_is_an_error() {
        let dir = scratch("missing");
        let path = dir.join("no/such/dir/out.json");
        let e = write_atomic(&path, |_| Ok(())).unwrap_err();
        assert!(e.to_string().contains("cannot create a file in"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
