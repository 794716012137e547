<!--
  A Turtlebot3-Waffle-sized differential-drive robot as a planar base (SI units).

  Published Waffle figures (ROBOTIS e-Manual): footprint 281 x 306 mm, height 141 mm,
  1.8 kg, max linear speed 0.26 m/s, max angular speed 1.82 rad/s (104.27 deg/s),
  LDS-01 LiDAR: 360 beams, 0.12-3.5 m.

  The base follows the unicycle model through MuJoCo's own dynamics: three velocity
  servos act in the robot's frame (site transmissions on the `base` site):
    forward  drives the speed along the heading to the commanded v,
    lateral  holds the sideways speed at 0 (the wheels' no-slip constraint),
    turn     drives the yaw rate to the commanded w.
  kv = mass / tau and inertia / tau give a first-order response with tau = 0.1 s
  (the motors' acceleration limit); the lateral servo is 25x stiffer (no-slip), which the
  implicitfast integrator keeps stable.
  The base origin is the wheel axle's midpoint (the turning centre); the footprint and the
  LiDAR sit 64 mm behind it, as on the Waffle. The robot's geoms are in group 1 and do not
  collide: collisions are read from the LiDAR (see torchrl_nav/tasks/social_nav/task.py).
-->
<mujoco model="turtlebot3_waffle">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.02" integrator="implicitfast" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <body name="robot">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- 1.8 kg with its centre of mass on the turning axis, so turning and driving do not couple;
           the yaw inertia is the chassis box's, m (a^2 + b^2) / 12 -->
      <inertial pos="0 0 0.07" mass="1.8" diaginertia="0.0159 0.0137 0.0259"/>
      <!-- chassis 281 x 306 x 141 mm, 1.8 kg in all, centred 64 mm behind the axle -->
      <geom name="chassis" type="box" size="0.1405 0.153 0.0555" pos="-0.064 0 0.0705" rgba="0.25 0.25 0.28 1"/>
      <geom name="wheel_left" type="cylinder" size="0.033 0.009" pos="0 0.144 0.033" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="wheel_right" type="cylinder" size="0.033 0.009" pos="0 -0.144 0.033" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="lds" type="cylinder" size="0.035 0.02" pos="-0.064 0 0.146" rgba="0.1 0.1 0.1 1"/>
      <site name="base" pos="0 0 0"/>
      <!-- the scan plane, 172 mm above the floor, at the footprint's centre -->
      <site name="lidar" pos="-0.064 0 0.172"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="forward" site="base" gear="1 0 0 0 0 0" kv="18" ctrlrange="-0.26 0.26"/>
    <velocity name="lateral" site="base" gear="0 1 0 0 0 0" kv="450" ctrllimited="false"/>
    <velocity name="turn" joint="yaw" kv="0.259" ctrlrange="-1.82 1.82"/>
  </actuator>
</mujoco>
