<!--
  target_follow's "mathematical model" of a differential-drive robot (SI units: m, kg, s, rad).
  See docs/papers/target_follow.md and torchrl_nav/tasks/target_follow/task.py.

  A planar base (slide x, slide y, hinge yaw) whose world velocity follows the unicycle model
      dx/dt = V cos(alpha),  dy/dt = V sin(alpha),  dalpha/dt = W
  through three velocity servos in the robot's frame (site transmissions on the `base` site):
    forward  drives the speed along the heading to the commanded V,
    lateral  holds the sideways speed at 0 (the wheels' no-slip constraint),
    turn     drives the yaw rate to the commanded W.
  The servos are stiff on purpose: kv = mass / tau and inertia / tau with tau = 0.5 ms, a tenth
  of the 5-ms timestep, so the implicitfast integrator (which treats kv implicitly) reaches 91%
  of a new command in one substep and 99.3% in two, and while turning the velocity trails the
  rotating heading by about V W tau (at most 5e-4 m/s). Measured over a 2-s arc (V = 0.3 m/s,
  W = 0.5 rad/s): 0.9 mm from the closed form, mostly the semi-implicit Euler step (positions
  move with the heading of the substep's start). There is no other force: no gravity, no
  contact, no damping.
  The speed limits are the task's (env.max_linear, env.max_angular), so ctrl is unlimited here.

  Sized like a Turtlebot3 Burger (138 x 178 x 192 mm, 1 kg), for the viewer only: the geoms are
  in group 1 and collide with nothing. The base origin is the wheel axle's midpoint on the floor
  (z = 0), the point the task reports as the robot's position, as in diffdrive_wheeled.xml.

  `target` is the moving point to follow: a mocap marker in group 3 that collides with nothing.
-->
<mujoco model="diffdrive_kinematic">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="15 15 0.05" group="0" rgba="0.8 0.8 0.8 1"/>
    <body name="robot">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- 1 kg with its centre of mass on the turning axis, so driving and turning do not couple;
           the yaw inertia is the chassis box's, m (a^2 + b^2) / 12 = 0.0042 kg m^2 -->
      <inertial pos="0 0 0.1" mass="1.0" diaginertia="0.0058 0.0047 0.0042"/>
      <geom name="chassis" type="box" size="0.069 0.089 0.08" pos="-0.032 0 0.11" rgba="0.25 0.25 0.28 1"/>
      <geom name="wheel_left" type="cylinder" size="0.033 0.009" pos="0 0.08 0.033" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="wheel_right" type="cylinder" size="0.033 0.009" pos="0 -0.08 0.033" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="heading" type="box" size="0.03 0.01 0.005" pos="0.05 0 0.195" rgba="0.9 0.2 0.2 1"/>
      <site name="base" pos="0 0 0"/>
    </body>
    <body name="target" mocap="true" pos="0 0 0.1">
      <geom name="target" type="sphere" size="0.1" group="3" rgba="1 0.45 0.1 0.7"/>
    </body>
  </worldbody>
  <actuator>
    <!-- kv = 1 kg / 0.5 ms; the lateral no-slip servo is as stiff; kv = 0.0042 kg m^2 / 0.5 ms -->
    <velocity name="forward" site="base" gear="1 0 0 0 0 0" kv="2000" ctrllimited="false"/>
    <velocity name="lateral" site="base" gear="0 1 0 0 0 0" kv="2000" ctrllimited="false"/>
    <velocity name="turn" joint="yaw" kv="8.4" ctrllimited="false"/>
  </actuator>
</mujoco>
