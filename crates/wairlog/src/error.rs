//! The crate's error type: every variant names the file (or address) it is about.

use std::path::PathBuf;

/// Errors of writing, serving or reading a wair log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The log file could not be created (missing directory, no permission, a directory in the
    /// way; see [`outfile`] for the path policy).
    #[error("cannot create log file: {source}")]
    Create {
        /// The requested log path.
        path: PathBuf,
        /// The path policy's error (names the path).
        #[source]
        source: outfile::Error,
    },
    /// Writing to the log failed (disk full, I/O error), reported by the first `write_*` call
    /// after the failure or by [`crate::LogWriter::finish`].
    #[error("cannot write log file {}: {source}", .path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The SDK's (MCAP writer's) error.
        #[source]
        source: foxglove::FoxgloveError,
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
    /// The finished log could not be synced or moved from its partial name to the requested path.
    #[error("cannot finish log {}: {source}", .from.display())]
    Finish {
        /// The partial file (left in place, complete and readable).
        from: PathBuf,
        /// The path policy's error (names the requested path).
        #[source]
        source: outfile::Error,
    },
    /// The live-view options are invalid (address not `host:port`, rate negative or not finite).
    #[error("live view on {addr}: {reason}")]
    LiveOptions {
        /// The requested address.
        addr: String,
        /// What is wrong.
        reason: String,
    },
    /// The live-view WebSocket server could not start (address in use, no such interface).
    #[error("cannot start the live view on {addr}: {source}")]
    Live {
        /// The requested address, `host:port`.
        addr: String,
        /// The SDK's error.
        #[source]
        source: foxglove::FoxgloveError,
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
    /// The file is a wair log in a layout this version does not read.
    #[error(
        "{} is a wair log in format {found}; this version reads {} (logs written through the \
         Foxglove SDK): run the simulation again to get a new log, or read this one with a wair-cli \
         from before the switch",
        .path.display(),
        crate::topics::FORMAT
    )]
    OldFormat {
        /// The file.
        path: PathBuf,
        /// The format found (`format` of `wair.run`, or what the channels show).
        found: String,
    },
    /// A message on a wair topic could not be decoded.
    #[error("{}: cannot decode the {topic} message at {log_time_ns} ns: {source}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Log time of the message (ns of sim time).
        log_time_ns: u64,
        /// The decoder's error.
        #[source]
        source: DecodeError,
    },
}

/// Why one message did not decode.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// A JSON (wair topic) message that does not match its struct.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A protobuf (Foxglove scene) message that does not parse.
    #[error(transparent)]
    Protobuf(#[from] prost::DecodeError),
}
