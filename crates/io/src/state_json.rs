//! The JSON of the force-check interface (docs/design.md "Force check interface"), exactly:
//!
//! ```text
//! STATE.json: {"params": {"r_m", "k_s_mito", "k_b_mito", "k_M", "phi0", "k_b", "k_AE", "k_S", "k_A",
//!                          "v_a", "v_r", "gamma_m", "gamma_a", "k_tether"},  ("k_tether" optional)
//!              "beads": [[x,y,z], ...],
//!              "chains": [{"direction": 1 | -1, "beads": [indices in order],
//!                          "anchors": [[x,y,z] per bead]}, ...],   ("anchors" optional: docked)
//!              "membrane": {"nodes", "triangles", "spectrin": [[i,j,rest]], "actin": [[i,j,rest]],
//!                           "area0", "hinges": [[i,j,k,l,weight,phi0]]},  ("membrane" optional)
//!              "contact": "nodes" | "faces"}                                    ("contact" optional)
//! output:     {"beads": {"spring", "bend", "steric", "wca", "tether"},
//!              "membrane": {"bending", "area", "spectrin", "actin", "wca"},
//!              "energy": {"spring", "bend", "steric", "wca", "tether", "bending", "area", "spectrin",
//!                         "actin"}}
//! ```

use axonjam_core::check::{CheckReport, CheckState};
use axonjam_core::mesh::{Hinge, Mesh, MeshBond};
use axonjam_core::model::{ForceParams, MembraneContact};
use axonjam_core::sim::Simulation;
use axonjam_core::state::{Direction, Mitochondria, Motion};
use axonjam_core::DVec3;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// The `params` object is [`ForceParams`]; serde's messages call it by this name.
type ParamsJson = ForceParams;

/// How `params` is read and written: [`ForceParams`] field for field (the compiler checks that
/// the two agree), four of them under the paper's capitalised names.
#[derive(Serialize, Deserialize)]
#[serde(remote = "ParamsJson", deny_unknown_fields)]
struct ParamsDef {
    r_m: f64,
    k_s_mito: f64,
    k_b_mito: f64,
    #[serde(rename = "k_M")]
    k_m: f64,
    phi0: f64,
    k_b: f64,
    #[serde(rename = "k_AE")]
    k_ae: f64,
    #[serde(rename = "k_S")]
    k_s: f64,
    #[serde(rename = "k_A")]
    k_a: f64,
    v_a: f64,
    v_r: f64,
    gamma_m: f64,
    gamma_a: f64,
    /// Optional: a state without docked chains does not need it.
    #[serde(default = "paper_k_tether")]
    k_tether: f64,
}

fn paper_k_tether() -> f64 {
    ForceParams::paper().k_tether
}

#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct ChainJson {
    pub direction: i64,
    pub beads: Vec<u32>,
    /// A docked chain's anchor points, one per bead in the order of `beads` (absent: motile).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anchors: Option<Vec<[f64; 3]>>,
}

#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct MembraneJson {
    pub nodes: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub spectrin: Vec<(u32, u32, f64)>,
    pub actin: Vec<(u32, u32, f64)>,
    pub area0: f64,
    pub hinges: Vec<(u32, u32, u32, u32, f64, f64)>,
}

#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct StateJson {
    #[serde(with = "ParamsDef")]
    pub params: ForceParams,
    pub beads: Vec<[f64; 3]>,
    pub chains: Vec<ChainJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub membrane: Option<MembraneJson>,
    /// `"nodes"` (absent) or `"faces"`: what the bead–membrane WCA measures
    /// (`membrane.contact`).
    #[serde(default, skip_serializing_if = "is_nodes")]
    pub contact: MembraneContact,
}

fn is_nodes(c: &MembraneContact) -> bool {
    *c == MembraneContact::Nodes
}

/// `message` with its control characters (a key's `\n` or `\r`, quoted back from the file)
/// escaped, so that it prints as one line.
fn one_line(message: &str) -> String {
    message
        .chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

fn v3(p: &[f64; 3]) -> DVec3 {
    DVec3::from_array(*p)
}

impl StateJson {
    /// Parses and checks a state: every index in range, every bead in exactly one chain,
    /// directions ±1, finite numbers. Errors name the offending entry.
    pub fn parse(text: &str) -> Result<StateJson, String> {
        serde_json::from_str(text).map_err(|e| one_line(&format!("invalid state JSON: {e}")))
    }

    pub fn to_check_state(&self) -> Result<CheckState, String> {
        let params = self.params.clone();
        if params.r_m.is_nan() || params.r_m <= 0.0 {
            return Err(format!("params.r_m = {}: must be > 0", params.r_m));
        }
        let pos: Vec<DVec3> = self.beads.iter().map(v3).collect();
        if let Some(i) = pos.iter().position(|p| !p.is_finite()) {
            return Err(format!("beads[{i}] is not finite"));
        }
        if params.k_tether.is_nan() || params.k_tether < 0.0 {
            return Err(format!(
                "params.k_tether = {}: must be >= 0",
                params.k_tether
            ));
        }
        let mut chains = Vec::with_capacity(self.chains.len());
        for (ci, c) in self.chains.iter().enumerate() {
            let d = Direction::from_sign(c.direction).ok_or_else(|| {
                format!("chains[{ci}].direction = {}: must be 1 or -1", c.direction)
            })?;
            if let Some(a) = &c.anchors {
                if a.len() != c.beads.len() {
                    return Err(format!(
                        "chains[{ci}].anchors has {} points for {} beads: give one per bead",
                        a.len(),
                        c.beads.len()
                    ));
                }
                if let Some(k) = a.iter().position(|p| !v3(p).is_finite()) {
                    return Err(format!("chains[{ci}].anchors[{k}] is not finite"));
                }
            }
            chains.push((d, c.beads.clone()));
        }
        let mut mito = Mitochondria::from_parts(pos, chains)?;
        for (ci, c) in self.chains.iter().enumerate() {
            if let Some(a) = &c.anchors {
                mito.set_motion(ci, Motion::Docked);
                for (&b, p) in c.beads.iter().zip(a) {
                    mito.anchor[b as usize] = v3(p);
                }
            }
        }
        let membrane = match &self.membrane {
            None => None,
            Some(m) => Some(m.to_mesh()?),
        };
        Ok(CheckState {
            params,
            mito,
            membrane,
            contact: self.contact,
        })
    }

    /// The state of a running simulation (used for runaway dumps and `--example-state`).
    pub fn from_simulation(sim: &Simulation, with_membrane: bool) -> StateJson {
        StateJson {
            params: sim.model.force.clone(),
            beads: sim.mito.pos.iter().map(|p| p.to_array()).collect(),
            chains: sim
                .mito
                .chains
                .iter()
                .map(|c| ChainJson {
                    direction: c.direction.as_i8() as i64,
                    beads: c.beads.clone(),
                    anchors: (c.motion == Motion::Docked).then(|| {
                        let a = &sim.mito.anchor;
                        c.beads.iter().map(|&b| a[b as usize].to_array()).collect()
                    }),
                })
                .collect(),
            membrane: with_membrane.then(|| {
                if sim.model.axon.deformable {
                    MembraneJson::from_mesh(&sim.mesh)
                } else {
                    // A fixed axon's run holds only the nodes: the topology is the cylinder's.
                    let mut mesh = Mesh::cylinder(&sim.model.axon);
                    mesh.nodes.clone_from(&sim.mesh.nodes);
                    MembraneJson::from_mesh(&mesh)
                }
            }),
            contact: sim.model.axon.contact,
        }
    }
}

impl MembraneJson {
    pub fn from_mesh(m: &Mesh) -> Self {
        let bonds = |b: &[MeshBond]| b.iter().map(|b| (b.i, b.j, b.rest)).collect();
        MembraneJson {
            nodes: m.nodes.iter().map(|p| p.to_array()).collect(),
            triangles: m.triangles.clone(),
            spectrin: bonds(&m.spectrin),
            actin: bonds(&m.actin),
            area0: m.area0,
            hinges: m
                .hinges
                .iter()
                .map(|h| (h.i, h.j, h.k, h.l, h.weight, h.phi0))
                .collect(),
        }
    }

    pub fn to_mesh(&self) -> Result<Mesh, String> {
        let n = self.nodes.len() as u32;
        let check = |what: &str, idx: usize, ids: &[u32]| {
            if let Some(bad) = ids.iter().find(|&&i| i >= n) {
                Err(format!(
                    "membrane.{what}[{idx}] refers to node {bad}, but there are {n} nodes"
                ))
            } else {
                Ok(())
            }
        };
        for (k, t) in self.triangles.iter().enumerate() {
            check("triangles", k, t)?;
        }
        let bonds = |what: &str, b: &[(u32, u32, f64)]| -> Result<Vec<MeshBond>, String> {
            b.iter()
                .enumerate()
                .map(|(k, &(i, j, rest))| {
                    check(what, k, &[i, j])?;
                    Ok(MeshBond { i, j, rest })
                })
                .collect()
        };
        let spectrin = bonds("spectrin", &self.spectrin)?;
        let actin = bonds("actin", &self.actin)?;
        let mut hinges = Vec::with_capacity(self.hinges.len());
        for (k, &(i, j, kk, l, weight, phi0)) in self.hinges.iter().enumerate() {
            check("hinges", k, &[i, j, kk, l])?;
            hinges.push(Hinge {
                i,
                j,
                k: kk,
                l,
                weight,
                phi0,
            });
        }
        let nodes: Vec<DVec3> = self.nodes.iter().map(v3).collect();
        if let Some(i) = nodes.iter().position(|p| !p.is_finite()) {
            return Err(format!("membrane.nodes[{i}] is not finite"));
        }
        if self.area0.is_nan() || self.area0 <= 0.0 {
            return Err(format!("membrane.area0 = {}: must be > 0", self.area0));
        }
        Ok(Mesh {
            rest_nodes: nodes.clone(),
            clamped: vec![false; nodes.len()],
            nodes,
            triangles: self.triangles.clone(),
            spectrin,
            actin,
            hinges,
            area0: self.area0,
            column_of: Vec::new(),
            column_x: Vec::new(),
            radius0: 1.0,
            column_radius: Vec::new(),
        })
    }
}

fn arr(v: &[DVec3]) -> Value {
    Value::Array(v.iter().map(|p| json!([p.x, p.y, p.z])).collect())
}

/// The output JSON of `axonjam forces`.
pub fn report_json(report: &CheckReport) -> Value {
    let b = &report.beads;
    let e = &report.bead_energy;
    let mut energy = json!({
        "spring": e.spring, "bend": e.bend, "steric": e.steric, "wca": e.wca, "tether": e.tether,
    });
    let mut out = json!({
        "beads": {
            "spring": arr(&b.spring), "bend": arr(&b.bend), "steric": arr(&b.steric),
            "wca": arr(&b.wca), "tether": arr(&b.tether),
        },
    });
    if let Some(m) = &report.membrane {
        out["membrane"] = json!({
            "bending": arr(&m.bending), "area": arr(&m.area), "spectrin": arr(&m.spectrin),
            "actin": arr(&m.actin), "wca": arr(&report.node_wca),
        });
        energy["bending"] = json!(m.energy.bending);
        energy["area"] = json!(m.energy.area);
        energy["spectrin"] = json!(m.energy.spectrin);
        energy["actin"] = json!(m.energy.actin);
    } else {
        for k in ["bending", "area", "spectrin", "actin"] {
            energy[k] = json!(0.0);
        }
        out["membrane"] =
            json!({"bending": [], "area": [], "spectrin": [], "actin": [], "wca": []});
    }
    out["energy"] = energy;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_states_get_clear_errors() {
        let base = r#"{"params": {"r_m": 0.25, "k_s_mito": 100, "k_b_mito": 0.8, "k_M": 40,
            "phi0": 0.02, "k_b": 2e-6, "k_AE": 4e-3, "k_S": 2.06e-4, "k_A": 0.26, "v_a": 1,
            "v_r": 1, "gamma_m": 1, "gamma_a": 1}, "beads": [[0,0,0],[0.5,0,0]], "chains": CHAINS}"#;
        let with = |c: &str| {
            StateJson::parse(&base.replace("CHAINS", c))
                .and_then(|s| s.to_check_state().map(|_| ()))
        };
        assert!(with(r#"[{"direction": 1, "beads": [0, 1]}]"#).is_ok());
        assert!(with(r#"[{"direction": 2, "beads": [0, 1]}]"#)
            .unwrap_err()
            .contains("direction = 2"));
        assert!(with(r#"[{"direction": 1, "beads": [0]}]"#)
            .unwrap_err()
            .contains("bead 1 is in no chain"));
        assert!(with(r#"[{"direction": 1, "beads": [0, 7]}]"#)
            .unwrap_err()
            .contains("there are 2 beads"));
        assert!(StateJson::parse("{")
            .unwrap_err()
            .contains("invalid state JSON"));
        let e = StateJson::parse("{\"params\": {\"r\\r\\n_m\": 1}}").unwrap_err();
        assert!(e.contains("unknown field `r\\r\\n_m`"), "{e}");
        let e = StateJson::parse(r#"{"params": [1, 2]}"#).unwrap_err();
        assert!(
            e.contains("expected struct ParamsJson with 14 elements"),
            "{e}"
        );
    }

    /// A chain with `anchors` is docked at those points (one per bead, finite); `k_tether`
    /// defaults to the program's; the tether energy of a bead 0.1 off its anchor at k_t = 50 is
    /// 0.25.
    #[test]
    fn anchors_dock_a_chain() {
        let base = r#"{"params": {"r_m": 0.25, "k_s_mito": 100, "k_b_mito": 0.8, "k_M": 40,
            "phi0": 0.02, "k_b": 2e-6, "k_AE": 4e-3, "k_S": 2.06e-4, "k_A": 0.26, "v_a": 1,
            "v_r": 1, "gamma_m": 1, "gamma_a": 1 KT}, "beads": [[0,0,0],[0.5,0,0]],
            "chains": [{"direction": -1, "beads": [1, 0], "anchors": ANCHORS}]}"#;
        let state = |kt: &str, anchors: &str| {
            StateJson::parse(&base.replace("KT", kt).replace("ANCHORS", anchors))
                .and_then(|s| s.to_check_state())
        };
        let s = state(", \"k_tether\": 50", "[[0.5, 0.1, 0], [0, 0, 0]]").unwrap();
        assert_eq!(s.mito.tethered, [0, 1]);
        assert_eq!(s.mito.anchor[1], DVec3::new(0.5, 0.1, 0.0));
        let report = axonjam_core::check::evaluate(&s);
        assert!((report.bead_energy.tether - 0.25).abs() < 1e-15);
        assert!((report.beads.tether[1] - DVec3::new(0.0, 5.0, 0.0)).length() < 1e-12);
        let s = state("", "[[0, 0, 0], [0, 0, 0]]").unwrap();
        assert_eq!(s.params.k_tether, ForceParams::paper().k_tether);
        let e = state("", "[[0, 0, 0]]").unwrap_err();
        assert_eq!(
            e,
            "chains[0].anchors has 1 points for 2 beads: give one per bead"
        );
        let e = state(", \"k_tether\": -1", "[[0, 0, 0], [0, 0, 0]]").unwrap_err();
        assert!(e.starts_with("params.k_tether = -1"), "{e}");
        // A docked chain of a run is written with its anchors and read back docked.
        let mut sim = Simulation::new(axonjam_core::model::Model::paper()).unwrap();
        sim.mito.set_motion(0, Motion::Docked);
        let json = StateJson::from_simulation(&sim, false);
        assert!(json.chains[0].anchors.is_some() && json.chains[1].anchors.is_none());
        let back = StateJson::parse(&serde_json::to_string(&json).unwrap())
            .unwrap()
            .to_check_state()
            .unwrap();
        assert_eq!(back.mito.tethered, sim.mito.tethered);
    }

    #[test]
    fn contact_reads_nodes_by_default_and_faces_when_given() {
        let state = StateJson {
            params: ForceParams::paper(),
            beads: vec![],
            chains: vec![],
            membrane: None,
            contact: MembraneContact::Faces,
        };
        let text = serde_json::to_string(&state).unwrap();
        assert!(text.ends_with(r#""contact":"faces"}"#), "{text}");
        let back = StateJson::parse(&text).unwrap().to_check_state().unwrap();
        assert_eq!(back.contact, MembraneContact::Faces);
        let nodes = text.replace(r#","contact":"faces""#, "");
        let back = StateJson::parse(&nodes).unwrap().to_check_state().unwrap();
        assert_eq!(back.contact, MembraneContact::Nodes);
        let bad = text.replace("faces", "edges");
        let e = StateJson::parse(&bad).unwrap_err();
        assert!(e.contains("unknown variant `edges`"), "{e}");
    }

    #[test]
    fn params_round_trip_under_the_paper_names() {
        let state = StateJson {
            params: ForceParams::paper(),
            beads: vec![],
            chains: vec![],
            membrane: None,
            contact: MembraneContact::Nodes,
        };
        let text = serde_json::to_string(&state).unwrap();
        assert!(!text.contains("contact"), "{text}");
        assert!(
            text.starts_with(
                r#"{"params":{"r_m":0.25,"k_s_mito":100.0,"k_b_mito":0.8,"k_M":40.0,"phi0":0.02,"#
            ),
            "{text}"
        );
        for name in ["\"k_AE\"", "\"k_S\"", "\"k_A\"", "\"gamma_a\""] {
            assert!(text.contains(name), "{text}");
        }
        assert_eq!(
            StateJson::parse(&text).unwrap().params,
            ForceParams::paper()
        );
    }
}
