//! The path policy, one test per kind of path (Linux: FIFOs, device nodes, `/sys`).
use super::*;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh scratch directory, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("outfile-test-{}-{n}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = fs::set_permissions(&self.0, fs::Permissions::from_mode(0o755));
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn a_new_path_is_written_whole_and_nothing_else_is_left() {
    let d = Scratch::new();
    let p = d.join("summary.json");
    assert_eq!(Target::resolve(&p).unwrap().kind, Kind::Atomic);
    assert_eq!(write(&p, b"{}\n").unwrap(), p);
    assert_eq!(fs::read(&p).unwrap(), b"{}\n");
    assert_eq!(entries(&d.0), ["summary.json"]);
}

/// A regular file is replaced by a rename, not rewritten in place: a reader holding the old file
/// keeps reading the old content, the new file has the old one's permissions.
#[test]
fn a_regular_file_is_replaced_atomically() {
    let d = Scratch::new();
    let p = d.join("out.csv");
    fs::write(&p, "old\n").unwrap();
    fs::set_permissions(&p, fs::Permissions::from_mode(0o640)).unwrap();
    let ino = fs::metadata(&p).unwrap().ino();
    let mut reader = File::open(&p).unwrap();
    let mut f = OutFile::create(&p).unwrap();
    f.write_all(b"new\n").unwrap();
    // until the commit the target is untouched and the bytes sit in `<path>.partial`
    assert_eq!(fs::read(&p).unwrap(), b"old\n");
    assert!(d.join("out.csv.partial").exists());
    f.commit().unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"new\n");
    let meta = fs::metadata(&p).unwrap();
    assert_ne!(meta.ino(), ino, "replaced by a rename, not truncated in place");
    assert_eq!(meta.permissions().mode() & 0o777, 0o640);
    let mut old = String::new();
    io::Read::read_to_string(&mut reader, &mut old).unwrap();
    assert_eq!(old, "old\n");
    assert_eq!(entries(&d.0), ["out.csv"]);
}

/// A symbolic link is followed: its target is replaced, the link stays a link — relative links,
/// chains and dangling links included; a loop is refused.
#[test]
fn a_symlink_is_followed_and_kept() {
    let d = Scratch::new();
    fs::create_dir(d.join("data")).unwrap();
    let file = d.join("data/run.json");
    fs::write(&file, "old").unwrap();
    let link = d.join("latest.json");
    std::os::unix::fs::symlink("data/run.json", &link).unwrap();
    let chain = d.join("chain.json");
    std::os::unix::fs::symlink(&link, &chain).unwrap();
    let t = Target::resolve(&chain).unwrap();
    assert_eq!((t.kind, t.file.clone()), (Kind::Atomic, d.join("data/run.json")));
    assert_eq!(write(&chain, b"new").unwrap(), d.join("data/run.json"));
    assert_eq!(fs::read(&file).unwrap(), b"new");
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(fs::symlink_metadata(&chain).unwrap().file_type().is_symlink());
    assert_eq!(entries(&d.join("data")), ["run.json"]);
    // a dangling link: the file it names is created
    let dangling = d.join("next.json");
    std::os::unix::fs::symlink("data/next.json", &dangling).unwrap();
    write(&dangling, b"x").unwrap();
    assert_eq!(fs::read(d.join("data/next.json")).unwrap(), b"x");
    assert!(fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
    // a loop
    std::os::unix::fs::symlink("b", d.join("a")).unwrap();
    std::os::unix::fs::symlink("a", d.join("b")).unwrap();
    let e = Target::resolve(&d.join("a")).unwrap_err();
    assert!(matches!(e, Error::NotWritable { .. }) && e.to_string().contains("symbolic links"), "{e}");
}

/// A FIFO is written directly (a reader gets the bytes) and stays a FIFO; no temporary file.
#[test]
fn a_fifo_is_written_directly() {
    let d = Scratch::new();
    let fifo = d.join("pipe");
    let ok = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    assert!(ok, "mkfifo failed");
    assert_eq!(Target::resolve(&fifo).unwrap().kind, Kind::Direct);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read(fifo).unwrap())
    };
    let mut f = OutFile::create(&fifo).unwrap();
    assert!(!f.is_seekable());
    f.write_all(b"through the pipe").unwrap();
    // a direct target reports its position but cannot move
    assert_eq!(f.stream_position().unwrap(), 16);
    assert_eq!(f.seek(SeekFrom::Start(16)).unwrap(), 16);
    assert!(f.seek(SeekFrom::Start(0)).is_err());
    assert_eq!(f.commit().unwrap(), fifo);
    assert_eq!(reader.join().unwrap(), b"through the pipe");
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(entries(&d.0), ["pipe"]);
}

/// A full device (ENOSPC) is an error naming the path, and the device node is not replaced. As
/// root the test writes to its own `/dev/full` node (`mknod c 1 7`), so that a regression cannot
/// replace the real one; otherwise to `/dev/full`, which it could not replace.
#[test]
fn a_full_device_is_an_error_and_stays_a_device() {
    let d = Scratch::new();
    let own = d.join("full");
    let made = std::process::Command::new("mknod")
        .args([own.as_os_str(), "c".as_ref(), "1".as_ref(), "7".as_ref()])
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    let dev = if made { own } else { PathBuf::from("/dev/full") };
    assert_eq!(Target::resolve(&dev).unwrap().kind, Kind::Direct);
    let e = write(&dev, &[b'x'; 100]).unwrap_err();
    let Error::Io { source, op, .. } = &e else { panic!("{e:?}") };
    assert_eq!((*op, source.raw_os_error()), (Op::Write, Some(28)), "{e}"); // ENOSPC
    assert!(e.to_string().contains(&dev.display().to_string()), "{e}");
    assert!(fs::symlink_metadata(&dev).unwrap().file_type().is_char_device());
    assert!(!partial_path(&dev).exists());
}

/// `-` and `/dev/stdout` are stdout; descriptor links are written directly.
#[test]
fn stdout_and_descriptor_links() {
    for p in ["-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"] {
        assert_eq!(Target::resolve(Path::new(p)).unwrap().kind, Kind::Stdout, "{p}");
    }
    assert_eq!(Target::resolve(Path::new("/dev/stderr")).unwrap().kind, Kind::Direct);
    assert_eq!(Target::resolve(Path::new("/dev/fd/2")).unwrap().kind, Kind::Direct);
    assert_eq!(Target::resolve(Path::new("/dev/null")).unwrap().kind, Kind::Direct);
}

/// A directory in a read-only place: the error names the path at the early check and at the
/// write. Root ignores a directory's mode, so as root the read-only directory is `/sys`.
#[test]
fn a_read_only_directory_is_an_error() {
    let d = Scratch::new();
    let ro = d.join("ro");
    fs::create_dir(&ro).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
    let dir = if File::create(ro.join("probe")).is_err() { ro } else { PathBuf::from("/sys") };
    let p = dir.join("summary.json");
    let e = check(&p).unwrap_err();
    assert!(matches!(e, Error::Io { op: Op::Create, .. }), "{e:?}");
    assert!(e.to_string().contains(&p.display().to_string()), "{e}");
    let e = write(&p, b"{}").unwrap_err();
    let Error::Io { source, .. } = &e else { panic!("{e:?}") };
    assert_eq!(source.kind(), io::ErrorKind::PermissionDenied, "{e}");
}

#[test]
fn directories_and_missing_directories_are_refused() {
    let d = Scratch::new();
    let e = Target::resolve(&d.0).unwrap_err();
    assert!(matches!(e, Error::NotWritable { what: "is a directory", .. }), "{e:?}");
    assert!(e.to_string().contains(&d.0.display().to_string()));
    let e = write(d.join("no/such/dir.json"), b"{}").unwrap_err();
    assert!(
        matches!(&e, Error::Io { op: Op::Create, source, .. } if source.kind() == io::ErrorKind::NotFound)
    );
    assert!(e.to_string().contains("no/such/dir.json"), "{e}");
    assert!(Target::resolve(Path::new("")).is_err());
}

/// Dropped without a commit the partial file stays (and the target is untouched); `discard`
/// removes it.
#[test]
fn drop_keeps_the_partial_file_discard_removes_it() {
    let d = Scratch::new();
    let p = d.join("log.mcap");
    {
        let mut f = OutFile::create(&p).unwrap();
        f.write_all(b"half").unwrap();
    }
    assert_eq!(entries(&d.0), ["log.mcap.partial"]);
    assert_eq!(fs::read(d.join("log.mcap.partial")).unwrap(), b"half");
    let f = OutFile::create(&p).unwrap();
    f.discard();
    assert!(entries(&d.0).is_empty());
}
