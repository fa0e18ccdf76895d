//! `checkpoint.bin`: everything a run needs to continue with the same bits as one that never
//! stopped.
//!
//! The file is `AXONJAM-CHECKPOINT` and a newline, the format version (u32, little-endian), then
//! a [postcard](https://docs.rs/postcard) encoding of: the SHA-256 of the run's `config.toml`
//! text (a checkpoint of another configuration is refused), the whole [`Simulation`] (state,
//! every random stream, counters, neighbour lists, model) and the [`WriterState`] (observer
//! state and the length of each output stream). postcard writes every `f64` as its 8 bytes, so
//! the state round-trips exactly. The file is replaced atomically (temporary file, fsync,
//! rename): a process killed while writing it leaves the previous checkpoint.
//!
//! A checkpoint is taken after a step and before that step's samples and frames are written;
//! continuing a run starts with those writes.

use crate::run_dir::{write_atomic, WriterState, CHECKPOINT_FILE};
use axonjam_core::sim::Simulation;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs;
use std::io;
use std::path::Path;

/// First bytes of a checkpoint file.
pub const MAGIC: &[u8] = b"AXONJAM-CHECKPOINT\n";
/// Version of the encoding; a checkpoint of another version is refused (the encoding is not
/// self-describing, so any change to a serialized type bumps it).
pub const FORMAT_VERSION: u32 = 7;

/// A checkpoint read back.
#[derive(Debug)]
pub struct Checkpoint {
    /// SHA-256 (hex) of the `config.toml` text of the run.
    pub config_sha256: String,
    pub sim: Simulation,
    pub writer: WriterState,
}

#[derive(Serialize)]
struct Encode<'a> {
    config_sha256: &'a str,
    sim: &'a Simulation,
    writer: &'a WriterState,
}

#[derive(Deserialize)]
struct Decode {
    config_sha256: String,
    sim: Simulation,
    writer: WriterState,
}

/// SHA-256 of `text`, lowercase hex.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The bytes of a checkpoint.
pub fn encode(config_sha256: &str, sim: &Simulation, writer: &WriterState) -> io::Result<Vec<u8>> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    let body = postcard::to_allocvec(&Encode {
        config_sha256,
        sim,
        writer,
    })
    .map_err(|e| io::Error::other(format!("cannot encode the checkpoint: {e}")))?;
    bytes.extend_from_slice(&body);
    Ok(bytes)
}

/// Writes `dir/checkpoint.bin` atomically; errors name the file.
pub fn write(
    dir: &Path,
    config_sha256: &str,
    sim: &Simulation,
    writer: &WriterState,
) -> io::Result<()> {
    let path = dir.join(CHECKPOINT_FILE);
    let bytes = encode(config_sha256, sim, writer)?;
    write_atomic(&path, &bytes)
        .map_err(|e| io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display())))
}

/// Decodes checkpoint bytes (`what` names them in errors) and rebuilds what the encoding leaves
/// out ([`Simulation::restore_derived`]).
pub fn decode(bytes: &[u8], what: &str) -> io::Result<Checkpoint> {
    let bad = |msg: String| io::Error::new(io::ErrorKind::InvalidData, format!("{what}: {msg}"));
    let rest = bytes
        .strip_prefix(MAGIC)
        .ok_or_else(|| bad("not an axonjam checkpoint".into()))?;
    if rest.len() < 4 {
        return Err(bad("truncated".into()));
    }
    let version = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(bad(format!(
            "checkpoint format {version}, this axonjam reads format {FORMAT_VERSION}"
        )));
    }
    let (d, left): (Decode, _) =
        postcard::take_from_bytes(&rest[4..]).map_err(|e| bad(format!("unreadable ({e})")))?;
    if !left.is_empty() {
        return Err(bad(format!("{} bytes after the checkpoint", left.len())));
    }
    let mut sim = d.sim;
    sim.restore_derived().map_err(|e| bad(e.to_string()))?;
    Ok(Checkpoint {
        config_sha256: d.config_sha256,
        sim,
        writer: d.writer,
    })
}

/// Reads `dir/checkpoint.bin`.
pub fn read(dir: &Path) -> io::Result<Checkpoint> {
    let path = dir.join(CHECKPOINT_FILE);
    let bytes = fs::read(&path)
        .map_err(|e| io::Error::new(e.kind(), format!("cannot read {}: {e}", path.display())))?;
    decode(&bytes, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run_dir::RunWriter;
    use axonjam_core::model::Model;

    fn model(deformable: bool) -> Model {
        let mut m = Model::paper();
        m.lifecycle.fission_rate = 1.0;
        m.lifecycle.fusion_rate = 1.0;
        if deformable {
            m.axon.deformable = true;
            m.axon.columns = 61;
            m.axon.length = 2.28;
            m.axon.nodes_per_column = 24;
        }
        m
    }

    fn bits(sim: &Simulation) -> Vec<u64> {
        let m = sim.mito.pos.iter().flat_map(|p| p.to_array());
        let n = sim.mesh.nodes.iter().flat_map(|p| p.to_array());
        m.chain(n).map(f64::to_bits).collect()
    }

    /// A decoded state steps on with the bits of the original, and encodes to the same bytes.
    #[test]
    fn a_decoded_simulation_continues_bit_for_bit() {
        for deformable in [false, true] {
            let dir = tempfile::tempdir().unwrap();
            let mut sim = Simulation::new(model(deformable)).unwrap();
            for _ in 0..300 {
                sim.step().unwrap();
            }
            let mut w = RunWriter::create(dir.path(), "x", deformable, true).unwrap();
            w.sample(&sim).unwrap();
            let state = w.checkpoint_state().unwrap();
            let bytes = encode("abc", &sim, &state).unwrap();
            let ck = decode(&bytes, "test").unwrap();
            assert_eq!(ck.config_sha256, "abc");
            assert_eq!(ck.writer, state);
            let mut again = ck.sim;
            assert_eq!(encode("abc", &again, &state).unwrap(), bytes);
            assert_eq!(again.mesh, sim.mesh);
            for _ in 0..300 {
                sim.step().unwrap();
                again.step().unwrap();
            }
            assert!(bits(&sim) == bits(&again), "deformable = {deformable}");
            assert_eq!(sim.counters, again.counters);
            assert_eq!(sim.sample(), again.sample());
        }
    }

    #[test]
    fn other_formats_and_damage_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let sim = Simulation::new(model(false)).unwrap();
        let mut w = RunWriter::create(dir.path(), "x", false, false).unwrap();
        let state = w.checkpoint_state().unwrap();
        let bytes = encode("abc", &sim, &state).unwrap();
        let mut other = bytes.clone();
        other[MAGIC.len()] = 9;
        let e = decode(&other, "ck").unwrap_err().to_string();
        assert!(e.contains("format 9") && e.starts_with("ck: "), "{e}");
        let e = decode(&bytes[..bytes.len() - 3], "ck")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unreadable"), "{e}");
        let e = decode(b"hello", "ck").unwrap_err().to_string();
        assert!(e.contains("not an axonjam checkpoint"), "{e}");
        assert_eq!(sha256_hex("").len(), 64);
        assert_eq!(
            &sha256_hex("abc")[..8],
            "ba7816bf",
            "SHA-256 test vector (FIPS 180-2)"
        );
    }
}
