//! The grasp file format (JSON) and its reader and writer.
//!
//! ```json
//! {"name": "optional", "contacts": [
//!   {"position": [x, y, z], "normal": [x, y, z], "mu": 0.5, "mu_spin": 0.02},
//!   {"position": [x, y, z], "normal": [x, y, z], "tangent": [x, y, z], "mu": 0.5}
//! ]}
//! ```
//!
//! `normal` is the inward direction the finger pushes along (any finite non-zero vector; it is
//! normalized). `mu` is required; `mu_spin` (a length, in the file's units) defaults to 0, a hard
//! finger; `tangent` optionally fixes the first tangent direction (reported tangential forces are
//! along it). Unknown fields are rejected, so a misspelt `mu_spin` is an error rather than a hard
//! finger.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::model::{Contact, Grasp, GraspError};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    contacts: Vec<ContactEntry>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactEntry {
    position: [f64; 3],
    normal: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tangent: Option<[f64; 3]>,
    mu: f64,
    #[serde(default)]
    mu_spin: f64,
}

impl Grasp {
    /// Parses a grasp from the JSON format above.
    pub fn from_json(text: &str) -> Result<Grasp, GraspError> {
        let file: GraspFile = serde_json::from_str(text)
            .map_err(|e| GraspError::File(format!("malformed grasp JSON: {e}")))?;
        let contacts = file
            .contacts
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                Contact::with_tangent(i, c.position, c.normal, c.tangent, c.mu, c.mu_spin)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut grasp = Grasp::new(contacts)?;
        grasp.name = file.name;
        Ok(grasp)
    }

    /// Reads a grasp file.
    pub fn load(path: &Path) -> Result<Grasp, GraspError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            GraspError::File(format!("cannot read grasp file {}: {e}", path.display()))
        })?;
        Grasp::from_json(&text).map_err(|e| match e {
            GraspError::File(msg) => GraspError::File(format!("{}: {msg}", path.display())),
            other => GraspError::File(format!("{}: {other}", path.display())),
        })
    }

    /// The grasp in the JSON format above (normals as stored, i.e. unit; tangents included).
    pub fn to_json(&self) -> String {
        let file = GraspFile {
            name: self.name.clone(),
            contacts: self
                .contacts()
                .iter()
                .map(|c| ContactEntry {
                    position: c.position().into(),
                    normal: c.normal().into(),
                    tangent: Some(c.tangent().into()),
                    mu: c.mu(),
                    mu_spin: c.mu_spin(),
                })
                .collect(),
        };
        serde_json::to_string_pretty(&file).expect("a grasp always serializes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let text = r#"{"name": "pinch", "contacts": [
            {"position": [-1, 0, 0], "normal": [2, 0, 0], "mu": 0.5, "mu_spin": 0.02},
            {"position": [1, 0, 0], "normal": [-1, 0, 0], "tangent": [0, 0, 1], "mu": 0.5}]}"#;
        let g = Grasp::from_json(text).unwrap();
        assert_eq!(g.name.as_deref(), Some("pinch"));
        assert_eq!(g.contacts()[0].normal().x, 1.0);
        assert!(g.contacts()[1].is_hard());
        assert_eq!(g.contacts()[1].tangent().z, 1.0);
        assert_eq!(Grasp::from_json(&g.to_json()).unwrap(), g);
    }

    #[test]
    fn bad_files_name_the_problem() {
        let err = |t: &str| Grasp::from_json(t).unwrap_err().to_string();
        assert!(err(r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0.5, "mu_spn": 0.1}]}"#)
            .contains("unknown field `mu_spn`"));
        assert!(err(r#"{"contacts": []}"#).contains("no contacts"));
        assert!(
            err(r#"{"contacts": [{"position": [0,0,0], "normal": [0,0,0], "mu": 0.5}]}"#)
                .contains("contacts[0].normal is zero")
        );
        assert!(
            err(r#"{"contacts": [{"position": [0,0], "normal": [1,0,0], "mu": 0.5}]}"#)
                .contains("malformed grasp JSON")
        );
        assert!(
            err(r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0.5"#)
                .contains("EOF")
        );
    }
}
