//! What the renderer draws: the static scene model (meshes and where they hang) built once from
//! the robot and the scene config, and the per-frame state (link, ball and overlay poses).

use nalgebra::{Matrix4, Vector3};
use rapier3d_urdf::urdf_rs;

use super::RenderError;
use super::camera::Workspace;
use super::mesh::{self, Mesh};
use crate::robot::{OriginConfig, Pose, Robot};
use crate::world::SceneConfig;

/// The ball's colour (sRGB), shared with the recording's `/scene`.
pub const BALL_COLOR: [f64; 4] = [0.95, 0.35, 0.1, 1.0];
/// The other balls' colour (sRGB), shared with the recording's `/scene`: the same rubber in
/// blue, so the task's ball stands out.
pub const OTHER_BALL_COLOR: [f64; 4] = [0.2, 0.45, 0.9, 1.0];
/// The table top's and legs' colour (sRGB).
pub const TABLE_COLOR: [f64; 4] = [0.55, 0.42, 0.3, 1.0];
/// The floor's colour (sRGB); the floor material draws grid lines over it.
pub const FLOOR_COLOR: [f64; 4] = [0.78, 0.78, 0.76, 1.0];
/// Links without a material.
pub const DEFAULT_LINK_COLOR: [f64; 4] = [0.6, 0.6, 0.65, 1.0];

/// Indices of the built-in unit meshes in [`SceneModel::meshes`].
pub const BOX: usize = 0;
/// Unit cylinder (radius 1, length 1 along z): URDF cylinders and capsules (drawn as plain
/// cylinders), the pedestal under the base.
pub const CYLINDER: usize = 1;
/// Unit sphere (radius 1): URDF spheres, the ball and the dots of its trail.
pub const SPHERE: usize = 2;
/// Unit square in the xy plane, facing +z: the floor.
pub const QUAD: usize = 3;

/// What a part moves with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Fixed in the world: `anchor_from_mesh` is `world_from_mesh`.
    World,
    /// A link, by index into [`SceneModel::links`].
    Link(usize),
    /// The ball, placed by [`FrameState::world_from_ball`]; not drawn while that is `None`.
    Ball,
    /// The scene's `i`-th other ball, placed by [`FrameState::world_from_other_balls`].
    OtherBall(usize),
}

/// How a part is shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Material {
    /// Diffuse and a faint specular from the light, hemispheric ambient, shadowed when enabled.
    Lit = 0,
    /// Diffuse (no specular), with grid lines in the world's xy; shadowed when enabled.
    Floor = 1,
    /// Flat colour, no light or shadow (overlays).
    Unlit = 2,
}

impl Material {
    /// Every material, in the order of their values (the order a mesh's instances are listed in).
    pub const ALL: [Material; 3] = [Material::Lit, Material::Floor, Material::Unlit];
}

/// Which kind of thing a part belongs to, so views can leave groups out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The arm's URDF visuals, gripper included.
    Robot,
    /// The table, its legs and the pedestal under the base.
    Table,
    /// The floor.
    Floor,
    /// The ball.
    Ball,
}

/// One drawn piece: a mesh placed in its anchor's frame (scale included), with a colour.
#[derive(Clone, Debug)]
pub struct Part {
    /// What the part moves with.
    pub anchor: Anchor,
    /// Index into [`SceneModel::meshes`].
    pub mesh: usize,
    /// Places the mesh in its anchor's frame (m), scale included: a unit primitive's scale is
    /// its size.
    pub anchor_from_mesh: Matrix4<f64>,
    /// Linear RGBA.
    pub color: [f32; 4],
    /// How the part is shaded.
    pub material: Material,
    /// What kind of thing the part belongs to.
    pub group: Group,
}

/// Everything static about a scene: meshes, parts, the links parts hang on, and the box a
/// camera should frame.
#[derive(Clone, Debug)]
pub struct SceneModel {
    /// Meshes, indexed by [`Part::mesh`]: the unit meshes first ([`BOX`], [`CYLINDER`],
    /// [`SPHERE`], [`QUAD`]), then those loaded from the URDF.
    pub meshes: Vec<Mesh>,
    /// Every drawn piece: link visuals, then table, pedestal, ball and floor.
    pub parts: Vec<Part>,
    /// URDF link names, in URDF order: [`Anchor::Link`] and [`FrameState::world_from_link`]
    /// index them.
    pub links: Vec<String>,
    /// The box cameras frame: table, base and the reach above the table (world, m).
    pub workspace: Workspace,
    /// Ball radius (m), from the scene config; it also sizes the ball trail's dots.
    pub ball_radius: f64,
}

/// sRGB → linear, per channel (alpha kept).
pub fn linear(rgba: [f64; 4]) -> [f32; 4] {
    let c = |v: f64| {
        let v = v.clamp(0.0, 1.0);
        (if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }) as f32
    };
    [c(rgba[0]), c(rgba[1]), c(rgba[2]), rgba[3] as f32]
}

fn scaled(pose: &Pose, scale: [f64; 3]) -> Matrix4<f64> {
    pose.to_homogeneous() * Matrix4::new_nonuniform_scaling(&Vector3::from(scale))
}

fn translated(xyz: [f64; 3], scale: [f64; 3]) -> Matrix4<f64> {
    Matrix4::new_translation(&Vector3::from(xyz))
        * Matrix4::new_nonuniform_scaling(&Vector3::from(scale))
}

impl SceneModel {
    /// The arm's URDF visuals (with their materials; a mesh's own colour when the URDF gives
    /// none), the table on legs, a pedestal under the base, the floor and the ball.
    pub fn new(robot: &Robot, scene: &SceneConfig) -> Result<Self, RenderError> {
        let mut model = SceneModel {
            meshes: vec![
                Mesh::unit_box(),
                Mesh::unit_cylinder(32),
                Mesh::unit_sphere(16, 32),
                Mesh::unit_quad(),
            ],
            parts: Vec::new(),
            links: Vec::new(),
            workspace: Workspace {
                min: [0.0; 3],
                max: [0.0; 3],
            },
            ball_radius: scene.ball.radius,
        };
        let description = &robot.urdf.description;
        for link in &description.links {
            let index = model.links.len();
            model.links.push(link.name.clone());
            for visual in &link.visual {
                let urdf_color = robot.urdf.visual_color(visual);
                let link_from_visual = OriginConfig {
                    xyz: visual.origin.xyz.0,
                    rpy: visual.origin.rpy.0,
                }
                .pose();
                let (mesh, scale, own_color) = match &visual.geometry {
                    urdf_rs::Geometry::Box { size } => (BOX, size.0, None),
                    urdf_rs::Geometry::Cylinder { radius, length }
                    | urdf_rs::Geometry::Capsule { radius, length } => {
                        (CYLINDER, [*radius, *radius, *length], None)
                    }
                    urdf_rs::Geometry::Sphere { radius } => (SPHERE, [*radius; 3], None),
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let loaded = mesh::load(std::path::Path::new(filename))?;
                        model.meshes.push(loaded.mesh);
                        let own = loaded.color.map(|c| c.map(f64::from));
                        (
                            model.meshes.len() - 1,
                            scale.map(|s| s.0).unwrap_or([1.0; 3]),
                            own,
                        )
                    }
                };
                let color = urdf_color.or(own_color).unwrap_or(DEFAULT_LINK_COLOR);
                model.parts.push(Part {
                    anchor: Anchor::Link(index),
                    mesh,
                    anchor_from_mesh: scaled(&link_from_visual, scale),
                    color: linear(color),
                    material: Material::Lit,
                    group: Group::Robot,
                });
            }
        }
        model.add_surroundings(scene);
        Ok(model)
    }

    fn world_part(&mut self, mesh: usize, m: Matrix4<f64>, color: [f64; 4], group: Group) {
        self.parts.push(Part {
            anchor: Anchor::World,
            mesh,
            anchor_from_mesh: m,
            color: linear(color),
            material: if group == Group::Floor {
                Material::Floor
            } else {
                Material::Lit
            },
            group,
        });
    }

    fn add_surroundings(&mut self, scene: &SceneConfig) {
        let t = &scene.table;
        self.world_part(BOX, translated(t.center, t.size), TABLE_COLOR, Group::Table);
        let bottom = t.center[2] - 0.5 * t.size[2];
        if bottom > 0.02 {
            let leg = 0.05;
            for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                let x = t.center[0] + sx * (0.5 * t.size[0] - leg);
                let y = t.center[1] + sy * (0.5 * t.size[1] - leg);
                self.world_part(
                    BOX,
                    translated([x, y, 0.5 * bottom], [leg, leg, bottom]),
                    TABLE_COLOR,
                    Group::Table,
                );
            }
        }
        let base = scene.world_from_base().translation.vector;
        if let Some((centre, height)) = scene.pedestal() {
            let r = crate::world::PEDESTAL_RADIUS;
            self.world_part(
                CYLINDER,
                translated(centre, [r, r, height]),
                [0.3, 0.3, 0.33, 1.0],
                Group::Table,
            );
        }
        let r = scene.ball.radius;
        self.parts.push(Part {
            anchor: Anchor::Ball,
            mesh: SPHERE,
            anchor_from_mesh: Matrix4::new_scaling(r),
            color: linear(BALL_COLOR),
            material: Material::Lit,
            group: Group::Ball,
        });
        for i in 0..scene.other_balls.len() {
            self.parts.push(Part {
                anchor: Anchor::OtherBall(i),
                mesh: SPHERE,
                anchor_from_mesh: Matrix4::new_scaling(r),
                color: linear(OTHER_BALL_COLOR),
                material: Material::Lit,
                group: Group::Ball,
            });
        }
        // The workspace a camera frames: the table, the base and the space the arm reaches
        // above the table.
        let mut min = [
            t.center[0] - 0.5 * t.size[0],
            t.center[1] - 0.5 * t.size[1],
            0.0,
        ];
        let mut max = [
            t.center[0] + 0.5 * t.size[0],
            t.center[1] + 0.5 * t.size[1],
            t.center[2] + 0.5 * t.size[2] + 0.5,
        ];
        for i in 0..3 {
            min[i] = min[i].min(base[i] - 0.15);
            max[i] = max[i].max(base[i] + if i == 2 { 0.6 } else { 0.15 });
        }
        // From half the table's height: the floor below matters less than the table top.
        min[2] = 0.5 * t.center[2].min(base.z).max(0.0);
        self.workspace = Workspace { min, max };
        let c = self.workspace.centre();
        let extent = 8.0 * self.workspace.radius();
        self.world_part(
            QUAD,
            translated([c.x, c.y, 0.0], [extent, extent, 1.0]),
            FLOOR_COLOR,
            Group::Floor,
        );
    }

    /// Triangles drawn per frame (the scene's size, without overlays).
    pub fn triangles(&self) -> usize {
        self.parts
            .iter()
            .map(|p| self.meshes[p.mesh].triangles())
            .sum()
    }

    /// The model without the parts of `group` (for masks: what the arm covers, say).
    pub fn without(&self, group: Group) -> Self {
        let mut m = self.clone();
        m.parts.retain(|p| p.group != group);
        m
    }

    /// A frame of the arm at `arm` joint values (`arm_joints` order) with the fingers at
    /// `fingers`, placed by the scene's base pose, with the ball at `world_from_ball`.
    pub fn state_from_joints(
        &self,
        robot: &Robot,
        scene: &SceneConfig,
        arm: &[f64],
        fingers: &[f64],
        world_from_ball: Option<Pose>,
    ) -> Result<FrameState, RenderError> {
        let model = robot.model();
        let base_from_link = model
            .link_poses(&robot.dof_vector(arm, fingers))
            .map_err(RenderError::Poses)?;
        let world_from_base = scene.world_from_base();
        let world_from_link = self
            .links
            .iter()
            .map(|name| {
                model
                    .link_index(name)
                    .map(|i| world_from_base * base_from_link[i])
            })
            .collect();
        Ok(FrameState {
            t: 0.0,
            world_from_link,
            world_from_ball,
            ..FrameState::default()
        })
    }
}

/// The moving part of one frame. Links whose pose is `None` are not drawn.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameState {
    /// Session time (s).
    pub t: f64,
    /// Indexed like [`SceneModel::links`].
    pub world_from_link: Vec<Option<Pose>>,
    /// The ball's pose in the world; `None`: no ball drawn.
    pub world_from_ball: Option<Pose>,
    /// The other balls' poses, in the scene's order; one missing or `None` is not drawn.
    pub world_from_other_balls: Vec<Option<Pose>>,
    /// Target, hand and trail drawings on top of the scene.
    pub overlays: Overlays,
}

/// Optional drawings on top of the scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlays {
    /// The end-effector target, drawn as a small RGB frame.
    pub world_from_target: Option<Pose>,
    /// The hand, mapped into the arm's space, drawn as a smaller frame.
    pub world_from_hand: Option<Pose>,
    /// The ball's path so far (world points).
    pub ball_trail: Vec<[f64; 3]>,
}
