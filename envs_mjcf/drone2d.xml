<!--
  drone2d: the planar quadrotor of the balloon game, in SI units.

  Scale: the paper's game works in pixels and 1/60-s frames with g = 0.08 px/frame^2.
  We keep the frame (timestep 1/60 s) and choose the length scale so that gravity is
  9.81 m/s^2:  1 m = 0.08 * 60^2 / 9.81 = 29.358 px.
    arm 25 px           -> 0.8516 m (rotor sites at x = +-0.8516)
    mass 1              -> 1 kg
    hover 0.04 px/fr^2  -> 4.905 N per rotor (half of m g; full thrust = 2 x hover)
    a'' = arm (Tr - Tl) / m in degrees/frame^2 (no inertia in the original)
                        -> pitch inertia I = m / (29.358^2 * pi / 180) = 0.06648 kg m^2,
                           which gives the same ratio of rotational to translational authority.
  Integrator: MuJoCo's Euler is semi-implicit (v += a dt; q += v dt), as in the game.
  No drag, no damping, no contacts: the original has none.
  Axes: x right, z up; the pitch hinge turns about -y so that a positive angle tilts the
  thrust towards -x, as a positive angle does in the paper's x'' = -(Tl + Tr) sin(a) / m.
-->
<mujoco model="drone2d">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0166666666666667" gravity="0 0 -9.81" integrator="Euler">
    <flag contact="disable"/>
  </option>
  <visual>
    <global offwidth="640" offheight="640"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.9 0.95 1" width="64" height="64"/>
  </asset>
  <worldbody>
    <light pos="0 -20 20" dir="0 1 -1" directional="true"/>
    <!-- the balloon area of the game: x, z in [-6.81, 6.81) m around the start -->
    <geom name="arena" type="box" size="6.81 0.01 6.81" pos="0 0.5 0" rgba="0.95 0.95 0.95 0.3" contype="0" conaffinity="0"/>
    <body name="drone" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.06648 0.06648 0.06648"/>
      <geom name="frame" type="box" size="0.8516 0.08 0.05" rgba="0.2 0.2 0.25 1" mass="0"/>
      <geom name="rotor_left_disc" type="cylinder" size="0.3 0.02" pos="-0.8516 0 0.1" rgba="0.8 0.3 0.2 1" mass="0"/>
      <geom name="rotor_right_disc" type="cylinder" size="0.3 0.02" pos="0.8516 0 0.1" rgba="0.2 0.5 0.8 1" mass="0"/>
      <site name="rotor_left" pos="-0.8516 0 0"/>
      <site name="rotor_right" pos="0.8516 0 0"/>
    </body>
    <!-- hit radius 50 px = 1.703 m -->
    <body name="balloon" mocap="true" pos="2 0 2">
      <geom name="balloon" type="sphere" size="1.703" rgba="0.9 0.2 0.3 0.35" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <!-- thrust along the body z axis, in newtons; the paper's SAC range [-0.003, 0.083] px/frame^2 -->
    <motor name="thrust_left" site="rotor_left" gear="0 0 1 0 0 0" ctrlrange="-0.37 10.2"/>
    <motor name="thrust_right" site="rotor_right" gear="0 0 1 0 0 0" ctrlrange="-0.37 10.2"/>
  </actuator>
</mujoco>
