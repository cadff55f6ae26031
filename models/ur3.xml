<!-- UR3 arm from its published standard Denavit-Hartenberg parameters (docs/robots.md):
     link i is Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); capsules along each link, no meshes.
     d = 0.1519 0 0 0.11235 0.08535 0.0819 m, a = 0 -0.24365 -0.21325 0 0 0 m,
     alpha = pi/2 0 0 pi/2 -pi/2 0. Site "flange": the tool flange (DH frame 6); site "tcp":
     at the helmet centre, 0.15 m along the flange z axis (the 125 mm helmet radius plus a
     25 mm adapter), and the 250 mm helmet sphere around it. Wrist 3 turns without limit.
     Joint speed limits [rad/s] are in the custom numeric "max_joint_speed_rad_s".
     Opens in mujoco-simulate: the position actuators hold the sliders' joint angles. -->
<mujoco model="ur3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002">
    <flag contact="disable" gravity="disable"/>
  </option>
  <custom>
    <numeric name="max_joint_speed_rad_s" data="3.14159 3.14159 3.14159 6.28319 6.28319 6.28319"/>
  </custom>
  <default>
    <joint type="hinge" axis="0 0 1" damping="2"/>
    <geom type="capsule" size="0.035" rgba="0.6 0.65 0.7 1"/>
    <position kp="100"/>
  </default>
  <worldbody>
    <light name="top" pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" rgba="0.85 0.85 0.85 1"/>
    <geom name="base" type="cylinder" size="0.0525 0.01" pos="0 0 0.01"/>
    <body name="shoulder_link" pos="0 0 0">
      <joint name="shoulder_pan" range="-6.283185307179586 6.283185307179586"/>
      <geom name="shoulder_link" fromto="0 0 0 0 0 0.1519"/>
      <body name="upper_arm_link" pos="0 0 0.1519" euler="1.570796326794897 0 0">
        <joint name="shoulder_lift" range="-6.283185307179586 6.283185307179586"/>
        <geom name="upper_arm_link" fromto="0 0 0 -0.24365 0 0"/>
        <body name="forearm_link" pos="-0.24365 0 0">
          <joint name="elbow" range="-6.283185307179586 6.283185307179586"/>
          <geom name="forearm_link" fromto="0 0 0 -0.21325 0 0"/>
          <body name="wrist_1_link" pos="-0.21325 0 0">
            <joint name="wrist_1" range="-6.283185307179586 6.283185307179586"/>
            <geom name="wrist_1_link" fromto="0 0 0 0 0 0.11235"/>
            <body name="wrist_2_link" pos="0 0 0.11235" euler="1.570796326794897 0 0">
              <joint name="wrist_2" range="-6.283185307179586 6.283185307179586"/>
              <geom name="wrist_2_link" fromto="0 0 0 0 0 0.08535"/>
              <body name="wrist_3_link" pos="0 0 0.08535" euler="-1.570796326794897 0 0">
                <joint name="wrist_3"/>
                <geom name="wrist_3_link" fromto="0 0 0 0 0 0.0819"/>
                <body name="flange" pos="0 0 0.0819">
                  <site name="flange" size="0.01" rgba="1 0.5 0 1"/>
                  <site name="tcp" pos="0 0 0.15" size="0.01" rgba="0 0.6 1 1"/>
                  <geom name="helmet" type="sphere" size="0.125" pos="0 0 0.15" rgba="0.9 0.8 0.6 0.4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="shoulder_pan" joint="shoulder_pan" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="shoulder_lift" joint="shoulder_lift" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="elbow" joint="elbow" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="wrist_1" joint="wrist_1" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="wrist_2" joint="wrist_2" ctrlrange="-6.283185307179586 6.283185307179586"/>
    <position name="wrist_3" joint="wrist_3" ctrlrange="-6.283185307179586 6.283185307179586"/>
  </actuator>
</mujoco>
