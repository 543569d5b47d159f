//! [`LogWriter`]: the MCAP log of one run.
//!
//! # File policy: nothing written is lost, no half-written file looks valid
//!
//! - [`LogWriter::create`] opens `<path>.partial` (e.g. `wair-45deg.mcap.partial`); the requested
//!   path is not touched until the run ends.
//! - [`LogWriter::finish`] records the end status ([`RunEnd`]) and the run config in a `wair.run`
//!   metadata record, writes the MCAP summary and footer, syncs the file and renames it atomically
//!   to `<path>`. Call it on every ending the caller sees: completion, a fall, an error and Ctrl-C
//!   ([`RunEnd::Interrupted`]); each gives a complete file at `<path>`.
//! - Dropping the writer without `finish` (a panic unwinding through the loop, an early `?`)
//!   still writes `wair.run` with status `aborted`, the summary and the footer, but leaves the file
//!   under its `.partial` name: a readable MCAP holding everything logged, which no tool globbing
//!   `*.mcap` mistakes for a finished run.
//! - A process killed outright (SIGKILL, power loss) leaves `<path>.partial` without a footer.
//!
//! Timestamps: `log_time` = `publish_time` = sim time in ns (see [`ns_from_secs`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::scene::{frame_transforms, scene_update, SceneFrame, SceneStyle};
use crate::series::{BodySample, ConeSample, GrfSample, JointSample, MpcSample, PlanSample, ThrustSample};
use crate::topics::{Topic, FORMAT, MESSAGE_ENCODING, RUN_METADATA, SCHEMA_ENCODING};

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogOptions {
    /// How the 3D scene is drawn.
    pub style: SceneStyle,
    /// Compress chunks with zstd (single-threaded, so parallel sweeps do not oversubscribe the
    /// CPU). Default true.
    pub compress: bool,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self { style: SceneStyle::default(), compress: true }
    }
}

/// The MCAP log of one run. Owns the file, the schema and channel ids and a reused encoding buffer.
/// See the [module docs](self) for what happens to the file on each ending.
pub struct LogWriter {
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    partial: PathBuf,
    channels: [u16; Topic::ALL.len()],
    sequence: [u32; Topic::ALL.len()],
    style: SceneStyle,
    config: Option<String>,
    buf: Vec<u8>,
    last_ns: u64,
}

impl std::fmt::Debug for LogWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogWriter")
            .field("path", &self.path)
            .field("partial", &self.partial)
            .field("open", &self.mcap.is_some())
            .finish()
    }
}

/// `<path>.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

impl LogWriter {
    /// Starts a log that will end up at `path`, with default options.
    ///
    /// # Errors
    /// [`Error::Create`] naming `path` if `<path>.partial` cannot be created (missing directory, no
    /// permission) or `path` is a directory.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, Error> {
        Self::create_with(path, LogOptions::default())
    }

    /// Starts a log at `path` with `options`.
    ///
    /// # Errors
    /// As [`LogWriter::create`]; [`Error::Write`] if the MCAP header cannot be written.
    pub fn create_with(path: impl AsRef<Path>, options: LogOptions) -> Result<Self, Error> {
        let path = path.as_ref().to_path_buf();
        let create_err = |source| Error::Create { path: path.clone(), source };
        if path.is_dir() {
            return Err(create_err(std::io::Error::other("it is a directory")));
        }
        let partial = partial_path(&path);
        let file = File::create(&partial).map_err(create_err)?;
        let opts = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("wairlog ", env!("CARGO_PKG_VERSION")))
            .compression(if options.compress { Some(mcap::Compression::Zstd) } else { None })
            .compression_threads(0);
        let write_err = |source| Error::Write { path: partial.clone(), source };
        let mut w = opts.create(BufWriter::with_capacity(1 << 16, file)).map_err(write_err)?;
        let mut channels = [0u16; Topic::ALL.len()];
        let no_meta = BTreeMap::new();
        for t in Topic::ALL {
            let schema = w
                .add_schema(t.schema_name(), SCHEMA_ENCODING, t.schema_text().as_bytes())
                .map_err(write_err)?;
            channels[t.index()] =
                w.add_channel(schema, t.name(), MESSAGE_ENCODING, &no_meta).map_err(write_err)?;
        }
        Ok(Self {
            mcap: Some(w),
            path,
            partial,
            channels,
            sequence: [0; Topic::ALL.len()],
            style: options.style,
            config: None,
            buf: Vec::with_capacity(1 << 14),
            last_ns: 0,
        })
    }

    /// The path the finished log will have.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path written until [`LogWriter::finish`] renames it.
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// The run config as JSON text (e.g. `serde_json::to_string(&config)`), stored in `wair.run`
    /// under key `config` when the log ends. Replaces an earlier value.
    pub fn set_config(&mut self, json: impl Into<String>) {
        self.config = Some(json.into());
    }

    /// Number of messages written on `topic` so far.
    pub fn message_count(&self, topic: Topic) -> u32 {
        self.sequence[topic.index()]
    }

    fn write_json<T: Serialize + ?Sized>(&mut self, topic: Topic, t_ns: u64, msg: &T) -> Result<(), Error> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|source| Error::Encode {
            path: self.partial.clone(),
            topic: topic.name(),
            source,
        })?;
        let i = topic.index();
        let header = MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequence[i],
            log_time: t_ns,
            publish_time: t_ns,
        };
        let Some(w) = self.mcap.as_mut() else {
            // Unreachable through the public API: `finish` consumes the writer.
            return Ok(());
        };
        w.write_to_known_channel(&header, &self.buf)
            .map_err(|source| Error::Write { path: self.partial.clone(), source })?;
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        self.last_ns = self.last_ns.max(t_ns);
        Ok(())
    }

    /// Writes `/tf` and `/scene` for one frame at sim time `t_ns`.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_scene(&mut self, t_ns: u64, frame: &SceneFrame) -> Result<(), Error> {
        let tf = frame_transforms(t_ns, frame);
        self.write_json(Topic::Tf, t_ns, &tf)?;
        let scene = scene_update(t_ns, frame, &self.style);
        self.write_json(Topic::Scene, t_ns, &scene)
    }

    /// Writes a `/grf` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_grf(&mut self, t_ns: u64, s: &GrfSample) -> Result<(), Error> {
        self.write_json(Topic::Grf, t_ns, s)
    }

    /// Writes a `/cone_use` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_cone_use(&mut self, t_ns: u64, s: &ConeSample) -> Result<(), Error> {
        self.write_json(Topic::ConeUse, t_ns, s)
    }

    /// Writes a `/thrust` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_thrust(&mut self, t_ns: u64, s: &ThrustSample) -> Result<(), Error> {
        self.write_json(Topic::Thrust, t_ns, s)
    }

    /// Writes a `/joints` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_joints(&mut self, t_ns: u64, s: &JointSample) -> Result<(), Error> {
        self.write_json(Topic::Joints, t_ns, s)
    }

    /// Writes a `/body` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_body(&mut self, t_ns: u64, s: &BodySample) -> Result<(), Error> {
        self.write_json(Topic::Body, t_ns, s)
    }

    /// Writes an `/mpc` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_mpc(&mut self, t_ns: u64, s: &MpcSample) -> Result<(), Error> {
        self.write_json(Topic::Mpc, t_ns, s)
    }

    /// Writes a `/plan` sample.
    ///
    /// # Errors
    /// [`Error::Write`] on I/O failure.
    pub fn write_plan(&mut self, t_ns: u64, s: &PlanSample) -> Result<(), Error> {
        self.write_json(Topic::Plan, t_ns, s)
    }

    fn run_metadata(&self, end: &RunEnd) -> Metadata {
        let mut m = BTreeMap::new();
        m.insert("format".to_owned(), FORMAT.to_owned());
        m.insert("status".to_owned(), end.status().to_owned());
        m.insert("detail".to_owned(), end.detail().to_owned());
        m.insert("complete".to_owned(), (!matches!(end, RunEnd::Aborted)).to_string());
        m.insert("end_time_ns".to_owned(), self.last_ns.to_string());
        m.insert("config".to_owned(), self.config.clone().unwrap_or_default());
        Metadata { name: RUN_METADATA.to_owned(), metadata: m }
    }

    /// Writes `wair.run`, the summary and the footer into the partial file and syncs it; leaves
    /// the writer closed.
    fn close(&mut self, end: &RunEnd) -> Result<(), Error> {
        let meta = self.run_metadata(end);
        let Some(mut w) = self.mcap.take() else {
            return Ok(());
        };
        let write_err = |source| Error::Write { path: self.partial.clone(), source };
        w.write_metadata(&meta).map_err(write_err)?;
        w.finish().map_err(write_err)?;
        let file = w.into_inner().into_inner().map_err(|e| write_err(mcap::McapError::Io(e.into_error())))?;
        file.sync_all().map_err(|e| write_err(mcap::McapError::Io(e)))?;
        Ok(())
    }

    /// Ends the run: records `end` and the config in `wair.run`, finishes the MCAP (summary,
    /// footer), syncs and renames `<path>.partial` to `<path>`. Returns the final path.
    ///
    /// # Errors
    /// [`Error::Write`] if the file cannot be completed (it then stays at the partial name);
    /// [`Error::Rename`] if the rename fails (the complete file stays at the partial name).
    pub fn finish(mut self, end: RunEnd) -> Result<PathBuf, Error> {
        self.close(&end)?;
        std::fs::rename(&self.partial, &self.path).map_err(|source| Error::Rename {
            from: self.partial.clone(),
            to: self.path.clone(),
            source,
        })?;
        Ok(self.path.clone())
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
