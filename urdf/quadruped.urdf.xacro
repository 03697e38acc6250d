<?xml version="1.0"?>
<!-- quadsim: the thesis quadruped. Every number comes from robot.yaml (thesis frame, mm, deg, g);
     this file only converts to URDF (REP-103: x forward, y left, z up; m, kg, rad):
     x_urdf = Z/1000, y_urdf = -X/1000, z_urdf = Y/1000 (a reflection, so every rotation changes sense).
     Generate with `quadsim urdf`; never edit the generated quadruped.urdf by hand. -->
<robot name="quadruped" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="robot_yaml" default="robot.yaml"/>
  <xacro:property name="cfg" value="${xacro.load_yaml('$(arg robot_yaml)')}"/>
  <xacro:property name="servo" value="${cfg['servo']}"/>
  <xacro:property name="masses" value="${cfg['masses']}"/>
  <xacro:property name="mm" value="0.001"/>
  <xacro:property name="g" value="0.001"/>

  <material name="pla"><color rgba="0.85 0.55 0.15 1"/></material>
  <material name="servo"><color rgba="0.15 0.35 0.8 1"/></material>
  <material name="foot"><color rgba="0.2 0.2 0.2 1"/></material>

  <!-- Solid box inertia about its centre; sx, sy, sz in m along the link's own x, y, z. -->
  <xacro:macro name="box_inertial" params="mass sx sy sz x y z">
    <inertial>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${mass * (sy*sy + sz*sz) / 12.0}" ixy="0" ixz="0"
               iyy="${mass * (sx*sx + sz*sz) / 12.0}" iyz="0"
               izz="${mass * (sx*sx + sy*sy) / 12.0}"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="box_shape" params="sx sy sz x y z material">
    <visual>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <geometry><box size="${sx} ${sy} ${sz}"/></geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <geometry><box size="${sx} ${sy} ${sz}"/></geometry>
    </collision>
  </xacro:macro>

  <!-- A shape that is both seen and collides: a box, or a cylinder about the link's y (a joint axis). -->
  <xacro:macro name="shape" params="x y z material *geometry">
    <visual>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <xacro:insert_block name="geometry"/>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${x} ${y} ${z}" rpy="0 0 0"/>
      <xacro:insert_block name="geometry"/>
    </collision>
  </xacro:macro>
  <xacro:macro name="y_cylinder" params="r l x y z material">
    <visual>
      <origin xyz="${x} ${y} ${z}" rpy="${pi / 2} 0 0"/>
      <geometry><cylinder radius="${r}" length="${l}"/></geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${x} ${y} ${z}" rpy="${pi / 2} 0 0"/>
      <geometry><cylinder radius="${r}" length="${l}"/></geometry>
    </collision>
  </xacro:macro>

  <xacro:macro name="servo_limit" params="joint">
    <limit lower="${radians(servo['joint_limits_deg'][joint][0])}"
           upper="${radians(servo['joint_limits_deg'][joint][1])}"
           effort="${servo['stall_torque_nm']}" velocity="${servo['no_load_speed_rad_s']}"/>
  </xacro:macro>

  <!-- Body: two plates with supports; inertia box and CoM from robot.yaml (thesis axes X, Y, Z). -->
  <xacro:property name="bm" value="${masses['base_link']}"/>
  <xacro:property name="body" value="${cfg['body']}"/>
  <xacro:property name="bc" value="${cfg['collision']['body']}"/>
  <xacro:property name="body_h" value="${(body['plate_spacing_mm'] + 2 * body['plate_thickness_mm']) * mm}"/>
  <!-- A tab: a vertical cylinder about a coxa axis (robot.yaml collision.body). -->
  <xacro:macro name="body_tab" params="leg">
    <xacro:property name="M" value="${cfg['legs'][leg]['mount_mm']}"/>
    <xacro:shape material="pla" x="${M[2] * mm}" y="${-M[0] * mm}" z="0">
      <geometry><cylinder radius="${bc['tab_radius_mm'] * mm}" length="${body_h}"/></geometry>
    </xacro:shape>
  </xacro:macro>
  <link name="base_link">
    <xacro:box_inertial mass="${bm['mass_g'] * g}"
        sx="${bm['box_mm'][2] * mm}" sy="${bm['box_mm'][0] * mm}" sz="${bm['box_mm'][1] * mm}"
        x="${bm['com_mm'][2] * mm}" y="${-bm['com_mm'][0] * mm}" z="${bm['com_mm'][1] * mm}"/>
    <!-- The plates' outline as a prism: the main rectangle and a round tab about each coxa axis. -->
    <xacro:box_shape material="pla"
        sx="${bc['main_plate_mm'][1] * mm}" sy="${bc['main_plate_mm'][0] * mm}" sz="${body_h}" x="0" y="0" z="0"/>
    <xacro:body_tab leg="rf"/>
    <xacro:body_tab leg="rb"/>
    <xacro:body_tab leg="lf"/>
    <xacro:body_tab leg="lb"/>
  </link>

  <!-- One leg. Joint positions are servo angles q; theta = q + alpha (docs/spec.md, Frames and units).
       Thesis RotY(theta1) = rotation by -theta1 about URDF z; RotX(theta) = +theta about URDF y. -->
  <xacro:macro name="leg" params="name">
    <xacro:property name="L" value="${cfg['legs'][name]}"/>
    <xacro:property name="mc" value="${masses['coxa']}"/>
    <xacro:property name="mf" value="${masses['femur']}"/>
    <xacro:property name="mt" value="${masses['tibia']}"/>
    <xacro:property name="fr" value="${cfg['foot']['radius_mm'] * mm}"/>
    <xacro:property name="fc" value="${cfg['collision']['femur']}"/>

    <joint name="${name}_coxa_joint" type="revolute">
      <parent link="base_link"/>
      <child link="${name}_coxa"/>
      <origin xyz="${L['mount_mm'][2] * mm} ${-L['mount_mm'][0] * mm} ${L['mount_mm'][1] * mm}"
              rpy="0 0 ${-radians(L['alpha_deg'][0])}"/>
      <axis xyz="0 0 -1"/>
      <xacro:servo_limit joint="coxa"/>
    </joint>
    <link name="${name}_coxa">
      <xacro:box_inertial mass="${mc['mass_g'] * g}"
          sx="${mc['box_mm'][0] * mm}" sy="${mc['box_mm'][2] * mm}" sz="${mc['box_mm'][1] * mm}"
          x="${L['d1_mm'] * mm / 2}" y="0" z="0"/>
      <xacro:box_shape material="servo"
          sx="${mc['box_mm'][0] * mm}" sy="${mc['box_mm'][2] * mm}" sz="${mc['box_mm'][1] * mm}"
          x="${L['d1_mm'] * mm / 2}" y="0" z="0"/>
    </link>

    <joint name="${name}_femur_joint" type="revolute">
      <parent link="${name}_coxa"/>
      <child link="${name}_femur"/>
      <origin xyz="${L['d1_mm'] * mm} 0 0" rpy="0 ${radians(L['alpha_deg'][1])} 0"/>
      <axis xyz="0 1 0"/>
      <xacro:servo_limit joint="femur"/>
    </joint>
    <link name="${name}_femur">
      <xacro:box_inertial mass="${mf['mass_g'] * g}"
          sx="${mf['box_mm'][0] * mm}" sy="${mf['box_mm'][2] * mm}" sz="${mf['box_mm'][1] * mm}"
          x="${L['d2_mm'] * mm / 2}" y="0" z="0"/>
      <!-- The H (robot.yaml collision.femur): a plate each side of the tab gap, rounded about both
           axes, and the bar between them midway. -->
      <xacro:property name="ft" value="${fc['plate_thickness_mm'] * mm}"/>
      <xacro:property name="fw" value="${fc['plate_width_mm'] * mm}"/>
      <xacro:property name="fy" value="${(fc['tab_gap_mm'] + fc['plate_thickness_mm']) * mm / 2}"/>
      <xacro:property name="d2" value="${L['d2_mm'] * mm}"/>
      <xacro:macro name="femur_plate" params="side">
        <xacro:shape material="pla" x="${d2 / 2}" y="${side * fy}" z="0">
          <geometry><box size="${d2} ${ft} ${fw}"/></geometry>
        </xacro:shape>
        <xacro:y_cylinder material="pla" r="${fw / 2}" l="${ft}" x="0" y="${side * fy}" z="0"/>
        <xacro:y_cylinder material="pla" r="${fw / 2}" l="${ft}" x="${d2}" y="${side * fy}" z="0"/>
      </xacro:macro>
      <xacro:femur_plate side="1"/>
      <xacro:femur_plate side="-1"/>
      <xacro:shape material="pla" x="${d2 / 2}" y="0" z="0">
        <geometry><box size="${fc['crossbar_mm'] * mm} ${fc['tab_gap_mm'] * mm} ${fw}"/></geometry>
      </xacro:shape>
    </link>

    <joint name="${name}_tibia_joint" type="revolute">
      <parent link="${name}_femur"/>
      <child link="${name}_tibia"/>
      <origin xyz="${L['d2_mm'] * mm} 0 0" rpy="0 ${radians(L['alpha_deg'][2])} 0"/>
      <axis xyz="0 1 0"/>
      <xacro:servo_limit joint="tibia"/>
    </joint>
    <link name="${name}_tibia">
      <xacro:box_inertial mass="${mt['mass_g'] * g}"
          sx="${mt['box_mm'][0] * mm}" sy="${mt['box_mm'][2] * mm}" sz="${mt['box_mm'][1] * mm}"
          x="${mt['box_mm'][0] * mm / 2}" y="${-L['d3x_mm'] * mm / 2}" z="0"/>
      <xacro:box_shape material="pla"
          sx="${mt['box_mm'][0] * mm}" sy="${mt['box_mm'][2] * mm}" sz="${mt['box_mm'][1] * mm}"
          x="${mt['box_mm'][0] * mm / 2}" y="${-L['d3x_mm'] * mm / 2}" z="0"/>
    </link>

    <!-- The foot tip of the forward kinematics (docs/spec.md): Trans(d3x, 0, d3) in thesis axes. -->
    <joint name="${name}_foot_joint" type="fixed">
      <parent link="${name}_tibia"/>
      <child link="${name}_foot"/>
      <origin xyz="${L['d3_mm'] * mm} ${-L['d3x_mm'] * mm} 0" rpy="0 0 0"/>
    </joint>
    <link name="${name}_foot">
      <xacro:property name="m_foot" value="${masses['foot']['mass_g'] * g}"/>
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${m_foot}"/>
        <inertia ixx="${0.4 * m_foot * fr * fr}" ixy="0" ixz="0"
                 iyy="${0.4 * m_foot * fr * fr}" iyz="0" izz="${0.4 * m_foot * fr * fr}"/>
      </inertial>
      <visual>
        <geometry><sphere radius="${fr}"/></geometry>
        <material name="foot"/>
      </visual>
      <collision>
        <geometry><sphere radius="${fr}"/></geometry>
      </collision>
    </link>
  </xacro:macro>

  <xacro:leg name="rf"/>
  <xacro:leg name="rb"/>
  <xacro:leg name="lf"/>
  <xacro:leg name="lb"/>
</robot>
