//! Reading a run directory for pictures: trajectory frames from `trajectory.gsd` (on top of
//! [`axonjam_io::gsd::read_gsd_index`]), membrane frames from `membrane.pvd` and the
//! `membrane/membrane_NNNNN.vtu` files written by [`axonjam_io::vtk`], and the few config values
//! needed (`run.dt_s`, `axon.length_um`, `axon.radius_nm`).
//!
//! Coordinates are in µm. The trajectory is centred on x = 0 (HOOMD box); the membrane files
//! have x from 0 to L, so [`read_vtu`] callers shift them by −L/2 ([`RunData::membrane_at`]
//! does).

use axonjam_core::model::AxonShape;
use axonjam_core::units;
use axonjam_io::config::Config;
use axonjam_io::gsd::{read_chunk_bytes, read_gsd_index, ChunkInfo, GsdType};
use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};

fn bad(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

/// Beads of one trajectory frame (µm).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BeadFrame {
    /// `configuration/step`.
    pub step: u64,
    /// step × dt, seconds.
    pub time_s: f64,
    pub positions: Vec<[f32; 3]>,
    /// 0 anterograde, 1 retrograde.
    pub typeid: Vec<u32>,
    pub diameter: Vec<f32>,
    /// Bonded particle index pairs (each `< positions.len()`).
    pub bonds: Vec<[u32; 2]>,
    /// `log/particles/chain_id` of each bead (the low 32 bits of its mitochondrion's id);
    /// empty if the file has none.
    pub chain_id: Vec<u32>,
}

/// A GSD trajectory opened for frame-by-frame reading.
pub struct Trajectory {
    path: PathBuf,
    chunks: HashMap<(u64, String), ChunkInfo>,
    frames: u64,
}

impl Trajectory {
    pub fn open(path: &Path) -> io::Result<Self> {
        let index = read_gsd_index(path)?;
        let frames = index.frames();
        let chunks = index
            .chunks
            .into_iter()
            .map(|c| ((c.frame, c.name.clone()), c))
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            chunks,
            frames,
        })
    }

    pub fn len(&self) -> usize {
        self.frames as usize
    }

    pub fn is_empty(&self) -> bool {
        self.frames == 0
    }

    fn chunk(&self, frame: u64, name: &str) -> Option<&ChunkInfo> {
        self.chunks.get(&(frame, name.to_string()))
    }

    fn read(&self, c: &ChunkInfo, ty: GsdType, m: u32) -> io::Result<Vec<u8>> {
        if c.type_code != ty as u8 || c.m != m {
            return Err(bad(format!(
                "{}: chunk {} of frame {} has type {} × {}, expected {:?} × {m}",
                self.path.display(),
                c.name,
                c.frame,
                c.type_code,
                c.m,
                ty
            )));
        }
        read_chunk_bytes(&self.path, c)
    }

    /// The first value of a scalar chunk; an error naming the chunk if it holds none (N = 0).
    fn first<const B: usize>(&self, c: &ChunkInfo, bytes: &[u8]) -> io::Result<[u8; B]> {
        bytes
            .get(..B)
            .and_then(|b| b.try_into().ok())
            .ok_or_else(|| {
                bad(format!(
                    "{}: chunk {} of frame {} holds no value (N = {})",
                    self.path.display(),
                    c.name,
                    c.frame,
                    c.n
                ))
            })
    }

    /// A scalar count (`particles/N`, `bonds/N`); missing → frame 0's, else 0 (HOOMD rule).
    fn count(&self, frame: u64, name: &str) -> io::Result<usize> {
        match self.chunk(frame, name).or_else(|| self.chunk(0, name)) {
            None => Ok(0),
            Some(c) => {
                let b = self.read(c, GsdType::U32, 1)?;
                Ok(u32::from_le_bytes(self.first(c, &b)?) as usize)
            }
        }
    }

    /// A per-particle (or per-bond) chunk with `n` rows: this frame's, else frame 0's when its
    /// count equals `n` (HOOMD rule), else `None` (the schema default).
    fn rows(
        &self,
        frame: u64,
        name: &str,
        count_name: &str,
        n: usize,
        ty: GsdType,
        m: u32,
    ) -> io::Result<Option<Vec<u8>>> {
        let c = match self.chunk(frame, name) {
            Some(c) => Some(c),
            None if frame != 0 && self.count(0, count_name)? == n => self.chunk(0, name),
            None => None,
        };
        let Some(c) = c else { return Ok(None) };
        if c.n as usize != n {
            return Err(bad(format!(
                "{}: frame {frame}: {name} has {} rows, {count_name} = {n}",
                self.path.display(),
                c.n
            )));
        }
        self.read(c, ty, m).map(Some)
    }

    /// Frame `i` (from 0), with its time `step × dt_s`.
    pub fn frame(&self, i: usize, dt_s: f64) -> io::Result<BeadFrame> {
        let f = i as u64;
        let step = match self.chunk(f, "configuration/step") {
            Some(c) => {
                let b = self.read(c, GsdType::U64, 1)?;
                u64::from_le_bytes(self.first(c, &b)?)
            }
            None => 0,
        };
        let n = self.count(f, "particles/N")?;
        let f32s = |b: Vec<u8>| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let u32s = |b: Vec<u8>| -> Vec<u32> {
            b.chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let positions =
            match self.rows(f, "particles/position", "particles/N", n, GsdType::F32, 3)? {
                Some(b) => f32s(b)
                    .chunks_exact(3)
                    .map(|p| [p[0], p[1], p[2]])
                    .collect(),
                None => vec![[0.0; 3]; n],
            };
        let typeid = match self.rows(f, "particles/typeid", "particles/N", n, GsdType::U32, 1)? {
            Some(b) => u32s(b),
            None => vec![0; n],
        };
        let diameter =
            match self.rows(f, "particles/diameter", "particles/N", n, GsdType::F32, 1)? {
                Some(b) => f32s(b),
                None => vec![1.0; n],
            };
        let nb = self.count(f, "bonds/N")?;
        let bonds = match self.rows(f, "bonds/group", "bonds/N", nb, GsdType::U32, 2)? {
            Some(b) => u32s(b)
                .chunks_exact(2)
                .map(|g| [g[0], g[1]])
                .filter(|g| (g[0] as usize) < n && (g[1] as usize) < n)
                .collect(),
            None => Vec::new(),
        };
        let chain_id = match self.chunk(f, "log/particles/chain_id") {
            Some(c) if c.n as usize == n => u32s(self.read(c, GsdType::U32, 1)?),
            _ => Vec::new(),
        };
        Ok(BeadFrame {
            step,
            time_s: step as f64 * dt_s,
            positions,
            typeid,
            diameter,
            bonds,
            chain_id,
        })
    }
}

/// One membrane frame as written by [`axonjam_io::vtk::write_vtu`] (µm, x from 0 to L).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MembraneMesh {
    /// `TimeValue` (s), if present.
    pub time_s: Option<f64>,
    pub points: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Line cells (the actin bonds).
    pub lines: Vec<[u32; 2]>,
    /// Point data `dilation` (ρ/R(x) − 1 per node); empty if the file has none.
    pub dilation: Vec<f64>,
    /// Point data `displacement` (µm, node − rest node); empty if the file has none.
    pub displacement: Vec<[f64; 3]>,
}

/// The text inside each `<DataArray ...>...</DataArray>` with its `Name`, in file order.
fn data_arrays(text: &str) -> Vec<(String, &str)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("<DataArray") {
        rest = &rest[at..];
        let Some(head_end) = rest.find('>') else {
            break;
        };
        let head = &rest[..head_end];
        let name = head
            .split("Name=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap_or("")
            .to_string();
        let body_start = head_end + 1;
        let Some(end) = rest[body_start..].find("</DataArray>") else {
            break;
        };
        out.push((name, &rest[body_start..body_start + end]));
        rest = &rest[body_start + end..];
    }
    out
}

fn numbers<T: std::str::FromStr>(body: &str, what: &str, path: &Path) -> io::Result<Vec<T>> {
    body.split_ascii_whitespace()
        .map(|s| {
            s.parse::<T>()
                .map_err(|_| bad(format!("{}: bad number {s:?} in {what}", path.display())))
        })
        .collect()
}

/// Reads an ASCII `.vtu` membrane frame: points, triangle cells (VTK type 5) and line cells
/// (type 3); other cell types are skipped.
pub fn read_vtu(path: &Path) -> io::Result<MembraneMesh> {
    let text = std::fs::read_to_string(path)?;
    let arrays = data_arrays(&text);
    let get = |name: &str| -> io::Result<&str> {
        arrays
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| *b)
            .ok_or_else(|| bad(format!("{}: no DataArray {name}", path.display())))
    };
    let time_s = match get("TimeValue") {
        Ok(b) => numbers::<f64>(b, "TimeValue", path)?.first().copied(),
        Err(_) => None,
    };
    let xyz = numbers::<f64>(get("Points")?, "Points", path)?;
    if xyz.len() % 3 != 0 {
        return Err(bad(format!("{}: Points not in triples", path.display())));
    }
    let points: Vec<[f64; 3]> = xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let conn = numbers::<u64>(get("connectivity")?, "connectivity", path)?;
    let offsets = numbers::<u64>(get("offsets")?, "offsets", path)?;
    let types = numbers::<u8>(get("types")?, "types", path)?;
    if offsets.len() != types.len() {
        return Err(bad(format!("{}: offsets and types differ", path.display())));
    }
    let n = points.len() as u64;
    let (mut triangles, mut lines) = (Vec::new(), Vec::new());
    let mut start = 0usize;
    for (k, &end) in offsets.iter().enumerate() {
        let end = end as usize;
        if end < start || end > conn.len() {
            return Err(bad(format!("{}: bad offsets", path.display())));
        }
        let cell = &conn[start..end];
        if cell.iter().any(|&i| i >= n) {
            return Err(bad(format!("{}: cell past the points", path.display())));
        }
        match (types[k], cell.len()) {
            (5, 3) => triangles.push([cell[0] as u32, cell[1] as u32, cell[2] as u32]),
            (3, 2) => lines.push([cell[0] as u32, cell[1] as u32]),
            _ => {}
        }
        start = end;
    }
    let dilation = match get("dilation") {
        Ok(b) => numbers::<f64>(b, "dilation", path)?,
        Err(_) => Vec::new(),
    };
    let displacement: Vec<[f64; 3]> = match get("displacement") {
        Ok(b) => numbers::<f64>(b, "displacement", path)?
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect(),
        Err(_) => Vec::new(),
    };
    for (name, len) in [
        ("dilation", dilation.len()),
        ("displacement", displacement.len()),
    ] {
        if len != 0 && len != points.len() {
            return Err(bad(format!(
                "{}: {name} has {len} values for {} points",
                path.display(),
                points.len()
            )));
        }
    }
    Ok(MembraneMesh {
        time_s,
        points,
        triangles,
        lines,
        dilation,
        displacement,
    })
}

fn xml_unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// The `(timestep, file)` entries of a `.pvd` collection, files resolved against its folder.
pub fn read_pvd(path: &Path) -> io::Result<Vec<(f64, PathBuf)>> {
    let text = std::fs::read_to_string(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let attr = |tag: &str, key: &str| -> Option<String> {
        let pat = format!(" {key}=\"");
        let at = tag.find(&pat)? + pat.len();
        let end = tag[at..].find('"')?;
        Some(xml_unescape(&tag[at..at + end]))
    };
    let mut out = Vec::new();
    for tag in text.split("<DataSet").skip(1) {
        let tag = tag.split('>').next().unwrap_or("");
        let (Some(t), Some(file)) = (attr(tag, "timestep"), attr(tag, "file")) else {
            return Err(bad(format!(
                "{}: DataSet without timestep or file",
                path.display()
            )));
        };
        let t: f64 = t
            .parse()
            .map_err(|_| bad(format!("{}: bad timestep {t:?}", path.display())))?;
        out.push((t, dir.join(file)));
    }
    Ok(out)
}

/// What pictures need from a run directory. Membrane meshes are read on first use.
pub struct RunData {
    pub dir: PathBuf,
    pub dt_s: f64,
    /// Axon length L (µm).
    pub length_um: f64,
    /// Initial axon radius R0 (µm).
    pub radius_um: f64,
    /// The radius R(x)/R0 along the axon (`axon.shape`; x reduced, from the entrance).
    pub shape: AxonShape,
    pub trajectory: Trajectory,
    /// Frame times (s), `step × dt`.
    pub frame_times: Vec<f64>,
    /// Membrane frame times (s) and files, sorted by time.
    pub membrane_files: Vec<(f64, PathBuf)>,
    membrane_cache: std::cell::RefCell<HashMap<usize, std::rc::Rc<MembraneMesh>>>,
    /// Notes for the user (incomplete run, ...).
    pub notes: Vec<String>,
}

impl RunData {
    /// Opens `dir`: `config.toml`, `trajectory.gsd` (or `trajectory.gsd.part` of a run still going
    /// or killed, with a note), and `membrane.pvd` when present.
    pub fn open(dir: &Path) -> io::Result<Self> {
        let cfg_path = dir.join(axonjam_io::results::CONFIG_FILE);
        let text = std::fs::read_to_string(&cfg_path).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("{}: {e} (is this a run directory?)", cfg_path.display()),
            )
        })?;
        let cfg = Config::from_toml_str(&text)
            .map_err(|e| bad(format!("{}: {}", cfg_path.display(), e.message())))?;
        let mut notes = Vec::new();
        let gsd = dir.join("trajectory.gsd");
        let part = dir.join("trajectory.gsd.part");
        let path = if gsd.is_file() {
            gsd
        } else if part.is_file() {
            notes.push(format!(
                "{} is missing: drawing the frames of the unfinished {}",
                gsd.display(),
                part.display()
            ));
            part
        } else {
            return Err(io::Error::new(
                io::ErrorKind::NotFound,
                format!(
                    "{}: no trajectory.gsd (was the run made with --no-trajectory?)",
                    dir.display()
                ),
            ));
        };
        let trajectory = Trajectory::open(&path)?;
        let dt_s = cfg.run.dt_s;
        let mut frame_times = Vec::with_capacity(trajectory.len());
        for i in 0..trajectory.len() {
            let step = match trajectory.chunk(i as u64, "configuration/step") {
                Some(c) => {
                    let b = trajectory.read(c, GsdType::U64, 1)?;
                    u64::from_le_bytes(b[..8].try_into().unwrap())
                }
                None => 0,
            };
            frame_times.push(step as f64 * dt_s);
        }
        let pvd = dir.join("membrane.pvd");
        let mut membrane_files = if pvd.is_file() {
            read_pvd(&pvd)?
        } else {
            Vec::new()
        };
        membrane_files.retain(|(_, f)| f.is_file());
        membrane_files.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self {
            dir: dir.to_path_buf(),
            dt_s,
            length_um: cfg.axon.length_um,
            radius_um: cfg.axon.radius_nm * 1e-3,
            shape: cfg.axon_shape(),
            trajectory,
            frame_times,
            membrane_files,
            membrane_cache: Default::default(),
            notes,
        })
    }

    /// R(x) in µm at `x_um` from the axon's centre (the trajectory's coordinates, x = 0 in the
    /// middle).
    pub fn radius_at_um(&self, x_um: f64) -> f64 {
        let from_entrance = units::length_from_um(x_um + 0.5 * self.length_um);
        self.radius_um * self.shape.factor_at(from_entrance)
    }

    /// `n` points (x, R(x)) in µm evenly along the axon, in the trajectory's coordinates (two
    /// for the cylinder).
    pub fn outline_points(&self, n: usize) -> Vec<[f64; 2]> {
        let n = if self.shape == AxonShape::Cylinder {
            2
        } else {
            n.max(2)
        };
        let half = 0.5 * self.length_um;
        (0..n)
            .map(|k| {
                let x = -half + self.length_um * k as f64 / (n - 1) as f64;
                [x, self.radius_at_um(x)]
            })
            .collect()
    }

    /// The axon's shape in words: `R0 = 0.5 µm`, or the shape's radius range.
    pub fn shape_note(&self) -> String {
        if self.shape == AxonShape::Cylinder {
            return format!("at R0 = {} µm", self.radius_um);
        }
        let r: Vec<f64> = self.outline_points(401).iter().map(|p| p[1]).collect();
        let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = r.iter().copied().fold(0.0, f64::max);
        format!("R(x) from {lo:.3} to {hi:.3} µm")
    }

    pub fn has_membrane(&self) -> bool {
        !self.membrane_files.is_empty()
    }

    /// Index of the last frame at or before `t_s` (with a 1e-9 s tolerance), `None` if `t_s`
    /// is before the first frame.
    pub fn frame_at_or_before(&self, t_s: f64) -> Option<usize> {
        self.frame_times.iter().rposition(|&t| t <= t_s + 1e-9)
    }

    pub fn frame(&self, i: usize) -> io::Result<BeadFrame> {
        self.trajectory.frame(i, self.dt_s)
    }

    fn membrane_frame(&self, k: usize) -> io::Result<std::rc::Rc<MembraneMesh>> {
        if let Some(m) = self.membrane_cache.borrow().get(&k) {
            return Ok(m.clone());
        }
        let mut m = read_vtu(&self.membrane_files[k].1)?;
        let half = 0.5 * self.length_um;
        for p in &mut m.points {
            p[0] -= half;
        }
        let m = std::rc::Rc::new(m);
        self.membrane_cache.borrow_mut().insert(k, m.clone());
        Ok(m)
    }

    /// The membrane at time `t_s`, centred like the trajectory: the last membrane frame at or
    /// before `t_s`, linearly interpolated towards the next one when `t_s` lies between two
    /// frames with the same mesh. `None` without membrane frames.
    pub fn membrane_at(&self, t_s: f64) -> io::Result<Option<MembraneMesh>> {
        if self.membrane_files.is_empty() {
            return Ok(None);
        }
        let k = self
            .membrane_files
            .iter()
            .rposition(|(t, _)| *t <= t_s + 1e-9)
            .unwrap_or(0);
        let a = self.membrane_frame(k)?;
        let t0 = self.membrane_files[k].0;
        if t_s <= t0 + 1e-9 || k + 1 >= self.membrane_files.len() {
            return Ok(Some((*a).clone()));
        }
        let t1 = self.membrane_files[k + 1].0;
        let b = self.membrane_frame(k + 1)?;
        if b.points.len() != a.points.len() || b.triangles != a.triangles || t1 <= t0 {
            return Ok(Some((*a).clone()));
        }
        let w = ((t_s - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let mut m = (*a).clone();
        for (p, q) in m.points.iter_mut().zip(&b.points) {
            for d in 0..3 {
                p[d] += w * (q[d] - p[d]);
            }
        }
        m.time_s = Some(t_s);
        Ok(Some(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axonjam_core::mesh::Mesh;
    use axonjam_core::model::Model;

    /// A membrane frame written by `axonjam_io::vtk::write_vtu` reads back with its points,
    /// triangles, actin lines and point data; a frame whose dilation does not cover every point
    /// is refused with the counts.
    #[test]
    fn vtu_frames_read_back_with_their_point_data() {
        let mut mesh = Mesh::cylinder(&Model::paper().axon);
        // every node 10 % out: dilation 0.1, displacement 0.1 ρ radially
        for p in &mut mesh.nodes {
            p.y *= 1.1;
            p.z *= 1.1;
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.vtu");
        axonjam_io::vtk::write_vtu(&path, &mesh, 0.25).unwrap();
        let m = read_vtu(&path).unwrap();
        assert_eq!(m.time_s, Some(0.25));
        assert_eq!(m.points.len(), mesh.nodes.len());
        assert_eq!(m.triangles, mesh.triangles);
        assert_eq!(m.lines.len(), mesh.actin.len());
        assert_eq!(m.dilation.len(), mesh.nodes.len());
        assert!(
            m.dilation.iter().all(|d| (d - 0.1).abs() < 1e-9),
            "{:?}",
            &m.dilation[..3]
        );
        assert_eq!(m.displacement.len(), mesh.nodes.len());
        for (d, p) in m.displacement.iter().zip(&m.points) {
            let rho = (p[1] * p[1] + p[2] * p[2]).sqrt();
            let radial = (d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!(d[0].abs() < 1e-12 && (radial - rho * 0.1 / 1.1).abs() < 1e-9);
        }
        // drop the last dilation value
        let text = std::fs::read_to_string(&path).unwrap();
        let at = text.find("Name=\"dilation\"").unwrap();
        let end = at + text[at..].find("</DataArray>").unwrap();
        let body = text[..end].trim_end();
        let cut = body.rfind(char::is_whitespace).unwrap();
        let broken = format!("{}{}", &text[..cut], &text[end..]);
        std::fs::write(&path, broken).unwrap();
        let e = read_vtu(&path).unwrap_err().to_string();
        let n = mesh.nodes.len();
        assert!(
            e.contains(&format!("dilation has {} values for {n} points", n - 1)),
            "{e}"
        );
    }
}
