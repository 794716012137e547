<!--
  target_follow's "physics simulator" robot: a wheeled differential drive on a floor (SI units:
  m, kg, s, rad, N m). See docs/papers/target_follow.md and torchrl_nav/tasks/target_follow/task.py.

  Sized like a Turtlebot3 Burger (ROBOTIS e-Manual: 138 x 178 x 192 mm, 1 kg, wheel radius
  33 mm, wheel separation 160 mm, a ball caster at the back):
    wheel radius r = 0.033 m   (the wheel geoms' radius)
    track        b = 0.160 m   (the distance between the wheel joints)
  The task reads r and b from this file (the radius of geom `tyre_left`, the y distance of the
  bodies `wheel_left` and `wheel_right`) and turns the action (V, W) into wheel speeds
      w_r = (V + W b / 2) / r,   w_l = (V - W b / 2) / r     (rad/s)
  which it writes as the ctrl of the two `velocity` actuators.

  The chassis is a free body; its origin is the wheel axle's midpoint on the floor (z = 0 when
  the wheels touch it), the point the task reports as the robot's position, as in
  diffdrive_kinematic.xml. Only the two wheels and the caster collide (class `contact`):
    wheels  rubber on the floor, sliding friction 1.0 (the floor's), condim 3; each wheel
            touches the floor through a sphere of its radius (`tyre_*`, invisible), a single
            contact point under its centre, so turning does not scrub the tyre sideways;
    caster  a 10-mm sphere 80 mm behind the axle, frictionless (priority 1 makes its condim 1
            the contact's): a passive ball caster that slides freely in every direction.
  The centre of mass is 30 mm behind the axle and 45 mm up (the batteries sit low), inside the
  wheels-caster triangle: the wheels carry 5/8 of the 9.81 N at rest.

  Wheel motors: velocity servos, kv = 0.2 N m s/rad (stiff: a steady speed error of at most
  0.1 rad/s), torque limit 0.05 N m per wheel (forcerange). The limit sets the robot's largest
  acceleration, 2 x 0.05 / 0.033 N / 1 kg = 3 m/s^2, chosen so the wheels neither slip nor lift:
  accelerating at a moves load to the caster, and the wheels keep m (g 0.05 - a 0.045) / 0.08 of
  normal force, enough friction (mu = 1) for m a while a < 3.9 m/s^2; braking at a moves load
  to the wheels and the caster stays down while a < 6.5 m/s^2. So reaching 0.5 m/s takes 0.17 s
  here, where the kinematic model reaches it at once: the main difference of the two robots.
  Gravity is on.

  `target` is the moving point to follow: a mocap marker in group 3 that collides with nothing.
-->
<mujoco model="diffdrive_wheeled">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
    <default class="contact">
      <geom contype="1" conaffinity="1" condim="3" group="2" friction="1.0 0.005 0.0001"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="15 15 0.05" class="contact" group="0" rgba="0.8 0.8 0.8 1"/>
    <body name="robot" pos="0 0 0">
      <freejoint name="root"/>
      <!-- chassis and electronics, 0.9 kg (the wheels add 0.1 kg): yaw inertia of the box, m (a^2 + b^2) / 12 -->
      <inertial pos="-0.03 0 0.045" mass="0.9" diaginertia="0.0052 0.0042 0.0038"/>
      <geom name="chassis" type="box" size="0.069 0.07 0.08" pos="-0.032 0 0.11" rgba="0.25 0.25 0.28 1"/>
      <geom name="heading" type="box" size="0.03 0.01 0.005" pos="0.05 0 0.195" rgba="0.9 0.2 0.2 1"/>
      <site name="base" pos="0 0 0"/>
      <body name="wheel_left" pos="0 0.08 0.033">
        <joint name="wheel_left" type="hinge" axis="0 1 0" armature="0.0001"/>
        <geom name="wheel_left" type="cylinder" size="0.033 0.009" zaxis="0 1 0" mass="0.05" rgba="0.1 0.1 0.1 1"/>
        <geom name="tyre_left" class="contact" type="sphere" size="0.033" mass="0" rgba="0.1 0.1 0.1 0"/>
      </body>
      <body name="wheel_right" pos="0 -0.08 0.033">
        <joint name="wheel_right" type="hinge" axis="0 1 0" armature="0.0001"/>
        <geom name="wheel_right" type="cylinder" size="0.033 0.009" zaxis="0 1 0" mass="0.05" rgba="0.1 0.1 0.1 1"/>
        <geom name="tyre_right" class="contact" type="sphere" size="0.033" mass="0" rgba="0.1 0.1 0.1 0"/>
      </body>
      <geom name="caster" class="contact" type="sphere" size="0.01" pos="-0.08 0 0.01"
            priority="1" condim="1" friction="0.001 0 0" rgba="0.6 0.6 0.6 1"/>
    </body>
    <body name="target" mocap="true" pos="0 0 0.1">
      <geom name="target" type="sphere" size="0.1" group="3" rgba="1 0.45 0.1 0.7"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_left" joint="wheel_left" kv="0.2" forcerange="-0.05 0.05" ctrllimited="false"/>
    <velocity name="wheel_right" joint="wheel_right" kv="0.2" forcerange="-0.05 0.05" ctrllimited="false"/>
  </actuator>
</mujoco>
