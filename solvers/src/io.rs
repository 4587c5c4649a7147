//! The grasp file format (JSON) and its reader and writer.
//!
//! ```json
//! {"name": "optional", "shape": {"sphere": {"radius": 0.03}}, "contacts": [
//!   {"position": [x, y, z], "normal": [x, y, z], "mu": 0.5, "mu_spin": 0.02},
//!   {"position": [x, y, z], "normal": [x, y, z], "tangent": [x, y, z], "mu": 0.5}
//! ]}
//! ```
//!
//! `normal` is the inward direction the finger pushes along (any finite non-zero vector; it is
//! normalized). `mu` is required; `mu_spin` (a length, in the file's units) defaults to 0, a hard
//! finger; `tangent` optionally fixes the first tangent direction (reported tangential forces are
//! along it). `shape` optionally names the object's surface, centred at the origin, as the
//! dataset generator writes it (`sphere`, `box`, `cylinder` along z, `ellipsoid`;
//! [`Shape`](crate::random::Shape)); only `graspbench draw` reads it. Unknown fields are rejected, so a misspelt `mu_spin` is an error rather than a hard
//! finger.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::model::{Contact, Grasp, GraspError};

/// Why a grasp file could not be loaded: the error of the layer that failed, kept as the
/// [`source`](std::error::Error::source), with the file's path where there is one. The `Display`
/// is one line naming the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum GraspFileError {
    /// The file could not be read.
    #[error("cannot read grasp file {}: {source}", one_line(&path.display().to_string()))]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a grasp document (syntax, a missing or unknown field, a wrong type).
    #[error("{}malformed grasp JSON: {}", prefix(path), one_line(&source.to_string()))]
    Json {
        /// The file, when the text came from one.
        path: Option<PathBuf>,
        /// serde_json's error, with its line and column.
        #[source]
        source: serde_json::Error,
    },
    /// The document parses but does not define a valid grasp.
    #[error("{}{source}", prefix(path))]
    Invalid {
        /// The file, when the text came from one.
        path: Option<PathBuf>,
        /// Which contact and field is wrong.
        #[source]
        source: GraspError,
    },
}

/// `text` on one line: control characters (a newline inside a quoted JSON key, say) escaped as
/// Rust writes them (`\n`), everything else kept. Every error that quotes its input goes
/// through this, so that a message is always one line.
pub fn one_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

fn prefix(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", one_line(&p.display().to_string())))
        .unwrap_or_default()
}

impl GraspFileError {
    fn at(self, file: &Path) -> GraspFileError {
        match self {
            GraspFileError::Json { source, .. } => GraspFileError::Json {
                path: Some(file.to_path_buf()),
                source,
            },
            GraspFileError::Invalid { source, .. } => GraspFileError::Invalid {
                path: Some(file.to_path_buf()),
                source,
            },
            read => read,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shape: Option<crate::random::Shape>,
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
    pub fn from_json(text: &str) -> Result<Grasp, GraspFileError> {
        let file: GraspFile = serde_json::from_str(text)
            .map_err(|source| GraspFileError::Json { path: None, source })?;
        let mut grasp = file
            .contacts
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                Contact::with_tangent(i, c.position, c.normal, c.tangent, c.mu, c.mu_spin)
            })
            .collect::<Result<Vec<_>, _>>()
            .and_then(Grasp::new)
            .map_err(|source| GraspFileError::Invalid { path: None, source })?;
        if let Some(shape) = &file.shape {
            shape.validate().map_err(|e| GraspFileError::Json {
                path: None,
                source: <serde_json::Error as serde::de::Error>::custom(format!("shape: {e}")),
            })?;
        }
        grasp.name = file.name;
        grasp.shape = file.shape;
        Ok(grasp)
    }

    /// Reads a grasp file.
    pub fn load(path: &Path) -> Result<Grasp, GraspFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| GraspFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Grasp::from_json(&text).map_err(|e| e.at(path))
    }

    /// The grasp in the JSON format above (normals as stored, i.e. unit; tangents included).
    pub fn to_json(&self) -> String {
        let file = GraspFile {
            name: self.name.clone(),
            shape: self.shape,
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
        assert_eq!(g.shape, None);
        let with_shape = r#"{"shape": {"box": {"half_extents": [1, 0.5, 0.2]}}, "contacts": [
            {"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5}]}"#;
        let g = Grasp::from_json(with_shape).unwrap();
        assert_eq!(
            g.shape,
            Some(crate::random::Shape::Box {
                half_extents: [1.0, 0.5, 0.2]
            })
        );
        assert_eq!(Grasp::from_json(&g.to_json()).unwrap(), g);
        let bad = Grasp::from_json(&with_shape.replace("0.5, 0.2", "-0.5, 0.2"))
            .unwrap_err()
            .to_string();
        assert!(bad.contains("shape") && bad.contains("positive"), "{bad}");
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

    #[test]
    fn load_keeps_the_typed_error_and_its_source() {
        use std::error::Error;
        let missing = Path::new("/nonexistent/grasp.json");
        let e = Grasp::load(missing).unwrap_err();
        assert!(matches!(&e, GraspFileError::Read { path, .. } if path == missing));
        let io = e
            .source()
            .unwrap()
            .downcast_ref::<std::io::Error>()
            .unwrap();
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        assert!(
            e.to_string()
                .starts_with("cannot read grasp file /nonexistent/grasp.json: ")
        );

        let dir = std::env::temp_dir().join(format!("grasp-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("zero-normal.json");
        std::fs::write(
            &file,
            r#"{"contacts": [{"position": [0,0,0], "normal": [0,0,0], "mu": 0.5}]}"#,
        )
        .unwrap();
        let e = Grasp::load(&file).unwrap_err();
        let GraspFileError::Invalid { path, source } = &e else {
            panic!("{e:?}");
        };
        assert_eq!(path.as_deref(), Some(file.as_path()));
        assert_eq!(*source, GraspError::ZeroNormal { contact: 0 });
        assert_eq!(
            e.to_string(),
            format!(
                "{}: contacts[0].normal is zero: a contact needs a non-zero inward normal",
                file.display()
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
