<!--
  Unitree Go2, primitive-geometry MJCF for MuJoCo / MuJoCo Warp.

  Written from the numbers in docs/references.md, G1-G10 (see README.md next to this file for
  the source of every number). Inertials follow the CURRENT unitree_ros URDF
  (robots/go2_description/urdf/go2_description.urdf at HEAD): base, hips, thighs, calf 0.154 kg
  plus a separate 0.04 kg foot body, Head_upper/Head_lower 0.001 kg each, and the twelve 0.089 kg
  rotors as fixed (jointless) child bodies. Total mass 16.087 kg.

  Frames: base x forward, y left, z up. All joint frames have zero rotation at q = 0.
  qpos order: root (7: x y z qw qx qy qz), then FL, FR, RL, RR, each (hip, thigh, calf).
  Actuator order: the same 12 joints in the same order.

  No floor here: terrain is added programmatically (contype=1, conaffinity=2).
-->
<mujoco model="go2">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>

  <!--
    200 Hz physics (the policy runs at 50 Hz with decimation 4).
    implicitfast: the actuator kv term (and any joint damping) is integrated implicitly.
    elliptic cone: with the pyramidal cone the contact softness grows with friction (feet sink
    20 mm at mu 2.0 vs 0.8 mm at mu 0.6), which would tie the friction randomisation to sinking;
    the elliptic cone (impratio 1) sinks 2.8 mm at every mu. Newton with few iterations.
    iterations / ls_iterations are tunable (speed vs. constraint accuracy).
  -->
  <option timestep="0.005" integrator="implicitfast" cone="elliptic" solver="Newton"
          iterations="4" ls_iterations="10"/>

  <default>
    <default class="go2">
      <!--
        URDF has no <dynamics>: no damping, no frictionloss.
        armature 0.01 kg*m^2 on every leg joint for the stability of the 200 Hz PD loop; the rotors
        themselves are modelled as fixed masses (as in the URDF), not as reflected inertia.
      -->
      <joint type="hinge" damping="0" frictionloss="0" armature="0.01"/>
      <!--
        Robot geoms: contype=2, conaffinity=1 => robot-robot pairs never collide
        ((2&1)|(2&1) = 0); terrain uses contype=1, conaffinity=2 => robot-terrain pairs collide.
        friction 0.4 is deliberately below the terrain domain-randomisation range (0.6 - 2.0):
        MuJoCo combines geom friction with max(), so the (randomised) terrain value governs.
      -->
      <geom contype="2" conaffinity="1" friction="0.4" condim="3" group="0"/>
      <!--
        PD position servos: torque = kp*(ctrl - q) - kv*qdot, clipped to forcerange.
        ctrl = q0 + 0.25*action (q0 = default joint angles, see keyframe "home").
        The simulator scales kp (gainprm[0], -biasprm[1]) and kv (-biasprm[2]) per world for
        motor-strength randomisation. ctrl itself is not limited.
      -->
      <position kp="30" kv="0.6" ctrllimited="false" forcelimited="true"/>

      <default class="abduction">
        <joint axis="1 0 0" range="-1.0472 1.0472"/>
        <position forcerange="-23.7 23.7"/>
      </default>
      <default class="front_thigh">
        <joint axis="0 1 0" range="-1.5708 3.4907"/>
        <position forcerange="-23.7 23.7"/>
      </default>
      <default class="rear_thigh">
        <joint axis="0 1 0" range="-0.5236 4.5379"/>
        <position forcerange="-23.7 23.7"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.7227 -0.83776"/>
        <position forcerange="-45.43 45.43"/>
      </default>

      <!-- collision proxies (spheres and capsules only: no box-box GJK/EPA in MuJoCo Warp) -->
      <default class="trunk">
        <!-- capsule along x replacing the 0.3762 x 0.0935 x 0.114 box: r = half height 0.057,
             half-length 0.1881 - 0.057 = 0.1311 so the overall length stays 0.3762 -->
        <geom type="capsule" size="0.057" fromto="-0.1311 0 0 0.1311 0 0" rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="head">
        <geom rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="hip">
        <geom type="capsule" size="0.046" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="thigh">
        <!-- capsule along the link, r 0.017 (half of the 0.034 box), shortened by r at both ends
             so it spans the full 0.213 from hip-pitch axis to knee -->
        <geom type="capsule" size="0.017" fromto="0 0 -0.017 0 0 -0.196" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="calf">
        <geom type="capsule" rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.022" pos="-0.002 0 0" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.453" childclass="go2">
      <freejoint name="root"/>
      <inertial pos="0.021112 0 -0.005366" mass="6.921"
                fullinertia="0.02448 0.098077 0.107 0.00012166 0.0014849 -3.12e-5"/>
      <geom name="trunk" class="trunk"/>
      <site name="imu" pos="-0.02557 0 0.04232"/>

      <!-- ego: stock front camera mount, looking along +x, image up = +z.
           fovy = 2*atan(tan(87deg/2) * 60/106) = 56.4849 deg (87 deg horizontal at 106x60). -->
      <camera name="ego_camera" pos="0.32715 -0.00003 0.04297" xyaxes="0 -1 0 0 0 1"
              fovy="56.4849" resolution="106 60"/>
      <!-- exo: tracks the base position at a fixed world offset, looking straight down,
           image up = +x (world x at the initial heading) -->
      <camera name="exo_camera" mode="track" pos="0.27 0 1.03" xyaxes="0 -1 0 1 0 0"
              fovy="56.4849" resolution="106 60"/>

      <body name="Head_upper" pos="0.285 0 0.01">
        <inertial pos="0 0 0" mass="0.001" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
        <!-- source: cylinder r 0.05, length 0.09 (axis z). Capsule along y, r 0.045 (= half the
             cylinder length), half-length 0.005: extents x/z +-0.045, y +-0.05 -->
        <geom name="head_upper" class="head" type="capsule" size="0.045" fromto="0 -0.005 0 0 0.005 0"/>
        <body name="Head_lower" pos="0.008 0 -0.07">
          <inertial pos="0 0 0" mass="0.001" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
          <geom name="head_lower" class="head" type="sphere" size="0.047"/>
        </body>
      </body>

      <!-- hip (abduction) rotors: fixed to the base, spin axis x -->
      <body name="FL_hip_rotor" pos="0.11215 0.04675 0">
        <inertial pos="0 0 0" mass="0.089" diaginertia="0.000111842 0.000059647 0.000059647"/>
      </body>
      <body name="FR_hip_rotor" pos="0.11215 -0.04675 0">
        <inertial pos="0 0 0" mass="0.089" diaginertia="0.000111842 0.000059647 0.000059647"/>
      </body>
      <body name="RL_hip_rotor" pos="-0.11215 0.04675 0">
        <inertial pos="0 0 0" mass="0.089" diaginertia="0.000111842 0.000059647 0.000059647"/>
      </body>
      <body name="RR_hip_rotor" pos="-0.11215 -0.04675 0">
        <inertial pos="0 0 0" mass="0.089" diaginertia="0.000111842 0.000059647 0.000059647"/>
      </body>

      <!-- ================================ FL ================================ -->
      <body name="FL_hip" pos="0.1934 0.0465 0">
        <inertial pos="-0.0054 0.00194 -0.000105" mass="0.678"
                  fullinertia="0.00048 0.000884 0.000596 -3.01e-6 1.11e-6 -1.42e-6"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom name="FL_hip" class="hip" fromto="0 0.05 0 0 0.07 0"/>
        <body name="FL_thigh_rotor" pos="0 -0.00015 0">
          <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
        </body>
        <body name="FL_thigh" pos="0 0.0955 0">
          <inertial pos="-0.00374 -0.0223 -0.0327" mass="1.152"
                    fullinertia="0.00584 0.0058 0.00103 8.72e-5 -0.000289 0.000808"/>
          <joint name="FL_thigh_joint" class="front_thigh"/>
          <geom name="FL_thigh" class="thigh"/>
          <body name="FL_calf_rotor" pos="0 -0.03235 0">
            <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
          </body>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.00548 -0.000975 -0.115" mass="0.154"
                      fullinertia="0.00108 0.0011 3.29e-5 3.4e-7 1.72e-5 8.28e-6"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom name="FL_calf_upper" class="calf" size="0.012" fromto="-0.0045 0 -0.0013 0.0205 0 -0.1187"/>
            <geom name="FL_calf_lower" class="calf" size="0.011" fromto="0.0216 0 -0.1155 0.0184 0 -0.1805"/>
            <geom name="FL_calf_tip" class="calf" size="0.0155" fromto="0.0156 0 -0.1745 0.0004 0 -0.2004"/>
            <body name="FL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.04" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom name="FL_foot" class="foot"/>
            </body>
          </body>
        </body>
      </body>

      <!-- ================================ FR ================================ -->
      <body name="FR_hip" pos="0.1934 -0.0465 0">
        <inertial pos="-0.0054 -0.00194 -0.000105" mass="0.678"
                  fullinertia="0.00048 0.000884 0.000596 3.01e-6 1.11e-6 1.42e-6"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom name="FR_hip" class="hip" fromto="0 -0.05 0 0 -0.07 0"/>
        <body name="FR_thigh_rotor" pos="0 0.00015 0">
          <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
        </body>
        <body name="FR_thigh" pos="0 -0.0955 0">
          <inertial pos="-0.00374 0.0223 -0.0327" mass="1.152"
                    fullinertia="0.00584 0.0058 0.00103 -8.72e-5 -0.000289 -0.000808"/>
          <joint name="FR_thigh_joint" class="front_thigh"/>
          <geom name="FR_thigh" class="thigh"/>
          <body name="FR_calf_rotor" pos="0 0.03235 0">
            <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
          </body>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.00548 0.000975 -0.115" mass="0.154"
                      fullinertia="0.00108 0.0011 3.29e-5 -3.4e-7 1.72e-5 -8.28e-6"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom name="FR_calf_upper" class="calf" size="0.013" fromto="-0.0019 0 -0.0012 0.0219 0 -0.1188"/>
            <geom name="FR_calf_lower" class="calf" size="0.011" fromto="0.0216 0 -0.1155 0.0184 0 -0.1805"/>
            <geom name="FR_calf_tip" class="calf" size="0.0155" fromto="0.0156 0 -0.1745 0.0004 0 -0.2004"/>
            <body name="FR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.04" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom name="FR_foot" class="foot"/>
            </body>
          </body>
        </body>
      </body>

      <!-- ================================ RL ================================ -->
      <body name="RL_hip" pos="-0.1934 0.0465 0">
        <inertial pos="0.0054 0.00194 -0.000105" mass="0.678"
                  fullinertia="0.00048 0.000884 0.000596 3.01e-6 -1.11e-6 -1.42e-6"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom name="RL_hip" class="hip" fromto="0 0.05 0 0 0.07 0"/>
        <body name="RL_thigh_rotor" pos="0 -0.00015 0">
          <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
        </body>
        <body name="RL_thigh" pos="0 0.0955 0">
          <inertial pos="-0.00374 -0.0223 -0.0327" mass="1.152"
                    fullinertia="0.00584 0.0058 0.00103 8.72e-5 -0.000289 0.000808"/>
          <joint name="RL_thigh_joint" class="rear_thigh"/>
          <geom name="RL_thigh" class="thigh"/>
          <body name="RL_calf_rotor" pos="0 -0.03235 0">
            <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
          </body>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.00548 -0.000975 -0.115" mass="0.154"
                      fullinertia="0.00108 0.0011 3.29e-5 3.4e-7 1.72e-5 8.28e-6"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom name="RL_calf_upper" class="calf" size="0.013" fromto="-0.0019 0 -0.0012 0.0219 0 -0.1188"/>
            <geom name="RL_calf_lower" class="calf" size="0.011" fromto="0.0216 0 -0.1155 0.0184 0 -0.1805"/>
            <geom name="RL_calf_tip" class="calf" size="0.0155" fromto="0.0156 0 -0.1745 0.0004 0 -0.2004"/>
            <body name="RL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.04" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom name="RL_foot" class="foot"/>
            </body>
          </body>
        </body>
      </body>

      <!-- ================================ RR ================================ -->
      <body name="RR_hip" pos="-0.1934 -0.0465 0">
        <inertial pos="0.0054 -0.00194 -0.000105" mass="0.678"
                  fullinertia="0.00048 0.000884 0.000596 -3.01e-6 -1.11e-6 1.42e-6"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom name="RR_hip" class="hip" fromto="0 -0.05 0 0 -0.07 0"/>
        <body name="RR_thigh_rotor" pos="0 0.00015 0">
          <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
        </body>
        <body name="RR_thigh" pos="0 -0.0955 0">
          <inertial pos="-0.00374 0.0223 -0.0327" mass="1.152"
                    fullinertia="0.00584 0.0058 0.00103 -8.72e-5 -0.000289 -0.000808"/>
          <joint name="RR_thigh_joint" class="rear_thigh"/>
          <geom name="RR_thigh" class="thigh"/>
          <body name="RR_calf_rotor" pos="0 0.03235 0">
            <inertial pos="0 0 0" mass="0.089" diaginertia="0.000059647 0.000111842 0.000059647"/>
          </body>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.00548 0.000975 -0.115" mass="0.154"
                      fullinertia="0.00108 0.0011 3.29e-5 -3.4e-7 1.72e-5 -8.28e-6"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom name="RR_calf_upper" class="calf" size="0.013" fromto="-0.0019 0 -0.0012 0.0219 0 -0.1188"/>
            <geom name="RR_calf_lower" class="calf" size="0.011" fromto="0.0216 0 -0.1155 0.0184 0 -0.1805"/>
            <geom name="RR_calf_tip" class="calf" size="0.0155" fromto="0.0156 0 -0.1745 0.0004 0 -0.2004"/>
            <body name="RR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.04" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom name="RR_foot" class="foot"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FL_hip" joint="FL_hip_joint" class="abduction"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="front_thigh"/>
    <position name="FL_calf" joint="FL_calf_joint" class="knee"/>
    <position name="FR_hip" joint="FR_hip_joint" class="abduction"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="front_thigh"/>
    <position name="FR_calf" joint="FR_calf_joint" class="knee"/>
    <position name="RL_hip" joint="RL_hip_joint" class="abduction"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="rear_thigh"/>
    <position name="RL_calf" joint="RL_calf_joint" class="knee"/>
    <position name="RR_hip" joint="RR_hip_joint" class="abduction"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="rear_thigh"/>
    <position name="RR_calf" joint="RR_calf_joint" class="knee"/>
  </actuator>

  <keyframe>
    <!-- default pose (GYM default_joint_angles); base z = FK height of the lowest (front) foot
         sphere bottom + 0.005 m clearance, level base (rear feet start ~1 cm above the ground) -->
    <key name="home"
         qpos="0 0 0.3285 1 0 0 0
               0.1 0.8 -1.5  -0.1 0.8 -1.5  0.1 1.0 -1.5  -0.1 1.0 -1.5"
         ctrl="0.1 0.8 -1.5  -0.1 0.8 -1.5  0.1 1.0 -1.5  -0.1 1.0 -1.5"/>
  </keyframe>
</mujoco>
