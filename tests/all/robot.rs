//! Bolt's URDF and the controller's robot model: mass, CoM, kinematics, Jacobians, bad files.

use gaitlab::robot::{
    BOLT_URDF, JointVector, Kinematics, MAX_DOFS, RobotError, RobotModel, RobotState,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn bolt() -> RobotModel {
    RobotModel::from_file(BOLT_URDF).expect("Bolt's URDF loads")
}

#[test]
fn bolt_has_the_published_mass_and_six_actuated_joints() {
    let m = bolt();
    assert!(
        (m.total_mass() - 1.25387789).abs() < 1e-8,
        "{}",
        m.total_mass()
    );
    assert_eq!(m.dof_count(), 6);
    for name in ["FL_HAA", "FL_HFE", "FL_KFE", "FR_HAA", "FR_HFE", "FR_KFE"] {
        assert!(m.dof_index(name).is_some(), "{name}");
    }
    assert_eq!(m.links()[m.root()].name, "base_link");
}

#[test]
fn every_link_of_the_urdf_file_states_its_mass_and_they_sum_to_bolts() {
    // Read from the file's text, not through our loader: a tool that gives a link without an
    // <inertial> 1 kg (PyBullet) must find one on every link, the massless feet included.
    let text = std::fs::read_to_string(BOLT_URDF).unwrap();
    let mut total = 0.0;
    let mut links = 0;
    for block in text.split("<link name=").skip(1) {
        let block = &block[..block.find("</link>").expect("a closed link")];
        let name = block.split('"').nth(1).unwrap();
        let inertial = block
            .find("<inertial>")
            .unwrap_or_else(|| panic!("link {name} has no <inertial>"));
        let mass = block[inertial..]
            .split("<mass value=\"")
            .nth(1)
            .and_then(|m| m.split('"').next())
            .and_then(|m| m.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("link {name} has no mass"));
        total += mass;
        links += 1;
    }
    assert_eq!(links, 9);
    assert!((total - 1.25387789).abs() < 1e-8, "{total}");
    assert!((bolt().total_mass() - total).abs() < 1e-12);
}

#[test]
fn com_at_zero_configuration_matches_a_hand_computation() {
    // Link frames at q = 0 (all origins rpy = 0): sums of the published joint origins.
    // (mass, frame origin, CoM in the frame), left side; the right side mirrors y.
    let left = [
        (
            0.14004265,
            [0.0, 0.0636, 0.0],
            [0.01708256, -0.00446892, -0.01095830],
        ),
        (
            0.14853845,
            [0.0, 0.0781, -0.0386],
            [0.00001377, 0.01935853, -0.11870700],
        ),
        (
            0.03117243,
            [0.0, 0.1155, -0.2386],
            [0.0, 0.00836718, -0.11591877],
        ),
    ];
    let right = [
        (
            0.14004412,
            [0.0, -0.0636, 0.0],
            [0.01708233, 0.00447099, -0.01095846],
        ),
        (
            0.14853845,
            [0.0, -0.0781, -0.0386],
            [-0.00001377, -0.01935853, -0.11870700],
        ),
        (
            0.03117243,
            [0.0, -0.1155, -0.2386],
            [0.0, -0.00836718, -0.11591877],
        ),
    ];
    let mut sum = Vector3::zeros();
    let mut mass = 0.61436936;
    for (m, o, c) in left.iter().chain(right.iter()) {
        sum += *m * (Vector3::from(*o) + Vector3::from(*c));
        mass += m;
    }
    let expected = sum / mass;
    let model = bolt();
    let mut k = Kinematics::new(&model);
    let base = Isometry3::translation(0.1, -0.2, 0.5);
    k.update(&model, &RobotState::at_rest(base, vec![0.0; 6]));
    let com = k.com(&model) - Vector3::new(0.1, -0.2, 0.5);
    assert!((com - expected).norm() < 1e-12, "{com:?} vs {expected:?}");
    // The foot frames sit at (0, ±0.1235, −0.4386) from the base.
    let foot = k
        .pose(model.link_index("FL_FOOT").unwrap())
        .translation
        .vector
        - base.translation.vector;
    assert!(
        (foot - Vector3::new(0.0, 0.1235, -0.4386)).norm() < 1e-12,
        "{foot:?}"
    );
}

/// A random floating-base state of Bolt: base pose and twist, joint angles and speeds.
pub fn random_state(seed: u64) -> RobotState {
    let mut rng = super::rng::Rng::new(seed);
    let mut u = |k: f64| rng.uniform(-k, k);
    let rot = UnitQuaternion::from_euler_angles(u(0.5), u(0.5), u(3.0));
    let base = Isometry3::from_parts(Translation3::new(u(1.0), u(1.0), 0.3 + u(0.1)), rot);
    let mut s = RobotState::at_rest(base, (0..6).map(|_| u(1.2)).collect::<JointVector>());
    s.base_linear_velocity = Vector3::new(u(1.0), u(1.0), u(1.0));
    s.base_angular_velocity = Vector3::new(u(2.0), u(2.0), u(2.0));
    s.qd = (0..6).map(|_| u(5.0)).collect();
    s
}

#[test]
fn point_and_com_jacobians_match_finite_differences() {
    let model = bolt();
    let mut k = Kinematics::new(&model);
    let feet = [
        model.link_index("FL_FOOT").unwrap(),
        model.link_index("FR_FOOT").unwrap(),
    ];
    let h = 1e-6;
    for seed in 0..20 {
        let state = random_state(seed);
        k.update(&model, &state);
        let mut cols = vec![Vector3::zeros(); 6];
        let mut com_cols = vec![Vector3::zeros(); 6];
        k.com_jacobian(&model, &mut com_cols);
        for &foot in &feet {
            let p = k.pose(foot).translation.vector;
            k.point_jacobian(&model, foot, &p, &mut cols);
            for d in 0..6 {
                let (mut plus, mut minus) = (state.clone(), state.clone());
                plus.q[d] += h;
                minus.q[d] -= h;
                let mut kp = Kinematics::new(&model);
                let mut km = Kinematics::new(&model);
                kp.update(&model, &plus);
                km.update(&model, &minus);
                let fd = (kp.pose(foot).translation.vector - km.pose(foot).translation.vector)
                    / (2.0 * h);
                assert!(
                    (fd - cols[d]).norm() < 1e-8,
                    "foot {foot}, dof {d}: {fd:?} vs {:?}",
                    cols[d]
                );
                let fd_com = (kp.com(&model) - km.com(&model)) / (2.0 * h);
                assert!((fd_com - com_cols[d]).norm() < 1e-8, "CoM, dof {d}");
            }
        }
    }
}

#[test]
fn velocities_match_finite_differences_of_positions() {
    // CoM velocity and foot velocity from the tree's velocity recursion against the motion of
    // the positions over a small time step (base pose integrated with its twist).
    let model = bolt();
    let foot = model.link_index("FR_FOOT").unwrap();
    for seed in 0..20 {
        let s = random_state(100 + seed);
        let h = 1e-6;
        let advance = |sign: f64| {
            let mut n = s.clone();
            let dt = sign * h;
            n.world_T_base.translation.vector += s.base_linear_velocity * dt;
            n.world_T_base.rotation =
                UnitQuaternion::from_scaled_axis(s.base_angular_velocity * dt)
                    * s.world_T_base.rotation;
            for d in 0..6 {
                n.q[d] += s.qd[d] * dt;
            }
            let mut k = Kinematics::new(&model);
            k.update(&model, &n);
            (k.com(&model), k.pose(foot).translation.vector)
        };
        let (cp, fp) = advance(1.0);
        let (cm, fm) = advance(-1.0);
        let mut k = Kinematics::new(&model);
        k.update(&model, &s);
        let v_com = k.com_velocity(&model);
        let v_foot = k.point_velocity(foot, &k.pose(foot).translation.vector);
        assert!(
            ((cp - cm) / (2.0 * h) - v_com).norm() < 1e-7,
            "CoM velocity"
        );
        assert!(
            ((fp - fm) / (2.0 * h) - v_foot).norm() < 1e-7,
            "foot velocity"
        );
    }
}

#[test]
fn broken_urdfs_are_errors_that_name_the_file_and_the_element() {
    let text = std::fs::read_to_string(BOLT_URDF).unwrap();
    let cases = [
        (
            text.replace("<link name=\"FL_FOOT\">", "<link name=\"FL_FOOT\"><broken"),
            "does not parse",
        ),
        (
            text.replace("<parent link=\"FL_UPPER_LEG\"/>", "<parent link=\"NOPE\"/>"),
            "joint \"FL_KFE\"",
        ),
        (
            text.replace("type=\"fixed\"", "type=\"floating\""),
            "not supported",
        ),
        (
            text.replace("<mass value=\"0.61436936\"/>", "<mass value=\"-1\"/>"),
            "link \"base_link\"",
        ),
        (
            text.replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 0\"/>"),
            "axis",
        ),
    ];
    for (broken, expected) in cases {
        let err = RobotModel::from_urdf_str(&broken, "broken.urdf").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("broken.urdf") && msg.contains(expected),
            "{msg}"
        );
    }
    let missing = RobotModel::from_file("no/such/robot.urdf").unwrap_err();
    assert!(
        matches!(missing, RobotError::Io { .. })
            && missing.to_string().contains("no/such/robot.urdf")
    );
}

#[test]
fn the_foot_radius_is_read_from_the_urdf() {
    use gaitlab::robot::RobotDescription;
    use gaitlab::wbc::BipedLayout;
    let bolt = RobotDescription::bolt();
    let layout = BipedLayout::bolt(&bolt.model, &bolt.source).unwrap();
    assert_eq!(layout.foot_radius, 0.016);
    let text = std::fs::read_to_string(BOLT_URDF).unwrap();
    let bigger = text.replace("<sphere radius=\"0.016\"/>", "<sphere radius=\"0.02\"/>");
    let robot = RobotDescription::from_urdf_str(&bigger, "bigger.urdf").unwrap();
    assert_eq!(
        BipedLayout::bolt(&robot.model, &robot.source)
            .unwrap()
            .foot_radius,
        0.02
    );
    // One foot bigger than the other is refused, naming the file.
    let left_only = text.replacen("<sphere radius=\"0.016\"/>", "<sphere radius=\"0.02\"/>", 2);
    let robot = RobotDescription::from_urdf_str(&left_only, "uneven.urdf").unwrap();
    let err = BipedLayout::bolt(&robot.model, &robot.source).unwrap_err();
    assert!(err.to_string().contains("uneven.urdf"), "{err}");
}

#[test]
fn any_tree_of_revolute_and_fixed_joints_loads() {
    let urdf = r#"<robot name="arm">
      <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0 0.5"/><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="c"/>
      <joint name="j1" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0 0 1"/></joint>
    </robot>"#;
    let m = RobotModel::from_urdf_str(urdf, "arm.urdf").unwrap();
    assert_eq!(m.dof_count(), 1);
    let mut k = Kinematics::new(&m);
    k.update(
        &m,
        &RobotState::at_rest(Isometry3::identity(), vec![std::f64::consts::FRAC_PI_2]),
    );
    // Rotating b by +90° about y takes its z axis to +x.
    let c = k.pose(m.link_index("c").unwrap()).translation.vector;
    assert!((c - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12, "{c:?}");
    assert!((k.com(&m) - Vector3::new(1.0 / 3.0, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn centroidal_momentum_of_a_rigid_motion_is_the_locked_inertia_times_the_rate() {
    let model = bolt();
    let mut k = Kinematics::new(&model);
    for seed in 0..20 {
        let mut state = random_state(seed);
        state.qd.iter_mut().for_each(|v| *v = 0.0);
        k.update(&model, &state);
        let (l, inertia) = k.centroidal_momentum(&model);
        let expected = inertia * state.base_angular_velocity;
        assert!(
            (l - expected).norm() < 1e-12 + 1e-9 * expected.norm(),
            "seed {seed}: {l:?} vs {expected:?}"
        );
        assert!((inertia - inertia.transpose()).amax() < 1e-15);
        assert!(inertia.symmetric_eigenvalues().min() > 0.0);
        // The base's translation carries no angular momentum about the CoM.
        let mut moved = state.clone();
        moved.base_linear_velocity += nalgebra::Vector3::new(0.3, -0.2, 0.5);
        k.update(&model, &moved);
        assert!((k.centroidal_momentum(&model).0 - l).norm() < 1e-12);
    }
}

#[test]
fn a_robot_with_more_joints_than_gaitlab_holds_is_refused_by_name() {
    let chain = |n: usize| {
        let mut s = String::from(r#"<robot name="snake"><link name="l0"/>"#);
        for i in 1..=n {
            s += &format!(
                r#"<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>"#,
                p = i - 1
            );
        }
        s + "</robot>"
    };
    assert_eq!(
        RobotModel::from_urdf_str(&chain(MAX_DOFS), "snake.urdf")
            .unwrap()
            .dof_count(),
        MAX_DOFS
    );
    let err = RobotModel::from_urdf_str(&chain(MAX_DOFS + 1), "snake.urdf").unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("snake.urdf")
            && text.contains(&format!("j{}", MAX_DOFS + 1))
            && text.contains("32"),
        "{text}"
    );
}
