//! Saved hierarchies: a versioned binary file with a checksum and the fingerprint of the grasp and
//! magnitude it was built for, so that a controller loads at start-up what was built offline.
//!
//! Layout (little-endian):
//!
//! ```text
//!     magic "GRSPHIER" (8 bytes) · format version u32 · fingerprint u64 · payload length u64
//!     payload: settings, build report and what it was built for (grasp name, contact count,
//!              magnitude, the grasp's fingerprints in order and in any order), JSON, each
//!              length-prefixed; contact count, then the tables
//!              — points, vertex forces, every facet's normal and deletion, the insertions'
//!              children, the roots, the leaves (facet, neighbours, vertices, gap, cone flag
//!              u32: 1 for a facet through the origin, docs/method.md §7.8)
//!     CRC-32 of everything before it (u32)
//! ```
//!
//! Reading checks, in order, each failure a one-line [`StoreError`] naming the problem: the file is
//! long enough and starts with the magic (else it is not a hierarchy file), the version is this
//! one, the checksum matches (truncation and corruption), the fingerprint is the given grasp's and
//! magnitude's (a file built for another grasp is refused, never answered from, and the refusal
//! says from the stored [`BuiltFor`] which differs: the magnitude, the grasp, or only the order of
//! the same contacts — which matters, the tables' forces follow it), and the tables are
//! consistent (indices in range, every leaf's vertex matrix invertible). The vertex inverses and
//! seed facets are recomputed on loading rather than stored. Even a file that passes all this is
//! not trusted further: every answer is certified at query time.
//!
//! [`Hierarchy::inspect`] reads the header and the three records (built for, settings, report)
//! without the grasp: what `graspbench inspect FILE` prints.
//!
//! The CRC is no defence against an edit: anyone can recompute it. So the loader is safe without
//! it: the stored settings pass [`HierarchySettings::validate`] (the command line's ranges)
//! before anything is allocated from them, every table's length is checked against the bytes
//! the file actually holds before it is read, and every index is checked before it is followed.

use std::path::Path;

use super::{BuildReport, Hierarchy, HierarchySettings, StoredLeaf, Tables};
use crate::io::one_line;
use crate::model::{Grasp, Magnitude};
use crate::oracle::{SupportOracle, WrenchSet};

/// The file's first bytes.
pub const MAGIC: [u8; 8] = *b"GRSPHIER";

/// The format version this code writes and reads.
///
/// Version 2 (issue 18): the report names the [`Shape`](super::Shape) (force closure, cone,
/// engine), every leaf carries a cone flag, and the points of a cone hierarchy are not on the axes.
/// The payload also records what the hierarchy was built for ([`BuiltFor`]: the grasp's name,
/// magnitude and fingerprints in order and in any order), read by [`Hierarchy::inspect`].
pub const VERSION: u32 = 2;

const HEADER: usize = 8 + 4 + 8 + 8;

/// Why a hierarchy file could not be used. Each message is one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoreError {
    /// Reading or writing the file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
    /// Not a hierarchy file (wrong magic or too short for a header).
    #[error("not a hierarchy file (it does not start with the hierarchy header)")]
    NotAHierarchy,
    /// Written by another version of the format.
    #[error("hierarchy file format version {found}, this program reads version {expected}")]
    Version {
        /// The file's version.
        found: u32,
        /// The version this code reads.
        expected: u32,
    },
    /// The file is shorter than its header says.
    #[error("hierarchy file is truncated ({found} bytes, the header announces {expected})")]
    Truncated {
        /// Bytes present.
        found: usize,
        /// Bytes the header announces.
        expected: usize,
    },
    /// The checksum does not match: the file was altered or damaged.
    #[error("hierarchy file is corrupt (checksum {found:08x}, expected {expected:08x})")]
    Checksum {
        /// The checksum computed.
        found: u32,
        /// The checksum stored.
        expected: u32,
    },
    /// The file was built for another grasp or magnitude; `reason` says which differs.
    #[error(
        "hierarchy file was built for another grasp or magnitude: {reason} (fingerprint \
         {file:016x}, this grasp under {magnitude} has {grasp:016x})"
    )]
    Mismatch {
        /// The file's fingerprint.
        file: u64,
        /// The fingerprint of the grasp and magnitude given.
        grasp: u64,
        /// The magnitude given.
        magnitude: Magnitude,
        /// Which of grasp and magnitude differs.
        reason: Mismatch,
    },
    /// The checksum matches but the content is inconsistent.
    #[error("hierarchy file is inconsistent: {0}")]
    Corrupt(String),
}

/// Which of grasp and magnitude a hierarchy file was built for differs from the ones given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Mismatch {
    /// The same grasp (contact for contact), another magnitude.
    #[error("it was built for this grasp under {built}, not {given}")]
    Magnitude {
        /// The file's magnitude.
        built: Magnitude,
        /// The magnitude given.
        given: Magnitude,
    },
    /// The same contacts listed in another order. A hierarchy's tables hold per-contact forces in
    /// the grasp's order, so the order matters.
    #[error(
        "it was built for the same contacts in another order{magnitude}, and a hierarchy's forces \
         follow the contacts' order: list them as at the build, or build again"
    )]
    ContactOrder {
        /// `" and under <magnitude>"` when the magnitude differs too, else empty.
        magnitude: String,
    },
    /// Another grasp (its contacts differ).
    #[error("it was built for another grasp ({built}){magnitude}")]
    Grasp {
        /// The file's grasp: its name and contact count.
        built: String,
        /// `" under <magnitude>"` when the magnitude differs too, else empty.
        magnitude: String,
    },
    /// Grasp and magnitude agree but the fingerprint does not (an edited file).
    #[error("its fingerprint does not match what it records")]
    Fingerprint,
}

/// What a hierarchy file was built for, stored in the file so that it can be read without the
/// grasp ([`Hierarchy::inspect`]) and a mismatch can say which of grasp and magnitude differs.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuiltFor {
    /// The grasp's name (from its file), if it had one.
    pub grasp: Option<String>,
    /// Its contact count.
    pub contacts: usize,
    /// The magnitude σ.
    pub magnitude: Magnitude,
    /// [`grasp_fingerprint`] of the grasp: its contacts bit for bit, in order.
    pub grasp_fingerprint: u64,
    /// [`contact_set_fingerprint`] of the grasp: its contacts bit for bit, in any order.
    pub contact_set_fingerprint: u64,
}

impl BuiltFor {
    /// What `grasp` under `magnitude` records.
    pub fn new(grasp: &Grasp, magnitude: Magnitude) -> BuiltFor {
        BuiltFor {
            grasp: grasp.name.clone(),
            contacts: grasp.len(),
            magnitude,
            grasp_fingerprint: grasp_fingerprint(grasp),
            contact_set_fingerprint: contact_set_fingerprint(grasp),
        }
    }

    /// Which of grasp and magnitude differs between this file's and `grasp` under `magnitude`
    /// (`None` when neither does).
    pub fn mismatch(&self, grasp: &Grasp, magnitude: Magnitude) -> Option<Mismatch> {
        let same_grasp = grasp_fingerprint(grasp) == self.grasp_fingerprint;
        let same_magnitude = magnitude == self.magnitude;
        let also = |word: &str| {
            if same_magnitude {
                String::new()
            } else {
                format!(" {word} {}", self.magnitude)
            }
        };
        match (same_grasp, same_magnitude) {
            (true, true) => None,
            (true, false) => Some(Mismatch::Magnitude {
                built: self.magnitude,
                given: magnitude,
            }),
            (false, _) if contact_set_fingerprint(grasp) == self.contact_set_fingerprint => {
                Some(Mismatch::ContactOrder {
                    magnitude: also("and under"),
                })
            }
            (false, _) => Some(Mismatch::Grasp {
                built: format!(
                    "'{}', {} contacts; this one{} has {}",
                    self.grasp.as_deref().unwrap_or("unnamed"),
                    self.contacts,
                    grasp
                        .name
                        .as_deref()
                        .map_or(String::new(), |n| format!(", '{n}',")),
                    grasp.len()
                ),
                magnitude: also("under"),
            }),
        }
    }
}

/// FNV-1a of the grasp's contacts in order (no magnitude): equal for the same grasp file.
pub fn grasp_fingerprint(grasp: &Grasp) -> u64 {
    crate::oracle::fnv1a(
        std::iter::once(grasp.len() as u64).chain(
            grasp
                .contacts()
                .iter()
                .flat_map(crate::oracle::contact_words),
        ),
    )
}

/// FNV-1a of the grasp's contacts in any order: each contact hashed alone, the hashes sorted.
pub fn contact_set_fingerprint(grasp: &Grasp) -> u64 {
    let mut each: Vec<u64> = grasp
        .contacts()
        .iter()
        .map(|c| crate::oracle::fnv1a(crate::oracle::contact_words(c)))
        .collect();
    each.sort_unstable();
    crate::oracle::fnv1a(std::iter::once(grasp.len() as u64).chain(each))
}

/// A hierarchy file's header and build record, read without its grasp
/// ([`Hierarchy::inspect_bytes`]): what it was built for, with which settings, and what the
/// build reached. The file's integrity (magic, version, length, checksum) is checked; its
/// tables are not read.
#[derive(Debug, Clone, PartialEq)]
pub struct HierarchyInfo {
    /// The format version.
    pub version: u32,
    /// The fingerprint of the grasp and magnitude ([`SupportOracle::fingerprint`]).
    pub fingerprint: u64,
    /// What it was built for.
    pub built_for: BuiltFor,
    /// The build's settings (ε, budgets) and the query defaults.
    pub settings: HierarchySettings,
    /// What the build did (its trace is not stored).
    pub report: BuildReport,
    /// The file's size, bytes.
    pub file_bytes: usize,
}

/// Appends little-endian numbers.
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

/// Reads little-endian numbers, every read bounds-checked.
struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], StoreError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| {
                StoreError::Corrupt("a table runs past the end of the payload".into())
            })?;
        let out = &self.data[self.at..end];
        self.at = end;
        Ok(out)
    }
    fn u32(&mut self) -> Result<u32, StoreError> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, StoreError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, StoreError> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// A count of items of `size` bytes each, checked against what is left.
    fn count(&mut self, size: usize) -> Result<usize, StoreError> {
        let n = self.u64()?;
        let left = (self.data.len() - self.at) as u64;
        if n.checked_mul(size as u64).is_none_or(|b| b > left) {
            return Err(StoreError::Corrupt(format!(
                "a table of {n} entries does not fit in the payload"
            )));
        }
        Ok(n as usize)
    }
    fn bytes(&mut self) -> Result<&'a [u8], StoreError> {
        let n = self.count(1)?;
        self.take(n)
    }
    fn vec6(&mut self) -> Result<[f64; 6], StoreError> {
        let mut out = [0.0; 6];
        for x in &mut out {
            *x = self.f64()?;
        }
        Ok(out)
    }
    fn ids6(&mut self) -> Result<[u32; 6], StoreError> {
        let mut out = [0; 6];
        for x in &mut out {
            *x = self.u32()?;
        }
        Ok(out)
    }
}

impl Hierarchy {
    /// The saved form (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut p = Writer(Vec::new());
        let settings = serde_json::to_vec(&self.settings).expect("settings serialize");
        let report = BuildReport {
            trace: Vec::new(),
            ..self.report.clone()
        };
        let report = serde_json::to_vec(&report).expect("report serializes");
        let built_for = serde_json::to_vec(&BuiltFor::new(self.set.grasp(), self.set.magnitude()))
            .expect("the record serializes");
        p.bytes(&settings);
        p.bytes(&report);
        p.bytes(&built_for);
        p.u64(self.set.contact_count() as u64);
        p.u64(self.points.len() as u64);
        for x in &self.points {
            x.iter().for_each(|v| p.f64(*v));
        }
        p.u64(self.forces.len() as u64);
        for f in &self.forces {
            f.iter().for_each(|v| p.f64(*v));
        }
        p.u64(self.facet_normals.len() as u64);
        // A leaf's normal exactly (the loader takes the leaves' normals from this table); a
        // deleted facet's as the descent holds it (`f32`), so that a loaded structure is the saved one.
        for (id, (u, k)) in self.facet_normals.iter().zip(&self.deleted_by).enumerate() {
            match self.leaf_of[id] {
                super::NONE => u.iter().for_each(|v| p.f64(f64::from(*v))),
                leaf => self.leaf_normals[leaf as usize]
                    .iter()
                    .for_each(|v| p.f64(*v)),
            }
            p.u32(*k);
        }
        p.u64(self.children.len() as u64);
        for &(first, count) in &self.children {
            p.u32(first);
            p.u32(count);
        }
        p.u32(self.roots);
        let leaf_facet: Vec<u32> = {
            let mut ids = vec![0u32; self.leaf_normals.len()];
            for (id, &leaf) in self.leaf_of.iter().enumerate() {
                if leaf != super::NONE {
                    ids[leaf as usize] = id as u32;
                }
            }
            ids
        };
        p.u64(self.leaf_normals.len() as u64);
        for i in 0..self.leaf_normals.len() {
            p.u32(leaf_facet[i]);
            self.leaf_walk[i].neighbours.iter().for_each(|v| p.u32(*v));
            self.leaf_records[i].vertices.iter().for_each(|v| p.u32(*v));
            p.f64(self.leaf_gap[i]);
            p.u32(u32::from(self.leaf_cone[i]));
        }
        let payload = p.0;
        let mut out = Writer(Vec::with_capacity(HEADER + payload.len() + 4));
        out.0.extend_from_slice(&MAGIC);
        out.u32(VERSION);
        out.u64(self.set.fingerprint());
        out.u64(payload.len() as u64);
        out.0.extend_from_slice(&payload);
        let crc = crc32fast::hash(&out.0);
        out.u32(crc);
        out.0
    }

    /// Writes the saved form to `path`.
    pub fn save(&self, path: &Path) -> Result<(), StoreError> {
        std::fs::write(path, self.to_bytes()).map_err(|e| StoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Checks a file's header, length and checksum, and reads its three records (settings,
    /// report, what it was built for); returns them with a reader at the tables.
    fn open(bytes: &[u8]) -> Result<(HierarchyInfo, Reader<'_>), StoreError> {
        if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
            return Err(StoreError::NotAHierarchy);
        }
        if bytes.len() < HEADER {
            return Err(StoreError::Truncated {
                found: bytes.len(),
                expected: HEADER + 4,
            });
        }
        let mut header = Reader {
            data: &bytes[..HEADER],
            at: MAGIC.len(),
        };
        let version = header.u32()?;
        if version != VERSION {
            return Err(StoreError::Version {
                found: version,
                expected: VERSION,
            });
        }
        let fingerprint = header.u64()?;
        let length = header.u64()?;
        let expected = usize::try_from(length)
            .ok()
            .and_then(|l| l.checked_add(HEADER + 4))
            .unwrap_or(usize::MAX);
        if bytes.len() != expected {
            return Err(if bytes.len() < expected {
                StoreError::Truncated {
                    found: bytes.len(),
                    expected,
                }
            } else {
                StoreError::Corrupt(format!(
                    "{} bytes after the end the header announces",
                    bytes.len() - expected
                ))
            });
        }
        let body = &bytes[..expected - 4];
        let stored = u32::from_le_bytes(bytes[expected - 4..].try_into().expect("4 bytes"));
        let crc = crc32fast::hash(body);
        if crc != stored {
            return Err(StoreError::Checksum {
                found: crc,
                expected: stored,
            });
        }
        let corrupt = |m: String| StoreError::Corrupt(m);
        let mut r = Reader {
            data: &body[HEADER..],
            at: 0,
        };
        // The CRC guards against damage, not against an edit (anyone can recompute it): the
        // settings are checked against the command line's ranges before anything is allocated
        // from them, and the JSON's own words are escaped into one line.
        let settings: HierarchySettings = serde_json::from_slice(r.bytes()?)
            .map_err(|e| corrupt(format!("settings: {}", one_line(&e.to_string()))))?;
        settings
            .validate()
            .map_err(|e| corrupt(format!("settings: {}", one_line(&e.to_string()))))?;
        let report: BuildReport = serde_json::from_slice(r.bytes()?)
            .map_err(|e| corrupt(format!("report: {}", one_line(&e.to_string()))))?;
        let built_for: BuiltFor = serde_json::from_slice(r.bytes()?)
            .map_err(|e| corrupt(format!("built for: {}", one_line(&e.to_string()))))?;
        let info = HierarchyInfo {
            version,
            fingerprint,
            built_for,
            settings,
            report,
            file_bytes: bytes.len(),
        };
        Ok((info, r))
    }

    /// What a saved hierarchy was built for, its settings and build report, without its grasp
    /// (`graspbench inspect`). The header, length and checksum are checked, the tables are not.
    pub fn inspect_bytes(bytes: &[u8]) -> Result<HierarchyInfo, StoreError> {
        Hierarchy::open(bytes).map(|(info, _)| info)
    }

    /// [`Hierarchy::inspect_bytes`] of the file at `path`.
    pub fn inspect(path: &Path) -> Result<HierarchyInfo, StoreError> {
        let bytes = std::fs::read(path).map_err(|e| StoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Hierarchy::inspect_bytes(&bytes)
    }

    /// Reads a saved hierarchy of `grasp` under `magnitude` (see the module docs for the checks).
    pub fn from_bytes(
        bytes: &[u8],
        grasp: &Grasp,
        magnitude: Magnitude,
    ) -> Result<Hierarchy, StoreError> {
        let (info, mut r) = Hierarchy::open(bytes)?;
        let set = WrenchSet::new(grasp, magnitude);
        if info.fingerprint != set.fingerprint() {
            return Err(StoreError::Mismatch {
                file: info.fingerprint,
                grasp: set.fingerprint(),
                magnitude,
                reason: info
                    .built_for
                    .mismatch(grasp, magnitude)
                    .unwrap_or(Mismatch::Fingerprint),
            });
        }
        let corrupt = |m: String| StoreError::Corrupt(m);
        let HierarchyInfo {
            settings, report, ..
        } = info;
        let m = r.u64()? as usize;
        if m != set.contact_count() {
            return Err(corrupt(format!(
                "{m} contacts recorded, the grasp has {}",
                set.contact_count()
            )));
        }
        let n = r.count(48)?;
        let points = (0..n).map(|_| r.vec6()).collect::<Result<Vec<_>, _>>()?;
        let n = r.count(32)?;
        let mut forces = Vec::with_capacity(n);
        for _ in 0..n {
            forces.push([r.f64()?, r.f64()?, r.f64()?, r.f64()?]);
        }
        let n = r.count(52)?;
        let mut facet_normals = Vec::with_capacity(n);
        let mut deleted_by = Vec::with_capacity(n);
        for _ in 0..n {
            facet_normals.push(r.vec6()?);
            deleted_by.push(r.u32()?);
        }
        let n = r.count(8)?;
        let children = (0..n)
            .map(|_| Ok((r.u32()?, r.u32()?)))
            .collect::<Result<Vec<_>, StoreError>>()?;
        let roots = r.u32()?;
        let n = r.count(4 + 24 + 24 + 8 + 4)?;
        let mut leaves = Vec::with_capacity(n);
        for _ in 0..n {
            let id = r.u32()?;
            let neighbours = r.ids6()?;
            let vertices = r.ids6()?;
            let gap = r.f64()?;
            let cone = match r.u32()? {
                0 => false,
                1 => true,
                k => return Err(corrupt(format!("leaf cone flag {k} (expected 0 or 1)"))),
            };
            let normal = *facet_normals
                .get(id as usize)
                .ok_or_else(|| corrupt(format!("leaf names facet {id}, which does not exist")))?;
            leaves.push(StoredLeaf {
                facet: id,
                neighbours,
                vertices,
                normal,
                gap,
                cone,
            });
        }
        if r.at != r.data.len() {
            return Err(corrupt("unread bytes after the tables".into()));
        }
        Hierarchy::from_tables(Tables {
            set,
            settings,
            points,
            forces,
            facet_normals,
            deleted_by,
            children,
            roots,
            leaves,
            report,
        })
        .map_err(corrupt)
    }

    /// Reads a saved hierarchy from `path` (see [`Hierarchy::from_bytes`]).
    pub fn load(path: &Path, grasp: &Grasp, magnitude: Magnitude) -> Result<Hierarchy, StoreError> {
        let bytes = std::fs::read(path).map_err(|e| StoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Hierarchy::from_bytes(&bytes, grasp, magnitude)
    }
}
