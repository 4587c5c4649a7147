//! `graspbench generate`: seeded datasets of grasps (force closure, or one of the families that
//! are not) and their query wrenches.
//!
//! A dataset is generated from [`GeneratorSettings`] alone, which are stored in it, so the same
//! settings always give the same bytes (`--regenerate FILE` checks it). Grasps come either from a
//! random [`Family`] (an object surface, a contact-count range and friction ranges, drawn by
//! `grasp_solvers::random::GraspSampler` until force closure; the shapes `pressed-from-above`,
//! `held-from-below` and `planar` keep every draw, force closure or not) or from grasp files. For each grasp
//! the queries are, all as required resultant wrenches `w_res = −w_ext` in the grasp's units:
//!
//! * **directions** — uniform on the unit sphere of the grasp's scaled wrench space;
//! * **tasks** — holding the object against gravity: a mass `m` drawn from `mass`, gravity
//!   `m·g` along a direction uniform on the sphere (the object in a random orientation) applied
//!   at a centre of mass uniform in the ball of radius `com_offset` about the object origin, plus
//!   a disturbance force and torque uniform in the balls of radius `disturbance_force` and
//!   `disturbance_torque`: `w_ext = [F; r × F] + [δF; δτ]`;
//! * **trajectories** — random walks on the unit sphere of scaled wrench space,
//!   `ŵ_{k+1} = (ŵ_k + s·ξ_k)/‖ŵ_k + s·ξ_k‖` with `ξ_k` uniform unit directions and step `s`
//!   (`trajectory_step`), the slowly varying wrench of a control loop.
//!
//! Reproducibility: the generator is ChaCha8 (stable across rand versions). Grasp `j` (in
//! dataset order) draws from stream `4j` of the seed, and its directions, tasks and trajectories
//! from streams `4j+1`, `4j+2` and `4j+3`, so changing the number of one kind of query changes
//! nothing else, and every grasp is independent of the others.

use std::path::{Path, PathBuf};

use grasp_solvers::Wrench;
use grasp_solvers::random::Shape;
use grasp_solvers::sampling::{uniform, unit_vector3, unit_wrench};
use nalgebra::Vector3;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cli::{GenerateArgs, ShapeArg};
use crate::dataset::{Dataset, DatasetGrasp};
pub use crate::dataset::{Family, GeneratorSettings, MAX_COUNT, QuerySettings, at_most};

/// A point uniform in the ball of radius `r` in R³.
fn in_ball<R: Rng + ?Sized>(rng: &mut R, r: f64) -> Vector3<f64> {
    unit_vector3(rng) * r * rng.random::<f64>().cbrt()
}

/// One task wrench (see the module docs), as the required resultant `−w_ext`.
pub fn task_wrench<R: Rng + ?Sized>(q: &QuerySettings, rng: &mut R) -> Wrench {
    let mass = uniform(rng, q.mass[0], q.mass[1]);
    let gravity = unit_vector3(rng) * (mass * q.gravity);
    let com = in_ball(rng, q.com_offset);
    let force = gravity + in_ball(rng, q.disturbance_force);
    let torque = com.cross(&gravity) + in_ball(rng, q.disturbance_torque);
    -Wrench::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
}

/// A random walk of `length` wrenches with the given step on the unit sphere of the grasp's
/// scaled wrench space (see the module docs), in grasp units.
pub fn trajectory<R: Rng + ?Sized>(
    grasp: &grasp_solvers::Grasp,
    length: usize,
    step: f64,
    rng: &mut R,
) -> Vec<Wrench> {
    let frame = grasp.frame();
    let mut w = unit_wrench(rng);
    let mut out = Vec::with_capacity(length);
    for k in 0..length {
        if k > 0 {
            let next = w + unit_wrench(rng) * step;
            // ŵ + sξ vanishes only for s = 1 and ξ = −ŵ, which has probability zero; keep ŵ then.
            let n = next.norm();
            if n > 1e-12 {
                w = next / n;
            }
        }
        out.push(frame.to_grasp_units(&w));
    }
    out
}

fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Generates the dataset `settings` describe.
pub fn generate(
    settings: &GeneratorSettings,
    name: &str,
    description: &str,
) -> Result<Dataset, String> {
    settings.validate()?;
    // (id, grasp, margin, rejected) in dataset order.
    let mut drawn = Vec::new();
    if let Some(family) = &settings.family {
        let mut j = 0u64;
        for m in family.contacts[0]..=family.contacts[1] {
            let sampler = family.sampler(m);
            for k in 0..family.count {
                let mut rng = stream(settings.seed, 4 * j);
                let s = sampler
                    .sample(&mut rng)
                    .map_err(|e| format!("family: grasp m{m}-{k:03}: {e}"))?;
                // The margin is a diagnostic: kept to 6 significant digits, so that a change in
                // the engine's last bits does not change the dataset's bytes.
                let margin: f64 = format!("{:.5e}", s.margin).parse().expect("a number");
                drawn.push((
                    format!("m{m}-{k:03}"),
                    s.grasp,
                    Some(margin),
                    Some(s.rejected),
                ));
                j += 1;
            }
        }
    } else {
        for (i, file) in settings.grasp_files.iter().enumerate() {
            let path = PathBuf::from(file);
            let grasp =
                grasp_solvers::Grasp::load(&path).map_err(|e| format!("grasp_files[{i}]: {e}"))?;
            let id = path.file_stem().map_or_else(
                || format!("grasp-{i}"),
                |s| s.to_string_lossy().into_owned(),
            );
            drawn.push((id, grasp, None, None));
        }
    }
    let q = &settings.queries;
    let grasps = drawn
        .into_iter()
        .enumerate()
        .map(|(j, (id, mut grasp, margin, rejected))| {
            let j = j as u64;
            if grasp.name.is_none() {
                grasp.name = Some(id.clone());
            }
            let mut rng = stream(settings.seed, 4 * j + 1);
            let directions =
                grasp_solvers::random::wrench_directions(&grasp, q.directions, &mut rng);
            let mut rng = stream(settings.seed, 4 * j + 2);
            let tasks = (0..q.tasks).map(|_| task_wrench(q, &mut rng)).collect();
            let mut rng = stream(settings.seed, 4 * j + 3);
            let trajectories = (0..q.trajectories)
                .map(|_| trajectory(&grasp, q.trajectory_length, q.trajectory_step, &mut rng))
                .collect();
            DatasetGrasp {
                id,
                grasp,
                margin,
                rejected,
                directions,
                tasks,
                trajectories,
            }
        })
        .collect();
    Ok(Dataset {
        name: name.to_string(),
        description: description.to_string(),
        generator: Some(settings.clone()),
        grasps,
    })
}

/// `x` to 12 significant digits: a scaled default reads as written (0.0025, not
/// 0.0025000000000000005) in the dataset's settings.
fn round12(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// `--mu-spin`'s default per unit of the object's size (`--size`'s largest entry).
pub const DEFAULT_MU_SPIN: [f64; 2] = [0.01, 0.05];

/// `--disturbance-torque`'s default per unit of the object's (or grasp files') size, N.
pub const DEFAULT_DISTURBANCE_TORQUE: f64 = 0.05;

/// One warning line per grasp file that is not force closure: its queries then include
/// wrenches no forces balance, answered `infeasible` with a certificate.
fn warn_not_closure(files: &[String]) {
    for (i, file) in files.iter().enumerate() {
        let Ok(grasp) = grasp_solvers::Grasp::load(Path::new(file)) else {
            continue;
        };
        match grasp_solvers::closure::force_closure(&grasp) {
            Ok(t) if t.force_closure => {}
            Ok(t) => eprintln!(
                "graspbench: warning: --grasp {file} (grasp_files[{i}]) is not force closure{}: \
                 some of its query wrenches have no balancing forces (answered infeasible)",
                t.certificate.map_or(String::new(), |u| format!(
                    " (no force pushes along u = [{}])",
                    u.iter()
                        .map(|x| format!("{x:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            ),
            Err(e) => eprintln!(
                "graspbench: warning: --grasp {file} (grasp_files[{i}]): force closure undecided: {e}"
            ),
        }
    }
}

/// The settings the command line asks for.
fn settings_from_args(a: &GenerateArgs) -> Result<GeneratorSettings, String> {
    // The length the μ_s and torque defaults scale with: the object's largest dimension, or the
    // largest grasp file's size (its contacts' largest distance from their centroid).
    let length = if a.grasp.is_empty() {
        a.size
            .as_ref()
            .map_or(1.0, |v| v.iter().copied().fold(0.0, f64::max))
    } else {
        let mut l: f64 = 0.0;
        for (i, path) in a.grasp.iter().enumerate() {
            let g =
                grasp_solvers::Grasp::load(path).map_err(|e| format!("grasp_files[{i}]: {e}"))?;
            l = l.max(g.frame().length);
        }
        l
    };
    let disturbance_torque = a
        .disturbance_torque
        .unwrap_or(round12(DEFAULT_DISTURBANCE_TORQUE * length));
    let mu_spin = a
        .mu_spin
        .unwrap_or(DEFAULT_MU_SPIN.map(|x| round12(x * length)));
    let q = QuerySettings {
        directions: a.directions,
        tasks: a.tasks,
        mass: a.mass,
        gravity: a.gravity,
        com_offset: a.com_offset,
        disturbance_force: a.disturbance_force,
        disturbance_torque,
        trajectories: a.trajectories,
        trajectory_length: a.trajectory_length,
        trajectory_step: a.trajectory_step,
    };
    if !a.grasp.is_empty() {
        return Ok(GeneratorSettings {
            seed: a.seed,
            family: None,
            grasp_files: a.grasp.iter().map(|p| p.display().to_string()).collect(),
            queries: q,
        });
    }
    let size = |n: usize, default: &[f64]| -> Result<Vec<f64>, String> {
        match &a.size {
            None => Ok(default.to_vec()),
            Some(v) if v.len() == n => Ok(v.clone()),
            Some(v) => Err(format!(
                "--size: a {} takes {n} number(s), got {}",
                a.shape.name(),
                v.len()
            )),
        }
    };
    let shape = match a.shape {
        ShapeArg::Sphere => Shape::Sphere {
            radius: size(1, &[1.0])?[0],
        },
        ShapeArg::Box => {
            let s = size(3, &[1.0, 0.6, 0.4])?;
            Shape::Box {
                half_extents: [s[0], s[1], s[2]],
            }
        }
        ShapeArg::Cylinder => {
            let s = size(2, &[0.5, 1.0])?;
            Shape::Cylinder {
                radius: s[0],
                half_height: s[1],
            }
        }
        ShapeArg::Ellipsoid => {
            let s = size(3, &[1.0, 0.7, 0.5])?;
            Shape::Ellipsoid {
                semi_axes: [s[0], s[1], s[2]],
            }
        }
        ShapeArg::PressedFromAbove => Shape::PressedFromAbove {
            radius: size(1, &[1.0])?[0],
        },
        ShapeArg::HeldFromBelow => Shape::HeldFromBelow {
            radius: size(1, &[1.0])?[0],
        },
        ShapeArg::Planar => Shape::Planar {
            radius: size(1, &[1.0])?[0],
        },
    };
    Ok(GeneratorSettings {
        seed: a.seed,
        family: Some(Family {
            shape,
            contacts: a.contacts,
            count: a.count,
            mu: a.mu,
            mu_spin,
            hard_fraction: a.hard_fraction,
            frictionless_fraction: a.frictionless_fraction,
            normal_noise: a.normal_noise,
            min_margin: a.min_margin,
            ..Family::default()
        }),
        grasp_files: Vec::new(),
        queries: q,
    })
}

pub fn run(a: &GenerateArgs) -> Result<(), String> {
    let (settings, name, description) = match &a.regenerate {
        Some(path) => {
            let old = Dataset::load(path)?;
            let settings = old.generator.ok_or_else(|| {
                format!(
                    "--regenerate {}: the dataset has no generator settings (made by hand)",
                    path.display()
                )
            })?;
            (settings, old.name, old.description)
        }
        None => {
            let name = a
                .name
                .clone()
                .or_else(|| file_stem(&a.out))
                .ok_or("--name: give a dataset name")?;
            (
                settings_from_args(a).map_err(|e| prefix_flag(&e))?,
                name,
                a.description.clone().unwrap_or_default(),
            )
        }
    };
    let dataset = generate(&settings, &name, &description).map_err(|e| prefix_flag(&e))?;
    warn_not_closure(&settings.grasp_files);
    dataset.save(&a.out)?;
    let queries: usize = dataset
        .grasps
        .iter()
        .map(|g| {
            crate::dataset::QueryKind::ALL
                .iter()
                .map(|k| g.count(*k))
                .sum::<usize>()
        })
        .sum();
    println!(
        "wrote {}: {} grasps, {} queries",
        a.out.display(),
        dataset.grasps.len(),
        queries
    );
    Ok(())
}

fn file_stem(p: &Path) -> Option<String> {
    p.file_stem().map(|s| s.to_string_lossy().into_owned())
}

/// Settings errors name fields (`family.mu: …`); on the command line, say which flag that is.
fn prefix_flag(e: &str) -> String {
    let field = e.split(':').next().unwrap_or("");
    let leaf = field.rsplit('.').next().unwrap_or(field);
    let leaf = leaf.split('[').next().unwrap_or(leaf);
    let flag = match leaf {
        "grasp_files" => Some("grasp"),
        "shape" => Some("size"),
        "contacts"
        | "count"
        | "mu"
        | "mu_spin"
        | "hard_fraction"
        | "frictionless_fraction"
        | "normal_noise"
        | "min_margin"
        | "directions"
        | "tasks"
        | "mass"
        | "gravity"
        | "com_offset"
        | "disturbance_force"
        | "disturbance_torque"
        | "trajectories"
        | "trajectory_length"
        | "trajectory_step" => Some(leaf),
        _ => None,
    };
    match flag {
        Some(f) => format!("--{}: {e}", f.replace('_', "-")),
        None => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family_settings() -> GeneratorSettings {
        GeneratorSettings {
            seed: 5,
            family: Some(Family {
                contacts: [3, 4],
                count: 2,
                ..Family::default()
            }),
            grasp_files: Vec::new(),
            queries: QuerySettings {
                directions: 3,
                tasks: 4,
                com_offset: 0.1,
                trajectories: 2,
                trajectory_length: 5,
                ..QuerySettings::default()
            },
        }
    }

    #[test]
    fn same_settings_same_bytes_and_kinds_are_independent() {
        let s = family_settings();
        let a = generate(&s, "t", "").unwrap();
        let b = generate(&s, "t", "").unwrap();
        assert_eq!(a.to_json(), b.to_json());
        assert_eq!(a.grasps.len(), 4);
        assert_eq!(a.grasps[0].grasp.len(), 3);
        assert_eq!(a.grasps[3].grasp.len(), 4);
        // More tasks change neither the grasps, nor the directions, nor the trajectories.
        let mut more = s.clone();
        more.queries.tasks = 9;
        let c = generate(&more, "t", "").unwrap();
        for (x, y) in a.grasps.iter().zip(&c.grasps) {
            assert_eq!(x.grasp, y.grasp);
            assert_eq!(x.directions, y.directions);
            assert_eq!(x.trajectories, y.trajectories);
            assert_eq!(x.tasks[..], y.tasks[..4]);
        }
    }

    #[test]
    fn trajectories_take_steps_of_the_given_size() {
        let s = family_settings();
        let d = generate(&s, "t", "").unwrap();
        for g in &d.grasps {
            for t in &g.trajectories {
                let scaled: Vec<Wrench> = t.iter().map(|w| g.grasp.frame().to_scaled(w)).collect();
                for pair in scaled.windows(2) {
                    assert!((pair[0].norm() - 1.0).abs() < 1e-12);
                    // A step s along a random direction, renormalized: the chord is at most s.
                    let chord = (pair[1] - pair[0]).norm();
                    assert!(chord <= 0.01 + 1e-12 && chord > 0.0, "{chord}");
                }
            }
        }
    }

    #[test]
    fn task_wrenches_hold_the_weight_within_the_disturbance() {
        let q = QuerySettings {
            mass: [2.0, 2.0],
            gravity: 10.0,
            com_offset: 0.0,
            disturbance_force: 0.5,
            disturbance_torque: 0.1,
            ..QuerySettings::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let w = task_wrench(&q, &mut rng);
            let f = w.fixed_rows::<3>(0).norm();
            assert!((19.5..=20.5).contains(&f), "{f}");
            // Centre of mass at the origin: only the disturbance torque is left.
            assert!(w.fixed_rows::<3>(3).norm() <= 0.1);
        }
    }

    #[test]
    fn settings_out_of_range_name_the_field() {
        let mut s = family_settings();
        s.family.as_mut().unwrap().mu = [0.8, 0.4];
        assert!(s.validate().unwrap_err().starts_with("family.mu:"));
        let mut s = family_settings();
        s.family.as_mut().unwrap().contacts = [4, 3];
        assert!(s.validate().unwrap_err().starts_with("family.contacts:"));
        let mut s = family_settings();
        s.queries.trajectory_step = 0.0;
        assert!(
            s.validate()
                .unwrap_err()
                .starts_with("queries.trajectory_step:")
        );
        let mut s = family_settings();
        s.grasp_files.push("x.json".into());
        assert!(s.validate().unwrap_err().contains("not both"));
        assert_eq!(prefix_flag("family.mu: bad"), "--mu: family.mu: bad");
        assert_eq!(
            prefix_flag("grasp_files[1]: cannot read"),
            "--grasp: grasp_files[1]: cannot read"
        );
        assert_eq!(prefix_flag("family: no grasp"), "family: no grasp");
    }
}
