//! Live view: the SDK's WebSocket server, which Foxglove connects to while a run goes
//! (`Open connection… → Foxglove WebSocket → ws://127.0.0.1:8765`).
//!
//! - The server has its own [`Context`]; a [`crate::LogWriter`] created with
//!   [`crate::LogOptions::live`] logs into it, so the MCAP file and the clients get the same
//!   messages with the same timestamps.
//! - [`Capability::Time`]: the server broadcasts sim time (every 10 ms of it), and every message
//!   is stamped with sim time, so Foxglove's clock is the simulation's.
//! - Late joiners: the SDK has no latched topics, so the static scene (`/terrain`, logged once)
//!   is kept here and re-logged to a client — to that client's sink only, never to the file —
//!   from the server listener's subscribe callback.
//! - Pacing: [`Pacer`] keeps sim time from running ahead of wall time × rate; the writer sleeps
//!   before a message whose sim time is not due yet. Rate 0 = as fast as the run goes.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, WebSocketServer, WebSocketServerHandle};

use crate::error::Error;

/// Where and how fast to serve a run.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    /// Address to listen on, `host:port`; port 0 picks a free port ([`LiveServer::url`] tells).
    /// Default `127.0.0.1:8765` (Foxglove's default).
    pub addr: String,
    /// Sim seconds per wall second: 1 = real time, 0.5 = half speed, 0 = as fast as the run goes.
    /// Default 1.
    pub rate: f64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self { addr: "127.0.0.1:8765".into(), rate: 1.0 }
    }
}

/// A message kept for late subscribers: its channel and encoded bytes.
type Kept = (Arc<RawChannel>, Vec<u8>);

/// Messages re-sent to each new subscriber of their topic, with the latest sim time.
#[derive(Default)]
struct Latched {
    by_topic: Mutex<BTreeMap<String, Kept>>,
    now_ns: AtomicU64,
}

struct Listener {
    latched: Arc<Latched>,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let map = self.latched.by_topic.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((raw, msg)) = map.get(channel.topic()) {
            let t = self.latched.now_ns.load(Ordering::Relaxed);
            raw.log_with_meta_to_sink(msg, PartialMetadata::with_log_time(t), client.sink_id());
        }
    }
}

struct Inner {
    ctx: Arc<Context>,
    handle: Mutex<Option<WebSocketServerHandle>>,
    host: String,
    port: u16,
    rate: f64,
    latched: Arc<Latched>,
}

/// A running live-view server (cheap to clone; the server stops on [`LiveServer::stop`] or at
/// process exit).
#[derive(Clone)]
pub struct LiveServer {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer").field("url", &self.url()).field("rate", &self.inner.rate).finish()
    }
}

impl LiveServer {
    /// Starts the server on `options.addr` (on the SDK's tokio runtime).
    ///
    /// # Errors
    /// [`Error::LiveOptions`] naming the address if it is not `host:port` or the rate is negative
    /// or not finite; [`Error::Live`] if the port cannot be bound.
    pub fn start(options: &LiveOptions) -> Result<Self, Error> {
        let bad = |reason: String| Error::LiveOptions { addr: options.addr.clone(), reason };
        if !(options.rate.is_finite() && options.rate >= 0.0) {
            return Err(bad(format!(
                "rate {} must be finite and ≥ 0 (0 = as fast as it runs)",
                options.rate
            )));
        }
        let bad_addr = || bad("expected host:port, e.g. 127.0.0.1:8765".into());
        let (host, port) = options.addr.rsplit_once(':').ok_or_else(bad_addr)?;
        let port: u16 = port.parse().map_err(|_| bad_addr())?;
        let host = host.trim_start_matches('[').trim_end_matches(']').to_owned();
        let ctx = Context::new();
        let latched = Arc::new(Latched::default());
        let handle = WebSocketServer::new()
            .name("wair")
            .bind(host.clone(), port)
            .capabilities([Capability::Time])
            .listener(Arc::new(Listener { latched: latched.clone() }))
            .context(&ctx)
            .start_blocking()
            .map_err(|source| Error::Live { addr: options.addr.clone(), source })?;
        let port = handle.port();
        Ok(Self {
            inner: Arc::new(Inner {
                ctx,
                handle: Mutex::new(Some(handle)),
                host,
                port,
                rate: options.rate,
                latched,
            }),
        })
    }

    /// The bound port (the real one when 0 was asked for).
    pub fn port(&self) -> u16 {
        self.inner.port
    }

    /// `ws://host:port`, what to type into Foxglove's "Open connection".
    pub fn url(&self) -> String {
        if self.inner.host.contains(':') {
            format!("ws://[{}]:{}", self.inner.host, self.inner.port)
        } else {
            format!("ws://{}:{}", self.inner.host, self.inner.port)
        }
    }

    /// Sim seconds per wall second (0 = unpaced).
    pub fn rate(&self) -> f64 {
        self.inner.rate
    }

    /// Number of connected clients.
    pub fn client_count(&self) -> usize {
        self.handle(|h| h.client_count()).unwrap_or(0)
    }

    /// The context whose channels the server advertises.
    pub fn context(&self) -> &Arc<Context> {
        &self.inner.ctx
    }

    /// Stops the server and waits for its connections to close.
    pub fn stop(&self) {
        let handle = self.inner.handle.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(h) = handle {
            h.stop().wait_blocking();
        }
    }

    fn handle<R>(&self, f: impl FnOnce(&WebSocketServerHandle) -> R) -> Option<R> {
        self.inner.handle.lock().unwrap_or_else(|p| p.into_inner()).as_ref().map(f)
    }

    /// Keeps `msg` (already logged on `channel`) for clients that subscribe later.
    pub(crate) fn latch(&self, channel: &Arc<RawChannel>, msg: Vec<u8>) {
        let mut map = self.inner.latched.by_topic.lock().unwrap_or_else(|p| p.into_inner());
        map.insert(channel.topic().to_owned(), (channel.clone(), msg));
    }

    /// The latest sim time (ns), stamped on re-sent latched messages.
    pub(crate) fn set_time(&self, t_ns: u64) {
        self.inner.latched.now_ns.store(t_ns, Ordering::Relaxed);
    }

    /// Broadcasts sim time `t_ns` to every client ([`Capability::Time`]).
    pub(crate) fn broadcast_time(&self, t_ns: u64) {
        self.handle(|h| h.broadcast_time(t_ns));
    }
}

/// Keeps sim time at or behind wall time × rate. The first call anchors sim time to wall time;
/// a run that falls behind is not hurried (it cannot be) and is not re-anchored either, so after
/// a stall it runs unpaced until it is due again.
#[derive(Debug, Clone)]
pub struct Pacer {
    rate: f64,
    anchor: Option<(Instant, u64)>,
}

impl Pacer {
    /// A pacer at `rate` sim seconds per wall second; 0 (or anything not positive) never waits.
    pub fn new(rate: f64) -> Self {
        Self { rate, anchor: None }
    }

    /// How long to wait at wall time `now` before publishing sim time `t_ns`.
    pub fn wait(&mut self, t_ns: u64, now: Instant) -> Duration {
        if !(self.rate > 0.0 && self.rate.is_finite()) {
            return Duration::ZERO;
        }
        let (wall0, sim0) = *self.anchor.get_or_insert((now, t_ns));
        let sim_s = t_ns.saturating_sub(sim0) as f64 * 1e-9;
        let due = wall0 + Duration::from_secs_f64(sim_s / self.rate);
        due.saturating_duration_since(now)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacer_waits_for_sim_time_at_the_rate() {
        let w0 = Instant::now();
        let ms = Duration::from_millis;
        let mut p = Pacer::new(1.0);
        assert_eq!(p.wait(2_000_000_000, w0), Duration::ZERO, "the first call anchors");
        assert_eq!(p.wait(2_500_000_000, w0), ms(500));
        assert_eq!(p.wait(2_500_000_000, w0 + ms(200)), ms(300));
        assert_eq!(p.wait(2_500_000_000, w0 + ms(900)), Duration::ZERO, "behind: no wait");
        assert_eq!(p.wait(1_000_000_000, w0), Duration::ZERO, "earlier than the anchor");
        let mut fast = Pacer::new(4.0);
        fast.wait(0, w0);
        assert_eq!(fast.wait(1_000_000_000, w0), ms(250));
        let mut off = Pacer::new(0.0);
        off.wait(0, w0);
        assert_eq!(off.wait(10_000_000_000, w0), Duration::ZERO);
    }

    #[test]
    fn bad_options_are_errors_naming_the_address() {
        for (addr, rate) in
            [("127.0.0.1", 1.0), ("127.0.0.1:x", 1.0), ("127.0.0.1:0", -1.0), ("127.0.0.1:0", f64::NAN)]
        {
            let e = LiveServer::start(&LiveOptions { addr: addr.into(), rate }).unwrap_err();
            assert!(matches!(e, Error::LiveOptions { .. }), "{e}");
            assert!(e.to_string().contains(addr), "{e}");
        }
    }
}
