//! Reading a wair log back into typed series (for `wair-cli report`).
//!
//! [`read`] loads the whole file, collects the `wair.run` record and decodes every message on a
//! wair channel: JSON for the wair topics (into their [`WairTopic`] structs), protobuf for the
//! Foxglove scene (with [`ReadOptions::scene`]). A topic with no messages gives `None`, so a
//! report can skip the figure that needs it. A file without summary and footer (a process killed
//! outright) is read up to its first damaged record and flagged [`WairLog::truncated`]; damage in
//! a file that has a footer is an error. A log in an older layout ([`crate::topics::FORMAT`]) is
//! [`Error::OldFormat`], naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use foxglove::messages::SceneUpdate;
use mcap::records::Record;

use crate::error::{DecodeError, Error};
use crate::geometry::{quat_rotate, Pose, Vec3};
use crate::scene::{LinkShape, LinkVisual};
use crate::series::{
    BodySample, ConeSample, EstimateSample, GrfSample, JointSample, MpcSample, PlanSample, ThrustSample,
};
use crate::topics::{WairTopic, FORMAT, RUN_METADATA, SCHEMA_SCENE, TOPIC_SCENE, TOPIC_TERRAIN};
use crate::writer::RunEnd;

/// Samples of one topic with their sim times.
#[derive(Debug, Clone, PartialEq)]
pub struct Series<T> {
    /// Log time of each sample (ns of sim time).
    pub t_ns: Vec<u64>,
    /// The samples.
    pub samples: Vec<T>,
}

impl<T> Default for Series<T> {
    fn default() -> Self {
        Self { t_ns: Vec::new(), samples: Vec::new() }
    }
}

impl<T> Series<T> {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Sim times in seconds.
    pub fn t_s(&self) -> impl Iterator<Item = f64> + '_ {
        self.t_ns.iter().map(|&t| t as f64 * 1e-9)
    }

    /// `(t_s, sample)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &T)> + '_ {
        self.t_s().zip(self.samples.iter())
    }

    /// The sample nearest in time to `t_s` (None if empty).
    pub fn nearest(&self, t_s: f64) -> Option<(f64, &T)> {
        let t = crate::writer::ns_from_secs(t_s);
        let i = self.t_ns.partition_point(|&x| x < t);
        let cands = [i.checked_sub(1), (i < self.len()).then_some(i)];
        cands
            .into_iter()
            .flatten()
            .min_by_key(|&j| self.t_ns[j].abs_diff(t))
            .map(|j| (self.t_ns[j] as f64 * 1e-9, &self.samples[j]))
    }

    fn push(&mut self, t: u64, s: T) {
        self.t_ns.push(t);
        self.samples.push(s);
    }
}

/// The `wair.run` metadata record.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// How the run ended (`None` if the status string is unknown to this version).
    pub end: Option<RunEnd>,
    /// `status` as written: `completed`, `fell`, `error`, `interrupted`, `aborted`.
    pub status: String,
    /// The run config, parsed (`None` if none was set or it is not JSON).
    pub config: Option<serde_json::Value>,
    /// False when the writer was dropped without `finish`.
    pub complete: bool,
    /// Every key of the record, as written.
    pub raw: BTreeMap<String, String>,
}

/// An arrow of the scene: where it starts and the force it stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrowSample {
    /// Tail, S (m).
    pub tail: Vec3,
    /// The force drawn, S (N): arrow length divided by the entity's `m_per_n`.
    pub force: Vec3,
}

/// One `/scene` message, decoded back into what a side-view snapshot needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneSnapshot {
    /// Slope angle (rad), from the `slope` entity.
    pub slope_rad: f64,
    /// Links (name from the entity id `link/<name>`), poses in S.
    pub links: Vec<LinkVisual>,
    /// Foot centres, S (m).
    pub feet: Vec<Vec3>,
    /// GRF arrows of the stance feet.
    pub grf: Vec<ArrowSample>,
    /// The thrust arrow, if drawn.
    pub thrust: Option<ArrowSample>,
    /// The planned COM path, S (m).
    pub plan: Vec<Vec3>,
}

/// What to decode besides the series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Decode `/scene` into [`SceneSnapshot`]s (the largest topic; off by default).
    pub scene: bool,
}

/// A wair log read back. Each series is `None` when the file has no message on that topic.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WairLog {
    /// The file read.
    pub path: PathBuf,
    /// The `wair.run` record (`None` if the process died before writing it).
    pub run: Option<RunInfo>,
    /// The file has no footer and ended in a damaged record; everything before it was read.
    pub truncated: bool,
    /// Message count per topic name, for every channel in the file (wair or not).
    pub message_counts: BTreeMap<String, u64>,
    /// Slope angle θ (rad) of the static scene (`/terrain`), if the log has one.
    pub slope_rad: Option<f64>,
    /// The terrain profile's vertices `(x, z)` in S (m) (`/terrain` metadata `profile`); empty
    /// for a single slope.
    pub profile: Vec<[f64; 2]>,
    /// `/grf`.
    pub grf: Option<Series<GrfSample>>,
    /// `/cone_use`.
    pub cone_use: Option<Series<ConeSample>>,
    /// `/thrust`.
    pub thrust: Option<Series<ThrustSample>>,
    /// `/joints`; to save memory the `names` of every sample are emptied and kept once in
    /// [`WairLog::joint_names`].
    pub joints: Option<Series<JointSample>>,
    /// Joint names of the first `/joints` sample.
    pub joint_names: Vec<String>,
    /// `/body`.
    pub body: Option<Series<BodySample>>,
    /// `/mpc`.
    pub mpc: Option<Series<MpcSample>>,
    /// `/plan`.
    pub plan: Option<Series<PlanSample>>,
    /// `/estimate`.
    pub estimate: Option<Series<EstimateSample>>,
    /// `/scene`, decoded only with [`ReadOptions::scene`].
    pub scene: Option<Series<SceneSnapshot>>,
}

/// Reads the series of a wair log (not the scene). See [`read_with`].
///
/// # Errors
/// As [`read_with`].
pub fn read(path: impl AsRef<Path>) -> Result<WairLog, Error> {
    read_with(path, ReadOptions::default())
}

fn decode_err(path: &Path, topic: &str, t: u64, source: DecodeError) -> Error {
    Error::Decode { path: path.to_path_buf(), topic: topic.to_owned(), log_time_ns: t, source }
}

fn decode_json<T: WairTopic>(path: &Path, t: u64, data: &[u8]) -> Result<T, Error> {
    serde_json::from_slice(data).map_err(|e| decode_err(path, T::TOPIC, t, e.into()))
}

fn decode_scene(path: &Path, topic: &str, t: u64, data: &[u8]) -> Result<SceneUpdate, Error> {
    <SceneUpdate as prost::Message>::decode(data).map_err(|e| decode_err(path, topic, t, e.into()))
}

fn run_info(raw: BTreeMap<String, String>) -> RunInfo {
    let get = |k: &str| raw.get(k).map(String::as_str).unwrap_or("");
    let status = get("status").to_owned();
    RunInfo {
        end: RunEnd::from_parts(&status, get("detail")),
        config: serde_json::from_str(get("config")).ok(),
        complete: get("complete") == "true",
        status,
        raw,
    }
}

fn vec3(v: Option<foxglove::messages::Vector3>) -> Vec3 {
    v.map_or([0.0; 3], |v| [v.x, v.y, v.z])
}

fn plain_pose(p: Option<foxglove::messages::Pose>) -> Pose {
    let p = p.unwrap_or_default();
    let q = p.orientation.map_or([0.0, 0.0, 0.0, 1.0], |q| [q.x, q.y, q.z, q.w]);
    Pose { position: vec3(p.position), orientation: q }
}

fn rgba(c: Option<foxglove::messages::Color>) -> [f64; 4] {
    c.map_or([1.0; 4], |c| [c.r, c.g, c.b, c.a])
}

fn meta(e: &foxglove::messages::SceneEntity, key: &str) -> Option<f64> {
    e.metadata.iter().find(|kv| kv.key == key).and_then(|kv| kv.value.parse().ok())
}

fn arrow_sample(a: &foxglove::messages::ArrowPrimitive, m_per_n: f64) -> ArrowSample {
    let pose = plain_pose(a.pose);
    let len = a.shaft_length + a.head_length;
    let d = quat_rotate(pose.orientation, [1.0, 0.0, 0.0]);
    let k = if m_per_n > 0.0 { len / m_per_n } else { 0.0 };
    ArrowSample { tail: pose.position, force: [d[0] * k, d[1] * k, d[2] * k] }
}

/// The profile of a `/terrain` message (entity `slope`, metadata `profile`, JSON).
fn terrain_profile(u: &SceneUpdate) -> Vec<[f64; 2]> {
    u.entities
        .iter()
        .find(|e| e.id == "slope")
        .and_then(|e| e.metadata.iter().find(|kv| kv.key == "profile"))
        .and_then(|kv| serde_json::from_str(&kv.value).ok())
        .unwrap_or_default()
}

/// The slope angle of a `/terrain` message (entity `slope`, metadata `slope_deg`).
fn terrain_slope(u: &SceneUpdate) -> Option<f64> {
    u.entities.iter().find(|e| e.id == "slope").and_then(|e| meta(e, "slope_deg")).map(f64::to_radians)
}

fn snapshot(u: &SceneUpdate) -> SceneSnapshot {
    let mut s = SceneSnapshot::default();
    for e in &u.entities {
        let m_per_n = meta(e, "m_per_n").unwrap_or(0.0);
        match e.id.as_str() {
            "feet" => s.feet.extend(e.spheres.iter().map(|p| plain_pose(p.pose).position)),
            "grf" => s.grf.extend(e.arrows.iter().map(|a| arrow_sample(a, m_per_n))),
            "thrust" => s.thrust = e.arrows.first().map(|a| arrow_sample(a, m_per_n)),
            "plan" => {
                if let Some(l) = e.lines.first() {
                    s.plan.extend(l.points.iter().map(|p| [p.x, p.y, p.z]));
                }
            }
            id => {
                let Some(name) = id.strip_prefix("link/") else {
                    continue;
                };
                let link = |shape, pose, size, color| LinkVisual {
                    name: name.to_owned(),
                    shape,
                    pose: plain_pose(pose),
                    size: vec3(size),
                    color: rgba(color),
                };
                if let Some(p) = e.cubes.first() {
                    s.links.push(link(LinkShape::Box, p.pose, p.size, p.color));
                } else if let Some(p) = e.spheres.first() {
                    s.links.push(link(LinkShape::Sphere, p.pose, p.size, p.color));
                } else if let Some(p) = e.cylinders.first() {
                    s.links.push(link(LinkShape::Cylinder, p.pose, p.size, p.color));
                }
            }
        }
    }
    s
}

/// The file's bytes, checked for the MCAP magic, and whether it has a footer.
fn load(path: &Path) -> Result<(Vec<u8>, bool), Error> {
    let buf = std::fs::read(path).map_err(|source| Error::Read { path: path.to_path_buf(), source })?;
    if !buf.starts_with(mcap::MAGIC) {
        return Err(Error::NotMcap { path: path.to_path_buf(), source: mcap::McapError::BadMagic });
    }
    let has_footer = mcap::read::footer(&buf).is_ok();
    Ok((buf, has_footer))
}

/// `Err(OldFormat)` for a channel of the pre-SDK layout (every channel JSON, `/scene` too).
fn check_layout(path: &Path, c: &mcap::Channel<'_>) -> Result<(), Error> {
    if c.topic == TOPIC_SCENE && c.message_encoding == "json" {
        return Err(Error::OldFormat { path: path.to_path_buf(), found: "wair-log/1 (JSON scene)".into() });
    }
    Ok(())
}

/// `msg` decoded into `series` if it is on `T`'s channel with `T`'s schema; `Ok(false)` if not.
fn take<T: WairTopic>(
    series: &mut Option<Series<T>>,
    path: &Path,
    msg: &mcap::Message<'_>,
) -> Result<bool, Error> {
    if !is_channel::<T>(&msg.channel) {
        return Ok(false);
    }
    let s = decode_json::<T>(path, msg.log_time, &msg.data)?;
    series.get_or_insert_with(Series::default).push(msg.log_time, s);
    Ok(true)
}

fn is_channel<T: WairTopic>(c: &mcap::Channel<'_>) -> bool {
    c.topic == T::TOPIC
        && c.message_encoding == "json"
        && c.schema.as_ref().is_some_and(|s| s.name == T::SCHEMA)
}

fn is_scene_channel(c: &mcap::Channel<'_>) -> bool {
    (c.topic == TOPIC_SCENE || c.topic == TOPIC_TERRAIN)
        && c.message_encoding == "protobuf"
        && c.schema.as_ref().is_some_and(|s| s.name == SCHEMA_SCENE)
}

/// Reads a wair log: the `wair.run` record, message counts, and the typed series.
///
/// # Errors
/// [`Error::Read`] if the file cannot be read; [`Error::NotMcap`] if it is not MCAP or is
/// damaged; [`Error::NotWairLog`] if it is MCAP without wair channels or `wair.run`;
/// [`Error::OldFormat`] for a log in an older layout; [`Error::Decode`] if a wair message does
/// not match its schema. All name the file.
pub fn read_with(path: impl AsRef<Path>, opts: ReadOptions) -> Result<WairLog, Error> {
    let path = path.as_ref();
    let (buf, has_footer) = load(path)?;
    // A file without a footer (killed writer) is read as far as it is intact.
    let options = if has_footer { Default::default() } else { mcap::read::Options::IgnoreEndMagic.into() };
    let not_mcap = |source| Error::NotMcap { path: path.to_path_buf(), source };
    let mut log = WairLog { path: path.to_path_buf(), ..WairLog::default() };
    // Pass 1, top-level records: metadata (chunks are skipped, not decompressed).
    for rec in mcap::read::LinearReader::new_with_options(&buf, options).map_err(not_mcap)? {
        match rec {
            Ok(Record::Metadata(m)) if m.name == RUN_METADATA => {
                log.run = Some(run_info(m.metadata));
            }
            Ok(_) => {}
            Err(_) if !has_footer => {
                log.truncated = true;
                break;
            }
            Err(e) => return Err(not_mcap(e)),
        }
    }
    if let Some(found) = log.run.as_ref().and_then(|r| r.raw.get("format")) {
        if found != FORMAT {
            return Err(Error::OldFormat { path: path.to_path_buf(), found: found.clone() });
        }
    }
    let mut wair_channels = 0usize;
    if has_footer {
        if let Some(summary) = mcap::Summary::read(&buf).map_err(not_mcap)? {
            for c in summary.channels.values() {
                check_layout(path, c)?;
            }
        }
    }
    // Pass 2, messages. Scene snapshots get the slope angle of `/terrain` at the end.
    for msg in mcap::MessageStream::new_with_options(&buf, options).map_err(not_mcap)? {
        let msg = match msg {
            Ok(m) => m,
            Err(_) if !has_footer => {
                log.truncated = true;
                break;
            }
            Err(e) => return Err(not_mcap(e)),
        };
        *log.message_counts.entry(msg.channel.topic.clone()).or_insert(0) += 1;
        check_layout(path, &msg.channel)?;
        if is_scene_channel(&msg.channel) {
            wair_channels += 1;
            if msg.channel.topic == TOPIC_TERRAIN {
                let u = decode_scene(path, TOPIC_TERRAIN, msg.log_time, &msg.data)?;
                if log.slope_rad.is_none() {
                    log.profile = terrain_profile(&u);
                }
                log.slope_rad = log.slope_rad.or(terrain_slope(&u));
            } else if opts.scene {
                let u = decode_scene(path, TOPIC_SCENE, msg.log_time, &msg.data)?;
                log.scene.get_or_insert_with(Series::default).push(msg.log_time, snapshot(&u));
            }
            continue;
        }
        let found = take(&mut log.grf, path, &msg)?
            || take(&mut log.cone_use, path, &msg)?
            || take(&mut log.thrust, path, &msg)?
            || take_joints(&mut log, path, &msg)?
            || take(&mut log.body, path, &msg)?
            || take(&mut log.mpc, path, &msg)?
            || take(&mut log.plan, path, &msg)?
            || take(&mut log.estimate, path, &msg)?;
        if found {
            wair_channels += 1;
        }
    }
    if let (Some(scene), Some(slope)) = (log.scene.as_mut(), log.slope_rad) {
        scene.samples.iter_mut().for_each(|s| s.slope_rad = slope);
    }
    if wair_channels == 0 && log.run.is_none() {
        return Err(Error::NotWairLog { path: path.to_path_buf() });
    }
    Ok(log)
}

fn take_joints(log: &mut WairLog, path: &Path, msg: &mcap::Message<'_>) -> Result<bool, Error> {
    if !is_channel::<JointSample>(&msg.channel) {
        return Ok(false);
    }
    let mut s = decode_json::<JointSample>(path, msg.log_time, &msg.data)?;
    if log.joint_names.is_empty() {
        log.joint_names = std::mem::take(&mut s.names);
    } else {
        s.names = Vec::new();
    }
    log.joints.get_or_insert_with(Series::default).push(msg.log_time, s);
    Ok(true)
}

/// Reads one wair topic of a log, whatever its type: e.g. a topic added after [`WairLog`] got its
/// fields. `None` if the file has no message on `T::TOPIC`.
///
/// # Errors
/// As [`read_with`] (without the `wair.run` and old-layout checks).
pub fn read_topic<T: WairTopic>(path: impl AsRef<Path>) -> Result<Option<Series<T>>, Error> {
    let path = path.as_ref();
    let (buf, has_footer) = load(path)?;
    // A file without a footer (killed writer) is read as far as it is intact.
    let options = if has_footer { Default::default() } else { mcap::read::Options::IgnoreEndMagic.into() };
    let not_mcap = |source| Error::NotMcap { path: path.to_path_buf(), source };
    let mut series = None;
    for msg in mcap::MessageStream::new_with_options(&buf, options).map_err(not_mcap)? {
        match msg {
            Ok(m) => {
                take(&mut series, path, &m)?;
            }
            Err(_) if !has_footer => break,
            Err(e) => return Err(not_mcap(e)),
        }
    }
    Ok(series)
}
