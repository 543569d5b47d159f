//! `wair-cli simulate --live`: a WebSocket client speaking Foxglove's `foxglove.sdk.v1` protocol
//! connects to a running simulation on a free port, gets the server info (with the `time`
//! capability) and the channel advertisements, subscribes to the scene and receives messages
//! stamped with sim time; subscribing to the static scene after it was logged gets it re-sent
//! (to this client only: the file still holds it once).
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use foxglove::messages::SceneUpdate;
use prost::Message as _;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// A hang guard, not a timing assertion: every wait below normally takes milliseconds.
const GUARD: Duration = Duration::from_secs(60);

struct Sim(Child);

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One server message: JSON text, time (`op 2`) or message data (`op 1`: subscription, log time).
enum Server {
    Json(serde_json::Value),
    Time(u64),
    Data { subscription: u32, log_time: u64, payload: Vec<u8> },
}

fn next(ws: &mut WebSocket<MaybeTlsStream<TcpStream>>) -> Server {
    loop {
        match ws.read().expect("read from the live server") {
            Message::Text(t) => return Server::Json(serde_json::from_str(t.as_str()).unwrap()),
            Message::Binary(b) => {
                let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
                match b[0] {
                    1 => {
                        let subscription = u32::from_le_bytes(b[1..5].try_into().unwrap());
                        return Server::Data { subscription, log_time: u64_at(5), payload: b[13..].to_vec() };
                    }
                    2 => return Server::Time(u64_at(1)),
                    op => panic!("unexpected binary opcode {op}"),
                }
            }
            _ => {}
        }
    }
}

#[test]
fn live_view_serves_the_run_in_sim_time() {
    let dir = std::env::temp_dir().join(format!("wair-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // Unpaced, long enough (≈ 7 s of wall time) for the client to do everything mid-run.
    let mut child = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["simulate", "--quiet", "--slope", "30", "--distance", "100", "--duration", "30"])
        .args(["--live", "--live-addr", "127.0.0.1:0", "--live-rate", "0"])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let sim = Sim(child);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let url = loop {
        let line = rx.recv_timeout(GUARD).expect("simulate --live printed no URL");
        if let Some(rest) = line.strip_prefix("live view: ") {
            break rest.split_whitespace().next().unwrap().to_owned();
        }
    };
    assert!(url.starts_with("ws://127.0.0.1:") && !url.ends_with(":0"), "{url}");

    let mut request = url.as_str().into_client_request().unwrap();
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(request).expect("connect to the live view");
    assert_eq!(response.headers()["sec-websocket-protocol"], "foxglove.sdk.v1");
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(GUARD)).unwrap();
    }

    // Server info, then advertisements of (at least) the scene, transforms and series channels.
    let mut channels: std::collections::BTreeMap<String, (u64, String, String)> = Default::default();
    let mut info = None;
    let start = Instant::now();
    let mut last_time = 0;
    while !["/tf", "/scene", "/terrain", "/grf", "/thrust"].iter().all(|t| channels.contains_key(*t)) {
        assert!(start.elapsed() < GUARD, "advertised so far: {:?}", channels.keys());
        match next(&mut ws) {
            Server::Json(v) if v["op"] == "serverInfo" => info = Some(v),
            Server::Json(v) if v["op"] == "advertise" => {
                for c in v["channels"].as_array().unwrap() {
                    let s = |k: &str| c[k].as_str().unwrap_or_default().to_owned();
                    channels.insert(s("topic"), (c["id"].as_u64().unwrap(), s("schemaName"), s("encoding")));
                }
            }
            Server::Time(t) => last_time = t,
            _ => {}
        }
    }
    let info = info.expect("serverInfo before the advertisements");
    assert_eq!(info["name"], "wair");
    assert!(info["capabilities"].as_array().unwrap().iter().any(|c| c == "time"), "{info}");
    assert_eq!(channels["/scene"].1, "foxglove.SceneUpdate");
    assert_eq!(channels["/scene"].2, "protobuf");
    assert_eq!(channels["/grf"].1, "wair.Grf");
    assert_eq!(channels["/grf"].2, "json");

    // Subscribe to the scene: messages stamped with sim time (seconds, not the wall clock's
    // ~1.7e18 ns), increasing, in step with the broadcast time.
    let subscribe = |ws: &mut WebSocket<_>, id: u32, topic: &str| {
        let msg = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": id, "channelId": channels[topic].0}]});
        ws.send(Message::text(msg.to_string())).unwrap();
    };
    subscribe(&mut ws, 1, "/scene");
    let mut scene_times = Vec::new();
    while scene_times.len() < 10 {
        assert!(start.elapsed() < GUARD, "{} scene messages", scene_times.len());
        match next(&mut ws) {
            Server::Time(t) => last_time = t,
            Server::Data { subscription: 1, log_time, payload } => {
                let u = SceneUpdate::decode(&payload[..]).expect("protobuf SceneUpdate");
                assert!(u.entities.iter().any(|e| e.id == "link/torso"), "the robot is in the scene");
                assert!(
                    log_time.abs_diff(last_time) < 1_000_000_000,
                    "message {log_time} vs time {last_time}"
                );
                scene_times.push(log_time);
            }
            _ => {}
        }
    }
    assert!(scene_times.windows(2).all(|w| w[0] < w[1]), "{scene_times:?}");
    assert!(scene_times.iter().all(|&t| t < 60_000_000_000), "sim time, not wall time: {scene_times:?}");
    assert!(last_time > 0 && last_time < 60_000_000_000, "broadcast time {last_time}");

    // Late joiner: `/terrain` was logged once with the first scene frame (t = 4 ms); subscribing
    // now gets it re-sent, stamped with the current sim time.
    let joined_at = last_time;
    assert!(joined_at > 40_000_000, "the run must be past its first scene frames ({joined_at} ns)");
    subscribe(&mut ws, 2, "/terrain");
    let terrain = loop {
        assert!(start.elapsed() < GUARD, "no /terrain for a late subscriber");
        if let Server::Data { subscription: 2, log_time, payload } = next(&mut ws) {
            break (log_time, SceneUpdate::decode(&payload[..]).unwrap());
        }
    };
    assert!(terrain.0 >= joined_at, "re-sent at {} ns, joined at {joined_at} ns", terrain.0);
    assert_eq!(terrain.1.entities[0].id, "slope");
    drop(ws);

    // Stop the run (Ctrl-C finishes the log): the file holds the static scene once.
    let status = Command::new("kill").args(["-INT", &sim.0.id().to_string()]).status().unwrap();
    assert!(status.success());
    let mut sim = sim;
    let end = Instant::now();
    while sim.0.try_wait().unwrap().is_none() {
        assert!(end.elapsed() < GUARD, "simulate did not stop on Ctrl-C");
        std::thread::sleep(Duration::from_millis(50));
    }
    let log = wairlog::read(dir.join("wair-30deg.mcap")).expect("finished log");
    assert_eq!(log.message_counts["/terrain"], 1, "a re-send went into the file");
    assert!(log.message_counts["/scene"] as usize >= scene_times.len());
    let _ = std::fs::remove_dir_all(&dir);
}
