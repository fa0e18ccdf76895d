//! A run directory: what `axonjam run` writes.
//!
//! ```text
//! config.toml         resolved configuration (physical units; reduced values as comments)
//! timeseries.csv      one row per sample (docs/design.md columns, then extra ones)
//! chain_lengths.csv   chain-length histogram per sample, tidy: t_s, length, count
//! radius_profile.csv  deformable axon: per sample and actin period, mean and max radius (µm)
//!                     and dilation (ρ over each node's rest radius R(x), − 1)
//! trajectory.gsd      beads per frame (HOOMD schema; OVITO, freud, gsd)
//! membrane.pvd, membrane/membrane_NNNNN.{vtu,vtk}   deformable axon: membrane frames
//!                     (ParaView reads the .pvd; OVITO the .vtk, geometry only)
//! membrane.gsd        deformable axon: the same membrane frames for OVITO and the `gsd`
//!                     package, in trajectory.gsd's coordinates and box (the two overlay):
//!                     nodes as particles (type `node`) with per-node `dilation`,
//!                     `displacement` (µm) and `clamped`, actin segments as bonds (type
//!                     `actin`), triangles in the chunk `axonjam/triangles` (crate::gsd)
//! checkpoint.bin      the state to continue the run from (crate::checkpoint)
//! summary.json        written last: its presence marks a complete run
//! axonjam.lock        the lock of the process writing the run (a second one is refused; see
//!                     crate::lock)
//! ```
//!
//! Streams are written to `<name>.part` (the membrane frames to `membrane.part/` and
//! `membrane.pvd.part`) and renamed when the run completes, and `summary.json` is written
//! (atomically) after every rename, so a run that was killed or stopped never leaves a directory
//! that looks complete. At every checkpoint each stream is flushed and its length
//! recorded; [`RunWriter::resume`] cuts the streams back to those lengths and appends, so a
//! continued run writes the same bytes as one that never stopped. Every write error names the
//! file.

use crate::gsd::{GsdState, GsdWriter, MembraneFrame, TrajectoryFrame};
use crate::results::{
    LineageRow, Summary, TimeseriesRow, TrackRow, CONFIG_FILE, DENSITY_PROFILE_FILE, JAMS_FILE,
    LINEAGE_FILE, SUMMARY_FILE, TIMESERIES_FILE, TRACKS_FILE,
};
use crate::sweep::FAILED_FILE;
use crate::vtk::{MembraneFrames, MembraneFramesState};
use axonjam_core::observe;
use axonjam_core::sim::{Sample, Simulation};
use axonjam_core::units;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The checkpoint of a run ([`crate::checkpoint`]).
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// The state dumped by a run whose forces blew up.
pub const RUNAWAY_FILE: &str = "runaway_state.json";
const CHAINS_FILE: &str = "chain_lengths.csv";
const PROFILE_FILE: &str = "radius_profile.csv";
const TRAJECTORY_FILE: &str = "trajectory.gsd";
/// The membrane frames of a deformable axon as GSD (crate::gsd, "The membrane file").
pub const MEMBRANE_GSD_FILE: &str = "membrane.gsd";

/// Every file a run writes, without `.part` (each may also exist with it), lock file aside.
const RUN_FILES: [&str; 15] = [
    CONFIG_FILE,
    DENSITY_PROFILE_FILE,
    JAMS_FILE,
    SUMMARY_FILE,
    TIMESERIES_FILE,
    CHAINS_FILE,
    TRACKS_FILE,
    LINEAGE_FILE,
    PROFILE_FILE,
    TRAJECTORY_FILE,
    MEMBRANE_GSD_FILE,
    CHECKPOINT_FILE,
    RUNAWAY_FILE,
    FAILED_FILE,
    MembraneFrames::PVD_NAME,
];
/// Every folder a run writes.
const RUN_DIRS: [&str; 2] = [MembraneFrames::SUBDIR, MembraneFrames::STAGED_SUBDIR];

/// What a directory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirState {
    /// No directory, or none of a run's files.
    NoRun,
    /// Some of a run's files, no `summary.json`: killed, stopped, failed or being written.
    Partial,
    /// `summary.json`.
    Complete,
}

fn with_part(name: &str) -> String {
    format!("{name}.part")
}

/// What `dir` holds.
pub fn dir_state(dir: &Path) -> DirState {
    if dir.join(SUMMARY_FILE).exists() {
        return DirState::Complete;
    }
    let any = RUN_FILES
        .iter()
        .flat_map(|n| [n.to_string(), with_part(n)])
        .chain(RUN_DIRS.iter().map(|d| d.to_string()))
        .any(|n| dir.join(n).symlink_metadata().is_ok());
    if any {
        DirState::Partial
    } else {
        DirState::NoRun
    }
}

/// Removes every file and folder of a run from `dir` (other files stay), so that no file of an
/// older run survives into the next one.
pub fn clear_run(dir: &Path) -> io::Result<()> {
    let named = |p: &Path, e: io::Error| {
        io::Error::new(e.kind(), format!("cannot remove {}: {e}", p.display()))
    };
    for name in RUN_FILES.iter().flat_map(|n| [n.to_string(), with_part(n)]) {
        let p = dir.join(name);
        if p.symlink_metadata().is_ok() {
            fs::remove_file(&p).map_err(|e| named(&p, e))?;
        }
    }
    for name in RUN_DIRS {
        let p = dir.join(name);
        if p.symlink_metadata().is_ok() {
            fs::remove_dir_all(&p).map_err(|e| named(&p, e))?;
        }
    }
    Ok(())
}

fn part(dir: &Path, name: &str) -> PathBuf {
    dir.join(with_part(name))
}

/// An error of a write to `path`, naming it.
fn write_error(path: &Path, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()))
}

/// A CSV stream written to `<name>.part`.
struct CsvStream {
    name: &'static str,
    path: PathBuf,
    w: csv::Writer<BufWriter<File>>,
}

impl CsvStream {
    fn writer(file: File) -> csv::Writer<BufWriter<File>> {
        csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(BufWriter::new(file))
    }

    /// A new stream (truncating any old `.part`) starting with the `header` row.
    fn create<T: AsRef<[u8]>>(dir: &Path, name: &'static str, header: &[T]) -> io::Result<Self> {
        let path = part(dir, name);
        let file = File::create(&path).map_err(|e| write_error(&path, e))?;
        let mut s = Self {
            name,
            w: Self::writer(file),
            path,
        };
        s.record(header)?;
        Ok(s)
    }

    /// The stream `<name>.part` cut back to `offset` bytes, appending.
    fn resume(dir: &Path, name: &'static str, offset: u64) -> io::Result<Self> {
        let path = part(dir, name);
        let mut file = OpenOptions::new().write(true).open(&path).map_err(|e| {
            io::Error::new(e.kind(), format!("cannot open {}: {e}", path.display()))
        })?;
        let len = file.metadata().map_err(|e| write_error(&path, e))?.len();
        if len < offset {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{} has {len} bytes, fewer than the {offset} of the checkpoint",
                    path.display()
                ),
            ));
        }
        file.set_len(offset).map_err(|e| write_error(&path, e))?;
        file.seek(SeekFrom::End(0))
            .map_err(|e| write_error(&path, e))?;
        Ok(Self {
            name,
            w: Self::writer(file),
            path,
        })
    }

    fn csv_error(&self, e: csv::Error) -> io::Error {
        match e.into_kind() {
            csv::ErrorKind::Io(e) => write_error(&self.path, e),
            other => write_error(&self.path, io::Error::other(format!("{other:?}"))),
        }
    }

    fn record<I, T>(&mut self, row: I) -> io::Result<()>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        self.w.write_record(row).map_err(|e| self.csv_error(e))
    }

    fn serialize<S: Serialize>(&mut self, row: S) -> io::Result<()> {
        self.w.serialize(row).map_err(|e| self.csv_error(e))
    }

    /// Flushes to the OS (enough for a process that is killed later) and, with `sync`, to the
    /// disk; returns the stream's length.
    fn flush(&mut self, sync: bool) -> io::Result<u64> {
        self.w.flush().map_err(|e| write_error(&self.path, e))?;
        let file = self.w.get_ref().get_ref();
        if sync {
            file.sync_data().map_err(|e| write_error(&self.path, e))?;
        }
        Ok(file
            .metadata()
            .map_err(|e| write_error(&self.path, e))?
            .len())
    }
}

/// What a checkpoint keeps of a [`RunWriter`]: the observer state (the samples kept for the
/// summary, the frame count, the GSD index, the membrane frames listed) and the length of each
/// stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WriterState {
    samples: Vec<Sample>,
    frames: u64,
    streams: Vec<(String, u64)>,
    gsd: Option<GsdState>,
    membrane: Option<MembraneFramesState>,
    membrane_gsd: Option<GsdState>,
}

impl WriterState {
    /// Whether the run writes a trajectory.
    pub fn trajectory(&self) -> bool {
        self.gsd.is_some()
    }
}

/// The file writers of one run.
pub struct RunWriter {
    dir: PathBuf,
    timeseries: CsvStream,
    chains: CsvStream,
    profile: Option<CsvStream>,
    tracks: CsvStream,
    lineage: CsvStream,
    gsd: Option<GsdWriter>,
    membrane: Option<MembraneFrames>,
    membrane_gsd: Option<GsdWriter>,
    samples: Vec<Sample>,
    frames: u64,
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.part",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)
}

/// Reads a JSON file into `T`; errors name the file.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> io::Result<T> {
    let text = fs::read_to_string(path)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: {e}", path.display()),
        )
    })
}

/// Writes `config.toml` of a run (atomically), naming the file in errors.
pub fn write_config(dir: &Path, resolved_config: &str) -> io::Result<()> {
    let path = dir.join(CONFIG_FILE);
    write_atomic(&path, resolved_config.as_bytes()).map_err(|e| write_error(&path, e))
}

impl RunWriter {
    /// Starts the run's files in `dir` (which holds no run; see [`clear_run`]) and writes
    /// `config.toml`. `trajectory`: whether to write `trajectory.gsd`; membrane frames are
    /// written for a deformable axon.
    pub fn create(
        dir: &Path,
        resolved_config: &str,
        deformable: bool,
        trajectory: bool,
    ) -> io::Result<Self> {
        fs::create_dir_all(dir).map_err(|e| {
            io::Error::new(e.kind(), format!("cannot create {}: {e}", dir.display()))
        })?;
        let stale = dir.join(SUMMARY_FILE);
        if stale.exists() {
            fs::remove_file(&stale)?;
        }
        write_config(dir, resolved_config)?;
        let timeseries = CsvStream::create(dir, TIMESERIES_FILE, &TimeseriesRow::columns())?;
        let chains = CsvStream::create(dir, CHAINS_FILE, &["t_s", "length", "count"])?;
        let tracks = CsvStream::create(dir, TRACKS_FILE, &TrackRow::columns())?;
        let lineage = CsvStream::create(dir, LINEAGE_FILE, &LineageRow::columns())?;
        let profile = if deformable {
            Some(CsvStream::create(
                dir,
                PROFILE_FILE,
                &[
                    "t_s",
                    "x_um",
                    "mean_radius_um",
                    "max_radius_um",
                    "mean_dilation",
                    "max_dilation",
                ],
            )?)
        } else {
            None
        };
        let gsd = if trajectory {
            let path = dir.join(TRAJECTORY_FILE);
            Some(
                GsdWriter::create(&path)
                    .map_err(|e| write_error(&part(dir, TRAJECTORY_FILE), e))?,
            )
        } else {
            None
        };
        let membrane = if deformable {
            Some(MembraneFrames::staged(dir).map_err(|e| {
                io::Error::new(e.kind(), format!("cannot start the membrane frames: {e}"))
            })?)
        } else {
            None
        };
        let membrane_gsd = if deformable {
            Some(
                GsdWriter::create(&dir.join(MEMBRANE_GSD_FILE))
                    .map_err(|e| write_error(&part(dir, MEMBRANE_GSD_FILE), e))?,
            )
        } else {
            None
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            timeseries,
            chains,
            profile,
            tracks,
            lineage,
            gsd,
            membrane,
            membrane_gsd,
            samples: Vec::new(),
            frames: 0,
        })
    }

    /// Continues the streams of `dir` from `state` (a checkpoint's): each is cut back to its
    /// recorded length, so what is written next follows exactly what the checkpoint saw.
    pub fn resume(dir: &Path, state: WriterState) -> io::Result<Self> {
        let offset = |name: &str| {
            state
                .streams
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, o)| *o)
        };
        let missing = |name: &str| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: the checkpoint has no length for {name}", dir.display()),
            )
        };
        let stream = |name: &'static str| -> io::Result<CsvStream> {
            CsvStream::resume(dir, name, offset(name).ok_or_else(|| missing(name))?)
        };
        let timeseries = stream(TIMESERIES_FILE)?;
        let chains = stream(CHAINS_FILE)?;
        let tracks = stream(TRACKS_FILE)?;
        let lineage = stream(LINEAGE_FILE)?;
        let profile = match offset(PROFILE_FILE) {
            Some(o) => Some(CsvStream::resume(dir, PROFILE_FILE, o)?),
            None => None,
        };
        let gsd = match state.gsd {
            Some(g) => Some(
                GsdWriter::resume(&dir.join(TRAJECTORY_FILE), g)
                    .map_err(|e| write_error(&part(dir, TRAJECTORY_FILE), e))?,
            ),
            None => None,
        };
        let membrane = match state.membrane {
            Some(m) => Some(MembraneFrames::resume(dir, m).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot continue the membrane frames: {e}"),
                )
            })?),
            None => None,
        };
        let membrane_gsd = match state.membrane_gsd {
            Some(g) => Some(
                GsdWriter::resume(&dir.join(MEMBRANE_GSD_FILE), g)
                    .map_err(|e| write_error(&part(dir, MEMBRANE_GSD_FILE), e))?,
            ),
            None => None,
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            timeseries,
            chains,
            profile,
            tracks,
            lineage,
            gsd,
            membrane,
            membrane_gsd,
            samples: state.samples,
            frames: state.frames,
        })
    }

    /// Turns the finished files of the complete run in `dir` back into `.part` streams (removing
    /// `summary.json` first), so that [`resume`](Self::resume) can continue it.
    pub fn reopen(dir: &Path) -> io::Result<()> {
        let summary = dir.join(SUMMARY_FILE);
        if summary.exists() {
            fs::remove_file(&summary).map_err(|e| write_error(&summary, e))?;
        }
        for name in [
            TIMESERIES_FILE,
            CHAINS_FILE,
            PROFILE_FILE,
            TRACKS_FILE,
            LINEAGE_FILE,
            TRAJECTORY_FILE,
            MEMBRANE_GSD_FILE,
        ] {
            let p = dir.join(name);
            if p.exists() {
                fs::rename(&p, part(dir, name)).map_err(|e| write_error(&p, e))?;
            }
        }
        MembraneFrames::unfinish(dir).map_err(|e| {
            io::Error::new(e.kind(), format!("cannot reopen the membrane frames: {e}"))
        })
    }

    /// The CSV streams of the run, in file order.
    fn csv_streams(&mut self) -> impl Iterator<Item = &mut CsvStream> {
        [
            Some(&mut self.timeseries),
            Some(&mut self.chains),
            self.profile.as_mut(),
            Some(&mut self.tracks),
            Some(&mut self.lineage),
        ]
        .into_iter()
        .flatten()
    }

    /// Flushes every stream to the OS and returns the state a checkpoint keeps. The streams are
    /// not synced to the disk (an fsync per stream would cost more than the checkpoint): a
    /// killed process loses nothing flushed, and after a power cut a stream shorter than its
    /// checkpoint is refused by [`resume`](Self::resume).
    pub fn checkpoint_state(&mut self) -> io::Result<WriterState> {
        let mut streams = Vec::new();
        for s in self.csv_streams() {
            streams.push((s.name.to_string(), s.flush(false)?));
        }
        Ok(WriterState {
            samples: self.samples.clone(),
            frames: self.frames,
            streams,
            gsd: self.gsd.as_ref().map(GsdWriter::state),
            membrane: self.membrane.as_ref().map(MembraneFrames::state),
            membrane_gsd: self.membrane_gsd.as_ref().map(GsdWriter::state),
        })
    }

    /// Flushes `tracks.csv.part` and returns its path (to read the tracks back before the run
    /// ends, for the summary).
    pub fn flush_tracks(&mut self) -> io::Result<PathBuf> {
        self.tracks.flush(false)?;
        Ok(self.tracks.path.clone())
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Records the observables of `sim` now.
    pub fn sample(&mut self, sim: &Simulation) -> io::Result<()> {
        let s = sim.sample();
        self.timeseries.serialize(TimeseriesRow::of(&s))?;
        let max_len = sim
            .mito
            .chains
            .iter()
            .map(|c| c.beads.len())
            .max()
            .unwrap_or(1);
        for (k, &count) in observe::chain_length_histogram(&sim.mito, max_len)
            .iter()
            .enumerate()
        {
            if count > 0 {
                self.chains.record([
                    format!("{:.6}", s.t),
                    (k + 1).to_string(),
                    count.to_string(),
                ])?;
            }
        }
        if let Some(w) = &mut self.profile {
            let um = units::length_to_um;
            for b in observe::radius_profile(&sim.mesh, sim.model.axon.actin_ring_every) {
                w.record([
                    format!("{:.6}", s.t),
                    format!("{:.6}", um(b.x)),
                    format!("{:.6}", um(b.mean_radius)),
                    format!("{:.6}", um(b.max_radius)),
                    format!("{:.6e}", b.mean_dilation),
                    format!("{:.6e}", b.max_dilation),
                ])?;
            }
        }
        self.samples.push(s);
        Ok(())
    }

    /// Writes a trajectory frame, the tracks' rows of this frame (`tracks.csv`, written with or
    /// without a trajectory file) and the identity changes since the last frame
    /// (`lineage.csv`), draining them from `sim`.
    pub fn frame(&mut self, sim: &mut Simulation) -> io::Result<()> {
        let t = units::time_to_s(sim.time);
        for e in sim.mito.drain_events() {
            self.lineage.serialize(LineageRow::of(t, &e))?;
        }
        for row in TrackRow::of(sim) {
            self.tracks.serialize(row)?;
        }
        if let Some(gsd) = &mut self.gsd {
            let frame = TrajectoryBuffers::of(sim);
            gsd.write_frame(&frame.view(sim.step))
                .map_err(|e| write_error(gsd.part_path(), e))?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes a membrane frame (deformable axon; no-op otherwise): the VTK files and a frame
    /// of `membrane.gsd`.
    pub fn membrane_frame(&mut self, sim: &Simulation) -> io::Result<()> {
        let t = units::time_to_s(sim.time);
        if let Some(m) = &mut self.membrane {
            m.write(&sim.mesh, t)?;
        }
        if let Some(gsd) = &mut self.membrane_gsd {
            let frame = MembraneBuffers::of(sim);
            gsd.write_membrane_frame(&frame.view(sim.step, t))
                .map_err(|e| write_error(gsd.part_path(), e))?;
        }
        Ok(())
    }

    /// The samples recorded so far.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The trajectory frames recorded so far (counted without a trajectory file too).
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Finishes every stream, renames them into place, then writes `summary`
    /// (`summary.json`).
    pub fn finish(mut self, summary: &Summary) -> io::Result<()> {
        let mut names = Vec::new();
        for s in self.csv_streams() {
            s.flush(true)?;
            names.push(s.name);
        }
        for g in [self.gsd.take(), self.membrane_gsd.take()]
            .into_iter()
            .flatten()
        {
            let p = g.part_path().to_path_buf();
            g.finish().map_err(|e| write_error(&p, e))?;
        }
        for name in names {
            let p = part(&self.dir, name);
            fs::rename(&p, self.dir.join(name)).map_err(|e| write_error(&p, e))?;
        }
        if let Some(m) = self.membrane.take() {
            m.finish().map_err(|e| {
                io::Error::new(e.kind(), format!("cannot finish the membrane frames: {e}"))
            })?;
        }
        let path = self.dir.join(SUMMARY_FILE);
        summary.write(&self.dir).map_err(|e| write_error(&path, e))
    }
}

/// Per-frame arrays in the trajectory's units: µm, with the axon centred on the origin along x
/// (HOOMD boxes are centred), box Lx = L, Ly = Lz = 4 R0 (room for a dilated axon).
pub struct TrajectoryBuffers {
    pub positions: Vec<[f32; 3]>,
    pub typeid: Vec<u32>,
    pub diameter: Vec<f32>,
    pub bonds: Vec<[u32; 2]>,
    pub bond_typeid: Vec<u32>,
    pub chain_id: Vec<u32>,
    pub direction: Vec<i8>,
    pub box_: [f32; 6],
}

/// The HOOMD box of `trajectory.gsd` and `membrane.gsd`: Lx = L, Ly = Lz = 4 R0 (µm).
fn trajectory_box(sim: &Simulation) -> [f32; 6] {
    let um = |x: f64| units::length_to_um(x) as f32;
    let r = um(4.0 * sim.model.axon.radius);
    [um(sim.model.axon.length), r, r, 0.0, 0.0, 0.0]
}

/// Per-frame arrays of `membrane.gsd` in the trajectory's coordinates (µm, axon centred on the
/// origin along x, the same box), so that the two files overlay: node positions, displacement
/// from the rest node (µm), dilation ([`observe::dilation`]), clamped flags, actin segments
/// (`mesh.actin` order, as in the VTK frames) and triangles. Each node is drawn with a diameter
/// of half the mean rest length of the spectrin bonds (0.1 R0 without spectrin).
pub struct MembraneBuffers {
    pub positions: Vec<[f32; 3]>,
    pub diameter: Vec<f32>,
    pub clamped: Vec<u8>,
    pub bonds: Vec<[u32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    pub dilation: Vec<f32>,
    pub displacement: Vec<[f32; 3]>,
    pub box_: [f32; 6],
}

impl MembraneBuffers {
    pub fn of(sim: &Simulation) -> Self {
        let um = |x: f64| units::length_to_um(x) as f32;
        let half = 0.5 * sim.model.axon.length;
        let mesh = &sim.mesh;
        let n = mesh.nodes.len();
        let spectrin = &mesh.spectrin;
        let size = if spectrin.is_empty() {
            0.1 * mesh.radius0
        } else {
            0.5 * spectrin.iter().map(|b| b.rest).sum::<f64>() / spectrin.len() as f64
        };
        Self {
            positions: mesh
                .nodes
                .iter()
                .map(|p| [um(p.x - half), um(p.y), um(p.z)])
                .collect(),
            diameter: vec![um(size); n],
            clamped: mesh.clamped.iter().map(|&c| u8::from(c)).collect(),
            bonds: mesh.actin.iter().map(|b| [b.i, b.j]).collect(),
            triangles: mesh.triangles.clone(),
            dilation: (0..n).map(|i| observe::dilation(mesh, i) as f32).collect(),
            displacement: mesh
                .nodes
                .iter()
                .zip(&mesh.rest_nodes)
                .map(|(p, r)| {
                    let d = *p - *r;
                    [um(d.x), um(d.y), um(d.z)]
                })
                .collect(),
            box_: trajectory_box(sim),
        }
    }

    pub fn view(&self, step: u64, time_s: f64) -> MembraneFrame<'_> {
        MembraneFrame {
            step,
            time_s,
            box_: self.box_,
            positions: &self.positions,
            diameter: &self.diameter,
            clamped: &self.clamped,
            bonds: &self.bonds,
            triangles: &self.triangles,
            dilation: &self.dilation,
            displacement: &self.displacement,
        }
    }
}

pub const TYPE_NAMES: [&str; 2] = ["anterograde", "retrograde"];
pub const BOND_TYPE_NAMES: [&str; 1] = ["mitochondrion"];

impl TrajectoryBuffers {
    pub fn of(sim: &Simulation) -> Self {
        let um = |x: f64| units::length_to_um(x) as f32;
        let half = 0.5 * sim.model.axon.length;
        let m = &sim.mito;
        let n = m.n_beads();
        let chain_id = (0..n)
            .map(|i| m.chains[m.chain_of[i] as usize].id as u32)
            .collect();
        Self {
            positions: m
                .pos
                .iter()
                .map(|p| [um(p.x - half), um(p.y), um(p.z)])
                .collect(),
            typeid: m.direction.iter().map(|d| d.type_id()).collect(),
            diameter: vec![um(2.0 * sim.model.force.r_m); n],
            bonds: m.bonds.clone(),
            bond_typeid: vec![0; m.bonds.len()],
            chain_id,
            direction: m.direction.iter().map(|d| d.as_i8()).collect(),
            box_: trajectory_box(sim),
        }
    }

    pub fn view(&self, step: u64) -> TrajectoryFrame<'_> {
        TrajectoryFrame {
            step,
            box_: self.box_,
            type_names: &TYPE_NAMES,
            positions: &self.positions,
            typeid: &self.typeid,
            diameter: &self.diameter,
            bonds: &self.bonds,
            bond_typeid: &self.bond_typeid,
            bond_type_names: &BOND_TYPE_NAMES,
            chain_id: &self.chain_id,
            direction: &self.direction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stream on a full disk (/dev/full): the first write that reaches the file fails and
    /// names it; nothing complete-looking is left.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_is_reported_at_the_first_write_with_the_file() {
        for name in [
            "trajectory.gsd.part",
            "timeseries.csv.part",
            "chain_lengths.csv.part",
        ] {
            let dir = tempfile::tempdir().unwrap();
            std::os::unix::fs::symlink("/dev/full", dir.path().join(name)).unwrap();
            let sim = Simulation::new(axonjam_core::model::Model::paper()).unwrap();
            let e = RunWriter::create(dir.path(), "x", false, true)
                .and_then(|mut w| {
                    w.sample(&sim)?;
                    w.checkpoint_state().map(|_| ())
                })
                .unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("cannot write {}", dir.path().join(name).display())),
                "{msg}"
            );
            assert!(msg.contains("No space left on device"), "{msg}");
            assert!(!dir.path().join(SUMMARY_FILE).exists());
            assert!(!dir.path().join(TIMESERIES_FILE).exists());
        }
    }

    #[test]
    fn dir_state_and_clear_run() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        assert_eq!(dir_state(d), DirState::NoRun);
        fs::write(d.join("notes.txt"), "mine").unwrap();
        assert_eq!(dir_state(d), DirState::NoRun);
        fs::write(d.join("timeseries.csv.part"), "").unwrap();
        fs::write(d.join("membrane.gsd.part"), "").unwrap();
        fs::create_dir(d.join("membrane.part")).unwrap();
        fs::write(d.join("membrane.part/membrane_00000.vtu"), "").unwrap();
        assert_eq!(dir_state(d), DirState::Partial);
        fs::write(d.join(SUMMARY_FILE), "{}").unwrap();
        assert_eq!(dir_state(d), DirState::Complete);
        clear_run(d).unwrap();
        assert_eq!(dir_state(d), DirState::NoRun);
        let left: Vec<_> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["notes.txt"]);
    }
}
