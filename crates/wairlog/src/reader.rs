//! Reading a wair log back into typed series (for `wair-cli report`).
//!
//! [`read`] loads the whole file, collects the `wair.run` record and decodes every message on a
//! wair topic whose schema name matches. A topic with no messages gives `None`, so a report can
//! skip the figure that needs it. A file without summary and footer (a process killed outright)
//! is read up to its first damaged record and flagged [`WairLog::truncated`]; damage in a file that
//! has a footer is an error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use serde::de::DeserializeOwned;

use crate::error::Error;
use crate::foxglove::SceneUpdate;
use crate::geometry::{quat_rotate, Pose, Vec3};
use crate::scene::{LinkShape, LinkVisual};
use crate::series::{BodySample, ConeSample, GrfSample, JointSample, MpcSample, PlanSample, ThrustSample};
use crate::topics::{Topic, RUN_METADATA};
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

fn decode<T: DeserializeOwned>(path: &Path, topic: Topic, t: u64, data: &[u8]) -> Result<T, Error> {
    serde_json::from_slice(data).map_err(|source| Error::Decode {
        path: path.to_path_buf(),
        topic: topic.name(),
        log_time_ns: t,
        source,
    })
}

fn push<T: DeserializeOwned>(
    series: &mut Option<Series<T>>,
    path: &Path,
    topic: Topic,
    t: u64,
    data: &[u8],
) -> Result<(), Error> {
    let s = decode(path, topic, t, data)?;
    series.get_or_insert_with(Series::default).push(t, s);
    Ok(())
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

fn arrow_sample(a: &crate::foxglove::ArrowPrimitive, m_per_n: f64) -> ArrowSample {
    let pose: Pose = a.pose.into();
    let len = a.shaft_length + a.head_length;
    let d = quat_rotate(pose.orientation, [1.0, 0.0, 0.0]);
    let k = if m_per_n > 0.0 { len / m_per_n } else { 0.0 };
    ArrowSample { tail: pose.position, force: [d[0] * k, d[1] * k, d[2] * k] }
}

fn snapshot(u: &SceneUpdate) -> SceneSnapshot {
    let mut s = SceneSnapshot::default();
    for e in &u.entities {
        let m_per_n = e.meta("m_per_n").and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
        match e.id.as_str() {
            "slope" => {
                s.slope_rad =
                    e.meta("slope_deg").and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0).to_radians();
            }
            "feet" => s.feet.extend(e.spheres.iter().map(|p| Vec3::from(p.pose.position))),
            "grf" => s.grf.extend(e.arrows.iter().map(|a| arrow_sample(a, m_per_n))),
            "thrust" => s.thrust = e.arrows.first().map(|a| arrow_sample(a, m_per_n)),
            "plan" => {
                if let Some(l) = e.lines.first() {
                    s.plan.extend(l.points.iter().map(|p| Vec3::from(*p)));
                }
            }
            id => {
                let Some(name) = id.strip_prefix("link/") else {
                    continue;
                };
                let c = |c: crate::foxglove::Color| [c.r, c.g, c.b, c.a];
                let link = |shape, pose, size: crate::foxglove::Vector3, color| LinkVisual {
                    name: name.to_owned(),
                    shape,
                    pose,
                    size: size.into(),
                    color,
                };
                if let Some(p) = e.cubes.first() {
                    s.links.push(link(LinkShape::Box, p.pose.into(), p.size, c(p.color)));
                } else if let Some(p) = e.spheres.first() {
                    s.links.push(link(LinkShape::Sphere, p.pose.into(), p.size, c(p.color)));
                } else if let Some(p) = e.cylinders.first() {
                    s.links.push(link(LinkShape::Cylinder, p.pose.into(), p.size, c(p.color)));
                }
            }
        }
    }
    s
}

/// Reads a wair log: the `wair.run` record, message counts, and the typed series.
///
/// # Errors
/// [`Error::Read`] if the file cannot be read; [`Error::NotMcap`] if it is not MCAP or is
/// damaged; [`Error::NotWairLog`] if it is MCAP without wair channels or `wair.run`;
/// [`Error::Decode`] if a wair message does not match its schema. All name the file.
pub fn read_with(path: impl AsRef<Path>, opts: ReadOptions) -> Result<WairLog, Error> {
    let path = path.as_ref();
    let buf = std::fs::read(path).map_err(|source| Error::Read { path: path.to_path_buf(), source })?;
    let not_mcap = |source| Error::NotMcap { path: path.to_path_buf(), source };
    let mut log = WairLog { path: path.to_path_buf(), ..WairLog::default() };
    if !buf.starts_with(mcap::MAGIC) {
        return Err(not_mcap(mcap::McapError::BadMagic));
    }
    // A file without a footer (killed writer) is read as far as it is intact.
    let has_footer = mcap::read::footer(&buf).is_ok();
    let options = if has_footer { Default::default() } else { mcap::read::Options::IgnoreEndMagic.into() };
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
    // Pass 2, messages.
    let mut wair_channels = 0usize;
    if has_footer {
        if let Some(summary) = mcap::Summary::read(&buf).map_err(not_mcap)? {
            wair_channels = summary.channels.values().filter(|c| is_wair_channel(c)).count();
        }
    }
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
        if !is_wair_channel(&msg.channel) {
            continue;
        }
        wair_channels = wair_channels.max(1);
        let Some(topic) = Topic::from_name(&msg.channel.topic) else {
            continue;
        };
        let (t, d) = (msg.log_time, &msg.data[..]);
        match topic {
            Topic::Tf => {}
            Topic::Scene => {
                if opts.scene {
                    let u: SceneUpdate = decode(path, topic, t, d)?;
                    log.scene.get_or_insert_with(Series::default).push(t, snapshot(&u));
                }
            }
            Topic::Grf => push(&mut log.grf, path, topic, t, d)?,
            Topic::ConeUse => push(&mut log.cone_use, path, topic, t, d)?,
            Topic::Thrust => push(&mut log.thrust, path, topic, t, d)?,
            Topic::Joints => {
                let mut s: JointSample = decode(path, topic, t, d)?;
                if log.joint_names.is_empty() {
                    log.joint_names = std::mem::take(&mut s.names);
                } else {
                    s.names = Vec::new();
                }
                log.joints.get_or_insert_with(Series::default).push(t, s);
            }
            Topic::Body => push(&mut log.body, path, topic, t, d)?,
            Topic::Mpc => push(&mut log.mpc, path, topic, t, d)?,
            Topic::Plan => push(&mut log.plan, path, topic, t, d)?,
        }
    }
    if wair_channels == 0 && log.run.is_none() {
        return Err(Error::NotWairLog { path: path.to_path_buf() });
    }
    Ok(log)
}

fn is_wair_channel(c: &mcap::Channel<'_>) -> bool {
    Topic::from_name(&c.topic).is_some_and(|t| c.schema.as_ref().is_some_and(|s| s.name == t.schema_name()))
}
