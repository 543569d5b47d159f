//! The crate's error type: every variant names the file it is about.

use std::path::PathBuf;

/// Errors of writing or reading a wair log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The log file could not be created (missing directory, no permission, a directory in the way).
    #[error("cannot create log file {}: {source}", .path.display())]
    Create {
        /// The requested log path.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing to the log failed (disk full, I/O error).
    #[error("cannot write log file {}: {source}", .path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The MCAP writer's error.
        #[source]
        source: mcap::McapError,
    },
    /// A message could not be encoded as JSON.
    #[error("cannot encode a {topic} message for {}: {source}", .path.display())]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// The topic.
        topic: &'static str,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// The finished log could not be moved from its partial name to the requested path.
    #[error("cannot move finished log {} to {}: {source}", .from.display(), .to.display())]
    Rename {
        /// The partial file (left in place, complete and readable).
        from: PathBuf,
        /// The requested path.
        to: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file could not be read.
    #[error("cannot read log file {}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not an MCAP file, or is damaged.
    #[error("{} is not a readable MCAP file: {source}", .path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// The MCAP reader's error.
        #[source]
        source: mcap::McapError,
    },
    /// The file is MCAP but has no wair channel and no `wair.run` record.
    #[error("{} is an MCAP file but not a wair log (no wair channels or wair.run record)", .path.display())]
    NotWairLog {
        /// The file.
        path: PathBuf,
    },
    /// A message on a wair topic could not be decoded.
    #[error("{}: cannot decode the {topic} message at {log_time_ns} ns: {source}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: &'static str,
        /// Log time of the message (ns of sim time).
        log_time_ns: u64,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
}
