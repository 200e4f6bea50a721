//! Building a [`Robot`] from URDF text (parsed by urdf-rs), with validation that names the element
//! at fault.

use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{Geometry, JointType};

use super::kinematics::joint_motion;
use super::{Joint, JointKind, Link, MAX_DOF, MAX_LENGTH_M, MAX_LINKS, Motion, PackageMap, Robot};
use crate::geometry::{Collider, Shape};
use crate::{Error, Result};

/// Reads the vertices of the mesh file at a resolved path, in the mesh's own units.
pub type MeshLoader<'a> = dyn FnMut(&Path) -> std::result::Result<Vec<Point3<f64>>, String> + 'a;

/// How to read a URDF: which chain to actuate and where its meshes are.
#[derive(Debug, Clone, Default)]
pub struct UrdfOptions {
    /// First link of the chain; by default the root of the tree.
    pub base_link: Option<String>,
    /// Last link of the chain; by default the leaf at the end of the longest path of actuated
    /// joints below the base link.
    pub tip_link: Option<String>,
    /// Folders of the packages that `package://` mesh paths name.
    pub packages: PackageMap,
    /// Folder that relative mesh paths start from (the URDF file's folder).
    pub base_dir: PathBuf,
}

impl Robot {
    /// Reads the URDF file at `path`; relative mesh paths start from its folder.
    pub fn from_urdf_file(path: &Path, options: &UrdfOptions, load_mesh: &mut MeshLoader<'_>) -> Result<Robot> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::urdf(format!("file '{}'", path.display()), e.to_string()))?;
        let mut options = options.clone();
        if options.base_dir.as_os_str().is_empty() {
            options.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        }
        Robot::from_urdf_str(&text, &options, load_mesh)
    }

    /// Builds a robot from URDF text. Mesh collision shapes are resolved through
    /// `options.packages`, read by `load_mesh`, scaled, and replaced by their convex hulls.
    pub fn from_urdf_str(text: &str, options: &UrdfOptions, load_mesh: &mut MeshLoader<'_>) -> Result<Robot> {
        let urdf = urdf_rs::read_from_string(text).map_err(|e| Error::urdf("robot", format!("malformed URDF: {e}")))?;
        let tree = Tree::new(&urdf)?;
        let base = match &options.base_link {
            Some(name) => tree.index(name, "base_link")?,
            None => single(&tree.roots(), &urdf, "root link (pass base_link)")?,
        };
        let below = tree.subtree(base);
        let tip = match &options.tip_link {
            Some(name) => {
                let tip = tree.index(name, "tip_link")?;
                if !below.contains(&tip) {
                    return Err(Error::argument("tip_link", format!("link '{name}' is not below base link '{}'", urdf.links[base].name)));
                }
                tip
            }
            None => default_tip(&tree, &urdf, base, &below)?,
        };
        let chain = tree.actuated_path(&urdf, base, tip);
        if chain.len() > MAX_DOF {
            return Err(Error::urdf("robot", format!("the chain to '{}' has {} actuated joints, more than the {MAX_DOF} supported", urdf.links[tip].name, chain.len())));
        }
        // The chain's links in order, then the links off it (each after its parent).
        let on_chain = tree.path(base, tip);
        let order: Vec<usize> = on_chain.iter().copied().chain(below.iter().copied().filter(|l| !on_chain.contains(l))).collect();

        let new_index: HashMap<usize, usize> = order.iter().enumerate().map(|(new, &old)| (old, new)).collect();
        let mut joints = Vec::with_capacity(chain.len());
        for &j in &chain {
            joints.push(actuated_joint(&urdf.joints[j], new_index[&tree.link_of(&urdf.joints[j].child.link)])?);
        }
        let mut links: Vec<Link> = Vec::with_capacity(order.len());
        for &old in &order {
            let (parent, origin, motion) = match tree.parent_joint[old].filter(|_| old != base) {
                None => (None, Isometry3::identity(), Motion::Fixed),
                Some(j) => {
                    let joint = &urdf.joints[j];
                    let origin = pose(&joint.origin, || format!("joint '{}' origin", joint.name))?;
                    let (motion, held) = match chain.iter().position(|&c| c == j) {
                        Some(dof) => (Motion::Actuated(dof), Isometry3::identity()),
                        None => off_chain_motion(&urdf, j, &chain)?,
                    };
                    (Some(new_index[&tree.link_of(&joint.parent.link)]), origin * held, motion)
                }
            };
            let mut upstream = parent.map(|p| links[p].upstream.clone()).unwrap_or_default();
            if motion != Motion::Fixed {
                upstream.push(links.len());
            }
            let colliders = colliders(&urdf.links[old], options, load_mesh)?;
            links.push(Link { name: urdf.links[old].name.clone(), parent, origin, colliders, motion, upstream });
        }
        Ok(Robot::new(urdf.name.clone(), links, joints, new_index[&tip]))
    }
}

/// The link tree of a URDF, checked: unique names, joints between existing links, one parent per
/// link, no cycles, no unsupported joints.
struct Tree {
    index: HashMap<String, usize>,
    names: Vec<String>,
    parent_joint: Vec<Option<usize>>,
    /// The parent link of each joint.
    parents: Vec<usize>,
    children: Vec<Vec<usize>>,
}

impl Tree {
    fn new(urdf: &urdf_rs::Robot) -> Result<Self> {
        if urdf.links.len() > MAX_LINKS {
            return Err(Error::urdf("robot", format!("has {} links, more than the {MAX_LINKS} supported", urdf.links.len())));
        }
        let mut index = HashMap::new();
        for (i, link) in urdf.links.iter().enumerate() {
            if index.insert(link.name.clone(), i).is_some() {
                return Err(Error::urdf(format!("link '{}'", link.name), "defined twice"));
            }
        }
        if urdf.links.is_empty() {
            return Err(Error::urdf("robot", "has no links"));
        }
        let n = urdf.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; n];
        let mut children = vec![Vec::new(); n];
        let mut joint_names = HashMap::new();
        let mut parents = Vec::with_capacity(urdf.joints.len());
        for (j, joint) in urdf.joints.iter().enumerate() {
            let element = format!("joint '{}'", joint.name);
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(Error::urdf(element, "defined twice"));
            }
            let find = |name: &str, role: &str| {
                index.get(name).copied().ok_or_else(|| Error::urdf(&element, format!("{role} link '{name}' does not exist")))
            };
            let parent = find(&joint.parent.link, "parent")?;
            let child = find(&joint.child.link, "child")?;
            if let Some(other) = parent_joint[child] {
                return Err(Error::urdf(element, format!("link '{}' already has parent joint '{}'", joint.child.link, urdf.joints[other].name)));
            }
            parent_joint[child] = Some(j);
            parents.push(parent);
            children[parent].push(child);
        }
        let tree = Self { index, names: urdf.links.iter().map(|l| l.name.clone()).collect(), parent_joint, parents, children };
        // Every link reachable from a root, or it sits on a cycle.
        let mut reached = vec![false; n];
        for root in tree.roots() {
            for l in tree.subtree(root) {
                reached[l] = true;
            }
        }
        if let Some(l) = reached.iter().position(|r| !r) {
            return Err(Error::urdf(format!("link '{}'", tree.names[l]), "lies on a cycle of joints (a URDF must be a tree)"));
        }
        Ok(tree)
    }

    fn roots(&self) -> Vec<usize> {
        (0..self.names.len()).filter(|&l| self.parent_joint[l].is_none()).collect()
    }

    /// `link` and every link below it, each after its parent.
    fn subtree(&self, link: usize) -> Vec<usize> {
        let mut order = Vec::new();
        let mut queue = VecDeque::from([link]);
        while let Some(l) = queue.pop_front() {
            order.push(l);
            queue.extend(self.children[l].iter().copied());
        }
        order
    }

    /// The links from `base` down to `link` (below it), in order.
    fn path(&self, base: usize, link: usize) -> Vec<usize> {
        let mut path = vec![link];
        let mut l = link;
        while l != base {
            l = self.parent_of(l).expect("links below the base have a parent");
            path.push(l);
        }
        path.reverse();
        path
    }

    /// The movable joints from `base` down to `link` that are not mimic joints, base first.
    fn actuated_path(&self, urdf: &urdf_rs::Robot, base: usize, link: usize) -> Vec<usize> {
        let joints = self.path(base, link).into_iter().skip(1).map(|l| self.parent_joint[l].expect("below the base"));
        joints.filter(|&j| urdf.joints[j].joint_type != JointType::Fixed && urdf.joints[j].mimic.is_none()).collect()
    }

    fn parent_of(&self, link: usize) -> Option<usize> {
        self.parent_joint[link].map(|j| self.parents[j])
    }

    fn link_of(&self, name: &str) -> usize {
        self.index[name]
    }

    fn index(&self, name: &str, argument: &str) -> Result<usize> {
        self.index.get(name).copied().ok_or_else(|| Error::UnknownLink { name: name.to_owned(), known: self.names.clone() })
            .map_err(|e| Error::argument(argument, e.to_string()))
    }
}

/// The end of the chain when no `tip_link` is given: the leaf at the end of the longest path of
/// actuated joints below `base`. Leaves whose actuated joints all lie on another leaf's path are
/// frames on that chain (a ROS-Industrial `base` or `flange`), not ends of their own; leaves with
/// the same actuated joints are told apart by depth (`flange` -> `tool0` ends at `tool0`). Two
/// leaves at the ends of different actuated paths, or as deep on the same one, are an error that
/// lists them.
fn default_tip(tree: &Tree, urdf: &urdf_rs::Robot, base: usize, below: &[usize]) -> Result<usize> {
    let leaves: Vec<usize> = below.iter().copied().filter(|&l| tree.children[l].is_empty()).collect();
    let paths: Vec<Vec<usize>> = leaves.iter().map(|&l| tree.actuated_path(urdf, base, l)).collect();
    let extends = |long: &[usize], short: &[usize]| long.len() > short.len() && long.starts_with(short);
    let ends: Vec<usize> = (0..leaves.len()).filter(|&i| !paths.iter().any(|p| extends(p, &paths[i]))).collect();
    let distinct = ends.iter().any(|&i| paths[i] != paths[ends[0]]);
    let deepest = ends.iter().map(|&i| tree.path(base, leaves[i]).len()).max().unwrap_or(0);
    let candidates: Vec<usize> =
        ends.iter().copied().filter(|&i| distinct || tree.path(base, leaves[i]).len() == deepest).map(|i| leaves[i]).collect();
    single(&candidates, urdf, "leaf link (pass tip_link)")
}

fn single(candidates: &[usize], urdf: &urdf_rs::Robot, what: &str) -> Result<usize> {
    match candidates {
        [one] => Ok(*one),
        _ => {
            let names: Vec<_> = candidates.iter().map(|&l| format!("'{}'", urdf.links[l].name)).collect();
            Err(Error::urdf("robot", format!("cannot choose the {what}: candidates are {}", names.join(", "))))
        }
    }
}

/// The motion of joint `j`, off the actuated chain, and where it holds its child: a joint held at
/// zero, or a URDF mimic joint, which follows its leader (held at its offset when the leader is
/// off the chain, itself at zero).
fn off_chain_motion(urdf: &urdf_rs::Robot, j: usize, chain: &[usize]) -> Result<(Motion, Isometry3<f64>)> {
    let joint = &urdf.joints[j];
    let Some(mimic) = &joint.mimic else {
        return Ok((Motion::Fixed, Isometry3::identity()));
    };
    let element = format!("joint '{}'", joint.name);
    let (kind, axis) = kind_and_axis(joint)?;
    let leader = urdf.joints.iter().position(|l| l.name == mimic.joint)
        .ok_or_else(|| Error::urdf(&element, format!("mimics joint '{}', which does not exist", mimic.joint)))?;
    if urdf.joints[leader].mimic.is_some() {
        return Err(Error::urdf(&element, format!("mimics joint '{}', itself a mimic joint", mimic.joint)));
    }
    let (multiplier, offset) = (mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0));
    if !(multiplier.is_finite() && offset.is_finite()) {
        return Err(Error::urdf(element, format!("mimic multiplier and offset must be finite, got {multiplier} and {offset}")));
    }
    Ok(match chain.iter().position(|&c| c == leader) {
        Some(leader) => (Motion::Mimic { leader, multiplier, offset, kind, axis }, Isometry3::identity()),
        None => (Motion::Fixed, joint_motion(kind, &axis, offset)),
    })
}

/// How a movable joint moves, and its unit axis.
fn kind_and_axis(joint: &urdf_rs::Joint) -> Result<(JointKind, Unit<Vector3<f64>>)> {
    let element = format!("joint '{}'", joint.name);
    let kind = match &joint.joint_type {
        JointType::Revolute => JointKind::Revolute,
        JointType::Continuous => JointKind::Continuous,
        JointType::Prismatic => JointKind::Prismatic,
        other => return Err(Error::urdf(element, format!("joint type {other:?} is not supported (revolute, continuous, prismatic and fixed are)"))),
    };
    let axis = vector(&joint.axis.xyz.0, || format!("{element} axis"))?;
    Ok((kind, Unit::try_new(axis, 1e-9).ok_or_else(|| Error::urdf(&element, "axis is zero"))?))
}

fn actuated_joint(joint: &urdf_rs::Joint, link: usize) -> Result<Joint> {
    let element = format!("joint '{}'", joint.name);
    let (kind, axis) = kind_and_axis(joint)?;
    let limit = &joint.limit;
    // The URDF format requires <limit> on revolute and prismatic joints; urdf-rs reads a missing
    // one as all zeros, which would silently lock the joint.
    let unset = limit.lower == 0.0 && limit.upper == 0.0 && limit.velocity == 0.0 && limit.effort == 0.0;
    if kind != JointKind::Continuous && unset {
        return Err(Error::urdf(element, "has no <limit> (revolute and prismatic joints need one)"));
    }
    let (lower, upper) = if kind == JointKind::Continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (limit.lower, limit.upper) };
    if kind != JointKind::Continuous && !(lower.is_finite() && upper.is_finite() && lower <= upper) {
        return Err(Error::urdf(element, format!("limits must be finite with lower <= upper, got [{lower}, {upper}]")));
    }
    if kind == JointKind::Prismatic {
        lengths([lower, upper], || format!("{element} limit"))?;
    }
    let velocity = if limit.velocity > 0.0 { limit.velocity } else { f64::INFINITY };
    if limit.velocity.is_nan() || limit.velocity < 0.0 {
        return Err(Error::urdf(element, format!("velocity limit must be non-negative, got {}", limit.velocity)));
    }
    Ok(Joint { name: joint.name.clone(), kind, axis, lower, upper, velocity, link })
}

fn vector(v: &[f64; 3], element: impl Fn() -> String) -> Result<Vector3<f64>> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(Vector3::from(*v))
    } else {
        Err(Error::urdf(element(), format!("values must be finite, got {v:?}")))
    }
}

/// Lengths (m), within [`MAX_LENGTH_M`] of zero.
fn lengths<const N: usize>(v: [f64; N], element: impl Fn() -> String) -> Result<[f64; N]> {
    if v.iter().all(|c| c.abs() <= MAX_LENGTH_M) {
        Ok(v)
    } else {
        Err(Error::urdf(element(), format!("lengths must be finite and within {MAX_LENGTH_M} m, got {v:?}")))
    }
}

fn pose(p: &urdf_rs::Pose, element: impl Fn() -> String) -> Result<Isometry3<f64>> {
    let xyz = Vector3::from(lengths(p.xyz.0, || format!("{} xyz", element()))?);
    let rpy = vector(&p.rpy.0, || format!("{} rpy", element()))?;
    Ok(Isometry3::from_parts(Translation3::from(xyz), UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z)))
}

fn colliders(link: &urdf_rs::Link, options: &UrdfOptions, load_mesh: &mut MeshLoader<'_>) -> Result<Vec<Collider>> {
    let mut out = Vec::with_capacity(link.collision.len());
    for (i, collision) in link.collision.iter().enumerate() {
        let element = format!("link '{}' collision {i}", link.name);
        let origin = pose(&collision.origin, || format!("{element} origin"))?;
        let shape = match &collision.geometry {
            Geometry::Box { size } => Shape::Box { half_extents: Vector3::from(lengths(size.0, || format!("{element} box"))?) / 2.0 },
            Geometry::Sphere { radius } => {
                let [radius] = lengths([*radius], || format!("{element} sphere"))?;
                Shape::Sphere { radius }
            }
            Geometry::Cylinder { radius, length } => {
                let [radius, length] = lengths([*radius, *length], || format!("{element} cylinder"))?;
                Shape::Cylinder { radius, half_length: length / 2.0 }
            }
            Geometry::Capsule { radius, length } => {
                let [radius, length] = lengths([*radius, *length], || format!("{element} capsule"))?;
                Shape::Capsule { radius, half_length: length / 2.0 }
            }
            Geometry::Mesh { filename, scale } => {
                let path = options.packages.resolve(filename, &options.base_dir)?;
                let scale = vector(&scale.map_or([1.0; 3], |s| s.0), || format!("{element} mesh scale"))?;
                let points = load_mesh(&path).map_err(|message| Error::Mesh { path: path.display().to_string(), message })?;
                let points = points.into_iter().map(|p| lengths(p.coords.component_mul(&scale).into(), || format!("{element} mesh {} scaled", path.display())));
                Shape::ConvexHull { points: points.map(|p| p.map(Point3::from)).collect::<Result<_>>()? }
            }
        };
        out.push(Collider::new(shape, origin).map_err(|e| Error::urdf(&element, e.to_string()))?);
    }
    Ok(out)
}
