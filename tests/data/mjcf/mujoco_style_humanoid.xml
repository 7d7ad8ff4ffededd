<!-- A humanoid in the style of MuJoCo's own model/humanoid/humanoid.xml, written for manikin's
     tests (see README.md): a free torso, hinges whose anchors (pos) are off the body origin,
     multi-hinge bodies about oblique axes (shoulders), nested default classes with childclass,
     a fixed tendon and actuators (ignored by manikin). Dimensions are manikin's own. -->
<mujoco model="mujoco_style_humanoid">
  <option timestep="0.005"/>
  <default>
    <motor ctrlrange="-1 1" ctrllimited="true"/>
    <default class="body">
      <geom type="capsule" condim="1" friction=".7"/>
      <joint type="hinge" damping=".2" stiffness="1" armature=".01" limited="true"/>
      <default class="joint_big">
        <joint damping="5" stiffness="10"/>
        <default class="hip_x"><joint range="-30 10"/></default>
        <default class="hip_z"><joint range="-60 35"/></default>
        <default class="hip_y"><joint axis="0 1 0" range="-150 20"/></default>
      </default>
      <default class="knee"><joint pos="0 0 .02" axis="0 -1 0" range="-160 2"/></default>
      <default class="ankle">
        <joint range="-50 50"/>
        <default class="ankle_y"><joint pos="0 0 .08" axis="0 1 0"/></default>
        <default class="ankle_x"><joint pos="0 0 .04"/></default>
      </default>
      <default class="shoulder"><joint range="-85 60"/></default>
      <default class="elbow"><joint range="-100 50"/></default>
    </default>
  </default>

  <worldbody>
    <geom name="floor" size="0 0 .05" type="plane"/>
    <light name="spot" pos="0 -6 4"/>
    <body name="torso" pos="0 0 1.3" childclass="body">
      <camera name="back" pos="-3 0 1" xyaxes="0 -1 0 1 0 2"/>
      <freejoint name="root"/>
      <geom name="torso" fromto="0 -.07 0 0 .07 0" size=".07"/>
      <body name="head" pos="0 0 .2">
        <geom name="head" type="sphere" size=".09"/>
        <site name="head_top" pos="0 0 .09"/>
      </body>
      <body name="waist_lower" pos="-.01 0 -.26">
        <joint name="abdomen_z" pos="0 0 .065" axis="0 0 1" range="-45 45" class="joint_big"/>
        <joint name="abdomen_y" pos="0 0 .065" axis="0 1 0" range="-75 30" class="joint_big"/>
        <geom fromto="0 -.06 0 0 .06 0" size=".06"/>
        <body name="pelvis" pos="0 0 -.16">
          <joint name="abdomen_x" pos="0 0 .1" axis="1 0 0" range="-35 35" class="joint_big"/>
          <geom fromto="-.02 -.07 0 -.02 .07 0" size=".09"/>
          <body name="thigh_right" pos="0 -.1 -.04">
            <joint name="hip_x_right" axis="1 0 0" class="hip_x"/>
            <joint name="hip_z_right" axis="0 0 1" class="hip_z"/>
            <joint name="hip_y_right" class="hip_y"/>
            <geom fromto="0 0 0 0 .01 -.34" size=".06"/>
            <body name="shin_right" pos="0 .01 -.41">
              <joint name="knee_right" class="knee"/>
              <geom fromto="0 0 0 0 0 -.3" size=".05"/>
              <body name="foot_right" pos="0 0 -.4">
                <joint name="ankle_y_right" class="ankle_y"/>
                <joint name="ankle_x_right" class="ankle_x" axis="1 0 .5"/>
                <geom fromto="-.07 -.01 0 .14 -.03 0" size=".027"/>
                <site name="toe_right" pos=".14 -.03 0"/>
              </body>
            </body>
          </body>
          <body name="thigh_left" pos="0 .1 -.04">
            <joint name="hip_x_left" axis="-1 0 0" class="hip_x"/>
            <joint name="hip_z_left" axis="0 0 -1" class="hip_z"/>
            <joint name="hip_y_left" class="hip_y"/>
            <geom fromto="0 0 0 0 -.01 -.34" size=".06"/>
            <body name="shin_left" pos="0 -.01 -.41">
              <joint name="knee_left" class="knee"/>
              <geom fromto="0 0 0 0 0 -.3" size=".05"/>
              <body name="foot_left" pos="0 0 -.4">
                <joint name="ankle_y_left" class="ankle_y"/>
                <joint name="ankle_x_left" class="ankle_x" axis="-1 0 -.5"/>
                <geom fromto="-.07 .01 0 .14 .03 0" size=".027"/>
                <site name="toe_left" pos=".14 .03 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="upper_arm_right" pos="0 -.17 .06">
        <joint name="shoulder1_right" axis="2 1 1" class="shoulder"/>
        <joint name="shoulder2_right" axis="0 -1 1" class="shoulder"/>
        <geom fromto="0 0 0 .16 -.16 -.16" size=".04"/>
        <body name="lower_arm_right" pos=".18 -.18 -.18">
          <joint name="elbow_right" axis="0 -1 1" class="elbow"/>
          <geom fromto=".01 .01 .01 .17 .17 .17" size=".031"/>
          <body name="hand_right" pos=".18 .18 .18">
            <geom type="sphere" zaxis="1 1 1" size=".04"/>
          </body>
        </body>
      </body>
      <body name="upper_arm_left" pos="0 .17 .06">
        <joint name="shoulder1_left" axis="-2 1 -1" class="shoulder"/>
        <joint name="shoulder2_left" axis="0 -1 -1" class="shoulder"/>
        <geom fromto="0 0 0 .16 .16 -.16" size=".04"/>
        <body name="lower_arm_left" pos=".18 .18 -.18">
          <joint name="elbow_left" axis="0 -1 -1" class="elbow"/>
          <geom fromto=".01 -.01 .01 .17 -.17 .17" size=".031"/>
          <body name="hand_left" pos=".18 -.18 .18">
            <geom type="sphere" zaxis="1 -1 1" size=".04"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="hamstring_right" limited="true" range="-0.3 2">
      <joint joint="hip_y_right" coef=".5"/>
      <joint joint="knee_right" coef="-.5"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="abdomen_y" gear="40" joint="abdomen_y"/>
    <motor name="knee_right" gear="80" joint="knee_right"/>
  </actuator>
</mujoco>
