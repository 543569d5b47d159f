//! # outfile — where wair's output files go
//!
//! One path policy for every file wair writes (run summaries, MCAP logs, sweep tables, plans,
//! figures), so that a path means the same to every command:
//!
//! | the path is | written |
//! |---|---|
//! | missing, or a regular file | to `<path>.partial` beside it, synced, then renamed over `<path>` by [`OutFile::commit`]: a reader sees the old file or the whole new one, never half of one; an existing file's permissions are kept |
//! | a symbolic link | followed (up to 40 links): the file it points to is replaced as above, the link is kept |
//! | `-`, `/dev/stdout` (or `/dev/fd/1`, `/proc/self/fd/1`) | to the process's stdout, directly |
//! | a FIFO, a character device (`/dev/null`, `/dev/full`, a terminal), another `/dev/fd/N` | opened and written directly; never replaced |
//! | a directory, a block device, a socket | refused: [`Error::NotWritable`] |
//!
//! Every failure — a missing directory, no permission (EACCES), a full disk or device (ENOSPC),
//! a closed pipe (EPIPE) — is an [`Error`] naming the path; nothing fails silently. A direct
//! target is not seekable ([`OutFile::is_seekable`]); [`Seek`] on it only reports the position.
//!
//! [`json`] writes JSON whose every number is finite, or names the field that is not.
//!
//! It must not know what it writes: formats belong to the crates that own them.
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

pub mod json;

/// The path that means stdout.
pub const STDOUT: &str = "-";

/// Symbolic links followed at most (the kernel's limit).
const MAX_LINKS: usize = 40;

/// Buffer of every writer (bytes).
const BUFFER: usize = 1 << 16;

/// What went wrong with an output path; every variant names it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The path names something no output is written to.
    #[error("{}: {what}; expected a file, a FIFO, a character device or `-` (stdout)", .path.display())]
    NotWritable {
        /// The path as given.
        path: PathBuf,
        /// What it is, e.g. "is a directory".
        what: &'static str,
    },
    /// An I/O operation on the path failed.
    #[error("{}: {op}: {source}", .path.display())]
    Io {
        /// The path as given (`-` for stdout).
        path: PathBuf,
        /// What was being done.
        op: Op,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },
}

impl Error {
    /// The path the error is about, as given.
    pub fn path(&self) -> &Path {
        match self {
            Error::NotWritable { path, .. } | Error::Io { path, .. } => path,
        }
    }

    /// `Error::Io` for `path`.
    pub fn io(path: &Path, op: Op, source: io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), op, source }
    }
}

/// The operation of an [`Error::Io`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// Looking the path up (metadata, symbolic links).
    Resolve,
    /// Creating the temporary file or opening the target.
    Create,
    /// Writing or flushing.
    Write,
    /// Syncing the file to disk.
    Sync,
    /// Renaming the temporary file over the target.
    Rename,
}

impl std::fmt::Display for Op {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Op::Resolve => "cannot look up",
            Op::Create => "cannot create",
            Op::Write => "cannot write",
            Op::Sync => "cannot sync",
            Op::Rename => "cannot rename the finished file into place",
        })
    }
}

/// How a target is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The process's stdout.
    Stdout,
    /// Through `<file>.partial` and a rename (a regular file or a path that does not exist).
    Atomic,
    /// Opened and written in place (a FIFO, a character device, a descriptor link).
    Direct,
}

/// Where a path's bytes go: the [`Kind`] and the file that is written (a symbolic link's target).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Target {
    /// The path as given.
    pub path: PathBuf,
    /// The file written: the end of the link chain for [`Kind::Atomic`], else the path as given.
    pub file: PathBuf,
    /// How it is written.
    pub kind: Kind,
}

/// Whether `path` means the process's stdout (`-`, `/dev/stdout`, `/dev/fd/1`, `/proc/self/fd/1`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
        || ["/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"].iter().any(|p| path == Path::new(p))
}

/// Whether `p` is a link to an open descriptor (`/dev/fd/N`, `/proc/…/fd/N`): its target is not a
/// path to replace but a file the process (or its shell) holds open.
fn is_descriptor_link(p: &Path) -> bool {
    let s = p.to_string_lossy();
    s.starts_with("/dev/fd/") || (s.starts_with("/proc/") && s.contains("/fd/"))
}

/// What a non-regular, non-link file type is, for [`Error::NotWritable`]; `None` if it is written
/// directly (FIFO, character device).
#[cfg(unix)]
fn special(ft: fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_fifo() || ft.is_char_device() {
        None
    } else if ft.is_block_device() {
        Some("is a block device")
    } else if ft.is_socket() {
        Some("is a socket")
    } else {
        Some("is not a regular file")
    }
}

#[cfg(not(unix))]
fn special(_: fs::FileType) -> Option<&'static str> {
    Some("is not a regular file")
}

impl Target {
    /// Classifies `path` without creating or opening anything (see the [crate docs](crate)).
    ///
    /// # Errors
    /// [`Error::NotWritable`] for a directory, block device, socket or a link loop;
    /// [`Error::Io`] if the path cannot be looked up (e.g. no permission on a directory in it).
    pub fn resolve(path: &Path) -> Result<Self, Error> {
        let target = |file: PathBuf, kind| Ok(Target { path: path.to_path_buf(), file, kind });
        if is_stdout(path) {
            return target(path.to_path_buf(), Kind::Stdout);
        }
        if path.as_os_str().is_empty() {
            return Err(Error::NotWritable { path: path.to_path_buf(), what: "is empty" });
        }
        if is_descriptor_link(path) {
            return target(path.to_path_buf(), Kind::Direct);
        }
        let mut p = path.to_path_buf();
        for _ in 0..=MAX_LINKS {
            let meta = match fs::symlink_metadata(&p) {
                Ok(m) => m,
                Err(e) if e.kind() == io::ErrorKind::NotFound => return target(p, Kind::Atomic),
                Err(e) => return Err(Error::io(path, Op::Resolve, e)),
            };
            let ft = meta.file_type();
            if ft.is_symlink() {
                let link = fs::read_link(&p).map_err(|e| Error::io(path, Op::Resolve, e))?;
                let next = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(&link),
                    _ => link,
                };
                if is_descriptor_link(&next) {
                    return target(path.to_path_buf(), Kind::Direct);
                }
                p = next;
                continue;
            }
            if ft.is_file() {
                return target(p, Kind::Atomic);
            }
            if ft.is_dir() {
                return Err(Error::NotWritable { path: path.to_path_buf(), what: "is a directory" });
            }
            return match special(ft) {
                None => target(path.to_path_buf(), Kind::Direct),
                Some(what) => Err(Error::NotWritable { path: path.to_path_buf(), what }),
            };
        }
        Err(Error::NotWritable { path: path.to_path_buf(), what: "has too many levels of symbolic links" })
    }

    /// The temporary file of an atomic target, `<file>.partial`; `None` for the others.
    pub fn partial(&self) -> Option<PathBuf> {
        (self.kind == Kind::Atomic).then(|| partial_path(&self.file))
    }
}

/// `<path>.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// Checks, before any work is spent, that `path` can be written: it resolves, and for an atomic
/// target its temporary file can be created in its directory (created and removed again).
/// Direct targets are not opened (opening a FIFO waits for its reader).
///
/// # Errors
/// As [`Target::resolve`]; [`Error::Io`] with [`Op::Create`] if the temporary file cannot be
/// created (missing directory, no permission, read-only file system).
pub fn check(path: &Path) -> Result<Target, Error> {
    let t = Target::resolve(path)?;
    if let Some(partial) = t.partial() {
        create_partial(&t, &partial)?;
        let _ = fs::remove_file(&partial);
    }
    Ok(t)
}

fn create_partial(t: &Target, partial: &Path) -> Result<File, Error> {
    OpenOptions::new().write(true).create(true).truncate(true).open(partial).map_err(|e| {
        Error::io(&t.path, Op::Create, io::Error::new(e.kind(), format!("{}: {e}", partial.display())))
    })
}

enum Sink {
    Stdout(BufWriter<io::Stdout>),
    File(BufWriter<File>),
}

/// An output being written. Create with [`OutFile::create`], write through [`Write`], finish with
/// [`OutFile::commit`]. Dropped without `commit`, an atomic target's `<file>.partial` stays where
/// it is (whatever was written is not lost, and no tool mistakes it for the finished file);
/// [`OutFile::discard`] removes it.
pub struct OutFile {
    target: Target,
    sink: Sink,
    /// Bytes written so far (the position of a direct target).
    pos: u64,
}

impl std::fmt::Debug for OutFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OutFile").field("target", &self.target).field("pos", &self.pos).finish()
    }
}

impl OutFile {
    /// Opens `path` for writing under the policy of the [crate docs](crate): creates
    /// `<file>.partial` for an atomic target, opens a direct one (a FIFO waits here for its
    /// reader).
    ///
    /// # Errors
    /// As [`Target::resolve`]; [`Error::Io`] with [`Op::Create`] if the file cannot be created or
    /// opened.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, Error> {
        let target = Target::resolve(path.as_ref())?;
        let sink = match target.kind {
            Kind::Stdout => Sink::Stdout(BufWriter::with_capacity(BUFFER, io::stdout())),
            Kind::Atomic => {
                let partial = partial_path(&target.file);
                Sink::File(BufWriter::with_capacity(BUFFER, create_partial(&target, &partial)?))
            }
            Kind::Direct => {
                // append: a descriptor link to a redirected stdout keeps what is already there
                let f = OpenOptions::new()
                    .append(true)
                    .open(&target.file)
                    .map_err(|e| Error::io(&target.path, Op::Create, e))?;
                Sink::File(BufWriter::with_capacity(BUFFER, f))
            }
        };
        Ok(Self { target, sink, pos: 0 })
    }

    /// The path as given.
    pub fn path(&self) -> &Path {
        &self.target.path
    }

    /// Where the bytes go.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// Whether [`Seek`] moves the position (atomic targets only).
    pub fn is_seekable(&self) -> bool {
        self.target.kind == Kind::Atomic
    }

    /// Flushes and, for an atomic target, syncs `<file>.partial` and renames it over the file.
    /// Returns the file written (a link's target; the path as given for a direct one).
    ///
    /// # Errors
    /// [`Error::Io`] naming the path ([`Op::Write`], [`Op::Sync`] or [`Op::Rename`]); the
    /// temporary file is then left in place.
    pub fn commit(self) -> Result<PathBuf, Error> {
        let path = self.target.path.clone();
        match self.sink {
            Sink::Stdout(mut w) => w.flush().map_err(|e| Error::io(&path, Op::Write, e))?,
            Sink::File(w) => {
                let file = w.into_inner().map_err(|e| Error::io(&path, Op::Write, e.into_error()))?;
                if self.target.kind == Kind::Atomic {
                    file.sync_all().map_err(|e| Error::io(&path, Op::Sync, e))?;
                    drop(file);
                    let partial = partial_path(&self.target.file);
                    if let Ok(old) = fs::metadata(&self.target.file) {
                        // keep the replaced file's permissions (best effort: the content is written)
                        let _ = fs::set_permissions(&partial, old.permissions());
                    }
                    fs::rename(&partial, &self.target.file).map_err(|e| Error::io(&path, Op::Rename, e))?;
                    if let Some(dir) = self.target.file.parent().filter(|d| !d.as_os_str().is_empty()) {
                        // the rename itself to disk (best effort; not every file system syncs directories)
                        let _ = File::open(dir).and_then(|d| d.sync_all());
                    }
                }
            }
        }
        Ok(match self.target.kind {
            Kind::Atomic => self.target.file,
            _ => self.target.path,
        })
    }

    /// Gives up: removes an atomic target's `<file>.partial` (the target itself is untouched).
    pub fn discard(self) {
        if let Some(partial) = self.target.partial() {
            drop(self.sink);
            let _ = fs::remove_file(partial);
        }
    }
}

impl Write for OutFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = match &mut self.sink {
            Sink::Stdout(w) => w.write(buf)?,
            Sink::File(w) => w.write(buf)?,
        };
        self.pos += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.sink {
            Sink::Stdout(w) => w.flush(),
            Sink::File(w) => w.flush(),
        }
    }
}

/// Seeks an atomic target; on a direct one only reports the position (`Current(0)`, or a seek to
/// where it already is) and refuses any other move.
impl Seek for OutFile {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        if let (Kind::Atomic, Sink::File(w)) = (self.target.kind, &mut self.sink) {
            let p = w.seek(to)?;
            self.pos = p;
            return Ok(p);
        }
        match to {
            SeekFrom::Current(0) => Ok(self.pos),
            SeekFrom::Start(p) if p == self.pos => Ok(self.pos),
            _ => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                format!("{} is not seekable (a stream, FIFO or device)", self.target.path.display()),
            )),
        }
    }
}

/// Writes `bytes` to `path` under the policy of the [crate docs](crate) and returns the file
/// written; on a failure the temporary file is removed.
///
/// # Errors
/// As [`OutFile::create`] and [`OutFile::commit`]; a failed write is [`Error::Io`] with
/// [`Op::Write`].
pub fn write(path: impl AsRef<Path>, bytes: &[u8]) -> Result<PathBuf, Error> {
    let path = path.as_ref();
    let mut f = OutFile::create(path)?;
    match f.write_all(bytes).and_then(|()| f.flush()) {
        Ok(()) => {
            let partial = f.target().partial();
            f.commit().inspect_err(|_| {
                if let Some(p) = partial {
                    let _ = fs::remove_file(p);
                }
            })
        }
        Err(e) => {
            f.discard();
            Err(Error::io(path, Op::Write, e))
        }
    }
}

/// Writes `text` to stdout and flushes it (for a command's table or JSON line: a closed pipe or a
/// full device is an error naming stdout, not a panic as with `println!`).
///
/// # Errors
/// [`Error::Io`] with path `-` and [`Op::Write`].
pub fn stdout(text: &str) -> Result<(), Error> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| Error::io(Path::new(STDOUT), Op::Write, e))
}

#[cfg(all(test, unix))]
mod tests;
