//! GSD writer (file layer 2.0, `hoomd` schema 1.4), written from the published spec: the bead
//! trajectory ([`GsdWriter::write_frame`], `trajectory.gsd`) and the membrane frames of a
//! deformable axon ([`GsdWriter::write_membrane_frame`], `membrane.gsd`).
//!
//! Readers: the Python `gsd` package (`gsd.hoomd.open`, and the pure-Python `gsd.pygsd`), OVITO,
//! freud. The on-disk layout (all integers little-endian):
//!
//! * a 256-byte header: magic `0x65DF65DF65DF65DF`, index location and allocated entries, name-list
//!   location and size in 64-byte units, schema version, file-layer version (`0xaaaabbbb` =
//!   `aaaa.bbbb`), application name and schema name (64 bytes each, NUL-padded), 80 reserved bytes;
//! * an index block of 32-byte entries `(frame u64, N u64, location i64, M u32, name id u16,
//!   type u8, flags u8)`, sorted by frame then name id; the first entry with location 0 ends it;
//! * a name list of NUL-terminated strings; the first empty string ends it; the block size is a
//!   multiple of 64 bytes and its last byte is 0;
//! * data chunks, `N × M` values row-major.
//!
//! # Crash safety
//!
//! [`GsdWriter::create`] writes to `<path>.part`. The `.part` file is a valid GSD file after every
//! [`GsdWriter::write_frame`]: each frame's data chunks are appended first, then (if needed) the name
//! list, then the frame's index entries are written into free slots of the index block. When the
//! index block is full, a larger one (twice the size) is written at the end of the file and the
//! header repointed, as the spec prescribes. A process killed mid-frame leaves at worst the index
//! entries of that frame partly written: readers then see the earlier frames. Only
//! [`GsdWriter::finish`] fsyncs and renames `<path>.part` to `path`, so a file named `path` is always
//! complete. A writer dropped without `finish` leaves only `<path>.part`. `create` does not touch
//! an existing `path`; `finish` replaces it atomically.
//!
//! The index entries are also kept in memory (32 bytes per chunk, about 450 bytes per frame) so
//! that a grown index can be rewritten without reading the file back.
//!
//! # HOOMD defaults and empty frames
//!
//! In the `hoomd` schema a chunk missing from a frame takes frame 0's value (per-particle
//! `particles/*` and `bonds/*` chunks only when the count equals frame 0's; `log/*` chunks always).
//! So every field that changes is written in every frame. Zero-length chunks are legal in the file
//! layer and the C reader (`gsd.fl`) reads them, but `gsd.pygsd` returns an `N = 0, M = 3` chunk as
//! a 1-D empty array, and a 0-row `types` chunk makes `gsd.hoomd` raise `IndexError` with either
//! reader. So the writer handles counts of zero as follows (checked with gsd 5.0.1, both readers):
//!
//! * `particles/N = 0`: `particles/N` is written; `particles/typeid|position|diameter` are
//!   omitted (the reader then gives empty arrays: N differs from frame 0's, or frame 0 was also
//!   empty). `log/particles/chain_id|direction` are written with N = 0, since a missing `log/`
//!   chunk would silently take frame 0's values.
//! * `bonds/N = 0`: `bonds/N` is written; `bonds/typeid|group` are omitted (same rule).
//! * an empty type-name list is not written (a list with no rows cannot be read by `pygsd`); the
//!   reader then shows frame 0's list (or the schema default), which no particle can reference,
//!   since every type id is checked to be below the number of type names.
//!
//! # The membrane file
//!
//! `membrane.gsd` holds one frame per membrane frame: the nodes as particles of one type
//! ([`MEMBRANE_NODE_TYPE`]), the actin ring segments as bonds ([`MEMBRANE_BOND_TYPE`]), the
//! triangles in the chunk [`TRIANGLES_CHUNK`] (u32, one row of three node indices per triangle),
//! and per node `log/particles/dilation` (f32), `log/particles/displacement` (f32 × 3, µm) and
//! `log/particles/clamped` (u8), with the frame's time in `log/time_s` (f64, s). The topology (box,
//! types, diameters, clamped flags, bonds, triangles) is written in frame 0 and, by the rule
//! above, again only in a frame where it differs from frame 0's (the writer keeps a hash of frame
//! 0's); the step, `particles/N`, positions, time, dilation and displacement are written in every
//! frame. The membrane never changes its topology in a run, so a frame after the first costs
//! 28 bytes per node plus about 250 bytes. The Python `gsd` package (`gsd.hoomd`, `gsd.pygsd`) and
//! OVITO 3.17 read the file and ignore the triangles chunk, which `gsd.fl` reads as any chunk.

use serde::{Deserialize, Serialize};
use sha2::Digest;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// GSD magic number, the first 8 bytes of every GSD file.
pub const GSD_MAGIC: u64 = 0x65DF_65DF_65DF_65DF;
/// File-layer version written: 2.0 (`0x00020000`). 2.1 only adds the UTF-8 character type, which
/// this writer does not use, and 2.0 is readable by every v2 reader.
pub const GSD_FILE_VERSION: u32 = make_version(2, 0);
/// Schema name written into the header.
pub const HOOMD_SCHEMA: &str = "hoomd";
/// `hoomd` schema version written: 1.4 (`0x00010004`; single-precision data, `log/` chunks).
pub const HOOMD_SCHEMA_VERSION: u32 = make_version(1, 4);
/// Size of the file header in bytes.
pub const HEADER_SIZE: usize = 256;
/// Size of one index entry in bytes.
pub const INDEX_ENTRY_SIZE: usize = 32;
/// The name list is allocated in units of this many bytes.
const NAME_UNIT: usize = 64;
/// Index entries allocated when the file is created (doubled whenever full).
const INITIAL_INDEX_ENTRIES: usize = 256;
/// Name-list bytes allocated when the file is created (each kind of file uses 17 names, about
/// 330 bytes).
const INITIAL_NAMELIST_BYTES: usize = 1024;

/// `0xaaaabbbb` version number as used in GSD headers.
pub const fn make_version(major: u16, minor: u16) -> u32 {
    ((major as u32) << 16) | minor as u32
}

/// GSD chunk data type codes (file layer spec).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum GsdType {
    U8 = 1,
    U16 = 2,
    U32 = 3,
    U64 = 4,
    I8 = 5,
    I16 = 6,
    I32 = 7,
    I64 = 8,
    F32 = 9,
    F64 = 10,
    /// UTF-8 string (file layer 2.1).
    Char = 11,
}

impl GsdType {
    /// Size of one element in bytes.
    pub fn size(self) -> usize {
        match self {
            GsdType::U8 | GsdType::I8 | GsdType::Char => 1,
            GsdType::U16 | GsdType::I16 => 2,
            GsdType::U32 | GsdType::I32 | GsdType::F32 => 4,
            GsdType::U64 | GsdType::I64 | GsdType::F64 => 8,
        }
    }

    /// Type for a code read from a file, `None` for unknown codes.
    pub fn from_code(code: u8) -> Option<Self> {
        use GsdType::*;
        [U8, U16, U32, U64, I8, I16, I32, I64, F32, F64, Char]
            .into_iter()
            .find(|t| *t as u8 == code)
    }
}

/// One frame of the trajectory, borrowed from the caller.
///
/// `N = positions.len()`; `typeid`, `diameter`, `chain_id` and `direction` must have N elements.
/// `bonds` holds particle index pairs (each `< N`), `bond_typeid` one entry per bond.
#[derive(Clone, Copy, Debug)]
pub struct TrajectoryFrame<'a> {
    /// Simulation step (`configuration/step`).
    pub step: u64,
    /// HOOMD box `[Lx, Ly, Lz, xy, xz, yz]` (`configuration/box`).
    pub box_: [f32; 6],
    /// Particle type names (`particles/types`); no NUL bytes.
    pub type_names: &'a [&'a str],
    /// `particles/position`, length units, inside the box.
    pub positions: &'a [[f32; 3]],
    /// `particles/typeid`, each `< type_names.len()`.
    pub typeid: &'a [u32],
    /// `particles/diameter`.
    pub diameter: &'a [f32],
    /// `bonds/group`.
    pub bonds: &'a [[u32; 2]],
    /// `bonds/typeid`, each `< bond_type_names.len()`.
    pub bond_typeid: &'a [u32],
    /// `bonds/types`.
    pub bond_type_names: &'a [&'a str],
    /// `log/particles/chain_id` (u32 per particle).
    pub chain_id: &'a [u32],
    /// `log/particles/direction` (i8 per particle).
    pub direction: &'a [i8],
}

/// Particle type name of the membrane nodes in `membrane.gsd`.
pub const MEMBRANE_NODE_TYPE: &str = "node";
/// Bond type name of the actin ring segments in `membrane.gsd`.
pub const MEMBRANE_BOND_TYPE: &str = "actin";
/// Chunk of `membrane.gsd` holding the membrane triangles (u32, N × 3 node indices), outside the
/// `hoomd` schema: `gsd.hoomd` and OVITO skip it, `gsd.fl` reads it.
pub const TRIANGLES_CHUNK: &str = "axonjam/triangles";

/// One frame of the membrane file, borrowed from the caller. `N = positions.len()` (at least
/// 1); `diameter`, `clamped`, `dilation` and `displacement` have N elements; `bonds` and
/// `triangles` hold node indices below N.
///
/// The *topology* (box, node and bond types, diameters, clamped flags, bonds, triangles) is
/// written in frame 0, and again only in a frame where it differs from frame 0's (a missing chunk
/// means frame 0's, in the `hoomd` schema); the step, `particles/N`, positions, `log/time_s` and
/// the per-node `log/particles/dilation|displacement` are written in every frame.
#[derive(Clone, Copy, Debug)]
pub struct MembraneFrame<'a> {
    /// Simulation step (`configuration/step`).
    pub step: u64,
    /// Simulated time in seconds (`log/time_s`, f64).
    pub time_s: f64,
    /// HOOMD box `[Lx, Ly, Lz, xy, xz, yz]` (`configuration/box`).
    pub box_: [f32; 6],
    /// `particles/position` of the nodes.
    pub positions: &'a [[f32; 3]],
    /// `particles/diameter` (drawing size of the nodes).
    pub diameter: &'a [f32],
    /// `log/particles/clamped` (u8: 1 for a clamped node).
    pub clamped: &'a [u8],
    /// `bonds/group` (type [`MEMBRANE_BOND_TYPE`]).
    pub bonds: &'a [[u32; 2]],
    /// [`TRIANGLES_CHUNK`].
    pub triangles: &'a [[u32; 3]],
    /// `log/particles/dilation` (f32).
    pub dilation: &'a [f32],
    /// `log/particles/displacement` (f32 × 3).
    pub displacement: &'a [[f32; 3]],
}

/// One index entry (in memory form).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct IndexEntry {
    pub frame: u64,
    pub n: u64,
    pub location: i64,
    pub m: u32,
    pub id: u16,
    pub type_code: u8,
    pub flags: u8,
}

impl IndexEntry {
    /// The 32 bytes of the entry as stored in the file.
    pub fn to_bytes(&self) -> [u8; INDEX_ENTRY_SIZE] {
        let mut b = [0u8; INDEX_ENTRY_SIZE];
        b[0..8].copy_from_slice(&self.frame.to_le_bytes());
        b[8..16].copy_from_slice(&self.n.to_le_bytes());
        b[16..24].copy_from_slice(&self.location.to_le_bytes());
        b[24..28].copy_from_slice(&self.m.to_le_bytes());
        b[28..30].copy_from_slice(&self.id.to_le_bytes());
        b[30] = self.type_code;
        b[31] = self.flags;
        b
    }

    /// Parse 32 bytes of an index block.
    pub fn from_bytes(b: &[u8; INDEX_ENTRY_SIZE]) -> Self {
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
        IndexEntry {
            frame: u64_at(0),
            n: u64_at(8),
            location: u64_at(16) as i64,
            m: u32::from_le_bytes(b[24..28].try_into().unwrap()),
            id: u16::from_le_bytes(b[28..30].try_into().unwrap()),
            type_code: b[30],
            flags: b[31],
        }
    }
}

/// Header fields (in memory form).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GsdHeader {
    pub index_location: u64,
    pub index_allocated_entries: u64,
    pub namelist_location: u64,
    /// Name-list size in 64-byte units.
    pub namelist_allocated_entries: u64,
    pub schema_version: u32,
    pub gsd_version: u32,
    pub application: String,
    pub schema: String,
}

impl GsdHeader {
    /// The 256 header bytes. Fails if `application` or `schema` exceed 63 bytes.
    pub fn to_bytes(&self) -> io::Result<[u8; HEADER_SIZE]> {
        let mut b = [0u8; HEADER_SIZE];
        b[0..8].copy_from_slice(&GSD_MAGIC.to_le_bytes());
        b[8..16].copy_from_slice(&self.index_location.to_le_bytes());
        b[16..24].copy_from_slice(&self.index_allocated_entries.to_le_bytes());
        b[24..32].copy_from_slice(&self.namelist_location.to_le_bytes());
        b[32..40].copy_from_slice(&self.namelist_allocated_entries.to_le_bytes());
        b[40..44].copy_from_slice(&self.schema_version.to_le_bytes());
        b[44..48].copy_from_slice(&self.gsd_version.to_le_bytes());
        for (s, at) in [(&self.application, 48), (&self.schema, 112)] {
            if s.len() > 63 || s.as_bytes().contains(&0) {
                return Err(invalid(format!(
                    "GSD header name {s:?} too long or has NUL"
                )));
            }
            b[at..at + s.len()].copy_from_slice(s.as_bytes());
        }
        // bytes 176..256: reserved, zero
        Ok(b)
    }

    /// Parse and check the magic number.
    pub fn from_bytes(b: &[u8; HEADER_SIZE]) -> io::Result<Self> {
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
        if u64_at(0) != GSD_MAGIC {
            return Err(invalid("not a GSD file (bad magic)".into()));
        }
        let cstr = |s: &[u8]| {
            let end = s.iter().position(|&c| c == 0).unwrap_or(s.len());
            String::from_utf8_lossy(&s[..end]).into_owned()
        };
        Ok(GsdHeader {
            index_location: u64_at(8),
            index_allocated_entries: u64_at(16),
            namelist_location: u64_at(24),
            namelist_allocated_entries: u64_at(32),
            schema_version: u32_at(40),
            gsd_version: u32_at(44),
            application: cstr(&b[48..112]),
            schema: cstr(&b[112..176]),
        })
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn corrupt(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

/// `<path>.part`, the file a [`GsdWriter`] writes until [`GsdWriter::finish`].
pub fn part_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

/// Streaming GSD writer; see the module documentation for the layout and crash behaviour.
#[derive(Debug)]
pub struct GsdWriter {
    file: File,
    path: PathBuf,
    part: PathBuf,
    /// Everything about the file but its handle: what a checkpoint keeps.
    state: GsdState,
}

/// What a [`GsdWriter`] knows of its `.part` file, kept by a checkpoint to continue it later
/// ([`GsdWriter::state`], [`GsdWriter::resume`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GsdState {
    header: GsdHeader,
    /// Every index entry written so far, in file order (sorted by frame, then id).
    index: Vec<IndexEntry>,
    /// Chunk names, position = id.
    names: Vec<String>,
    /// Bytes of the name list as it stands (names with their terminators).
    namelist_used: usize,
    /// End of file (next data location).
    file_size: u64,
    frames: u64,
    /// SHA-256 of frame 0's topology chunks ([`GsdWriter::write_membrane_frame`]; `None` for
    /// a trajectory or before frame 0).
    topology: Option<[u8; 32]>,
}

/// Chunks of one frame being assembled: entries (location relative to the frame's data start)
/// and the data bytes.
struct FrameBuf {
    entries: Vec<IndexEntry>,
    data: Vec<u8>,
}

impl GsdWriter {
    /// Create `<path>.part` (truncating any old one) with an empty index and name list.
    pub fn create(path: &Path) -> io::Result<Self> {
        let part = part_path(path);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&part)?;
        let index_location = HEADER_SIZE as u64;
        let namelist_location = index_location + (INITIAL_INDEX_ENTRIES * INDEX_ENTRY_SIZE) as u64;
        let header = GsdHeader {
            index_location,
            index_allocated_entries: INITIAL_INDEX_ENTRIES as u64,
            namelist_location,
            namelist_allocated_entries: (INITIAL_NAMELIST_BYTES / NAME_UNIT) as u64,
            schema_version: HOOMD_SCHEMA_VERSION,
            gsd_version: GSD_FILE_VERSION,
            application: format!("axonjam {}", env!("CARGO_PKG_VERSION")),
            schema: HOOMD_SCHEMA.to_string(),
        };
        let file_size = namelist_location + INITIAL_NAMELIST_BYTES as u64;
        let mut init = Vec::with_capacity(file_size as usize);
        init.extend_from_slice(&header.to_bytes()?);
        init.resize(file_size as usize, 0);
        file.write_all(&init)?;
        Ok(GsdWriter {
            file,
            path: path.to_path_buf(),
            part,
            state: GsdState {
                header,
                index: Vec::new(),
                names: Vec::new(),
                namelist_used: 0,
                file_size,
                frames: 0,
                topology: None,
            },
        })
    }

    /// The writer's state after the frames written so far (the file itself is not flushed: the
    /// writer does not buffer).
    pub fn state(&self) -> GsdState {
        self.state.clone()
    }

    /// Continues `<path>.part` as it was when `state` was taken: the file is cut back to that
    /// length, the index block and name list of `state` are rewritten (clearing any entry of a
    /// later frame) and the header is repointed, so the frames written next give the same bytes
    /// as a writer that never stopped. Fails if the file is shorter than `state` says.
    pub fn resume(path: &Path, state: GsdState) -> io::Result<Self> {
        let part = part_path(path);
        let mut file = OpenOptions::new().read(true).write(true).open(&part)?;
        let len = file.metadata()?.len();
        if len < state.file_size {
            return Err(corrupt(format!(
                "{} has {len} bytes, fewer than the {} of its checkpoint",
                part.display(),
                state.file_size
            )));
        }
        file.set_len(state.file_size)?;
        let h = &state.header;
        let mut index: Vec<u8> = state.index.iter().flat_map(|e| e.to_bytes()).collect();
        index.resize(h.index_allocated_entries as usize * INDEX_ENTRY_SIZE, 0);
        let mut names: Vec<u8> = state
            .names
            .iter()
            .flat_map(|s| s.bytes().chain(std::iter::once(0)))
            .collect();
        names.resize(h.namelist_allocated_entries as usize * NAME_UNIT, 0);
        let end = |at: u64, n: usize| at + n as u64;
        if end(h.index_location, index.len()) > state.file_size
            || end(h.namelist_location, names.len()) > state.file_size
            || names.len() <= state.namelist_used
        {
            return Err(corrupt(format!(
                "{}: inconsistent checkpoint of the GSD writer",
                part.display()
            )));
        }
        file.seek(SeekFrom::Start(h.index_location))?;
        file.write_all(&index)?;
        file.seek(SeekFrom::Start(h.namelist_location))?;
        file.write_all(&names)?;
        file.seek(SeekFrom::Start(0))?;
        file.write_all(&h.to_bytes()?)?;
        Ok(GsdWriter {
            file,
            path: path.to_path_buf(),
            part,
            state,
        })
    }

    /// Final path (written by [`finish`](Self::finish)).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The `.part` path being written.
    pub fn part_path(&self) -> &Path {
        &self.part
    }

    /// Number of frames written so far.
    pub fn frames(&self) -> u64 {
        self.state.frames
    }

    /// Append one frame. On a validation error (`InvalidInput`) nothing is written and the writer
    /// stays usable; on an I/O error the `.part` file holds the frames before this one.
    pub fn write_frame(&mut self, f: &TrajectoryFrame) -> io::Result<()> {
        let n = validate(f)?;
        let nb = f.bonds.len();
        let mut fb = FrameBuf {
            entries: Vec::new(),
            data: Vec::new(),
        };
        let frame = self.state.frames;

        // configuration
        self.chunk(
            &mut fb,
            frame,
            "configuration/step",
            GsdType::U64,
            1,
            1,
            &f.step.to_le_bytes(),
        )?;
        self.chunk(
            &mut fb,
            frame,
            "configuration/dimensions",
            GsdType::U8,
            1,
            1,
            &[3u8],
        )?;
        let bx: Vec<u8> = f.box_.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.chunk(&mut fb, frame, "configuration/box", GsdType::F32, 6, 1, &bx)?;

        // particles
        self.chunk(
            &mut fb,
            frame,
            "particles/N",
            GsdType::U32,
            1,
            1,
            &(n as u32).to_le_bytes(),
        )?;
        if let Some((rows, m, bytes)) = type_name_table(f.type_names) {
            self.chunk(
                &mut fb,
                frame,
                "particles/types",
                GsdType::I8,
                rows,
                m,
                &bytes,
            )?;
        }
        if n > 0 {
            let tid: Vec<u8> = f.typeid.iter().flat_map(|v| v.to_le_bytes()).collect();
            self.chunk(&mut fb, frame, "particles/typeid", GsdType::U32, n, 1, &tid)?;
            let pos: Vec<u8> = f
                .positions
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            self.chunk(
                &mut fb,
                frame,
                "particles/position",
                GsdType::F32,
                n,
                3,
                &pos,
            )?;
            let dia: Vec<u8> = f.diameter.iter().flat_map(|v| v.to_le_bytes()).collect();
            self.chunk(
                &mut fb,
                frame,
                "particles/diameter",
                GsdType::F32,
                n,
                1,
                &dia,
            )?;
        }

        // bonds
        self.chunk(
            &mut fb,
            frame,
            "bonds/N",
            GsdType::U32,
            1,
            1,
            &(nb as u32).to_le_bytes(),
        )?;
        if let Some((rows, m, bytes)) = type_name_table(f.bond_type_names) {
            self.chunk(&mut fb, frame, "bonds/types", GsdType::I8, rows, m, &bytes)?;
        }
        if nb > 0 {
            let tid: Vec<u8> = f.bond_typeid.iter().flat_map(|v| v.to_le_bytes()).collect();
            self.chunk(&mut fb, frame, "bonds/typeid", GsdType::U32, nb, 1, &tid)?;
            let grp: Vec<u8> = f
                .bonds
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            self.chunk(&mut fb, frame, "bonds/group", GsdType::U32, nb, 2, &grp)?;
        }

        // per-particle log data: always written (a missing log chunk means "frame 0's value")
        let cid: Vec<u8> = f.chain_id.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.chunk(
            &mut fb,
            frame,
            "log/particles/chain_id",
            GsdType::U32,
            n,
            1,
            &cid,
        )?;
        let dir: Vec<u8> = f.direction.iter().map(|&v| v as u8).collect();
        self.chunk(
            &mut fb,
            frame,
            "log/particles/direction",
            GsdType::I8,
            n,
            1,
            &dir,
        )?;

        self.commit(fb)
    }

    /// Append one membrane frame (see [`MembraneFrame`] for what each frame holds). On a
    /// validation error (`InvalidInput`) nothing is written and the writer stays usable; on an
    /// I/O error the `.part` file holds the frames before this one.
    pub fn write_membrane_frame(&mut self, f: &MembraneFrame) -> io::Result<()> {
        let n = validate_membrane(f)?;
        let nb = f.bonds.len();
        let le32 = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
        let le_u32 = |v: &[u32]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };

        // The topology chunks: (name, type, N, M, bytes), in the order they are named.
        let mut topo: Vec<(&str, GsdType, usize, u32, Vec<u8>)> = vec![
            ("configuration/dimensions", GsdType::U8, 1, 1, vec![3u8]),
            ("configuration/box", GsdType::F32, 6, 1, le32(&f.box_)),
        ];
        if let Some((rows, m, bytes)) = type_name_table(&[MEMBRANE_NODE_TYPE]) {
            topo.push(("particles/types", GsdType::I8, rows, m, bytes));
        }
        topo.push(("particles/typeid", GsdType::U32, n, 1, vec![0u8; 4 * n]));
        topo.push(("particles/diameter", GsdType::F32, n, 1, le32(f.diameter)));
        topo.push((
            "bonds/N",
            GsdType::U32,
            1,
            1,
            (nb as u32).to_le_bytes().to_vec(),
        ));
        if nb > 0 {
            if let Some((rows, m, bytes)) = type_name_table(&[MEMBRANE_BOND_TYPE]) {
                topo.push(("bonds/types", GsdType::I8, rows, m, bytes));
            }
            topo.push(("bonds/typeid", GsdType::U32, nb, 1, vec![0u8; 4 * nb]));
            let grp: Vec<u32> = f.bonds.iter().flatten().copied().collect();
            topo.push(("bonds/group", GsdType::U32, nb, 2, le_u32(&grp)));
        }
        let tri: Vec<u32> = f.triangles.iter().flatten().copied().collect();
        let nt = f.triangles.len();
        topo.push((TRIANGLES_CHUNK, GsdType::U32, nt, 3, le_u32(&tri)));
        topo.push((
            "log/particles/clamped",
            GsdType::U8,
            n,
            1,
            f.clamped.to_vec(),
        ));
        let mut hash = sha2::Sha256::new();
        for (name, ty, rows, m, bytes) in &topo {
            hash.update(name.as_bytes());
            hash.update([0, *ty as u8]);
            hash.update((*rows as u64).to_le_bytes());
            hash.update(m.to_le_bytes());
            hash.update(bytes);
        }
        let digest: [u8; 32] = hash.finalize().into();
        let frame = self.state.frames;
        let write_topology = frame == 0 || self.state.topology != Some(digest);

        let mut fb = FrameBuf {
            entries: Vec::new(),
            data: Vec::new(),
        };
        self.chunk(
            &mut fb,
            frame,
            "configuration/step",
            GsdType::U64,
            1,
            1,
            &f.step.to_le_bytes(),
        )?;
        self.chunk(
            &mut fb,
            frame,
            "particles/N",
            GsdType::U32,
            1,
            1,
            &(n as u32).to_le_bytes(),
        )?;
        let pos: Vec<f32> = f.positions.iter().flatten().copied().collect();
        self.chunk(
            &mut fb,
            frame,
            "particles/position",
            GsdType::F32,
            n,
            3,
            &le32(&pos),
        )?;
        if write_topology {
            for (name, ty, rows, m, bytes) in &topo {
                self.chunk(&mut fb, frame, name, *ty, *rows, *m, bytes)?;
            }
        }
        self.chunk(
            &mut fb,
            frame,
            "log/time_s",
            GsdType::F64,
            1,
            1,
            &f.time_s.to_le_bytes(),
        )?;
        self.chunk(
            &mut fb,
            frame,
            "log/particles/dilation",
            GsdType::F32,
            n,
            1,
            &le32(f.dilation),
        )?;
        let disp: Vec<f32> = f.displacement.iter().flatten().copied().collect();
        self.chunk(
            &mut fb,
            frame,
            "log/particles/displacement",
            GsdType::F32,
            n,
            3,
            &le32(&disp),
        )?;
        self.commit(fb)?;
        if frame == 0 {
            self.state.topology = Some(digest);
        }
        Ok(())
    }

    /// Register `name` (new names are only committed to the file in [`commit`](Self::commit)).
    fn name_id(&mut self, name: &str) -> io::Result<u16> {
        if let Some(i) = self.state.names.iter().position(|s| s == name) {
            return Ok(i as u16);
        }
        if self.state.names.len() >= u16::MAX as usize {
            return Err(invalid("GSD name list full".into()));
        }
        self.state.names.push(name.to_string());
        Ok((self.state.names.len() - 1) as u16)
    }

    #[allow(clippy::too_many_arguments)]
    fn chunk(
        &mut self,
        fb: &mut FrameBuf,
        frame: u64,
        name: &str,
        ty: GsdType,
        n: usize,
        m: u32,
        bytes: &[u8],
    ) -> io::Result<()> {
        debug_assert_eq!(bytes.len(), n * m as usize * ty.size());
        let id = self.name_id(name)?;
        fb.entries.push(IndexEntry {
            frame,
            n: n as u64,
            location: fb.data.len() as i64, // relative; fixed up in commit
            m,
            id,
            type_code: ty as u8,
            flags: 0,
        });
        fb.data.extend_from_slice(bytes);
        Ok(())
    }

    /// Write the frame's data, then the name list, then the index entries; a block that has to
    /// grow is written whole at the end of the file and then the header repointed to it.
    fn commit(&mut self, mut fb: FrameBuf) -> io::Result<()> {
        let data_start = self.state.file_size;
        for e in &mut fb.entries {
            // zero-length chunks still get a nonzero location (location 0 ends the index)
            e.location += data_start as i64;
        }
        fb.entries.sort_by_key(|e| e.id);
        self.file.seek(SeekFrom::Start(data_start))?;
        self.file.write_all(&fb.data)?;
        self.state.file_size += fb.data.len() as u64;

        // name list
        let bytes: Vec<u8> = self
            .state
            .names
            .iter()
            .flat_map(|s| s.bytes().chain(std::iter::once(0)))
            .collect();
        if bytes.len() != self.state.namelist_used {
            let allocated = self.state.header.namelist_allocated_entries as usize * NAME_UNIT;
            // keep at least one 0 byte after the last name: it ends the list and the block
            if bytes.len() < allocated {
                let at = self.state.header.namelist_location + self.state.namelist_used as u64;
                self.file.seek(SeekFrom::Start(at))?;
                self.file.write_all(&bytes[self.state.namelist_used..])?;
            } else {
                let size = (bytes.len() + 1).div_ceil(NAME_UNIT).max(1) * NAME_UNIT * 2;
                let mut block = bytes.clone();
                block.resize(size, 0);
                self.file.seek(SeekFrom::Start(self.state.file_size))?;
                self.file.write_all(&block)?;
                self.state.header.namelist_location = self.state.file_size;
                self.state.header.namelist_allocated_entries = (size / NAME_UNIT) as u64;
                self.state.file_size += size as u64;
                // repoint now: the old index stays valid with the (longer) new name list, but
                // new entries must not reference names the header cannot reach
                self.write_header()?;
            }
            self.state.namelist_used = bytes.len();
        }

        // index
        let first_new = self.state.index.len();
        self.state.index.extend_from_slice(&fb.entries);
        let allocated = self.state.header.index_allocated_entries as usize;
        // keep one free slot so that a location-0 entry always ends the list (as gsd.c does)
        if self.state.index.len() < allocated {
            let at = self.state.header.index_location + (first_new * INDEX_ENTRY_SIZE) as u64;
            let bytes: Vec<u8> = fb.entries.iter().flat_map(|e| e.to_bytes()).collect();
            self.file.seek(SeekFrom::Start(at))?;
            self.file.write_all(&bytes)?;
        } else {
            let mut new_alloc = allocated.max(1) * 2;
            while new_alloc <= self.state.index.len() {
                new_alloc *= 2;
            }
            let mut block: Vec<u8> = self.state.index.iter().flat_map(|e| e.to_bytes()).collect();
            block.resize(new_alloc * INDEX_ENTRY_SIZE, 0);
            self.file.seek(SeekFrom::Start(self.state.file_size))?;
            self.file.write_all(&block)?;
            self.state.header.index_location = self.state.file_size;
            self.state.header.index_allocated_entries = new_alloc as u64;
            self.state.file_size += block.len() as u64;
            self.write_header()?;
        }
        self.state.frames += 1;
        Ok(())
    }

    /// Rewrite the header (after the blocks it points to are in place).
    fn write_header(&mut self) -> io::Result<()> {
        self.file.seek(SeekFrom::Start(0))?;
        self.file.write_all(&self.state.header.to_bytes()?)
    }

    /// Flush, fsync, rename `<path>.part` to `path` and fsync the directory.
    pub fn finish(mut self) -> io::Result<()> {
        self.file.flush()?;
        self.file.sync_all()?;
        drop(self.file);
        std::fs::rename(&self.part, &self.path)?;
        if let Some(dir) = self.path.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            // best effort: not every platform can open a directory
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

/// Check lengths and references; returns N.
fn validate(f: &TrajectoryFrame) -> io::Result<usize> {
    let n = f.positions.len();
    if n > u32::MAX as usize || f.bonds.len() > u32::MAX as usize {
        return Err(invalid(
            "GSD frame: more than u32::MAX particles or bonds".into(),
        ));
    }
    for (what, len) in [
        ("typeid", f.typeid.len()),
        ("diameter", f.diameter.len()),
        ("chain_id", f.chain_id.len()),
        ("direction", f.direction.len()),
    ] {
        if len != n {
            return Err(invalid(format!(
                "GSD frame: {what} has {len} entries for {n} particles"
            )));
        }
    }
    if f.bond_typeid.len() != f.bonds.len() {
        return Err(invalid(format!(
            "GSD frame: bond_typeid has {} entries for {} bonds",
            f.bond_typeid.len(),
            f.bonds.len()
        )));
    }
    if let Some(t) = f.typeid.iter().find(|&&t| t as usize >= f.type_names.len()) {
        return Err(invalid(format!(
            "GSD frame: particle type id {t} >= {} type names",
            f.type_names.len()
        )));
    }
    if let Some(t) = f
        .bond_typeid
        .iter()
        .find(|&&t| t as usize >= f.bond_type_names.len())
    {
        return Err(invalid(format!(
            "GSD frame: bond type id {t} >= {} bond type names",
            f.bond_type_names.len()
        )));
    }
    if let Some(b) = f
        .bonds
        .iter()
        .find(|b| b[0] as usize >= n || b[1] as usize >= n)
    {
        return Err(invalid(format!(
            "GSD frame: bond {b:?} refers past {n} particles"
        )));
    }
    for s in f.type_names.iter().chain(f.bond_type_names) {
        if s.as_bytes().contains(&0) {
            return Err(invalid(format!("GSD frame: type name {s:?} contains NUL")));
        }
    }
    Ok(n)
}

/// Check lengths and references of a membrane frame; returns N.
fn validate_membrane(f: &MembraneFrame) -> io::Result<usize> {
    let n = f.positions.len();
    if n == 0 || f.triangles.is_empty() {
        return Err(invalid(format!(
            "GSD membrane frame: {n} nodes and {} triangles (at least one of each needed)",
            f.triangles.len()
        )));
    }
    if n > u32::MAX as usize
        || f.bonds.len() > u32::MAX as usize
        || f.triangles.len() > u32::MAX as usize
    {
        return Err(invalid(
            "GSD membrane frame: more than u32::MAX nodes, bonds or triangles".into(),
        ));
    }
    for (what, len) in [
        ("diameter", f.diameter.len()),
        ("clamped", f.clamped.len()),
        ("dilation", f.dilation.len()),
        ("displacement", f.displacement.len()),
    ] {
        if len != n {
            return Err(invalid(format!(
                "GSD membrane frame: {what} has {len} entries for {n} nodes"
            )));
        }
    }
    let past = |i: &u32| *i as usize >= n;
    if let Some(b) = f.bonds.iter().find(|b| b.iter().any(past)) {
        return Err(invalid(format!(
            "GSD membrane frame: bond {b:?} refers past {n} nodes"
        )));
    }
    if let Some(t) = f.triangles.iter().find(|t| t.iter().any(past)) {
        return Err(invalid(format!(
            "GSD membrane frame: triangle {t:?} refers past {n} nodes"
        )));
    }
    Ok(n)
}

/// HOOMD type-name table: `rows × (max_len + 1)` int8, each name NUL-padded. `None` if empty.
fn type_name_table(names: &[&str]) -> Option<(usize, u32, Vec<u8>)> {
    if names.is_empty() {
        return None;
    }
    let m = names.iter().map(|s| s.len()).max().unwrap_or(0) + 1;
    let mut bytes = vec![0u8; names.len() * m];
    for (i, s) in names.iter().enumerate() {
        bytes[i * m..i * m + s.len()].copy_from_slice(s.as_bytes());
    }
    Some((names.len(), m as u32, bytes))
}

/// One chunk as listed by [`read_gsd_index`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChunkInfo {
    pub frame: u64,
    pub name: String,
    pub type_code: u8,
    pub n: u64,
    pub m: u32,
    pub location: i64,
}

/// A GSD file's header and index, read back (for tests and tools).
#[derive(Clone, Debug)]
pub struct GsdIndex {
    pub header: GsdHeader,
    pub chunks: Vec<ChunkInfo>,
}

impl GsdIndex {
    /// Number of frames (last entry's frame + 1).
    pub fn frames(&self) -> u64 {
        self.chunks.last().map_or(0, |c| c.frame + 1)
    }

    /// The chunk `name` of `frame`, if present.
    pub fn find(&self, frame: u64, name: &str) -> Option<&ChunkInfo> {
        self.chunks
            .iter()
            .find(|c| c.frame == frame && c.name == name)
    }
}

/// Read the header, name list and index of a v2 GSD file, checking them as the reference reader
/// does (valid types, chunks inside the file, sorted by frame then name id, known name ids).
/// Errors name the file.
pub fn read_gsd_index(path: &Path) -> io::Result<GsdIndex> {
    let with_path = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let mut file = File::open(path).map_err(with_path)?;
    let file_size = file.metadata().map_err(with_path)?.len();
    read_gsd_index_from(&mut file, file_size).map_err(with_path)
}

/// `offset + count × unit` if it lies within `file_size`, else `None` (overflow included).
fn span_end(offset: u64, count: u64, unit: u64, file_size: u64) -> Option<u64> {
    let end = count.checked_mul(unit)?.checked_add(offset)?;
    (end <= file_size).then_some(end)
}

/// [`read_gsd_index`] on any reader holding `file_size` bytes. Every size read from the file is
/// checked against `file_size` before anything is allocated, so a corrupt header cannot make it
/// allocate more than the file holds.
pub fn read_gsd_index_from<R: Read + Seek>(file: &mut R, file_size: u64) -> io::Result<GsdIndex> {
    if file_size < HEADER_SIZE as u64 {
        return Err(corrupt(format!(
            "not a GSD file: {file_size} bytes, shorter than the {HEADER_SIZE}-byte header"
        )));
    }
    let mut hb = [0u8; HEADER_SIZE];
    file.seek(SeekFrom::Start(0))?;
    file.read_exact(&mut hb)?;
    let header = GsdHeader::from_bytes(&hb)?;
    if header.gsd_version >> 16 != 2 {
        return Err(corrupt(format!(
            "GSD file version {:#010x} is not 2.x",
            header.gsd_version
        )));
    }
    let past_end = |what: &str, location: u64, count: u64, unit: usize| {
        corrupt(format!(
            "GSD header: the {what} ({count} × {unit} bytes at byte {location}) lies past the end \
             of the file ({file_size} bytes)"
        ))
    };
    let nl_entries = header.namelist_allocated_entries;
    let ix_entries = header.index_allocated_entries;
    if span_end(
        header.namelist_location,
        nl_entries,
        NAME_UNIT as u64,
        file_size,
    )
    .is_none()
    {
        return Err(past_end(
            "name list",
            header.namelist_location,
            nl_entries,
            NAME_UNIT,
        ));
    }
    if span_end(
        header.index_location,
        ix_entries,
        INDEX_ENTRY_SIZE as u64,
        file_size,
    )
    .is_none()
    {
        return Err(past_end(
            "index",
            header.index_location,
            ix_entries,
            INDEX_ENTRY_SIZE,
        ));
    }
    // Both blocks lie inside the file: their sizes fit in memory as the file does.
    let mut nl = vec![0u8; nl_entries as usize * NAME_UNIT];
    file.seek(SeekFrom::Start(header.namelist_location))?;
    file.read_exact(&mut nl)?;
    if nl.last() != Some(&0) {
        return Err(corrupt(
            "GSD name list is empty or does not end in a 0 byte".into(),
        ));
    }
    let names: Vec<String> = nl
        .split(|&c| c == 0)
        .take_while(|s| !s.is_empty())
        .map(|s| String::from_utf8_lossy(s).into_owned())
        .collect();
    let mut ix = vec![0u8; ix_entries as usize * INDEX_ENTRY_SIZE];
    file.seek(SeekFrom::Start(header.index_location))?;
    file.read_exact(&mut ix)?;
    let mut chunks = Vec::new();
    let mut prev: Option<(u64, u16)> = None;
    for (k, raw) in ix.chunks_exact(INDEX_ENTRY_SIZE).enumerate() {
        let Ok(raw) = <&[u8; INDEX_ENTRY_SIZE]>::try_from(raw) else {
            break;
        };
        let e = IndexEntry::from_bytes(raw);
        if e.location == 0 {
            break;
        }
        let bad = |why: &str| {
            corrupt(format!(
                "GSD index entry {k} (frame {}, name id {}, N = {}, M = {}, type {}, at byte {}): \
                 {why}",
                e.frame, e.id, e.n, e.m, e.type_code, e.location
            ))
        };
        let ty = GsdType::from_code(e.type_code)
            .ok_or_else(|| bad("unknown type code (allowed: 1 to 11)"))?;
        if e.m == 0 {
            return Err(bad("M = 0"));
        }
        let in_file = u64::try_from(e.location)
            .ok()
            .filter(|&loc| loc >= HEADER_SIZE as u64)
            .and_then(|loc| {
                let values = e.n.checked_mul(e.m as u64)?;
                span_end(loc, values, ty.size() as u64, file_size)
            });
        if in_file.is_none() {
            return Err(bad(&format!(
                "its data do not lie between the header and the end of the file ({file_size} \
                 bytes)"
            )));
        }
        if e.frame >= ix_entries {
            return Err(bad(&format!(
                "frame number not below the {ix_entries} index entries"
            )));
        }
        let name = names.get(e.id as usize).ok_or_else(|| {
            bad(&format!(
                "unknown name id (the name list has {} names)",
                names.len()
            ))
        })?;
        if prev.is_some_and(|p| p >= (e.frame, e.id)) {
            return Err(bad("not sorted by frame, then name id"));
        }
        prev = Some((e.frame, e.id));
        chunks.push(ChunkInfo {
            frame: e.frame,
            name: name.clone(),
            type_code: e.type_code,
            n: e.n,
            m: e.m,
            location: e.location,
        });
    }
    Ok(GsdIndex { header, chunks })
}

/// Raw bytes of one chunk (`N × M × size` bytes). Errors name the file.
pub fn read_chunk_bytes(path: &Path, chunk: &ChunkInfo) -> io::Result<Vec<u8>> {
    let with_path = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let mut file = File::open(path).map_err(with_path)?;
    let file_size = file.metadata().map_err(with_path)?.len();
    read_chunk_bytes_from(&mut file, file_size, chunk).map_err(with_path)
}

/// [`read_chunk_bytes`] on any reader holding `file_size` bytes; a chunk that does not lie inside
/// them is refused before anything is allocated.
pub fn read_chunk_bytes_from<R: Read + Seek>(
    file: &mut R,
    file_size: u64,
    chunk: &ChunkInfo,
) -> io::Result<Vec<u8>> {
    let ty = GsdType::from_code(chunk.type_code).ok_or_else(|| {
        corrupt(format!(
            "GSD chunk {} of frame {}: unknown type code {}",
            chunk.name, chunk.frame, chunk.type_code
        ))
    })?;
    let location = u64::try_from(chunk.location).ok();
    let end = location.and_then(|loc| {
        let values = chunk.n.checked_mul(chunk.m as u64)?;
        span_end(loc, values, ty.size() as u64, file_size)
    });
    let (Some(location), Some(end)) = (location, end) else {
        return Err(corrupt(format!(
            "GSD chunk {} of frame {} (N = {}, M = {}, at byte {}) lies outside the file ({} \
             bytes)",
            chunk.name, chunk.frame, chunk.n, chunk.m, chunk.location, file_size
        )));
    };
    let mut buf = vec![0u8; (end - location) as usize];
    file.seek(SeekFrom::Start(location))?;
    file.read_exact(&mut buf)?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame<'a>(
        positions: &'a [[f32; 3]],
        typeid: &'a [u32],
        diameter: &'a [f32],
        chain_id: &'a [u32],
        direction: &'a [i8],
    ) -> TrajectoryFrame<'a> {
        TrajectoryFrame {
            step: 7,
            box_: [10.0, 10.0, 10.0, 0.0, 0.0, 0.0],
            type_names: &["A", "B"],
            positions,
            typeid,
            diameter,
            bonds: &[],
            bond_typeid: &[],
            bond_type_names: &[],
            chain_id,
            direction,
        }
    }

    fn write_n(w: &mut GsdWriter, n: usize) {
        let pos = vec![[1.0, 2.0, 3.0]; n];
        let tid = vec![1u32; n];
        let dia = vec![0.5f32; n];
        let cid = vec![4u32; n];
        let dir = vec![-1i8; n];
        w.write_frame(&frame(&pos, &tid, &dia, &cid, &dir)).unwrap();
    }

    #[test]
    fn versions() {
        assert_eq!(GSD_FILE_VERSION, 0x0002_0000);
        assert_eq!(HOOMD_SCHEMA_VERSION, 0x0001_0004);
    }

    #[test]
    fn header_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.gsd");
        let w = GsdWriter::create(&path).unwrap();
        drop(w);
        let bytes = std::fs::read(part_path(&path)).unwrap();
        assert_eq!(
            bytes[0..8],
            [0xDF, 0x65, 0xDF, 0x65, 0xDF, 0x65, 0xDF, 0x65]
        );
        assert_eq!(u64::from_le_bytes(bytes[8..16].try_into().unwrap()), 256);
        assert_eq!(u64::from_le_bytes(bytes[16..24].try_into().unwrap()), 256);
        let nl = u64::from_le_bytes(bytes[24..32].try_into().unwrap());
        assert_eq!(nl, 256 + 256 * 32);
        assert_eq!(u64::from_le_bytes(bytes[32..40].try_into().unwrap()), 16);
        assert_eq!(
            u32::from_le_bytes(bytes[40..44].try_into().unwrap()),
            0x0001_0004
        );
        assert_eq!(
            u32::from_le_bytes(bytes[44..48].try_into().unwrap()),
            0x0002_0000
        );
        assert!(bytes[48..112].starts_with(b"axonjam "));
        assert_eq!(&bytes[112..118], b"hoomd\0");
        assert!(bytes[118..256].iter().all(|&b| b == 0));
        assert_eq!(bytes.len() as u64, nl + 1024);
        let idx = read_gsd_index(&part_path(&path)).unwrap();
        assert_eq!(idx.frames(), 0);
        assert_eq!(idx.header.schema, "hoomd");
    }

    #[test]
    fn index_entry_bytes_roundtrip() {
        let e = IndexEntry {
            frame: 3,
            n: 5,
            location: 4096,
            m: 3,
            id: 7,
            type_code: GsdType::F32 as u8,
            flags: 0,
        };
        let b = e.to_bytes();
        assert_eq!(b[0..8], 3u64.to_le_bytes());
        assert_eq!(b[8..16], 5u64.to_le_bytes());
        assert_eq!(b[16..24], 4096i64.to_le_bytes());
        assert_eq!(b[24..28], 3u32.to_le_bytes());
        assert_eq!(b[28..30], 7u16.to_le_bytes());
        assert_eq!((b[30], b[31]), (9, 0));
        assert_eq!(IndexEntry::from_bytes(&b), e);
    }

    #[test]
    fn index_lists_chunks_and_data() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        write_n(&mut w, 3);
        write_n(&mut w, 0);
        w.finish().unwrap();
        let idx = read_gsd_index(&path).unwrap();
        assert_eq!(idx.frames(), 2);
        let pos = idx.find(0, "particles/position").unwrap();
        assert_eq!((pos.n, pos.m, pos.type_code), (3, 3, 9));
        let raw = read_chunk_bytes(&path, pos).unwrap();
        assert_eq!(raw[0..4], 1.0f32.to_le_bytes());
        assert_eq!(raw[32..36], 3.0f32.to_le_bytes());
        let types = idx.find(0, "particles/types").unwrap();
        assert_eq!((types.n, types.m, types.type_code), (2, 2, 5));
        assert_eq!(read_chunk_bytes(&path, types).unwrap(), b"A\0B\0");
        // empty frame: N = 0, no per-particle chunks, zero-length log chunks
        let n1 = idx.find(1, "particles/N").unwrap();
        assert_eq!(read_chunk_bytes(&path, n1).unwrap(), 0u32.to_le_bytes());
        assert!(idx.find(1, "particles/position").is_none());
        assert_eq!(idx.find(1, "log/particles/chain_id").unwrap().n, 0);
        assert!(idx.find(0, "bonds/group").is_none());
        assert_eq!(idx.find(0, "bonds/N").unwrap().n, 1);
    }

    #[test]
    fn finish_renames_and_drop_leaves_part() {
        let dir = tempfile::tempdir().unwrap();
        let done = dir.path().join("done.gsd");
        let mut w = GsdWriter::create(&done).unwrap();
        assert_eq!(w.part_path(), dir.path().join("done.gsd.part"));
        write_n(&mut w, 2);
        w.finish().unwrap();
        assert!(done.exists());
        assert!(!part_path(&done).exists());

        let killed = dir.path().join("killed.gsd");
        let mut w = GsdWriter::create(&killed).unwrap();
        write_n(&mut w, 2);
        drop(w);
        assert!(!killed.exists());
        // the .part file is readable and holds the frame written
        assert_eq!(read_gsd_index(&part_path(&killed)).unwrap().frames(), 1);
    }

    /// A writer resumed from a state taken after `c` frames, after frames up to `k` were
    /// written and lost, ends with the bytes of a writer that never stopped: across the growth
    /// of the index (about frame 21 here) and the first use of names.
    #[test]
    fn resumed_writer_gives_the_same_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let frames = 60;
        let reference = dir.path().join("ref.gsd");
        let mut w = GsdWriter::create(&reference).unwrap();
        for i in 0..frames {
            write_n(&mut w, i % 4);
        }
        w.finish().unwrap();
        let expected = std::fs::read(&reference).unwrap();
        for (c, k) in [(0, 0), (0, 5), (3, 30), (17, 18), (25, 59), (60, 60)] {
            let path = dir.path().join(format!("r{c}-{k}.gsd"));
            let mut w = GsdWriter::create(&path).unwrap();
            for i in 0..c {
                write_n(&mut w, i % 4);
            }
            let state = w.state();
            for i in c..k {
                write_n(&mut w, i % 4);
            }
            drop(w);
            let mut w = GsdWriter::resume(&path, state.clone()).unwrap();
            assert_eq!(w.frames(), c as u64);
            for i in c..frames {
                write_n(&mut w, i % 4);
            }
            w.finish().unwrap();
            assert!(
                std::fs::read(&path).unwrap() == expected,
                "checkpoint {c}, lost to {k}"
            );
            // a file shorter than its checkpoint is refused
            if c > 0 {
                let short = dir.path().join(format!("s{c}.gsd"));
                std::fs::write(part_path(&short), &expected[..100]).unwrap();
                let e = GsdWriter::resume(&short, state).unwrap_err();
                assert!(e.to_string().contains("fewer than"), "{e}");
            }
        }
    }

    #[test]
    fn index_and_namelist_grow() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        for i in 0..100 {
            write_n(&mut w, i % 4);
            if i % 10 == 0 {
                // valid after every frame
                let idx = read_gsd_index(w.part_path()).unwrap();
                assert_eq!(idx.frames(), i as u64 + 1);
            }
        }
        let part = w.part_path().to_path_buf();
        let h = read_gsd_index(&part).unwrap().header;
        assert!(h.index_allocated_entries > INITIAL_INDEX_ENTRIES as u64);
        assert!(h.index_location > HEADER_SIZE as u64);
        // force the name list to move: many long names in one frame
        let fb_names: Vec<String> = (0..40).map(|i| format!("log/extra/{i:0>60}")).collect();
        let mut fb = FrameBuf {
            entries: Vec::new(),
            data: Vec::new(),
        };
        for s in &fb_names {
            w.chunk(&mut fb, 100, s, GsdType::U8, 1, 1, &[1]).unwrap();
        }
        w.commit(fb).unwrap();
        w.finish().unwrap();
        let idx = read_gsd_index(&path).unwrap();
        assert_eq!(idx.frames(), 101);
        assert!(idx.header.namelist_allocated_entries > 16);
        assert!(idx.find(100, &fb_names[39]).is_some());
        assert_eq!(idx.find(99, "particles/N").unwrap().n, 1);
    }

    #[test]
    fn rejects_inconsistent_frames() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        let pos = [[0.0; 3]; 2];
        let bad_tid = [0u32, 2];
        let e = w
            .write_frame(&frame(&pos, &bad_tid, &[1.0; 2], &[0; 2], &[1; 2]))
            .unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        let e = w
            .write_frame(&frame(&pos, &[0, 1], &[1.0; 1], &[0; 2], &[1; 2]))
            .unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        let mut f = frame(&pos, &[0, 1], &[1.0; 2], &[0; 2], &[1; 2]);
        f.bonds = &[[0, 2]];
        f.bond_typeid = &[0];
        f.bond_type_names = &["b"];
        assert!(w.write_frame(&f).is_err());
        assert_eq!(w.frames(), 0);
        f.bonds = &[[0, 1]];
        w.write_frame(&f).unwrap();
        assert_eq!(w.frames(), 1);
    }

    /// A membrane of `n` nodes in a ring, with time- and `k`-dependent positions and data.
    struct Membrane {
        positions: Vec<[f32; 3]>,
        diameter: Vec<f32>,
        clamped: Vec<u8>,
        bonds: Vec<[u32; 2]>,
        triangles: Vec<[u32; 3]>,
        dilation: Vec<f32>,
        displacement: Vec<[f32; 3]>,
    }

    impl Membrane {
        fn new(n: u32, k: u32) -> Self {
            let f = k as f32;
            Membrane {
                positions: (0..n).map(|i| [i as f32, f * 0.5, -f]).collect(),
                diameter: vec![0.03; n as usize],
                clamped: (0..n).map(|i| u8::from(i < 2)).collect(),
                bonds: (0..n).map(|i| [i, (i + 1) % n]).collect(),
                triangles: (0..n).map(|i| [i, (i + 1) % n, (i + 2) % n]).collect(),
                dilation: (0..n).map(|i| 0.01 * (i + k) as f32).collect(),
                displacement: (0..n).map(|i| [f, i as f32, -f]).collect(),
            }
        }

        fn view(&self, k: u64) -> MembraneFrame<'_> {
            MembraneFrame {
                step: 10 * k,
                time_s: 0.5 * k as f64,
                box_: [4.0, 2.0, 2.0, 0.0, 0.0, 0.0],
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

    const TOPOLOGY: [&str; 11] = [
        "configuration/dimensions",
        "configuration/box",
        "particles/types",
        "particles/typeid",
        "particles/diameter",
        "bonds/N",
        "bonds/types",
        "bonds/typeid",
        "bonds/group",
        TRIANGLES_CHUNK,
        "log/particles/clamped",
    ];
    const EVERY_FRAME: [&str; 6] = [
        "configuration/step",
        "particles/N",
        "particles/position",
        "log/time_s",
        "log/particles/dilation",
        "log/particles/displacement",
    ];

    fn f32s(path: &Path, c: &ChunkInfo) -> Vec<f32> {
        read_chunk_bytes(path, c)
            .unwrap()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }

    /// The topology is written in frame 0 and in the frames where it differs from frame 0's
    /// (frame 3: one more bond), not in the others; the rest in every frame, with its values.
    #[test]
    fn membrane_topology_is_written_where_it_differs_from_frame_0() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("membrane.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        let mut changed = Membrane::new(5, 3);
        changed.bonds.push([0, 2]);
        for k in 0..5u32 {
            let m = if k == 3 {
                &changed
            } else {
                &Membrane::new(5, k)
            };
            w.write_membrane_frame(&m.view(k as u64)).unwrap();
        }
        w.finish().unwrap();
        let idx = read_gsd_index(&path).unwrap();
        assert_eq!(idx.frames(), 5);
        for k in 0..5u64 {
            for name in TOPOLOGY {
                assert_eq!(
                    idx.find(k, name).is_some(),
                    k == 0 || k == 3,
                    "{name} in frame {k}"
                );
            }
            for name in EVERY_FRAME {
                assert!(idx.find(k, name).is_some(), "{name} in frame {k}");
            }
            let m = Membrane::new(5, k as u32);
            let dil = idx.find(k, "log/particles/dilation").unwrap();
            assert_eq!((dil.n, dil.m, dil.type_code), (5, 1, 9));
            assert_eq!(f32s(&path, dil), m.dilation);
            let disp = idx.find(k, "log/particles/displacement").unwrap();
            assert_eq!((disp.n, disp.m), (5, 3));
            assert_eq!(f32s(&path, disp)[3..6], m.displacement[1]);
            let t = idx.find(k, "log/time_s").unwrap();
            let bytes = read_chunk_bytes(&path, t).unwrap();
            assert_eq!(
                f64::from_le_bytes(bytes[..].try_into().unwrap()),
                0.5 * k as f64
            );
        }
        let tri = idx.find(0, TRIANGLES_CHUNK).unwrap();
        assert_eq!((tri.n, tri.m, tri.type_code), (5, 3, 3));
        let raw = read_chunk_bytes(&path, tri).unwrap();
        assert_eq!(raw[12..24], [1u32, 2, 3].map(u32::to_le_bytes).concat()[..]);
        assert_eq!(idx.find(3, "bonds/group").unwrap().n, 6);
        assert_eq!(
            read_chunk_bytes(&path, idx.find(0, "particles/types").unwrap()).unwrap(),
            b"node\0"
        );
        assert_eq!(
            read_chunk_bytes(&path, idx.find(0, "bonds/types").unwrap()).unwrap(),
            b"actin\0"
        );
    }

    /// A membrane writer resumed from a state taken after `c` frames ends with the bytes of one
    /// that never stopped, also when frames after the checkpoint change the topology and across
    /// the growth of the index (at frame 33).
    #[test]
    fn resumed_membrane_writer_gives_the_same_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let frame = |k: u32| {
            let mut m = Membrane::new(6, k);
            if k % 7 == 5 {
                m.triangles.pop();
            }
            m
        };
        let frames = 40;
        let reference = dir.path().join("ref.gsd");
        let mut w = GsdWriter::create(&reference).unwrap();
        for k in 0..frames {
            w.write_membrane_frame(&frame(k).view(k as u64)).unwrap();
        }
        w.finish().unwrap();
        let expected = std::fs::read(&reference).unwrap();
        for (c, lost) in [(0, 3), (1, 1), (4, 12), (13, 39), (36, 38)] {
            let path = dir.path().join(format!("r{c}.gsd"));
            let mut w = GsdWriter::create(&path).unwrap();
            for k in 0..c {
                w.write_membrane_frame(&frame(k).view(k as u64)).unwrap();
            }
            let state = w.state();
            for k in c..lost {
                w.write_membrane_frame(&frame(k).view(k as u64)).unwrap();
            }
            drop(w);
            let mut w = GsdWriter::resume(&path, state).unwrap();
            for k in c..frames {
                w.write_membrane_frame(&frame(k).view(k as u64)).unwrap();
            }
            w.finish().unwrap();
            assert!(std::fs::read(&path).unwrap() == expected, "checkpoint {c}");
        }
        let idx = read_gsd_index(&reference).unwrap();
        assert_eq!(idx.find(5, TRIANGLES_CHUNK).unwrap().n, 5);
        assert!(idx.find(6, TRIANGLES_CHUNK).is_none());
    }

    #[test]
    fn rejects_inconsistent_membrane_frames() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.gsd");
        let mut w = GsdWriter::create(&path).unwrap();
        let mut m = Membrane::new(4, 0);
        m.triangles[1][2] = 4;
        let e = w.write_membrane_frame(&m.view(0)).unwrap_err();
        assert!(
            e.to_string()
                .contains("triangle [1, 2, 4] refers past 4 nodes"),
            "{e}"
        );
        let mut m = Membrane::new(4, 0);
        m.bonds.push([4, 0]);
        assert!(w.write_membrane_frame(&m.view(0)).is_err());
        let mut m = Membrane::new(4, 0);
        m.dilation.pop();
        let e = w.write_membrane_frame(&m.view(0)).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(
            e.to_string().contains("dilation has 3 entries for 4 nodes"),
            "{e}"
        );
        let mut m = Membrane::new(4, 0);
        m.triangles.clear();
        assert!(w.write_membrane_frame(&m.view(0)).is_err());
        assert_eq!(w.frames(), 0);
        w.write_membrane_frame(&Membrane::new(4, 0).view(0))
            .unwrap();
        assert_eq!(w.frames(), 1);
    }
}
