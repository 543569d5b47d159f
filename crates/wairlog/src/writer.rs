//! [`LogWriter`]: the MCAP log of one run, written through the Foxglove SDK.
//!
//! # File policy: nothing written is lost, no half-written file looks valid
//!
//! The path goes through [`outfile`], the path policy of every wair output:
//!
//! - A regular file or a path that does not exist (a symbolic link: the file it points to):
//!   [`LogWriter::create`] opens `<path>.partial` (e.g. `wair-45deg.mcap.partial`); the
//!   requested path is not touched until the run ends.
//! - [`LogWriter::finish`] records the end status ([`RunEnd`]) and the run config in a `wair.run`
//!   metadata record, writes the MCAP summary and footer, syncs the file and renames it atomically
//!   to `<path>`. Call it on every ending the caller sees: completion, a fall, an error and Ctrl-C
//!   ([`RunEnd::Interrupted`]); each gives a complete file at `<path>`.
//! - Dropping the writer without `finish` (a panic unwinding through the loop, an early `?`)
//!   still writes `wair.run` with status `aborted`, the summary and the footer, but leaves the file
//!   under its `.partial` name: a readable MCAP holding everything logged, which no tool globbing
//!   `*.mcap` mistakes for a finished run.
//! - A process killed outright (SIGKILL, power loss) leaves `<path>.partial` without a footer.
//! - `-` (stdout), a FIFO or a character device: streamed directly, no `.partial`. MCAP does not
//!   need to seek — the writer then keeps each chunk in memory until it is complete (the SDK's
//!   `disable_seeking`) — so a reader at the other end of a pipe gets a complete, indexed file.
//!
//! # Through the SDK
//!
//! Each writer has its own [`foxglove::Context`] (never the global one, so parallel sweeps do not
//! mix their channels) with one MCAP sink; with [`LogOptions::live`] the context is the live
//! server's, and every message also goes to the connected Foxglove clients. Every message is
//! logged with an explicit log time = sim time in ns (`Channel::log_with_time`; the MCAP
//! `publish_time` is the same). Compression is zstd on the calling thread (`compression_threads
//! = 0`): no worker pool, and two runs that log the same messages give byte-identical files.
//!
//! Errors: the SDK reports a failing sink only as a `tracing` warning. The file under the MCAP
//! writer therefore latches the first I/O error, and the next `write` or `write_scene` call (or
//! `finish`) returns it as [`Error::Write`] naming the file.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::{Channel, Context, Encode, FoxgloveError, McapWriterHandle, PartialMetadata, RawChannel};
use outfile::OutFile;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::live::{LiveServer, Pacer};
use crate::scene::{frame_transforms, scene_update, terrain_update, SceneFrame, SceneStyle};
use crate::topics::{WairTopic, FORMAT, RUN_METADATA, TOPIC_SCENE, TOPIC_TERRAIN, TOPIC_TF};

/// Sim time in seconds → log time in nanoseconds (negative or non-finite times clamp to 0).
pub fn ns_from_secs(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// How a run ended; recorded in the `wair.run` metadata record (`status`, `detail`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunEnd {
    /// Reached the distance or time goal. `status = "completed"`.
    Completed,
    /// The robot fell. `status = "fell"`, `detail` = the reason.
    Fell {
        /// Why the run counts as a fall (e.g. "torso touched the slope").
        reason: String,
    },
    /// The run stopped on an error. `status = "error"`, `detail` = the message.
    Error {
        /// The error, as displayed.
        msg: String,
    },
    /// Stopped by the user (Ctrl-C). `status = "interrupted"`.
    Interrupted,
    /// Written by `Drop` when [`LogWriter::finish`] was never called (panic or early return); the
    /// file stays at its `.partial` name. `status = "aborted"`.
    Aborted,
}

impl RunEnd {
    /// The `status` string: `completed`, `fell`, `error`, `interrupted` or `aborted`.
    pub fn status(&self) -> &'static str {
        match self {
            RunEnd::Completed => "completed",
            RunEnd::Fell { .. } => "fell",
            RunEnd::Error { .. } => "error",
            RunEnd::Interrupted => "interrupted",
            RunEnd::Aborted => "aborted",
        }
    }

    /// The `detail` string: the fall reason, the error message, or empty.
    pub fn detail(&self) -> &str {
        match self {
            RunEnd::Fell { reason } => reason,
            RunEnd::Error { msg } => msg,
            _ => "",
        }
    }

    /// Back from `status` and `detail` (`None` for an unknown status).
    pub fn from_parts(status: &str, detail: &str) -> Option<Self> {
        Some(match status {
            "completed" => RunEnd::Completed,
            "fell" => RunEnd::Fell { reason: detail.to_owned() },
            "error" => RunEnd::Error { msg: detail.to_owned() },
            "interrupted" => RunEnd::Interrupted,
            "aborted" => RunEnd::Aborted,
            _ => return None,
        })
    }
}

/// Options of a [`LogWriter`].
#[derive(Debug, Clone)]
pub struct LogOptions {
    /// How the 3D scene is drawn.
    pub style: SceneStyle,
    /// Compress chunks with zstd (on the calling thread). Default true.
    pub compress: bool,
    /// Also serve every message live to Foxglove through this server, paced to its rate.
    /// Default `None`: no port is opened and nothing waits.
    pub live: Option<LiveServer>,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self { style: SceneStyle::default(), compress: true, live: None }
    }
}

/// The first I/O error of the file under the MCAP writer (see the module docs).
#[derive(Default)]
struct Latch {
    failed: AtomicBool,
    first: Mutex<Option<io::Error>>,
}

impl Latch {
    fn record(&self, e: &io::Error) {
        if !self.failed.swap(true, Ordering::SeqCst) {
            let copy = io::Error::new(e.kind(), e.to_string());
            *self.first.lock().unwrap_or_else(|p| p.into_inner()) = Some(copy);
        }
    }

    fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// The latched error, once; afterwards a generic one (the writer stays failed).
    fn take(&self) -> io::Error {
        self.first
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
            .unwrap_or_else(|| io::Error::other("an earlier write to the file failed"))
    }
}

/// The output file that records its first error in a [`Latch`] and refuses to write after it.
struct LatchedFile {
    file: OutFile,
    latch: Arc<Latch>,
}

impl LatchedFile {
    fn guard<T>(&mut self, f: impl FnOnce(&mut OutFile) -> io::Result<T>) -> io::Result<T> {
        if self.latch.failed() {
            return Err(io::Error::other("an earlier write to the file failed"));
        }
        f(&mut self.file).inspect_err(|e| self.latch.record(e))
    }
}

impl Write for LatchedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.guard(|f| f.write(buf))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.guard(|f| f.flush())
    }
}

impl Seek for LatchedFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.guard(|f| f.seek(pos))
    }
}

/// A wair topic's channel: JSON bytes logged on a raw channel whose schema the SDK generated.
struct JsonChannel {
    type_id: TypeId,
    topic: &'static str,
    raw: Arc<RawChannel>,
}

/// The live side of a writer: the server and the pacer.
struct Live {
    server: LiveServer,
    pacer: Pacer,
    /// Latest sim time published (ns).
    last_ns: Option<u64>,
    /// Sim time of the last time broadcast (ns).
    last_broadcast_ns: Option<u64>,
}

/// Sim time between two time broadcasts to live clients (ns): 10 ms.
const TIME_BROADCAST_NS: u64 = 10_000_000;

/// The MCAP log of one run. Owns its SDK context, the MCAP sink, the channels and a reused
/// encoding buffer. See the [module docs](self) for what happens to the file on each ending.
pub struct LogWriter {
    ctx: Arc<Context>,
    mcap: Option<McapWriterHandle<LatchedFile>>,
    latch: Arc<Latch>,
    path: PathBuf,
    partial: PathBuf,
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    terrain: Arc<RawChannel>,
    /// Slope angle of the last `/terrain` message (rad), `None` before the first scene frame.
    terrain_slope: Option<f64>,
    /// The terrain profile last written.
    terrain_profile: Vec<[f64; 2]>,
    json: Vec<JsonChannel>,
    counts: BTreeMap<&'static str, u64>,
    style: SceneStyle,
    config: Option<String>,
    buf: Vec<u8>,
    last_ns: u64,
    live: Option<Live>,
}

impl std::fmt::Debug for LogWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogWriter")
            .field("path", &self.path)
            .field("partial", &self.partial)
            .field("open", &self.mcap.is_some())
            .field("live", &self.live.as_ref().map(|l| l.server.url()))
            .finish()
    }
}

pub use outfile::partial_path;

/// A raw channel on `ctx` for messages of type `T` (protobuf for the SDK's types), named `schema`.
fn raw_channel<T: Encode>(ctx: &Arc<Context>, topic: &str) -> Result<Arc<RawChannel>, FoxgloveError> {
    ctx.channel_builder(topic).message_encoding(T::get_message_encoding()).schema(T::get_schema()).build_raw()
}

impl LogWriter {
    /// Starts a log that will end up at `path`, with default options.
    ///
    /// # Errors
    /// [`Error::Create`] naming `path` if `<path>.partial` cannot be created (missing directory, no
    /// permission), a stream target cannot be opened, or `path` is a directory, block device or
    /// socket.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, Error> {
        Self::create_with(path, LogOptions::default())
    }

    /// Starts a log at `path` with `options`.
    ///
    /// # Errors
    /// As [`LogWriter::create`]; [`Error::Write`] if the MCAP header cannot be written.
    pub fn create_with(path: impl AsRef<Path>, options: LogOptions) -> Result<Self, Error> {
        let path = path.as_ref().to_path_buf();
        let file = OutFile::create(&path).map_err(|source| Error::Create { path: path.clone(), source })?;
        // the file being written: `<file>.partial`, or the stream itself
        let partial = file.target().partial().unwrap_or_else(|| path.clone());
        let seekable = file.is_seekable();
        let latch = Arc::new(Latch::default());
        let sink = LatchedFile { file, latch: latch.clone() };
        let ctx = match &options.live {
            Some(live) => live.context().clone(),
            None => Context::new(),
        };
        let mcap_options = foxglove::McapWriteOptions::new()
            .profile("")
            .compression(if options.compress { Some(foxglove::McapCompression::Zstd) } else { None })
            .compression_threads(0)
            .disable_seeking(!seekable);
        let write_err = |source| Error::Write { path: partial.clone(), source };
        let mcap = ctx.mcap_writer_with_options(mcap_options).create(sink).map_err(write_err)?;
        let tf = ctx.channel_builder(TOPIC_TF).build::<FrameTransforms>();
        let scene = ctx.channel_builder(TOPIC_SCENE).build::<SceneUpdate>();
        let terrain = raw_channel::<SceneUpdate>(&ctx, TOPIC_TERRAIN).map_err(write_err)?;
        let live = options.live.map(|server| Live {
            pacer: Pacer::new(server.rate()),
            server,
            last_ns: None,
            last_broadcast_ns: None,
        });
        Ok(Self {
            ctx,
            mcap: Some(mcap),
            latch,
            path,
            partial,
            tf,
            scene,
            terrain,
            terrain_slope: None,
            terrain_profile: Vec::new(),
            json: Vec::new(),
            counts: BTreeMap::new(),
            style: options.style,
            config: None,
            buf: Vec::with_capacity(1 << 14),
            last_ns: 0,
            live,
        })
    }

    /// The path the finished log will have.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path written until [`LogWriter::finish`] renames it (the path itself for a stream).
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// The run config as JSON text (e.g. `serde_json::to_string(&config)`), stored in `wair.run`
    /// under key `config` when the log ends. Replaces an earlier value.
    pub fn set_config(&mut self, json: impl Into<String>) {
        self.config = Some(json.into());
    }

    /// Number of messages written on `topic` (e.g. `/grf`, `/scene`) so far.
    pub fn message_count(&self, topic: &str) -> u64 {
        self.counts.get(topic).copied().unwrap_or(0)
    }

    /// Total number of messages written so far.
    pub fn total_messages(&self) -> u64 {
        self.counts.values().sum()
    }

    /// Live only: waits until sim time `t_ns` is due in wall time and broadcasts it.
    fn advance(&mut self, t_ns: u64) {
        let Some(live) = self.live.as_mut() else {
            return;
        };
        if live.last_ns.is_some_and(|last| t_ns <= last) {
            return;
        }
        let wait = live.pacer.wait(t_ns, Instant::now());
        if !wait.is_zero() {
            std::thread::sleep(wait);
        }
        live.last_ns = Some(t_ns);
        live.server.set_time(t_ns);
        if live.last_broadcast_ns.is_none_or(|b| t_ns >= b + TIME_BROADCAST_NS) {
            live.server.broadcast_time(t_ns);
            live.last_broadcast_ns = Some(t_ns);
        }
    }

    /// After logging on `topic` at `t_ns`: counts it and returns a latched write error, if any.
    fn logged(&mut self, topic: &'static str, t_ns: u64) -> Result<(), Error> {
        *self.counts.entry(topic).or_insert(0) += 1;
        self.last_ns = self.last_ns.max(t_ns);
        if self.latch.failed() {
            return Err(Error::Write { path: self.partial.clone(), source: self.latch.take().into() });
        }
        Ok(())
    }

    fn json_channel<T: WairTopic>(&mut self) -> Result<usize, Error> {
        let id = TypeId::of::<T>();
        if let Some(i) = self.json.iter().position(|c| c.type_id == id) {
            return Ok(i);
        }
        let raw = self
            .ctx
            .channel_builder(T::TOPIC)
            .message_encoding("json")
            .schema(T::schema())
            .build_raw()
            .map_err(|source| Error::Write { path: self.partial.clone(), source })?;
        self.json.push(JsonChannel { type_id: id, topic: T::TOPIC, raw });
        Ok(self.json.len() - 1)
    }

    /// Writes one message of a wair topic at sim time `t_ns` (JSON on channel `T::TOPIC`, created
    /// on first use).
    ///
    /// # Errors
    /// [`Error::Write`] if writing the file failed (now or since the last call);
    /// [`Error::Encode`] if the message cannot be encoded.
    pub fn write<T: WairTopic>(&mut self, t_ns: u64, msg: &T) -> Result<(), Error> {
        self.advance(t_ns);
        let i = self.json_channel::<T>()?;
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|source| Error::Encode {
            path: self.partial.clone(),
            topic: T::TOPIC,
            source,
        })?;
        self.json[i].raw.log_with_meta(&self.buf, PartialMetadata::with_log_time(t_ns));
        let topic = self.json[i].topic;
        self.logged(topic, t_ns)
    }

    /// Writes `/tf` and `/scene` for one frame at sim time `t_ns`, and `/terrain` with the first
    /// frame (again whenever the slope angle changes).
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_scene(&mut self, t_ns: u64, frame: &SceneFrame) -> Result<(), Error> {
        self.advance(t_ns);
        if self.terrain_slope != Some(frame.slope_rad) || self.terrain_profile != frame.profile {
            self.terrain_profile.clone_from(&frame.profile);
            let msg = prost::Message::encode_to_vec(&terrain_update(
                t_ns,
                frame.slope_rad,
                &frame.profile,
                &self.style,
            ));
            self.terrain.log_with_meta(&msg, PartialMetadata::with_log_time(t_ns));
            if let Some(live) = &self.live {
                live.server.latch(&self.terrain, msg);
            }
            self.terrain_slope = Some(frame.slope_rad);
            self.logged(TOPIC_TERRAIN, t_ns)?;
        }
        self.tf.log_with_time(&frame_transforms(t_ns, frame), t_ns);
        self.logged(TOPIC_TF, t_ns)?;
        self.scene.log_with_time(&scene_update(t_ns, frame, &self.style), t_ns);
        self.logged(TOPIC_SCENE, t_ns)
    }

    fn run_metadata(&self, end: &RunEnd) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("format".to_owned(), FORMAT.to_owned());
        m.insert("status".to_owned(), end.status().to_owned());
        m.insert("detail".to_owned(), end.detail().to_owned());
        m.insert("complete".to_owned(), (!matches!(end, RunEnd::Aborted)).to_string());
        m.insert("end_time_ns".to_owned(), self.last_ns.to_string());
        m.insert("config".to_owned(), self.config.clone().unwrap_or_default());
        m
    }

    /// Writes `wair.run`, the summary and the footer into the partial file; leaves the writer
    /// closed and returns the file (flushed; not yet synced or renamed).
    fn close(&mut self, end: &RunEnd) -> Result<Option<OutFile>, Error> {
        let meta = self.run_metadata(end);
        let Some(mcap) = self.mcap.take() else {
            return Ok(None);
        };
        let write_err = |source| Error::Write { path: self.partial.clone(), source };
        let meta_result = mcap.write_metadata(RUN_METADATA, meta);
        // Close even if the metadata failed, so the sink leaves the context; report the first error.
        let closed = mcap.close();
        if self.latch.failed() {
            return Err(write_err(self.latch.take().into()));
        }
        meta_result.map_err(write_err)?;
        let mut file = closed.map_err(write_err)?.file;
        file.flush().map_err(|e| write_err(e.into()))?;
        Ok(Some(file))
    }

    /// Ends the run: records `end` and the config in `wair.run`, finishes the MCAP (summary,
    /// footer), syncs and renames `<path>.partial` to `<path>` (a stream: flushes it). Returns
    /// the final path (a symbolic link's target).
    ///
    /// # Errors
    /// [`Error::Write`] if the file cannot be completed (it then stays at the partial name);
    /// [`Error::Finish`] if the sync or the rename fails (the complete file stays at the partial
    /// name).
    pub fn finish(mut self, end: RunEnd) -> Result<PathBuf, Error> {
        let Some(file) = self.close(&end)? else {
            return Ok(self.path.clone());
        };
        file.commit().map_err(|source| Error::Finish { from: self.partial.clone(), source })
    }
}

impl Drop for LogWriter {
    /// Finishes the MCAP under the partial name with status `aborted` (see the module docs).
    fn drop(&mut self) {
        if self.mcap.is_some() {
            if let Err(e) = self.close(&RunEnd::Aborted) {
                // Drop cannot return the error; losing it silently would hide lost data.
                eprintln!("wairlog: {e}");
            }
        }
    }
}
