//! Serial arms from URDF (the ROS robot description format): joints (revolute, continuous,
//! prismatic, fixed) with their origins, axes, limits and `dynamics` (damping, friction), and
//! links with their inertials, into an [`Arm`] of rsmc-core (docs/arms.md).
//!
//! Read with `roxmltree` rather than `urdf-rs`: every element keeps its position in the text,
//! so a problem is reported at its line with the element, the attribute, the value and what is
//! allowed; and nothing is defaulted silently beyond what the URDF specification defaults
//! (origin 0, axis (1, 0, 0), no inertial = no mass).
//!
//! Fixed joints are folded into their parent body (their links' inertias added by the
//! parallel-axis theorem, and the next moving joint's origin composed through them) — as
//! Pinocchio does, so both see the same bodies. The links must form one serial chain of at most
//! [`MAX_JOINTS`] moving joints from the root; a branch, a loop, a missing or repeated link is
//! an error that names it.

use std::collections::{BTreeMap, BTreeSet};

use rsmc_core::arm::spatial::{add, mul_m, mul_v, rpy, RigidInertia, Transform, M3, V3};
use rsmc_core::arm::{Arm, Friction, Joint, JointKind, MAX_JOINTS};

use crate::error::ScenarioError;

/// Standard gravity in URDF's world frame (m/s²): z up.
pub const GRAVITY: V3<f64> = [0.0, 0.0, -9.81];

/// One moving joint as the file describes it, beyond the dynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    /// The joint's name.
    pub name: String,
    /// The link it moves.
    pub child: String,
    /// Revolute (also `continuous`) or prismatic.
    pub kind: JointKind,
    /// Position limits (rad or m); ±∞ for a continuous joint.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Torque (force) limit, N·m (N); ∞ when not given.
    pub effort: f64,
    /// Velocity limit, rad/s (m/s); ∞ when not given.
    pub velocity: f64,
}

/// An arm read from URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfArm {
    /// `<robot name>`.
    pub name: String,
    /// The root link (the fixed base).
    pub base: String,
    /// The last link of the chain (the tool; where a payload sits: its frame is the last
    /// moving body's, fixed links after it folded in).
    pub tool: String,
    /// The dynamics.
    pub arm: Arm<f64>,
    /// The moving joints in chain order.
    pub joints: Vec<JointInfo>,
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn err(&self, node: roxmltree::Node<'_, '_>, field: String, message: String) -> ScenarioError {
        let line = self.doc.text_pos_at(node.range().start).row as usize;
        ScenarioError {
            file: self.file.into(),
            line: Some(line),
            field,
            message,
        }
    }
}

/// The element's label in messages: `joint "elbow"`, `link "forearm"`.
fn label(node: roxmltree::Node<'_, '_>) -> String {
    match node.attribute("name") {
        Some(n) => format!("{}[{n}]", node.tag_name().name()),
        None => node.tag_name().name().to_string(),
    }
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn numbers<const K: usize>(
    cx: &Ctx<'_>,
    node: roxmltree::Node<'_, '_>,
    path: &str,
    attr: &str,
    default: [f64; K],
) -> Result<[f64; K], ScenarioError> {
    let Some(text) = node.attribute(attr) else {
        return Ok(default);
    };
    let parts: Vec<&str> = text.split_whitespace().collect();
    let mut out = [0.0; K];
    let ok = parts.len() == K
        && parts
            .iter()
            .zip(out.iter_mut())
            .all(|(p, o)| match p.parse::<f64>() {
                Ok(v) if v.is_finite() => {
                    *o = v;
                    true
                }
                _ => false,
            });
    if ok {
        Ok(out)
    } else {
        Err(cx.err(
            node,
            format!("{path}.{attr}"),
            format!("\"{text}\" is not {K} finite numbers separated by spaces"),
        ))
    }
}

fn number(
    cx: &Ctx<'_>,
    node: roxmltree::Node<'_, '_>,
    path: &str,
    attr: &str,
    default: Option<f64>,
    range: (&str, fn(f64) -> bool),
) -> Result<f64, ScenarioError> {
    let field = format!("{path}.{attr}");
    let Some(text) = node.attribute(attr) else {
        return default
            .ok_or_else(|| cx.err(node, field, format!("missing; allowed: {}", range.0)));
    };
    match text.trim().parse::<f64>() {
        Ok(v) if !v.is_nan() && (range.1)(v) => Ok(v),
        _ => Err(cx.err(node, field, format!("{text}: allowed {}", range.0))),
    }
}

/// An `<origin xyz rpy>` as (rotation child → parent, position), identity when absent.
fn origin(
    cx: &Ctx<'_>,
    parent: roxmltree::Node<'_, '_>,
    path: &str,
) -> Result<(M3<f64>, V3<f64>), ScenarioError> {
    match child(parent, "origin") {
        None => Ok((rpy(0.0, 0.0, 0.0), [0.0; 3])),
        Some(o) => {
            let p = format!("{path}.origin");
            let xyz = numbers::<3>(cx, o, &p, "xyz", [0.0; 3])?;
            let [r, pi, y] = numbers::<3>(cx, o, &p, "rpy", [0.0; 3])?;
            Ok((rpy(r, pi, y), xyz))
        }
    }
}

/// A link's `<inertial>` in the link's frame (no inertial: no mass).
fn inertial(
    cx: &Ctx<'_>,
    link: roxmltree::Node<'_, '_>,
) -> Result<RigidInertia<f64>, ScenarioError> {
    let path = label(link);
    let Some(node) = child(link, "inertial") else {
        return Ok(RigidInertia::zero());
    };
    let ipath = format!("{path}.inertial");
    let (rot, com) = origin(cx, node, &ipath)?;
    let mass_node = child(node, "mass").ok_or_else(|| {
        cx.err(
            node,
            format!("{ipath}.mass"),
            "missing; an inertial needs <mass value=\"…\"/> (kg, >= 0)".into(),
        )
    })?;
    let m = number(
        cx,
        mass_node,
        &format!("{ipath}.mass"),
        "value",
        None,
        (">= 0 kg (finite)", |v| v >= 0.0 && v.is_finite()),
    )?;
    let inode = child(node, "inertia").ok_or_else(|| {
        cx.err(
            node,
            format!("{ipath}.inertia"),
            "missing; an inertial needs <inertia ixx ixy ixz iyy iyz izz/> (kg·m²)".into(),
        )
    })?;
    let ip = format!("{ipath}.inertia");
    let get = |a: &str| {
        number(
            cx,
            inode,
            &ip,
            a,
            None,
            ("a finite number (kg·m²)", f64::is_finite),
        )
    };
    let (ixx, ixy, ixz, iyy, iyz, izz) = (
        get("ixx")?,
        get("ixy")?,
        get("ixz")?,
        get("iyy")?,
        get("iyz")?,
        get("izz")?,
    );
    let i = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
    // physically consistent: positive semi-definite (Sylvester's criterion on all principal
    // minors, to rounding) and the principal moments satisfy the triangle inequality
    let tol = 1e-12 * (ixx.abs() + iyy.abs() + izz.abs()).max(f64::MIN_POSITIVE);
    let minors2 = [
        ixx * iyy - ixy * ixy,
        ixx * izz - ixz * ixz,
        iyy * izz - iyz * iyz,
    ];
    let det = ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz)
        + ixz * (ixy * iyz - iyy * ixz);
    let scale = (ixx.abs() + iyy.abs() + izz.abs())
        .powi(2)
        .max(f64::MIN_POSITIVE);
    let psd = ixx >= -tol
        && iyy >= -tol
        && izz >= -tol
        && minors2.iter().all(|&d| d >= -1e-12 * scale)
        && det >= -1e-12 * scale * (ixx.abs() + iyy.abs() + izz.abs());
    if !psd {
        return Err(cx.err(
            inode,
            ip,
            format!(
                "[[{ixx}, {ixy}, {ixz}], [{ixy}, {iyy}, {iyz}], [{ixz}, {iyz}, {izz}]] is not \
                 positive semi-definite (2×2 minors {:.3e}, {:.3e}, {:.3e}; determinant {det:.3e}); \
                 allowed: a symmetric positive semi-definite inertia about the centre of mass",
                minors2[0], minors2[1], minors2[2]
            ),
        ));
    }
    if ixx + iyy < izz - tol || iyy + izz < ixx - tol || ixx + izz < iyy - tol {
        return Err(cx.err(
            inode,
            ip,
            format!(
                "ixx = {ixx}, iyy = {iyy}, izz = {izz} break the triangle inequality (each \
                 moment at most the sum of the other two); no rigid body has this inertia"
            ),
        ));
    }
    // the inertia is about the centre of mass in the inertial frame; the body frame is the link's
    let ic = mul_m(&mul_m(&rot, &i), &rsmc_core::arm::spatial::transpose(&rot));
    Ok(RigidInertia { m, c: com, ic })
}

/// Reads an arm from URDF text; `file` names it in messages.
pub fn parse_urdf(text: &str, file: &str) -> Result<UrdfArm, ScenarioError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        ScenarioError {
            file: file.into(),
            line: Some(p.row as usize),
            field: String::new(),
            message: format!("not well-formed XML: {e}"),
        }
    })?;
    let cx = Ctx { file, doc: &doc };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(cx.err(
            robot,
            String::new(),
            format!(
                "the root element is <{}>; a URDF's is <robot>",
                robot.tag_name().name()
            ),
        ));
    }
    let name = robot.attribute("name").unwrap_or("").to_string();

    let mut links = BTreeMap::new();
    for l in robot
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "link")
    {
        let Some(n) = l.attribute("name") else {
            return Err(cx.err(l, "link".into(), "has no name attribute".into()));
        };
        if links.insert(n.to_string(), l).is_some() {
            return Err(cx.err(
                l,
                label(l),
                format!("link \"{n}\" is defined twice; link names must be unique"),
            ));
        }
    }
    if links.is_empty() {
        return Err(cx.err(robot, String::new(), "no <link> elements".into()));
    }

    // joints by parent link; the child's parent joint, to find loops and the root
    let mut by_parent: BTreeMap<String, Vec<roxmltree::Node<'_, '_>>> = BTreeMap::new();
    let mut parent_of: BTreeMap<String, String> = BTreeMap::new();
    let mut joint_names = BTreeSet::new();
    for j in robot
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "joint")
    {
        let Some(jn) = j.attribute("name") else {
            return Err(cx.err(j, "joint".into(), "has no name attribute".into()));
        };
        let path = label(j);
        if !joint_names.insert(jn.to_string()) {
            return Err(cx.err(
                j,
                path,
                format!("joint \"{jn}\" is defined twice; joint names must be unique"),
            ));
        }
        let end = |tag: &str| -> Result<String, ScenarioError> {
            let node = child(j, tag).ok_or_else(|| {
                cx.err(
                    j,
                    format!("{path}.{tag}"),
                    format!("missing; a joint needs <{tag} link=\"…\"/>"),
                )
            })?;
            let l = node.attribute("link").ok_or_else(|| {
                cx.err(
                    node,
                    format!("{path}.{tag}.link"),
                    "missing the link attribute".into(),
                )
            })?;
            if !links.contains_key(l) {
                return Err(cx.err(
                    node,
                    format!("{path}.{tag}.link"),
                    format!("\"{l}\" is not a link of this robot (no <link name=\"{l}\">)"),
                ));
            }
            Ok(l.to_string())
        };
        let (p, c) = (end("parent")?, end("child")?);
        if let Some(prev) = parent_of.insert(c.clone(), jn.to_string()) {
            return Err(cx.err(
                j,
                format!("{path}.child.link"),
                format!(
                    "link \"{c}\" is already the child of joint \"{prev}\": a link has one \
                     parent joint, and this would close a loop"
                ),
            ));
        }
        by_parent.entry(p).or_default().push(j);
    }
    let roots: Vec<&String> = links
        .keys()
        .filter(|l| !parent_of.contains_key(*l))
        .collect();
    let base = match roots.as_slice() {
        [one] => (*one).clone(),
        [] => {
            return Err(cx.err(
                robot,
                String::new(),
                "every link is some joint's child: the joints form a loop and there is no base"
                    .into(),
            ))
        }
        many => {
            return Err(cx.err(
                robot,
                String::new(),
                format!(
                    "{} links are no joint's child ({}); a serial arm has one base",
                    many.len(),
                    many.iter()
                        .map(|s| format!("\"{s}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    };

    // walk the chain from the base: each body gathers its link and the fixed links below it
    let mut arm = Arm::new(GRAVITY);
    let mut joints = Vec::new();
    let mut visited = BTreeSet::new();
    // (link, pose of the link's frame in the current body's frame)
    let mut start = (base.clone(), (rpy(0.0, 0.0, 0.0), [0.0; 3]));
    let mut pending: Option<(roxmltree::Node<'_, '_>, Transform<f64>)> = None;
    let mut tool = base.clone();
    loop {
        let mut body = RigidInertia::zero();
        let mut next: Vec<(roxmltree::Node<'_, '_>, M3<f64>, V3<f64>)> = Vec::new();
        let mut stack = vec![start.clone()];
        while let Some((link, (rot, pos))) = stack.pop() {
            visited.insert(link.clone());
            tool = link.clone();
            let node = links[&link];
            body = body.plus(&inertial(&cx, node)?.in_parent(&rot, &pos));
            for &j in by_parent.get(&link).map(Vec::as_slice).unwrap_or(&[]) {
                let path = label(j);
                let (jr, jp) = origin(&cx, j, &path)?;
                let (r2, p2) = (mul_m(&rot, &jr), add(&pos, &mul_v(&rot, &jp)));
                let kind = j.attribute("type").unwrap_or("");
                match kind {
                    "fixed" => {
                        let c = child(j, "child")
                            .and_then(|c| c.attribute("link"))
                            .unwrap_or_default();
                        stack.push((c.to_string(), (r2, p2)));
                    }
                    "revolute" | "continuous" | "prismatic" => next.push((j, r2, p2)),
                    other => {
                        return Err(cx.err(
                            j,
                            format!("{path}.type"),
                            format!(
                                "\"{other}\": allowed \"revolute\", \"continuous\", \
                                 \"prismatic\" or \"fixed\" (a serial arm on a fixed base)"
                            ),
                        ))
                    }
                }
            }
        }
        if let Some((j, origin)) = pending.take() {
            push_joint(&cx, &mut arm, &mut joints, j, origin, body)?;
        }
        match next.as_slice() {
            [] => break,
            [(j, r, p)] => {
                let c = child(*j, "child")
                    .and_then(|c| c.attribute("link"))
                    .unwrap_or_default()
                    .to_string();
                pending = Some((*j, Transform::from_pose(r, p)));
                start = (c, (rpy(0.0, 0.0, 0.0), [0.0; 3]));
            }
            [(a, ..), (b, ..), ..] => {
                return Err(cx.err(
                    *b,
                    label(*b),
                    format!(
                        "the chain branches: joints \"{}\" and \"{}\" both move links below \
                         the same body; rsmc arms are serial chains",
                        a.attribute("name").unwrap_or(""),
                        b.attribute("name").unwrap_or("")
                    ),
                ))
            }
        }
    }
    if let Some(l) = links.keys().find(|l| !visited.contains(*l)) {
        return Err(cx.err(
            links[l],
            format!("link[{l}]"),
            "is not connected to the base (its joints form a loop of their own)".into(),
        ));
    }
    if joints.is_empty() {
        return Err(cx.err(
            robot,
            String::new(),
            "no moving joint (revolute, continuous or prismatic): nothing to control".into(),
        ));
    }
    Ok(UrdfArm {
        name,
        base,
        tool,
        arm,
        joints,
    })
}

fn push_joint(
    cx: &Ctx<'_>,
    arm: &mut Arm<f64>,
    joints: &mut Vec<JointInfo>,
    j: roxmltree::Node<'_, '_>,
    origin: Transform<f64>,
    body: RigidInertia<f64>,
) -> Result<(), ScenarioError> {
    let path = label(j);
    let ty = j.attribute("type").unwrap_or("");
    let kind = if ty == "prismatic" {
        JointKind::Prismatic
    } else {
        JointKind::Revolute
    };
    let axis = match child(j, "axis") {
        None => [1.0, 0.0, 0.0],
        Some(a) => {
            let v = numbers::<3>(cx, a, &format!("{path}.axis"), "xyz", [1.0, 0.0, 0.0])?;
            if v.iter().map(|x| x * x).sum::<f64>() < 1e-24 {
                return Err(cx.err(
                    a,
                    format!("{path}.axis.xyz"),
                    format!(
                        "({}, {}, {}) is zero; allowed: a non-zero direction",
                        v[0], v[1], v[2]
                    ),
                ));
            }
            v
        }
    };
    let (mut lower, mut upper) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut effort, mut velocity) = (f64::INFINITY, f64::INFINITY);
    if let Some(l) = child(j, "limit") {
        let lp = format!("{path}.limit");
        if ty != "continuous" {
            lower = number(cx, l, &lp, "lower", Some(0.0), ("finite", f64::is_finite))?;
            upper = number(cx, l, &lp, "upper", Some(0.0), ("finite", f64::is_finite))?;
            if lower > upper {
                return Err(cx.err(
                    l,
                    format!("{lp}.lower"),
                    format!("{lower} > upper = {upper}; allowed: lower <= {lp}.upper"),
                ));
            }
        }
        effort = number(
            cx,
            l,
            &lp,
            "effort",
            Some(f64::INFINITY),
            (">= 0", |v| v >= 0.0),
        )?;
        velocity = number(
            cx,
            l,
            &lp,
            "velocity",
            Some(f64::INFINITY),
            (">= 0", |v| v >= 0.0),
        )?;
    }
    let mut friction = Friction::none();
    if let Some(d) = child(j, "dynamics") {
        let dp = format!("{path}.dynamics");
        let ok = (
            ">= 0 (finite)",
            (|v: f64| v >= 0.0 && v.is_finite()) as fn(f64) -> bool,
        );
        friction.viscous = number(cx, d, &dp, "damping", Some(0.0), ok)?;
        friction.coulomb = number(cx, d, &dp, "friction", Some(0.0), ok)?;
    }
    let joint = Joint { kind, axis, origin };
    arm.push(joint, body, friction).map_err(|e| {
        cx.err(
            j,
            path.clone(),
            match e {
                rsmc_core::arm::ArmError::TooManyJoints => format!(
                    "the chain has more than {MAX_JOINTS} moving joints; allowed: 1..={MAX_JOINTS}"
                ),
                other => format!("{other:?}"),
            },
        )
    })?;
    joints.push(JointInfo {
        name: j.attribute("name").unwrap_or("").into(),
        child: child(j, "child")
            .and_then(|c| c.attribute("link"))
            .unwrap_or("")
            .into(),
        kind,
        lower,
        upper,
        effort,
        velocity,
    });
    Ok(())
}

/// Reads an arm from a URDF file.
pub fn load_urdf(path: &std::path::Path) -> Result<UrdfArm, crate::Error> {
    let text = std::fs::read_to_string(path).map_err(|source| crate::Error::Io {
        path: path.into(),
        source,
    })?;
    parse_urdf(&text, &path.display().to_string()).map_err(crate::Error::Scenario)
}
