//! A run directory: what `axonjam run` writes.
//!
//! ```text
//! config.toml         resolved configuration (physical units; reduced values as comments)
//! timeseries.csv      one row per sample (docs/design.md columns, then extra ones)
//! chain_lengths.csv   chain-length histogram per sample, tidy: t_s, length, count
//! radius_profile.csv  deformable axon: per sample and actin period, mean and max radius (µm)
//! trajectory.gsd      beads per frame (HOOMD schema; OVITO, freud, gsd)
//! membrane.pvd, membrane/membrane_NNNNN.{vtu,vtk}   deformable axon: membrane frames
//! summary.json        written last: its presence marks a complete run
//! ```
//!
//! Streams are written to `<name>.part` and renamed when the run completes, and `summary.json` is
//! written (atomically) after every rename, so a killed run never leaves a directory that looks
//! complete.

use crate::gsd::{GsdWriter, TrajectoryFrame};
use crate::results::{Summary, TimeseriesRow, CONFIG_FILE, SUMMARY_FILE, TIMESERIES_FILE};
use crate::vtk::MembraneFrames;
use axonjam_core::observe;
use axonjam_core::sim::{Sample, Simulation};
use axonjam_core::units;
use serde::de::DeserializeOwned;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The file writers of one run.
pub struct RunWriter {
    dir: PathBuf,
    timeseries: csv::Writer<BufWriter<File>>,
    chains: csv::Writer<BufWriter<File>>,
    profile: Option<csv::Writer<BufWriter<File>>>,
    gsd: Option<GsdWriter>,
    membrane: Option<MembraneFrames>,
    samples: Vec<Sample>,
    frames: u64,
    part_files: Vec<&'static str>,
}

fn part(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.part"))
}

/// A CSV stream to `<name>.part`; its header is written with `write_record` before the rows.
fn csv_part(dir: &Path, name: &str) -> io::Result<csv::Writer<BufWriter<File>>> {
    Ok(csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(BufWriter::new(File::create(part(dir, name))?)))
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

fn csv_err(e: csv::Error) -> io::Error {
    io::Error::other(e)
}

impl RunWriter {
    /// Creates `dir` (which must not hold a complete run) and writes `config.toml`.
    /// `trajectory`: whether to write `trajectory.gsd`; membrane frames are written for a
    /// deformable axon.
    pub fn create(
        dir: &Path,
        resolved_config: &str,
        deformable: bool,
        trajectory: bool,
    ) -> io::Result<Self> {
        fs::create_dir_all(dir)?;
        let stale = dir.join(SUMMARY_FILE);
        if stale.exists() {
            fs::remove_file(&stale)?;
        }
        write_atomic(&dir.join(CONFIG_FILE), resolved_config.as_bytes())?;
        let mut timeseries = csv_part(dir, TIMESERIES_FILE)?;
        timeseries
            .write_record(TimeseriesRow::columns())
            .map_err(csv_err)?;
        let mut chains = csv_part(dir, "chain_lengths.csv")?;
        chains
            .write_record(["t_s", "length", "count"])
            .map_err(csv_err)?;
        let mut part_files = vec![TIMESERIES_FILE, "chain_lengths.csv"];
        let profile = if deformable {
            let mut w = csv_part(dir, "radius_profile.csv")?;
            w.write_record(["t_s", "x_um", "mean_radius_um", "max_radius_um"])
                .map_err(csv_err)?;
            part_files.push("radius_profile.csv");
            Some(w)
        } else {
            None
        };
        let gsd = if trajectory {
            Some(GsdWriter::create(&dir.join("trajectory.gsd"))?)
        } else {
            None
        };
        let membrane = if deformable {
            Some(MembraneFrames::new(dir)?)
        } else {
            None
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            timeseries,
            chains,
            profile,
            gsd,
            membrane,
            samples: Vec::new(),
            frames: 0,
            part_files,
        })
    }

    /// Records the observables of `sim` now.
    pub fn sample(&mut self, sim: &Simulation) -> io::Result<()> {
        let s = sim.sample();
        self.timeseries
            .serialize(TimeseriesRow::of(&s))
            .map_err(csv_err)?;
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
                self.chains
                    .write_record([
                        format!("{:.6}", s.t),
                        (k + 1).to_string(),
                        count.to_string(),
                    ])
                    .map_err(csv_err)?;
            }
        }
        if let Some(w) = &mut self.profile {
            let um = units::length_to_um;
            for (x, mean, max) in
                observe::radius_profile(&sim.mesh, sim.model.axon.actin_ring_every)
            {
                w.write_record([
                    format!("{:.6}", s.t),
                    format!("{:.6}", um(x)),
                    format!("{:.6}", um(mean)),
                    format!("{:.6}", um(max)),
                ])
                .map_err(csv_err)?;
            }
        }
        self.samples.push(s);
        Ok(())
    }

    /// Writes a trajectory frame.
    pub fn frame(&mut self, sim: &Simulation) -> io::Result<()> {
        if let Some(gsd) = &mut self.gsd {
            let frame = TrajectoryBuffers::of(sim);
            gsd.write_frame(&frame.view(sim.step))?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes a membrane frame (deformable axon; no-op otherwise).
    pub fn membrane_frame(&mut self, sim: &Simulation) -> io::Result<()> {
        if let Some(m) = &mut self.membrane {
            m.write(&sim.mesh, units::time_to_s(sim.time))?;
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
        self.timeseries.flush()?;
        self.chains.flush()?;
        if let Some(w) = &mut self.profile {
            w.flush()?;
        }
        if let Some(g) = self.gsd.take() {
            g.finish()?;
        }
        for name in &self.part_files {
            let p = part(&self.dir, name);
            File::open(&p)?.sync_all()?;
            fs::rename(&p, self.dir.join(name))?;
        }
        summary.write(&self.dir)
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
            box_: [
                um(sim.model.axon.length),
                um(4.0 * sim.model.axon.radius),
                um(4.0 * sim.model.axon.radius),
                0.0,
                0.0,
                0.0,
            ],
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
