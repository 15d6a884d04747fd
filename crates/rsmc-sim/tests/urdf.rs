//! URDF in: the shipped arms load with the numbers of their generator, fixed joints fold like
//! Pinocchio's, and every malformed file gets a message with the file, the line, the element
//! and field, the value and what is allowed.

use rsmc_core::arm::{JointKind, MAX_JOINTS};
use rsmc_sim::scenario::urdf::{load_urdf, parse_urdf};

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_shipped_arms_load() {
    let ur5 = load_urdf(&root().join("robots/ur5.urdf")).unwrap();
    assert_eq!((ur5.name.as_str(), ur5.arm.n()), ("ur5", 6));
    assert_eq!(
        (ur5.base.as_str(), ur5.tool.as_str()),
        ("base_link", "tool0")
    );
    assert_eq!(ur5.joints[2].name, "elbow_joint");
    assert_eq!(ur5.joints[0].effort, 150.0);
    assert_eq!(ur5.joints[5].effort, 28.0);
    // masses as published (tools/arms/make-urdfs.py)
    let masses: Vec<f64> = (0..6).map(|i| ur5.arm.body(i).unwrap().m).collect();
    assert_eq!(masses, [3.7, 8.393, 2.33, 1.219, 1.219, 0.1897]);
    let planar = load_urdf(&root().join("robots/planar-2link.urdf")).unwrap();
    assert_eq!(planar.arm.n(), 2);
    assert_eq!(planar.joints[1].kind, JointKind::Revolute);
    assert_eq!(planar.arm.friction(0).unwrap().viscous, 0.1);
    assert_eq!(planar.arm.friction(1).unwrap().coulomb, 0.2);
}

const HEAD: &str = r#"<robot name="r">
<link name="a"/>
<link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
"#;

fn joint(extra: &str) -> String {
    format!(
        "{HEAD}<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>{extra}</joint>\n</robot>"
    )
}

fn err(text: &str) -> String {
    parse_urdf(text, "arm.urdf").unwrap_err().to_string()
}

#[test]
fn fixed_links_fold_into_their_parent_body() {
    // a mass on a fixed link beyond b equals the same mass put into b's inertial
    let split = format!(
        "{HEAD}<link name=\"c\"><inertial><origin xyz=\"0.5 0 0\"/><mass value=\"2\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\
         <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 1 0\"/></joint>\
         <joint name=\"f\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/><origin xyz=\"0.5 0 0\"/></joint></robot>"
    );
    let arm = parse_urdf(&split, "split").unwrap();
    assert_eq!(arm.tool, "c");
    let body = arm.arm.body(0).unwrap();
    assert_eq!(body.m, 3.0);
    // centre of mass: (1 kg at 0, 2 kg at x = 1) → x = 2/3
    assert!((body.c[0] - 2.0 / 3.0).abs() < 1e-15);
    // iyy: 0.1 + 0.01 + 1·(2/3)² + 2·(1/3)²
    let iyy = 0.1 + 0.01 + 4.0 / 9.0 + 2.0 / 9.0;
    assert!((body.ic[1][1] - iyy).abs() < 1e-14, "{}", body.ic[1][1]);
}

#[test]
fn malformed_urdfs_name_the_element_field_value_and_range() {
    let cases: Vec<(String, &str)> = vec![
        (
            joint(r#"<axis xyz="0 0 0"/>"#),
            "arm.urdf:4: joint[j].axis.xyz: (0, 0, 0) is zero; allowed: a non-zero direction",
        ),
        (
            joint(r#"<axis xyz="0 1"/>"#),
            "arm.urdf:4: joint[j].axis.xyz: \"0 1\" is not 3 finite numbers separated by spaces",
        ),
        (
            joint(r#"<origin xyz="0 0 nan"/>"#),
            "joint[j].origin.xyz: \"0 0 nan\" is not 3 finite numbers",
        ),
        (
            joint(r#"<limit lower="1" upper="-1" effort="5" velocity="1"/>"#),
            "joint[j].limit.lower: 1 > upper = -1; allowed: lower <= joint[j].limit.upper",
        ),
        (
            joint(r#"<limit lower="0" upper="1" effort="-5" velocity="1"/>"#),
            "joint[j].limit.effort: -5: allowed >= 0",
        ),
        (
            joint(r#"<dynamics damping="-0.1"/>"#),
            "joint[j].dynamics.damping: -0.1: allowed >= 0 (finite)",
        ),
        (
            HEAD.to_string()
                + r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#,
            "joint[j].type: \"floating\": allowed \"revolute\", \"continuous\", \"prismatic\" or \"fixed\"",
        ),
        (
            HEAD.to_string()
                + r#"<joint name="j" type="revolute"><parent link="x"/><child link="b"/></joint></robot>"#,
            "arm.urdf:4: joint[j].parent.link: \"x\" is not a link of this robot",
        ),
        (
            HEAD.to_string()
                + r#"<joint name="j" type="revolute"><child link="b"/></joint></robot>"#,
            "joint[j].parent: missing; a joint needs <parent link=\"…\"/>",
        ),
        (
            HEAD.to_string()
                + r#"<link name="c"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint><joint name="k" type="revolute"><parent link="c"/><child link="b"/></joint></robot>"#,
            "joint[k].child.link: link \"b\" is already the child of joint \"j\": a link has one parent joint, and this would close a loop",
        ),
        (
            HEAD.to_string()
                + r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint><joint name="k" type="revolute"><parent link="b"/><child link="a"/></joint></robot>"#,
            "every link is some joint's child: the joints form a loop and there is no base",
        ),
        (
            HEAD.to_string()
                + r#"<link name="c"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint><joint name="k" type="revolute"><parent link="a"/><child link="c"/></joint></robot>"#,
            "joint[k]: the chain branches: joints \"j\" and \"k\" both move links below the same body",
        ),
        (
            HEAD.to_string() + r#"<link name="a"/></robot>"#,
            "link[a]: link \"a\" is defined twice",
        ),
        (
            HEAD.to_string()
                + r#"<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#,
            "no moving joint (revolute, continuous or prismatic): nothing to control",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="-1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#.into(),
            "link[b].inertial.mass.value: -1: allowed >= 0 kg (finite)",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0.5" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#.into(),
            "link[b].inertial.inertia: [[0.1, 0.5, 0], [0.5, 0.1, 0], [0, 0, 0.1]] is not positive semi-definite",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#.into(),
            "link[b].inertial.inertia: ixx = 0.1, iyy = 0.1, izz = 0.5 break the triangle inequality",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#.into(),
            "link[b].inertial.inertia: missing; an inertial needs <inertia ixx ixy ixz iyy iyz izz/>",
        ),
        (
            "<robot><link name=\"a\">".into(),
            "arm.urdf:1: not well-formed XML",
        ),
        (
            "<sdf/>".into(),
            "the root element is <sdf>; a URDF's is <robot>",
        ),
    ];
    for (text, want) in &cases {
        let got = err(text);
        assert!(
            got.contains(want),
            "\n got: {got}\nwant: {want}\nfile: {text}"
        );
        assert!(
            got.starts_with("arm.urdf:"),
            "{got}: the file and line come first"
        );
    }
    // more than MAX_JOINTS moving joints
    let mut text = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for i in 1..=MAX_JOINTS + 1 {
        text += &format!(
            "<link name=\"l{i}\"/><joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/></joint>",
            i - 1
        );
    }
    text += "</robot>";
    assert!(err(&text).contains(&format!(
        "joint[j{}]: the chain has more than {MAX_JOINTS} moving joints; allowed: 1..={MAX_JOINTS}",
        MAX_JOINTS + 1
    )));
    // a missing file names the path
    let e = load_urdf(std::path::Path::new("/nonexistent/arm.urdf")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/arm.urdf"), "{e}");
}

#[test]
fn the_built_in_arms_are_the_shipped_urdfs() {
    use rsmc_core::arm::models;
    for (file, built) in [
        ("robots/ur5.urdf", models::ur5::<f64>().unwrap()),
        (
            "robots/planar-2link.urdf",
            models::planar_2link::<f64>().unwrap(),
        ),
    ] {
        let parsed = load_urdf(&root().join(file)).unwrap().arm;
        assert_eq!(parsed.n(), built.n(), "{file}");
        let close = |a: f64, b: f64, what: &str| {
            // the generator's Python maths and Rust's sin/cos may differ in the last bit
            assert!(
                (a - b).abs() <= 1e-15 * (1.0 + a.abs()),
                "{file}: {what}: {a} vs {b}"
            );
        };
        for i in 0..parsed.n() {
            let (jp, jb) = (parsed.joint(i).unwrap(), built.joint(i).unwrap());
            assert_eq!(jp.kind, jb.kind);
            for k in 0..3 {
                close(jp.axis[k], jb.axis[k], "axis");
                close(jp.origin.r[k], jb.origin.r[k], "origin");
                for l in 0..3 {
                    close(jp.origin.e[k][l], jb.origin.e[k][l], "rotation");
                }
            }
            let (bp, bb) = (parsed.body(i).unwrap(), built.body(i).unwrap());
            close(bp.m, bb.m, "mass");
            for k in 0..3 {
                close(bp.c[k], bb.c[k], "centre of mass");
                for l in 0..3 {
                    close(bp.ic[k][l], bb.ic[k][l], "inertia");
                }
            }
            assert_eq!(parsed.friction(i), built.friction(i));
        }
        assert_eq!(parsed.gravity, built.gravity);
    }
}
