//! Command-line arguments: raw flags as clap parses them, checked into typed values.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use grasp_solvers::hierarchy::Refine;
use grasp_solvers::{HierarchySettings, Magnitude, SolverChoice, SolverError, SolverKind, Wrench};

/// Minimum contact forces for multifingered grasps: solve one wrench, or benchmark methods.
#[derive(Debug, Parser)]
#[command(name = "graspbench", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Minimum-σ contact forces for one grasp file and one required wrench.
    Solve(SolveArgs),
    /// Run solvers on the same seeded random grasps and wrenches; report time and accuracy.
    Bench(BenchArgs),
    /// Write a seeded dataset of grasps and query wrenches (JSON).
    Generate(GenerateArgs),
    /// Run a grid of solvers × settings × magnitudes × datasets into a results folder.
    Sweep(SweepArgs),
    /// Join the results folders of a sweep's shards into one.
    Merge(MergeArgs),
    /// Summarize a results folder: Markdown and CSV tables per solver and setting.
    Report(ReportArgs),
    /// Draw the paper's figures (SVG) from a results folder.
    Plot(PlotArgs),
    /// Draw a grasp: contacts, normals, friction cones and, with a wrench, the contact forces.
    Draw(DrawArgs),
    /// Run the sweeps behind every figure and table, then draw and summarize them.
    Reproduce(ReproduceArgs),
    /// Build the polytope hierarchy of one grasp and magnitude offline and save it.
    #[command(after_help = BUILD_HELP)]
    Build(BuildArgs),
    /// What a saved hierarchy (`build --out FILE`) was built for: grasp, magnitude, ε, budgets.
    Inspect(InspectArgs),
}

/// Bytes per MiB.
const MIB: f64 = 1024.0 * 1024.0;

/// The build's stopping rules, after `build --help`'s flags.
const BUILD_HELP: &str = "The build inserts support points until the first of four limits: every \
live facet's certified gap is at most ε (--epsilon), or a budget is met: live facets \
(--max-facets), memory of the finished structure (--max-memory-mib) or time (--max-seconds). \
The summary names the limit that stopped it; `graspbench inspect FILE` shows it again later.";

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Hierarchy file written by `graspbench build`.
    #[arg(value_name = "FILE.gfh")]
    pub file: PathBuf,
    /// Also check it against this grasp file under --magnitude, saying which of the two differs.
    #[arg(long, value_name = "FILE")]
    pub grasp: Option<PathBuf>,
    /// Magnitude of the check against --grasp (default: the file's).
    #[arg(long, value_parser = magnitude_parser(), requires = "grasp")]
    pub magnitude: Option<Magnitude>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A short human-readable table.
    Text,
    /// One JSON document on stdout.
    Json,
}

#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Grasp file (JSON; see the README for the format).
    #[arg(long, value_name = "FILE")]
    pub grasp: PathBuf,
    /// Resultant wrench the contacts must apply (w_res = −w_ext), in the grasp file's units.
    #[arg(long, value_name = "FX,FY,FZ,TX,TY,TZ", allow_hyphen_values = true, value_parser = parse_wrench)]
    pub wrench: Wrench,
    /// Overall force magnitude σ to minimize.
    #[arg(long, default_value = "normal-sum", value_parser = magnitude_parser())]
    pub magnitude: Magnitude,
    /// Solver to use.
    #[arg(long, default_value = "socp", value_parser = solver_parser())]
    pub solver: SolverKind,
    #[command(flatten)]
    pub settings: SolverFlags,
    /// A hierarchy saved by `graspbench build` (with `--solver hierarchy`): loaded instead of
    /// built, after checking it was built for this grasp and magnitude.
    #[arg(long, value_name = "FILE")]
    pub hierarchy: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

#[derive(Debug, Args)]
pub struct BuildArgs {
    /// Grasp file (JSON; see the README for the format).
    #[arg(long, value_name = "FILE")]
    pub grasp: PathBuf,
    /// Overall force magnitude σ.
    #[arg(long, default_value = "normal-sum", value_parser = magnitude_parser())]
    pub magnitude: Magnitude,
    /// Target worst certified facet gap [default: 0.1 under the sum magnitudes, 0.25 under the
    /// max magnitudes].
    #[arg(long, value_name = "E", allow_hyphen_values = true, value_parser = parse_positive)]
    pub epsilon: Option<f64>,
    /// Budget: live facets.
    #[arg(long, value_name = "N", default_value_t = HierarchySettings::default().max_facets)]
    pub max_facets: usize,
    /// Budget: memory the finished structure retains, MiB (its facet tables; the build's
    /// transient heap peak is higher: measured at 2.1–3.0× the budget, `cargo run --release -p
    /// grasp-solvers --example build_memory`).
    #[arg(long, value_name = "MIB", value_parser = parse_positive,
          default_value_t = HierarchySettings::default().max_memory_bytes as f64 / MIB)]
    pub max_memory_mib: f64,
    /// Budget: build time, seconds.
    #[arg(long, value_name = "S", value_parser = parse_positive,
          default_value_t = HierarchySettings::default().max_build_seconds)]
    pub max_seconds: f64,
    /// Where to write the hierarchy.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the build trace (one CSV row per insertion) to FILE.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Settings shared by every solver; unset flags keep each solver's default.
#[derive(Debug, Clone, Args)]
pub struct SolverFlags {
    /// Accuracy: clarabel's tolerances, or the certified relative gap of oracle-based solvers.
    #[arg(long, value_name = "T", allow_hyphen_values = true, value_parser = parse_positive)]
    pub tolerance: Option<f64>,
    /// Generators / facets per contact of the linearized-cone LPs.
    #[arg(long, value_name = "K")]
    pub generators: Option<usize>,
    /// Iteration limit of iterative solvers.
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<usize>,
    /// Target worst certified facet gap of the hierarchy's build.
    #[arg(long, value_name = "E", allow_hyphen_values = true, value_parser = parse_positive)]
    pub epsilon: Option<f64>,
    /// How the hierarchy refines a located facet whose gap exceeds the tolerance: `auto` (the
    /// measured choice per magnitude and tolerance), `pivots`, `newton-facet`, `newton-model`.
    /// Every path is certified the same way; they differ in speed only.
    #[arg(long, value_name = "PATH")]
    pub refine: Option<Refine>,
}

impl SolverFlags {
    /// One line per flag given that none of `solvers` reads: `--generators` outside the
    /// linearized LPs, `--epsilon` outside the hierarchy's build — and with a `saved` hierarchy
    /// (`--hierarchy FILE`), whose ε is the file's. The flag is ignored, and the user told so.
    pub fn unused(&self, solvers: &[SolverKind], saved: bool) -> Vec<String> {
        let names = |kinds: &[SolverKind]| {
            kinds
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut out = Vec::new();
        let lp = [SolverKind::LpInner, SolverKind::LpOuter];
        if self.generators.is_some() && !solvers.iter().any(|k| lp.contains(k)) {
            out.push(format!(
                "--generators applies to lp-inner and lp-outer only, not to {}: ignored",
                names(solvers)
            ));
        }
        if self.epsilon.is_some() {
            if !solvers.contains(&SolverKind::Hierarchy) {
                out.push(format!(
                    "--epsilon applies to the hierarchy's build only, not to {}: ignored",
                    names(solvers)
                ));
            } else if saved {
                out.push(
                    "--epsilon sets the hierarchy's build, and --hierarchy FILE was built \
                     already (its ε: graspbench inspect FILE): ignored"
                        .to_string(),
                );
            }
        }
        if self.refine.is_some() && !solvers.contains(&SolverKind::Hierarchy) {
            out.push(format!(
                "--refine applies to the hierarchy only, not to {}: ignored",
                names(solvers)
            ));
        }
        out
    }

    /// The method `kind` with these flags over its defaults ([`SolverChoice::new`] on
    /// [`SolverFlags::common`], then `--refine` on the hierarchy's settings).
    pub fn choice(&self, kind: SolverKind) -> Result<SolverChoice, SolverError> {
        let mut choice = SolverChoice::new(kind, &self.common())?;
        if let (SolverChoice::Hierarchy(s), Some(r)) = (&mut choice, self.refine) {
            s.refine = r;
        }
        Ok(choice)
    }

    /// Prints [`SolverFlags::unused`] on stderr, one `graspbench: warning:` line each.
    pub fn warn_unused(&self, solvers: &[SolverKind], saved: bool) {
        for line in self.unused(solvers, saved) {
            eprintln!("graspbench: warning: {line}");
        }
    }

    pub fn common(&self) -> grasp_solvers::CommonSettings {
        grasp_solvers::CommonSettings {
            tolerance: self.tolerance,
            generators: self.generators,
            max_iterations: self.max_iterations,
            epsilon: self.epsilon,
        }
    }
}

/// Contact surface of the random grasps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShapeArg {
    /// Unit sphere.
    Sphere,
    /// Box with half extents 1 × 0.6 × 0.4.
    Box,
    /// Cylinder of radius 0.5 and height 2 along z.
    Cylinder,
    /// Ellipsoid with semi-axes 1 × 0.7 × 0.5.
    Ellipsoid,
    /// Upper cap of the unit sphere (within 35° of +z), pushing down: never force closure.
    PressedFromAbove,
    /// Lower cap of the unit sphere, holding it up against gravity: never force closure.
    HeldFromBelow,
    /// Equator of the unit sphere, normals in its plane: kept force closure or not.
    Planar,
}

impl ShapeArg {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShapeArg::Sphere => "sphere",
            ShapeArg::Box => "box",
            ShapeArg::Cylinder => "cylinder",
            ShapeArg::Ellipsoid => "ellipsoid",
            ShapeArg::PressedFromAbove => "pressed-from-above",
            ShapeArg::HeldFromBelow => "held-from-below",
            ShapeArg::Planar => "planar",
        }
    }
}

/// The order of `bench`'s timed calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// Every solver on a query before the next query (the solver to start rotates).
    Interleaved,
    /// Each solver on all of a grasp's queries in turn (the solver to start rotates per grasp).
    Blocked,
}

impl Order {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Order::Interleaved => "interleaved",
            Order::Blocked => "blocked",
        }
    }
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Contacts per grasp.
    #[arg(long, default_value_t = 4)]
    pub contacts: usize,
    /// Number of random force-closure grasps.
    #[arg(long, default_value_t = 20)]
    pub grasps: usize,
    /// Wrench directions per grasp (uniform on the unit sphere of scaled wrench space).
    #[arg(long, default_value_t = 100)]
    pub wrenches: usize,
    /// Overall force magnitude σ.
    #[arg(long, default_value = "normal-sum", value_parser = magnitude_parser())]
    pub magnitude: Magnitude,
    /// Comma-separated solvers; ratios are against the first.
    #[arg(long, default_value = "socp", value_delimiter = ',', value_parser = solver_parser())]
    pub solvers: Vec<SolverKind>,
    #[command(flatten)]
    pub settings: SolverFlags,
    /// Seed of grasps and wrenches.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Contact surface.
    #[arg(long, value_enum, default_value_t = ShapeArg::Sphere)]
    pub shape: ShapeArg,
    /// Range of μ as LO,HI.
    #[arg(long, value_name = "LO,HI", default_value = "0.4,0.8", allow_hyphen_values = true, value_parser = parse_range)]
    pub mu: [f64; 2],
    /// Range of μ_s as LO,HI (a length; 0,0 for hard fingers).
    #[arg(long, value_name = "LO,HI", default_value = "0.01,0.05", allow_hyphen_values = true, value_parser = parse_range)]
    pub mu_spin: [f64; 2],
    /// Probability that a contact is a hard finger.
    #[arg(long, default_value_t = 0.0)]
    pub hard_fraction: f64,
    /// Solve the SOCP reference (σ* of the accuracy columns) on every N-th query only, so that
    /// a run of 100,000 queries is not dominated by it; 0 skips it (no accuracy columns). The
    /// header says which. Queries without it run with warmer caches (see README, bench).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub reference_every: usize,
    /// Order of the timed calls: `interleaved` runs every solver on a query before the next
    /// query (each solver's caches then hold what the others left: a query with cold caches);
    /// `blocked` runs each solver through all of a grasp's queries in turn (the solvers' order
    /// rotating from grasp to grasp: the hot loop of a controller that calls one solver).
    #[arg(long, value_enum, default_value_t = Order::Interleaved)]
    pub order: Order,
    /// Time each call this many times back to back (1–100) and keep the fastest: the work's own
    /// latency, without the preemptions of a shared machine (the repeats run with that query's
    /// data in cache). Not with `--trajectory` (a warm start would start from the same query).
    #[arg(long, value_name = "R", default_value_t = 1)]
    pub repeat: usize,
    /// Write one CSV row per solver and query to FILE as the run goes.
    #[arg(long, value_name = "FILE")]
    pub raw: Option<PathBuf>,
    /// Trajectory mode: each grasp's wrenches are one random walk with this step (scaled wrench
    /// space), queried in order; solvers that can warm-start run both cold and warm.
    #[arg(long, value_name = "STEP", allow_hyphen_values = true, value_parser = parse_positive)]
    pub trajectory: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Dataset file to write (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Rewrite the dataset FILE from the generator settings stored in it (no other settings).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["grasp", "name", "description"])]
    pub regenerate: Option<PathBuf>,
    /// Dataset name (default: the output file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// What the dataset is for.
    #[arg(long)]
    pub description: Option<String>,
    /// Seed of every draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Grasp files to use instead of a random family (repeatable).
    #[arg(long, value_name = "FILE")]
    pub grasp: Vec<PathBuf>,
    /// Object surface of the random family.
    #[arg(long, value_enum, default_value_t = ShapeArg::Sphere)]
    pub shape: ShapeArg,
    /// Its dimensions: radius (sphere), half extents (box), radius,half_height (cylinder),
    /// semi-axes (ellipsoid).
    #[arg(
        long,
        value_name = "A[,B,C]",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub size: Option<Vec<f64>>,
    /// Contact counts LO,HI (inclusive), or one count.
    #[arg(long, value_name = "LO,HI", default_value = "4", value_parser = parse_count_range)]
    pub contacts: [usize; 2],
    /// Grasps per contact count.
    #[arg(long, default_value_t = 10)]
    pub count: usize,
    /// Range of μ as LO,HI.
    #[arg(long, value_name = "LO,HI", default_value = "0.4,0.8", allow_hyphen_values = true, value_parser = parse_range)]
    pub mu: [f64; 2],
    /// Range of μ_s as LO,HI (a length; 0,0 for hard fingers) [default: 0.01·L,0.05·L, L the
    /// object's largest --size, 1 by default].
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true, value_parser = parse_range)]
    pub mu_spin: Option<[f64; 2]>,
    /// Probability that a contact is a hard finger.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub hard_fraction: f64,
    /// Probability that a contact is frictionless.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub frictionless_fraction: f64,
    /// Largest tilt of a contact normal from the surface normal (radians).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub normal_noise: f64,
    /// Smallest closure margin accepted.
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    pub min_margin: f64,
    /// Uniform random directions per grasp.
    #[arg(long, default_value_t = 50)]
    pub directions: usize,
    /// Task wrenches (gravity plus disturbance) per grasp.
    #[arg(long, default_value_t = 0)]
    pub tasks: usize,
    /// Range of the held mass (kg) as LO,HI.
    #[arg(long, value_name = "LO,HI", default_value = "0.1,1.0", allow_hyphen_values = true, value_parser = parse_range)]
    pub mass: [f64; 2],
    /// Gravitational acceleration (m/s²).
    #[arg(long, default_value_t = 9.81, allow_hyphen_values = true)]
    pub gravity: f64,
    /// Radius of the ball the centre of mass is drawn in (grasp length unit).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub com_offset: f64,
    /// Bound of the disturbance force (N).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub disturbance_force: f64,
    /// Bound of the disturbance torque (N × grasp length unit) [default: 0.05·L, L the object's
    /// largest --size (1 by default), or with --grasp the largest grasp's size: its largest
    /// contact distance from the contacts' centroid].
    #[arg(long, allow_hyphen_values = true)]
    pub disturbance_torque: Option<f64>,
    /// Trajectories (random walks of wrenches) per grasp.
    #[arg(long, default_value_t = 0)]
    pub trajectories: usize,
    /// Wrenches per trajectory.
    #[arg(long, default_value_t = 100)]
    pub trajectory_length: usize,
    /// Step of the walk on the unit sphere of scaled wrench space.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub trajectory_step: f64,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Sweep configuration (TOML; see the README).
    #[arg(value_name = "CONFIG.toml")]
    pub config: PathBuf,
    /// Results folder (default: the config's `output`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Continue an interrupted sweep in its results folder (its finished tasks are kept).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Start over in a results folder that already holds a sweep: its results (the store's
    /// files, provenance and report) are deleted first.
    #[arg(long)]
    pub force: bool,
    /// Run only the I-th of N disjoint parts (1 ≤ I ≤ N), for a job array.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Stop abruptly after this many tasks, leaving the folder as a kill would (for tests).
    #[arg(long, hide = true)]
    pub stop_after: Option<usize>,
    /// Once the folder's lock is taken, wait until this file exists before any work (for tests:
    /// a second writer then meets the lock whatever the machine's speed).
    #[arg(long, hide = true, value_name = "FILE")]
    pub hold_lock_until: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Merged results folder to create.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The shards' results folders.
    #[arg(value_name = "SHARD_DIR", required = true)]
    pub shards: Vec<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Results folder of a sweep (or of a merge).
    #[arg(value_name = "RESULTS")]
    pub results: PathBuf,
    /// Run label that time ratios are taken against (default: the config's `baseline`, else the
    /// first run).
    #[arg(long, value_name = "LABEL")]
    pub baseline: Option<String>,
    /// Folder to write report.md and report.csv to (default: RESULTS).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Results folder of a sweep (or of a merge).
    #[arg(value_name = "RESULTS")]
    pub results: PathBuf,
    /// Folder to write the SVG figures to.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Folder to write each figure's data table (CSV) to (default: the --out folder).
    #[arg(long, value_name = "DIR")]
    pub tables: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct DrawArgs {
    /// Grasp file (JSON; see the README for the format).
    #[arg(long, value_name = "FILE")]
    pub grasp: PathBuf,
    /// Resultant wrench the contacts must apply: draws each contact's force.
    #[arg(long, value_name = "FX,FY,FZ,TX,TY,TZ", allow_hyphen_values = true, value_parser = parse_wrench)]
    pub wrench: Option<Wrench>,
    /// Overall force magnitude σ to minimize.
    #[arg(long, default_value = "normal-sum", value_parser = magnitude_parser())]
    pub magnitude: Magnitude,
    /// Solver that computes the forces.
    #[arg(long, default_value = "socp", value_parser = solver_parser())]
    pub solver: SolverKind,
    #[command(flatten)]
    pub settings: SolverFlags,
    /// SVG file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The small version (CI's): fewer grasps, queries and settings.
    #[arg(long)]
    pub quick: bool,
    /// Root to write under: figures to DIR/paper-figures, tables to DIR/results (default: the
    /// repository root, or target/reproduce-quick with --quick).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads of the sweeps (default: every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Replace the previous run's results folder of this sweep (figures are always redrawn).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Continue the previous run's interrupted sweep, then redraw and summarize everything.
    #[arg(long)]
    pub resume: bool,
    /// A folder of `bench --format json` summaries (the dedicated hierarchy benchmark, for
    /// example results/2026-12-13-hierarchy/out) whose medians the README quotes beside the
    /// sweep's (default: none).
    #[arg(long, value_name = "DIR")]
    pub bench: Option<PathBuf>,
}

fn parse_numbers(s: &str, count: usize, what: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != count {
        return Err(format!(
            "expected {count} comma-separated {what}, got {}",
            parts.len()
        ));
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let x: f64 = p
                .parse()
                .map_err(|_| format!("component {} ('{p}') is not a number", i + 1))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("component {} ('{p}') is not finite", i + 1))
            }
        })
        .collect()
}

fn parse_wrench(s: &str) -> Result<Wrench, String> {
    let v = parse_numbers(s, 6, "numbers fx,fy,fz,tx,ty,tz")?;
    Ok(Wrench::from_column_slice(&v))
}

fn parse_range(s: &str) -> Result<[f64; 2], String> {
    let v = parse_numbers(s, 2, "numbers LO,HI")?;
    if v[0] < 0.0 || v[0] > v[1] {
        return Err(format!("range must be 0 ≤ LO ≤ HI, got {},{}", v[0], v[1]));
    }
    Ok([v[0], v[1]])
}

fn parse_count_range(s: &str) -> Result<[usize; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let parse = |p: &str| {
        p.parse::<usize>()
            .map_err(|_| format!("'{p}' is not a contact count"))
    };
    match parts.as_slice() {
        [one] => {
            let n = parse(one)?;
            Ok([n, n])
        }
        [lo, hi] => Ok([parse(lo)?, parse(hi)?]),
        _ => Err(format!("expected LO,HI or one count, got '{s}'")),
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("expected I/N with 1 ≤ I ≤ N, got '{s}'");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

/// A value parsed by its type's `FromStr` (whose message, listing the expected names, the user
/// sees) that also tells clap the possible values, so that `--help` lists them.
#[derive(Clone)]
pub struct Named<T> {
    names: fn() -> Vec<&'static str>,
    parse: fn(&str) -> Result<T, String>,
}

impl<T: Clone + Send + Sync + 'static> clap::builder::TypedValueParser for Named<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let arg = arg.map_or_else(|| "...".to_string(), ToString::to_string);
        let Some(text) = value.to_str() else {
            return Err(clap::Error::raw(
                clap::error::ErrorKind::InvalidUtf8,
                format!("invalid value for '{arg}': not UTF-8\n"),
            )
            .with_cmd(cmd));
        };
        (self.parse)(text).map_err(|e| {
            clap::Error::raw(
                clap::error::ErrorKind::ValueValidation,
                format!("invalid value '{text}' for '{arg}': {e}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(
            (self.names)()
                .into_iter()
                .map(clap::builder::PossibleValue::new),
        ))
    }
}

/// `--magnitude`: one of [`Magnitude::ALL`], listed in `--help`.
pub fn magnitude_parser() -> Named<Magnitude> {
    Named {
        names: || Magnitude::ALL.iter().map(|m| m.name()).collect(),
        parse: str::parse,
    }
}

/// `--solver` / `--solvers`: one of [`SolverKind::ALL`], listed in `--help`.
pub fn solver_parser() -> Named<SolverKind> {
    Named {
        names: || SolverKind::ALL.iter().map(|k| k.name()).collect(),
        parse: str::parse,
    }
}

/// clap's errors are several lines (usage, hints); the user gets the first, which names the flag.
/// Help and version requests print as clap formats them.
pub fn report_parse_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            ExitCode::from(2)
        } else {
            ExitCode::SUCCESS
        };
    }
    // The message is what precedes clap's usage block; a missing-argument message lists the
    // arguments on indented lines, which are joined into the one line.
    let rendered = e.render().to_string();
    let message: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    eprintln!("graspbench: error: {message}");
    ExitCode::from(2)
}
