<?xml version="1.0"?>
<!--
  panda_spoon: Franka Emika Panda (FER) arm with a rigid spoon/tray tool, written by hand for ilirl.
  Primitives only (cylinder, sphere, box), so standard ROS tools, urdf-rs and rapier3d-urdf all accept it.
  Units: metres, radians, kilograms, N*m, rad/s.

  SOURCES (facts only, no files or meshes copied)
  * Kinematics: Franka documentation "Robot and interface specifications"
    (https://frankarobotics.github.io/docs/robot_specifications.html; older copy
    https://frankaemika.github.io/docs/control_parameters.html), modified (Craig) DH table:
        T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)
        joint  a        d      alpha
          1    0        0.333   0
          2    0        0       -pi/2
          3    0        0.316   pi/2
          4    0.0825   0       pi/2
          5   -0.0825   0.384  -pi/2
          6    0        0       pi/2
          7    0.088    0       pi/2
       flange  0        0.107   0      (theta = 0)
    The joint origins below are the same transforms in URDF form (as in franka_description
    robots/fer/kinematics.yaml); urdf/check_fk.py checks them against the table.
  * Joint limits (position, velocity, torque): the same Franka page, FER/Panda joint-space limits
    (control-parameters-joint-fer.csv): q1,q3,q5,q7 in [-2.8973, 2.8973], q2 in [-1.7628, 1.7628],
    q4 in [-3.0718, -0.0698], q6 in [-0.0175, 3.7525]; dq_max 2.175 rad/s (J1-J4), 2.61 rad/s (J5-J7);
    tau_max 87 Nm (J1-J4), 12 Nm (J5-J7).
  * Link masses and centres of mass (inertial origins) for panda_link0..panda_link7:
    franka_description (github.com/frankaemika/franka_description, Apache-2.0) robots/fer/inertials.yaml.
    The inertia TENSORS are NOT Franka's: each one is computed from this file's own primitive shapes (see the
    comment in each link), so they are consistent with the geometry and positive definite.
  * Collision/visual primitives of the arm: radii, lengths and offsets taken from the self-collision capsules
    in franka_description robots/common/franka_arm.xacro; each capsule is written as a cylinder plus a sphere
    at each end (standard URDF has no capsule). Changes of ours are marked in the link comments
    (base column, trimmed link1 bottom, link7 kept behind the flange plane). These shapes are coarse:
    they are collision proxies, not the real Panda surface.
  * OUR OWN DESIGN (no external source): base column, tool adapter plate on panda_link8, the spoon
    (handle, tray, materials, masses), the spoon_bowl_center frame, and all colours.

  Inertia computation: each capsule = solid cylinder + two solid hemispheres (a sphere centred on a cylinder
  end cap of equal radius counts as the outward hemisphere), boxes/cylinders/spheres are solids; the volumes
  are summed (small overlaps between different capsules are counted twice), one uniform density is used
  per link, and the central tensor follows from the parallel-axis theorem. check_fk.py repeats this.
-->
<robot name="panda_spoon">

  <!-- base (fixed to the world by the user). Column r=0.07 h=0.14 is our design; the rear capsule is franka_arm.xacro's link0 capsule (r 0.06, l 0.03, at (-0.075,0,0.06), along x) -->
  <link name="panda_link0">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 3.3992 L, density 705 kg/m^3 so that the mass matches; shape centroid
         -0.02745 0 0.06634), placed at the published CoM. -->
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.00574794941" ixy="0" ixz="-0.000417082145" iyy="0.00925283229" iyz="0" izz="0.00857677068"/>
    </inertial>
    <visual name="base_column_cyl">
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="base_rear_cyl">
      <origin xyz="-0.075 0 0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.03"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="base_rear_end_a">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="base_rear_end_b">
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="base_column_cyl">
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
    </collision>
    <collision name="base_rear_cyl">
      <origin xyz="-0.075 0 0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.03"/></geometry>
    </collision>
    <collision name="base_rear_end_a">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="base_rear_end_b">
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 1: a=0 d=0.333 alpha=0 -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.175"/>
  </joint>

  <!-- franka capsule r 0.06 l 0.283 at z=-0.1915, trimmed (our change) to start at the top of the base column (world z=0.14): no lower sphere, so link1 never reaches below the base / a ground plane at z=0 -->
  <link name="panda_link1">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 2.0697 L, density 1348 kg/m^3 so that the mass matches; shape centroid
         0 0 -0.10095), placed at the published CoM. -->
    <inertial>
      <origin xyz="0.00033 -0.02204 -0.04762" rpy="0 0 0"/>
      <mass value="2.7907"/>
      <inertia ixx="0.0104600815" ixy="0" ixz="0" iyy="0.0104600815" iyz="0" izz="0.00480366393"/>
    </inertial>
    <visual name="link1_cyl">
      <origin xyz="0 0 -0.1215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.143"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link1_end_b">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link1_cyl">
      <origin xyz="0 0 -0.1215" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.143"/></geometry>
    </collision>
    <collision name="link1_end_b">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 2: a=0 d=0 alpha=-pi/2 -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87.0" velocity="2.175"/>
  </joint>

  <!-- franka capsule r 0.06 l 0.12 at origin, along z (joint-2 housing) -->
  <link name="panda_link2">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 2.2619 L, density 1124 kg/m^3 so that the mass matches; shape centroid
         0 0 0), placed at the published CoM. -->
    <inertial>
      <origin xyz="0.00038 -0.09211 0.01908" rpy="0 0 0"/>
      <mass value="2.542"/>
      <inertia ixx="0.011072952" ixy="0" ixz="0" iyy="0.011072952" iyz="0" izz="0.004209552"/>
    </inertial>
    <visual name="link2_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link2_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link2_end_b">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link2_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="link2_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="link2_end_b">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 3: a=0 d=0.316 alpha=pi/2 -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.175"/>
  </joint>

  <!-- franka capsule r 0.06 l 0.15 at (0,0,-0.145), along z (upper arm) -->
  <link name="panda_link3">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 2.6012 L, density 865 kg/m^3 so that the mass matches; shape centroid
         0 0 -0.145), placed at the published CoM. -->
    <inertial>
      <origin xyz="0.05152 0.01696 -0.02971" rpy="0 0 0"/>
      <mass value="2.2513"/>
      <inertia ixx="0.0122495191" ixy="0" ixz="0" iyy="0.0122495191" iyz="0" izz="0.00377043809"/>
    </inertial>
    <visual name="link3_cyl">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link3_end_a">
      <origin xyz="0 0 -0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link3_end_b">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link3_cyl">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
    <collision name="link3_end_a">
      <origin xyz="0 0 -0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="link3_end_b">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 4: a=0.0825 d=0 alpha=pi/2 -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87.0" velocity="2.175"/>
  </joint>

  <!-- franka capsule r 0.06 l 0.12 at origin, along z (elbow housing) -->
  <link name="panda_link4">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 2.2619 L, density 974 kg/m^3 so that the mass matches; shape centroid
         0 0 0), placed at the published CoM. -->
    <inertial>
      <origin xyz="-0.05113 0.05825 0.01698" rpy="0 0 0"/>
      <mass value="2.2037"/>
      <inertia ixx="0.0095993172" ixy="0" ixz="0" iyy="0.0095993172" iyz="0" izz="0.0036493272"/>
    </inertial>
    <visual name="link4_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link4_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link4_end_b">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link4_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="link4_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="link4_end_b">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 5: a=-0.0825 d=0.384 alpha=-pi/2 -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.61"/>
  </joint>

  <!-- franka capsules r 0.06 l 0.10 at (0,0,-0.26) and r 0.025 l 0.14 at (0,0.08,-0.13), along z (forearm) -->
  <link name="panda_link5">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 2.3761 L, density 962 kg/m^3 so that the mass matches; shape centroid
         0 0.01146 -0.24138), placed at the published CoM. -->
    <inertial>
      <origin xyz="-5e-05 0.0373 -0.0928" rpy="0 0 0"/>
      <mass value="2.2855"/>
      <inertia ixx="0.0146877225" ixy="0" ixz="0" iyy="0.012892692" iyz="-0.00291692454" izz="0.00510474095"/>
    </inertial>
    <visual name="link5_forearm_cyl">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link5_forearm_end_a">
      <origin xyz="0 0 -0.31" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link5_forearm_end_b">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link5_strut_cyl">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link5_strut_end_a">
      <origin xyz="0 0.08 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link5_strut_end_b">
      <origin xyz="0 0.08 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link5_forearm_cyl">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
    <collision name="link5_forearm_end_a">
      <origin xyz="0 0 -0.31" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="link5_forearm_end_b">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="link5_strut_cyl">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
    </collision>
    <collision name="link5_strut_end_a">
      <origin xyz="0 0.08 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="link5_strut_end_b">
      <origin xyz="0 0.08 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 6: a=0 d=0 alpha=pi/2 -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12.0" velocity="2.61"/>
  </joint>

  <!-- franka capsule r 0.05 l 0.08 at (0,0,-0.03), along z (wrist housing) -->
  <link name="panda_link6">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 1.1519 L, density 1175 kg/m^3 so that the mass matches; shape centroid
         0 0 -0.03), placed at the published CoM. -->
    <inertial>
      <origin xyz="0.06572 -0.00371 0.00153" rpy="0 0 0"/>
      <mass value="1.353"/>
      <inertia ixx="0.00337635" ixy="0" ixz="0" iyy="0.00337635" iyz="0" izz="0.0015375"/>
    </inertial>
    <visual name="link6_cyl">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
      <material name="panda_white"><color rgba="0.93 0.93 0.93 1"/></material>
    </visual>
    <visual name="link6_end_a">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <visual name="link6_end_b">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="panda_grey"><color rgba="0.62 0.63 0.65 1"/></material>
    </visual>
    <collision name="link6_cyl">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
    </collision>
    <collision name="link6_end_a">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="link6_end_b">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <!-- modified DH row 7: a=0.088 d=0 alpha=pi/2 -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.61"/>
  </joint>

  <!-- franka capsules (group rotated rpy(0,0,pi/4)): r 0.04 l 0.14 at z=0.01 and r 0.03 l 0.01 at (0.06,0,0.082) along x. Our change: main cylinder ends flat at the flange plane z=0.107 (no top sphere) and the small capsule is lowered to z=0.077, so nothing of link7 protrudes past the flange face -->
  <link name="panda_link7">
    <!-- mass + CoM: inertials.yaml. Inertia: central tensor of the primitives below as one uniform solid
         (volume 1.1148 L, density 323 kg/m^3 so that the mass matches; shape centroid
         0.00538 0.00538 0.01844), placed at the published CoM. -->
    <inertial>
      <origin xyz="0.00089 -0.00044 0.05491" rpy="0 0 0"/>
      <mass value="0.35973"/>
      <inertia ixx="0.00138725786" ixy="-7.32184054e-05" ixz="-0.000113331777" iyy="0.00138725786" iyz="-0.000113331777" izz="0.000408050335"/>
    </inertial>
    <visual name="link7_cyl">
      <origin xyz="0 0 0.0235" rpy="0 0 0.7853981633974483"/>
      <geometry><cylinder radius="0.04" length="0.167"/></geometry>
      <material name="panda_dark"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual name="link7_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="panda_dark"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual name="link7_bump_cyl">
      <origin xyz="0.042426406871 0.042426406871 0.077" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
      <material name="panda_dark"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual name="link7_bump_end_a">
      <origin xyz="0.038890872965 0.038890872965 0.077" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="panda_dark"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual name="link7_bump_end_b">
      <origin xyz="0.045961940777 0.045961940777 0.077" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="panda_dark"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision name="link7_cyl">
      <origin xyz="0 0 0.0235" rpy="0 0 0.7853981633974483"/>
      <geometry><cylinder radius="0.04" length="0.167"/></geometry>
    </collision>
    <collision name="link7_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="link7_bump_cyl">
      <origin xyz="0.042426406871 0.042426406871 0.077" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
    </collision>
    <collision name="link7_bump_end_a">
      <origin xyz="0.038890872965 0.038890872965 0.077" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision name="link7_bump_end_b">
      <origin xyz="0.045961940777 0.045961940777 0.077" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>

  <!-- flange: modified DH "Flange" row a=0 d=0.107 alpha=0 theta=0 -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

  <!-- flange frame (franka: link8, fixed 0.107 along link7 z). Carries our tool adapter plate: aluminium disc, diameter 63 mm, 10 mm thick, on the flange face -->
  <link name="panda_link8">
    <!-- our design: uniform solid of density 2700 kg/m^3 (volume 31.17 cm^3); CoM = centroid of the
         primitives, inertia = their central tensor (parallel-axis sum). -->
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.0841656234"/>
      <inertia ixx="2.15797151e-05" ixy="0" ixz="0" iyy="2.15797151e-05" iyz="0" izz="4.17566699e-05"/>
    </inertial>
    <visual name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>
      <material name="flange_metal"><color rgba="0.45 0.46 0.48 1"/></material>
    </visual>
    <collision name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>
    </collision>
  </link>

  <!-- ===================== SPOON (our design) =====================
       In the spoon frame (x = handle, z = flange z):
         handle      box 0.16 x 0.016 x 0.010, x in [-0.01, 0.15], z in [0, 0.01] (lies on the adapter plate)
         tray floor  box 0.07 x 0.07 x 0.010, x in [0.15, 0.22], |y| <= 0.035, z in [0.006, 0.016]
         4 walls     6 mm thick, 15 mm high, on the floor rim, z in [-0.009, 0.006]
       So the tray is 70 mm square outside, 58 x 58 mm inside, walls 15 mm above the floor surface, and it
       opens towards -z (towards the flange side): when the flange z axis points straight down (world -z),
       the floor is horizontal and the tray opens upwards. Tray-floor centre: (0.185, 0, 0.006) in the spoon
       frame = 0.185 m from the flange axis and 0.016 m beyond the flange face, along the handle.
       A ball of radius 0.02 resting in it has its centre 0.02 m above the floor, 5 mm above the wall tops; pressed
       against a wall it touches the wall's top inner edge, and statically it only rolls out if the tray tilts by
       more than atan(sqrt(0.02^2-0.005^2)/0.005) = 75.5 deg (check_fk.py prints this from the geometry). -->
  <joint name="spoon_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="spoon"/>
    <origin xyz="0 0 0.01" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <!-- OUR DESIGN. Rigid spoon, PLA-like plastic. Frame: origin on the adapter plate face (link8 z=0.01), z = link8 z (out of the flange), x = handle direction (link8 rotated by -pi/4 about z like franka's hand mount, so with q7=pi/4 the handle points along base +x when the flange points down) -->
  <link name="spoon">
    <!-- our design: uniform solid of density 1250 kg/m^3 (volume 97.64 cm^3); CoM = centroid of the
         primitives, inertia = their central tensor (parallel-axis sum). -->
    <inertial>
      <origin xyz="0.154848422778 0 0.006477263417" rpy="0 0 0"/>
      <mass value="0.12205"/>
      <inertia ixx="4.99992161e-05" ixy="0" ixz="-5.43632937e-06" iyy="0.000429825412" iyz="0" izz="0.000470879562"/>
    </inertial>
    <visual name="handle">
      <origin xyz="0.07 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.16 0.016 0.01"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <visual name="tray_floor">
      <origin xyz="0.185 0 0.011" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.01"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <visual name="tray_wall_left">
      <origin xyz="0.185 0.032 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.07 0.006 0.015"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <visual name="tray_wall_right">
      <origin xyz="0.185 -0.032 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.07 0.006 0.015"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <visual name="tray_wall_near">
      <origin xyz="0.153 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.006 0.058 0.015"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <visual name="tray_wall_far">
      <origin xyz="0.217 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.006 0.058 0.015"/></geometry>
      <material name="spoon_orange"><color rgba="0.95 0.5 0.12 1"/></material>
    </visual>
    <collision name="handle">
      <origin xyz="0.07 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.16 0.016 0.01"/></geometry>
    </collision>
    <collision name="tray_floor">
      <origin xyz="0.185 0 0.011" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.01"/></geometry>
    </collision>
    <collision name="tray_wall_left">
      <origin xyz="0.185 0.032 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.07 0.006 0.015"/></geometry>
    </collision>
    <collision name="tray_wall_right">
      <origin xyz="0.185 -0.032 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.07 0.006 0.015"/></geometry>
    </collision>
    <collision name="tray_wall_near">
      <origin xyz="0.153 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.006 0.058 0.015"/></geometry>
    </collision>
    <collision name="tray_wall_far">
      <origin xyz="0.217 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.006 0.058 0.015"/></geometry>
    </collision>
  </link>

  <!-- frame only: centre of the tray floor's top surface; its z axis is the tray's "up" normal (= -z of
       panda_link8). A ball of radius r resting in the tray has its centre at z = r in this frame. -->
  <joint name="spoon_bowl_center_joint" type="fixed">
    <parent link="spoon"/>
    <child link="spoon_bowl_center"/>
    <origin xyz="0.185 0 0.006" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="spoon_bowl_center">
    <!-- placeholder inertial (1 g, like a 5 mm sphere) so loaders that drop empty links keep this frame
         (rapier3d-urdf squeeze_empty_fixed_links only removes links with no visual, collision or inertial) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="1e-08" iyz="0" izz="1e-08"/>
    </inertial>
  </link>

</robot>
