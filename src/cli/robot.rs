//! `glovetwin robot check`: a URDF's kinematic tree, joints, limits and tool frame, and the
//! pose of a link for given joint values.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use serde::Serialize;

use glovetwin::robot::{
    Chain, JointKind, PackagePaths, Pose, RobotConfig, RobotModel, Visuals, fill_tool_point,
    read_urdf,
};

use super::common::{Numbers, parse_numbers};

/// Robot description tools.
#[derive(Subcommand)]
pub enum RobotCommand {
    /// Print a URDF's kinematic tree, joints and limits, and the tool pose for given joints.
    Check(CheckArgs),
    /// Draft a robot config for a URDF (base, tool, arm and finger joints, mimics, a home pose
    /// over the table found by IK, gripper open/closed from the limits), for you to review.
    Init(InitArgs),
}

/// `glovetwin robot init` options.
#[derive(Args)]
pub struct InitArgs {
    urdf: PathBuf,
    /// Where to write the draft (TOML); `urdf` in it is relative to this file's folder.
    #[arg(long)]
    out: PathBuf,
    /// Directories holding `package://` packages.
    #[arg(long = "package-path")]
    package_paths: Vec<PathBuf>,
    #[command(flatten)]
    overwrite: super::common::Overwrite,
}

/// `glovetwin robot check` options.
#[derive(Args)]
pub struct CheckArgs {
    urdf: PathBuf,
    /// Robot config naming base and tool frames.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Joint values in the URDF's movable-joint order (printed), comma-separated, e.g.
    /// `--fk -0.5,0.3,1.9,0,0.9,0,0.05,0.05`.
    #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
    fk: Option<Numbers>,
    /// Report the pose of this link instead of the tool frame.
    #[arg(long)]
    link: Option<String>,
    /// Directories holding `package://` packages.
    #[arg(long = "package-path")]
    package_paths: Vec<PathBuf>,
    #[arg(long)]
    json: bool,
}

/// Runs a robot subcommand.
pub fn run(command: RobotCommand) -> Result<()> {
    match command {
        RobotCommand::Check(args) => check(args),
        RobotCommand::Init(args) => init(args),
    }
}

/// What `robot check` reports, built once and printed as JSON or text.
#[derive(Serialize)]
struct CheckReport {
    robot: String,
    origin: String,
    root: String,
    links: usize,
    dof: usize,
    movable_joints: Vec<String>,
    joints: Vec<JointReport>,
    base_link: String,
    tool_link: String,
    /// The tool frame was chosen without a config (the leaf of the longest chain).
    tool_from_leaf: bool,
    chain_joints: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fk: Option<FkReport>,
    /// What was left out reading the URDF (visuals whose mesh is missing).
    warnings: Vec<String>,
    /// How the tool point was found, when the config named no tool link.
    #[serde(skip_serializing_if = "Option::is_none")]
    tool_from_fingers: Option<String>,
    /// With a config: where `demo --seed` places the ball in the default scene (the sector
    /// the arm performs the default scenario over, sampled with its IK); `None` without a
    /// config, or when it reaches no place straight ahead.
    #[serde(skip_serializing_if = "Option::is_none")]
    placement: Option<glovetwin::world::PlacementConfig>,
    #[serde(skip)]
    tree: Vec<String>,
}

#[derive(Serialize)]
struct JointReport {
    name: String,
    #[serde(rename = "type")]
    kind: JointKind,
    parent: String,
    child: String,
    dof: Option<usize>,
    limits: LimitsReport,
    mimic: Option<MimicReport>,
}

#[derive(Serialize)]
struct LimitsReport {
    /// `None` (JSON null) for an unbounded joint.
    lower: Option<f64>,
    upper: Option<f64>,
    effort: f64,
    velocity: f64,
}

#[derive(Serialize)]
struct MimicReport {
    joint: String,
    multiplier: f64,
    offset: f64,
}

#[derive(Serialize)]
struct FkReport {
    link: String,
    position: [f64; 3],
    quaternion_xyzw: [f64; 4],
    rpy: [f64; 3],
}

fn check(args: CheckArgs) -> Result<()> {
    let report = check_report(&args)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_check(&report);
    }
    Ok(())
}

fn check_report(args: &CheckArgs) -> Result<CheckReport> {
    let config = args
        .config
        .as_deref()
        .map(RobotConfig::from_file)
        .transpose()?;
    let packages = PackagePaths {
        packages: config
            .as_ref()
            .map(|c| c.packages.clone())
            .unwrap_or_default(),
        roots: args.package_paths.clone(),
    }
    .with_env();
    // Kinematics needs no visual: a URDF whose visual meshes are missing still prints its tree
    // and FK, with a warning for each visual left out.
    let gripper = config
        .as_ref()
        .map(|c| c.gripper.clone())
        .unwrap_or_default();
    let urdf = read_urdf(&args.urdf, &packages, Visuals::Optional, &gripper)?;
    for w in &urdf.warnings {
        eprintln!("warning: {w}");
    }
    let model = &urdf.model;
    let mut config = config;
    let mut derived_tool = None;
    if let (Some(c), Some(path)) = (&mut config, &args.config) {
        let origin = path.display().to_string();
        derived_tool = fill_tool_point(&urdf, c, &origin)?;
        c.validate(model, &origin)?;
    }
    let (base, tool, tool_offset) = match &config {
        Some(c) => (
            model.link_index(&c.base_link).unwrap_or(model.root),
            model.link_index(&c.tool_link).unwrap_or(model.root),
            c.tool_offset(),
        ),
        None => (model.root, model.deepest_leaf(), Pose::identity()),
    };
    let chain = Chain::between(model, base, tool, tool_offset)?;
    let placement = match (&config, &args.config) {
        (Some(c), Some(path)) => reach(&urdf, c, path)?,
        _ => None,
    };
    let fk = match &args.fk {
        Some(Numbers(q)) => Some(fk_report(
            model,
            q,
            args.link.as_deref(),
            tool,
            tool_offset,
        )?),
        None => None,
    };
    let mut tree = Vec::new();
    tree_lines(model, model.root, 1, &mut tree);
    Ok(CheckReport {
        robot: model.name.clone(),
        origin: urdf.origin.clone(),
        root: model.links[model.root].name.clone(),
        links: model.links.len(),
        dof: model.dofs.len(),
        movable_joints: model.dof_names().iter().map(|s| s.to_string()).collect(),
        joints: model
            .joints
            .iter()
            .map(|j| joint_report(model, j))
            .collect(),
        base_link: model.links[base].name.clone(),
        tool_link: model.links[tool].name.clone(),
        tool_from_leaf: config.is_none(),
        chain_joints: chain.names.clone(),
        fk,
        warnings: urdf.warnings.clone(),
        tool_from_fingers: derived_tool.map(|d| {
            format!(
                "{} at ({:.4}, {:.4}, {:.4}) m: {}",
                d.link, d.offset[0], d.offset[1], d.offset[2], d.how
            )
        }),
        tree,
        placement,
    })
}

/// The ball placement the robot can perform the default scenario over, in the default scene.
fn reach(
    urdf: &glovetwin::robot::Urdf,
    config: &RobotConfig,
    path: &Path,
) -> Result<Option<glovetwin::world::PlacementConfig>> {
    let robot =
        glovetwin::robot::Robot::new(urdf.clone(), config.clone(), &path.display().to_string())?;
    let scenario = glovetwin::scenario::Scenario::default_scenario()?;
    let scene = glovetwin::world::SceneConfig::default();
    Ok(glovetwin::world::reachable_placement(
        &robot, &scene, &scenario,
    ))
}

fn joint_report(model: &RobotModel, j: &glovetwin::robot::Joint) -> JointReport {
    let finite = |v: f64| v.is_finite().then_some(v);
    JointReport {
        name: j.name.clone(),
        kind: j.kind,
        parent: model.links[j.parent_link].name.clone(),
        child: model.links[j.child_link].name.clone(),
        dof: j.dof,
        limits: LimitsReport {
            lower: finite(j.limits.lower),
            upper: finite(j.limits.upper),
            effort: j.limits.effort,
            velocity: j.limits.velocity,
        },
        mimic: j.mimic.map(|m| MimicReport {
            joint: model.joints[m.leader].name.clone(),
            multiplier: m.multiplier,
            offset: m.offset,
        }),
    }
}

fn fk_report(
    model: &RobotModel,
    q: &[f64],
    link: Option<&str>,
    tool: usize,
    tool_offset: Pose,
) -> Result<FkReport> {
    let target = link.unwrap_or(&model.links[tool].name);
    let index = model
        .link_index(target)
        .with_context(|| format!("no link named '{target}'"))?;
    if q.len() != model.dofs.len() {
        bail!(
            "--fk has {} values; the robot has {} movable joints: {}",
            q.len(),
            model.dofs.len(),
            model.dof_names().join(", ")
        );
    }
    let root_from_link = model.link_pose(target, q)?;
    // Without --link the tool frame is asked for: the link plus the config's tool offset.
    let root_from_frame = if link.is_none() {
        root_from_link * tool_offset
    } else {
        root_from_link
    };
    let t = root_from_frame.translation.vector;
    let r = root_from_frame.rotation;
    let (roll, pitch, yaw) = r.euler_angles();
    Ok(FkReport {
        link: model.links[index].name.clone(),
        position: [t.x, t.y, t.z],
        quaternion_xyzw: [r.i, r.j, r.k, r.w],
        rpy: [roll, pitch, yaw],
    })
}

/// Deepest level drawn with indentation; deeper levels say their depth instead, so a long
/// chain prints in linear space (a 100,000-link chain once printed 10.9 GB of indentation).
const MAX_INDENT: usize = 32;

/// The tree below `root`, one line per link and joint, walked with a stack (a 60,000-link
/// chain overflowed the recursive walk).
fn tree_lines(model: &RobotModel, root: usize, depth: usize, out: &mut Vec<String>) {
    let indent = |depth: usize| {
        if depth <= MAX_INDENT {
            "  ".repeat(depth)
        } else {
            format!("{}[depth {depth}] ", "  ".repeat(MAX_INDENT))
        }
    };
    enum Item {
        Link(usize, usize),
        Joint(usize, usize),
    }
    let mut stack = vec![Item::Link(root, depth)];
    while let Some(item) = stack.pop() {
        match item {
            Item::Link(link, depth) => {
                out.push(format!("{}{}", indent(depth), model.links[link].name));
                // Reversed, so the first child joint comes off the stack first.
                let joints = model.links[link].child_joints.iter().rev();
                stack.extend(joints.map(|&j| Item::Joint(j, depth + 1)));
            }
            Item::Joint(j, depth) => {
                let joint = &model.joints[j];
                out.push(format!(
                    "{}└─ {} ({:?})",
                    indent(depth),
                    joint.name,
                    joint.kind
                ));
                stack.push(Item::Link(joint.child_link, depth + 1));
            }
        }
    }
}

fn print_check(r: &CheckReport) {
    println!(
        "robot '{}' ({}): {} links, {} joints, {} DOF",
        r.robot,
        r.origin,
        r.links,
        r.joints.len(),
        r.dof
    );
    println!("kinematic tree:");
    r.tree.iter().for_each(|l| println!("{l}"));
    println!("movable joints (order of --fk values):");
    let mut movable: Vec<&JointReport> = r.joints.iter().filter(|j| j.dof.is_some()).collect();
    movable.sort_by_key(|j| j.dof);
    for (i, joint) in movable.iter().enumerate() {
        let l = &joint.limits;
        let (pos, force, speed) = if joint.kind == JointKind::Prismatic {
            ("m", "N", "m/s")
        } else {
            ("rad", "N·m", "rad/s")
        };
        let range = match (l.lower, l.upper) {
            (Some(lo), Some(hi)) => format!("[{lo:.4}, {hi:.4}] {pos}"),
            _ => "unbounded".into(),
        };
        println!(
            "  {i}: {:<20} {:<10} {range}, effort {} {force}, velocity {} {speed}",
            joint.name,
            format!("{:?}", joint.kind).to_lowercase(),
            l.effort,
            l.velocity,
        );
    }
    for joint in &r.joints {
        if let Some(m) = &joint.mimic {
            println!(
                "  -: {:<20} mimics {} × {} + {}",
                joint.name, m.joint, m.multiplier, m.offset
            );
        }
    }
    let how = if r.tool_from_leaf {
        ", the leaf of the longest chain (no config given)"
    } else {
        ""
    };
    println!("tool frame: {} (base {}){how}", r.tool_link, r.base_link);
    if let Some(found) = &r.tool_from_fingers {
        println!("tool point from the fingers: {found}");
    }
    if let Some(p) = &r.placement {
        println!(
            "ball placement  {:.2}-{:.2} m from the base, within ±{:.2} rad (where it performs the \
             default scenario in the default scene; a scene's [placement] overrides it)",
            p.min_radius, p.max_radius, p.max_bearing
        );
    }
    if let Some(fk) = &r.fk {
        let [x, y, z] = fk.position;
        let [qx, qy, qz, qw] = fk.quaternion_xyzw;
        let [roll, pitch, yaw] = fk.rpy;
        println!("pose of {} in {}:", fk.link, r.root);
        println!("  position       {x:.9} {y:.9} {z:.9} m");
        println!("  quaternion xyzw {qx:.9} {qy:.9} {qz:.9} {qw:.9}");
        println!("  rpy            {roll:.9} {pitch:.9} {yaw:.9} rad");
    }
}

/// Writes a draft config for the URDF, and says what to check.
fn init(args: InitArgs) -> Result<()> {
    glovetwin::files::ensure_not_input(&args.out, &[args.urdf.as_path()])?;
    args.overwrite.check([args.out.as_path()])?;
    let packages = PackagePaths {
        roots: args.package_paths.clone(),
        ..PackagePaths::default()
    }
    .with_env();
    let urdf = read_urdf(
        &args.urdf,
        &packages,
        Visuals::Optional,
        &Default::default(),
    )?;
    for w in &urdf.warnings {
        eprintln!("warning: {w}");
    }
    let out_dir = args.out.parent().filter(|d| !d.as_os_str().is_empty());
    let urdf_file = relative_to(&args.urdf, out_dir.unwrap_or(Path::new(".")));
    let text = glovetwin::robot::draft_config(&urdf, &urdf_file)?;
    glovetwin::files::write_atomic(&args.out, |w| w.write_all(text.as_bytes()))?;
    println!("{text}");
    eprintln!(
        "wrote {}: a draft. Review it, then `glovetwin robot check {} --config {}` and `glovetwin demo --config {}`.",
        args.out.display(),
        args.urdf.display(),
        args.out.display(),
        args.out.display()
    );
    Ok(())
}

/// `path` relative to `dir` when it lies below it (both made absolute), else absolute.
fn relative_to(path: &Path, dir: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (path, dir) = (abs(path), abs(dir));
    path.strip_prefix(&dir)
        .map(Path::to_path_buf)
        .unwrap_or(path)
        .display()
        .to_string()
}
