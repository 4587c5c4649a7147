//! Dataset files: a set of grasps, each with the wrenches it is queried with, as one JSON
//! document (schema in the README, "Dataset files").
//!
//! A dataset is what a sweep runs on and what `graspbench generate` writes. Each grasp carries
//! three kinds of queries, all required resultant wrenches `w_res` in the grasp's units:
//! uniform random directions, task wrenches (gravity of a held mass plus a disturbance) and
//! trajectories (sequences of nearby wrenches, for warm starts). A generated dataset also holds
//! the generator's settings and seed, so `graspbench generate --regenerate FILE` rewrites it bit
//! for bit; a hand-made one has none.
//!
//! Reading is strict: unknown fields, a wrong format name or version, a grasp that does not
//! parse, a non-finite wrench or generator settings out of range are one-line errors naming the
//! field (`grasps[3].tasks[7]`, `generator.family.mu`). Numbers are read with correct rounding
//! (serde_json's `float_roundtrip`), so a wrench written and read back is the same `f64`.

use std::collections::BTreeSet;
use std::path::Path;

use grasp_solvers::random::{GraspSampler, Shape};
use grasp_solvers::{Grasp, Wrench};
use serde::{Deserialize, Serialize};

/// The `format` field every dataset file starts with.
pub const FORMAT: &str = "graspbench-dataset";
/// The schema version this build reads and writes.
pub const VERSION: u32 = 1;

/// The three kinds of queries a grasp carries, in the order sweeps run them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QueryKind {
    /// Directions uniform on the unit sphere of scaled wrench space.
    Directions,
    /// Gravity of a held mass in a random orientation plus a bounded disturbance.
    Tasks,
    /// Random walks of nearby wrenches, queried in order (warm starts).
    Trajectories,
}

impl QueryKind {
    /// Every kind, in run order.
    pub const ALL: [QueryKind; 3] = [
        QueryKind::Directions,
        QueryKind::Tasks,
        QueryKind::Trajectories,
    ];

    /// The name used in files and configs.
    pub fn name(self) -> &'static str {
        match self {
            QueryKind::Directions => "directions",
            QueryKind::Tasks => "tasks",
            QueryKind::Trajectories => "trajectories",
        }
    }
}

impl std::fmt::Display for QueryKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One grasp of a dataset with its queries.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetGrasp {
    /// Identifier, unique in the dataset (for example `m4-007`: 4 contacts, 8th draw).
    pub id: String,
    /// The grasp.
    pub grasp: Grasp,
    /// Its closure margin when the generator drew it (see `grasp_solvers::closure`).
    pub margin: Option<f64>,
    /// Draws the generator rejected before this grasp.
    pub rejected: Option<usize>,
    /// Uniform random directions (grasp units).
    pub directions: Vec<Wrench>,
    /// Task wrenches (grasp units).
    pub tasks: Vec<Wrench>,
    /// Trajectories: each a sequence of wrenches (grasp units), queried in order.
    pub trajectories: Vec<Vec<Wrench>>,
}

impl DatasetGrasp {
    /// Number of queries of `kind` (trajectory steps for trajectories).
    pub fn count(&self, kind: QueryKind) -> usize {
        match kind {
            QueryKind::Directions => self.directions.len(),
            QueryKind::Tasks => self.tasks.len(),
            QueryKind::Trajectories => self.trajectories.iter().map(Vec::len).sum(),
        }
    }
}

/// A dataset: named grasps with their queries, and how they were generated.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Short name (used in result rows).
    pub name: String,
    /// What the dataset is for.
    pub description: String,
    /// The generator's settings, for a generated dataset.
    pub generator: Option<GeneratorSettings>,
    /// The grasps.
    pub grasps: Vec<DatasetGrasp>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DatasetFile {
    format: String,
    version: u32,
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    generator: Option<GeneratorSettings>,
    grasps: Vec<GraspEntry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspEntry {
    id: String,
    /// A grasp in the grasp-file format, parsed by `Grasp::from_json`.
    grasp: serde_json::Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    margin: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rejected: Option<usize>,
    #[serde(default)]
    directions: Vec<[f64; 6]>,
    #[serde(default)]
    tasks: Vec<[f64; 6]>,
    #[serde(default)]
    trajectories: Vec<Vec<[f64; 6]>>,
}

impl Dataset {
    /// Parses and checks a dataset document; errors name the field.
    pub fn from_json(text: &str) -> Result<Dataset, String> {
        let mut de = serde_json::Deserializer::from_str(text);
        let file: DatasetFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            if path == "." || path.is_empty() || inner.is_syntax() || inner.is_eof() {
                format!("malformed dataset JSON: {inner}")
            } else {
                format!("{path}: {inner}")
            }
        })?;
        if file.format != FORMAT {
            return Err(format!(
                "format: expected \"{FORMAT}\", got \"{}\" (not a dataset file?)",
                file.format
            ));
        }
        if file.version != VERSION {
            return Err(format!(
                "version: this graspbench reads dataset version {VERSION}, the file is version {}",
                file.version
            ));
        }
        if file.name.trim().is_empty() {
            return Err("name: must not be empty".into());
        }
        if let Some(g) = &file.generator {
            g.validate().map_err(|e| format!("generator.{e}"))?;
        }
        if file.grasps.is_empty() {
            return Err("grasps: the dataset has no grasps".into());
        }
        let mut ids = BTreeSet::new();
        let mut grasps = Vec::with_capacity(file.grasps.len());
        for (i, entry) in file.grasps.into_iter().enumerate() {
            let at = |field: &str| format!("grasps[{i}].{field}");
            if entry.id.trim().is_empty() {
                return Err(format!("{}: must not be empty", at("id")));
            }
            if !ids.insert(entry.id.clone()) {
                return Err(format!("{}: '{}' appears twice", at("id"), entry.id));
            }
            let grasp = Grasp::from_json(&entry.grasp.to_string())
                .map_err(|e| format!("{}: {e}", at("grasp")))?;
            let wrenches = |field: &str, list: &[[f64; 6]]| -> Result<Vec<Wrench>, String> {
                list.iter()
                    .enumerate()
                    .map(|(j, w)| {
                        if w.iter().all(|x| x.is_finite()) {
                            Ok(Wrench::from_column_slice(w))
                        } else {
                            Err(format!(
                                "{}[{j}]: a wrench must be 6 finite numbers",
                                at(field)
                            ))
                        }
                    })
                    .collect()
            };
            let directions = wrenches("directions", &entry.directions)?;
            let tasks = wrenches("tasks", &entry.tasks)?;
            let trajectories = entry
                .trajectories
                .iter()
                .enumerate()
                .map(|(t, steps)| {
                    if steps.is_empty() {
                        return Err(format!(
                            "{}[{t}]: a trajectory needs a step",
                            at("trajectories")
                        ));
                    }
                    wrenches(&format!("trajectories[{t}]"), steps)
                })
                .collect::<Result<Vec<_>, _>>()?;
            if directions.is_empty() && tasks.is_empty() && trajectories.is_empty() {
                return Err(format!(
                    "grasps[{i}]: no queries (give directions, tasks or trajectories)"
                ));
            }
            if let Some(m) = entry.margin
                && !m.is_finite()
            {
                return Err(format!("{}: must be finite", at("margin")));
            }
            grasps.push(DatasetGrasp {
                id: entry.id,
                grasp,
                margin: entry.margin,
                rejected: entry.rejected,
                directions,
                tasks,
                trajectories,
            });
        }
        Ok(Dataset {
            name: file.name,
            description: file.description,
            generator: file.generator,
            grasps,
        })
    }

    /// Reads a dataset file; errors start with the path.
    pub fn load(path: &Path) -> Result<Dataset, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read dataset {}: {e}", path.display()))?;
        Dataset::from_json(&text).map_err(|e| format!("dataset {}: {e}", path.display()))
    }

    /// The dataset as JSON: the header fields pretty-printed, one grasp per line (small,
    /// diffable, and the same bytes for the same dataset).
    pub fn to_json(&self) -> String {
        let vec6 = |w: &Wrench| -> [f64; 6] { (*w).into() };
        let mut out = String::from("{\n");
        let field = |out: &mut String, key: &str, value: String| {
            out.push_str(&format!("  \"{key}\": {value},\n"));
        };
        let text = |s: &str| serde_json::to_string(s).expect("strings serialize");
        field(&mut out, "format", text(FORMAT));
        field(&mut out, "version", VERSION.to_string());
        field(&mut out, "name", text(&self.name));
        field(&mut out, "description", text(&self.description));
        if let Some(g) = &self.generator {
            let pretty = serde_json::to_string_pretty(g).expect("settings serialize");
            field(&mut out, "generator", pretty.replace('\n', "\n  "));
        }
        out.push_str("  \"grasps\": [\n");
        for (i, g) in self.grasps.iter().enumerate() {
            let grasp: serde_json::Value =
                serde_json::from_str(&g.grasp.to_json()).expect("a grasp's JSON parses");
            let entry = GraspEntry {
                id: g.id.clone(),
                grasp,
                margin: g.margin,
                rejected: g.rejected,
                directions: g.directions.iter().map(vec6).collect(),
                tasks: g.tasks.iter().map(vec6).collect(),
                trajectories: g
                    .trajectories
                    .iter()
                    .map(|t| t.iter().map(vec6).collect())
                    .collect(),
            };
            out.push_str("    ");
            out.push_str(&serde_json::to_string(&entry).expect("entries serialize"));
            out.push_str(if i + 1 < self.grasps.len() {
                ",\n"
            } else {
                "\n"
            });
        }
        out.push_str("  ]\n}\n");
        out
    }

    /// Writes the dataset to `path`.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        std::fs::write(path, self.to_json())
            .map_err(|e| format!("cannot write dataset {}: {e}", path.display()))
    }
}

/// Everything a dataset is generated from (stored in the dataset as `generator`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorSettings {
    /// Seed of every draw.
    pub seed: u64,
    /// A random grasp family; exactly one of `family` and `grasp_files` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<Family>,
    /// Grasp files (paths relative to where `graspbench` runs, normally the repository root),
    /// used instead of a family.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grasp_files: Vec<String>,
    /// The queries of every grasp.
    #[serde(default)]
    pub queries: QuerySettings,
}

/// A family of random force-closure grasps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Family {
    /// The object surface.
    pub shape: Shape,
    /// Contact counts `[lo, hi]`, inclusive: `count` grasps for each.
    pub contacts: [usize; 2],
    /// Grasps per contact count.
    pub count: usize,
    /// Range of the tangential friction coefficient μ.
    pub mu: [f64; 2],
    /// Range of the torsional friction coefficient μ_s (a length in the shape's unit).
    pub mu_spin: [f64; 2],
    /// Probability that a contact is a hard finger (μ_s = 0).
    pub hard_fraction: f64,
    /// Probability that a contact is frictionless (μ = μ_s = 0).
    pub frictionless_fraction: f64,
    /// Largest tilt of a normal from the surface normal (radians).
    pub normal_noise: f64,
    /// Smallest closure margin accepted.
    pub min_margin: f64,
    /// Draws tried per grasp before giving up.
    pub max_draws: usize,
}

impl Default for Family {
    fn default() -> Self {
        let s = GraspSampler::default();
        Family {
            shape: s.shape,
            contacts: [s.contacts, s.contacts],
            count: 10,
            mu: s.mu,
            mu_spin: s.mu_spin,
            hard_fraction: s.hard_fraction,
            frictionless_fraction: s.frictionless_fraction,
            normal_noise: s.normal_noise,
            min_margin: s.min_margin,
            max_draws: s.max_draws,
        }
    }
}

/// How many queries of each kind, and their parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuerySettings {
    /// Uniform random directions per grasp.
    pub directions: usize,
    /// Task wrenches per grasp.
    pub tasks: usize,
    /// Range of the held mass (kg).
    pub mass: [f64; 2],
    /// Gravitational acceleration (m/s², so forces are in N).
    pub gravity: f64,
    /// Radius of the ball about the object origin the centre of mass is drawn in (length unit).
    pub com_offset: f64,
    /// Bound of the disturbance force (N).
    pub disturbance_force: f64,
    /// Bound of the disturbance torque (N × the grasp's length unit).
    pub disturbance_torque: f64,
    /// Trajectories per grasp.
    pub trajectories: usize,
    /// Wrenches per trajectory.
    pub trajectory_length: usize,
    /// Step of the walk on the unit sphere of scaled wrench space.
    pub trajectory_step: f64,
}

impl Default for QuerySettings {
    fn default() -> Self {
        QuerySettings {
            directions: 50,
            tasks: 0,
            mass: [0.1, 1.0],
            gravity: 9.81,
            com_offset: 0.0,
            disturbance_force: 1.0,
            disturbance_torque: 0.05,
            trajectories: 0,
            trajectory_length: 100,
            trajectory_step: 0.01,
        }
    }
}

impl Family {
    /// Checks the ranges; errors start with the field name. What a family shares with
    /// [`GraspSampler`] is checked by it.
    pub fn validate(&self) -> Result<(), String> {
        let [lo, hi] = self.contacts;
        if lo == 0 || lo > hi || hi > 64 {
            return Err(format!(
                "contacts: range [{lo}, {hi}] must be 1 ≤ lo ≤ hi ≤ 64"
            ));
        }
        if self.count == 0 {
            return Err("count: must be at least 1".into());
        }
        at_most("count", self.count, MAX_COUNT)?;
        at_most("max_draws", self.max_draws, MAX_COUNT)?;
        self.sampler(lo).validate()?;
        if self.hard_fraction + self.frictionless_fraction > 1.0 {
            return Err(format!(
                "hard_fraction: hard_fraction + frictionless_fraction must be ≤ 1, got {}",
                self.hard_fraction + self.frictionless_fraction
            ));
        }
        Ok(())
    }

    /// The grasp sampler of this family for one contact count.
    pub(crate) fn sampler(&self, contacts: usize) -> GraspSampler {
        GraspSampler {
            shape: self.shape,
            contacts,
            mu: self.mu,
            mu_spin: self.mu_spin,
            hard_fraction: self.hard_fraction,
            frictionless_fraction: self.frictionless_fraction,
            normal_noise: self.normal_noise,
            min_margin: self.min_margin,
            max_draws: self.max_draws,
        }
    }
}

/// Largest accepted count of anything a generator makes per grasp or per family (grasps per
/// contact count, draws per grasp, directions, tasks, trajectories, wrenches per trajectory): a
/// config or command line can name any number, and these are allocated and computed from it.
pub const MAX_COUNT: usize = 1_000_000;

/// Largest accepted number of trajectory wrenches per grasp (`trajectories × trajectory_length`).
pub const MAX_QUERIES: usize = 10_000_000;

/// `name: must be at most {limit}` when `n` exceeds it.
pub fn at_most(name: &str, n: usize, limit: usize) -> Result<(), String> {
    if n > limit {
        return Err(format!("{name}: must be at most {limit}, got {n}"));
    }
    Ok(())
}

impl QuerySettings {
    /// Checks the ranges; errors start with the field name.
    pub fn validate(&self) -> Result<(), String> {
        range("mass", self.mass)?;
        for (name, x) in [
            ("gravity", self.gravity),
            ("com_offset", self.com_offset),
            ("disturbance_force", self.disturbance_force),
            ("disturbance_torque", self.disturbance_torque),
        ] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(format!("{name}: must be ≥ 0 and finite, got {x}"));
            }
        }
        if self.tasks > 0 && self.mass[1] * self.gravity == 0.0 && self.disturbance_force == 0.0 {
            return Err(
                "tasks: with zero mass, gravity and disturbance force every task wrench is a pure torque or zero"
                    .into(),
            );
        }
        if self.trajectories > 0 && self.trajectory_length == 0 {
            return Err("trajectory_length: must be at least 1".into());
        }
        if !(self.trajectory_step > 0.0 && self.trajectory_step <= 2.0) {
            return Err(format!(
                "trajectory_step: must be in (0, 2], got {}",
                self.trajectory_step
            ));
        }
        for (name, n) in [
            ("directions", self.directions),
            ("tasks", self.tasks),
            ("trajectories", self.trajectories),
            ("trajectory_length", self.trajectory_length),
        ] {
            at_most(name, n, MAX_COUNT)?;
        }
        if self.trajectories.saturating_mul(self.trajectory_length) > MAX_QUERIES {
            return Err(format!(
                "trajectories: trajectories × trajectory_length must be at most {MAX_QUERIES}, got {} × {}",
                self.trajectories, self.trajectory_length
            ));
        }
        if self.directions + self.tasks + self.trajectories == 0 {
            return Err(
                "directions: every grasp needs queries (directions, tasks or trajectories)".into(),
            );
        }
        Ok(())
    }
}

impl GeneratorSettings {
    /// Checks the settings; errors start with the field path (`family.mu: …`).
    pub fn validate(&self) -> Result<(), String> {
        match (&self.family, self.grasp_files.is_empty()) {
            (Some(f), true) => f.validate().map_err(|e| format!("family.{e}"))?,
            (None, false) => {}
            (Some(_), false) => {
                return Err("family: give either family or grasp_files, not both".into());
            }
            (None, true) => return Err("family: give a family or grasp_files".into()),
        }
        self.queries.validate().map_err(|e| format!("queries.{e}"))
    }
}

fn range(name: &str, r: [f64; 2]) -> Result<(), String> {
    if r[0].is_finite() && r[1].is_finite() && 0.0 <= r[0] && r[0] <= r[1] {
        Ok(())
    } else {
        Err(format!("{name}: range {r:?} must be 0 ≤ lo ≤ hi"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pinch() -> String {
        r#"{"contacts": [
            {"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5, "mu_spin": 0.02},
            {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5, "mu_spin": 0.02}]}"#
            .to_string()
    }

    fn document(grasp_fields: &str) -> String {
        format!(
            r#"{{"format": "graspbench-dataset", "version": 1, "name": "t", "grasps": [
                {{"id": "a", "grasp": {}, {grasp_fields}}}]}}"#,
            pinch()
        )
    }

    #[test]
    fn round_trip_is_exact() {
        let text = document(
            r#""directions": [[0.1, 0.2, 0.30000000000000004, -1e-300, 5, 6]], "trajectories": [[[1,0,0,0,0,0],[0.9,0.1,0,0,0,0]]]"#,
        );
        let d = Dataset::from_json(&text).unwrap();
        assert_eq!(d.grasps[0].directions[0][2], 0.30000000000000004);
        assert_eq!(d.grasps[0].count(QueryKind::Trajectories), 2);
        let again = Dataset::from_json(&d.to_json()).unwrap();
        assert_eq!(again, d);
        assert_eq!(again.to_json(), d.to_json());
    }

    #[test]
    fn errors_name_the_field() {
        let err = |t: String| Dataset::from_json(&t).unwrap_err();
        let e = err(document(r#""directions": [[0.1, 0.2, 0.3, 4, 5]]"#));
        assert!(e.starts_with("grasps[0].directions[0]"), "{e}");
        let e = err(document(r#""directons": [[0.1, 0.2, 0.3, 4, 5, 6]]"#));
        assert!(e.contains("unknown field `directons`"), "{e}");
        let e = err(document(r#""tasks": []"#));
        assert!(e.contains("grasps[0]: no queries"), "{e}");
        let e = err(document(r#""trajectories": [[]]"#));
        assert!(e.contains("grasps[0].trajectories[0]"), "{e}");
        let bad_grasp = format!(
            r#"{{"format": "graspbench-dataset", "version": 1, "name": "t", "grasps": [
                {{"id": "a", "grasp": {}, "tasks": [[1,0,0,0,0,0]]}}]}}"#,
            pinch().replace("\"mu\": 0.5, \"mu_spin\": 0.02}]", "\"mu\": -0.5}]")
        );
        let e = err(bad_grasp);
        assert!(e.starts_with("grasps[0].grasp: "), "{e}");
        assert!(e.contains("mu"), "{e}");
        let e = err(
            document(r#""tasks": [[1,0,0,0,0,0]]"#).replace("\"version\": 1", "\"version\": 9")
        );
        assert!(e.starts_with("version:"), "{e}");
        let e = err("{\"format\": ".into());
        assert!(e.starts_with("malformed dataset JSON"), "{e}");
        assert!(!e.contains('\n'));
    }
}
