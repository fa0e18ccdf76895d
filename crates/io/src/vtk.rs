//! Membrane frames for ParaView (XML `.vtu` + `.pvd`) and OVITO (legacy VTK ASCII).
//!
//! Every frame holds the membrane's nodes, its triangles and its actin bonds, with
//!
//! - point data `displacement` (vector, µm: node − rest node), `dilation` (scalar, ρ/R(x) − 1
//!   with ρ = √(y² + z²), x being the axon axis, and R(x) the node's rest radius: R0 on the
//!   cylinder, [`axonjam_core::observe::dilation`]) and `clamped` (0/1);
//! - cell data `kind` (0 = membrane triangle, 1 = actin bond).
//!
//! **Units:** positions and displacements are written in µm (reduced length × 0.5, see
//! [`axonjam_core::units::length_to_um`]); the time of a frame is in seconds. Numbers are ASCII,
//! written with enough digits to round-trip an `f64`; non-finite values are written as `nan`,
//! `inf`, `-inf`.
//!
//! **Atomicity:** each file is written to `<path>.part`, flushed and synced, then renamed over
//! `<path>`, so a reader never sees a half-written frame. The `.pvd` collection is rewritten the
//! same way after each frame, so it only ever lists complete frames.
//!
//! **Cell order.** In the `.vtu` the cells are the triangles (in `mesh.triangles` order) followed
//! by the actin bonds (in `mesh.actin` order). The legacy file is `DATASET POLYDATA` with
//! `POLYGONS` written right after `POINTS` (OVITO's importer requires exactly that order and
//! ignores everything after the polygons) and `LINES` after them; but VTK numbers polydata cells
//! verts → lines → polys → strips whatever the file order, so the legacy `CELL_DATA` lists the
//! actin bonds first and the triangles second.
//!
//! Readers: ParaView reads the `.pvd`/`.vtu` and the legacy file; OVITO reads only the legacy
//! file (ASCII, one point per line; the triangles become a surface mesh, the rest is ignored);
//! meshio 5.3 reads the `.vtu` but not legacy `POLYDATA` (only `UNSTRUCTURED_GRID` and the
//! structured types).

use axonjam_core::mesh::Mesh;
use axonjam_core::units::length_to_um;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// VTK cell type of a triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK cell type of a line segment.
pub const VTK_LINE: u8 = 3;
/// Cell data `kind` of a membrane triangle.
pub const KIND_TRIANGLE: u8 = 0;
/// Cell data `kind` of an actin bond.
pub const KIND_ACTIN: u8 = 1;

/// Writes `mesh` as one XML VTK UnstructuredGrid (ASCII) to `path`, atomically. The frame time
/// `time_s` (seconds) is stored as the `TimeValue` field data that ParaView uses.
pub fn write_vtu(path: impl AsRef<Path>, mesh: &Mesh, time_s: f64) -> io::Result<()> {
    check_mesh(mesh)?;
    write_atomically(path.as_ref(), |w| vtu_body(w, mesh, time_s))
}

/// Writes `mesh` as legacy VTK (`# vtk DataFile Version 3.0`, ASCII, `DATASET POLYDATA`) to
/// `path`, atomically: one point per line, `POLYGONS` (the triangles) then `LINES` (the actin
/// bonds), then `POINT_DATA` (`VECTORS displacement`, `SCALARS dilation`, and `clamped` as a
/// `FIELD` array) and `CELL_DATA` (`SCALARS kind`, actin bonds first; see the module notes). The
/// time is in the title line.
pub fn write_legacy_vtk(path: impl AsRef<Path>, mesh: &Mesh, time_s: f64) -> io::Result<()> {
    check_mesh(mesh)?;
    write_atomically(path.as_ref(), |w| legacy_body(w, mesh, time_s))
}

/// One data set of a `.pvd` collection: its time (s) and its path relative to the `.pvd`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PvdEntry {
    pub timestep: f64,
    pub file: String,
}

/// A ParaView `.pvd` collection file, rewritten atomically whenever a data set is added.
#[derive(Debug)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl PvdWriter {
    /// Starts a collection at `path` and writes it (empty) at once, replacing any older file.
    pub fn create(path: impl Into<PathBuf>) -> io::Result<Self> {
        let writer = Self {
            path: path.into(),
            entries: Vec::new(),
        };
        writer.rewrite()?;
        Ok(writer)
    }

    /// Adds the data set `file` (relative to the `.pvd`'s directory; `/`-separated) at time
    /// `time_s` and rewrites the collection. Call it only once `file` is complete.
    pub fn push(&mut self, time_s: f64, file: impl Into<String>) -> io::Result<()> {
        self.entries.push(PvdEntry {
            timestep: time_s,
            file: file.into(),
        });
        if let Err(e) = self.rewrite() {
            self.entries.pop();
            return Err(e);
        }
        Ok(())
    }

    /// A collection at `path` listing `entries`, written at once (replacing any older file).
    pub fn with_entries(path: impl Into<PathBuf>, entries: Vec<PvdEntry>) -> io::Result<Self> {
        let writer = Self {
            path: path.into(),
            entries,
        };
        writer.rewrite()?;
        Ok(writer)
    }

    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn rewrite(&self) -> io::Result<()> {
        write_atomically(&self.path, |w| {
            writeln!(w, "<?xml version=\"1.0\"?>")?;
            writeln!(
                w,
                "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            )?;
            writeln!(w, "  <Collection>")?;
            for e in &self.entries {
                writeln!(
                    w,
                    "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                    Num(e.timestep),
                    xml_escape(&e.file)
                )?;
            }
            writeln!(w, "  </Collection>")?;
            writeln!(w, "</VTKFile>")
        })
    }
}

/// Writes numbered membrane frames into a run directory:
/// `membrane/membrane_{i:05}.vtu` and `membrane/membrane_{i:05}.vtk` for frame i (from 0), and
/// the collection `membrane.pvd` (listing the `.vtu` files) beside the `membrane/` folder.
///
/// [`MembraneFrames::staged`] writes the same files under `.part` names (`membrane.part/`,
/// `membrane.pvd.part`) until [`MembraneFrames::finish`] renames them, so that the frames of a
/// run that has not finished never look like a complete series.
#[derive(Debug)]
pub struct MembraneFrames {
    frames_dir: PathBuf,
    pvd: PvdWriter,
    next: usize,
    /// Staged: the run directory (where `finish` moves the files).
    staged: Option<PathBuf>,
}

/// What a checkpoint keeps of [`MembraneFrames`]: the frames written and the collection's
/// entries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MembraneFramesState {
    next: usize,
    entries: Vec<PvdEntry>,
}

impl MembraneFrames {
    /// Sub-directory of the run directory holding the frames.
    pub const SUBDIR: &'static str = "membrane";
    /// Name of the collection file in the run directory.
    pub const PVD_NAME: &'static str = "membrane.pvd";

    /// Creates `run_dir/membrane/` (and `run_dir`) if needed and starts an empty
    /// `run_dir/membrane.pvd`. Older frame files in the folder are left alone but not listed;
    /// they are overwritten as frames with the same numbers are written.
    pub fn new(run_dir: impl AsRef<Path>) -> io::Result<Self> {
        let run_dir = run_dir.as_ref();
        let frames_dir = run_dir.join(Self::SUBDIR);
        fs::create_dir_all(&frames_dir)?;
        let pvd = PvdWriter::create(run_dir.join(Self::PVD_NAME))?;
        Ok(Self {
            frames_dir,
            pvd,
            next: 0,
            staged: None,
        })
    }

    /// Folder of the frames while staged.
    pub const STAGED_SUBDIR: &'static str = "membrane.part";
    /// Collection file while staged.
    pub const STAGED_PVD_NAME: &'static str = "membrane.pvd.part";

    /// Like [`new`](Self::new), but under the staged names (`membrane.part/`,
    /// `membrane.pvd.part`, both emptied first) until [`finish`](Self::finish). The collection
    /// lists the frames by their final names.
    pub fn staged(run_dir: impl AsRef<Path>) -> io::Result<Self> {
        let run_dir = run_dir.as_ref();
        let frames_dir = run_dir.join(Self::STAGED_SUBDIR);
        if frames_dir.exists() {
            fs::remove_dir_all(&frames_dir)?;
        }
        fs::create_dir_all(&frames_dir)?;
        let pvd = PvdWriter::create(run_dir.join(Self::STAGED_PVD_NAME))?;
        Ok(Self {
            frames_dir,
            pvd,
            next: 0,
            staged: Some(run_dir.to_path_buf()),
        })
    }

    /// The frames written so far, for a checkpoint.
    pub fn state(&self) -> MembraneFramesState {
        MembraneFramesState {
            next: self.next,
            entries: self.pvd.entries().to_vec(),
        }
    }

    /// Continues staged frames in `run_dir` as they were at `state`: frames written after it
    /// are removed and the collection is rewritten with the entries of `state`. Fails if a frame
    /// of `state` is missing.
    pub fn resume(run_dir: impl AsRef<Path>, state: MembraneFramesState) -> io::Result<Self> {
        let run_dir = run_dir.as_ref();
        let frames_dir = run_dir.join(Self::STAGED_SUBDIR);
        let frame = |i: usize, ext: &str| frames_dir.join(format!("membrane_{i:05}.{ext}"));
        for i in 0..state.next {
            for ext in ["vtu", "vtk"] {
                if !frame(i, ext).is_file() {
                    return Err(io::Error::new(
                        io::ErrorKind::NotFound,
                        format!("{} is missing", frame(i, ext).display()),
                    ));
                }
            }
        }
        for entry in fs::read_dir(&frames_dir)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let index = name
                .strip_prefix("membrane_")
                .and_then(|r| r.split('.').next())
                .and_then(|n| n.parse::<usize>().ok());
            if index.is_none_or(|i| i >= state.next) {
                fs::remove_file(entry.path())?;
            }
        }
        let pvd = PvdWriter::with_entries(run_dir.join(Self::STAGED_PVD_NAME), state.entries)?;
        Ok(Self {
            frames_dir,
            pvd,
            next: state.next,
            staged: Some(run_dir.to_path_buf()),
        })
    }

    /// Moves staged frames to their final names (`membrane/`, then `membrane.pvd`); no-op for
    /// frames made with [`new`](Self::new).
    pub fn finish(self) -> io::Result<()> {
        let Some(run_dir) = self.staged else {
            return Ok(());
        };
        let dir = run_dir.join(Self::SUBDIR);
        if dir.exists() {
            fs::remove_dir_all(&dir)?;
        }
        fs::rename(&self.frames_dir, &dir)?;
        fs::rename(self.pvd.path(), run_dir.join(Self::PVD_NAME))
    }

    /// Turns the finished frames of `run_dir` back into staged ones (to continue the run).
    pub fn unfinish(run_dir: impl AsRef<Path>) -> io::Result<()> {
        let run_dir = run_dir.as_ref();
        let pvd = run_dir.join(Self::PVD_NAME);
        if pvd.exists() {
            fs::rename(&pvd, run_dir.join(Self::STAGED_PVD_NAME))?;
        }
        let dir = run_dir.join(Self::SUBDIR);
        if dir.exists() {
            let staged = run_dir.join(Self::STAGED_SUBDIR);
            if staged.exists() {
                fs::remove_dir_all(&staged)?;
            }
            fs::rename(&dir, staged)?;
        }
        Ok(())
    }

    /// Writes the next frame (`.vtu`, then `.vtk`, then the updated `.pvd`) and returns its
    /// index. On error the frame is not listed and the next call reuses the same index.
    pub fn write(&mut self, mesh: &Mesh, time_s: f64) -> io::Result<usize> {
        let i = self.next;
        let stem = format!("membrane_{i:05}");
        write_vtu(self.frames_dir.join(format!("{stem}.vtu")), mesh, time_s)?;
        write_legacy_vtk(self.frames_dir.join(format!("{stem}.vtk")), mesh, time_s)?;
        self.pvd
            .push(time_s, format!("{}/{stem}.vtu", Self::SUBDIR))?;
        self.next += 1;
        Ok(i)
    }

    /// Number of frames written so far (the index of the next one).
    pub fn frames_written(&self) -> usize {
        self.next
    }

    pub fn frames_dir(&self) -> &Path {
        &self.frames_dir
    }

    pub fn pvd_path(&self) -> &Path {
        self.pvd.path()
    }

    /// Path of frame `i`'s `.vtu` (`ext` = "vtu") or legacy file (`ext` = "vtk").
    pub fn frame_path(&self, i: usize, ext: &str) -> PathBuf {
        self.frames_dir.join(format!("membrane_{i:05}.{ext}"))
    }
}

// ---------------------------------------------------------------------------------------------

/// Per-node values shared by both formats.
fn point_fields(mesh: &Mesh) -> impl Iterator<Item = ([f64; 3], [f64; 3], f64, u8)> + '_ {
    mesh.nodes.iter().enumerate().map(|(i, p)| {
        let d = *p - mesh.rest_nodes[i];
        (
            [length_to_um(p.x), length_to_um(p.y), length_to_um(p.z)],
            [length_to_um(d.x), length_to_um(d.y), length_to_um(d.z)],
            axonjam_core::observe::dilation(mesh, i),
            u8::from(mesh.clamped[i]),
        )
    })
}

fn vtu_body(w: &mut dyn Write, mesh: &Mesh, time_s: f64) -> io::Result<()> {
    let n = mesh.nodes.len();
    let (nt, na) = (mesh.triangles.len(), mesh.actin.len());
    let fields: Vec<_> = point_fields(mesh).collect();
    let array = |w: &mut dyn Write, ty: &str, name: Option<&str>, comps: usize| {
        write!(w, "        <DataArray type=\"{ty}\"")?;
        if let Some(name) = name {
            write!(w, " Name=\"{name}\"")?;
        }
        if comps > 1 {
            write!(w, " NumberOfComponents=\"{comps}\"")?;
        }
        writeln!(w, " format=\"ascii\">")
    };
    const END: &str = "        </DataArray>";

    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <!-- axonjam membrane; lengths in um, time in s -->")?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" \
         format=\"ascii\">{}</DataArray>",
        Num(time_s)
    )?;
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">",
        nt + na
    )?;

    writeln!(
        w,
        "      <PointData Scalars=\"dilation\" Vectors=\"displacement\">"
    )?;
    array(w, "Float64", Some("displacement"), 3)?;
    for (_, d, _, _) in &fields {
        writeln!(w, "{} {} {}", Num(d[0]), Num(d[1]), Num(d[2]))?;
    }
    writeln!(w, "{END}")?;
    array(w, "Float64", Some("dilation"), 1)?;
    for (_, _, dil, _) in &fields {
        writeln!(w, "{}", Num(*dil))?;
    }
    writeln!(w, "{END}")?;
    array(w, "UInt8", Some("clamped"), 1)?;
    write_ints(w, fields.iter().map(|f| u64::from(f.3)))?;
    writeln!(w, "{END}")?;
    writeln!(w, "      </PointData>")?;

    writeln!(w, "      <CellData Scalars=\"kind\">")?;
    array(w, "UInt8", Some("kind"), 1)?;
    write_ints(
        w,
        std::iter::repeat_n(u64::from(KIND_TRIANGLE), nt)
            .chain(std::iter::repeat_n(u64::from(KIND_ACTIN), na)),
    )?;
    writeln!(w, "{END}")?;
    writeln!(w, "      </CellData>")?;

    writeln!(w, "      <Points>")?;
    array(w, "Float64", Some("Points"), 3)?;
    for (p, _, _, _) in &fields {
        writeln!(w, "{} {} {}", Num(p[0]), Num(p[1]), Num(p[2]))?;
    }
    writeln!(w, "{END}")?;
    writeln!(w, "      </Points>")?;

    writeln!(w, "      <Cells>")?;
    array(w, "Int64", Some("connectivity"), 1)?;
    for t in &mesh.triangles {
        writeln!(w, "{} {} {}", t[0], t[1], t[2])?;
    }
    for b in &mesh.actin {
        writeln!(w, "{} {}", b.i, b.j)?;
    }
    writeln!(w, "{END}")?;
    array(w, "Int64", Some("offsets"), 1)?;
    write_ints(
        w,
        (1..=nt as u64)
            .map(|k| 3 * k)
            .chain((1..=na as u64).map(|k| 3 * nt as u64 + 2 * k)),
    )?;
    writeln!(w, "{END}")?;
    array(w, "UInt8", Some("types"), 1)?;
    write_ints(
        w,
        std::iter::repeat_n(u64::from(VTK_TRIANGLE), nt)
            .chain(std::iter::repeat_n(u64::from(VTK_LINE), na)),
    )?;
    writeln!(w, "{END}")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

fn legacy_body(w: &mut dyn Write, mesh: &Mesh, time_s: f64) -> io::Result<()> {
    let n = mesh.nodes.len();
    let (nt, na) = (mesh.triangles.len(), mesh.actin.len());
    let fields: Vec<_> = point_fields(mesh).collect();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    // The title line: at most 256 characters, no newline.
    writeln!(w, "axonjam membrane t = {} s; lengths in um", Num(time_s))?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET POLYDATA")?;
    writeln!(w, "POINTS {n} double")?;
    for (p, _, _, _) in &fields {
        writeln!(w, "{} {} {}", Num(p[0]), Num(p[1]), Num(p[2]))?;
    }
    // OVITO expects POLYGONS directly after the points.
    writeln!(w, "POLYGONS {nt} {}", 4 * nt)?;
    for t in &mesh.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    writeln!(w, "LINES {na} {}", 3 * na)?;
    for b in &mesh.actin {
        writeln!(w, "2 {} {}", b.i, b.j)?;
    }
    writeln!(w, "POINT_DATA {n}")?;
    writeln!(w, "VECTORS displacement double")?;
    for (_, d, _, _) in &fields {
        writeln!(w, "{} {} {}", Num(d[0]), Num(d[1]), Num(d[2]))?;
    }
    writeln!(w, "SCALARS dilation double 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    for (_, _, dil, _) in &fields {
        writeln!(w, "{}", Num(*dil))?;
    }
    // VTK's legacy readers keep only the first SCALARS of a section unless told to read all
    // (vtkDataReader::ReadAllScalarsOn); FIELD arrays are always read.
    writeln!(w, "FIELD FieldData 1")?;
    writeln!(w, "clamped 1 {n} int")?;
    write_ints(w, fields.iter().map(|f| u64::from(f.3)))?;
    // VTK orders polydata cells verts, lines, polys, strips: the actin bonds come first.
    writeln!(w, "CELL_DATA {}", nt + na)?;
    writeln!(w, "SCALARS kind int 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    write_ints(
        w,
        std::iter::repeat_n(u64::from(KIND_ACTIN), na)
            .chain(std::iter::repeat_n(u64::from(KIND_TRIANGLE), nt)),
    )
}

/// Integers, up to 20 a line.
fn write_ints(w: &mut dyn Write, values: impl Iterator<Item = u64>) -> io::Result<()> {
    let mut line = String::new();
    for (k, v) in values.enumerate() {
        if k > 0 && k % 20 == 0 {
            line.push('\n');
            w.write_all(line.as_bytes())?;
            line.clear();
        } else if k > 0 {
            line.push(' ');
        }
        let _ = write!(line, "{v}");
    }
    if !line.is_empty() {
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Rejects meshes whose arrays disagree or whose cells point past the nodes (which would make
/// files that readers reject or misread).
fn check_mesh(mesh: &Mesh) -> io::Result<()> {
    let n = mesh.nodes.len();
    let bad = |what: String| Err(io::Error::new(io::ErrorKind::InvalidInput, what));
    if mesh.rest_nodes.len() != n || mesh.clamped.len() != n {
        return bad(format!(
            "mesh has {n} nodes but {} rest nodes and {} clamped flags",
            mesh.rest_nodes.len(),
            mesh.clamped.len()
        ));
    }
    if let Some(t) = mesh
        .triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= n))
    {
        return bad(format!("triangle {t:?} refers past the {n} nodes"));
    }
    if let Some(b) = mesh
        .actin
        .iter()
        .find(|b| b.i as usize >= n || b.j as usize >= n)
    {
        return bad(format!(
            "actin bond {}–{} refers past the {n} nodes",
            b.i, b.j
        ));
    }
    Ok(())
}

/// Writes through `body` into `<path>.part`, syncs it and renames it over `path`. The `.part`
/// file is removed on failure.
fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let mut part = path.as_os_str().to_owned();
    part.push(".part");
    let part = PathBuf::from(part);
    let result = (|| {
        let file = File::create(&part)?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        body(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&part, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&part);
    }
    result.map_err(|e| io::Error::new(e.kind(), format!("cannot write {}: {e}", part.display())))
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// An `f64` in the shortest form that round-trips, in exponent notation when very small or
/// large (Rust's `Display` never uses an exponent), `nan`/`inf`/`-inf` when not finite.
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_nan() {
            f.write_str("nan")
        } else if v.is_infinite() {
            f.write_str(if v > 0.0 { "inf" } else { "-inf" })
        } else if v != 0.0 && !(1e-4..1e15).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_stay_short() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.5,
            3.8,
            1e-17,
            -2.5e-300,
            1e20,
            0.1 + 0.2,
            1e-4,
            123.456,
        ] {
            let s = Num(v).to_string();
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(Num(f64::NAN).to_string(), "nan");
        assert_eq!(Num(f64::NEG_INFINITY).to_string(), "-inf");
        assert_eq!(Num(1e-17).to_string(), "1e-17");
    }

    #[test]
    fn ints_wrap_every_twenty() {
        let mut out = Vec::new();
        write_ints(&mut out, 0..45).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[2], "40 41 42 43 44");
        let all: Vec<u64> = text
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(all, (0..45).collect::<Vec<_>>());
    }

    #[test]
    fn xml_escape_quotes_and_ampersands() {
        assert_eq!(xml_escape("a&b\"<c>'"), "a&amp;b&quot;&lt;c&gt;&apos;");
    }

    // ---- read-back: a minimal parser for exactly what we write ----------------------------

    use axonjam_core::model::AxonSpec;
    use axonjam_core::DVec3;

    /// A small pearled mesh (so that a dilation against R0 instead of each node's rest radius
    /// shows), one node moved.
    fn small_mesh() -> Mesh {
        let mut mesh = Mesh::cylinder(&AxonSpec {
            columns: 7,
            nodes_per_column: 6,
            shape: axonjam_core::model::AxonShape::Pearled {
                amplitude: 0.3,
                wavelength: 3.8,
            },
            ..AxonSpec::paper()
        });
        // Node 20 (column 3, free): pushed outward and along the axis.
        let p = mesh.nodes[20];
        mesh.nodes[20] = p + DVec3::new(0.1, 0.2 * p.y, 0.2 * p.z);
        mesh
    }

    fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
        let key = format!(" {name}=\"");
        let start = tag.find(&key)? + key.len();
        Some(&tag[start..start + tag[start..].find('"')?])
    }

    /// (opening tag, text) of the `DataArray` named `name` in a `.vtu`.
    fn vtu_array<'a>(text: &'a str, name: &str) -> (&'a str, Vec<f64>) {
        let mut rest = text;
        while let Some(at) = rest.find("<DataArray") {
            let tag_end = at + rest[at..].find('>').unwrap();
            let tag = &rest[at..tag_end];
            let body_end = tag_end + rest[tag_end..].find("</DataArray>").unwrap();
            if attr(tag, "Name") == Some(name) {
                let values = rest[tag_end + 1..body_end]
                    .split_whitespace()
                    .map(|t| t.parse().unwrap())
                    .collect();
                return (tag, values);
            }
            rest = &rest[body_end..];
        }
        panic!("no DataArray {name}");
    }

    /// Sections of a legacy file: keyword line → following numeric tokens.
    fn legacy_sections(text: &str) -> Vec<(String, Vec<f64>)> {
        let mut sections: Vec<(String, Vec<f64>)> = Vec::new();
        for line in text.lines().skip(3) {
            let first = line.split_whitespace().next().unwrap_or("");
            if first.is_empty() {
                continue;
            }
            if first.chars().next().unwrap().is_ascii_alphabetic()
                && first != "nan"
                && first != "inf"
            {
                sections.push((line.to_string(), Vec::new()));
            } else {
                let values = &mut sections.last_mut().unwrap().1;
                values.extend(line.split_whitespace().map(|t| t.parse::<f64>().unwrap()));
            }
        }
        sections
    }

    fn section<'a>(sections: &'a [(String, Vec<f64>)], head: &str) -> &'a (String, Vec<f64>) {
        sections
            .iter()
            .find(|(h, _)| h.starts_with(head))
            .unwrap_or_else(|| panic!("no section {head}"))
    }

    /// ρ over the rest node's ρ, − 1.
    fn expected_dilation(mesh: &Mesh, i: usize) -> f64 {
        let rho = |p: DVec3| (p.y * p.y + p.z * p.z).sqrt();
        rho(mesh.nodes[i]) / rho(mesh.rest_nodes[i]) - 1.0
    }

    #[test]
    fn vtu_reads_back() {
        let mesh = small_mesh();
        let (n, nt, na) = (mesh.nodes.len(), mesh.triangles.len(), mesh.actin.len());
        assert_eq!((n, nt, na), (42, 60, 6));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.vtu");
        write_vtu(&path, &mesh, 1.25).unwrap();
        assert!(!dir.path().join("m.vtu.part").exists());
        let text = fs::read_to_string(&path).unwrap();

        let piece_at = text.find("<Piece").unwrap();
        let piece = &text[piece_at..piece_at + text[piece_at..].find('>').unwrap()];
        assert_eq!(attr(piece, "NumberOfPoints"), Some("42"));
        assert_eq!(attr(piece, "NumberOfCells"), Some("66"));
        assert_eq!(vtu_array(&text, "TimeValue").1, vec![1.25]);

        let (_, points) = vtu_array(&text, "Points");
        assert_eq!(points.len(), 3 * n);
        for (i, p) in mesh.nodes.iter().enumerate() {
            for (k, c) in [p.x, p.y, p.z].into_iter().enumerate() {
                assert!((points[3 * i + k] - 0.5 * c).abs() < 1e-15);
            }
        }
        let (tag, disp) = vtu_array(&text, "displacement");
        assert_eq!(attr(tag, "NumberOfComponents"), Some("3"));
        assert!((disp[60] - 0.05).abs() < 1e-12, "{}", disp[60]);
        let shifted = 0.5 * 0.2 * mesh.rest_nodes[20].y;
        assert!((disp[61] - shifted).abs() < 1e-12);
        assert!(disp
            .iter()
            .enumerate()
            .all(|(k, &d)| k / 3 == 20 || d == 0.0));

        let (_, dil) = vtu_array(&text, "dilation");
        assert_eq!(dil.len(), n);
        assert!((dil[20] - 0.2).abs() < 1e-12, "{}", dil[20]);
        for (i, d) in dil.iter().enumerate() {
            assert!((d - expected_dilation(&mesh, i)).abs() < 1e-14);
        }
        let (_, clamped) = vtu_array(&text, "clamped");
        assert_eq!(clamped.iter().filter(|&&c| c == 1.0).count(), 4 * 6);
        assert_eq!(clamped[0], 1.0);
        assert_eq!(clamped[20], 0.0);

        let (_, conn) = vtu_array(&text, "connectivity");
        let (_, offsets) = vtu_array(&text, "offsets");
        let (_, types) = vtu_array(&text, "types");
        let (_, kind) = vtu_array(&text, "kind");
        assert_eq!(conn.len(), 3 * nt + 2 * na);
        assert_eq!(offsets.len(), nt + na);
        assert_eq!(*offsets.last().unwrap() as usize, conn.len());
        assert_eq!(types.iter().filter(|&&t| t == 5.0).count(), nt);
        assert_eq!(types.iter().filter(|&&t| t == 3.0).count(), na);
        assert_eq!(kind[..nt], vec![0.0; nt][..]);
        assert_eq!(kind[nt..], vec![1.0; na][..]);
        let first_line = &conn[3 * nt..3 * nt + 2];
        assert_eq!(first_line, [mesh.actin[0].i as f64, mesh.actin[0].j as f64]);
    }

    #[test]
    fn legacy_vtk_reads_back() {
        let mesh = small_mesh();
        let (n, nt, na) = (mesh.nodes.len(), mesh.triangles.len(), mesh.actin.len());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.vtk");
        write_legacy_vtk(&path, &mesh, 0.5).unwrap();
        let text = fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "# vtk DataFile Version 3.0");
        assert!(lines[1].contains("t = 0.5 s") && lines[1].len() < 256);
        assert_eq!(lines[2], "ASCII");
        assert_eq!(lines[3], "DATASET POLYDATA");
        assert_eq!(lines[4], format!("POINTS {n} double"));
        // One point per line, then POLYGONS at once (OVITO).
        for i in 0..n {
            assert_eq!(lines[5 + i].split_whitespace().count(), 3);
        }
        assert_eq!(lines[5 + n], format!("POLYGONS {nt} {}", 4 * nt));

        let s = legacy_sections(&text);
        let heads: Vec<&str> = s
            .iter()
            .map(|(h, _)| h.split(' ').next().unwrap())
            .collect();
        assert_eq!(
            heads,
            [
                "DATASET",
                "POINTS",
                "POLYGONS",
                "LINES",
                "POINT_DATA",
                "VECTORS",
                "SCALARS",
                "LOOKUP_TABLE",
                "FIELD",
                "clamped",
                "CELL_DATA",
                "SCALARS",
                "LOOKUP_TABLE"
            ]
        );
        let points = &section(&s, "POINTS").1;
        assert!((points[3 * 20] - 0.5 * mesh.nodes[20].x).abs() < 1e-15);
        let polys = &section(&s, "POLYGONS").1;
        assert_eq!(polys.len(), 4 * nt);
        assert!(polys
            .chunks(4)
            .all(|c| c[0] == 3.0 && c[1..].iter().all(|&i| i < n as f64)));
        let lines_ = &section(&s, "LINES").1;
        assert_eq!(lines_.len(), 3 * na);
        assert_eq!(section(&s, "POINT_DATA").0, format!("POINT_DATA {n}"));
        let disp = &section(&s, "VECTORS displacement").1;
        assert!((disp[60] - 0.05).abs() < 1e-12);
        // The values of "SCALARS dilation" follow its LOOKUP_TABLE line.
        let at = s
            .iter()
            .position(|(h, _)| h.starts_with("SCALARS dilation"))
            .unwrap();
        let dil = &s[at + 1].1;
        assert_eq!(dil.len(), n);
        for (i, d) in dil.iter().enumerate() {
            assert!((d - expected_dilation(&mesh, i)).abs() < 1e-14);
        }
        assert!((dil[20] - 0.2).abs() < 1e-12);
        assert_eq!(s[at + 3].0, format!("clamped 1 {n} int"));
        let clamped = &s[at + 3].1;
        assert_eq!(clamped.iter().filter(|&&c| c == 1.0).count(), 24);
        assert_eq!(section(&s, "CELL_DATA").0, format!("CELL_DATA {}", nt + na));
        let kind = &s.last().unwrap().1;
        assert_eq!(kind.len(), nt + na);
        assert!(kind[..na].iter().all(|&k| k == 1.0) && kind[na..].iter().all(|&k| k == 0.0));
    }

    #[test]
    fn membrane_frames_write_numbered_files_and_a_pvd_of_complete_frames() {
        let mut mesh = small_mesh();
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run");
        let mut frames = MembraneFrames::new(&run).unwrap();
        let pvd = fs::read_to_string(run.join("membrane.pvd")).unwrap();
        assert!(pvd.contains("<Collection>") && !pvd.contains("<DataSet"));
        for (k, t) in [0.0, 0.25, 1.5].into_iter().enumerate() {
            mesh.nodes[20].x += 0.01;
            assert_eq!(frames.write(&mesh, t).unwrap(), k);
        }
        assert_eq!(frames.frames_written(), 3);
        let pvd = fs::read_to_string(frames.pvd_path()).unwrap();
        let sets: Vec<(f64, String)> = pvd
            .lines()
            .filter(|l| l.trim_start().starts_with("<DataSet"))
            .map(|l| {
                (
                    attr(l, "timestep").unwrap().parse().unwrap(),
                    attr(l, "file").unwrap().to_string(),
                )
            })
            .collect();
        assert_eq!(
            sets,
            vec![
                (0.0, "membrane/membrane_00000.vtu".to_string()),
                (0.25, "membrane/membrane_00001.vtu".to_string()),
                (1.5, "membrane/membrane_00002.vtu".to_string()),
            ]
        );
        for (k, (_, file)) in sets.iter().enumerate() {
            assert!(run.join(file).is_file());
            assert!(frames.frame_path(k, "vtk").is_file());
        }
        let names: Vec<_> = fs::read_dir(frames.frames_dir())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 6, "{names:?}");
        assert!(names.iter().all(|n| !n.ends_with(".part")));
    }

    #[test]
    fn bad_meshes_are_refused_and_leave_no_file() {
        let mut mesh = small_mesh();
        mesh.triangles.push([0, 1, 42]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtu");
        let err = write_vtu(&path, &mesh, 0.0).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        let mut mesh = small_mesh();
        mesh.clamped.pop();
        assert!(write_legacy_vtk(dir.path().join("bad.vtk"), &mesh, 0.0).is_err());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn failed_frames_are_not_listed() {
        let mesh = small_mesh();
        let dir = tempfile::tempdir().unwrap();
        let mut frames = MembraneFrames::new(dir.path()).unwrap();
        frames.write(&mesh, 0.0).unwrap();
        // Make the next .vtk path a directory: the rename onto it fails.
        fs::create_dir(frames.frame_path(1, "vtk")).unwrap();
        fs::write(frames.frame_path(1, "vtk").join("x"), "").unwrap();
        assert!(frames.write(&mesh, 1.0).is_err());
        assert_eq!(frames.frames_written(), 1);
        let pvd = fs::read_to_string(frames.pvd_path()).unwrap();
        assert_eq!(pvd.matches("<DataSet").count(), 1);
        assert!(!frames.frames_dir().join("membrane_00001.vtk.part").exists());
    }
}
