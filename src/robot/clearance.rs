//! How far the arm is from what it must not touch: its links' collision shapes, placed by
//! forward kinematics, against obstacles given as shapes (the table, the floor, keep-out
//! volumes around the person), and against its own non-adjacent links. The geometry the
//! safety layer scales motion by.
//!
//! The shapes are the URDF's `<collision>` elements as rapier3d-urdf builds them, primitives
//! as primitives and each mesh as its convex hull, built once when the model is. The hull is
//! the proxy because a distance query between two triangle meshes walks their triangles: on
//! Franka's own collision meshes (100–300 triangles a link) the clearance query took
//! milliseconds a tick, where a hull pair is one GJK run. The trade-off is that a hull only
//! ever reads nearer than its mesh (the mesh lies inside it), so the guard slows down early
//! by up to the mesh's concavity, never late; a convex decomposition (V-HACD) would follow
//! concave links closer at seconds of load time and more pairs per tick. The world still
//! simulates the meshes themselves. Distances come from parry's queries, each pair first
//! culled by its bounding boxes grown by the cutoff: beyond the cutoff a pair is not measured.
//!
//! Which own pairs count: links at least [`MIN_JOINTS_APART`] movable joints apart (a link and
//! its parent touch at the joint by design, links joined rigidly are one body, and links two
//! joints apart sit close by construction), not two links of the gripper (fingers close onto
//! each other), and not a pair already within [`SELF_ALLOWED`] of each other at the home pose
//! (shapes that overlap by construction, like MoveIt's "default" collisions in an SRDF). A
//! sampled allowed-collision matrix, as MoveIt's setup assistant builds, would be finer.

use rapier3d::math::Pose as RapierPose;
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::query;
use rapier3d::parry::shape::SharedShape;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use super::{Pose, Robot, RobotError};
use crate::geometry::box_box_distance;
use crate::geometry::{from_rapier, to_rapier};

/// Own pairs nearer than this at the home pose are not checked (m).
pub const SELF_ALLOWED: f64 = 0.005;
/// Own pairs fewer than this many movable joints apart are not checked: a link's neighbours
/// two joints away (the upper arm and the forearm about an elbow) sit close by construction;
/// panda7's upper arm and forearm come within 0.8 mm of each other in the scripted grasp.
pub const MIN_JOINTS_APART: usize = 3;

/// Something the arm must keep clear of, in the arm's base frame.
#[derive(Clone)]
pub struct Obstacle {
    /// What it is, for messages: "table", "floor", "keep-out 'wheelchair'".
    pub name: String,
    /// Its shape (parry's, as rapier builds colliders from).
    pub shape: SharedShape,
    /// `base_from_obstacle`: where the shape sits in the arm's base frame.
    pub base_from_obstacle: Pose,
    /// Whether the gripper works on it (the table): the guard then keeps the gripper only its
    /// own, smaller margin from it.
    pub work_surface: bool,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("shape", &self.shape.shape_type())
            .field("base_from_obstacle", &self.base_from_obstacle)
            .field("work_surface", &self.work_surface)
            .finish()
    }
}

/// The nearest pair found: its distance (m; 0 when touching or overlapping) and what the two
/// sides are (a link's name, and a link's or an obstacle's).
#[derive(Clone, Debug, PartialEq)]
pub struct Nearest {
    /// Distance between the two shapes (m).
    pub distance: f64,
    /// The arm's link.
    pub link: String,
    /// The other link, or the obstacle.
    pub other: String,
}

/// The nearest pairs within the cutoff, by kind; `None` where nothing is that near.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clearances {
    /// An arm link (not of the gripper) and an obstacle.
    pub arm: Option<Nearest>,
    /// A gripper link and an obstacle (fingers may come nearer: they grasp on the table).
    pub gripper: Option<Nearest>,
    /// Two of the arm's own links.
    pub own: Option<Nearest>,
}

/// Which two things a distance is between.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Pair {
    /// One of the arm's collision shapes and an obstacle (indices into the model's shapes and
    /// the obstacles given).
    Obstacle {
        /// The arm's shape.
        shape: usize,
        /// The obstacle.
        obstacle: usize,
    },
    /// One of the own pairs the model checks (its index).
    Own(usize),
}

impl Pair {
    /// The arm's shape on the pair's first side.
    fn shape(self, own_pairs: &[(usize, usize)]) -> usize {
        match self {
            Pair::Obstacle { shape, .. } => shape,
            Pair::Own(k) => own_pairs[k].0,
        }
    }
}

/// A pair and its distance (m; 0 when touching or overlapping).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairDistance {
    /// The pair.
    pub pair: Pair,
    /// Its distance (m).
    pub distance: f64,
}

/// One collision shape of a link, in the link's frame.
struct LinkShape {
    link: usize,
    shape: SharedShape,
    link_from_shape: Pose,
}

/// The arm's collision shapes and the own pairs that count (see the module's doc).
pub struct ClearanceModel {
    shapes: Vec<LinkShape>,
    /// Per model link: whether it is in the gripper's subtree.
    in_gripper: Vec<bool>,
    /// Per model link: whether it is rigidly joined to the base link (mounted, not checked
    /// against obstacles).
    mounted: Vec<bool>,
    link_names: Vec<String>,
    /// Pairs of indices into `shapes`.
    own_pairs: Vec<(usize, usize)>,
    /// How many shapes came from meshes.
    meshes: usize,
    /// `base_from_root`: the URDF root seen from the config's base link.
    base_from_root: Pose,
}

impl ClearanceModel {
    /// The shapes of `robot`'s links (meshes as their convex hulls) and the own pairs to
    /// check, found at its home pose.
    pub fn new(robot: &Robot) -> Result<Self, RobotError> {
        Self::with_meshes_as(robot, MeshProxy::ConvexHull)
    }

    /// As [`ClearanceModel::new`], with the meshes measured as `meshes` says.
    pub fn with_meshes_as(robot: &Robot, proxy: MeshProxy) -> Result<Self, RobotError> {
        let model = robot.model();
        let options = UrdfLoaderOptions {
            squeeze_empty_fixed_links: false,
            ..UrdfLoaderOptions::default()
        };
        // Mesh paths are absolute after validation, so the mesh directory is unused.
        let urdf =
            UrdfRobot::from_robot(&robot.urdf.description, options, std::path::Path::new(""));
        let mut shapes = Vec::new();
        let mut meshes = 0;
        for link in &urdf.links {
            let name = &robot.urdf.description.links[link.urdf_link_index].name;
            let Some(index) = model.link_index(name) else {
                continue;
            };
            for c in &link.colliders {
                meshes += usize::from(c.collider.shape().as_trimesh().is_some());
                shapes.push(LinkShape {
                    link: index,
                    shape: proxy.shape_for(c.collider.shared_shape()),
                    link_from_shape: from_rapier(c.collider.position()),
                });
            }
        }
        let mut in_gripper = vec![false; model.links.len()];
        if let Some(palm) = gripper_root(robot) {
            for l in model.subtree(palm) {
                in_gripper[l] = true;
            }
        }
        let root_from_base = model.link_pose(
            &robot.config.base_link,
            &robot.dof_vector(&robot.config.home, &robot.config.gripper.open),
        )?;
        let body = rigid_bodies(robot);
        let base = model
            .link_index(&robot.config.base_link)
            .map(|b| body[b])
            .unwrap_or(model.root);
        let mut clearance = Self {
            shapes,
            in_gripper,
            mounted: body.iter().map(|&b| b == base).collect(),
            link_names: model.links.iter().map(|l| l.name.clone()).collect(),
            own_pairs: Vec::new(),
            meshes,
            base_from_root: root_from_base.inverse(),
        };
        clearance.own_pairs = clearance.own_pairs_to_check(robot)?;
        Ok(clearance)
    }

    /// Collision shapes in the model, and the own pairs checked.
    pub fn counts(&self) -> (usize, usize) {
        (self.shapes.len(), self.own_pairs.len())
    }

    /// How many of the shapes came from meshes.
    pub fn meshes(&self) -> usize {
        self.meshes
    }

    /// The nearest pairs within `cutoff` (m) with the arm at the independent joint values
    /// `dofs` (`Robot::dof_vector` order).
    pub fn query(
        &self,
        robot: &Robot,
        dofs: &[f64],
        obstacles: &[Obstacle],
        cutoff: f64,
    ) -> Result<Clearances, RobotError> {
        let mut out = Clearances::default();
        for p in self.pairs(robot, dofs, obstacles, cutoff)? {
            let (slot, other) = match p.pair {
                Pair::Obstacle { shape, obstacle } => {
                    let slot = if self.in_gripper[self.shapes[shape].link] {
                        &mut out.gripper
                    } else {
                        &mut out.arm
                    };
                    (slot, obstacles[obstacle].name.as_str())
                }
                Pair::Own(k) => (&mut out.own, self.link_name(self.own_pairs[k].1)),
            };
            let link = self.link_name(p.pair.shape(&self.own_pairs));
            keep_nearer(slot, p.distance, link, other);
        }
        Ok(out)
    }

    /// Every pair nearer than `cutoff` (m) with the arm at `dofs`, and its distance: each
    /// shape against each obstacle (but the shapes of the body the base link is in: it is
    /// mounted, and rests on what holds it), and the own pairs.
    pub fn pairs(
        &self,
        robot: &Robot,
        dofs: &[f64],
        obstacles: &[Obstacle],
        cutoff: f64,
    ) -> Result<Vec<PairDistance>, RobotError> {
        let placed = self.placed(robot, dofs)?;
        let grow = cutoff.max(0.0) as f32;
        let mut out = Vec::new();
        let mut keep = |pair, d: Option<f64>| {
            if let Some(distance) = d.filter(|d| *d <= cutoff) {
                out.push(PairDistance { pair, distance });
            }
        };
        for (i, (pose, aabb)) in placed.iter().enumerate() {
            let s = &self.shapes[i];
            if self.mounted[s.link] {
                continue;
            }
            let aabb = aabb.loosened(grow);
            for (k, o) in obstacles.iter().enumerate() {
                let o_pose = to_rapier(&o.base_from_obstacle);
                if aabb.intersects(&o.shape.compute_aabb(&o_pose)) {
                    let d = distance(pose, &s.shape, &o_pose, &o.shape);
                    keep(
                        Pair::Obstacle {
                            shape: i,
                            obstacle: k,
                        },
                        d,
                    );
                }
            }
        }
        for (k, &(a, b)) in self.own_pairs.iter().enumerate() {
            let ((pa, aabb), (pb, other)) = (&placed[a], &placed[b]);
            if aabb.loosened(grow).intersects(other) {
                let d = distance(pa, &self.shapes[a].shape, pb, &self.shapes[b].shape);
                keep(Pair::Own(k), d);
            }
        }
        Ok(out)
    }

    /// The distances of `pairs` alone with the arm at `dofs`, whatever the cutoff (`None` for a
    /// pair parry cannot measure): what the guard's slide nudges each joint for, at a fraction
    /// of a whole query's cost.
    pub fn distances_of(
        &self,
        robot: &Robot,
        dofs: &[f64],
        obstacles: &[Obstacle],
        pairs: &[Pair],
    ) -> Result<Vec<Option<f64>>, RobotError> {
        let root_from_link = robot.model().link_poses(dofs)?;
        let placed = |i: usize| self.shape_pose(&root_from_link, i);
        Ok(pairs
            .iter()
            .map(|&pair| match pair {
                Pair::Obstacle { shape, obstacle } => {
                    let o = &obstacles[obstacle];
                    let o_pose = to_rapier(&o.base_from_obstacle);
                    distance(&placed(shape), &self.shapes[shape].shape, &o_pose, &o.shape)
                }
                Pair::Own(k) => {
                    let (a, b) = self.own_pairs[k];
                    let (sa, sb) = (&self.shapes[a].shape, &self.shapes[b].shape);
                    distance(&placed(a), sa, &placed(b), sb)
                }
            })
            .collect())
    }

    /// Whether a pair is of a gripper shape and an obstacle.
    pub fn is_gripper(&self, pair: Pair) -> bool {
        match pair {
            Pair::Obstacle { shape, .. } => self.in_gripper[self.shapes[shape].link],
            Pair::Own(_) => false,
        }
    }

    /// The names of a pair's two sides: the link, and the other link or the obstacle's name.
    pub fn names<'a>(&'a self, pair: Pair, obstacles: &'a [Obstacle]) -> (&'a str, &'a str) {
        let link = self.link_name(pair.shape(&self.own_pairs));
        let other = match pair {
            Pair::Obstacle { obstacle, .. } => obstacles[obstacle].name.as_str(),
            Pair::Own(k) => self.link_name(self.own_pairs[k].1),
        };
        (link, other)
    }

    fn link_name(&self, shape: usize) -> &str {
        &self.link_names[self.shapes[shape].link]
    }

    /// Every shape's pose in the base frame and its bounding box, for the independent joint
    /// values `dofs`.
    fn placed(
        &self,
        robot: &Robot,
        dofs: &[f64],
    ) -> Result<Vec<(RapierPose, rapier3d::parry::bounding_volume::Aabb)>, RobotError> {
        let root_from_link = robot.model().link_poses(dofs)?;
        Ok((0..self.shapes.len())
            .map(|i| {
                let pose = self.shape_pose(&root_from_link, i);
                (pose, self.shapes[i].shape.compute_aabb(&pose))
            })
            .collect())
    }

    /// Where shape `i` is in the base frame, with the links at `root_from_link`.
    fn shape_pose(&self, root_from_link: &[Pose], i: usize) -> RapierPose {
        let s = &self.shapes[i];
        to_rapier(&(self.base_from_root * root_from_link[s.link] * s.link_from_shape))
    }

    /// Own pairs that count: see the module's doc.
    fn own_pairs_to_check(&self, robot: &Robot) -> Result<Vec<(usize, usize)>, RobotError> {
        let model = robot.model();
        let placed = self.placed(
            robot,
            &robot.dof_vector(&robot.config.home, &robot.config.gripper.open),
        )?;
        let mut pairs = Vec::new();
        for a in 0..self.shapes.len() {
            for b in a + 1..self.shapes.len() {
                let (la, lb) = (self.shapes[a].link, self.shapes[b].link);
                let near_in_chain = movable_joints_between(model, la, lb) < MIN_JOINTS_APART;
                let both_gripper = self.in_gripper[la] && self.in_gripper[lb];
                if near_in_chain || both_gripper {
                    continue;
                }
                let near_at_home = distance(
                    &placed[a].0,
                    &self.shapes[a].shape,
                    &placed[b].0,
                    &self.shapes[b].shape,
                )
                .is_none_or(|d| d < SELF_ALLOWED);
                if !near_at_home {
                    pairs.push((a, b));
                }
            }
        }
        Ok(pairs)
    }
}

/// What a link's triangle mesh is measured as (see the module's doc for the trade-off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MeshProxy {
    /// Its convex hull: one GJK run a pair, never farther than the mesh.
    #[default]
    ConvexHull,
    /// The mesh itself: exact, at the cost of walking its triangles in every query.
    TriMesh,
}

impl MeshProxy {
    /// The shape measured for `shape`: anything but a mesh as it is. A mesh with no hull
    /// (flat, or all its points on a line) stays a mesh rather than drop out of the checks.
    fn shape_for(self, shape: &SharedShape) -> SharedShape {
        match (self, shape.as_trimesh()) {
            (MeshProxy::ConvexHull, Some(mesh)) => {
                SharedShape::convex_hull(mesh.vertices()).unwrap_or_else(|| shape.clone())
            }
            _ => shape.clone(),
        }
    }
}

/// Movable joints on the tree path between two links (0 for links joined rigidly).
fn movable_joints_between(model: &super::RobotModel, a: usize, b: usize) -> usize {
    // Each link's ancestors (itself first) with the movable joints crossed to reach them.
    let up = |mut link: usize| {
        let mut out = vec![(link, 0usize)];
        let mut crossed = 0;
        while let Some(j) = model.links[link].parent_joint {
            crossed += usize::from(model.joints[j].kind.is_movable());
            link = model.joints[j].parent_link;
            out.push((link, crossed));
        }
        out
    };
    let (from_a, from_b) = (up(a), up(b));
    from_a
        .iter()
        .find_map(|(link, na)| {
            from_b
                .iter()
                .find(|(l, _)| l == link)
                .map(|(_, nb)| na + nb)
        })
        .unwrap_or(usize::MAX)
}

/// Keeps the nearer of `slot` and (`d`, `link`, `other`).
fn keep_nearer(slot: &mut Option<Nearest>, d: f64, link: &str, other: &str) {
    if slot.as_ref().is_none_or(|n| d < n.distance) {
        *slot = Some(Nearest {
            distance: d,
            link: link.to_string(),
            other: other.to_string(),
        });
    }
}

/// The distance between two placed shapes; `None` for a pair parry cannot measure. Two boxes
/// are measured exactly in f64 ([`box_box_distance`]: parry's cuboid–cuboid distance reads up
/// to 70 mm too far when edges are parallel), everything else by parry.
fn distance(p1: &RapierPose, s1: &SharedShape, p2: &RapierPose, s2: &SharedShape) -> Option<f64> {
    if let (Some(a), Some(b)) = (s1.as_cuboid(), s2.as_cuboid()) {
        let half = |c: &rapier3d::parry::shape::Cuboid| {
            let h = c.half_extents;
            nalgebra::Vector3::new(f64::from(h.x), f64::from(h.y), f64::from(h.z))
        };
        return Some(box_box_distance(
            &from_rapier(p1),
            &half(a),
            &from_rapier(p2),
            &half(b),
        ));
    }
    if s1.as_convex_polyhedron().is_some() || s2.as_convex_polyhedron().is_some() {
        return hull_distance(p1, s1, p2, s2);
    }
    query::distance(p1, s1.as_ref(), p2, s2.as_ref())
        .ok()
        .map(|d| f64::from(d.distance).max(0.0))
}

/// The distance of a pair with a mesh's hull in it, never more than the truth. Parry's GJK (in
/// f32) stops early on a hull of a hundred-odd points: on Franka's link meshes it read up to
/// 5.7 mm farther than the mesh inside the hull. So its direction is kept and its distance
/// replaced by how far apart the two shapes are along that direction (each one's support point
/// towards the other): a lower bound for any direction, the distance itself for the right one.
fn hull_distance(
    p1: &RapierPose,
    s1: &SharedShape,
    p2: &RapierPose,
    s2: &SharedShape,
) -> Option<f64> {
    let (Some(m1), Some(m2)) = (s1.as_support_map(), s2.as_support_map()) else {
        return query::distance(p1, s1.as_ref(), p2, s2.as_ref())
            .ok()
            .map(|d| f64::from(d.distance).max(0.0));
    };
    match query::closest_points(p1, s1.as_ref(), p2, s2.as_ref(), f32::MAX).ok()? {
        query::ClosestPoints::WithinMargin(a, b) => {
            let gjk = f64::from(a.distance(b));
            let Some(n) = (b - a).try_normalize() else {
                return Some(0.0);
            };
            let along = |v: rapier3d::math::Vector| {
                f64::from(n.x) * f64::from(v.x)
                    + f64::from(n.y) * f64::from(v.y)
                    + f64::from(n.z) * f64::from(v.z)
            };
            let apart = along(m2.support_point(p2, -n)) - along(m1.support_point(p1, n));
            Some(apart.min(gjk).max(0.0))
        }
        query::ClosestPoints::Intersecting => Some(0.0),
        query::ClosestPoints::Disjoint => None,
    }
}

/// Per model link, the link that heads its rigid body: itself, or the nearest ancestor reached
/// through a movable joint's child (fixed joints merge a child into its parent's body).
fn rigid_bodies(robot: &Robot) -> Vec<usize> {
    let model = robot.model();
    let mut body: Vec<usize> = (0..model.links.len()).collect();
    // Parents are visited before children in a depth-first walk from the root.
    let mut stack = vec![model.root];
    while let Some(link) = stack.pop() {
        for &j in &model.links[link].child_joints {
            let joint = &model.joints[j];
            if !joint.kind.is_movable() {
                body[joint.child_link] = body[link];
            }
            stack.push(joint.child_link);
        }
    }
    body
}

/// The link the gripper hangs from: the parent of the first finger joint.
fn gripper_root(robot: &Robot) -> Option<usize> {
    let model = robot.model();
    let first = robot.config.finger_joints.first()?;
    let joint = &model.joints[model.joint_index(first)?];
    Some(joint.parent_link)
}

#[cfg(test)]
mod tests;
