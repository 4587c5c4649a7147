//! Real-time contact force distribution for multifingered grasps.
//!
//! Given contacts on an object ([`Grasp`]) and the resultant wrench the contacts must apply, find
//! contact forces inside every friction cone that produce that wrench with the least overall
//! magnitude σ ([`Magnitude`]), and say how close to optimal they are. The method of
//! Y. Zheng, "Real-time contact force distribution using a polytope hierarchy in the grasp wrench
//! set" (Robotics and Autonomous Systems 99, 2018) reduces this to shooting a ray along the
//! wrench to the boundary of the grasp wrench set `W`; everything here is built on `W`'s
//! closed-form support function ([`oracle`]).
//!
//! * [`hierarchy`] — the paper's method: a polytope hierarchy inside `W`, built offline
//!   (saved with [`hierarchy::store`]), queried online by locating the facet the ray crosses,
//!   certified at query time and refined through the engine.
//! * [`engine`] — the ray-shooting engine every iterative method stands on: [`engine::shoot`],
//!   a free function over any [`SupportOracle`] in scaled coordinates with a reusable
//!   workspace, an explicit start, termination as data and an observer; its Newton polish and
//!   infeasibility certificates.
//! * [`ray_shooting`] — iterative ray shooting as a method (the engine in grasp units, cold or
//!   warm-started, with certified bounds).
//! * [`socp`] — the reference SOCP (clarabel).
//! * [`lp`] — the linearized-cone LP baselines, inner (feasible) and outer (relaxation).
//! * [`solver`] — the prepare-once / solve-many interface, in two tiers (`solve`, `solve_into`).
//! * [`registry`] — every method by name, with its settings, traced and saved variants.
//! * [`solution`] — the one report every solver writes: status, forces, bounds, counts, time.
//! * [`model`] — contacts, friction cones, magnitudes, scaled wrench coordinates.
//! * [`oracle`] — the support function of `W` and its support points with their forces.
//! * [`mod@verify`] — recompute residual, cone violation and σ from any solver's forces (the one
//!   answer check every solver's certification goes through).
//! * [`closure`] — the certified force-closure test and the twelve axis shots it shares with
//!   the hierarchy's build.
//! * [`hull`] — the incremental convex hull in R⁶ the hierarchy's build grows.
//! * [`polytope`] — an explicit polytope as a support oracle (tests of the engine).
//! * [`io`] — grasp files.
//! * [`sampling`] — uniform numbers and directions on the spheres of R³ and R⁶.
//! * [`random`] — seeded force-closure grasps and wrench directions.
//! * [`stress`] — seeded ill-conditioned grasps (clustered, planar, collinear, …), closure or not.
//!
//! ```
//! use grasp_solvers::{Contact, ForceDistributor, Grasp, Magnitude, PreparedGrasp, Socp, Wrench};
//!
//! // Two soft fingers pinching along x.
//! let grasp = Grasp::new(vec![
//!     Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02)?,
//!     Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02)?,
//! ])?;
//! let mut socp = Socp::default().prepare(&grasp, Magnitude::NormalSum)?;
//! // Hold a unit force along z: each finger needs a normal force of 1 (μ = 0.5).
//! let solution = socp.solve(&Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))?;
//! assert!((solution.sigma.unwrap() - 2.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod clarabel_backend;
pub mod closure;
pub mod engine;
pub mod hierarchy;
pub mod hull;
pub mod io;
pub mod lp;
pub mod model;
pub mod normalize;
pub mod oracle;
mod pages;
pub mod polytope;
pub mod random;
pub mod ray_shooting;
pub mod registry;
pub mod sampling;
pub mod socp;
pub mod solution;
pub mod solver;
pub mod stress;
pub mod verify;

pub use hierarchy::{Hierarchy, HierarchyMethod, HierarchyPrepared, HierarchySettings, Locator};
pub use io::GraspFileError;
pub use lp::{LpInner, LpInnerPrepared, LpOuter, LpOuterPrepared, LpSettings};
pub use model::{Contact, ContactForce, Grasp, GraspError, Magnitude, Wrench, WrenchFrame};
pub use oracle::{DualBound, SupportOracle, SupportPoint, WrenchSet};
pub use ray_shooting::{Basis, RayShooting, RayShootingSettings};
pub use registry::{CommonSettings, SolverChoice, SolverKind};
pub use socp::{Socp, SocpSettings};
pub use solution::{
    ClosestContact, Solution, SolverError, Status, closest_contact, contact_reach,
    normalize_certificate,
};
pub use solver::{ForceDistributor, PreparedGrasp};
pub use verify::{Verification, verify};
