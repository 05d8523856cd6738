//! Extraction directories removed however the process ends: by their owner's drop (a normal
//! end, or a panic's unwinding), at `exit` (also `std::process::exit`, or an owner never
//! dropped), on SIGINT, SIGTERM and SIGHUP, and, for a process that could not clean up
//! (SIGKILL, a crash), by the next process that extracts one ([`reap`]).
//!
//! The signal handler only writes the signal's number to a pipe: `write(2)` is
//! async-signal-safe, and the handler allocates nothing, takes no lock and keeps `errno`. A
//! thread, started with the first directory, reads the pipe; it waits for the extractions in
//! progress to end ([`writing`]), removes the registered directories with the ordinary file
//! functions, puts the signal's default action back and raises it again, so the process ends
//! as the signal would have ended it (exit status, core dump). Removing in the handler itself
//! would need a directory walk of raw system calls with pre-allocated buffers, and could not
//! stop the interrupted thread from writing into a directory after it is removed.
//!
//! A signal the process ignores (`nohup`, a background job's SIGINT), or handles itself, is
//! left as it is: the handler is installed only where the action is the default one.

use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, Once, PoisonError, RwLock, RwLockReadGuard};
use std::sync::atomic::{AtomicI32, AtomicU32, Ordering};

const SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

/// The directories to remove.
static DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held shared while a directory is made and filled, exclusively by the removal on a signal.
static WRITING: RwLock<()> = RwLock::new(());
/// The pipe's end the handler writes to (-1 before [`install`]).
static WAKE: AtomicI32 = AtomicI32::new(-1);
static INSTALL: Once = Once::new();

fn dirs() -> MutexGuard<'static, Vec<PathBuf>> {
    DIRS.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Held while a directory is created, registered and filled: a signal's removal waits for it.
pub(super) fn writing() -> RwLockReadGuard<'static, ()> {
    WRITING.read().unwrap_or_else(PoisonError::into_inner)
}

/// Removes `path` (with its content) at exit or on a signal, unless [`remove`]d before.
pub(super) fn register(path: &Path) {
    INSTALL.call_once(install);
    dirs().push(path.to_path_buf());
}

/// Removes `path` now, and forgets it.
pub(super) fn remove(path: &Path) {
    let _ = std::fs::remove_dir_all(path);
    dirs().retain(|p| p != path);
}

fn remove_all(dirs: &[PathBuf]) {
    for d in dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The process that registered the directories: a child made by `fork` that exits (without
/// `exec`) must not remove its parent's.
static OWNER: AtomicU32 = AtomicU32::new(0);

extern "C" fn at_exit() {
    if OWNER.load(Ordering::Relaxed) == std::process::id() {
        remove_all(&dirs());
    }
}

extern "C" fn on_signal(sig: libc::c_int) {
    let byte = sig as u8;
    // SAFETY: write(2) of one byte from the stack, and this thread's errno read and put back;
    // all async-signal-safe. A full pipe (thousands of signals) drops the byte: the first is
    // enough.
    unsafe {
        let errno = *libc::__errno_location();
        libc::write(WAKE.load(Ordering::Relaxed), (&byte as *const u8).cast(), 1);
        *libc::__errno_location() = errno;
    }
}

/// The `atexit` hook, the pipe, its thread and the handlers; without a pipe or a thread, only
/// the hook (and the owners' drop).
fn install() {
    OWNER.store(std::process::id(), Ordering::Relaxed);
    // SAFETY: registers a function that does not unwind (remove_dir_all reports errors).
    unsafe { libc::atexit(at_exit) };
    let mut fds = [-1; 2];
    // SAFETY: two descriptors written into `fds`, then owned.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return;
    }
    let (read_end, write_end) = unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
    // The handler must never block.
    unsafe { libc::fcntl(write_end.as_raw_fd(), libc::F_SETFL, libc::O_NONBLOCK) };
    if std::thread::Builder::new().name("uuv-fmi-cleanup".into()).spawn(move || on_wake(read_end)).is_err() {
        return;
    }
    // The write end stays open for the process's life.
    WAKE.store(std::os::fd::IntoRawFd::into_raw_fd(write_end), Ordering::Release);
    for sig in SIGNALS {
        // SAFETY: sigaction structs zeroed then filled; the handler is async-signal-safe.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(sig, std::ptr::null(), &mut old) != 0 || old.sa_sigaction != libc::SIG_DFL {
                continue;
            }
            let mut new: libc::sigaction = std::mem::zeroed();
            new.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            new.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut new.sa_mask);
            libc::sigaction(sig, &new, std::ptr::null_mut());
        }
    }
}

/// The thread: waits for a signal's byte, removes the directories, ends the process by that
/// signal.
fn on_wake(pipe: OwnedFd) {
    let mut byte = 0u8;
    loop {
        // SAFETY: one byte into a local.
        match unsafe { libc::read(pipe.as_raw_fd(), (&mut byte as *mut u8).cast(), 1) } {
            1 => break,
            n if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted => continue,
            _ => return,
        }
    }
    let sig = byte as libc::c_int;
    // Both held to the end: no extraction and no new directory after the removal.
    let _writing = WRITING.write().unwrap_or_else(PoisonError::into_inner);
    let dirs = dirs();
    remove_all(&dirs);
    // SAFETY: the default action back, the signal unblocked on this thread and raised; if the
    // process is still there (the signal blocked elsewhere in a way raise cannot pass), exit as
    // a shell reports a death by that signal.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, sig);
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        libc::raise(sig);
        libc::_exit(128 + sig);
    }
}

/// The prefix of every extraction directory's name: `uuv-fmi-<stem>-<pid>-<n>`.
pub(super) const PREFIX: &str = "uuv-fmi-";

/// Locks the directory `dir` (shared, on an open descriptor kept by its owner) while this
/// process lives: [`reap`] leaves it alone.
pub(super) fn hold(dir: &Path) -> Option<OwnedFd> {
    let fd = std::fs::File::open(dir).ok()?;
    // SAFETY: flock on a descriptor we own.
    (unsafe { libc::flock(fd.as_raw_fd(), libc::LOCK_SH | libc::LOCK_NB) } == 0).then(|| fd.into())
}

/// Removes, once per process, the extraction directories in `base` that a process left behind:
/// ours (same user), of a process id no process has, and not locked ([`hold`]).
pub(super) fn reap(base: &Path) {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let Ok(list) = std::fs::read_dir(base) else { return };
        // SAFETY: no arguments.
        let uid = unsafe { libc::geteuid() };
        for entry in list.flatten() {
            let name = entry.file_name();
            let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(PREFIX)).and_then(|n| n.rsplit('-').nth(1)).and_then(|p| p.parse::<libc::pid_t>().ok()) else {
                continue;
            };
            let path = entry.path();
            let ours = std::os::unix::fs::MetadataExt::uid(&match std::fs::symlink_metadata(&path) {
                Ok(m) if m.is_dir() => m,
                _ => continue,
            }) == uid;
            // SAFETY: signal 0 only checks that the process exists.
            let gone = pid > 0 && unsafe { libc::kill(pid, 0) } != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH);
            let Ok(dir) = std::fs::File::open(&path) else { continue };
            // SAFETY: flock on a descriptor we own; released when `dir` closes.
            let unlocked = unsafe { libc::flock(dir.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
            if ours && gone && unlocked {
                let _ = std::fs::remove_dir_all(&path);
            }
        }
    });
}
