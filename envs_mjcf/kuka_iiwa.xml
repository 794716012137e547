<!--
  kuka_iiwa: a KUKA LBR iiwa 7 R800-like arm with a parallel-jaw gripper above a tray
  on a table, for the kuka_grasp task (docs/papers/kuka_grasp.md). SI units
  (m, kg, s, rad), z up; the objects are added in code (torchrl_nav/tasks/kuka_grasp/mjcf.py).

  Arm, from the published LBR iiwa 7 R800 link dimensions:
    base to shoulder (joint 2 axis)   0.340 m  (joint 1 sits 0.1575 m above the base)
    shoulder to elbow (joint 4 axis)  0.400 m  (joint 3 halfway)
    elbow to wrist (joint 6 axis)     0.400 m  (joint 5 halfway)
    wrist to flange                   0.126 m  (joint 7 0.081 m above joint 6)
    joint limits +-170, 120, 170, 120, 170, 120, 175 deg; axes z y z y z y z
  Simplified: links are capsules and cylinders of roughly the real radius (no CAD meshes);
  link masses are rough estimates (21 kg in all; the real arm weighs 23.9 kg); every y-axis
  joint turns about +y (the real joint 4 turns about -y, a sign convention only); gravity
  is compensated on the arm (gravcomp, as the real controller does), so the joint position
  servos track without a steady-state error; the servo gains are picked for a stable
  1/240-s step (the torque limits are the LBR iiwa 7's: 176, 176, 110, 110, 110, 40, 40 N m).

  Gripper: a palm and two slide fingers (a parallel jaw, both fingers driven by their own
  position servo with a force limit, so a closed hand squeezes with at most 15 N per finger).
  Finger pads have friction 2 and torsional friction (condim 4) so that a 0.1-kg object
  does not slip or spin out.  Jaw opening: 0.09 m (fingers open) to 0.01 m (closed); the
  fingers are 0.095 m long, so with the palm 0.1 m above the tray floor (where the grasp
  starts) their tips are 5 mm above it.  Simplified: no finger linkage, flat box pads.
  Sites: ee at the palm's underside (the end effector the task moves; its z axis points
  along the fingers), tcp between the finger pads (0.06 m past ee).

  Scene: the table top is z = 0; the arm stands on a 0.16-m pedestal at the origin, so its
  shoulder is 0.50 m above the table; the tray (boxes: a floor and four walls, 0.30 x 0.30 m
  inside, floor top at z = 0.01, walls 0.06 m high) is centred 0.56 m in front of it.  These
  place every top-down pose over the workspace (palm 0.10-0.58 m above the floor, within
  +-0.12 m of the tray centre) 0.44-0.74 m from shoulder to wrist: inside the elbow's +-120 deg
  and the 0.8-m reach.
  Simplified: the tray walls are upright (PyBullet's tray has slanted sides), the table has
  no legs (nothing below its top is ever seen or touched).

  Camera tray_cam: fixed, in front of the robot, looking down at 50 deg at a point 0.15 m
  above the tray centre from 1.4 m, vertical field of view 20 deg (the paper's).  As in
  PyBullet's env, the view is aimed above the tray, so that the tray fills the lower part of
  the image and the descending gripper is in view from its second step on.  Lights: one
  directional key light and a dim headlight; no shadows (each shadow costs a render pass
  and a 48 x 48 image barely shows them).
-->
<mujoco model="kuka_iiwa">
  <compiler angle="radian" autolimits="true"/>
  <!-- the paper's physics: 1/240-s steps (80 per action). Elliptic cones with impratio 10
       make friction grips hold without creep (MuJoCo's advice for grasping). -->
  <option timestep="0.004166666666666667" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <global offwidth="1024" offheight="1024" fovy="20"/>
    <!-- coarse tessellation and no multisampling: at 48-84 px it looks the same, and the software
         rasteriser (Mesa llvmpipe) renders about 3x as many frames per second as with the defaults -->
    <quality offsamples="0" shadowsize="0" numslices="12" numstacks="8" numquads="1"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <default>
    <default class="arm">
      <joint damping="2" armature="0.1"/>
      <geom contype="1" conaffinity="1" rgba="0.95 0.5 0.1 1" group="1"/>
    </default>
    <default class="finger">
      <joint type="slide" damping="5" armature="0.01" range="0 0.04"/>
      <geom type="box" friction="2 0.01 0.0001" condim="4" rgba="0.25 0.25 0.28 1" group="1"/>
    </default>
    <default class="static">
      <geom contype="1" conaffinity="1" group="0"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.8 -0.4 2.0" dir="-0.3 0.2 -1" directional="true" castshadow="false"
           diffuse="0.7 0.7 0.7" specular="0.1 0.1 0.1"/>
    <camera name="tray_cam" pos="1.45991 0 1.23246" xyaxes="0 1 0 -0.76604 0 0.64279" fovy="20"/>

    <!-- table (only its top), pedestal and tray -->
    <geom name="table" class="static" type="box" size="0.55 0.5 0.025" pos="0.45 0 -0.025" rgba="0.55 0.42 0.3 1"/>
    <geom name="pedestal" class="static" type="box" size="0.1 0.1 0.08" pos="0 0 0.08" rgba="0.3 0.3 0.32 1"/>
    <body name="tray" pos="0.56 0 0">
      <site name="tray_floor" pos="0 0 0.01" size="0.005" rgba="0 0 0 0"/>
      <geom name="tray_floor" class="static" type="box" size="0.16 0.16 0.02" pos="0 0 -0.01" rgba="0.75 0.75 0.78 1"/>
      <geom name="tray_wall_px" class="static" type="box" size="0.005 0.16 0.03" pos="0.155 0 0.04" rgba="0.6 0.6 0.65 1"/>
      <geom name="tray_wall_nx" class="static" type="box" size="0.005 0.16 0.03" pos="-0.155 0 0.04" rgba="0.6 0.6 0.65 1"/>
      <geom name="tray_wall_py" class="static" type="box" size="0.15 0.005 0.03" pos="0 0.155 0.04" rgba="0.6 0.6 0.65 1"/>
      <geom name="tray_wall_ny" class="static" type="box" size="0.15 0.005 0.03" pos="0 -0.155 0.04" rgba="0.6 0.6 0.65 1"/>
    </body>

    <!-- the arm: base on the pedestal top (z = 0.16) -->
    <body name="iiwa_base" pos="0 0 0.16" childclass="arm">
      <geom name="base" type="cylinder" size="0.09 0.07875" pos="0 0 0.07875" mass="4"/>
      <body name="link1" pos="0 0 0.1575" gravcomp="1">
        <joint name="j1" axis="0 0 1" range="-2.9671 2.9671"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.1825" size="0.07" mass="3.4"/>
        <body name="link2" pos="0 0 0.1825" gravcomp="1">
          <joint name="j2" axis="0 1 0" range="-2.0944 2.0944"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.07" mass="3.4"/>
          <body name="link3" pos="0 0 0.2" gravcomp="1">
            <joint name="j3" axis="0 0 1" range="-2.9671 2.9671"/>
            <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.065" mass="3.4"/>
            <body name="link4" pos="0 0 0.2" gravcomp="1">
              <joint name="j4" axis="0 1 0" range="-2.0944 2.0944"/>
              <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.065" mass="2.7"/>
              <body name="link5" pos="0 0 0.2" gravcomp="1">
                <joint name="j5" axis="0 0 1" range="-2.9671 2.9671"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.06" mass="1.7"/>
                <body name="link6" pos="0 0 0.2" gravcomp="1">
                  <joint name="j6" axis="0 1 0" range="-2.0944 2.0944" armature="0.05"/>
                  <geom type="sphere" size="0.06" mass="1.8"/>
                  <body name="link7" pos="0 0 0.081" gravcomp="1">
                    <joint name="j7" axis="0 0 1" range="-3.0543 3.0543" armature="0.05"/>
                    <!-- flange at 0.126 m past joint 6 -->
                    <geom type="cylinder" size="0.04 0.0225" pos="0 0 0.0225" mass="0.3"/>
                    <body name="gripper" pos="0 0 0.045" gravcomp="1">
                      <geom name="palm" type="box" size="0.025 0.06 0.015" pos="0 0 0.015" mass="0.5"
                            rgba="0.2 0.2 0.22 1"/>
                      <site name="ee" pos="0 0 0.03" size="0.005" rgba="1 0 0 0"/>
                      <site name="tcp" pos="0 0 0.09" size="0.005" rgba="0 1 0 0"/>
                      <!-- fingers slide towards each other along the palm's y axis; q = 0 is open -->
                      <body name="finger_left" pos="0 0.05 0.03" gravcomp="1">
                        <joint name="finger_left" class="finger" axis="0 -1 0"/>
                        <geom name="finger_left" class="finger" size="0.012 0.005 0.0475" pos="0 0 0.0475" mass="0.05"/>
                      </body>
                      <body name="finger_right" pos="0 -0.05 0.03" gravcomp="1">
                        <joint name="finger_right" class="finger" axis="0 1 0"/>
                        <geom name="finger_right" class="finger" size="0.012 0.005 0.0475" pos="0 0 0.0475" mass="0.05"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- neighbouring links touch at their joints by construction -->
    <exclude body1="iiwa_base" body2="link1"/>
    <exclude body1="link1" body2="link2"/>
    <exclude body1="link2" body2="link3"/>
    <exclude body1="link3" body2="link4"/>
    <exclude body1="link4" body2="link5"/>
    <exclude body1="link5" body2="link6"/>
    <exclude body1="link6" body2="link7"/>
    <exclude body1="link7" body2="gripper"/>
    <exclude body1="gripper" body2="finger_left"/>
    <exclude body1="gripper" body2="finger_right"/>
  </contact>

  <actuator>
    <!-- joint position servos (targets in rad), torque limits of the LBR iiwa 7 (N m) -->
    <position name="j1" joint="j1" kp="3000" kv="150" ctrlrange="-2.9671 2.9671" forcerange="-176 176"/>
    <position name="j2" joint="j2" kp="3000" kv="150" ctrlrange="-2.0944 2.0944" forcerange="-176 176"/>
    <position name="j3" joint="j3" kp="2000" kv="100" ctrlrange="-2.9671 2.9671" forcerange="-110 110"/>
    <position name="j4" joint="j4" kp="2000" kv="100" ctrlrange="-2.0944 2.0944" forcerange="-110 110"/>
    <position name="j5" joint="j5" kp="1000" kv="50" ctrlrange="-2.9671 2.9671" forcerange="-110 110"/>
    <position name="j6" joint="j6" kp="500" kv="25" ctrlrange="-2.0944 2.0944" forcerange="-40 40"/>
    <position name="j7" joint="j7" kp="500" kv="25" ctrlrange="-3.0543 3.0543" forcerange="-40 40"/>
    <!-- finger position servos (m along the closing direction), at most 15 N each -->
    <position name="finger_left" joint="finger_left" kp="1000" kv="20" ctrlrange="0 0.04" forcerange="-15 15"/>
    <position name="finger_right" joint="finger_right" kp="1000" kv="20" ctrlrange="0 0.04" forcerange="-15 15"/>
  </actuator>
</mujoco>
