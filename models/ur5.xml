<!-- UR5 arm from its published standard Denavit-Hartenberg parameters (docs/robots.md):
     link i is Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); capsules along each link, no meshes.
     d = 0.089159 0 0 0.10915 0.09465 0.0823 m, a = 0 -0.425 -0.39225 0 0 0 m,
     alpha = pi/2 0 0 pi/2 -pi/2 0. Site "flange": the tool flange (DH frame 6); site "tcp":
     at the flange itself: the mount that holds the imaging ring is not designed yet.
     Joint speed limits [rad/s] are in the custom numeric "max_joint_speed_rad_s".
     Opens in mujoco-simulate: the position actuators hold the sliders' joint angles. -->
<mujoco model="ur5">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002">
    <flag contact="disable" gravity="disable"/>
  </option>
  <custom>
    <numeric name="max_joint_speed_rad_s" data="3.14159 3.14159 3.14159 3.14159 3.14159 3.14159"/>
  </custom>
  <default>
    <joint type="hinge" axis="0 0 1" damping="2"/>
    <geom type="capsule" size="0.05" rgba="0.6 0.65 0.7 1"/>
    <position kp="100"/>
  </default>
  <worldbody>
    <light name="top" pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" rgba="0.85 0.85 0.85 1"/>
    <geom name="base" type="cylinder" size="0.075 0.01" pos="0 0 0.01"/>
    <body name="shoulder_link" pos="0 0 0">
      <joint name="shoulder_pan" range="-6.283185307179586 6.283185307179586"/>
      <geom name="shoulder_link" fromto="0 0 0 0 0 0.089159"/>
      <body name="upper_arm_link" pos="0 0 0.089159" euler="1.570796326794897 0 0">
        <joint name="shoulder_lift" range="-6.283185307179586 6.283185307179586"/>
        <geom name="upper_arm_link" fromto="0 0 0 -0.425 0 0"/>
        <body name="forearm_link" pos="-0.425 0 0">
          <joint name="elbow" range="-6.283185307179586 6.283185307179586"/>
          <geom name="forearm_link" fromto="0 0 0 -0.39225 0 0"/>
          <body name="wrist_1_link" pos="-0.39225 0 0">
            <joint name="wrist_1" range="-6.283185307179586 6.283185307179586"/>
            <geom name="wrist_1_link" fromto="0 0 0 0 0 0.10915"/>
            <body name="wrist_2_link" pos="0 0 0.10915" euler="1.570796326794897 0 0">
              <joint name="wrist_2" range="-6.283185307179586 6.283185307179586"/>
              <geom name="wrist_2_link" fromto="0 0 0 0 0 0.09465"/>
              <body name="wrist_3_link" pos="0 0 0.09465" euler="-1.570796326794897 0 0">
                <joint name="wrist_3" range="-6.283185307179586 6.283185307179586"/>
                <geom name="wrist_3_link" fromto="0 0 0 0 0 0.0823"/>
                <body name="flange" pos="0 0 0.0823">
                  <site name="flange" size="0.01" rgba="1 0.5 0 1"/>
                  <site name="tcp" pos="0 0 0" size="0.01" rgba="0 0.6 1 1"/>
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
